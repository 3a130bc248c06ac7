"""Throughput: a full ISL generation vs a bare ``jit(vmap(scan(env.step)))`` loop, same policy.

For each env and population size P: simulated env steps/s of both, generations/s of ISL,
compile time (cold, and warm from the persistent compilation cache) and peak device memory.
Writes ``throughput-<device>.json`` and a plot.

    python -m benchmarks.throughput --envs ant,halfcheetah,hopper --pops 10,1024,16384
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp

import envs
import isl_jax as isl
from isl_jax import rollout
from isl_jax.train import device_name, device_slug


def bare_loop(env, policy, episode_length):
    """The floor: P agents, policy + env.step for T steps, nothing else."""

    def one(key, flat):
        params = policy.spec.unravel(flat)
        state = env.reset(key)

        def body(state, t):
            action = policy.act(jax.random.fold_in(key, t), params, state.obs)
            state = env.step(state, action)
            return state, state.reward

        return jax.lax.scan(body, state, jnp.arange(episode_length))[1].sum()

    return jax.jit(lambda key, theta: jax.vmap(one)(jax.random.split(key, theta.shape[0]), theta))


def isl_generation(env, rcfg, cfg):
    fit, test = rollout.fitness_fn(env, rcfg), rollout.test_fn(env, rcfg)
    return jax.jit(lambda key, state: isl.step(key, state, fit, cfg, test))


def timed_compile(fn, *args):
    t = time.perf_counter()
    compiled = fn.lower(*args).compile()
    return compiled, time.perf_counter() - t


def median_time(fn, args, repeats):
    out = fn(*args)
    jax.block_until_ready(out)  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn(*args)
        jax.block_until_ready(out)
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def xla_flags():
    """The XLA flags this process runs under (rows measured under other flags are other rows)."""
    return os.environ.get("XLA_FLAGS", "").strip()


def program_bytes(compiled):
    """Device memory one compiled program needs (arguments, outputs, temporaries), from XLA's own
    analysis: unlike the process-wide peak it does not carry over from a larger earlier row."""
    try:
        m = compiled.memory_analysis()
        return int(m.argument_size_in_bytes + m.output_size_in_bytes + m.temp_size_in_bytes - m.alias_size_in_bytes)
    except Exception:  # noqa: BLE001 - not every backend reports it
        return None


def measure_bare(name, pop, episode_length, repeats, preset):
    """The bare loop's simulated steps/s for one env and P."""
    env = envs.make(name, solver_preset=preset)
    policy = rollout.policy_for(env, rollout.RolloutConfig(episode_length=episode_length))
    key = jax.random.key(0)
    theta = jax.random.normal(key, (pop, policy.dim))
    compiled, jit_s = timed_compile(bare_loop(env, policy, episode_length), key, theta)
    t, _ = median_time(compiled, (key, theta), repeats)
    return {
        "bare_jit_s": jit_s,
        "bare_s": t,
        "bare_sim_sps": pop * episode_length / t,
        "dim": policy.dim,
        "bare_program_bytes": program_bytes(compiled),
    }


