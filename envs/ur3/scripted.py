"""A scripted UR3 stacker: Cartesian waypoints, damped least-squares IK (MuJoCo C), and the
env's own stage machine. It proves the task is solvable in MJX and gives a reference return.

The controller reads the MJX state, moves a Cartesian goal towards the current phase's
waypoint (at most ``speed`` m per step), solves IK for the grip site pointing straight down,
and returns the joint targets as the env's normalised action.
"""

from __future__ import annotations

import mujoco
import numpy as np

DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # site x, y, z in world


def solve_ik(model, data, site: int, goal: np.ndarray, q0: np.ndarray, rot=DOWN, iters=60, damping=1e-3):
    """Joint angles (6) that put ``site`` at ``goal`` with orientation ``rot``, starting at ``q0``."""
    q = q0.copy()
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for _ in range(iters):
        data.qpos[:6] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        pos_err = goal - data.site_xpos[site]
        cur = data.site_xmat[site].reshape(3, 3)
        rot_err = 0.5 * (np.cross(cur[:, 0], rot[:, 0]) + np.cross(cur[:, 1], rot[:, 1])
                         + np.cross(cur[:, 2], rot[:, 2]))
        err = np.concatenate([pos_err, rot_err])
        if np.linalg.norm(err) < 1e-5:
            break
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        jac = np.vstack([jacp[:, :6], jacr[:, :6]])
        dq = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), err)
        q = q + dq
    return q


class ScriptedStacker:
    """Stateful host-side controller for ``envs.ur3_pick_place.UR3PickPlace``."""

    def __init__(self, env, speed: float = 0.006, hover: float = 0.08, wait_steps: int = 12):
        self.env = env
        self.model = env.sys.mj_model
        self.data = mujoco.MjData(self.model)
        self.site = env._grip
        self.speed, self.hover, self.wait_steps = speed, hover, wait_steps
        self.phase, self.wait, self.goal, self.last = "hover", 0, None, None
        self.lift_to = None

    def _waypoint(self, state):
        info = state.info
        target = np.asarray(self.env.target(state.pipeline_state, info))
        ee = np.asarray(self.env.ee(state.pipeline_state))
        key = (int(info["cube"]), int(info["stage"]))
        if key != self.last:  # the env switched stage: grasped or released
            self.phase = "wait" if self.last is not None else "hover"
            self.wait, self.last = self.wait_steps, key
        if self.phase == "wait":
            self.wait -= 1
            if self.wait <= 0:
                self.phase = "lift"
                self.lift_to = np.array([ee[0], ee[1], max(target[2], ee[2]) + self.hover])
            return ee if self.goal is None else self.goal
        up = np.array([0.0, 0.0, self.hover])
        if self.phase == "lift":
            if abs(ee[2] - self.lift_to[2]) < 0.01:
                self.phase = "hover"
            return self.lift_to
        if self.phase == "hover":
            if np.linalg.norm(ee - (target + up)) < 0.01:
                self.phase = "descend"
            return target + up
        return target  # descend: the env acts once the grip site is inside the box

    def __call__(self, state) -> np.ndarray:
        waypoint = self._waypoint(state)
        ee = np.asarray(self.env.ee(state.pipeline_state))
        if self.goal is None:
            self.goal = ee
        delta = waypoint - self.goal
        dist = np.linalg.norm(delta)
        self.goal = waypoint if dist <= self.speed else self.goal + delta * (self.speed / dist)
        q = np.asarray(state.pipeline_state.qpos[:6], np.float64)
        q_goal = solve_ik(self.model, self.data, self.site, self.goal, q)
        return np.clip(q_goal / np.asarray(self.env._joint_range), -1.0, 1.0).astype(np.float32)
