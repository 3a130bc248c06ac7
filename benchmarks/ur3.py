"""UR3 results from a training run: every seed's returned policy on fresh episodes, on the variant it trained on and
on the other one (kinematic grasp <-> contact), side by side.

Per seed: 100 episodes (``--episodes``) on the start states of the run's final evaluation (``train.eval_keys``, never
used in training), mean action, the observation statistics the policy was archived with. Reported: cubes placed
(mean, and the share of episodes with 0, 1, 2, 3), drops, grasps, the closest the gripper came to its target, return,
per seed and mean +- std over seeds; the run's env steps and wall time. ``--table`` prints a table of results files
(the trained-on variant's reward and boxes, how far each run got, both variants' cubes placed), and writes it into
docs/ur3.md between ``<!-- ur3-study -->`` markers.

    python -m benchmarks.ur3 --run runs/ur3/ur3_pick_place_kinematic-2026...   # -> results/ur3-<device>.json
    python -m benchmarks.ur3 --table benchmarks/results/ur3-cpu.json ... --readme docs/ur3.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from benchmarks.harness import error, write_between_markers

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("ur3_pick_place_kinematic", "ur3_pick_place")


def evaluate_run(run_dir: Path, episodes: int, env_names=VARIANTS) -> dict:
    """Every seed's returned policy (the newest checkpoint's archive) on ``episodes`` fresh
    episodes of each of ``env_names``."""
    import jax

    from isl_jax import job, replay, rollout, train

    config = json.loads((run_dir / "config.json").read_text())
    settings, _, _, carry = job.load_run(run_dir)
    archive = carry.isl.archive
    thetas = archive.theta[:, 0]
    stats = jax.tree.map(lambda x: x[:, 0], archive.context) if settings.normalize_obs else None
    keys = train.eval_keys(settings.seed, settings.seeds)
    rcfg = rollout.test_cfg(settings.rollout_config())
    out = {}
    for name in env_names:
        target = dataclasses.replace(settings, env=name).make_env()  # the run's env options too
        policy = rollout.policy_for(target, rcfg)

        def seed_episodes(theta, key, st, target=target, policy=policy):
            ret, _, last = replay.play_episodes(target, rcfg, policy, policy.params(theta),
                                                jax.random.split(key, episodes), st)
            return ret, last["cubes_placed"], last["drops"], last["grasps"], last["closest"]

        got = jax.jit(jax.vmap(seed_episodes))(thetas, keys, stats)
        ret, cubes, drops, grasps, closest = (np.asarray(x, float) for x in got)
        per_seed_cubes = cubes.mean(1)
        out[name] = {
            "cubes_placed": {"per_seed_mean": per_seed_cubes.tolist(), "mean": float(per_seed_cubes.mean()),
                             "std": float(per_seed_cubes.std())},
            "share_of_episodes": {str(n): float((cubes == n).mean()) for n in range(4)},
            "drops_per_episode": float(drops.mean()), "grasps_per_episode": float(grasps.mean()),
            "share_of_episodes_with_a_grasp": float((grasps > 0).mean()),
            # How far it gets: the gripper's closest to its current target (the first cube, nothing grasped), m.
            "closest_distance_m": {"per_seed_mean": closest.mean(1).tolist(), "mean": float(closest.mean())},
            "return": {"per_seed_mean": ret.mean(1).tolist(), "mean": float(ret.mean(1).mean()),
                       "std": float(ret.mean(1).std())}, "episodes_per_seed": episodes}
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    return {"run": str(run_dir.relative_to(ROOT)) if run_dir.is_relative_to(ROOT) else str(run_dir),
            "trained_on": settings.env, "budget": settings.max_steps,
            "settings": {**{k: config["settings"].get(k) for k in ("pop", "split", "seeds", "preset", "test_overlap")},
                         "env_options": config["settings"].get("env_options", {})},
            "env_steps": [int(x) for x in np.asarray(carry.isl.env_steps)],
            **{k: summary.get(k) for k in ("stopped", "run_seconds", "device")},
            "keys": train.eval_keys_note(settings.seed), "fresh_evaluation": out}


def table(paths: list[Path]) -> str:
    """A markdown table of UR3 results files (``--run``'s): the reward and boxes each run trained
    with, how far it got, and its fresh evaluation on the variant it trained on and on the other."""
    head = ("| trained on | reward | near1 / near2 (half size) | env steps per seed | seeds | cubes placed "
            "| episodes with 1 / 2 / 3 cubes | episodes with a grasp | closest approach | on the other variant: "
            "cubes placed, episodes with a grasp | run min | device | file |")
    import inspect

    from envs.ur3_pick_place import UR3PickPlace

    defaults = {k: v.default for k, v in inspect.signature(UR3PickPlace).parameters.items()}

    def cm(box):
        return f"{100 * box[0]:g} cm" if len(set(box)) == 1 else ", ".join(f"{100 * x:g}" for x in box) + " cm"

    rows = [head, "|" + "---|" * (head.count("|") - 1)]
    for path in paths:
        r = json.loads(path.read_text())
        opts = {**defaults, **r["settings"].get("env_options", {})}  # a file without them ran the defaults
        near1, near2 = tuple(opts["near1"]), tuple(opts["near2"])
        box = cm(near1) + ("" if near2 == near1 else " / " + cm(near2))
        ev = r["fresh_evaluation"]
        own = ev[r["trained_on"]]
        other = next(v for k, v in ev.items() if k != r["trained_on"])
        share = own["share_of_episodes"]
        steps = np.asarray(r["env_steps"], float)
        reached = f"{steps.mean() / 1e6:.2f}M" + ("" if r["stopped"] == "budget" else f" of {r['budget'] / 1e6:g}M")
        c = own["cubes_placed"]
        rows.append(
            f"| {r['trained_on']} | {opts['reward']} | {box} | {reached} | {len(steps)} "
            f"| **{c['mean']:.2f} ± {c['std']:.2f}** | {100 * share['1']:.1f}% / {100 * share['2']:.1f}% / "
            f"{100 * share['3']:.1f}% | {100 * own['share_of_episodes_with_a_grasp']:.1f}% "
            f"| {100 * own['closest_distance_m']['mean']:.1f} cm | {other['cubes_placed']['mean']:.2f}, "
            f"{100 * other['share_of_episodes_with_a_grasp']:.1f}% | {r['run_seconds'] / 60:.1f} "
            f"| {r['device']} | `{path.name}` |")
    return "\n".join(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.ur3", description=__doc__.splitlines()[0])
    p.add_argument("--run", help="the training run's folder")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--out", default=None, help="results file (default: results/ur3-<device>.json)")
    p.add_argument("--table", nargs="+", default=None, metavar="FILE",
                   help="print a markdown table of these results files (--run's) and exit")
    p.add_argument("--readme", default=None, help="with --table: also write it into this file's ur3-study markers")
    args = p.parse_args(argv)
    if args.table:
        if missing := [f for f in args.table if not Path(f).is_file()]:
            return error("ur3", f"no such results file: {', '.join(missing)}")
        text = table([Path(f) for f in args.table])
        print(text)
        try:
            if args.readme:
                write_between_markers(Path(args.readme), "ur3-study", text)
        except ValueError as e:
            return error("ur3", str(e))
        return 0
    if not args.run:
        return error("ur3", "give --run or --table")
    run_dir = Path(args.run).resolve()
    if not (run_dir / "config.json").is_file() or args.episodes <= 0:
        return error("ur3", f"{args.run} is not a run folder (no config.json), or --episodes <= 0")
    from isl_jax.train import device_slug

    result = evaluate_run(run_dir, args.episodes)
    path = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / f"ur3-{device_slug()}.json"
    path.write_text(json.dumps(result, indent=1))
    for name, r in result["fresh_evaluation"].items():
        print(f"{name}: cubes placed {r['cubes_placed']['mean']:.2f} +- {r['cubes_placed']['std']:.2f}; "
              f"return {r['return']['mean']:.1f} +- {r['return']['std']:.1f}; shares {r['share_of_episodes']}; "
              f"grasps {r['grasps_per_episode']:.2f}/episode; closest {100 * r['closest_distance_m']['mean']:.1f} cm")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
