"""The population axis over a device mesh, on one host or many (``jax.distributed``).

Agents are split over a 1-D mesh axis ``"agents"`` with ``shard_map``: each device rolls out
its block of agents; ask/tell (a few [P, D] array ops) run replicated, so the best-agent
selection and the archive update are the only steps that see the whole population. Every agent
gets its key from ``split(key, P)`` before padding, so the numbers do not depend on the device
count. A population that does not divide the device count is padded with copies of its last
agent; their results are dropped before ISL sees them.
"""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

AXIS = "agents"


def make_mesh(num_devices: int | None = None) -> Mesh:
    """A 1-D mesh over the first ``num_devices`` devices of all processes (default: all)."""
    devices = jax.devices()
    if num_devices is not None:
        if not 1 <= num_devices <= len(devices):
            raise ValueError(f"--devices must be between 1 and {len(devices)}, got {num_devices}")
        devices = devices[:num_devices]
    return Mesh(np.asarray(devices), (AXIS,))


def padded_size(pop: int, mesh: Mesh) -> int:
    n = mesh.devices.size
    return -(-pop // n) * n


def shard_keys_fn(keys_fn, mesh: Mesh, keys_for=None, with_obs: bool = False):
    """Lift ``f(keys: [n], theta: [n, D], test_mask: [n] | None, obs_stats) -> (returns [n],
    steps [n][, obs [n]])`` to a sharded fitness function ``g(key, theta: [P, D],
    test_mask=None, obs_stats=None)`` of the ``isl.step`` kind, padding P to the mesh size.
    ``keys_for(key, P, test_mask)`` gives the rows' keys (default ``split(key, P)``);
    ``with_obs``: f also returns per-row ObsStats, which g pools over the real rows."""
    from isl_jax import normalizer

    n_out = 3 if with_obs else 2

    def spec(n, obs_stats):
        def local(*args):
            return keys_fn(*args, obs_stats=obs_stats) if with_obs else keys_fn(*args)

        return jax.shard_map(
            local, mesh=mesh, in_specs=(P(AXIS),) * n, out_specs=(P(AXIS),) * n_out, check_vma=False
        )

    def fitness(key, theta, test_mask=None, obs_stats=None):
        pop = theta.shape[0]
        size = padded_size(pop, mesh)
        keys = jax.random.split(key, pop) if keys_for is None else keys_for(key, pop, test_mask)
        args = [keys, theta] + ([] if test_mask is None else [test_mask])
        if size != pop:
            args = [jnp.concatenate([a, jnp.broadcast_to(a[-1], (size - pop, *a.shape[1:]))]) for a in args]
        args[1] = jax.lax.with_sharding_constraint(args[1], NamedSharding(mesh, P(AXIS)))
        out = spec(len(args), obs_stats)(*args)
        returns, steps = out[0][:pop], out[1][:pop]
        if not with_obs:
            return returns, steps
        return returns, steps, normalizer.merge_batch(jax.tree.map(lambda x: x[:pop], out[2]))

    return fitness


def sharded_fitness_fns(env, rollout_cfg, mesh: Mesh):
    """(fitness_fn, test_fn) for ``isl.step`` with the agent axis sharded over ``mesh``."""
    from isl_jax import rollout

    def lift(cfg):
        def keys_fn(keys, theta, test_mask=None, obs_stats=None):
            return rollout.evaluate_keys(keys, theta, env, cfg, test_mask, obs_stats)

        def keys_for(key, n, test_mask):
            return rollout.agent_keys(key, n, cfg, test_mask)

        return shard_keys_fn(keys_fn, mesh, keys_for, with_obs=cfg.normalize_obs)

    return lift(rollout_cfg), lift(rollout.test_cfg(rollout_cfg))


def initialize_distributed(coordinator: str | None, num_processes: int | None, process_id: int | None):
    """``jax.distributed.initialize`` from flags, else from the JAX_COORDINATOR_ADDRESS /
    JAX_NUM_PROCESSES / JAX_PROCESS_ID environment; a no-op when neither is given."""
    coordinator = coordinator or os.environ.get("JAX_COORDINATOR_ADDRESS")
    if not coordinator:
        return False
    num_processes = num_processes or int(os.environ.get("JAX_NUM_PROCESSES", "0")) or None
    if process_id is None and "JAX_PROCESS_ID" in os.environ:
        process_id = int(os.environ["JAX_PROCESS_ID"])
    if num_processes is None or process_id is None:
        raise ValueError("multi-host needs --coordinator, --num-processes and --process-id together")
    # Cross-process collectives for CPU devices (GPUs use NCCL regardless). Set before
    # initialize: asking for the backend first would initialise it too early.
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(coordinator_address=coordinator, num_processes=num_processes, process_id=process_id)
    return True


def is_main_process() -> bool:
    """Process 0 writes logs, checkpoints and plots."""
    return jax.process_index() == 0


def replicated(mesh: Mesh) -> NamedSharding:
    return NamedSharding(mesh, P())


def to_host(x):
    """A NumPy copy of a (possibly multi-process, replicated) array, or of a ``Count`` (uint64)."""

    def leaf(a):
        if isinstance(a, jax.Array) and not a.is_fully_addressable:
            return np.asarray(a.addressable_data(0))
        return np.asarray(jax.device_get(a))

    return np.asarray(jax.tree.map(leaf, x))
