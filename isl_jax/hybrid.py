"""The hybrid "ISL + ARS update": ISL's styles (``isl``) following a centre instead of the archive's best, the
imitators antithetic pairs about it, and the centre moved after each style generation by ``centre_step`` times
the pairs' estimate (ARS's update: ``ars.move``), with ``step_tests`` times a multiplier its learners size by
testing strides of its last move. A composition of the two strategies: ``init / ask / test_agent / tell`` as
``isl``'s, which ``search.step`` runs when ``cfg.centre_step > 0``; ``pair_groups`` gives each pair its start
state (``--pair-starts``)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import ars, isl
from isl_jax.config import STEP_RANGE, STEP_RATE, ConfigError, ISLConfig
from isl_jax.isl import ISLState
from isl_jax.styles import sanitize


def init(key, template, cfg: ISLConfig, context=None) -> ISLState:
    """``isl.init`` with the centre (zeros until the first style generation starts it at the leader)."""
    state = isl.init(key, template, cfg, context)
    stride = (jnp.zeros(()), jnp.zeros_like(state.pending)) if cfg.step_tests else None
    return state.replace(centre=jnp.zeros_like(state.pending), stride=stride)


def followed(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Whom the styles follow: the centre from the second style generation on (in the first, the
    ``isl.leader``: where the centre starts)."""
    if state.centre is None:
        return isl.leader(state, cfg)
    return jnp.where(state.generation > cfg.init_generations, state.centre, isl.leader(state, cfg))


def strides(cfg: ISLConfig) -> jax.Array:
    """``step_tests``'s multiples of the centre's last move, geometric from 1/2 to 2."""
    return 2.0 ** jnp.linspace(-1.0, 1.0, cfg.step_tests)


def ask(key, state: ISLState, cfg: ISLConfig) -> tuple[jax.Array, ISLState]:
    """ISL's ``ask`` following the centre, its imitators in antithetic pairs about it; with ``step_tests``, from
    the centre's second move on, learner ``r`` plays stride ``r % step_tests`` of the centre's last move from
    where the centre stood before it."""
    theta, state = isl.ask(key, state, cfg, follow=followed(state, cfg), pairs=True)
    if not cfg.step_tests:
        return theta, state
    last, n = state.stride[1], cfg.n_learn
    tests = jnp.tile((state.centre - last)[None] + strides(cfg)[:, None] * last[None], (n // cfg.step_tests, 1))
    return theta.at[:n].set(jnp.where(state.generation > cfg.init_generations, tests, theta[:n])), state


def _pairs(theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> tuple[jax.Array, jax.Array]:
    """A generation's imitation pairs (rows ``n_learn .. n_learn + n_imitate``) and their sanitized fitness."""
    n_learn, n_imitate, _ = cfg.split
    rows = slice(n_learn, n_learn + n_imitate)
    return theta[rows], sanitize(fitness[rows])


def pair_estimate(theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The ascent direction measured by a generation's imitation pairs (``ars.direction``), divided by the
    spread ``cfg.pair_std``."""
    return ars.direction(*_pairs(theta, fitness, cfg), cfg.pair_top, cfg.pair_std)


def multiplier(state: ISLState, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The log step multiplier after a generation (``step_tests``): moved towards the stride whose learners'
    mean fitness is the highest, once they tested strides (after the centre's first move)."""
    log_m = state.stride[0]
    scores = sanitize(fitness[: cfg.n_learn]).reshape(-1, cfg.step_tests).mean(0)
    tuned = jnp.clip(log_m + STEP_RATE * jnp.log(strides(cfg))[jnp.argmax(scores)], *map(jnp.log, STEP_RANGE))
    return jnp.where(state.generation > cfg.init_generations, tuned, log_m)


def after(state: ISLState, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> tuple[jax.Array, tuple | None]:
    """``(centre, stride)`` after a generation: the centre the pairs stood about moved by ``centre_step`` (times
    the multiplier with ``step_tests``) times their estimate (``ars.move``); both as they were after a sampling
    generation (stride None without ``step_tests``)."""
    paired = state.generation >= cfg.init_generations  # a style generation: its imitators were pairs
    start = followed(state, cfg)
    if not cfg.step_tests:
        moved = ars.move(start, *_pairs(theta, fitness, cfg), cfg.centre_step, cfg.pair_top, cfg.pair_std)
        return jnp.where(paired, moved, state.centre), None
    log_m = multiplier(state, fitness, cfg)
    moved = ars.move(start, *_pairs(theta, fitness, cfg), cfg.centre_step * jnp.exp(log_m), cfg.pair_top,
                     cfg.pair_std)
    stride = (jnp.where(paired, log_m, state.stride[0]), jnp.where(paired, moved - start, state.stride[1]))
    return jnp.where(paired, moved, state.centre), stride


def test_agent(state: ISLState, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The agent a generation tests for the archive: its fittest by training fitness, or with
    ``cfg.test_centre`` after a style generation the centre as it moved after it."""
    fittest = isl.test_agent(state, theta, fitness, cfg)
    if not cfg.test_centre:
        return fittest
    return jnp.where(state.generation >= cfg.init_generations, after(state, theta, fitness, cfg)[0], fittest)


def tell(state: ISLState, theta: jax.Array, fitness: jax.Array, steps: jax.Array, test_fitness: jax.Array,
         test_steps: jax.Array, cfg: ISLConfig, **tests) -> tuple[ISLState, dict]:
    """ISL's ``tell`` (its re-tests, context and tested agent in ``tests``), and the centre moved by the
    generation's pairs."""
    moved, stride = after(state, theta, fitness, cfg)
    new, metrics = isl.tell(state, theta, fitness, steps, test_fitness, test_steps, cfg, **tests)
    if stride is not None:
        metrics["step_multiplier"] = jnp.exp(stride[0])
    return new.replace(centre=moved, stride=stride), metrics


def pair_groups(cfg: ISLConfig) -> tuple:
    """Each row's start-state group in a generation (``RolloutConfig.key_groups``, ``--pair-starts``):
    imitation pair j (rows ``n_learn + j`` and ``n_learn + j + m``, as ``styles.imitate(antithetic=True)``
    lays them out) is group j + 1; the learners and self-study agents share group 0 (with ``step_tests``, the
    learners of replicate j, one of each stride, share pair j's)."""
    if not cfg.pairs:
        raise ConfigError("pair groups need antithetic imitation pairs: centre_step > 0")
    n_learn, n_imitate, n_self = cfg.split
    pairs = tuple(range(1, n_imitate // 2 + 1))
    learners = (0,) * n_learn
    if cfg.step_tests:
        learners = tuple(1 + (r // cfg.step_tests) % len(pairs) for r in range(n_learn))
    return learners + pairs + pairs + (0,) * n_self
