"""Benchmarks that run the CLI as a user runs it (``python -m isl_jax.run ... --quiet --out DIR``, a process each).

    python -m benchmarks.cli_runs main-command [--env reacher --max-steps 200000 --preset default --seeds 5]
    python -m benchmarks.cli_runs seeds-in-one-run [--env hopper --max-steps 300000 --seeds 5]
    python -m benchmarks.cli_runs reference --write benchmarks/results/reference-cpu.json   # before a change
    python -m benchmarks.cli_runs reference --check benchmarks/results/reference-cpu.json  # after (exit 1: a change)

``main-command``: the README's main command once per report seed, each scored by its own final evaluation:
``results/main-command-<env>-<preset>-report-<device>.json``, mean ± sample std over the seeds, the 95% interval.
``seeds-in-one-run`` (issue W's item 4): ``--seeds N`` against N single-seed runs of the same command, their run,
compile and wall seconds: ``results/seeds-in-one-run-<env>-<device>.json``. ``reference``: a change that must not
move a number is checked by these runs' fingerprints before and after it, on the same machine (point, reacher and
hopper at a short budget, the ``default`` and ``paper`` presets, point with the ``recipe``; 2 seeds each): the
SHA-256 of a run's metrics (``metrics.jsonl``, ``true_curve.jsonl``, without wall times), of its final evaluation
(without its time) and of its policy's bytes (``best_policy.msgpack``, ``obs_stats.msgpack``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import harness, table1
from benchmarks import seeds as report
from isl_jax.train import device_slug

ROOT = harness.ROOT
BUDGET = {"point": 20_000, "reacher": 20_000, "hopper": 30_000}
# The reference runs (env, preset, budget); the recipe (the hybrid, ISL + ARS update) needs room for its selection.
RUNS = [(env, preset, BUDGET[env]) for env in BUDGET for preset in ("default", "paper")] + [("point", "recipe", 30_000)]
TIMES = ("wall_time", "elapsed", "run_seconds", "jit_seconds", "seconds")


def cli_run(args: list[str], out: Path) -> tuple[Path, dict, float, str]:
    """One CLI run into ``out``: its new run folder, its ``summary.json``, its wall seconds and last line printed."""
    out.mkdir(parents=True, exist_ok=True)
    before, t0 = set(out.iterdir()), time.time()
    proc = subprocess.run([sys.executable, "-m", "isl_jax.run", *args, "--quiet", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    (folder,) = [p for p in out.iterdir() if p.is_dir() and p not in before]
    return folder, json.loads((folder / "summary.json").read_text()), time.time() - t0, proc.stdout.strip()


def main_command(args) -> int:
    seeds = report.check_report(range(args.seed, args.seed + args.seeds))
    runs = []
    with tempfile.TemporaryDirectory() as out:
        for seed in seeds:
            folder, s, _, printed = cli_run(["--env", args.env, "--max-steps", args.max_steps, "--seed", str(seed),
                                             "--preset", args.preset], Path(out))
            runs.append({"seed": seed, "folder": folder.name, "final_eval": s["final_eval"]["mean"],
                         "archived_best_test_return": s["best_test_return"][0], "run_seconds": s["run_seconds"],
                         "jit_seconds": s["jit_seconds"], "device": s["device"],
                         "last_line": printed.splitlines()[-1].split(";")[0]})
            print(runs[-1]["last_line"], flush=True)
    finals = np.array([r["final_eval"] for r in runs])
    lo, hi = table1.interval(finals)
    result = {"command": f"python -m isl_jax.run --env {args.env} --max-steps {args.max_steps} --preset {args.preset}",
              "train_seeds": seeds, "final_eval_mean": float(finals.mean()),
              "final_eval_std_over_seeds": float(finals.std(ddof=1)), "ci95": [lo, hi],
              "episodes_per_seed": 100, "runs": runs}
    path = harness.RESULTS / f"main-command-{args.env}-{args.preset}-report-{device_slug(runs[0]['device'])}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"{args.env} ({args.preset}): final evaluation {finals.mean():.2f} +- {finals.std(ddof=1):.2f} "
          f"[{lo:.2f}, {hi:.2f}] over report seeds {seeds[0]}-{seeds[-1]}; wrote {path}")
    return 0


def seeds_in_one_run(args) -> int:
    def run(extra):
        _, s, wall, _ = cli_run([*base, *extra], Path(out))
        return {"args": [*base, *extra], "wall_seconds": wall, "run_seconds": s["run_seconds"],
                "jit_seconds": s["jit_seconds"], "env_steps": s["env_steps"],
                "final_eval": s["final_eval"]["per_seed_mean"], "device": s["device"]}

    base = ["--env", args.env, "--max-steps", args.max_steps]
    with tempfile.TemporaryDirectory() as out:
        together = run(["--seeds", str(args.seeds)])
        apart = [run(["--seeds", "1", "--seed", str(i)]) for i in range(args.seeds)]
    total = {k: sum(r[k] for r in apart) for k in ("run_seconds", "jit_seconds", "wall_seconds")}
    result = {"command": f"python -m isl_jax.run --env {args.env} --max-steps {args.max_steps}",
              "one_run": together, "single_seed_runs": apart,
              "run_seconds": {"one_run": together["run_seconds"], "single_seed_runs": total["run_seconds"]},
              "wall_seconds": {"one_run": together["wall_seconds"], "single_seed_runs": total["wall_seconds"]},
              "device": together["device"]}
    path = harness.RESULTS / f"seeds-in-one-run-{args.env}-{device_slug(together['device'])}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"{args.env}: --seeds {args.seeds}: {together['run_seconds']:.0f} s run + {together['jit_seconds']:.0f} s "
          f"compile ({together['wall_seconds']:.0f} s wall); {args.seeds} single-seed runs: {total['run_seconds']:.0f}"
          f" s run + {total['jit_seconds']:.0f} s compile ({total['wall_seconds']:.0f} s wall); wrote {path}")
    return 0


def _lines(path: Path) -> list[dict]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
    return [{k: v for k, v in row.items() if k not in TIMES} for row in rows]


def fingerprint(folder: Path) -> dict:
    """What a run computed, each part hashed: its metrics, its final evaluation and its policy's bytes."""
    summary = json.loads((folder / "summary.json").read_text())
    sha = lambda data: hashlib.sha256(data).hexdigest()[:16]  # noqa: E731
    final = {k: v for k, v in summary["final_eval"].items() if k not in TIMES}
    return {"metrics": sha(json.dumps([_lines(folder / "metrics.jsonl"), _lines(folder / "true_curve.jsonl")],
                                      sort_keys=True).encode()),
            "final_eval": sha(json.dumps(final, sort_keys=True).encode()),
            "policy": sha(b"".join((folder / n).read_bytes() for n in ("best_policy.msgpack", "obs_stats.msgpack")
                                   if (folder / n).exists())),
            "final_eval_mean": summary["final_eval"]["mean"], "device": summary["device"]}