def measure_isl(name, pop, episode_length, repeats, chunk_size, preset, exit_check=None, overlap=False,
                warm=True, unroll=1):
    """A full ISL generation (ask, P rollouts, T test episodes, tell): compile times, time,
    steps/s, the program's device memory and the process's peak."""
    env = envs.make(name, solver_preset=preset)
    rcfg = rollout.RolloutConfig(episode_length=episode_length, chunk_size=chunk_size, exit_check=exit_check,
                                 unroll=unroll)
    policy = rollout.policy_for(env, rcfg)
    key = jax.random.key(0)
    row = {
        "env": name,
        "pop": pop,
        "episode_length": episode_length,
        "preset": preset,
        "chunk_size": chunk_size,
        "exit_check": exit_check,
        "test_overlap": overlap,
        "unroll": unroll,
        "xla_flags": xla_flags(),
        "dim": policy.dim,
    }
    cfg = isl.ISLConfig(pop_size=pop, split=(0.5, 0.3, 0.2), max_env_steps=10**9, test_overlap=overlap)
    state = isl.init(key, policy.template, cfg)
    gen = isl_generation(env, rcfg, cfg)
    compiled, row["isl_jit_cold_s"] = timed_compile(gen, key, state)
    if warm:
        # Second compile of the same program in a fresh process state: served by the persistent cache.
        jax.clear_caches()
        _, row["isl_jit_warm_s"] = timed_compile(isl_generation(env, rcfg, cfg), key, state)
    t, (_, metrics) = median_time(compiled, (key, state), repeats)
    sim_steps = (pop + cfg.test_episodes) * episode_length
    row["isl_generation_s"] = t
    row["isl_generations_per_s"] = 1 / t
    row["isl_sim_sps"] = sim_steps / t
    row["isl_real_steps"] = int(metrics["env_steps"])
    row["isl_real_sps"] = int(metrics["env_steps"]) / t
    row["isl_program_bytes"] = program_bytes(compiled)
    # process-wide: includes every earlier row of this process
    row["peak_bytes"] = (jax.devices()[0].memory_stats() or {}).get("peak_bytes_in_use")
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", default="ant,halfcheetah,hopper")
    p.add_argument("--pops", default="10,100,1024,4096,16384")
    p.add_argument("--preset", default=envs.DEFAULT_PRESET)
    p.add_argument("--episode-length", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--chunk-size", type=int, default=None, help="agents per block above 16384")
    p.add_argument("--out", default="benchmarks/results")
    p.add_argument("--overlap", action="store_true", help="also time ISLConfig(test_overlap=True)")
    p.add_argument("--unroll", default="1", help="comma list of time-loop unrolls to time (1 = plain scan)")
    p.add_argument("--variant-max-pop", type=int, default=10**9, help="time the variants only up to this P")
    p.add_argument("--merge", default="", help="results JSON to start from: its rows stay unless re-measured")
    args = p.parse_args()

    cache = tempfile.mkdtemp(prefix="jaxcache-")
    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

    device = device_name()
    result = {"device": device, "jax": jax.__version__, "rows": [], "presets": []}
    slug = device_slug(device)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"throughput-{slug}.json"

    if args.merge and Path(args.merge).is_file():
        old = json.loads(Path(args.merge).read_text())
        if old.get("device") == device:
            result.update({k: v for k, v in old.items() if k in ("rows", "presets", "protocol")})
            result["rows"] = [{"test_overlap": False, **r} for r in result["rows"]]

    def save():
        path.write_text(json.dumps(result, indent=2))

    def row_key(r):
        return (r["env"], r["pop"], r.get("exit_check"), r.get("test_overlap", False), r.get("unroll", 1),
                r.get("xla_flags", ""))

    def add_row(row):
        result["rows"] = [r for r in result["rows"] if row_key(r) != row_key(row)] + [row]

    # (exit_check, test_overlap, unroll): the bare loop is never unrolled, the floor every variant is compared with.
    variants = [(None, False, 1)]
    if args.overlap:
        variants.append((None, True, 1))
    for unroll in [int(x) for x in args.unroll.split(",") if x and int(x) != 1]:
        variants += [(None, False, unroll)] + ([(None, True, unroll)] if args.overlap else [])
    for name in [n for n in args.envs.split(",") if n]:
        first = True
        for pop in [int(x) for x in args.pops.split(",") if x]:
            chunk = args.chunk_size if (args.chunk_size and pop > 16384) else None
            try:
                bare = measure_bare(name, pop, args.episode_length, args.repeats, args.preset)
            except Exception as err:  # noqa: BLE001 - an OOM at large P is a result, not a crash
                bare = {"error": str(err).splitlines()[0][:300]}
            for exit_check, overlap, unroll in variants:
                if pop > args.variant_max_pop and (exit_check, overlap, unroll) != (None, False, 1):
                    continue
                key = {"env": name, "pop": pop, "exit_check": exit_check, "test_overlap": overlap, "unroll": unroll,
                       "xla_flags": xla_flags()}
                try:
                    if "error" in bare:
                        raise RuntimeError(f"bare loop: {bare['error']}")
                    row = measure_isl(name, pop, args.episode_length, args.repeats, chunk, args.preset,
                                      exit_check, overlap, warm=first, unroll=unroll)
                    row = {**row, **bare, "isl_over_bare": row["isl_sim_sps"] / bare["bare_sim_sps"]}
                    first = False
                except Exception as err:  # noqa: BLE001 - an OOM at large P is a result, not a crash
                    row = {**key, "error": str(err).splitlines()[0][:300]}
                add_row(row)
                print(json.dumps(row), flush=True)
                save()
    plot(result, out / f"throughput-{slug}.png")

    print(f"device: {device}; wrote {path}")


def plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in result["rows"] if "error" not in r and r.get("unroll", 1) == 1 and not r.get("xla_flags")]
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in sorted({r["env"] for r in rows}):
        base = sorted(
            (r for r in rows if r["env"] == name and not r.get("exit_check") and not r.get("test_overlap")),
            key=lambda r: r["pop"],
        )
        overlap = sorted(
            (r for r in rows if r["env"] == name and not r.get("exit_check") and r.get("test_overlap")),
            key=lambda r: r["pop"],
        )
        pops = [r["pop"] for r in base]
        (line,) = ax.loglog(pops, [r["isl_sim_sps"] for r in base], "o-", label=f"{name} ISL")
        ax.loglog(pops, [r["bare_sim_sps"] for r in base], "x--", color=line.get_color(), label=f"{name} bare")
        if overlap:
            ax.loglog([r["pop"] for r in overlap], [r["isl_sim_sps"] for r in overlap], "s:",
                      color=line.get_color(), label=f"{name} ISL, test overlap")
    ax.set_xlabel("population P (worlds)")
    ax.set_ylabel("simulated env steps / s")
    ax.set_title(f"ISL vs bare env.step loop, {result['device']}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    main()
