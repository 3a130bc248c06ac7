"""The agents' policy: a flax MLP with a Gaussian head (paper Alg. 2 lines 4-6).

The network maps an observation to a mean and a log-variance per action dimension. Training
samples ``a ~ N(mean, exp(logvar))``; test episodes and deployment use the mean. Actions are
clipped to the env's range [-1, 1]. Every agent is one flat parameter vector ``[D]`` of this
network; ``Policy.spec`` unravels it.
"""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax
import jax.numpy as jnp

from isl_jax.params import ParamSpec, flatten

ACTIVATIONS = {"tanh": jnp.tanh, "relu": jax.nn.relu, "elu": jax.nn.elu}


class GaussianMLP(nn.Module):
    """``obs: [O] -> (mean: [A], logvar: [A])``."""

    action_size: int
    hidden: tuple = (64, 64)
    activation: str = "tanh"

    @nn.compact
    def __call__(self, obs):
        act = ACTIVATIONS[self.activation]
        x = obs
        for width in self.hidden:
            x = act(nn.Dense(width)(x))
        mean = nn.Dense(self.action_size, name="mean")(x)
        logvar = nn.Dense(self.action_size, name="logvar")(x)
        return mean, logvar


@dataclasses.dataclass(frozen=True)
class Policy:
    """A Gaussian MLP and the flat layout of its parameters."""

    module: GaussianMLP
    spec: ParamSpec
    observation_size: int

    @classmethod
    def create(cls, observation_size: int, action_size: int, hidden=(64, 64), activation="tanh"):
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; valid: {', '.join(ACTIVATIONS)}")
        if any(int(h) <= 0 for h in hidden):
            raise ValueError(f"hidden sizes must be positive, got {tuple(hidden)}")
        module = GaussianMLP(action_size, tuple(int(h) for h in hidden), activation)
        template = module.init(jax.random.key(0), jnp.zeros((observation_size,)))
        _, spec = flatten(template)
        return cls(module=module, spec=spec, observation_size=observation_size)

    @classmethod
    def for_env(cls, env, hidden=(64, 64), activation="tanh"):
        import envs

        return cls.create(envs.observation_size(env), env.action_size, hidden, activation)

    @property
    def dim(self) -> int:
        return self.spec.dim

    @property
    def template(self):
        """A parameter pytree of the right shapes (zeros): what ``isl.init`` takes."""
        return self.spec.unravel(jnp.zeros((self.dim,)))

    def act(self, key, params, obs: jax.Array, deterministic=False):
        """Action for one agent's parameter pytree (``spec.unravel(flat)``) and one ``obs: [O]``.
        ``deterministic``: a Python bool, or a traced bool scalar (chosen per agent under vmap)."""
        mean, logvar = self.module.apply(params, obs)
        if deterministic is True:
            action = mean
        else:
            action = mean + jnp.exp(0.5 * logvar) * jax.random.normal(key, mean.shape)
            if deterministic is not False:
                action = jnp.where(deterministic, mean, action)
        return jnp.clip(action, -1.0, 1.0)
