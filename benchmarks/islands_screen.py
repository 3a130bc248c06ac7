"""A screen of independent lineages within a seed ("islands"), read off one finished ablation cell that ran
I times the seeds at 1/I of the budget: seeds ``I*j .. I*j + I - 1`` of that run play the islands of seed j.
Each island's returned policy is its own final selection's pick; seed j returns the island whose pick scored
highest over the selection's episodes (its own keys), and is scored by that island's fresh evaluation. The
steps per seed are the paper's budget: I islands of 1/I each, their selections included.

    python -m benchmarks.islands_screen --results results/islands-screen-cpu.json --task halfcheetah \
        --variant VARIANT --islands 2 [--out results/islands-screen-<task>-cpu.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def pick_islands(selected_best, fresh, islands: int) -> dict:
    """``selected_best [S*I]``: each island's best mean over its final selection; ``fresh [S*I]``: its fresh mean.
    Seed j returns the island of the highest selection mean among ``I*j .. I*j + I - 1``."""
    best = np.asarray(selected_best, float).reshape(-1, islands)
    fresh = np.asarray(fresh, float).reshape(-1, islands)
    picked = best.argmax(axis=1)
    per_seed = fresh[np.arange(len(fresh)), picked]
    return {"islands": islands, "picked": picked.tolist(), "per_seed_mean": per_seed.tolist(),
            "mean": float(per_seed.mean()), "std": float(per_seed.std()),
            "island_fresh": fresh.tolist(), "island_selected": best.tolist()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.islands_screen")
    ap.add_argument("--results", required=True)
    ap.add_argument("--task", required=True)
    ap.add_argument("--variant", required=True)
    ap.add_argument("--islands", type=int, default=2)
    ap.add_argument("--runs", default="runs/islands", help="parent of the cell's run folder")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    cell = json.loads(Path(args.results).read_text())["cells"][args.task][args.variant]
    folder = Path(args.runs) / f"{args.task}--{args.variant}" / cell["run_folder"]
    summary = json.loads((folder / "summary.json").read_text())
    if "final_select" not in summary:
        raise SystemExit("islands_screen: the cell ran without --final-select; each island needs its own pick")
    selected = [max(row) for row in summary["final_select"]["means"]]
    out = pick_islands(selected, cell["final_eval"]["per_seed_mean"], args.islands)
    out.update({"task": args.task, "variant": args.variant, "device": cell["device"],
                "env_steps_per_island": cell["env_steps"], "episodes": cell["final_eval"]["episodes"],
                "note": "seed j returns the island (of seeds I*j..I*j+I-1 of the cell) whose final selection "
                        "scored highest; its fresh evaluation is seed j's return"})
    print(f"{args.task} {args.variant}, {args.islands} islands: {out['mean']:.0f} +- {out['std']:.0f} "
          f"(per seed {', '.join(f'{x:.0f}' for x in out['per_seed_mean'])}; picked {out['picked']})")
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
