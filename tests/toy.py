"""A cheap pure-JAX env with the brax interface the engine uses (reset, step, obs, reward, done),
for plumbing tests: observations are a known function of the reset key and the time step, so a
test can recompute every observation an episode showed the policy."""

import jax
import jax.numpy as jnp
from flax import struct

OBS = 3


@struct.dataclass
class State:
    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    t: jax.Array
    seed: jax.Array  # [2] uint32: the reset key's data
    length: jax.Array  # the episode ends after this many steps


def observation(seed, t):
    """The observation at step t of the episode reset with key data ``seed``."""
    base = jax.random.normal(jax.random.wrap_key_data(seed), (OBS,))
    return 3.0 * base + jnp.array([1.0, -2.0, 5.0]) + 0.1 * t * jnp.array([1.0, 0.5, -1.0])


def episode_length(seed, limit):
    k = jax.random.fold_in(jax.random.wrap_key_data(seed), 1)
    return jax.random.randint(k, (), 3, limit + 1)


class ToyEnv:
    action_size = 2
    limit = 12  # episodes end after 3 .. limit steps
    on_reset = None  # optional callback(key_data), called from inside jit on every reset

    def reset(self, key):
        seed = jax.random.key_data(key)
        if self.on_reset is not None:
            jax.debug.callback(self.on_reset, seed)
        zero = jnp.zeros(())
        return State(observation(seed, 0), zero, zero, jnp.zeros((), jnp.int32), seed,
                     episode_length(seed, self.limit))

    def step(self, state, action):
        t = state.t + 1
        reward = -jnp.sum(action**2) + jnp.sum(state.obs) * 0.01
        done = (t >= state.length).astype(jnp.float32)
        return state.replace(obs=observation(state.seed, t), reward=reward, done=done, t=t)
