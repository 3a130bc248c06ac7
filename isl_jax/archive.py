"""The archive (the paper's storage space R): the top-k agents by test score, best first, and how a
generation's tests enter it: the tested agent's test episodes, re-tests of the best entry, paired tests (a
newcomer scored by its difference from the re-tested best on the same start states). A layer of its own
under ``isl``: any strategy that tests an agent a generation can keep one."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from isl_jax.config import ISLConfig
from isl_jax.styles import sanitize


@struct.dataclass
class Archive:
    """The storage space R: the top-k agents by test fitness, best first. ``theta: [k, D]``.

    ``test_count: [k]`` is how many test episodes an entry's score averages (more than
    ``test_episodes`` once ``ISLConfig.retest`` has re-tested it). ``context`` is whatever else the
    fitness of an entry was measured with (a pytree of ``[k, ...]`` leaves, e.g. observation
    statistics; ``{}`` when the fitness depends on theta alone)."""

    theta: jax.Array
    test_fitness: jax.Array
    test_count: jax.Array
    context: object = struct.field(default_factory=dict)

    @property
    def best(self) -> jax.Array:
        return self.theta[0]

    @property
    def best_test_fitness(self) -> jax.Array:
        return self.test_fitness[0]


def empty(k: int, dim: int, context=None) -> Archive:
    """An archive of ``k`` empty entries (score -inf) of ``dim`` parameters; ``context``: an example of what
    is stored beside each entry."""
    return Archive(
        theta=jnp.zeros((k, dim)),
        test_fitness=jnp.full((k,), -jnp.inf, jnp.float32),
        test_count=jnp.zeros((k,), jnp.float32),
        context=jax.tree.map(lambda x: jnp.broadcast_to(jnp.asarray(x), (k, *jnp.shape(x))), context or {}),
    )


def _sorted(archive: Archive, order: jax.Array) -> Archive:
    return jax.tree.map(lambda x: x[order], archive)


def push(archive: Archive, theta: jax.Array, test_fitness: jax.Array, count, context) -> Archive:
    """Insert an entry and keep the top-k; a non-finite entry is never kept."""
    entry = Archive(
        theta=theta,
        test_fitness=sanitize(test_fitness),
        test_count=jnp.asarray(count, jnp.float32),
        context=context,
    )
    both = jax.tree.map(lambda a, e: jnp.concatenate([a, jnp.asarray(e, a.dtype)[None]]), archive, entry)
    k = archive.test_fitness.shape[0]
    # Stable descending order: on ties the older entry stays first.
    return _sorted(both, jnp.argsort(-both.test_fitness, stable=True)[:k])


def retest(archive: Archive, retest_fitness: jax.Array, context, paired: bool = False) -> tuple[Archive, jax.Array]:
    """Fold fresh test episodes of the best entry into its score (the mean of all its test
    episodes), give it the context they ran with, and re-sort. ``paired``: every other entry's
    score moves with the best's (their order relative to it was set by paired comparisons).
    Returns the archive and the re-tested entry's new score."""
    n = retest_fitness.shape[0]
    count = archive.test_count[0]
    score = (archive.test_fitness[0] * count + jnp.sum(sanitize(retest_fitness))) / (count + n)
    score = jnp.where(jnp.isfinite(score), score, -jnp.inf)
    scores = archive.test_fitness.at[0].set(score)
    if paired:
        shift = score - archive.test_fitness[0]
        scores = jnp.where(jnp.isfinite(score), archive.test_fitness + shift, scores)
    updated = archive.replace(
        test_fitness=scores,
        test_count=archive.test_count.at[0].add(n),
        context=jax.tree.map(lambda a, c: a.at[0].set(c), archive.context, context),
    )
    return _sorted(updated, jnp.argsort(-updated.test_fitness, stable=True)), score


def record(archive: Archive, tested, valid, test_fitness, test_steps, cfg: ISLConfig, retest_fitness=None,
           retest_steps=None, context=None) -> tuple[Archive, jax.Array, jax.Array]:
    """A generation's tests into the archive: ``tested`` scored by ``test_fitness: [T]`` (where ``valid``);
    with ``cfg.retest`` the best entry re-tested first (``retest_fitness: [T]``, ignored while the archive is
    empty), and with ``cfg.paired_tests`` the newcomer scored by its difference from the re-tested best on the
    same start states. ``context``: stored beside it (default: the archive's own). Returns the archive, the
    newcomer's score and the test episodes' steps."""
    if context is None:
        context = jax.tree.map(lambda x: x[0], archive.context)
    tests = jnp.where(valid, jnp.sum(test_steps), 0).astype(jnp.int32)
    if cfg.retest:
        has_best = jnp.isfinite(archive.best_test_fitness)
        retested, retested_score = retest(archive, retest_fitness, context, cfg.paired_tests and cfg.paired_shift)
        archive = jax.tree.map(lambda new, old: jnp.where(has_best, new, old), retested, archive)
        tests = tests + jnp.where(has_best, jnp.sum(retest_steps), 0).astype(jnp.int32)
    mean_test = jnp.where(valid, jnp.mean(test_fitness), -jnp.inf)
    if cfg.paired_tests:
        # The newcomer's score: the (re-tested) best's plus their mean difference on the same
        # start states; its own mean where there is nothing finite to pair with.
        # The re-tested entry's score: with the shift it is still the top one (every entry moved with
        # it); without, the re-sort may have put another entry above it.
        against = archive.best_test_fitness if cfg.paired_shift else retested_score
        paired = against + jnp.mean(sanitize(test_fitness) - retest_fitness)
        pairable = has_best & jnp.all(jnp.isfinite(retest_fitness))  # then the re-tested score is finite too
        mean_test = jnp.where(valid & pairable, paired, mean_test)
    return push(archive, tested, mean_test, test_fitness.shape[0], context), mean_test, tests
