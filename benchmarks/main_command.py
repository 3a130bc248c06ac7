"""The README's main command, ``python -m isl_jax.run --env reacher --max-steps 200000``, once per
seed (``--seed 0 .. N-1``), each scored by its own final evaluation (100 fresh episodes):
``benchmarks/results/main-command-<env>-<device>.json``.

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

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.main_command")
    ap.add_argument("--env", default="reacher")
    ap.add_argument("--max-steps", default="200000")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--preset", default="default")
    args = ap.parse_args(argv)
    runs = []
    with tempfile.TemporaryDirectory() as out:
        for seed in range(args.seeds):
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
    result = {"command": f"python -m isl_jax.run --env {args.env} --max-steps {args.max_steps} --preset {args.preset}",
              "final_eval_mean": float(finals.mean()), "final_eval_std_over_seeds": float(finals.std()),
              "episodes_per_seed": 100, "runs": runs}
    path = ROOT / "benchmarks" / "results" / f"main-command-{args.env}-{args.preset}-{device}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"{args.env} ({args.preset}): final evaluation {finals.mean():.2f} +- {finals.std():.2f} over "
          f"{args.seeds} seeds; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
