"""Intelligent Social Learning (paper Alg. 1 and 3) as pure ``init / ask / tell / step``.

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
from isl_jax import centre, params, styles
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
    # With ``cfg.centre_step``: the agent the styles follow ``[D]`` (see ``followed``); None otherwise (no leaf,
    # so a state without it has the tree it always had).
    centre: jax.Array | None = None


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
        centre=jnp.zeros((dim,)) if cfg.centre_step else None,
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


def followed(state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Whom the styles follow: the ``leader``, or with ``cfg.centre_step`` the centre from the second
    style generation on (in the first, the leader: where the centre starts)."""
    if cfg.centre_step == 0:
        return leader(state, cfg)
    return jnp.where(state.generation > cfg.init_generations, state.centre, leader(state, cfg))


def _styles(key, state: ISLState, cfg: ISLConfig) -> jax.Array:
    """Alg. 3: learning, imitation and self-study groups from the archive's best, clamped."""
    k_learn, k_imitate, k_self, k_reseed = jax.random.split(key, 4)
    best = followed(state, cfg)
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
    pairs = cfg.pairs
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
    """The agent a generation tests for the archive: its fittest by training fitness, or with
    ``cfg.test_centre`` after a style generation the centre as it moved after it (``centre.after``)."""
    fittest = theta[jnp.argmax(sanitize(fitness))]
    if not cfg.test_centre:
        return fittest
    moved = centre.after(state, theta, fitness, cfg, followed(state, cfg))
    return jnp.where(state.generation >= cfg.init_generations, moved, fittest)


def ask(key, state: ISLState, cfg: ISLConfig) -> tuple[jax.Array, ISLState]:
    """The next population ``theta: [P, D]``: initial sampling, then the style phase."""
    theta = jax.lax.cond(
        state.generation < cfg.init_generations,
        partial(_sample_initial, cfg=cfg),
        partial(_styles, cfg=cfg),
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
    scored where it is not the generation's best (``cfg.test_centre``: see ``test_agent``)."""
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
        centre=centre.after(state, theta, fitness, cfg, followed(state, cfg)),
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


def step(
    key,
    state: ISLState,
    fitness_fn: FitnessFn,
    cfg: ISLConfig,
    test_fn: FitnessFn | None = None,
    has_aux: bool = False,
    context=None,
):
    """One generation: ask, evaluate all P agents, test the generation's best ``test_episodes``
    times (in one batched call of ``test_fn``, default ``fitness_fn``), tell.

    With ``cfg.test_overlap`` the test episodes of the *last* generation's best run in the same
    call as the population: ``fitness_fn(key, theta: [P + T, D], test_mask=[P + T] bool)``
    (``rollout.fitness_fn`` accepts it; masked rows are test episodes), ``test_fn`` unused.
    One sequential rollout per generation instead of two; the archive, and with it the agent
    the styles follow, lags one generation behind, and the last generation's best is never
    tested. With ``cfg.retest`` the archive's best is tested again in the same call as the
    generation's best (T more rows).

    ``has_aux``: ``fitness_fn`` returns ``(fitness, steps, aux)`` (``test_fn`` too, its aux
    ignored) and ``step`` returns ``(state, metrics, aux)`` with the population call's aux.
    ``context`` is stored beside the tested agents in the archive (see ``Archive``)."""
    k_ask, k_eval, k_test = jax.random.split(key, 3)
    theta, state = ask(k_ask, state, cfg)
    pop, tests, dim = theta.shape[0], cfg.test_episodes, theta.shape[1]
    retest_rows = [jnp.broadcast_to(state.archive.best, (tests, dim))] if cfg.retest else []
    if cfg.test_overlap:
        rows = [theta, jnp.broadcast_to(state.pending, (tests, dim)), *retest_rows]
        batch = jnp.concatenate(rows)
        out = fitness_fn(k_eval, batch, test_mask=jnp.arange(batch.shape[0]) >= pop)
        fitness, steps = out[0][:pop], out[1][:pop]
        test_fitness, test_steps = out[0][pop:], out[1][pop:]
    else:
        out = fitness_fn(k_eval, theta)
        fitness, steps = out[0], out[1]
        best = test_agent(state, theta, fitness, cfg)
        test_fn = fitness_fn if test_fn is None else test_fn
        if cfg.paired_tests:
            # One batched call, the key shared by both halves: episode i of the newcomer and of the
            # archive's best meet the same start state.
            pair = jnp.stack([jnp.broadcast_to(best, (tests, dim)), retest_rows[0]])
            test_fitness, test_steps = (
                x.reshape(-1) for x in jax.vmap(lambda rows: test_fn(k_test, rows)[:2])(pair)
            )
        else:
            batch = jnp.concatenate([jnp.broadcast_to(best, (tests, dim)), *retest_rows])
            test_out = test_fn(k_test, batch)
            test_fitness, test_steps = test_out[0], test_out[1]
    retest = {}
    if cfg.retest:
        retest = {"retest_fitness": test_fitness[tests:], "retest_steps": test_steps[tests:]}
    state, metrics = tell(
        state, theta, fitness, steps, test_fitness[:tests], test_steps[:tests], cfg, context=context,
        tested=None if cfg.test_overlap else best, **retest
    )
    return (state, metrics, out[2]) if has_aux else (state, metrics)


def evolve(
    key,
    state: ISLState,
    fitness_fn: FitnessFn,
    cfg: ISLConfig,
    num_generations: int,
    test_fn: FitnessFn | None = None,
) -> tuple[ISLState, dict]:
    """``num_generations`` generations as one ``lax.scan``; metrics are stacked ``[G]``."""

    def body(state, key):
        return step(key, state, fitness_fn, cfg, test_fn)

    return jax.lax.scan(body, state, jax.random.split(key, num_generations))
