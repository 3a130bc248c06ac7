"""One generation of a search strategy with the archive layer: the strategy's ``ask``, every agent evaluated, the
agent it names (``test_agent``) tested for the archive (with re-tests and paired tests: ``isl_jax.archive``), its
``tell``. The strategy is ISL's own (``isl_jax.isl``: Algorithms 1-3) or, with ``cfg.centre_step > 0``, the
hybrid (``isl_jax.hybrid``: ISL's styles following a centre that ARS's update moves). ``init / step / evolve``
are pure and jittable (``cfg`` static)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import hybrid, isl
from isl_jax.config import ISLConfig
from isl_jax.isl import FitnessFn, ISLState


def of(cfg: ISLConfig):
    """The strategy module ``cfg`` runs: ``hybrid`` with a centre step, else ``isl``."""
    return hybrid if cfg.centre_step else isl


def init(key, template, cfg: ISLConfig, context=None) -> ISLState:
    """A fresh state of ``cfg``'s strategy (``isl.init``'s arguments)."""
    return of(cfg).init(key, template, cfg, context)


def ask(key, state: ISLState, cfg: ISLConfig) -> tuple[jax.Array, ISLState]:
    """The next population ``theta: [P, D]`` of ``cfg``'s strategy."""
    return of(cfg).ask(key, state, cfg)


def tell(state: ISLState, theta: jax.Array, fitness: jax.Array, steps: jax.Array, test_fitness: jax.Array,
         test_steps: jax.Array, cfg: ISLConfig, **tests) -> tuple[ISLState, dict]:
    """Record an evaluated generation with ``cfg``'s strategy (``isl.tell``'s arguments)."""
    return of(cfg).tell(state, theta, fitness, steps, test_fitness, test_steps, cfg, **tests)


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
    strategy = of(cfg)
    theta, state = strategy.ask(k_ask, state, cfg)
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
        best = strategy.test_agent(state, theta, fitness, cfg)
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
    state, metrics = strategy.tell(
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
