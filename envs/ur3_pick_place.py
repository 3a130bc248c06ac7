"""UR3 two-stage, three-cube pick-and-place (paper section 4.3, Eqs. 13-15) on MJX.

Per cube k (cube 0 onto the dot, cube 1 onto cube 0, cube 2 onto cube 1):
stage 1: target = the cube; the env closes the gripper when the end effector (the grip site
between the fingers) is inside the box ``near1`` around the target (all of x, y, z).
stage 2: target = the place position; the env opens the gripper inside ``near2``.
A cube that leaves the gripper in stage 2 counts as dropped and its stage 1 starts again.
Reward R = r1 + r2: r1 = -||p_ee - p_target||, r2 = 1 inside the current box.
``reward="progress"`` (not the paper's; an experiment on what limits ISL here): r1 is minus the
distance still to go, ||p_ee - p_target|| plus, in stage 1, ||cube - place position||, minus 2
(``PROGRESS_CUBE``) per cube still to place after the current one; so a grasp and a place never
lower it, where the paper's r1 drops at both (the target jumps from the gripper to the dot, and
from the stack to the next cube). r2 and the stage machine are the paper's.
Observation (9): p_target - p_ee and the six joint angles; ``obs="full"`` appends the cube
positions (9), the gripper command and the stage (2). Action (6) in [-1, 1]: joint angle
targets scaled to the joint ranges, rate-limited to the UR3 velocity limits.

``grasp="kinematic"``: the same arm, gripper and stage machine without contacts (a model with
the cubes as mocap bodies, ``ur3/ur3_pick_place_kinematic.xml``): a cube closed on inside
``near1`` moves with the gripper (at the offset it had when grasped); opened inside ``near2``, it
is set down on the dot or the cube below. The reward (Eqs. 13-15) is geometric, so the optimiser
faces the same task; a cube cannot be dropped. About 4x the env steps per second of the contact
version on a CPU (``benchmarks/ur3_speed.py`` as of ef080a0; docs/ur3.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from brax.envs.base import PipelineEnv, State
from brax.io import mjcf

XML = Path(__file__).parent / "ur3" / "ur3_pick_place.xml"
XML_KINEMATIC = Path(__file__).parent / "ur3" / "ur3_pick_place_kinematic.xml"
GRASPS = ("contact", "kinematic")
HOME = (math.pi, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
N_CUBES = 3
REWARDS = ("paper", "progress")
PROGRESS_CUBE = 2.0  # reward="progress": per cube still to place after the current one (> any one cube's path, ~1.2 m)


class UR3PickPlace(PipelineEnv):
    """Grasp three cubes in turn and stack them on a randomly placed dot."""

    # What ``python -m isl_jax.run --eval`` prints besides the return (each episode's last step).
    report_metrics = ("cubes_placed", "drops", "stage", "grasps", "closest")

    def __init__(
        self,
        obs: str = "paper",
        near1: tuple = (0.01, 0.01, 0.01),
        near2: tuple = (0.01, 0.01, 0.01),
        n_frames: int = 4,
        cube_region: tuple = ((0.24, 0.34), (-0.30, -0.10)),
        dot_region: tuple = ((0.22, 0.34), (0.12, 0.26)),
        place_clearance: float = 0.004,
        drop_distance: float = 0.04,
        backend: str = "mjx",
        grasp: str = "contact",
        reward: str = "paper",
        **kwargs,
    ):
        if backend != "mjx":
            raise ValueError(f"ur3_pick_place runs on the mjx backend only, got {backend!r}")
        if obs not in ("paper", "full"):
            raise ValueError(f"obs must be 'paper' or 'full', got {obs!r}")
        if grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {', '.join(GRASPS)}, got {grasp!r}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, got {reward!r}")
        self._kinematic = grasp == "kinematic"
        self._progress = reward == "progress"
        # load_model, not mjcf.load: brax's loader fuses joint-less bodies (the base, the
        # flange) into their parents and so reorders the bodies and joints of the model.
        sys = mjcf.load_model(mujoco.MjModel.from_xml_path(str(XML_KINEMATIC if self._kinematic else XML)))
        super().__init__(sys=sys, backend="mjx", n_frames=n_frames, **kwargs)
        model = sys.mj_model
        self._obs_kind = obs
        self._near1 = jnp.asarray(near1, jnp.float32)
        self._near2 = jnp.asarray(near2, jnp.float32)
        self._cube_region = np.asarray(cube_region, np.float32)
        self._dot_region = np.asarray(dot_region, np.float32)
        self._clearance = place_clearance
        self._drop_distance = drop_distance
        self._grip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "grip")
        self._cubes = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"cube{k}") for k in range(N_CUBES)]
        )
        if self._kinematic:
            self._mocap = np.asarray(model.body_mocapid[self._cubes])
        else:
            self._cube_qpos = np.array(
                [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"cube{k}")]
                 for k in range(N_CUBES)]
            )
        numeric = {model.numeric(i).name: np.array(model.numeric(i).data) for i in range(model.nnumeric)}
        self._half = float(numeric["cube_half_size"][0])
        self._finger_open = float(numeric["finger_open"][0])
        self._vmax = jnp.asarray(numeric["ur3_velocity_limits"], jnp.float32)
        self._joint_range = jnp.asarray(model.jnt_range[:6, 1], jnp.float32)

    @property
    def action_size(self) -> int:
        return 6

    @property
    def observation_size(self) -> int:
        return 9 if self._obs_kind == "paper" else 9 + 3 * N_CUBES + 2

    @property
    def cube_half_size(self) -> float:
        return self._half

    def place_position(self, dot: jax.Array, k) -> jax.Array:
        """Where cube k's centre goes: on the dot, stacked k cubes high, plus a small clearance."""
        z = self._half * (2 * k + 1) + self._clearance
        return jnp.stack([dot[0], dot[1], z])

    def reset(self, rng: jax.Array) -> State:
        k_cube, k_dot = jax.random.split(rng)
        (x0, x1), (y0, y1) = self._cube_region
        # Three slots along y with jitter, so the cubes never overlap.
        slots = jnp.linspace(y0 + 0.02, y1 - 0.02, N_CUBES)
        jitter = jax.random.uniform(k_cube, (N_CUBES, 2), minval=-0.01, maxval=0.01)
        xs = jax.random.uniform(jax.random.fold_in(k_cube, 1), (N_CUBES,), minval=x0, maxval=x1)
        cube_xy = jnp.stack([xs, slots], axis=1) + jitter
        (dx0, dx1), (dy0, dy1) = self._dot_region
        dot = jnp.stack(
            [
                jax.random.uniform(k_dot, (), minval=dx0, maxval=dx1),
                jax.random.uniform(jax.random.fold_in(k_dot, 1), (), minval=dy0, maxval=dy1),
                0.0,
            ]
        )
        qpos = jnp.asarray(self.sys.qpos0, jnp.float32)
        qpos = qpos.at[:6].set(jnp.asarray(HOME, jnp.float32))
        qpos = qpos.at[6:8].set(self._finger_open)
        cubes = jnp.concatenate([cube_xy, jnp.full((N_CUBES, 1), self._half)], axis=1)
        if not self._kinematic:
            for k in range(N_CUBES):
                adr = int(self._cube_qpos[k])
                qpos = qpos.at[adr : adr + 3].set(cubes[k])
                qpos = qpos.at[adr + 3 : adr + 7].set(jnp.array([1.0, 0.0, 0.0, 0.0]))
        ctrl = jnp.concatenate([qpos[:6], jnp.array([self._finger_open])])
        pipeline_state = self.pipeline_init(qpos, jnp.zeros(self.sys.nv), ctrl=ctrl)
        info = {
            "dot": dot,
            "cube": jnp.zeros((), jnp.int32),
            "stage": jnp.ones((), jnp.int32),
            "closed": jnp.zeros(()),
        }
        if self._kinematic:
            # The cubes' positions, and the grasped cube's offset from the grip site.
            info = {**info, "cubes": cubes, "offset": jnp.zeros(3)}
            pipeline_state = self._place_mocap(pipeline_state, cubes)
        metrics = {
            "stage": jnp.ones(()),
            "cubes_placed": jnp.zeros(()),
            "drops": jnp.zeros(()),
            "r1": jnp.zeros(()),
            "r2": jnp.zeros(()),
            # Diagnostics (no effect on the task): the closest the gripper came to its target over
            # the episode, and how many times it grasped.
            "closest": jnp.linalg.norm(self.target(pipeline_state, info) - self.ee(pipeline_state)),
            "grasps": jnp.zeros(()),
        }
        obs = self._obs(pipeline_state, info)
        return State(pipeline_state, obs, jnp.zeros(()), jnp.zeros(()), metrics, info)

    def render_sites(self, info) -> dict:
        """Sites whose place is the episode's, not the model's, for a replay to draw: the dot."""
        return {"dot": info["dot"].at[2].set(0.001)}

    def _place_mocap(self, pipeline_state, cubes):
        mocap_pos = pipeline_state.mocap_pos.at[self._mocap].set(cubes)
        return pipeline_state.replace(mocap_pos=mocap_pos)

    def cube_positions(self, pipeline_state, info) -> jax.Array:
        """``[3, 3]``: where the cubes are (the env's own record in the kinematic variant)."""
        return info["cubes"] if self._kinematic else pipeline_state.xpos[self._cubes]

    def _current(self, pipeline_state, info):
        """The current cube's index, position and place position."""
        k = jnp.minimum(info["cube"], N_CUBES - 1)
        return k, self.cube_positions(pipeline_state, info)[k], self.place_position(info["dot"], k)

    def target(self, pipeline_state, info) -> jax.Array:
        """The current target position: the cube in stage 1, its place position in stage 2."""
        _, cube, place = self._current(pipeline_state, info)
        return jnp.where(info["stage"] == 1, cube, place)

    def ee(self, pipeline_state) -> jax.Array:
        return pipeline_state.site_xpos[self._grip]

    def _obs(self, pipeline_state, info) -> jax.Array:
        rel = self.target(pipeline_state, info) - self.ee(pipeline_state)
        parts = [rel, pipeline_state.qpos[:6]]
        if self._obs_kind == "full":
            parts += [
                self.cube_positions(pipeline_state, info).reshape(-1),
                jnp.stack([info["closed"], info["stage"].astype(jnp.float32)]),
            ]
        return jnp.concatenate(parts)

    def step(self, state: State, action: jax.Array) -> State:
        ps0, info = state.pipeline_state, state.info
        q = ps0.qpos[:6]
        limit = self._vmax * self.dt
        target_q = jnp.clip(jnp.clip(action, -1.0, 1.0) * self._joint_range, q - limit, q + limit)
        grip_cmd = jnp.where(info["closed"] > 0, 0.0, self._finger_open)
        ps = self.pipeline_step(ps0, jnp.append(target_q, grip_cmd))

        ee = self.ee(ps)
        stage1 = info["stage"] == 1
        k, cube_now, place_now = self._current(ps, info)
        diff = ee - jnp.where(stage1, cube_now, place_now)
        box = jnp.where(stage1, self._near1, self._near2)
        inside = jnp.all(jnp.abs(diff) <= box)
        distance = jnp.linalg.norm(diff)
        r1 = -distance  # Eq. 13
        if self._progress:
            carry = jnp.linalg.norm(cube_now - place_now)
            r1 = r1 - jnp.where(stage1, carry, 0.0) - PROGRESS_CUBE * (N_CUBES - 1 - k)
        r2 = inside.astype(jnp.float32)  # Eq. 14
        reward = r1 + r2  # Eq. 15

        working = info["cube"] < N_CUBES  # the stage machine stops once the stack is done
        if self._kinematic:
            dropped = jnp.zeros((), bool)  # the grasped cube moves with the gripper
        else:
            cube_k = ps.xpos[self._cubes][k]
            dropped = working & (~stage1) & (jnp.linalg.norm(cube_k - ee) > self._drop_distance)
        grasp = working & stage1 & inside
        place = working & (~stage1) & inside & ~dropped
        stage = jnp.where(grasp, 2, jnp.where(place | dropped, 1, info["stage"]))
        closed = jnp.where(grasp, 1.0, jnp.where(place | dropped, 0.0, info["closed"]))
        cube = info["cube"] + place.astype(jnp.int32)
        info = {**info, "stage": stage.astype(jnp.int32), "closed": closed, "cube": cube}
        if self._kinematic:
            cubes = info["cubes"]
            offset = jnp.where(grasp, cubes[k] - ee, info["offset"])
            held = jnp.where(stage == 2, ee + offset, cubes[k])
            set_down = self.place_position(info["dot"], k).at[2].set(self._half * (2 * k + 1))
            cubes = cubes.at[k].set(jnp.where(place, set_down, held))
            info = {**info, "cubes": cubes, "offset": offset}
            ps = self._place_mocap(ps, cubes)
        done = (cube >= N_CUBES).astype(jnp.float32)
        metrics = {
            "stage": stage.astype(jnp.float32),
            "cubes_placed": cube.astype(jnp.float32),
            "drops": state.metrics["drops"] + dropped.astype(jnp.float32),
            "r1": r1,
            "r2": r2,
            "closest": jnp.minimum(state.metrics["closest"], distance),
            "grasps": state.metrics["grasps"] + grasp.astype(jnp.float32),
        }
        obs = self._obs(ps, info)
        return state.replace(pipeline_state=ps, obs=obs, reward=reward, done=done, metrics=metrics, info=info)
