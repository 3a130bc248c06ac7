"""The agents' policy: a flax MLP with a Gaussian head (paper Alg. 2 lines 4-6).

The network maps an (optionally normalised) observation to a mean and a log-variance per
action dimension. Training samples ``a ~ N(mean, exp(logvar))``; test episodes and deployment
use the mean. Actions are clipped to the env's range [-1, 1]. Every agent is one flat parameter
vector ``[D]`` ("theta", what ISL searches); ``Policy.params`` maps it to the network's weights.

Two choices the paper leaves open are options here:

- ``param``: how theta becomes weights. ``"plain"`` uses theta as the weights (the paper's
  reading: every weight ~ N(0, 1) at the start). ``"fan_in"`` scales each layer,
  ``w = gain * theta / sqrt(fan_in)`` (biases by their layer's fan-in too), with ``hidden_gain``
  for hidden layers and ``output_gain`` for the heads: theta ~ N(0, 1) stays the search space
  and every ISL operator still acts on it, but a unit-variance input gives unit-variance
  pre-activations. Since every ISL operator is scale-equivariant per layer, this is the same as
  a per-layer initial scale that the search keeps for ever.
- ``noise``: the training episodes' action noise. ``"state"``: the log-variance head of the
  paper; ``"bounded"``: that head squashed to a standard deviation in [NOISE_MIN, NOISE_MAX];
  ``"none"``: no head, training episodes act with the mean too.
"""

from __future__ import annotations

import dataclasses

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

from isl_jax import normalizer
from isl_jax.params import ParamSpec, flatten

ACTIVATIONS = {"tanh": jnp.tanh, "relu": jax.nn.relu, "elu": jax.nn.elu}
PARAMS = ("plain", "fan_in")
NOISES = ("state", "bounded", "none")
NOISE_MIN, NOISE_MAX = 0.01, 0.5  # the "bounded" head's range of standard deviations


class GaussianMLP(nn.Module):
    """``obs: [O] -> (mean: [A], logvar: [A] or None)``."""

    action_size: int
    hidden: tuple = (64, 64)
    activation: str = "tanh"
    noise: str = "state"

    @nn.compact
    def __call__(self, obs):
        act = ACTIVATIONS[self.activation]
        x = obs
        for width in self.hidden:
            x = act(nn.Dense(width)(x))
        mean = nn.Dense(self.action_size, name="mean")(x)
        if self.noise == "none":
            return mean, None
        logvar = nn.Dense(self.action_size, name="logvar")(x)
        if self.noise == "bounded":
            std = NOISE_MIN + (NOISE_MAX - NOISE_MIN) * jax.nn.sigmoid(logvar)
            logvar = 2.0 * jnp.log(std)
        return mean, logvar


def layer_scales(template, param: str, hidden_gain: float, output_gain: float) -> tuple:
    """One weight scale per leaf of ``template`` (in ``flatten``'s order)."""
    if param == "plain":
        return tuple(1.0 for _ in jax.tree_util.tree_leaves(template))
    scales = []
    for path, _ in jax.tree_util.tree_flatten_with_path(template)[0]:
        names = [getattr(p, "key", str(p)) for p in path]
        module = names[-2]
        fan_in = np.shape(template["params"][module]["kernel"])[0]
        gain = output_gain if module in ("mean", "logvar") else hidden_gain
        scales.append(float(gain / np.sqrt(fan_in)))
    return tuple(scales)


@dataclasses.dataclass(frozen=True)
class Policy:
    """A Gaussian MLP, the flat layout of its parameters and theta's per-leaf weight scales."""

    module: GaussianMLP
    spec: ParamSpec
    observation_size: int
    scales: tuple = ()
    # ``envs.symmetry.tables``' (obs_perm, obs_sign, act_perm, act_sign), or (): the mean action is
    # (f(x) + P_a f(P_o x)) / 2, so the policy acts on a mirrored state as the mirror of its action.
    symmetry: tuple = ()

    @classmethod
    def create(
        cls,
        observation_size: int,
        action_size: int,
        hidden=(64, 64),
        activation="tanh",
        noise="state",
        param="plain",
        hidden_gain=1.0,
        output_gain=1.0,
        symmetry=(),
    ):
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; valid: {', '.join(ACTIVATIONS)}")
        if noise not in NOISES:
            raise ValueError(f"unknown noise {noise!r}; valid: {', '.join(NOISES)}")
        if param not in PARAMS:
            raise ValueError(f"unknown param {param!r}; valid: {', '.join(PARAMS)}")
        if any(int(h) <= 0 for h in hidden):
            raise ValueError(f"hidden sizes must be positive, got {tuple(hidden)}")
        symmetry = tuple(tuple(t) for t in symmetry)
        if symmetry and (len(symmetry) != 4 or len(symmetry[0]) != observation_size or len(symmetry[1]) !=
                         observation_size or len(symmetry[2]) != action_size or len(symmetry[3]) != action_size):
            raise ValueError(f"symmetry tables must be (obs_perm, obs_sign, act_perm, act_sign) of sizes "
                             f"{observation_size} and {action_size}")
        module = GaussianMLP(action_size, tuple(int(h) for h in hidden), activation, noise)
        template = module.init(jax.random.key(0), jnp.zeros((observation_size,)))
        _, spec = flatten(template)
        scales = layer_scales(template, param, hidden_gain, output_gain)
        return cls(module=module, spec=spec, observation_size=observation_size, scales=scales,
                   symmetry=symmetry)

    @classmethod
    def for_env(cls, env, hidden=(64, 64), activation="tanh", **options):
        import envs

        return cls.create(envs.observation_size(env), env.action_size, hidden, activation, **options)

    @property
    def dim(self) -> int:
        return self.spec.dim

    @property
    def template(self):
        """A parameter pytree of the right shapes (zeros): what ``isl.init`` takes."""
        return self.spec.unravel(jnp.zeros((self.dim,)))

    def params(self, flat: jax.Array):
        """The network's weights for one agent's ``theta: [D]``."""
        if all(s == 1.0 for s in self.scales):
            return self.spec.unravel(flat)
        scale = np.repeat(np.asarray(self.scales, np.float32), self.spec.layer_sizes)
        return self.spec.unravel(flat * scale)

    def act(self, key, params, obs: jax.Array, deterministic=False, obs_stats=None):
        """Action for one agent's weights (``params(flat)``) and one ``obs: [O]``.
        ``deterministic``: a Python bool, or a traced bool scalar (chosen per agent under vmap).
        ``obs_stats``: normalise the observation with these statistics first (None: raw)."""
        mean, logvar = self.module.apply(params, normalizer.normalize(obs, obs_stats))
        if self.symmetry:
            obs_perm, obs_sign, act_perm, act_sign = (np.asarray(t) for t in self.symmetry)
            mirrored = obs_sign.astype(np.float32) * obs[..., obs_perm]
            other, _ = self.module.apply(params, normalizer.normalize(mirrored, obs_stats))
            mean = 0.5 * (mean + act_sign.astype(np.float32) * other[..., act_perm])
        if deterministic is True or logvar is None:
            action = mean
        else:
            action = mean + jnp.exp(0.5 * logvar) * jax.random.normal(key, mean.shape)
            if deterministic is not False:
                action = jnp.where(deterministic, mean, action)
        return jnp.clip(action, -1.0, 1.0)
