"""How much of a test return is the start state: every archived policy of a finished run's seeds
on the same fresh episodes (the final evaluation's keys), and the spread of one return against
the spread of two policies' difference on the same start state.

    python -m benchmarks.archive_spread --run RUN_DIR --out results/archive-spread-<env>-<device>.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import jax
import numpy as np

from isl_jax import job, train

PERCENTILES = (0, 10, 25, 50, 75, 90, 100)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.archive_spread")
    ap.add_argument("--run", required=True)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    run = Path(args.run)
    settings, env, trainer, carry = job.load_run(run)
    archive = carry.isl.archive
    seeds, k = archive.test_fitness.shape
    keys = train.eval_keys(settings.seed, seeds)
    evaluate = jax.jit(lambda th, st: train.evaluate_policies(env, trainer.rollout_cfg, th, keys, args.episodes, st)[0])
    entry = [(archive.theta[:, j], jax.tree.map(lambda x, j=j: x[:, j], archive.context)) for j in range(k)]
    returns = np.stack([np.asarray(evaluate(th, st)) for th, st in entry], 1)  # [S, K, N]
    per_seed = []
    for s in range(seeds):
        diff = returns[s, 0] - returns[s, 1]
        per_seed.append({"return_std": float(returns[s, 0].std()), "paired_difference_std": float(diff.std()),
                         "correlation": float(np.corrcoef(returns[s, 0], returns[s, 1])[0, 1]),
                         "fresh_mean_per_archived_entry": returns[s].mean(1).tolist(),
                         # Where the returned policy's (entry 0's) episodes lie: a bimodal policy, fast from
                         # most start states and failing from some, shows as a low tail under a high median.
                         "best_percentiles": dict(zip(PERCENTILES, np.percentile(returns[s, 0], PERCENTILES).tolist(),
                                                      strict=True))})
    result = {"run": str(run), "env": settings.env, "paired_tests": settings.paired_tests,
              "device": jax.devices()[0].platform, "episodes": args.episodes, "per_seed": per_seed,
              "note": "entries 0 and 1 of each seed's archive on the final evaluation's episodes, mean action"}
    summary = run / "summary.json"
    selection = json.loads(summary.read_text()).get("final_select") if summary.is_file() else None
    if selection is not None:
        result["final_select"] = selection_effect(selection, returns.mean(2))
    Path(args.out).write_text(json.dumps(result, indent=1))
    for s, r in enumerate(per_seed):
        pct = ", ".join(f"p{q} {v:.0f}" for q, v in r["best_percentiles"].items())
        print(s, f"return std {r['return_std']:.2f}, paired difference std {r['paired_difference_std']:.2f}, "
              f"correlation {r['correlation']:.2f}; best's episodes: {pct}")
    return 0


def selection_effect(selection: dict, fresh) -> dict:
    """A ``--final-select`` run's pick against what the archive alone would have returned (its entry of the
    best archived score), both on the final evaluation's episodes: ``fresh [S, K]`` holds the fresh means of
    the archive as it stands after the selection (ordered by the selection's means, best first)."""
    means, scores = np.asarray(selection["means"]), np.asarray(selection["archived_scores"])
    order = np.argsort(-np.where(np.isfinite(scores), means, -np.inf), axis=1, kind="stable")  # old index at j
    position = np.argsort(order, axis=1)  # old index -> its place after the selection
    by_test = np.argmax(scores, axis=1)
    fresh = np.asarray(fresh)
    picked = fresh[:, 0]
    unselected = fresh[np.arange(len(fresh)), position[np.arange(len(fresh)), by_test]]
    return {"episodes": selection["episodes"], "picked": selection["picked"], "by_test": by_test.tolist(),
            "fresh_picked": picked.tolist(), "fresh_by_test": unselected.tolist(),
            "fresh_picked_mean": float(picked.mean()), "fresh_by_test_mean": float(unselected.mean()),
            "note": "fresh means on the final evaluation's episodes of the selection's pick and of the entry the "
                    "archive's own scores rank first (the returned policy without --final-select)"}


if __name__ == "__main__":
    raise SystemExit(main())
