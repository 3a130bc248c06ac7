"""What each seed's returned policy does on a locomotion task: its torso's tilt and forward speed over fresh
episodes (the final evaluation's keys, mean action), so that a slow return reads as a slow upright gait, a flip
(running on its back) or a fall; and for the episodes the task ends early, when they end, whether on the back and
how high the body started. Planar tasks (halfcheetah, hopper, walker2d) tilt by their pitch; ant by the angle of its
torso's up axis. ``--zero`` plays zero actions on the same episodes instead: what the task's resets do to a body that
does nothing (on ant some resets throw it out of its healthy height within a few steps). ``--perturb R`` asks whether
a policy nearby could do better from those resets: N policies theta + U(-R, R) (ISL's absolute imitation noise) play
the first ``--horizon`` steps of the same episodes; per seed, how many of the episodes the returned policy ends by
then each one saves, and how many of the others it ends. ``--open-loop N`` asks whether any actions at all could:
on the episodes zero actions end within ``--horizon`` steps, N random action sequences (each step's action
uniform in [-A, A] for each joint, A uniform in [0, 1] per sequence) from the same resets; how many of those
episodes at least one sequence plays through, and the share of sequences that do.

    python -m benchmarks.gait --run RUN_DIR --out results/gait-<env>-<device>.json [--zero | --perturb R |
        --open-loop N]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from isl_jax import job, rollout, train

PLANAR = ("halfcheetah", "hopper", "walker2d")  # q[0] the root's x, q[2] its pitch (rooty)
FREE = ("ant",)  # a free joint: q[0:3] the torso's position, q[3:7] its orientation (w, x, y, z)


def tilt(q):
    """A free body's angle from upright (rad; > pi/2 on its back): its up axis against the world's."""
    x, y = q[4], q[5]
    return jnp.arccos(jnp.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.gait")
    ap.add_argument("--run", required=True)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--skip", type=int, default=200, help="steps left out at each episode's start")
    ap.add_argument("--out", required=True)
    ap.add_argument("--zero", action="store_true", help="zero actions instead of the policy, on the same episodes")
    ap.add_argument("--seed", type=int, default=0, help="the perturbations' key, with --perturb")
    ap.add_argument("--perturb", type=float, default=0.0,
                    help="R > 0: the early ends against N policies theta + U(-R, R) over the first --horizon steps")
    ap.add_argument("--perturbations", type=int, default=32, help="N, with --perturb")
    ap.add_argument("--horizon", type=int, default=60, help="steps played, with --perturb or --open-loop")
    ap.add_argument("--open-loop", type=int, default=0,
                    help="N > 0: N random action sequences on the episodes zero actions end within --horizon steps")
    args = ap.parse_args(argv)
    settings, env, trainer, carry = job.load_run(Path(args.run))
    if settings.env not in PLANAR + FREE:
        raise SystemExit(f"gait: {settings.env} is not a locomotion task ({', '.join(PLANAR + FREE)})")
    angle = (lambda q: jnp.abs(q[2])) if settings.env in PLANAR else tilt
    height = 1 if settings.env in PLANAR else 2  # the root's z (planar: rootz, q[1]; ant: the torso's, q[2])
    archive = carry.isl.archive
    seeds = archive.test_fitness.shape[0]
    cfg, policy = rollout.true_reward(trainer.rollout_cfg), trainer.policy
    length = settings.episode_length

    def seed_episodes(theta, stats, key):
        act = rollout.agent_act(policy, theta, True, stats if cfg.normalize_obs else None)
        if args.zero:
            act = lambda key, obs: jnp.zeros((env.action_size,))  # noqa: E731

        def one(k):
            pose = lambda s, _: (angle(s.pipeline_state.q), s.pipeline_state.qd[0])  # noqa: E731
            ep = rollout.play(k, env, act, length, trace=pose)
            return ep.ret, ep.steps, (ep.start.pipeline_state.q[height], ep.trace)

        return jax.vmap(one)(rollout.agent_keys(key, args.episodes, cfg))

    stats = jax.tree.map(lambda x: x[:, 0], archive.context)
    if args.perturb > 0:
        return perturbed(args, settings, env, policy, cfg, archive.theta[:, 0], stats, seeds)
    if args.open_loop > 0:
        return open_loop(args, settings, env, cfg, seeds)
    returns, steps, (start_z, (tilts, speed)) = jax.jit(jax.vmap(seed_episodes))(
        archive.theta[:, 0], stats, train.eval_keys(settings.seed, seeds))
    returns, steps, start_z, tilts, speed = (np.asarray(x) for x in (returns, steps, start_z, tilts, speed))
    per_seed = []
    for s in range(seeds):
        window = np.arange(length)[None] < steps[s][:, None]  # alive steps only
        window[:, : args.skip] = False
        mean = lambda x, w=window: float((x * w).sum() / max(w.sum(), 1))  # noqa: E731
        per_episode = (speed[s] * window).sum(1) / np.maximum(window.sum(1), 1)
        early = steps[s] < length
        last = tilts[s][np.arange(args.episodes), np.maximum(steps[s], 1) - 1]  # the tilt at each episode's end
        per_seed.append({"return": float(returns[s].mean()), "length": float(steps[s].mean()),
                         "tilt_mean": mean(tilts[s]), "flipped_share": mean(tilts[s] > math.pi / 2),
                         "speed_mean": mean(speed[s]), "speed_per_episode_std": float(per_episode.std()),
                         "ended_early": int(early.sum()),
                         "ended_early_on_back": int((early & (last > math.pi / 2)).sum()),
                         "ended_early_steps": [int(x) for x in steps[s][early]],
                         "return_full_length": float(returns[s][~early].mean()) if (~early).any() else None,
                         "return_ended_early": float(returns[s][early].mean()) if early.any() else None,
                         "start_height_full_length": float(start_z[s][~early].mean()) if (~early).any() else None,
                         "start_height_ended_early": float(start_z[s][early].mean()) if early.any() else None})
    result = {"run": str(args.run), "env": settings.env, "device": jax.devices()[0].platform,
              "episodes": args.episodes, "skip": args.skip, "actions": "zero" if args.zero else "policy",
              "per_seed": per_seed,
              "note": ("zero actions (--zero)" if args.zero else "each seed's returned policy, mean action") +
                      " on episodes from the final evaluation's per-seed keys; "
                      "tilt: the torso's angle from upright (rad; planar tasks: |pitch|, the root's rotation about y; "
                      "ant: the angle of the torso's up axis from the world's; > pi/2 on its back); speed: the "
                      "root's x velocity (m/s); both averaged over the alive steps after the first `skip`; "
                      "ended_early: episodes the task ended before their length, ended_early_on_back: of them, "
                      "those on the torso's back at the last step, ended_early_steps: their lengths; "
                      "return_full_length and return_ended_early: the mean return of the episodes that ran their "
                      "length and of the others; start_height_*: the root's height at reset (ant: the torso's z), "
                      "their mean"}
    Path(args.out).write_text(json.dumps(result, indent=1))
    for s, r in enumerate(per_seed):
        print(s, f"return {r['return']:.0f}, length {r['length']:.0f}, tilt {r['tilt_mean']:.2f} rad, "
              f"on its back {r['flipped_share']:.0%}, speed {r['speed_mean']:.2f} m/s, ended early "
              f"{r['ended_early']} ({r['ended_early_on_back']} on the back)")
    return 0


def perturbed(args, settings, env, policy, cfg, theta, stats, seeds) -> int:
    """``--perturb``: the returned policy and N policies around it over the first ``horizon`` steps of the same
    episodes (the final evaluation's keys): which episodes each ends by then."""
    n, horizon = args.perturbations, args.horizon

    def lengths(th, st, key):
        act = rollout.agent_act(policy, th, True, st if cfg.normalize_obs else None)
        return jax.vmap(lambda k: rollout.play(k, env, act, horizon).steps)(rollout.agent_keys(key, args.episodes, cfg))

    def seed_lengths(th, st, key):
        noise = jax.random.uniform(jax.random.key(args.seed), (n, th.shape[0]), minval=-args.perturb,
                                   maxval=args.perturb)
        both = jnp.concatenate([th[None], th[None] + noise])
        return jax.vmap(lengths, in_axes=(0, None, None))(both, st, key)

    steps = np.asarray(jax.jit(jax.vmap(seed_lengths))(theta, stats, train.eval_keys(settings.seed, seeds)))
    per_seed = []
    for s in range(seeds):
        ended = steps[s] < horizon  # [1 + n, episodes]
        saved = (ended[0] & ~ended[1:]).sum(1)
        ends = (~ended[0] & ended[1:]).sum(1)
        per_seed.append({"ended": int(ended[0].sum()), "saved_mean": float(saved.mean()), "saved_max": int(saved.max()),
                         "ends_mean": float(ends.mean()), "net_mean": float((saved - ends).mean()),
                         "net_max": int((saved - ends).max()),
                         "saved_by_any": int((ended[0] & ~ended[1:].all(0)).sum())})
        r = per_seed[-1]
        print(s, f"ended within {horizon} steps: {r['ended']} of {args.episodes}; a perturbed policy saves "
              f"{r['saved_mean']:.1f} of them (at most {r['saved_max']}) and ends {r['ends_mean']:.1f} of the others")
    result = {"run": str(args.run), "env": settings.env, "device": jax.devices()[0].platform,
              "episodes": args.episodes, "horizon": horizon, "perturb": args.perturb, "perturbations": n,
              "noise_seed": args.seed, "per_seed": per_seed,
              "note": ("each seed's returned policy (mean action) and N policies theta + U(-R, R) on its theta, over "
                       "the first `horizon` steps of episodes from the final evaluation's per-seed keys; ended: the "
                       "episodes the returned policy ends within them; saved: of those, the ones a perturbed policy "
                       "plays through (mean and max over the N), saved_by_any: those some perturbed policy plays "
                       "through; ends: the returned policy's other episodes a perturbed policy ends; "
                       "net: saved - ends")}
    Path(args.out).write_text(json.dumps(result, indent=1))
    return 0


def open_loop(args, settings, env, cfg, seeds) -> int:
    """``--open-loop``: on the episodes (the final evaluation's keys) that zero actions end within ``horizon``
    steps, N random action sequences from the same resets: which of those episodes some sequence plays through."""
    n, horizon = args.open_loop, args.horizon
    amplitude = jax.random.uniform(jax.random.key(args.seed), (n,))

    def noise(j, amp):  # sequence j: each step's action from its step key, folded with j
        return lambda key, obs: amp * jax.random.uniform(jax.random.fold_in(key, j), (env.action_size,),
                                                         minval=-1.0, maxval=1.0)

    def episode(key):
        zero = rollout.play(key, env, lambda k, obs: jnp.zeros((env.action_size,)), horizon).steps
        tried = jax.vmap(lambda j, a: rollout.play(key, env, noise(j, a), horizon).steps)(jnp.arange(n), amplitude)
        return zero, tried

    zero, tried = jax.jit(jax.vmap(lambda key: jax.vmap(episode)(rollout.agent_keys(key, args.episodes, cfg))))(
        train.eval_keys(settings.seed, seeds))
    zero, tried = np.asarray(zero), np.asarray(tried)  # [seeds, episodes], [seeds, episodes, n]
    per_seed = []
    for s in range(seeds):
        ended = zero[s] < horizon
        through = tried[s][ended] >= horizon  # [ended episodes, n]
        per_seed.append({"ended": int(ended.sum()), "saved_by_any": int(through.any(1).sum()),
                         "share_through": [float(x) for x in through.mean(1)],
                         "share_through_amplitude_above_half": float(through[:, amplitude > 0.5].mean())
                         if ended.any() else None})
        r = per_seed[-1]
        print(s, f"zero actions end {r['ended']} of {args.episodes} within {horizon} steps; some random sequence "
              f"plays {r['saved_by_any']} of them through")
    ended = sum(r["ended"] for r in per_seed)
    saved = sum(r["saved_by_any"] for r in per_seed)
    result = {"run": str(args.run), "env": settings.env, "device": jax.devices()[0].platform,
              "episodes": args.episodes, "horizon": horizon, "sequences": n, "noise_seed": args.seed,
              "ended": ended, "saved_by_any": saved, "per_seed": per_seed,
              "note": ("episodes from the final evaluation's per-seed keys; ended: those zero actions end within "
                       "`horizon` steps; each of N sequences acts uniformly in [-A, A] per joint and step (A uniform "
                       "in [0, 1] per sequence) from the same reset; saved_by_any: ended episodes at least one "
                       "sequence plays through `horizon` steps; share_through: per ended episode, the share of "
                       "sequences that do")}
    Path(args.out).write_text(json.dumps(result, indent=1))
    print(f"all seeds: some random sequence plays {saved} of the {ended} early ends through {horizon} steps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
