"""The centre the styles follow when antithetic imitation pairs estimate its ascent (``centre_step > 0``):
after each style generation it moves along the pairs' estimate (``pair_estimate``), by a step the
stride learners size (``centre_strides``: ``strides``, ``stride_agents``); ``pair_groups`` gives each pair
its start state. ``isl`` composes these
into ``ask`` and ``tell``; nothing here runs when ``centre_step`` is 0."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import styles
from isl_jax.config import STRIDE_RANGE, STRIDE_RATE, ConfigError, ISLConfig
from isl_jax.styles import sanitize


def strides(cfg: ISLConfig) -> jax.Array:
    """``centre_strides``'s multiples of the centre's last step, geometric from 1/2 to 2."""
    return 2.0 ** jnp.linspace(-1.0, 1.0, cfg.centre_strides)


def stride_agents(state, cfg: ISLConfig) -> jax.Array:
    """The learners that test the centre's step size: the last centre plus each stride of its last step (times
    ``stride_test``)."""
    last = state.stride[1]
    return (state.centre - last)[None] + (cfg.stride_test * strides(cfg))[:, None] * last[None]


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
    """``(centre, stride)`` after a generation: the centre the pairs stood about moves along their estimate
    (``centre_step``, times the stride learners' multiplier with ``centre_strides``); both as they were after
    a sampling generation, and None where their option is off. ``followed``: whom the styles followed
    (``isl.followed``)."""
    centre, stride = state.centre, state.stride
    if centre is None:
        return centre, stride
    paired = state.generation >= cfg.init_generations  # a style generation: its imitators were pairs
    step = cfg.centre_step * pair_estimate(theta, fitness, cfg)
    if stride is not None:
        log_m = stride[0]
        # The fittest stride of a generation that tested them (after the centre's first move) moves it.
        k = jnp.argmax(sanitize(fitness[: cfg.centre_strides]))
        low, high = jnp.log(STRIDE_RANGE[0]), jnp.log(STRIDE_RANGE[1])
        tuned = jnp.clip(log_m + STRIDE_RATE * jnp.log(strides(cfg)[k]), low, high)
        log_m = jnp.where(state.generation > cfg.init_generations, tuned, log_m)
        step = jnp.exp(log_m) * step
        stride = (jnp.where(paired, log_m, stride[0]), jnp.where(paired, step, stride[1]))
    return jnp.where(paired, followed + step, centre), stride
