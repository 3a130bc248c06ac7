"""A 64-bit step count held as two uint32 halves, so a budget past 2^31 env steps (P = 65,536 at
1,000-step episodes passes it in 33 generations) works without turning on JAX's x64 mode.
brax keeps its step counter the same way (``brax/training/types.py``, ``UInt64``).

Inside jit: ``count + n`` (n: one generation's steps, non-negative and below 2^32), comparisons
with a Python int or another count, ``to_float()`` for ratios. On the host: ``int(count)`` and
``np.asarray(count)`` (uint64) once the halves are concrete.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

_HALF = 2**32


@struct.dataclass
class Count:
    hi: jax.Array  # uint32: the count // 2^32
    lo: jax.Array  # uint32: the count % 2^32

    @classmethod
    def zeros(cls, shape=()) -> Count:
        return cls(hi=jnp.zeros(shape, jnp.uint32), lo=jnp.zeros(shape, jnp.uint32))

    @classmethod
    def of(cls, value) -> Count:
        """A count from a non-negative integer (a Python int, or an array of them)."""
        value = np.asarray(value, np.uint64)
        return cls(hi=jnp.asarray(value >> 32, jnp.uint32), lo=jnp.asarray(value & (_HALF - 1), jnp.uint32))

    def __add__(self, n) -> Count:
        n = jnp.asarray(n).astype(jnp.uint32)
        lo = self.lo + n  # wraps modulo 2^32; the carry is the wrap
        return Count(hi=self.hi + (lo < self.lo).astype(jnp.uint32), lo=lo)

    def __sub__(self, other: Count) -> jax.Array:
        """The difference as int32, for counts less than 2^31 apart (one generation's steps)."""
        return (self.lo - other.lo).astype(jnp.int32)

    def __getitem__(self, index) -> Count:
        return Count(hi=self.hi[index], lo=self.lo[index])

    def to_float(self) -> jax.Array:
        return self.hi.astype(jnp.float32) * float(_HALF) + self.lo.astype(jnp.float32)

    def _halves(self, other):
        if isinstance(other, Count):
            return other.hi, other.lo
        hi, lo = divmod(int(other), _HALF)
        return jnp.uint32(hi), jnp.uint32(lo)

    def __lt__(self, other) -> jax.Array:
        hi, lo = self._halves(other)
        return (self.hi < hi) | ((self.hi == hi) & (self.lo < lo))

    def __ge__(self, other) -> jax.Array:
        return ~(self < other)

    def __gt__(self, other) -> jax.Array:
        hi, lo = self._halves(other)
        return (self.hi > hi) | ((self.hi == hi) & (self.lo > lo))

    def __array__(self, dtype=None, copy=None):
        value = np.asarray((np.asarray(self.hi, np.uint64) << np.uint64(32)) | np.asarray(self.lo, np.uint64))
        return value if dtype is None else value.astype(dtype)

    def __int__(self) -> int:
        return int(np.asarray(self))
