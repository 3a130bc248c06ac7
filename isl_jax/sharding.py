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


def shard_keys_fn(keys_fn, mesh: Mesh):
    """Lift ``f(keys: [n], theta: [n, D], test_mask: [n] | None) -> (returns [n], steps [n])``
    to a sharded fitness function ``g(key, theta: [P, D], test_mask=None)`` of the ``isl.step``
    kind, padding P to the mesh size."""

    def spec(n):
        return jax.shard_map(
            keys_fn, mesh=mesh, in_specs=(P(AXIS),) * n, out_specs=(P(AXIS), P(AXIS)), check_vma=False
        )

    def fitness(key, theta, test_mask=None):
        pop = theta.shape[0]
        size = padded_size(pop, mesh)
        args = [jax.random.split(key, pop), theta] + ([] if test_mask is None else [test_mask])
        if size != pop:
            args = [jnp.concatenate([a, jnp.broadcast_to(a[-1], (size - pop, *a.shape[1:]))]) for a in args]
        args[1] = jax.lax.with_sharding_constraint(args[1], NamedSharding(mesh, P(AXIS)))
        returns, steps = spec(len(args))(*args)
        return returns[:pop], steps[:pop]

    return fitness


def sharded_fitness_fns(env, rollout_cfg, mesh: Mesh):
    """(fitness_fn, test_fn) for ``isl.step`` with the agent axis sharded over ``mesh``."""
    from isl_jax import rollout

    def keys_fn(cfg):
        return lambda keys, theta, test_mask=None: rollout.evaluate_keys(keys, theta, env, cfg, test_mask)

    test_cfg = rollout_cfg.replace(deterministic=True)
    return shard_keys_fn(keys_fn(rollout_cfg), mesh), shard_keys_fn(keys_fn(test_cfg), mesh)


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
    """A NumPy copy of a (possibly multi-process, replicated) array."""
    if isinstance(x, jax.Array) and not x.is_fully_addressable:
        return np.asarray(x.addressable_data(0))
    return np.asarray(jax.device_get(x))
