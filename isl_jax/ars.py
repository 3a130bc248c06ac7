"""ARS (Mania et al. 2018, V2-t) as pure ``init / ask / tell``: ``N`` antithetic directions ``mean ± nu delta``,
and the mean moved by ``alpha / (b sigma_R) sum_top (r+ - r-) delta`` (the ``b`` pairs with the highest
``max(r+, r-)``; ``sigma_R`` the std of their returns). Its estimate, ``direction``, is also what moves the
hybrid's centre (``isl_jax.hybrid``: ISL's imitators as the pairs, ARS's update as the centre's step).
Fitness is maximised; every function is jittable and vmappable over seeds."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class ARSState:
    """The search mean ``[D]`` and the generation count."""

    mean: jax.Array
    generation: jax.Array


def init(mean: jax.Array) -> ARSState:
    """A state at ``mean`` (ARS starts from zeros)."""
    return ARSState(mean=jnp.asarray(mean), generation=jnp.zeros((), jnp.int32))


def ask(key, state: ARSState, directions: int, noise: float) -> jax.Array:
    """``[2N, D]``: ``mean + noise * delta_i`` in row ``i`` and ``mean - noise * delta_i`` in row ``i + N``,
    ``delta_i ~ N(0, I)``."""
    delta = jax.random.normal(key, (directions, state.mean.shape[-1]), state.mean.dtype)
    return jnp.concatenate([state.mean + noise * delta, state.mean - noise * delta])


def move(point: jax.Array, theta: jax.Array, fitness: jax.Array, step, top: int = 0,
         spread: str = "all") -> jax.Array:
    """``point + step * direction(theta, fitness, top, spread)``."""
    return point + step * direction(theta, fitness, top, spread)


def tell(state: ARSState, theta: jax.Array, fitness: jax.Array, step_size: float, noise: float,
         top: int = 0) -> ARSState:
    """ARS V2-t's update from the returns ``fitness: [2N]`` of ``ask``'s rows: the mean moves by
    ``step_size / (b sigma_R) sum (r+ - r-) delta`` (``direction`` measures it per unit of ``noise``)."""
    return ARSState(mean=move(state.mean, theta, fitness, step_size / noise, top), generation=state.generation + 1)


def direction(theta: jax.Array, fitness: jax.Array, top: int = 0, spread: str = "all") -> jax.Array:
    """The ascent direction that antithetic pairs measure (ARS's estimate, Mania et al. 2018):
    ``sum_i (f+_i - f-_i) (theta+_i - theta-_i) / 2 / (m * std(f))`` over the ``m`` pairs of
    ``theta: [2m, D]`` (rows ``i`` and ``i + m`` a pair, as ``ask`` and ``styles.imitate(antithetic=True)``
    draw them) with fitness ``f: [2m]``. A pair with a non-finite fitness counts zero; all equal: zero.
    ``top > 0``: only the ``top`` pairs with the highest ``max(f+, f-)`` count (ARS's b), the sum
    divided by ``top`` and the std taken over theirs. ``spread="pairs"``: the std about each pair's own
    mean instead, ``sqrt(mean_i ((f+_i - f-_i) / 2)^2)`` over the counted pairs, which leaves out how the
    pairs' start states differ. ``spread="ranks"``: the counted agents' fitnesses replaced by their centred
    ranks in [-0.5, 0.5] (ties share their mean rank; OpenES's shaping), then as ``"all"``: a pair whose
    agent falls counts as much as one whose agent runs a little faster, not the whole step."""
    m = theta.shape[0] // 2
    finite = jnp.isfinite(fitness)
    ok = finite[:m] & finite[m:]
    count = m
    if top:
        best_of_pair = jnp.where(ok, jnp.maximum(fitness[:m], fitness[m:]), -jnp.inf)
        ok = ok & jnp.zeros((m,), bool).at[jnp.argsort(-best_of_pair, stable=True)[:top]].set(True)
        count = top
    f = jnp.where(finite, fitness, 0.0)
    if spread == "ranks":
        f = centred_ranks(f, jnp.concatenate([ok, ok]))
    diff = jnp.where(ok, f[:m] - f[m:], 0.0)
    if spread == "pairs":
        std = jnp.sqrt(jnp.sum(jnp.square(diff / 2)) / jnp.maximum(jnp.sum(ok), 1))
    else:
        std = jnp.std(f, where=jnp.concatenate([ok, ok]))  # NaN with no finite pair: then zero below
    half = (theta[:m] - theta[m:]) / 2
    return jnp.where(std > 0, diff @ half / (count * jnp.maximum(std, 1e-12)), 0.0)


def centred_ranks(f: jax.Array, valid: jax.Array) -> jax.Array:
    """``f: [n]``'s ranks among its ``valid`` entries, scaled to [-0.5, 0.5] (ties share their mean rank;
    one valid entry: 0); invalid entries 0."""
    below = jnp.sum(valid[None, :] & (f[None, :] < f[:, None]), axis=1)
    tied = jnp.sum(valid[None, :] & (f[None, :] == f[:, None]), axis=1)
    n = jnp.sum(valid)
    rank = below + (tied - 1) / 2  # 0 .. n - 1
    return jnp.where(valid, rank / jnp.maximum(n - 1, 1) - 0.5 * (n > 1), 0.0)
