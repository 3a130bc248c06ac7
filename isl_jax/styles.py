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
