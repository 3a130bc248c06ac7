"""The paper protocol (6 tasks x 5 seeds, P = 10, paper budgets) on one device: every task's
real training run (``python -m isl_jax.run``) started at once, one process per task sharing
the device, each stopped by ``--time-limit``. From each run's measured rate of real env steps
the time to its full budget is projected; the tasks run concurrently, so the protocol's
projected wall time is the slowest task's. Optionally one task also runs alone first, to show
what sharing the device costs it.

    python -m benchmarks.protocol --minutes 2 --solo ant --out benchmarks/results
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TASKS = ("halfcheetah", "swimmer", "hopper", "ant", "walker2d", "reacher")


MPS_ENV = {"CUDA_MPS_PIPE_DIRECTORY": "/tmp/isl-mps-pipe", "CUDA_MPS_LOG_DIRECTORY": "/tmp/isl-mps-log"}


def launch(task, minutes, seeds, out, extra, mem_fraction, gpu=None, mps=False):
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)  # keep the caller's
    env = {**os.environ, "XLA_PYTHON_CLIENT_MEM_FRACTION": f"{mem_fraction:.3f}", "PYTHONPATH": path}
    if mps:
        env.update(MPS_ENV)
    if gpu is not None:  # spread the task processes over the GPUs
        env["CUDA_VISIBLE_DEVICES"] = str(gpu)
    cmd = [sys.executable, "-m", "isl_jax.run", "--env", task, "--seeds", str(seeds), "--quiet",
           "--time-limit", str(minutes), "--out", str(out / task), *extra]
    out.mkdir(parents=True, exist_ok=True)
    log = (out / f"{task}.log").open("w")
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=ROOT)


def summarise(task, run_parent: Path, wall_s: float, concurrent: int) -> dict:
    from isl_jax.config import ISLConfig
    from isl_jax.train import steps_per_generation

    run = max((p for p in run_parent.iterdir() if p.is_dir()), key=lambda p: p.stat().st_mtime)  # this group's
    s = json.loads((run / "summary.json").read_text())
    cfg = json.loads((run / "config.json").read_text())
    budget = cfg["isl_config"]["max_env_steps"]
    steps = min(s["env_steps"])  # the slowest seed decides when the vmapped run ends
    rate = steps / s["run_seconds"]
    per_s = min(s["generations"]) / s["run_seconds"]
    # The fewest generations the budget allows: every episode (P agents + T tests + T re-tests) to its limit.
    episodes = cfg["settings"].get("episodes") or 1
    horizon = max(cfg["settings"].get("train_horizon") or cfg["settings"]["episode_length"],
                  cfg["settings"].get("train_horizon_end") or 0)
    per_gen = steps_per_generation(ISLConfig(**cfg["isl_config"]), horizon, episodes)
    full_gens = budget / per_gen
    return {
        "task": task,
        "concurrent_tasks": concurrent,
        "seeds": len(s["env_steps"]),
        "device": s["device"],
        "jit_s": s["jit_seconds"],
        "run_s": s["run_seconds"],
        "wall_s": wall_s,
        "generations": s["generations"],
        "exit_check": cfg["settings"].get("exit_check"),
        "generations_per_s": per_s,
        "env_steps_min_seed": steps,
        "real_steps_per_s_per_seed": rate,
        "budget": budget,
        "projected_min_to_budget": budget / rate / 60,
        # A floor where episodes end early and early exit is off: more generations, none cheaper.
        "generations_full_length": full_gens,
        "projected_min_full_length": full_gens / per_s / 60,
        "best_test_return": s["best_test_return"],
    }


def run_group(tasks, minutes, seeds, out, extra, mem_fraction, gpus=0, mps=False):
    t0 = time.time()
    procs = {
        t: launch(t, minutes, seeds, out, extra, mem_fraction, i % gpus if gpus else None, mps)
        for i, t in enumerate(tasks)
    }
    deadline = t0 + minutes * 60 + 600  # compile and the last chunk on top of the time limit
    for t, p in procs.items():
        try:
            code = p.wait(timeout=max(1.0, deadline - time.time()))
        except subprocess.TimeoutExpired:
            code = None
        if code != 0:  # one task's failure ends the group: the others would only hold the device
            for q in procs.values():
                q.kill()
            why = "did not stop in time" if code is None else f"failed (exit {code})"
            raise SystemExit(f"{t} {why}, see {out / (t + '.log')}")
    wall = time.time() - t0
    return [summarise(t, out / t, wall, len(tasks)) for t in tasks]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default=",".join(TASKS))
    p.add_argument("--minutes", type=float, default=2.0, help="--time-limit of every run")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--solo", default="", help="a task to run alone first, for comparison ('' = none)")
    p.add_argument("--extra", default="--rollout test_overlap=true", help="more isl_jax.run options for every run")
    p.add_argument("--mem-fraction", type=float, default=0.12, help="device memory per process")
    p.add_argument("--gpus", type=int, default=0, help="spread the tasks over this many GPUs (0: leave as is)")
    p.add_argument("--mps", action="store_true",
                   help="also run the concurrent group under the CUDA MPS daemon (kernels of the processes overlap)")
    p.add_argument("--out", default="benchmarks/results")
    args = p.parse_args(argv)

    from isl_jax.train import device_name, device_slug

    tasks = [t for t in args.tasks.split(",") if t]
    extra = args.extra.split()
    work = Path(args.out) / "protocol-runs"
    work.mkdir(parents=True, exist_ok=True)
    result = {"device": device_name(), "minutes": args.minutes, "options": extra, "solo": [], "concurrent": []}
    if args.solo:
        result["solo"] = run_group([args.solo], args.minutes, args.seeds, work / "solo", extra, 0.5)
    per_gpu = -(-len(tasks) // args.gpus) if args.gpus else len(tasks)  # task processes per device
    fraction = min(args.mem_fraction, 0.9 / per_gpu) if not args.gpus else 0.9 / per_gpu
    result["concurrent"] = run_group(tasks, args.minutes, args.seeds, work / "concurrent", extra, fraction, args.gpus)
    result["projected_protocol_min"] = max(r["projected_min_to_budget"] for r in result["concurrent"])
    if args.mps:
        result["mps"] = run_mps(tasks, args, work, extra, fraction)
    path = Path(args.out) / f"protocol-{device_slug(result['device'])}.json"
    path.write_text(json.dumps(result, indent=2))

    print(f"device: {result['device']}; every run {args.minutes} min, options {' '.join(extra)}")
    print(
        f"{'task':12s} {'tasks':>5s} {'gen/s':>7s} {'steps/s/seed':>12s} {'budget':>10s} {'proj. min':>9s} "
        f"{'full-length min':>15s} {'jit s':>6s}"
    )
    mps_rows = [{**r, "task": r["task"] + " (MPS)"} for r in result.get("mps", {}).get("concurrent", [])]
    for r in result["solo"] + result["concurrent"] + mps_rows:
        print(
            f"{r['task']:12s} {r['concurrent_tasks']:5d} {r['generations_per_s']:7.2f} "
            f"{r['real_steps_per_s_per_seed']:12,.0f} {r['budget']:10,d} {r['projected_min_to_budget']:9.1f} "
            f"{r['projected_min_full_length']:15.1f} {r['jit_s']:6.1f}"
        )
    print(f"paper protocol, all tasks at once: {result['projected_protocol_min']:.1f} min projected")
    if "mps" in result:
        m = result["mps"]
        line = f"{m['projected_protocol_min']:.1f} min projected" if "concurrent" in m else m["error"]
        print(f"with MPS: {line}")
    return result


def run_mps(tasks, args, work, extra, fraction):
    """The concurrent group again, under the CUDA MPS daemon; its failure is a result, not a crash."""
    control = shutil.which("nvidia-cuda-mps-control")
    if control is None:
        return {"error": "nvidia-cuda-mps-control not found"}
    env = {**os.environ, **MPS_ENV}
    for d in MPS_ENV.values():
        Path(d).mkdir(parents=True, exist_ok=True)
    try:
        subprocess.run([control, "-d"], env=env, check=True, timeout=30)
    except (subprocess.SubprocessError, OSError) as err:
        return {"error": f"MPS daemon did not start: {err}"}
    try:
        rows = run_group(tasks, args.minutes, args.seeds, work / "mps", extra, fraction, args.gpus, mps=True)
        return {"concurrent": rows, "projected_protocol_min": max(r["projected_min_to_budget"] for r in rows)}
    except SystemExit as err:
        return {"error": str(err)}
    finally:
        subprocess.run([control], input="quit\n", text=True, env=env, timeout=30, check=False)


if __name__ == "__main__":
    main()
