"""Reference runs: a change that must not move a number is checked by these runs' fingerprints before and after
it, on the same machine (point, reacher and hopper at a short budget, the ``default`` and ``paper`` presets, and
point with the ``recipe`` (the hybrid); 2 seeds each, run through the CLI as a user runs it).

    python -m benchmarks.reference --write benchmarks/results/reference-cpu.json   # before the change
    python -m benchmarks.reference --check benchmarks/results/reference-cpu.json   # after: exit 1 on a difference

A run's fingerprint is the SHA-256 of its metrics (every line of ``metrics.jsonl`` and ``true_curve.jsonl``
without its wall time), of its final evaluation (without its time) and of its policy's bytes (``best_policy.msgpack``,
``obs_stats.msgpack``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUDGET = {"point": 20_000, "reacher": 20_000, "hopper": 30_000}
# (env, preset, budget); the recipe (the hybrid, ISL + ARS update) needs room for its final selection.
RUNS = [(env, preset, BUDGET[env]) for env in BUDGET for preset in ("default", "paper")] + [("point", "recipe", 30_000)]
TIMES = ("wall_time", "elapsed", "run_seconds", "jit_seconds", "seconds")


def _lines(path: Path) -> list[dict]:
    if not path.exists():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [{k: v for k, v in row.items() if k not in TIMES} for row in rows]


def fingerprint(folder: Path) -> dict:
    """What a run computed, each part hashed: its metrics, its final evaluation and its policy's bytes."""
    summary = json.loads((folder / "summary.json").read_text())

    def sha(data: bytes) -> str:
        return hashlib.sha256(data).hexdigest()[:16]

    parts = {
        "metrics": sha(json.dumps([_lines(folder / "metrics.jsonl"), _lines(folder / "true_curve.jsonl")],
                                  sort_keys=True).encode()),
        "final_eval": sha(json.dumps({k: v for k, v in summary["final_eval"].items() if k not in TIMES},
                                     sort_keys=True).encode()),
        "policy": sha(b"".join((folder / n).read_bytes() for n in ("best_policy.msgpack", "obs_stats.msgpack")
                               if (folder / n).exists())),
    }
    return {**parts, "final_eval_mean": summary["final_eval"]["mean"], "device": summary["device"]}


def run_all() -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for env, preset, budget in RUNS:
            parent = Path(tmp) / f"{env}-{preset}"
            cmd = [sys.executable, "-m", "isl_jax.run", "--env", env, "--preset", preset, "--seeds", "2",
                   "--max-steps", str(budget), "--quiet", "--out", str(parent)]
            subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
            (folder,) = [p for p in parent.iterdir() if p.is_dir()]
            out[f"{env}/{preset}"] = fingerprint(folder)
            print(f"{env}/{preset}: {out[f'{env}/{preset}']}", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.reference")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", type=Path, help="run the reference runs and write their fingerprints here")
    what.add_argument("--check", type=Path, help="run them and compare with the fingerprints in this file")
    args = ap.parse_args(argv)
    if args.check and not args.check.exists():
        print(f"reference: error: no such file {args.check}", file=sys.stderr)
        return 2
    got = run_all()
    if args.write:
        args.write.write_text(json.dumps({"runs": got, "note": __doc__.split("\n\n")[0]}, indent=1) + "\n")
        print(f"wrote {args.write}")
        return 0
    want = json.loads(args.check.read_text())["runs"]
    differ = [name for name in want if want[name] != got.get(name)]
    for name in differ:
        print(f"{name}: differs: {want[name]} -> {got.get(name)}")
    print("identical" if not differ else f"{len(differ)} of {len(want)} runs differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