def reference(args) -> int:
    if args.check and not args.check.exists():
        return harness.error("reference", f"no such file {args.check}")
    got = {}
    with tempfile.TemporaryDirectory() as tmp:
        for env, preset, budget in RUNS:
            folder, *_ = cli_run(["--env", env, "--preset", preset, "--seeds", "2", "--max-steps", str(budget)],
                                 Path(tmp) / f"{env}-{preset}")
            got[f"{env}/{preset}"] = fingerprint(folder)
            print(f"{env}/{preset}: {got[f'{env}/{preset}']}", flush=True)
    if args.write:
        args.write.write_text(json.dumps({"runs": got, "note": __doc__.split("\n\n")[4]}, indent=1) + "\n")
        print(f"wrote {args.write}")
        return 0
    want = json.loads(args.check.read_text())["runs"]
    differ = [name for name in want if want[name] != got.get(name)]
    for name in differ:
        print(f"{name}: differs: {want[name]} -> {got.get(name)}")
    print("identical" if not differ else f"{len(differ)} of {len(want)} runs differ")
    return 1 if differ else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.cli_runs", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    mc = sub.add_parser("main-command", help="the README's main command on the report seeds")
    mc.add_argument("--env", default="reacher")
    mc.add_argument("--max-steps", default="200000")
    mc.add_argument("--seed", type=int, default=report.REPORT_SEEDS[0], help="the first report seed")
    mc.add_argument("--seeds", type=int, default=5)
    mc.add_argument("--preset", default="default")
    so = sub.add_parser("seeds-in-one-run", help="--seeds N against N single-seed runs")
    so.add_argument("--env", default="hopper")
    so.add_argument("--max-steps", default="300000")
    so.add_argument("--seeds", type=int, default=5)
    ref = sub.add_parser("reference", help="the reference runs' fingerprints").add_mutually_exclusive_group(
        required=True)
    ref.add_argument("--write", type=Path, help="run the reference runs and write their fingerprints here")
    ref.add_argument("--check", type=Path, help="run them and compare with the fingerprints in this file")
    args = ap.parse_args(argv)
    try:
        return {"main-command": main_command, "seeds-in-one-run": seeds_in_one_run, "reference": reference}[
            args.what](args)
    except report.TuningSeedError as e:
        return harness.error("main-command", str(e))


if __name__ == "__main__":
    sys.exit(main())
