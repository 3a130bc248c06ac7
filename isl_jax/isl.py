"""Intelligent Social Learning (paper Alg. 1 and 3) as a strategy: pure ``init / ask / tell``, its archive the layer
of ``isl_jax.archive`` (``isl_jax.search.step`` runs a generation: ask, evaluate, test, tell).

Fitness is maximised. Any fitness function ``f(key, theta: [P, D]) -> (fitness: [P], steps: [P])``
works; ``isl_jax.rollout`` builds one from an MJX environment. All functions are jittable,
vmappable over seeds and scannable over generations; ``cfg`` is a static argument.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import jax
import jax.numpy as jnp
from flax import struct

from isl_jax import archive as archives
from isl_jax import params, styles
from isl_jax.archive import Archive
from isl_jax.config import ISLConfig
from isl_jax.count import Count
from isl_jax.levy import alpha_schedule
from isl_jax.styles import sanitize

# Which style produced an agent (the "best_style" metric).
STYLE_INIT, STYLE_LEARN, STYLE_IMITATE, STYLE_SELF_STUDY = -1, 0, 1, 2
STYLE_NAMES = {-1: "init", 0: "learn", 1: "imitate", 2: "self_study"}
FitnessFn = Callable[[jax.Array, jax.Array], tuple[jax.Array, jax.Array]]


@struct.dataclass
class ISLState:
    """Population ``theta: [P, D]`` with its last ``fitness: [P]``, the archive and counters."""

    theta: jax.Array
    fitness: jax.Array
    archive: Archive
    generation: jax.Array  # int32 scalar
    env_steps: Count  # every agent's real steps plus the test episodes' steps (64-bit)
    train_steps: Count  # the population's steps only (64-bit)
    pending: jax.Array  # [D]: the last generation's best by training fitness
    has_pending: jax.Array  # bool: ``pending`` is set (and, with test_overlap, not yet tested)
    layer_sizes: tuple = struct.field(pytree_node=False, default=())
    # The hybrid's centre (``isl_jax.hybrid``, with ``cfg.centre_step``): the agent its styles follow ``[D]``;
    # None otherwise (no leaf, so a state without it has the tree it always had).
    centre: jax.Array | None = None
    # With ``cfg.step_tests``: ``(log step multiplier, the centre's last move [D])``; None otherwise.
    stride: tuple | None = None


def init(key, template, cfg: ISLConfig, context=None) -> ISLState:
    """A fresh state. ``template`` is a parameter pytree (its leaves are the layers) or an int D.
    ``context``: an example of what ``step``/``tell`` will store beside each archived agent."""
    if isinstance(template, int):
        layer_sizes = (template,)
    else:
        layer_sizes = params.flatten(template)[1].layer_sizes
    dim = sum(layer_sizes)
    theta = cfg.init_scale * jax.random.normal(key, (cfg.pop_size, dim))
    archive = archives.empty(cfg.archive_size, dim, context)
    zero = jnp.zeros((), jnp.int32)
    return ISLState(
        theta=theta,
        fitness=jnp.full((cfg.pop_size,), -jnp.inf, jnp.float32),
        archive=archive,
        generation=zero,
        env_steps=Count.zeros(),
        train_steps=Count.zeros(),
        pending=jnp.zeros((dim,)),
        has_pending=jnp.zeros((), bool),
        layer_sizes=layer_sizes,
    )


def progress(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """The state's budget progress ``env_steps / max_env_steps`` (what every schedule reads)."""
    return state.env_steps.to_float() / float(cfg.max_env_steps)


