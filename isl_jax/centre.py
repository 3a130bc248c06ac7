"""The centre the styles follow when antithetic imitation pairs estimate its ascent (``centre_step > 0``):
after each style generation it moves along the pairs' estimate (``pair_estimate``); ``pair_groups`` gives
each pair its start state. ``isl`` composes these
into ``ask`` and ``tell``; nothing here runs when ``centre_step`` is 0."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import styles
from isl_jax.config import ConfigError, ISLConfig
from isl_jax.styles import sanitize


def pair_estimate(theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The ascent direction measured by a generation's imitation pairs (``styles.pair_direction``), divided
    by the spread ``cfg.pair_std``."""
    n_learn, n_imitate, _ = cfg.split
    rows = slice(n_learn, n_learn + n_imitate)
    return styles.pair_direction(theta[rows], sanitize(fitness[rows]), cfg.pair_top, cfg.pair_std)


def pair_groups(cfg: ISLConfig) -> tuple:
    """Each row's start-state group in a generation (``RolloutConfig.key_groups``, ``--pair-starts``):
    imitation pair j (rows ``n_learn + j`` and ``n_learn + j + m``, as ``imitate(antithetic=True)``
    lays them out) is group j + 1; the learners and self-study agents share group 0."""
    if not cfg.pairs:
        raise ConfigError("pair groups need antithetic imitation pairs: centre_step > 0")
    n_learn, n_imitate, n_self = cfg.split
    pairs = tuple(range(1, n_imitate // 2 + 1))
    return (0,) * n_learn + pairs + pairs + (0,) * n_self


def after(state, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig, followed: jax.Array):
    """The centre after a generation: the one the pairs stood about moved along their estimate by
    ``centre_step``; as it was after a sampling generation, and None where ``centre_step`` is 0.
    ``followed``: whom the styles followed (``isl.followed``)."""
    if state.centre is None:
        return None
    paired = state.generation >= cfg.init_generations  # a style generation: its imitators were pairs
    return jnp.where(paired, followed + cfg.centre_step * pair_estimate(theta, fitness, cfg), state.centre)
