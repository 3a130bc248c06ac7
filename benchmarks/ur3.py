"""UR3 results from a training run: every seed's returned policy on fresh episodes, on the variant
it trained on and on the other one (kinematic grasp <-> contact), side by side.

Per seed: 100 episodes (``--episodes``) on the start states of the run's final evaluation
(``train.eval_keys``, never used in training), mean action, with the observation statistics the
policy was archived with. Reported: cubes placed (mean, and the share of episodes with 0, 1, 2, 3),
drops, grasps, the closest the gripper came to its target, return, per seed and mean +- std over
seeds; the run's env steps and wall time.

    python -m benchmarks.ur3 --run runs/ur3/ur3_pick_place_kinematic-2026...   # -> results/ur3-<device>.json

A learning curve of cubes placed against env steps: while a run trains, ``--watch`` copies each of
its checkpoints as it is written (the run keeps only its last two) into a folder of one-checkpoint
run folders; ``--curve`` then evaluates each of them on fresh episodes (the trained-on variant) and
writes the points and a PNG.

    python -m benchmarks.ur3 --watch runs/abl/ur3_pick_place_kinematic--default --into runs/ur3-snapshots
    python -m benchmarks.ur3 --curve runs/ur3-snapshots --episodes 20 --out benchmarks/results/ur3-curve-cpu.json

A table of results files (the trained-on variant's reward and boxes, how far each run got, both
variants' cubes placed), printed and written into docs/ur3.md between ``<!-- ur3-study -->`` markers:

    python -m benchmarks.ur3 --table benchmarks/results/ur3-cpu.json ... --readme docs/ur3.md
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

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
            "drops_per_episode": float(drops.mean()),
            "grasps_per_episode": float(grasps.mean()),
            "share_of_episodes_with_a_grasp": float((grasps > 0).mean()),
            # How far it gets: the closest the gripper came to its current target (the first cube,
            # while nothing is grasped), per seed, in m.
            "closest_distance_m": {"per_seed_mean": closest.mean(1).tolist(), "mean": float(closest.mean())},
            "return": {"per_seed_mean": ret.mean(1).tolist(), "mean": float(ret.mean(1).mean()),
                       "std": float(ret.mean(1).std())},
            "episodes_per_seed": episodes,
        }
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    return {
        "run": str(run_dir.relative_to(ROOT)) if run_dir.is_relative_to(ROOT) else str(run_dir),
        "trained_on": settings.env,
        "settings": {**{k: config["settings"].get(k) for k in ("pop", "split", "seeds", "preset", "test_overlap")},
                     "env_options": config["settings"].get("env_options", {})},
        "env_steps": [int(x) for x in np.asarray(carry.isl.env_steps)],
        "budget": settings.max_steps,
        "stopped": summary.get("stopped"),
        "run_seconds": summary.get("run_seconds"),
        "device": summary.get("device"),
        "keys": train.eval_keys_note(settings.seed),
        "fresh_evaluation": out,
    }


def snapshot(run_dir: Path, into: Path) -> list[int]:
    """Copy each finished checkpoint of ``run_dir`` not yet in ``into`` as a run folder of its
    own (``config.json`` and that one checkpoint); the steps copied."""
    import shutil

    copied = []
    for ck in sorted((run_dir / "checkpoints").glob("*")):
        dest = into / f"step-{ck.name.zfill(6)}"
        if not ck.name.isdigit() or not (ck / "commit_success.txt").is_file() or dest.exists():
            continue
        tmp = into / f".tmp-{ck.name}"
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            shutil.copytree(ck, tmp / "checkpoints" / ck.name)
        except (FileNotFoundError, shutil.Error):  # removed by the run meanwhile (it keeps two)
            shutil.rmtree(tmp, ignore_errors=True)
            continue
        shutil.copy2(run_dir / "config.json", tmp / "config.json")
        tmp.rename(dest)
        copied.append(int(ck.name))
    return copied


def watch(parent: Path, into: Path, every_s: float) -> None:
    """Snapshot the newest run folder under ``parent`` (or ``parent`` itself, if it is one) every
    ``every_s`` seconds until its run has stopped at its budget."""
    import time

    while True:
        runs = [parent] if (parent / "config.json").is_file() else sorted(
            f.parent for f in parent.glob("*/config.json"))
        if runs:
            run = runs[-1]
            for step in snapshot(run, into):
                print(f"copied checkpoint {step} of {run.name}", flush=True)
            summary = run / "summary.json"
            if summary.is_file() and json.loads(summary.read_text()).get("stopped") == "budget":
                snapshot(run, into)
                return
        time.sleep(every_s)


def learning_curve(snapshots: Path, episodes: int) -> dict:
    """Cubes placed, grasps, closest approach and return of every snapshot's policies on fresh
    episodes of the variant they trained on, by env steps."""
    points = []
    for folder in sorted(f.parent for f in snapshots.glob("*/config.json")):
        config = json.loads((folder / "config.json").read_text())
        r = evaluate_run(folder, episodes, (config["settings"]["env"],))
        ev = next(iter(r["fresh_evaluation"].values()))
        points.append({"env_steps_mean": float(np.mean(r["env_steps"])), "env_steps": r["env_steps"],
                       "cubes_placed": ev["cubes_placed"], "share_of_episodes_with_a_grasp":
                       ev["share_of_episodes_with_a_grasp"], "closest_distance_m": ev["closest_distance_m"],
                       "return": ev["return"], "snapshot": folder.name})
        print(f"{points[-1]['env_steps_mean']:,.0f} steps: cubes {ev['cubes_placed']['mean']:.2f}, grasp share "
              f"{ev['share_of_episodes_with_a_grasp']:.2f}, closest {100 * ev['closest_distance_m']['mean']:.1f} cm, "
              f"return {ev['return']['mean']:.1f}", flush=True)
    from isl_jax.train import device_name, eval_keys_note

    return {"snapshots": str(snapshots), "episodes_per_seed": episodes, "device": device_name(),
            "keys": eval_keys_note(0), "points": points}


def plot_curve(curve: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = curve["points"]
    x = [p["env_steps_mean"] / 1e6 for p in pts]
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.2))
    axes[1].plot(x, [100 * p["share_of_episodes_with_a_grasp"] for p in pts], marker="o", ms=3)
    axes[1].set_ylabel("episodes with a grasp (%, all seeds)")
    for ax, key, label, scale in ((axes[0], "cubes_placed", "cubes placed per episode", 1),
                                  (axes[2], "closest_distance_m", "closest approach (cm)", 100),
                                  (axes[3], "return", "return", 1)):
        per_seed = np.array([p[key]["per_seed_mean"] for p in pts]) * scale
        m, sd = per_seed.mean(1), per_seed.std(1)
        ax.plot(x, m, marker="o", ms=3)
        ax.fill_between(x, m - sd, m + sd, alpha=0.2)
        ax.set_ylabel(label)
    for ax in axes:
        ax.set_xlabel("env steps per seed (M)")
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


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
    p.add_argument("--watch", default=None, help="a run folder (or its parent) to copy checkpoints from as it trains")
    p.add_argument("--into", default=None, help="with --watch: the snapshots' folder")
    p.add_argument("--every", type=float, default=2.0, help="with --watch: minutes between looks")
    p.add_argument("--curve", default=None, help="a snapshots' folder (--watch's --into) to evaluate as a curve")
    p.add_argument("--title", default=None, help="with --curve: the plot's title")
    p.add_argument("--table", nargs="+", default=None, metavar="FILE",
                   help="print a markdown table of these results files (--run's) and exit")
    p.add_argument("--readme", default=None,
                   help="with --table: also write it into this file between <!-- ur3-study --> markers")
    args = p.parse_args(argv)
    if args.table:
        paths = [Path(f) for f in args.table]
        missing = [str(f) for f in paths if not f.is_file()]
        if missing:
            print(f"ur3: error: no such results file: {', '.join(missing)}", file=sys.stderr)
            return 2
        text = table(paths)
        print(text)
        if args.readme:
            readme = Path(args.readme)
            start, end = "<!-- ur3-study -->", "<!-- /ur3-study -->"
            doc = readme.read_text()
            if start not in doc or end not in doc:
                print(f"ur3: error: {readme} has no {start} ... {end} markers", file=sys.stderr)
                return 2
            before, rest = doc.split(start, 1)
            readme.write_text(before + start + "\n" + text + "\n" + end + rest.split(end, 1)[1])
        return 0
    if args.watch:
        if not args.into or args.every <= 0:
            print("ur3: error: --watch needs --into and a positive --every", file=sys.stderr)
            return 2
        watch(Path(args.watch), Path(args.into), 60 * args.every)
        return 0
    if args.curve:
        snaps = Path(args.curve)
        if not any(snaps.glob("*/config.json")) or args.episodes <= 0 or not args.out:
            print(f"ur3: error: {args.curve} holds no snapshots, or --episodes <= 0, or no --out", file=sys.stderr)
            return 2
        curve = learning_curve(snaps, args.episodes)
        out = Path(args.out)
        out.write_text(json.dumps(curve, indent=1))
        title = args.title or f"UR3 ({snaps.name})"
        plot_curve(curve, out.with_suffix(".png"), f"{title}: {args.episodes} fresh episodes per seed and point, "
                   "mean ± std over seeds")
        print(f"wrote {out} and {out.with_suffix('.png')}")
        return 0
    if not args.run:
        print("ur3: error: give --run, --watch or --curve", file=sys.stderr)
        return 2
    run_dir = Path(args.run).resolve()
    if not (run_dir / "config.json").is_file() or args.episodes <= 0:
        print(f"ur3: error: {args.run} is not a run folder (no config.json), or --episodes <= 0", file=sys.stderr)
        return 2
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
