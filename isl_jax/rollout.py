"""Population evaluation by vmapped MJX rollouts (paper Alg. 2).

``evaluate(key, theta: [P, D], env, cfg) -> (returns: [P], steps: [P])``: each agent runs one
episode (``vmap`` over agents of a ``lax.scan`` over time). A ``done`` mask is carried so a
finished agent adds no reward and no steps; ``steps`` are the true episode lengths (Alg. 2's
``t``). Agents can be evaluated in chunks (``lax.map``) to bound memory for large populations.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp

from isl_jax.policy import Policy


@dataclasses.dataclass(frozen=True)
class RolloutConfig:
    """How an episode is run. Hashable: a static argument of jitted code."""

    episode_length: int = 1000
    hidden: tuple = (64, 64)
    activation: str = "tanh"
    deterministic: bool = False  # mean action instead of a sample (test episodes, deployment)
    chunk_size: int | None = None  # agents per lax.map block; None evaluates all at once
    # Early exit: run the time loop in blocks of this many steps inside a while_loop that stops
    # once every agent (of a vmapped batch) is done. None (or a block as long as the episode):
    # one scan over the whole episode.
    exit_check: int | None = None
    # Time steps per iteration of the compiled time loop (lax.scan's unroll). Same numbers; fewer
    # loop iterations (each one a loop-condition round trip on a GPU) for a longer compile.
    unroll: int = 1

    def __post_init__(self):
        if not isinstance(self.episode_length, int) or self.episode_length <= 0:
            raise ValueError(f"episode_length must be a positive integer, got {self.episode_length!r}")
        if self.exit_check is not None and (not isinstance(self.exit_check, int) or self.exit_check <= 0):
            raise ValueError(f"exit_check must be a positive integer or None, got {self.exit_check!r}")
        if self.chunk_size is not None and (
            not isinstance(self.chunk_size, int) or self.chunk_size <= 0
        ):
            raise ValueError(f"chunk_size must be a positive integer or None, got {self.chunk_size!r}")
        if not isinstance(self.unroll, int) or isinstance(self.unroll, bool) or self.unroll <= 0:
            raise ValueError(f"unroll must be a positive integer, got {self.unroll!r}")
        object.__setattr__(self, "hidden", tuple(self.hidden))

    def replace(self, **changes) -> RolloutConfig:
        return dataclasses.replace(self, **changes)


def policy_for(env, cfg: RolloutConfig) -> Policy:
    """The policy an env is evaluated with under ``cfg``."""
    return Policy.for_env(env, cfg.hidden, cfg.activation)


def episode(key, flat: jax.Array, env, policy: Policy, cfg: RolloutConfig, test=None):
    """One agent's episode: ``(return, steps)``; rewards after ``done`` are masked out.
    ``test``: an optional bool scalar; True acts with the mean action (a test episode)."""
    params = policy.spec.unravel(flat)
    deterministic = cfg.deterministic if test is None or cfg.deterministic else test
    k_reset, k_act = jax.random.split(key)
    state = env.reset(k_reset)
    blocked = cfg.exit_check is not None and cfg.exit_check < cfg.episode_length

    def body(carry, t):
        state, ret, steps, done = carry
        # Per-step keys by fold_in: the action noise at step t does not depend on the horizon.
        action = policy.act(jax.random.fold_in(k_act, t), params, state.obs, deterministic)
        state = env.step(state, action)
        alive = ~done
        if blocked:  # the last block may overrun the episode limit
            alive = alive & (t < cfg.episode_length)
        ret = ret + jnp.where(alive, state.reward, 0.0)
        steps = steps + alive.astype(jnp.int32)
        done = done | (state.done > 0)
        return (state, ret, steps, done), None

    init = (state, jnp.zeros(()), jnp.zeros((), jnp.int32), jnp.zeros((), bool))
    if not blocked:
        (_, ret, steps, _), _ = jax.lax.scan(body, init, jnp.arange(cfg.episode_length), unroll=cfg.unroll)
        return ret, steps

    block = cfg.exit_check

    def cond(carry):
        (_, _, _, done), t0 = carry
        return (t0 < cfg.episode_length) & ~done

    def run_block(carry):
        inner, t0 = carry
        inner, _ = jax.lax.scan(body, inner, t0 + jnp.arange(block), unroll=cfg.unroll)
        return inner, t0 + block

    (_, ret, steps, _), _ = jax.lax.while_loop(cond, run_block, (init, jnp.zeros((), jnp.int32)))
    return ret, steps


def evaluate(key, theta: jax.Array, env, cfg: RolloutConfig, test_mask: jax.Array | None = None):
    """Returns and true step counts of every agent: ``theta: [P, D] -> ([P], [P])``.
    ``test_mask: [P]`` bool marks test episodes (mean action) batched with training ones."""
    return evaluate_keys(jax.random.split(key, theta.shape[0]), theta, env, cfg, test_mask)


def evaluate_keys(keys: jax.Array, theta: jax.Array, env, cfg: RolloutConfig, test_mask: jax.Array | None = None):
    """``evaluate`` with one key per agent (``keys: [P]``): what a device shard runs."""
    policy = policy_for(env, cfg)
    if theta.shape[-1] != policy.dim:
        raise ValueError(
            f"theta has {theta.shape[-1]} parameters per agent, the policy needs {policy.dim}"
        )
    def run(key, flat, test=None):
        return episode(key, flat, env, policy, cfg, test)

    args = (keys, theta) if test_mask is None else (keys, theta, test_mask)
    if cfg.chunk_size is None or cfg.chunk_size >= theta.shape[0]:
        return jax.vmap(run)(*args)
    return jax.lax.map(lambda a: run(*a), args, batch_size=cfg.chunk_size)


def fitness_fn(env, cfg: RolloutConfig):
    """``f(key, theta, test_mask=None) -> (returns, steps)`` for ``isl.step``; rows marked in
    ``test_mask`` (batched test episodes, ``ISLConfig.test_overlap``) use the mean action."""
    return partial(evaluate, env=env, cfg=cfg)


def test_fn(env, cfg: RolloutConfig):
    """The deterministic (mean-action) evaluator for the best agent's test episodes."""
    return partial(evaluate, env=env, cfg=cfg.replace(deterministic=True))
