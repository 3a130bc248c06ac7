"""Flat parameter vectors and their per-layer segment table.

A parameter pytree is flattened once (``ravel_pytree``) to ``[D]``; every leaf is one "layer"
in the sense of the paper (Alg. 3 bounds, Eq. 12 moments). Per-layer statistics are computed
with ``jax.ops.segment_*`` over a static segment-id table, never with a Python loop.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """How a flat ``[D]`` vector maps back to a pytree: leaf sizes and the unravel function."""

    layer_sizes: tuple
    unravel: Callable = dataclasses.field(compare=False, hash=False, repr=False)

    @property
    def dim(self) -> int:
        return sum(self.layer_sizes)


def flatten(params) -> tuple[jax.Array, ParamSpec]:
    """Flatten a parameter pytree to ``[D]`` and return its spec (leaf sizes + unravel)."""
    flat, unravel = ravel_pytree(params)
    sizes = tuple(int(np.size(leaf)) for leaf in jax.tree_util.tree_leaves(params))
    return flat, ParamSpec(layer_sizes=sizes, unravel=unravel)


def segment_ids(layer_sizes: tuple) -> np.ndarray:
    """Static ``[D]`` int table: the layer index of every flat element."""
    return np.repeat(np.arange(len(layer_sizes), dtype=np.int32), layer_sizes)


def layer_min_max(flat: jax.Array, layer_sizes: tuple) -> tuple[jax.Array, jax.Array]:
    """Per-layer min and max of ``flat: [D]``, broadcast back to ``[D]``."""
    ids = segment_ids(layer_sizes)
    n = len(layer_sizes)
    lo = jax.ops.segment_min(flat, ids, num_segments=n, indices_are_sorted=True)
    hi = jax.ops.segment_max(flat, ids, num_segments=n, indices_are_sorted=True)
    return lo[ids], hi[ids]


def layer_mean_var(flat: jax.Array, layer_sizes: tuple) -> tuple[jax.Array, jax.Array]:
    """Per-layer mean and (population) variance of ``flat: [D]``, broadcast back to ``[D]``."""
    ids = segment_ids(layer_sizes)
    n = len(layer_sizes)
    counts = jnp.asarray(layer_sizes, flat.dtype)
    mean = jax.ops.segment_sum(flat, ids, num_segments=n, indices_are_sorted=True) / counts
    centred = flat - mean[ids]
    var = jax.ops.segment_sum(centred**2, ids, num_segments=n, indices_are_sorted=True) / counts
    return mean[ids], var[ids]


def layer_rms(flat: jax.Array, layer_sizes: tuple) -> jax.Array:
    """Per-layer root mean square of ``flat: [D]``, broadcast back to ``[D]``."""
    mean, var = layer_mean_var(flat, layer_sizes)
    return jnp.sqrt(mean**2 + var)
