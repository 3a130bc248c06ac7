"""Throughput of the entries on this device: a generation of a task's entry (or of the entry with other CLI options,
e.g. a larger population) against the bare loop of the same population and policy.

Per row: the chunk's compile seconds (cold, then warm from the persistent compilation cache), seconds per
generation and generations/s (the median of ``--repeats`` chunks after a warm-up one), real env steps/s (as the run
counts them, test episodes included), the bare loop's simulated steps/s (``jit(vmap(scan(policy + env.step)))``, the
same P agents and episode length, no early exit), the chunk's device memory by XLA's analysis and, with ``--trace
DIR``, a profiler trace of one chunk (TensorBoard or Perfetto read it) summarised in ``trace_summary``: where a
generation's time goes. Rows: ``results/throughput-entries-<device>.json``, one per task, options and ``XLA_FLAGS``.

    python -m benchmarks.throughput --tasks ant -- --pop 1026 --split 1,1024,1 --search pair_top=0
    python -m benchmarks.throughput --tasks hopper --repeats 2 --trace runs/trace-hopper
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from benchmarks import harness


def bare_loop(env, policy, episode_length):
    """The floor: P agents, policy + env.step for T steps, nothing else."""
    import jax
    import jax.numpy as jnp

    def one(key, flat):
        params, state = policy.spec.unravel(flat), env.reset(key)

        def body(state, t):
            state = env.step(state, policy.act(jax.random.fold_in(key, t), params, state.obs))
            return state, state.reward

        return jax.lax.scan(body, state, jnp.arange(episode_length))[1].sum()

    return jax.jit(lambda key, theta: jax.vmap(one)(jax.random.split(key, theta.shape[0]), theta))


def trace_summary(trace: Path, top: int = 8) -> dict:
    """Each timeline (plane/line) of the newest trace under ``trace``: events, busy and spanned seconds (busy / span
    is a device stream's use), the median and 90th-percentile idle gap between events in microseconds (a few: launch
    latency; tens or more: the host waits), and its ``top`` costliest event names as [name, count, seconds]."""
    from jax.profiler import ProfileData

    out = {}
    for plane in ProfileData.from_file(str(max(trace.rglob("*.xplane.pb"), key=lambda p: p.stat().st_mtime))).planes:
        for line in plane.lines:
            if events := [(e.name, e.start_ns, e.duration_ns) for e in line.events]:
                count, secs, spans = Counter(n for n, *_ in events), Counter(), sorted((s, s + d) for _, s, d in events)
                for n, _, ns in events:
                    secs[n] += ns / 1e9
                gaps = sorted(max(0, b[0] - a[1]) / 1e3 for a, b in zip(spans, spans[1:], strict=False)) or [0.0]
                out[f"{plane.name}/{line.name}"] = {
                    "events": len(events), "busy_s": sum(d for *_, d in events) / 1e9,
                    "span_s": (max(e for _, e in spans) - spans[0][0]) / 1e9,
                    "gap_us": [statistics.median(gaps), gaps[int(0.9 * (len(gaps) - 1))]],
                    "top": [[n, count[n], t] for n, t in secs.most_common(top)]}
    return out


def measure(task: str, options: list[str], repeats: int, trace: Path | None = None) -> dict:
    import jax

    from isl_jax import job, sharding
    from isl_jax.run import build_parser, settings_from_args

    settings = settings_from_args(vars(build_parser().parse_args(["--env", task, "--seeds", "1", "--quiet", *options])))
    trainer, carry, env = job.build(settings)
    compiled, cold = job.compile_chunk(trainer, carry, sequential=False)
    jax.clear_caches()  # the same program again, from the persistent cache
    compiled, warm = job.compile_chunk(trainer, carry, sequential=False)
    steps = lambda c: int(sharding.to_host(c.isl.env_steps)[0])  # noqa: E731
    carry = jax.block_until_ready(compiled(carry)[0])
    times, before = [], steps(carry)
    for _ in range(repeats):
        t = time.perf_counter()
        carry = jax.block_until_ready(compiled(carry)[0])
        times.append(time.perf_counter() - t)
    real = (steps(carry) - before) / sum(times)
    if trace is not None:
        with jax.profiler.trace(str(trace)):
            carry = jax.block_until_ready(compiled(carry)[0])
    gens, pop, length = trainer.generations_per_chunk, trainer.cfg.pop_size, trainer.rollout_cfg.episode_length
    theta = jax.random.normal(jax.random.key(0), (pop, trainer.policy.dim))
    bare, bare_times = bare_loop(env, trainer.policy, length), []
    for i in range(repeats + 1):  # the first compiles
        t = time.perf_counter()
        jax.block_until_ready(bare(jax.random.key(i), theta))
        bare_times.append(time.perf_counter() - t)
    try:
        m = compiled.memory_analysis()
        memory = int(m.argument_size_in_bytes + m.output_size_in_bytes + m.temp_size_in_bytes - m.alias_size_in_bytes)
    except Exception:  # noqa: BLE001 - not every backend reports it
        memory = None
    return {"task": task, "options": options, "xla_flags": os.environ.get("XLA_FLAGS", "").strip(), "pop": pop,
            "episode_length": length, "dim": trainer.policy.dim, "generations_per_chunk": gens,
            "compile_cold_s": cold, "compile_warm_s": warm, "generation_s": statistics.median(times) / gens,
            "generations_per_s": gens / statistics.median(times), "real_steps_per_s": real,
            "bare_sim_steps_per_s": pop * length / statistics.median(bare_times[1:]), "chunk_bytes": memory,
            "trace_summary": trace and trace_summary(trace)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.throughput", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="hopper,ant")
    ap.add_argument("--repeats", type=int, default=3, help="timed chunks (and bare loops) per row")
    ap.add_argument("--trace", type=Path, default=None, help="write a profiler trace of one more chunk here")
    ap.add_argument("--results", default=None, help="results file (default: results/throughput-entries-<device>.json)")
    ap.add_argument("options", nargs="*", help="after --: CLI options over each task's entry")
    args = ap.parse_args(argv)
    import jax

    import envs
    from isl_jax.train import device_name, device_slug

    tasks = [t for t in args.tasks.split(",") if t]
    if bad := [t for t in tasks if t not in envs.names()]:
        return harness.error("throughput", f"unknown task: {', '.join(bad)}")
    if args.repeats < 1:
        return harness.error("throughput", "--repeats must be at least 1")
    path = Path(args.results) if args.results else harness.RESULTS / f"throughput-entries-{device_slug()}.json"
    for task in tasks:
        row = measure(task, args.options, args.repeats, args.trace and args.trace / task)
        harness.merge_row(path, row, ("task", "options", "xla_flags"), device=device_name(), jax=jax.__version__)
        print(json.dumps(row), flush=True)
    print(f"device: {device_name()}; wrote {path}")
    return 0


if __name__ == "__main__":
    import jax

    jax.config.update("jax_compilation_cache_dir", tempfile.mkdtemp(prefix="jaxcache-"))  # cold, then warm
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    sys.exit(main())
