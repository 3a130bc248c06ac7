"""Multi-device scaling of ISL on one host: the agent axis sharded over 1, 2, 4, 8 devices.

For each population size and device count: one jitted trainer chunk (``generations``
generations of one seed), its env steps/s and generations/s, scaling efficiency
(throughput on N devices / (N x throughput on one)), and the best test return, which must be
the same for the same seed on every device count. Then, optionally, the paper protocol
(``benchmarks/protocol.py``) with its six task processes spread over the devices.
NVLink multicast stays off (NCCL_NVLS_ENABLE=0 and friends are set before JAX starts).

    python -m benchmarks.scaling --env ant --pops 16384,131072 --devices 1,2,4,8
    XLA_FLAGS=--xla_force_host_platform_device_count=4 JAX_PLATFORMS=cpu \\
        python -m benchmarks.scaling --env reacher --pops 8 --episode-length 10 --devices 1,2,4
"""

from __future__ import annotations

import os

for _k, _v in (("NCCL_NVLS_ENABLE", "0"), ("TORCH_SYMM_MEM_DISABLE_MULTICAST", "1"), ("NVSHMEM_DISABLE_NVLS", "1")):
    os.environ.setdefault(_k, _v)

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import jax  # noqa: E402
import numpy as np  # noqa: E402

import envs  # noqa: E402
import isl_jax as isl  # noqa: E402
from isl_jax import rollout, sharding  # noqa: E402
from isl_jax.train import device_name, device_slug, make_trainer, seed_keys  # noqa: E402


def measure(name, pop, devices, generations, episode_length, overlap, repeats=2, seed=0):
    env = envs.make(name)
    rcfg = rollout.RolloutConfig(episode_length=episode_length)
    cfg = isl.ISLConfig(pop_size=pop, split=(0.5, 0.3, 0.2), max_env_steps=2**30, test_overlap=overlap)
    mesh = sharding.make_mesh(devices) if devices > 1 else None
    trainer = make_trainer(env, cfg, rcfg, generations, mesh)
    init = lambda: trainer.init(seed_keys(seed, 1))  # noqa: E731
    carry = jax.jit(init, out_shardings=sharding.replicated(mesh) if mesh is not None else None)()
    t0 = time.perf_counter()
    compiled = jax.jit(trainer.chunk).lower(carry).compile()
    jit_s = time.perf_counter() - t0
    times = []
    for _ in range(repeats + 1):  # the first call warms up
        t0 = time.perf_counter()
        out, metrics = compiled(carry)
        jax.block_until_ready(out)
        times.append(time.perf_counter() - t0)
    chunk_s = statistics.median(times[1:])
    sim = generations * (pop + cfg.test_episodes) * episode_length
    best = sharding.to_host(metrics["best_test_fitness"])[-1, 0]
    return {
        "env": name,
        "pop": pop,
        "devices": devices,
        "test_overlap": overlap,
        "episode_length": episode_length,
        "generations": generations,
        "jit_s": jit_s,
        "chunk_s": chunk_s,
        "generations_per_s": generations / chunk_s,
        "sim_steps_per_s": sim / chunk_s,
        "best_test_fitness": float(best),
        "best_theta_sum": float(np.sum(sharding.to_host(out.isl.archive.theta[0, 0]))),
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="ant")
    p.add_argument("--pops", default="16384,131072")
    p.add_argument("--devices", default="1,2,4,8", help="device counts (those above the local count are skipped)")
    p.add_argument("--generations", type=int, default=2, help="generations per timed chunk")
    p.add_argument("--episode-length", type=int, default=1000)
    p.add_argument("--test-overlap", action="store_true")
    p.add_argument("--protocol-minutes", type=float, default=0.0, help="also run benchmarks/protocol.py (0 = no)")
    p.add_argument("--out", default="benchmarks/results")
    args = p.parse_args(argv)

    device = device_name()
    counts = [n for n in (int(x) for x in args.devices.split(",") if x) if n <= jax.device_count()]
    result = {"device": device, "device_count": jax.device_count(), "rows": [], "protocol": []}
    slug = device_slug(device)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"scaling-{slug}.json"
    for pop in (int(x) for x in args.pops.split(",") if x):
        base = None
        for n in counts:
            row = measure(args.env, pop, n, args.generations, args.episode_length, args.test_overlap)
            base = base or row
            row["efficiency"] = row["sim_steps_per_s"] / (n / base["devices"] * base["sim_steps_per_s"])
            row["same_best_as_fewest_devices"] = bool(
                np.isclose(row["best_test_fitness"], base["best_test_fitness"], rtol=1e-4)
            )
            result["rows"].append(row)
            print(json.dumps(row), flush=True)
            path.write_text(json.dumps(result, indent=2))
    if args.protocol_minutes > 0:
        import subprocess

        for n in counts:
            sub = out / f"protocol-{n}dev"
            subprocess.run([sys.executable, "-m", "benchmarks.protocol", "--minutes", str(args.protocol_minutes),
                            "--gpus", str(n), "--out", str(sub)], check=True, cwd=Path(__file__).resolve().parents[1])
            (res,) = sub.glob("protocol-*.json")
            result["protocol"].append({"devices": n, **json.loads(res.read_text())})
            path.write_text(json.dumps(result, indent=2))

    print(f"\ndevice: {device} x {jax.device_count()}")
    print(f"{'env':10s} {'P':>7s} {'dev':>3s} {'sim steps/s':>12s} {'gen/s':>7s} {'eff.':>5s} {'jit s':>6s} same best")
    for r in result["rows"]:
        print(
            f"{r['env']:10s} {r['pop']:7d} {r['devices']:3d} {r['sim_steps_per_s']:12,.0f} "
            f"{r['generations_per_s']:7.3f} {r['efficiency']:5.2f} {r['jit_s']:6.1f} {r['same_best_as_fewest_devices']}"
        )
    for r in result["protocol"]:
        print(f"protocol on {r['devices']} device(s): {r['projected_protocol_min']:.1f} min projected")
    return result


if __name__ == "__main__":
    main()
