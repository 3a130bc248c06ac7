"""The controller's clock: ``sin`` and ``cos`` of each period's phase joined to the observation.

``Clock(env, (20,))`` observes ``[obs, sin(2 pi t / 20), cos(2 pi t / 20)]`` at the episode's step t
(0 at reset): a policy can then act periodically (a gait) without having to make the rhythm out of
its own feedback, as a central pattern generator does. The task, its reward and its physics are
unchanged; the clock is the controller's, not a sensor of the robot.
"""

from __future__ import annotations

import jax.numpy as jnp
from brax.envs.base import Wrapper


class Clock(Wrapper):
    def __init__(self, env, periods: tuple):
        super().__init__(env)
        if not periods or any(not isinstance(p, int) or isinstance(p, bool) or p < 2 for p in periods):
            raise ValueError(f"clock periods must be integers >= 2 (steps), got {periods!r}")
        self.periods = tuple(periods)
        self._isl_observation_size = None  # envs.observation_size's cache: this env's, not the inner one's

    def _observe(self, obs, t):
        phase = 2 * jnp.pi * t / jnp.asarray(self.periods, jnp.float32)
        return jnp.concatenate([obs, jnp.sin(phase), jnp.cos(phase)], axis=-1)

    def reset(self, rng):
        state = self.env.reset(rng)
        t = jnp.zeros((), jnp.float32)
        return state.replace(obs=self._observe(state.obs, t), info={**state.info, "clock_t": t})

    def step(self, state, action):
        size = state.obs.shape[-1] - 2 * len(self.periods)
        inner = state.replace(obs=state.obs[..., :size])
        out = self.env.step(inner, action)
        t = state.info["clock_t"] + 1
        return out.replace(obs=self._observe(out.obs, t), info={**out.info, "clock_t": t})

    @property
    def observation_size(self) -> int:
        return self.env.observation_size + 2 * len(self.periods)
