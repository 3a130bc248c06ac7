"""Shared test setup: CPU only, JAX's persistent compilation cache, compiled envs shared."""

import functools
import os

os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("MUJOCO_GL", "egl")  # as envs sets it: mujoco (imported below, before envs) reads it on import
os.environ.setdefault(
    "JAX_COMPILATION_CACHE_DIR", os.path.expanduser("~/.cache/isl_jax/jax_compilation_cache")
)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0")
# Most of the suite's time is XLA compiling programs that then run for a few steps: at backend
# optimisation level 0 the trainer's program compiles ~2.5x faster (toy env: 3.7 s instead of
# 9.7 s). Only float rounding changes, and every comparison in the suite is between runs made
# under the same flags (subprocesses inherit them: add to XLA_FLAGS, never replace it) or within
# a tolerance. A user's own XLA_FLAGS that set the level win.
if "--xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --xla_backend_optimization_level=0".strip()

# MJX prints "Failed to import warp" lines the first time a process imports it; imported here (mjx),
# they never land in a test's captured output, whichever test a run starts with.
import jax  # noqa: E402
import pytest  # noqa: E402
from mujoco import mjx  # noqa: E402, F401

import envs  # noqa: E402
from isl_jax import rollout  # noqa: E402

T_SHORT = 50


@functools.cache
def make_env(name: str):
    """One env object per name for the whole session, so jit caches are shared."""
    return envs.make(name)


@functools.cache
def compiled_evaluate(name: str, episode_length: int = T_SHORT, deterministic: bool = False,
                      chunk_size=None, exit_check=None, unroll=1):
    """A jitted ``evaluate`` for one env and rollout shape, compiled once per session."""
    env = make_env(name)
    cfg = rollout.RolloutConfig(
        episode_length=episode_length, deterministic=deterministic, chunk_size=chunk_size,
        exit_check=exit_check, unroll=unroll,
    )
    return jax.jit(rollout.fitness_fn(env, cfg)), rollout.policy_for(env, cfg), env


@pytest.fixture(scope="session")
def evaluator():
    return compiled_evaluate


# Test files by their cold-cache cost on the 2-core CPU, most expensive first
# (benchmarks/results/test-suite-cpu.txt). `--dist loadfile` hands files to the workers in
# collection order; longest first lets the two workers finish together instead of one running
# a long file alone at the end. Files not named here follow, in their usual order.
COSTLIEST_FIRST = ("test_cli.py", "test_envs.py", "test_cli_more.py", "test_table1.py", "test_ur3.py",
                   "test_shaping.py", "test_train.py", "test_isl.py", "test_benchmarks.py", "test_sharding.py",
                   "test_cli_settings.py")


def pytest_configure(config):
    if hasattr(config.option, "loadscopereorder"):  # xdist's default orders files by test count
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(COSTLIEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: in-file order kept
