"""Replay a saved policy: one recorded episode, a frame strip, and a joint-trajectory export."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from isl_jax import outputs, rollout
from isl_jax.params import flatten


def load_run_policy(run_dir: Path, settings, stochastic: bool = False):
    """(env, rollout config, policy, flat best weights ``[D]``, observation statistics or None)
    of a finished run."""
    env = settings.make_env()
    rcfg = settings.rollout_config(deterministic=not stochastic)
    policy = rollout.policy_for(env, rcfg)
    flat, _ = flatten(outputs.load_policy(run_dir, policy.template))
    stats = outputs.load_obs_stats(run_dir, policy.observation_size) if rcfg.normalize_obs else None
    return env, rcfg, policy, flat, stats


def play_episodes(env, rcfg, policy, params, keys, stats=None):
    """One episode per key (``keys [E]``) of one policy, batched: returns ``[E]``, lengths ``[E]``,
    the env's metrics (``state.metrics``) at each episode's last step and the episode sums of the
    task's reward terms (``rollout.reward_terms``). ``params``: the network's weights (already
    scaled). Pure and traceable: vmap it over ``params``/``stats`` to play several seeds' policies."""
    act = lambda key, obs: policy.act(key, params, obs, rcfg.deterministic, stats)  # noqa: E731

    def one(key):
        out = rollout.play(key, env, act, rcfg.episode_length, terms=True, last_metrics=True)
        return out.ret, out.steps, out.last, out.terms

    return jax.vmap(one)(keys)


def evaluate_policy(run_dir: Path, settings, episodes: int, stochastic: bool = False) -> dict:
    """``episodes`` episodes of a run's saved best policy, batched, scored with the task's own
    reward: per-episode returns, lengths, reward-term sums (``terms``) and the env's metrics
    (``state.metrics``) at each episode's last step. The episodes' keys are
    those of the saved policy's seed in the run's final evaluation (``train.eval_keys``), never
    used in training."""
    import json

    from isl_jax.train import eval_keys

    env, rcfg, policy, flat, stats = load_run_policy(run_dir, settings, stochastic)
    params = policy.spec.unravel(flat)
    seed_index = int(json.loads((run_dir / "policy.json").read_text()).get("seed", 0))
    keys = jax.random.split(eval_keys(settings.seed, seed_index + 1)[seed_index], episodes)
    play = jax.jit(lambda k: play_episodes(env, rcfg, policy, params, k, stats))
    ret, steps, last, sums = jax.device_get(play(keys))
    return {
        "episodes": episodes,
        "stochastic": stochastic,
        "seed_index": seed_index,
        "returns": np.asarray(ret, float).tolist(),
        "steps": np.asarray(steps).tolist(),
        "terms": {k: np.asarray(v, float).tolist() for k, v in sums.items()},
        "metrics": {k: np.asarray(v, float).tolist() for k, v in last.items()},
        "report_metrics": list(getattr(env, "report_metrics", ())),  # what --eval prints
    }


def record_episode(run_dir: Path, settings, seed: int = 0, stochastic: bool = False) -> dict:
    """One episode of the run's best policy: qpos (and the mocap bodies' positions: the kinematic
    UR3's cubes), actions, rewards, dones and gripper per step, and the env's ``report_metrics``
    (e.g. UR3's cubes placed) at the episode's last step; ``sites``: where the env puts sites the
    model holds fixed (UR3's randomly placed dot), for ``render_strip``."""
    env, rcfg, policy, flat, stats = load_run_policy(run_dir, settings, stochastic)
    names = getattr(env, "report_metrics", ())
    params = policy.spec.unravel(flat)  # the saved weights, already scaled
    act = lambda key, obs: policy.act(key, params, obs, rcfg.deterministic, stats)  # noqa: E731

    def step_record(state, action):
        closed = state.info.get("closed", jnp.zeros(()))  # the UR3 gripper; 0 elsewhere
        shown = {m: state.metrics[m] for m in names}
        return _pose(state.pipeline_state), action, state.reward, state.done, closed, shown

    def run(key):
        out = rollout.play(key, env, act, rcfg.episode_length, trace=step_record)
        sites = env.render_sites(out.start.info) if hasattr(env, "render_sites") else {}
        return _pose(out.start.pipeline_state), out.trace, sites

    first, ((qpos, mocap), actions, rewards, dones, closed, shown), sites = jax.device_get(
        jax.jit(run)(jax.random.key(seed)))
    dones = np.asarray(dones) > 0
    length = int(np.argmax(dones)) + 1 if dones.any() else len(dones)
    return {
        "env": env,
        "dt": float(env.dt),
        "qpos": np.concatenate([np.asarray(first[0])[None], np.asarray(qpos)[:length]]),
        "mocap_pos": np.concatenate([np.asarray(first[1])[None], np.asarray(mocap)[:length]]),
        "actions": np.asarray(actions)[:length],
        "rewards": np.asarray(rewards)[:length],
        "gripper_closed": np.asarray(closed)[:length],
        "return": float(np.sum(np.asarray(rewards)[:length])),
        "metrics": {m: float(np.asarray(shown[m])[length - 1]) for m in names},
        "sites": {name: np.asarray(pos) for name, pos in sites.items()},
    }


