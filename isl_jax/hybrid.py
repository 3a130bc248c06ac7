"""The hybrid "ISL + ARS update": ISL's styles (``isl``) following a centre instead of the archive's best, the
imitators antithetic pairs about it, and the centre moved after each style generation by ``centre_step`` times
the pairs' estimate (ARS's update: ``ars.move``). A composition of the two strategies: ``init / ask /
test_agent / tell`` as ``isl``'s, which ``search.step`` runs when ``cfg.centre_step > 0``; ``pair_groups``
gives each pair its start state (``--pair-starts``)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import ars, isl
from isl_jax.config import ConfigError, ISLConfig
from isl_jax.isl import ISLState
from isl_jax.styles import sanitize


def init(key, template, cfg: ISLConfig, context=None) -> ISLState:
    """``isl.init`` with the centre (zeros until the first style generation starts it at the leader)."""
    state = isl.init(key, template, cfg, context)
    return state.replace(centre=jnp.zeros_like(state.pending))


def followed(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Whom the styles follow: the centre from the second style generation on (in the first, the
    ``isl.leader``: where the centre starts)."""
    if state.centre is None:
        return isl.leader(state, cfg)
    return jnp.where(state.generation > cfg.init_generations, state.centre, isl.leader(state, cfg))


def ask(key, state: ISLState, cfg: ISLConfig) -> tuple[jax.Array, ISLState]:
    """ISL's ``ask`` following the centre, its imitators in antithetic pairs about it."""
    return isl.ask(key, state, cfg, follow=followed(state, cfg), pairs=True)


def _pairs(theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> tuple[jax.Array, jax.Array]:
    """A generation's imitation pairs (rows ``n_learn .. n_learn + n_imitate``) and their sanitized fitness."""
    n_learn, n_imitate, _ = cfg.split
    rows = slice(n_learn, n_learn + n_imitate)
    return theta[rows], sanitize(fitness[rows])


def pair_estimate(theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The ascent direction measured by a generation's imitation pairs (``ars.direction``), divided by the
    spread ``cfg.pair_std``."""
    return ars.direction(*_pairs(theta, fitness, cfg), cfg.pair_top, cfg.pair_std)


def after(state: ISLState, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The centre after a generation: the one the pairs stood about moved by ``centre_step`` times their
    estimate (``ars.move``); as it was after a sampling generation."""
    paired = state.generation >= cfg.init_generations  # a style generation: its imitators were pairs
    moved = ars.move(followed(state, cfg), *_pairs(theta, fitness, cfg), cfg.centre_step, cfg.pair_top, cfg.pair_std)
    return jnp.where(paired, moved, state.centre)


def test_agent(state: ISLState, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The agent a generation tests for the archive: its fittest by training fitness, or with
    ``cfg.test_centre`` after a style generation the centre as it moved after it."""
    fittest = isl.test_agent(state, theta, fitness, cfg)
    if not cfg.test_centre:
        return fittest
    return jnp.where(state.generation >= cfg.init_generations, after(state, theta, fitness, cfg), fittest)


def tell(state: ISLState, theta: jax.Array, fitness: jax.Array, steps: jax.Array, test_fitness: jax.Array,
         test_steps: jax.Array, cfg: ISLConfig, **tests) -> tuple[ISLState, dict]:
    """ISL's ``tell`` (its re-tests, context and tested agent in ``tests``), and the centre moved by the
    generation's pairs."""
    moved = after(state, theta, fitness, cfg)
    new, metrics = isl.tell(state, theta, fitness, steps, test_fitness, test_steps, cfg, **tests)
    return new.replace(centre=moved), metrics


def pair_groups(cfg: ISLConfig) -> tuple:
    """Each row's start-state group in a generation (``RolloutConfig.key_groups``, ``--pair-starts``):
    imitation pair j (rows ``n_learn + j`` and ``n_learn + j + m``, as ``styles.imitate(antithetic=True)``
    lays them out) is group j + 1; the learners and self-study agents share group 0."""
    if not cfg.pairs:
        raise ConfigError("pair groups need antithetic imitation pairs: centre_step > 0")
    n_learn, n_imitate, n_self = cfg.split
    pairs = tuple(range(1, n_imitate // 2 + 1))
    return (0,) * n_learn + pairs + pairs + (0,) * n_self