def alpha(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Eq. 10 at the state's budget progress."""
    return alpha_schedule(progress(state, cfg), cfg.alpha_min, cfg.alpha_max, cfg.alpha_schedule)


def _sample_initial(key, state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Alg. 1 line 4: every agent from N(0, init_scale^2)."""
    return cfg.init_scale * jax.random.normal(key, state.theta.shape, state.theta.dtype)


def leader(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """The agent the styles follow: the archive's best. An empty archive (every test so far non-finite, or
    with test_overlap nothing tested yet) falls back on the last generation's best by training fitness."""
    archive = state.archive
    return jnp.where(jnp.isfinite(archive.best_test_fitness), archive.best, state.pending)


def _styles(key, state: ISLState, cfg: ISLConfig, best: jax.Array, pairs: bool) -> jax.Array:
    """Alg. 3: learning, imitation and self-study groups from ``best`` (the archive's best), clamped; with
    ``pairs`` the imitators are antithetic pairs about it."""
    k_learn, k_imitate, k_self, k_reseed = jax.random.split(key, 4)
    n_learn, n_imitate, n_self = cfg.split
    a = alpha(state, cfg)
    width = a / cfg.alpha_max if cfg.imitate_schedule == "alpha" else 1.0
    scale = None  # "relative": Eq. 11's best * (1 + U(a, b))
    if cfg.imitate_noise == "layer":
        scale = params.layer_rms(best, state.layer_sizes)
    elif cfg.imitate_noise == "absolute":
        scale = 1.0
    imitate = partial(
        styles.imitate, low=width * cfg.imitate_low, high=width * cfg.imitate_high, p_full=cfg.p_full, scale=scale
    )
    if cfg.learners == "ranked":  # the last generation's n_learn fittest, fittest first
        learners = state.theta[jnp.argsort(-sanitize(state.fitness), stable=True)[:n_learn]]
    else:  # each learner's own vector
        learners = state.theta[:n_learn]
    learned = styles.learn(k_learn, learners, best, a, cfg.beta)
    # A learner equal to best gets a zero Levy step (Eq. 9) and would stay frozen forever:
    # re-seed it with the imitation rule instead.
    is_best = jnp.all(learners == best, axis=1, keepdims=True)
    learned = jnp.where(is_best, imitate(k_reseed, best, n_learn), learned)
    new = jnp.concatenate(
        [
            learned,
            imitate(k_imitate, best, n_imitate, antithetic=pairs),
            styles.self_study(k_self, best, n_self, state.layer_sizes),
        ]
    )
    return styles.clamp(new, best, state.layer_sizes, cfg.clip)


def test_agent(state: ISLState, theta: jax.Array, fitness: jax.Array, cfg: ISLConfig) -> jax.Array:
    """The agent a generation tests for the archive: its fittest by training fitness."""
    return theta[jnp.argmax(sanitize(fitness))]


def ask(key, state: ISLState, cfg: ISLConfig, follow: jax.Array | None = None,
        pairs: bool = False) -> tuple[jax.Array, ISLState]:
    """The next population ``theta: [P, D]``: initial sampling, then the style phase, whose styles follow
    ``follow`` (default: the ``leader``); ``pairs``: the imitators in antithetic pairs about it."""
    follow = leader(state, cfg) if follow is None else follow
    theta = jax.lax.cond(
        state.generation < cfg.init_generations,
        lambda k, s: _sample_initial(k, s, cfg),
        lambda k, s: _styles(k, s, cfg, follow, pairs),
        key,
        state,
    )
    return theta, state


def best_style(index: jax.Array, generation: jax.Array, cfg: ISLConfig) -> jax.Array:
    """Which style produced agent ``index`` in ``generation`` (STYLE_* codes)."""
    n_learn, n_imitate, _ = cfg.split
    style = jnp.where(
        index < n_learn,
        STYLE_LEARN,
        jnp.where(index < n_learn + n_imitate, STYLE_IMITATE, STYLE_SELF_STUDY),
    )
    return jnp.where(generation < cfg.init_generations, STYLE_INIT, style).astype(jnp.int32)


def tell(
    state: ISLState,
    theta: jax.Array,
    fitness: jax.Array,
    steps: jax.Array,
    test_fitness: jax.Array,
    test_steps: jax.Array,
    cfg: ISLConfig,
    retest_fitness: jax.Array | None = None,
    retest_steps: jax.Array | None = None,
    context=None,
    tested: jax.Array | None = None,
) -> tuple[ISLState, dict]:
    """Record an evaluated generation. ``test_fitness: [T]`` are the test returns of the
    generation's best (``argmax(sanitize(fitness))``); their mean goes into the archive.
    With ``cfg.test_overlap`` they are the test returns of ``state.pending`` instead, the last
    generation's best (ignored in the first generation, when there is none).
    With ``cfg.retest``, ``retest_fitness: [T]`` are fresh test returns of the archive's best
    (ignored while the archive is empty). ``context``: stored beside the tested agent (and the
    re-tested best); default: the archive's own (``{}``). ``tested``: the agent the test returns
    scored where it is not the generation's best (the hybrid's ``test_agent``, ``cfg.test_centre``)."""
    clean = sanitize(fitness)
    index = jnp.argmax(clean)
    finite = jnp.isfinite(fitness)
    if cfg.test_overlap:
        tested, valid = state.pending, state.has_pending
    else:
        tested, valid = (theta[index] if tested is None else tested), jnp.ones((), bool)
    archive, mean_test, tests = archives.record(
        state.archive, tested, valid, test_fitness, test_steps, cfg, retest_fitness, retest_steps, context)
    train = jnp.sum(steps).astype(jnp.int32)
    metrics = {
        "generation": state.generation,
        "env_steps": state.env_steps + train + tests,
        "train_steps": state.train_steps + train,
        "gen_best": clean[index],
        "mean_fitness": jnp.sum(jnp.where(finite, fitness, 0.0)) / jnp.maximum(finite.sum(), 1),
        "test_fitness": mean_test,
        "best_test_fitness": archive.best_test_fitness,
        "alpha": alpha(state, cfg),
        "best_style": best_style(index, state.generation, cfg),
        "nan_count": jnp.sum(~finite).astype(jnp.int32),
    }
    new_state = state.replace(
        theta=theta,
        fitness=fitness,
        archive=archive,
        generation=state.generation + 1,
        env_steps=metrics["env_steps"],
        train_steps=metrics["train_steps"],
        pending=theta[index],
        has_pending=jnp.ones((), bool),
    )
    return new_state, metrics
