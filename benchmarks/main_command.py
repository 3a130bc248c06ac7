"""The README's main command, ``python -m isl_jax.run --env reacher --max-steps 200000``, once per
report seed (``--seed 1000 .. 1004``, ``benchmarks/seeds.py``), each scored by its own final evaluation
(100 fresh episodes): ``benchmarks/results/main-command-<env>-<preset>-report-<device>.json``, mean ±
sample std over the seeds and the 95% interval of the mean.

    python -m benchmarks.main_command --seeds 5 [--preset paper]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks import harness, table1
from benchmarks import seeds as report

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.main_command")
    ap.add_argument("--env", default="reacher")
    ap.add_argument("--max-steps", default="200000")
    ap.add_argument("--seed", type=int, default=report.REPORT_SEEDS[0], help="the first report seed")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--preset", default="default")
    args = ap.parse_args(argv)
    try:
        seeds = report.check_report(range(args.seed, args.seed + args.seeds))
    except report.TuningSeedError as e:
        return harness.error("main_command", str(e))
    runs = []
    with tempfile.TemporaryDirectory() as out:
        for seed in seeds:
            cmd = [sys.executable, "-m", "isl_jax.run", "--env", args.env, "--max-steps", args.max_steps,
                   "--seed", str(seed), "--preset", args.preset, "--quiet", "--out", out]
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
            last = proc.stdout.strip().splitlines()[-1]
            (folder,) = [p for p in Path(out).iterdir() if p.is_dir() and p.name not in {r["folder"] for r in runs}]
            summary = json.loads((folder / "summary.json").read_text())
            runs.append({"seed": seed, "folder": folder.name, "final_eval": summary["final_eval"]["mean"],
                         "archived_best_test_return": summary["best_test_return"][0],
                         "run_seconds": summary["run_seconds"], "jit_seconds": summary["jit_seconds"],
                         "device": summary["device"], "last_line": last.split(";")[0]})
            print(runs[-1]["last_line"], flush=True)
    finals = np.array([r["final_eval"] for r in runs])
    device = runs[0]["device"].split(":")[-1].replace(" ", "-")
    lo, hi = table1.interval(finals)
    result = {"command": f"python -m isl_jax.run --env {args.env} --max-steps {args.max_steps} --preset {args.preset}",
              "train_seeds": seeds, "final_eval_mean": float(finals.mean()),
              "final_eval_std_over_seeds": float(finals.std(ddof=1)), "ci95": [lo, hi],
              "episodes_per_seed": 100, "runs": runs}
    path = ROOT / "benchmarks" / "results" / f"main-command-{args.env}-{args.preset}-report-{device}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"{args.env} ({args.preset}): final evaluation {finals.mean():.2f} +- {finals.std(ddof=1):.2f} "
          f"[{lo:.2f}, {hi:.2f}] over report seeds {seeds[0]}-{seeds[-1]}; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
