"""Issue W's item 4: ``--seeds N`` against N single-seed runs of the same command, side by side on this device.

    python -m benchmarks.seeds_in_one_run --env hopper --max-steps 300000 --seeds 5

Runs ``python -m isl_jax.run --env ENV --max-steps M --seeds N`` once, then the same command with
``--seeds 1 --seed i`` for i < N, one after another; records each run's run and compile seconds (its
``summary.json``) and wall time: ``benchmarks/results/seeds-in-one-run-<env>-<device>.json``. On a CPU the
job runs a run's seeds one after another inside one program (``job.compile_chunk``), compiled once.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(args: list[str], out: str) -> dict:
    t0 = time.time()
    subprocess.run([sys.executable, "-m", "isl_jax.run", *args, "--quiet", "--out", out], cwd=ROOT, check=True,
                   capture_output=True, text=True)
    wall = time.time() - t0
    folder = max(Path(out).iterdir(), key=lambda p: p.stat().st_mtime)
    s = json.loads((folder / "summary.json").read_text())
    return {"args": args, "wall_seconds": wall, "run_seconds": s["run_seconds"], "jit_seconds": s["jit_seconds"],
            "env_steps": s["env_steps"], "final_eval": s["final_eval"]["per_seed_mean"], "device": s["device"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.seeds_in_one_run")
    ap.add_argument("--env", default="hopper")
    ap.add_argument("--max-steps", default="300000")
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args(argv)
    base = ["--env", args.env, "--max-steps", args.max_steps]
    with tempfile.TemporaryDirectory() as out:
        together = _run([*base, "--seeds", str(args.seeds)], out)
        apart = [_run([*base, "--seeds", "1", "--seed", str(i)], out) for i in range(args.seeds)]
    total = lambda runs, k: sum(r[k] for r in runs)  # noqa: E731
    result = {"command": f"python -m isl_jax.run --env {args.env} --max-steps {args.max_steps}",
              "one_run": together, "single_seed_runs": apart,
              "run_seconds": {"one_run": together["run_seconds"], "single_seed_runs": total(apart, "run_seconds")},
              "wall_seconds": {"one_run": together["wall_seconds"], "single_seed_runs": total(apart, "wall_seconds")},
              "device": together["device"]}
    device = together["device"].split(":")[-1].replace(" ", "-")
    path = ROOT / "benchmarks" / "results" / f"seeds-in-one-run-{args.env}-{device}.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"{args.env}: --seeds {args.seeds}: {together['run_seconds']:.0f} s run + {together['jit_seconds']:.0f} s "
          f"compile ({together['wall_seconds']:.0f} s wall); {args.seeds} single-seed runs: "
          f"{total(apart, 'run_seconds'):.0f} s run + {total(apart, 'jit_seconds'):.0f} s compile "
          f"({total(apart, 'wall_seconds'):.0f} s wall); wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
