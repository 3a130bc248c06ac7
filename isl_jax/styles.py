"""The three ISL styles and the clamp (paper Alg. 3, Eqs. 8-12): pure functions on arrays.

Shapes: ``theta: [n, D]`` a group of agents, ``best: [D]`` the archive's best agent,
``layer_sizes`` the static per-leaf segment table of ``isl_jax.params``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from isl_jax import params
from isl_jax.levy import levy


def sanitize(fitness: jax.Array) -> jax.Array:
    """Map NaN and +/-inf fitness to -inf, so a non-finite agent is never selected as best."""
    return jnp.where(jnp.isfinite(fitness), fitness, -jnp.inf)


def learn(key, theta: jax.Array, best: jax.Array, alpha, beta: float = 1.5) -> jax.Array:
    """Learning style, Eqs. 8-9: ``theta + alpha * levy * (theta - best)``, elementwise."""
    step = levy(key, theta.shape, beta, theta.dtype)
    return theta + alpha * step * (theta - best)


def imitate(
    key, best: jax.Array, n: int, low: float = -1.0, high: float = 1.0, p_full: float = 0.5,
    scale: jax.Array | None = None, antithetic: bool = False,
) -> jax.Array:
    """Imitation style, Eq. 11: ``n`` agents ``best * (1 + U(a, b))``.

    With probability ``p_full`` every element is perturbed; otherwise only a random contiguous
    index range ``[ind1, ind2]`` is, and the rest is a copy of best. Returns ``[n, D]``.
    ``scale: [D]`` makes the change additive, ``best + U(a, b) * scale``: an element may then
    change sign, which Eq. 11's relative change never allows for ``a >= -1``.
    ``scale`` may be a scalar (1: ``best + U(a, b)``, the same size everywhere).
    ``antithetic`` (``n`` even): ``n / 2`` draws, then the same draws mirrored about best (noise
    ``-u`` for ``u``, the same range mask): rows ``i`` and ``i + n / 2`` are a pair.
    """
    dim = best.shape[-1]
    draws = n // 2 if antithetic else n
    k_full, k_idx, k_noise = jax.random.split(key, 3)
    full = jax.random.uniform(k_full, (draws, 1)) < p_full
    ends = jax.random.randint(k_idx, (draws, 2), 0, dim)
    ind1, ind2 = ends.min(axis=1, keepdims=True), ends.max(axis=1, keepdims=True)
    idx = jnp.arange(dim)
    mask = full | ((idx >= ind1) & (idx <= ind2))
    noise = jax.random.uniform(k_noise, (draws, dim), best.dtype, low, high)
    if antithetic:
        mask, noise = jnp.concatenate([mask, mask]), jnp.concatenate([noise, -noise])
    changed = best * (1 + noise) if scale is None else best + noise * scale
    return jnp.where(mask, changed, best)


def pair_direction(theta: jax.Array, fitness: jax.Array, top: int = 0, spread: str = "all") -> jax.Array:
    """The ascent direction that antithetic pairs measure (ARS's update, Mania et al. 2018):
    ``sum_i (f+_i - f-_i) (theta+_i - theta-_i) / 2 / (m * std(f))`` over the ``m`` pairs of
    ``theta: [2m, D]`` (rows ``i`` and ``i + m`` a pair, as ``imitate(antithetic=True)`` draws
    them) with fitness ``f: [2m]``. A pair with a non-finite fitness counts zero; all equal: zero.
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


def self_study(key, best: jax.Array, n: int, layer_sizes: tuple) -> jax.Array:
    """Self-study style, Eq. 12: each layer drawn from N(mean, var) of best's layer. ``[n, D]``."""
    mean, var = params.layer_mean_var(best, layer_sizes)
    return mean + jnp.sqrt(var) * jax.random.normal(key, (n, best.shape[-1]), best.dtype)


def clamp_bounds(best: jax.Array, layer_sizes: tuple, clip: float = 1.5):
    """Per-layer clamp bounds from best's layer min ``Lb`` and max ``Ub`` (Alg. 3 lines 2, 10).

    The paper clamps to ``[1.5 Lb, 1.5 Ub]``, which assumes ``Lb < 0 < Ub`` (true for any
    normally initialised layer). We widen each bound away from best by ``(clip - 1) * |bound|``:
    identical to the paper when ``Lb < 0 < Ub``, and it still contains best when a layer is all
    positive or all negative (where ``1.5 Lb > Lb`` would exclude best itself).
    """
    lb, ub = params.layer_min_max(best, layer_sizes)
    widen = clip - 1.0
    return lb - widen * jnp.abs(lb), ub + widen * jnp.abs(ub)


def clamp(theta: jax.Array, best: jax.Array, layer_sizes: tuple, clip: float = 1.5) -> jax.Array:
    """Clamp every agent of ``theta: [n, D]`` to best's widened per-layer bounds."""
    lo, hi = clamp_bounds(best, layer_sizes, clip)
    return jnp.clip(theta, jnp.minimum(lo, hi), jnp.maximum(lo, hi))
