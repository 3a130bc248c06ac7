"""Running mean and variance of observations, merged in parallel (Chan et al.'s Welford merge).

An ``ObsStats`` holds ``count`` (a float32 scalar), ``mean: [O]`` and ``m2: [O]`` (the sum of
squared deviations from the mean). Episodes return their own moments (``episode_moments``) and
the trainer merges every agent's into the running statistics once per generation, so the
result does not depend on how the agents are split into chunks or over devices: the merge is
the exact pooled mean and variance, up to float rounding.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

# Normalised observations are clipped to this many standard deviations (as ARS and brax do).
CLIP = 5.0
EPS = 1e-6


@struct.dataclass
class ObsStats:
    count: jax.Array
    mean: jax.Array
    m2: jax.Array

    @property
    def var(self) -> jax.Array:
        return self.m2 / jnp.maximum(self.count, 1.0)


def init(size: int) -> ObsStats:
    """No observations yet: normalising with it is the identity (mean 0, variance 1)."""
    return ObsStats(count=jnp.zeros(()), mean=jnp.zeros((size,)), m2=jnp.zeros((size,)))


def merge(a: ObsStats, b: ObsStats) -> ObsStats:
    """The statistics of the union of two sets of observations."""
    count = a.count + b.count
    safe = jnp.maximum(count, 1.0)
    delta = b.mean - a.mean
    mean = a.mean + delta * (b.count / safe)
    m2 = a.m2 + b.m2 + delta**2 * (a.count * b.count / safe)
    return ObsStats(count=count, mean=mean, m2=m2)


def merge_batch(stats: ObsStats) -> ObsStats:
    """Pool a batch of statistics (leading axis ``[N]``) into one."""
    count = jnp.sum(stats.count)
    safe = jnp.maximum(count, 1.0)
    mean = jnp.sum(stats.count[:, None] * stats.mean, axis=0) / safe
    m2 = jnp.sum(stats.m2, axis=0) + jnp.sum(stats.count[:, None] * (stats.mean - mean) ** 2, axis=0)
    return ObsStats(count=count, mean=mean, m2=m2)


def update(stats: ObsStats, batch: ObsStats) -> ObsStats:
    """``stats`` merged with every entry of ``batch`` (leading axis ``[N]``)."""
    return merge(stats, merge_batch(batch))


def normalize(obs: jax.Array, stats: ObsStats | None) -> jax.Array:
    """``(obs - mean) / std``, clipped to +-CLIP; the identity while no observation was seen."""
    if stats is None:
        return obs
    normed = jnp.clip((obs - stats.mean) / jnp.sqrt(stats.var + EPS), -CLIP, CLIP)
    return jnp.where(stats.count > 0, normed, obs)


# --- one episode's moments, accumulated step by step around a fixed shift ---------------------


def moments_init(size: int):
    """(count, sum of (obs - shift), sum of (obs - shift)^2) for one episode."""
    return jnp.zeros(()), jnp.zeros((size,)), jnp.zeros((size,))


def moments_add(moments, obs: jax.Array, shift: jax.Array, weight: jax.Array):
    """Add ``obs`` with ``weight`` (0: not counted). A step not counted, or one whose observation is
    not finite (an env stepped on past its end may diverge), adds exactly nothing: 0 x NaN would
    make the running statistics, and every later normalised observation, NaN."""
    count, s1, s2 = moments
    use = (weight > 0) & jnp.all(jnp.isfinite(obs))
    weight = jnp.where(use, weight, 0.0)
    d = jnp.where(use, obs - shift, 0.0)
    return count + weight, s1 + weight * d, s2 + weight * d * d


def moments_stats(moments, shift: jax.Array) -> ObsStats:
    """An episode's ObsStats from its shifted sums (shifting by the running mean keeps the
    float32 sums small, so the variance does not cancel)."""
    count, s1, s2 = moments
    safe = jnp.maximum(count, 1.0)
    mean_d = s1 / safe
    m2 = jnp.maximum(s2 - count * mean_d**2, 0.0)
    return ObsStats(count=count, mean=shift + mean_d, m2=m2)
