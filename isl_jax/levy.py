"""Levy-flight steps by Mantegna's algorithm (paper Eqs. 5-6) and the step-size schedule (Eq. 10)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp


def mantegna_sigma(beta: float) -> float:
    """sigma_u of Eq. 6 (sigma_v = 1)."""
    num = math.gamma(1 + beta) * math.sin(math.pi * beta / 2)
    den = math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2)
    return (num / den) ** (1 / beta)


def levy(key: jax.Array, shape, beta: float = 1.5, dtype=jnp.float32) -> jax.Array:
    """Levy-stable steps ``u / |v|^(1/beta)`` with u ~ N(0, sigma_u^2), v ~ N(0, 1) (Eq. 5).

    Eq. 9 of the paper prints ``|v|^(-beta)``; that is a typo for Mantegna's ``|v|^(1/beta)``,
    which Eq. 5 states and which gives the Levy tail of index beta.
    """
    ku, kv = jax.random.split(key)
    u = mantegna_sigma(beta) * jax.random.normal(ku, shape, dtype)
    v = jax.random.normal(kv, shape, dtype)
    return u / jnp.abs(v) ** (1.0 / beta)


def alpha_schedule(progress, alpha_min: float, alpha_max: float, schedule: str = "cos_p2"):
    """Step size alpha of Eq. 10 at ``progress = env_steps / max_env_steps`` (clipped to [0, 1]).

    The printed formula is ambiguous about where the square goes. The text says alpha decays
    slowly early and rapidly late, which ``"cos_p2"``: cos(pi/2 * p^2) does (the default);
    ``"cos2"``: cos(pi/2 * p)^2 is the other reading.
    """
    p = jnp.clip(jnp.asarray(progress, jnp.float32), 0.0, 1.0)
    if schedule == "cos_p2":
        s = jnp.cos(jnp.pi / 2 * p**2)
    elif schedule == "cos2":
        s = jnp.cos(jnp.pi / 2 * p) ** 2
    else:
        raise ValueError(f"unknown alpha schedule {schedule!r}; use 'cos_p2' or 'cos2'")
    # cos(pi/2) is 6e-17, not 0, in float32 arithmetic: clamp so alpha(1) is exactly alpha_min.
    s = jnp.clip(s, 0.0, 1.0)
    return alpha_min + (alpha_max - alpha_min) * jnp.where(p >= 1.0, 0.0, s)