def _pose(pipeline_state):
    """qpos and mocap positions ([0, 3] for a pipeline without mocap bodies)."""
    mocap = getattr(pipeline_state, "mocap_pos", None)
    return pipeline_state.qpos, jnp.zeros((0, 3)) if mocap is None else mocap


class Posed:
    """``Posed(episode)(i)``: MuJoCo data of a recorded episode's frame ``i`` (its qpos, its mocap
    bodies where the episode had them: the kinematic UR3's cubes), on a copy of the env's model
    with the episode's sites (``sites``) where it put them. What ``render_strip`` draws."""

    def __init__(self, episode: dict):
        import copy

        import mujoco

        self.episode = episode
        self.model = episode["env"].sys.mj_model
        if episode.get("sites"):
            self.model = copy.deepcopy(self.model)  # the env's own model stays as it is
            for name, pos in episode["sites"].items():
                self.model.site_pos[self.model.site(name).id] = pos
        self.data = mujoco.MjData(self.model)

    def __call__(self, i: int):
        import mujoco

        self.data.qpos[:] = self.episode["qpos"][i]
        if self.model.nmocap and len(self.episode.get("mocap_pos", ())):
            self.data.mocap_pos[:] = self.episode["mocap_pos"][i]
        mujoco.mj_forward(self.model, self.data)
        return self.data


def render_frames(episode: dict, picks, width: int = 320, height: int = 240, segmentation: bool = False) -> list:
    """Frames ``picks`` of a recorded episode as images (``segmentation``: each pixel's (object id, type)
    instead of colour). A model with an ``overview`` camera (UR3) is seen through it; any other from the
    side by a camera that follows the centre of mass of the body tree, so a walker stays in every frame."""
    import mujoco

    pose = Posed(episode)
    model = pose.model
    renderer = mujoco.Renderer(model, height, width)
    if segmentation:
        renderer.enable_segmentation_rendering()
    follow = "overview" not in [model.camera(i).name for i in range(model.ncam)]
    camera = "overview"
    if follow:
        camera = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(model, camera)
        data = pose(int(picks[0]))
        spread = np.linalg.norm(data.xpos[1:] - data.subtree_com[1], axis=1).max() if model.nbody > 1 else 1.0
        camera.distance, camera.elevation, camera.azimuth = max(1.5, 4.0 * spread), -15.0, 90.0
    images = []
    for i in picks:
        data = pose(int(i))
        if follow:
            camera.lookat[:] = data.subtree_com[1]  # the root body's tree: the whole robot
        renderer.update_scene(data, camera=camera)
        images.append(renderer.render().copy())
    renderer.close()
    return images


def render_strip(episode: dict, path: Path, frames: int = 8, width: int = 320, height: int = 240):
    """A PNG strip of ``frames`` evenly spaced frames of a recorded episode (``render_frames``; its ``sites``,
    if any, drawn where the episode had them)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    picks = np.linspace(0, len(episode["qpos"]) - 1, frames).astype(int)
    images = render_frames(episode, picks, width, height)
    fig, axes = plt.subplots(1, frames, figsize=(2.2 * frames, 2.0))
    for ax, img, i in zip(np.atleast_1d(axes), images, picks, strict=True):
        ax.imshow(img)
        ax.set_title(f"t = {i * episode['dt']:.2f} s", fontsize=8)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def export_trajectory(episode: dict, stem: Path, joints: int = 6) -> tuple[Path, Path]:
    """Joint-angle trajectory (time, the first ``joints`` joint angles, gripper command) as CSV
    and JSON: what a real arm's joint-position controller is sent, one row per control step."""
    qpos = episode["qpos"][1:, :joints]
    times = np.arange(1, len(qpos) + 1) * episode["dt"]
    names = [f"q{i}" for i in range(joints)]
    csv_path, json_path = stem.with_suffix(".csv"), stem.with_suffix(".json")
    with csv_path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time", *names, "gripper_closed"])
        for t, q, g in zip(times, qpos, episode["gripper_closed"], strict=True):
            writer.writerow([f"{t:.4f}", *(f"{x:.6f}" for x in q), int(g > 0)])
    json_path.write_text(
        json.dumps(
            {
                "dt": episode["dt"],
                "units": {"time": "s", "joints": "rad"},
                "joints": names,
                "time": times.round(6).tolist(),
                "q": qpos.round(6).tolist(),
                "gripper_closed": [int(g > 0) for g in episode["gripper_closed"]],
                "return": episode["return"],
            }
        )
    )
    return csv_path, json_path
