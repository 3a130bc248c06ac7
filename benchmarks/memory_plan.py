"""Device memory XLA plans for one ISL generation and for the bare loop, from compiling alone.

Nothing is run and no population is allocated (the state is abstract), so this answers "does
P fit?" on any machine in a compile's time. The default JAX backend plans it (a GPU's plan
holds for that GPU; a CPU plan, e.g. with ``JAX_PLATFORMS=cpu``, is an estimate of the same
buffers with the CPU's fusion). Per row: argument, output and temporary bytes of the compiled generation, with and
without ``--test-overlap``, optionally with agent chunking (``--chunk-size``), and the plans of
its two halves compiled alone (the rollout of P agents, the optimiser's ``ask``). The programs
compile side by side (``--workers``), so a row's ``compile_s`` is wall time shared with others.

    python -m benchmarks.memory_plan --env ant --pops 4096,65536 --chunk-size 16384
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jax

from benchmarks.throughput import bare_loop, envs, isl, isl_generation, program_bytes, rollout
from isl_jax.train import device_name, device_slug


def _setup(env, pop, episode_length, overlap=False, chunk_size=None):
    rcfg = rollout.RolloutConfig(episode_length=episode_length, chunk_size=chunk_size)
    policy = rollout.policy_for(env, rcfg)
    cfg = isl.ISLConfig(pop_size=pop, split=(0.5, 0.3, 0.2), max_env_steps=10**9, test_overlap=overlap)
    state = jax.eval_shape(lambda k: isl.init(k, policy.template, cfg), jax.random.key(0))
    return rcfg, policy, cfg, state


def plan(env, pop, episode_length, overlap, chunk_size=None):
    """XLA's memory plan of one ISL generation at population ``pop`` (bytes)."""
    rcfg, policy, cfg, state = _setup(env, pop, episode_length, overlap, chunk_size)
    t = time.perf_counter()
    compiled = isl_generation(env, rcfg, cfg).lower(jax.random.key(0), state).compile()
    compile_s = time.perf_counter() - t
    m = compiled.memory_analysis()
    return {
        "pop": pop,
        "test_overlap": overlap,
        "chunk_size": chunk_size,
        "isl_program_bytes": program_bytes(compiled),
        "argument_bytes": m.argument_size_in_bytes,
        "output_bytes": m.output_size_in_bytes,
        "temp_bytes": m.temp_size_in_bytes,
        "compile_s": compile_s,
        "dim": policy.dim,
    }


def rollout_plan(env, pop, episode_length, chunk_size=None):
    """The generation's rollout of P agents compiled alone (bytes); test overlap does not change it."""
    rcfg, policy, _, _ = _setup(env, pop, episode_length, chunk_size=chunk_size)
    theta = jax.ShapeDtypeStruct((pop, policy.dim), "float32")
    return program_bytes(jax.jit(rollout.fitness_fn(env, rcfg)).lower(jax.random.key(0), theta).compile())


def ask_plan(env, pop, episode_length):
    """The optimiser's ask compiled alone (bytes); neither overlap nor agent chunking changes it."""
    _, _, cfg, state = _setup(env, pop, episode_length)
    return program_bytes(jax.jit(lambda k, s: isl.ask(k, s, cfg)).lower(jax.random.key(0), state).compile())


def bare_plan(env, pop, episode_length):
    _, policy, _, _ = _setup(env, pop, episode_length)
    theta = jax.ShapeDtypeStruct((pop, policy.dim), "float32")
    return program_bytes(bare_loop(env, policy, episode_length).lower(jax.random.key(0), theta).compile())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="ant")
    p.add_argument("--pops", default="4096,65536")
    p.add_argument("--episode-length", type=int, default=1000)
    p.add_argument("--chunk-size", type=int, default=None, help="also plan agent chunks of this size (lax.map)")
    p.add_argument("--workers", type=int, default=0, help="programs compiled at once (default: one per CPU)")
    p.add_argument("--out", default="benchmarks/results")
    args = p.parse_args(argv)

    env = envs.make(args.env)
    device = device_name()
    jobs = {}  # every program of every P, compiled side by side: XLA compiles outside the GIL
    for pop in [int(x) for x in args.pops.split(",") if x]:
        chunks = [None] + ([args.chunk_size] if args.chunk_size and args.chunk_size < pop else [])
        jobs[pop, "ask"] = (ask_plan, env, pop, args.episode_length)
        jobs[pop, "bare"] = (bare_plan, env, pop, args.episode_length)
        for chunk in chunks:
            jobs[pop, "rollout", chunk] = (rollout_plan, env, pop, args.episode_length, chunk)
        for overlap, chunk in [(False, None), (True, None)] + [(True, c) for c in chunks[1:]]:
            jobs[pop, "isl", overlap, chunk] = (plan, env, pop, args.episode_length, overlap, chunk)
    with ThreadPoolExecutor(args.workers or os.cpu_count()) as pool:
        futures = {key: pool.submit(*job) for key, job in jobs.items()}
        done = {key: f.result() for key, f in futures.items()}
    rows = []
    for key, row in done.items():
        if key[1] != "isl":
            continue
        pop, _, overlap, chunk = key
        row.update(rollout_program_bytes=done[pop, "rollout", chunk], ask_program_bytes=done[pop, "ask"])
        if not overlap:
            row["bare_program_bytes"] = done[pop, "bare"]
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = Path(args.out) / f"memory-plan-{args.env}-{device_slug(device)}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"device": device, "env": args.env, "episode_length": args.episode_length,
                               "jax": jax.__version__, "rows": rows}, indent=2))
    print(f"\ncompiled for: {device}")
    print(f"{'P':>7s} {'overlap':>7s} {'chunk':>6s} {'ISL MB':>9s} {'rollout MB':>10s} {'ask MB':>9s} {'bare MB':>9s}")
    for r in rows:
        bare = f"{r['bare_program_bytes'] / 2**20:9.0f}" if "bare_program_bytes" in r else f"{'-':>9s}"
        print(f"{r['pop']:7d} {'yes' if r['test_overlap'] else '-':>7s} {r['chunk_size'] or '-'!s:>6s} "
              f"{r['isl_program_bytes'] / 2**20:9.0f} {r['rollout_program_bytes'] / 2**20:10.0f} "
              f"{r['ask_program_bytes'] / 2**20:9.0f} {bare}")
    return rows


if __name__ == "__main__":
    main()
