"""Swimmer on the MJX backend, matching Gymnasium's Swimmer-v5.

brax's own Swimmer refuses ``backend="mjx"`` in its constructor, but the model loads in MJX,
which implements the inertia-box fluid model the swimmer swims in. This env keeps brax's
reset/step/observation code and swaps in an MJX pipeline and Gym's XML (RK4, dt 0.01, 4 frames).
Observation (8): qpos[2:] and qvel; action (2) in [-1, 1]; reward = forward velocity
- 1e-4 |a|^2; the episode ends only at the time limit.
"""

from __future__ import annotations

from pathlib import Path

from brax.envs import swimmer as brax_swimmer
from brax.envs.base import PipelineEnv
from brax.io import mjcf

XML = Path(__file__).with_name("swimmer.xml")


class Swimmer(brax_swimmer.Swimmer):
    """Gym Swimmer-v5 dynamics and reward on MJX."""

    def __init__(
        self,
        forward_reward_weight: float = 1.0,
        ctrl_cost_weight: float = 1e-4,
        reset_noise_scale: float = 0.1,
        exclude_current_positions_from_observation: bool = True,
        backend: str = "mjx",
        n_frames: int = 4,
        **kwargs,
    ):
        if backend != "mjx":
            raise ValueError(f"the isl_jax swimmer runs on the mjx backend only, got {backend!r}")
        PipelineEnv.__init__(self, sys=mjcf.load(str(XML)), backend="mjx", n_frames=n_frames, **kwargs)
        self._forward_reward_weight = forward_reward_weight
        self._ctrl_cost_weight = ctrl_cost_weight
        self._reset_noise_scale = reset_noise_scale
        self._exclude_current_positions_from_observation = (
            exclude_current_positions_from_observation
        )
