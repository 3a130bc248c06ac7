"""UR3 env steps per second at P = 10 on this machine: contact vs kinematic grasp, with XLA's
loop emitters on the CPU (``envs.xla_flags``, the default) and with its newer fusion emitters.

Each configuration runs in its own process (XLA reads its flags once): a jitted, vmapped ISL
rollout of P agents (``rollout.evaluate``, the default policy, full 500-step episodes, no early
exit), timed over ``--reps`` calls after one compiling call.

    python -m benchmarks.ur3_speed            # writes benchmarks/results/ur3-speed-<device>.json
    python -m benchmarks.ur3_speed --table --readme docs/ur3.md   # the docs/ur3.md table from that file
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "contact/loop-emitters": ("ur3_pick_place", "0"),
    "kinematic/loop-emitters": ("ur3_pick_place_kinematic", "0"),
    "contact/fusion-emitters": ("ur3_pick_place", "1"),
    "kinematic/fusion-emitters": ("ur3_pick_place_kinematic", "1"),
}


def measure(env_name: str, pop: int, reps: int) -> dict:
    import jax

    import envs
    from isl_jax import rollout
    from isl_jax.settings import Settings
    from isl_jax.train import device_name

    env = envs.make(env_name)
    cfg = Settings(env=env_name).rollout_config().replace(exit_check=None)
    policy = rollout.policy_for(env, cfg)
    theta = jax.random.normal(jax.random.key(0), (pop, policy.dim))
    run = jax.jit(lambda key: rollout.evaluate(key, theta, env, cfg)[:2])
    t0 = time.time()
    jax.block_until_ready(run(jax.random.key(1)))
    compile_s = time.time() - t0
    steps, t0 = 0, time.time()
    for i in range(reps):
        _, used = jax.block_until_ready(run(jax.random.key(2 + i)))
        steps += int(used.sum())
    seconds = time.time() - t0
    return {"env": env_name, "pop": pop, "env_steps_per_s": steps / seconds, "env_steps": steps,
            "seconds": seconds, "compile_s": compile_s, "device": device_name(),
            "xla_flags": os.environ.get("XLA_FLAGS", "")}


def table(result: dict) -> str:
    """docs/ur3.md's table of a results file: env steps/s per configuration and the ratio to the
    contact version with the fusion emitters."""
    ratio = result.get("speedup_vs_contact_fusion_emitters", {})
    lines = ["| grasp, XLA CPU emitters | env steps/s at P = 10 | × contact, fusion emitters | compile s | device |",
             "|---|---|---|---|---|"]
    for name, row in result["configs"].items():
        r = f"{ratio[name]:.1f}" if name in ratio else "—"
        lines.append(f"| {name} | {row['env_steps_per_s']:,.0f} | {r} | {row['compile_s']:.0f} | {row['device']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.ur3_speed", description=__doc__.splitlines()[0])
    p.add_argument("--pop", type=int, default=10)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--configs", default=",".join(CONFIGS), help="comma-separated, of: " + ", ".join(CONFIGS))
    p.add_argument("--out", default=None, help="results file (default: results/ur3-speed-<device>.json)")
    p.add_argument("--table", action="store_true", help="print the markdown table of the results file, exit")
    p.add_argument("--readme", default=None, help="with --table: also write it into this file's ur3-speed markers")
    p.add_argument("--one", default=None, help=argparse.SUPPRESS)  # child process: one env, print JSON
    args = p.parse_args(argv)
    if args.table:
        from benchmarks.ablation import write_between_markers
        from isl_jax.train import device_slug

        path = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / f"ur3-speed-{device_slug()}.json"
        text = table(json.loads(path.read_text()))
        print(text)
        if args.readme:
            write_between_markers(Path(args.readme), "ur3-speed", text)
        return 0
    if args.one:
        print(json.dumps(measure(args.one, args.pop, args.reps)))
        return 0
    names = [c.strip() for c in args.configs.split(",") if c.strip()]
    bad = [c for c in names if c not in CONFIGS]
    if bad or args.pop <= 0 or args.reps <= 0:
        print(f"ur3_speed: error: unknown config {bad} or non-positive --pop/--reps", file=sys.stderr)
        return 2
    rows = {}
    for name in names:
        env_name, fusion = CONFIGS[name]
        env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
        if fusion == "1":
            env.update(ISL_JAX_XLA_DEFAULTS="0")
        out = subprocess.run([sys.executable, "-m", "benchmarks.ur3_speed", "--one", env_name, "--pop",
                              str(args.pop), "--reps", str(args.reps)], cwd=ROOT, env=env, capture_output=True,
                             text=True, check=True)
        rows[name] = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{name}: {rows[name]['env_steps_per_s']:,.0f} env steps/s at P = {args.pop} "
              f"(compile {rows[name]['compile_s']:.0f} s)", flush=True)
    from isl_jax.train import device_slug

    base = rows.get("contact/fusion-emitters")
    result = {"configs": rows, "note": "each config in its own process; ratios are side by side in one run"}
    if base:
        result["speedup_vs_contact_fusion_emitters"] = {
            k: v["env_steps_per_s"] / base["env_steps_per_s"] for k, v in rows.items()}
    path = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / f"ur3-speed-{device_slug()}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
