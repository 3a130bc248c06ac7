"""A task's reward terms when the robot does nothing: zero actions, the final evaluation's episodes.

The reference for "does the trained policy move?": a standing ant still drifts a little and
collects the healthy reward, so a trained policy's forward term means something only beside this one.

    python -m benchmarks.standing --env ant --out benchmarks/results/standing-ant-cpu.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import envs
from isl_jax import rollout, train


def standing_terms(env_name: str, episodes: int = train.FINAL_EPISODES, seed: int = 0) -> dict:
    """Return, length and reward terms of zero-action episodes on the final evaluation's keys."""
    env = envs.make(env_name)
    length = int(envs.spec(env_name).episode_length)
    zero = jnp.zeros((env.action_size,))

    def one(key):
        ep = rollout.play(key, env, lambda k, obs: zero, length, terms=True)
        return ep.ret, ep.steps, ep.terms

    # Seed index 0's start states of the final evaluation (``train.evaluate_policies``).
    cfg = rollout.true_reward(rollout.RolloutConfig(episode_length=length))
    keys = rollout.agent_keys(train.eval_keys(seed, 1)[0], episodes, cfg)
    ret, steps, terms = jax.jit(jax.vmap(one))(keys)
    return {
        "env": env_name,
        "episodes": episodes,
        "episode_length": length,
        "return": float(np.mean(ret)),
        "return_std": float(np.std(ret)),
        "length": float(np.mean(steps)),
        "terms": {k: float(np.mean(v)) for k, v in terms.items()},
        "device": train.device_name(),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="ant", help="task name (default ant)")
    ap.add_argument("--episodes", type=int, default=train.FINAL_EPISODES,
                    help="episodes (default: the final evaluation's)")
    ap.add_argument("--out", type=Path, help="write the result as JSON here")
    args = ap.parse_args(argv)
    start = time.time()
    result = standing_terms(args.env, args.episodes)
    result["seconds"] = round(time.time() - start, 1)
    print(json.dumps(result, indent=1))
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
