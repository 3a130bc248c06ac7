"""XLA settings this package needs, applied on import, before JAX starts its CPU backend.

``--xla_cpu_use_fusion_emitters=false``: XLA's newer CPU fusion emitters compile MJX's body-tree
kinematics of a deep chain into code about 25x slower than the loop emitters (UR3: 28 vs 470 env
steps/s at P = 10 on a 2-core CPU; hopper 3,903 vs 5,702; ``benchmarks/ur3_speed.py`` as of ef080a0). The flag
only selects the emitter, not the arithmetic, and touches CPU code only. A user's own
``XLA_FLAGS`` that name the setting win; set ``ISL_JAX_XLA_DEFAULTS=0`` to leave XLA alone.
XLA aborts the process on a flag it does not know, and jaxlib 0.11 no longer knows this one, so it
is set only for the jaxlib versions that have it (below ``FLAGS_UNTIL``).
Nothing changes once a JAX backend has started (import ``isl_jax`` or ``envs`` first: both apply them).
It lives with the tasks, the bottom layer, because MJX's kinematics are what it is for.
"""

from __future__ import annotations

import os

CPU_FLAGS = ("--xla_cpu_use_fusion_emitters=false",)
FLAGS_UNTIL = (0, 11)  # the first jaxlib whose XLA refuses them


def jaxlib_version() -> tuple:
    """The installed jaxlib's (major, minor), read without importing it (which would start XLA)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return tuple(int(part) for part in version("jaxlib").split(".")[:2])
    except (PackageNotFoundError, ValueError):
        return (0, 0)


def apply(environ=os.environ, jaxlib: tuple | None = None) -> str:
    """Append the flags that ``XLA_FLAGS`` does not already set; returns the new value."""
    flags = environ.get("XLA_FLAGS", "")
    if environ.get("ISL_JAX_XLA_DEFAULTS", "1") == "0":
        return flags
    if (jaxlib or jaxlib_version()) >= FLAGS_UNTIL:
        return flags
    for flag in CPU_FLAGS:
        if flag.split("=")[0] not in flags:
            flags = f"{flags} {flag}".strip()
    environ["XLA_FLAGS"] = flags
    return flags


apply()
