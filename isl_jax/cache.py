"""JAX's persistent compilation cache, on by default for the CLI: a second run of the same
program shape loads its executable instead of compiling it again (MJX programs take 10-60 s)."""

from __future__ import annotations

import os
from pathlib import Path


def default_dir() -> Path:
    """``$JAX_COMPILATION_CACHE_DIR``, else ``$XDG_CACHE_HOME/isl_jax/jax_compilation_cache``
    (``~/.cache/...`` when XDG_CACHE_HOME is unset)."""
    if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return Path(os.environ["JAX_COMPILATION_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "isl_jax" / "jax_compilation_cache"


def enable(path: Path | None = None, min_compile_secs: float = 1.0) -> Path:
    """Turn the cache on for programs that take at least ``min_compile_secs`` to compile."""
    import jax

    path = Path(path or default_dir()).expanduser()
    path.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", min_compile_secs)
    return path


def disable():
    import jax

    jax.config.update("jax_enable_compilation_cache", False)
