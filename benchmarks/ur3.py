"""UR3 results from a training run: every seed's returned policy on fresh episodes, on the variant
it trained on and on the other one (kinematic grasp <-> contact), side by side.

Per seed: 100 episodes (``--episodes``) on the start states of the run's final evaluation
(``train.eval_keys``, never used in training), mean action, with the observation statistics the
policy was archived with. Reported: cubes placed (mean, and the share of episodes with 0, 1, 2, 3),
drops, grasps, the closest the gripper came to its target, return, per seed and mean +- std over
seeds; the run's env steps and wall time.

    python -m benchmarks.ur3 --run runs/ur3/ur3_pick_place_kinematic-2026...   # -> results/ur3-<device>.json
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
    import jax

    from isl_jax import replay, rollout, train
    from isl_jax.settings import Settings

    config = json.loads((run_dir / "config.json").read_text())
    settings = Settings.from_run(config["settings"]).resolved()
    env = settings.make_env()
    trainer = train.make_trainer(env, settings.isl_config(), settings.rollout_config(), settings.chunk)
    manager = train._checkpoint_manager(run_dir)
    carry, _, _ = train.restore_checkpoint(manager, trainer.init(train.seed_keys(settings.seed, settings.seeds)))
    manager.close()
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
        "settings": {k: config["settings"].get(k) for k in ("pop", "split", "seeds", "preset", "test_overlap")},
        "env_steps": summary.get("env_steps"),
        "budget": settings.max_steps,
        "stopped": summary.get("stopped"),
        "run_seconds": summary.get("run_seconds"),
        "device": summary.get("device"),
        "keys": train.eval_keys_note(settings.seed),
        "fresh_evaluation": out,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.ur3", description=__doc__.splitlines()[0])
    p.add_argument("--run", required=True, help="the training run's folder")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--out", default=None, help="results file (default: results/ur3-<device>.json)")
    args = p.parse_args(argv)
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
