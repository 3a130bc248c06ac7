"""Population evaluation by vmapped MJX rollouts (paper Alg. 2).

``evaluate(key, theta: [P, D], env, cfg) -> (returns: [P], steps: [P])``: each agent runs one
episode (``vmap`` over agents of a ``lax.scan`` over time). A ``done`` mask is carried so a
finished agent adds no reward and no steps; ``steps`` are the true episode lengths (Alg. 2's
``t``). Agents can be evaluated in chunks (``lax.map``) to bound memory for large populations.

Selection noise and observation handling are options of ``RolloutConfig``: ``common_keys`` gives
every agent of a call the same episode keys (the same start states and action noise),
``episodes`` averages several episodes per agent, and ``normalize_obs`` feeds the policy
observations normalised by running statistics (``isl_jax.normalizer``); the fitness functions
then take ``obs_stats`` and also return the training episodes' pooled observation statistics.
Test episodes (mean action) never add to those statistics and always get distinct keys.
"""

from __future__ import annotations

import dataclasses
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp

from isl_jax import normalizer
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
    # The policy (see isl_jax.policy): theta -> weights, and the training episodes' action noise.
    param: str = "plain"
    hidden_gain: float = 1.0
    output_gain: float = 1.0
    noise: str = "state"
    # The policy's symmetry (``envs.symmetry.tables``; ``Policy.symmetry``), or (): none.
    symmetry: tuple = ()
    # Selection noise: every agent of a fitness call meets the same episode keys; episodes per agent.
    common_keys: bool = False
    # With ``common_keys``: each training row's group (``hybrid.pair_groups``); rows of one group share their
    # episode keys, groups differ. (): one group, every row the same keys. Rows past its end are group 0.
    key_groups: tuple = ()
    episodes: int = 1
    # Observation normalisation by running statistics of the training episodes' observations.
    normalize_obs: bool = False
    # Training fitness shaping (ARS's ``shift``): every step an agent is alive adds
    # ``reward - reward_shift`` to its fitness, so an alive bonus of the same size no longer pays
    # a policy for standing still. Training and test (selection) episodes are scored so; the
    # final evaluation and every reported return use the task's own reward (``true_reward``).
    reward_shift: float = 0.0
    # Training and test (selection) episodes end after this many steps; 0: ``episode_length``.
    # Reported evaluations (``true_reward``) always run the whole ``episode_length``.
    train_horizon: int = 0

    def __post_init__(self):
        if not isinstance(self.episode_length, int) or self.episode_length <= 0:
            raise ValueError(f"episode_length must be a positive integer, got {self.episode_length!r}")
        if not isinstance(self.train_horizon, int) or not 0 <= self.train_horizon <= self.episode_length:
            raise ValueError(
                f"train_horizon must be an integer in [0, episode_length {self.episode_length}], "
                f"got {self.train_horizon!r}"
            )
        if self.exit_check is not None and (not isinstance(self.exit_check, int) or self.exit_check <= 0):
            raise ValueError(f"exit_check must be a positive integer or None, got {self.exit_check!r}")
        if self.chunk_size is not None and (
            not isinstance(self.chunk_size, int) or self.chunk_size <= 0
        ):
            raise ValueError(f"chunk_size must be a positive integer or None, got {self.chunk_size!r}")
        if not isinstance(self.unroll, int) or isinstance(self.unroll, bool) or self.unroll <= 0:
            raise ValueError(f"unroll must be a positive integer, got {self.unroll!r}")
        if not isinstance(self.episodes, int) or isinstance(self.episodes, bool) or self.episodes <= 0:
            raise ValueError(f"episodes must be a positive integer, got {self.episodes!r}")
        if isinstance(self.reward_shift, bool) or not isinstance(self.reward_shift, (int, float)) or not (
            abs(self.reward_shift) < float("inf")
        ):
            raise ValueError(f"reward_shift must be a finite number, got {self.reward_shift!r}")
        object.__setattr__(self, "reward_shift", float(self.reward_shift))
        object.__setattr__(self, "hidden", tuple(self.hidden))

    def replace(self, **changes) -> RolloutConfig:
        return dataclasses.replace(self, **changes)

    @property
    def horizon(self) -> int:
        """The steps an episode of these settings runs at most (``train_horizon``, else the episode limit)."""
        return self.train_horizon or self.episode_length


def policy_for(env, cfg: RolloutConfig) -> Policy:
    """The policy an env is evaluated with under ``cfg``."""
    return Policy.for_env(
        env, cfg.hidden, cfg.activation, noise=cfg.noise, param=cfg.param,
        hidden_gain=cfg.hidden_gain, output_gain=cfg.output_gain, symmetry=cfg.symmetry,
    )


class Episode(NamedTuple):
    """What ``play`` returns: the episode's return (rewards less ``reward_shift``) and true length;
    with ``terms`` the sums of the task's reward terms, with ``last_metrics`` the env's metrics at
    its last step, with ``watch`` the accumulated value, with ``trace`` the stacked per-step trace;
    ``start``: the state the env was reset to."""

    ret: jax.Array
    steps: jax.Array
    terms: dict
    last: dict
    watched: object
    trace: object
    start: object


def reward_terms(metrics: dict) -> tuple:
    """The names of a task's reward terms: its ``reward_*`` metrics (brax's locomotion tasks,
    reacher, ours), whose sum is the step's reward."""
    return tuple(sorted(k for k in metrics if k.startswith("reward_")))


def play(key, env, act, length: int, *, exit_check: int | None = None, unroll: int = 1, reward_shift: float = 0.0,
         terms: bool = False, last_metrics: bool = False, watch=None, trace=None, skip=None) -> Episode:
    """The one episode loop every evaluator runs (training, tests, the final evaluation, replay,
    the benchmarks' baselines). ``k_reset, k_act = split(key)``; the env is reset from ``k_reset``
    and step t acts with ``act(fold_in(k_act, t), obs)``, so the action noise at step t does not
    depend on the horizon. Rewards after ``done`` are masked out and ``steps`` counts the steps
    up to it. ``exit_check``: run the time loop in blocks of that many steps, stopping once the
    episode is done (one scan over ``length`` steps without it). ``watch = (init, update)``:
    ``update(acc, obs, alive)`` sees every observation acted on. ``trace(state, action)``: a
    pytree recorded at every step (the whole horizon: not with ``exit_check``). ``skip``: a bool
    scalar; True plays no step (return 0, steps 0): with ``exit_check`` a vmapped batch's loop
    then waits only for the episodes that are played."""
    k_reset, k_act = jax.random.split(key)
    state = start = env.reset(k_reset)
    blocked = exit_check is not None and exit_check < length
    if blocked and trace is not None:
        raise ValueError("a trace records the whole horizon: it does not work with exit_check")
    metrics = getattr(state, "metrics", {})
    names = reward_terms(metrics) if terms else ()
    watch_init, watch_update = watch if watch is not None else ((), None)

    def body(carry, t):
        state, ret, steps, done, acc, sums, last = carry
        alive = ~done
        if blocked:  # the last block may overrun the episode limit
            alive = alive & (t < length)
        if watch_update is not None:
            acc = watch_update(acc, state.obs, alive)
        action = act(jax.random.fold_in(k_act, t), state.obs)
        state = env.step(state, action)
        reward = state.reward if reward_shift == 0.0 else state.reward - reward_shift
        ret = ret + jnp.where(alive, reward, 0.0)
        steps = steps + alive.astype(jnp.int32)
        done = done | (state.done > 0)
        sums = {k: v + jnp.where(alive, state.metrics[k], 0.0) for k, v in sums.items()}
        if last_metrics:
            last = jax.tree.map(lambda new, old: jnp.where(alive, new, old), state.metrics, last)
        return (state, ret, steps, done, acc, sums, last), None if trace is None else trace(state, action)

    done0 = jnp.zeros((), bool) if skip is None else jnp.asarray(skip, bool)
    init = (state, jnp.zeros(()), jnp.zeros((), jnp.int32), done0, watch_init,
            {k: jnp.zeros(()) for k in names}, metrics if last_metrics else {})
    if not blocked:
        carry, ys = jax.lax.scan(body, init, jnp.arange(length), unroll=unroll)
    else:

        def cond(carry):
            inner, t0 = carry
            return (t0 < length) & ~inner[3]

        def run_block(carry):
            inner, t0 = carry
            inner, _ = jax.lax.scan(body, inner, t0 + jnp.arange(exit_check), unroll=unroll)
            return inner, t0 + exit_check

        (carry, _), ys = jax.lax.while_loop(cond, run_block, (init, jnp.zeros((), jnp.int32))), None
    _, ret, steps, _, acc, sums, last = carry
    return Episode(ret, steps, sums, last, acc, ys, start)


def agent_act(policy: Policy, flat: jax.Array, deterministic=False, obs_stats=None):
    """``act(key, obs)`` of one agent's ``theta``: what ``play`` steps with."""
    params = policy.params(flat)
    return lambda key, obs: policy.act(key, params, obs, deterministic, obs_stats)


def episode(key, flat: jax.Array, env, policy: Policy, cfg: RolloutConfig, test=None, obs_stats=None):
    """One agent's episode: ``(return, steps)``; rewards after ``done`` are masked out.
    ``test``: an optional bool scalar; True acts with the mean action (a test episode).
    ``obs_stats``: normalise observations with them (see ``episode_obs``)."""
    ret, steps, _ = episode_obs(key, flat, env, policy, cfg, test, obs_stats)
    return ret, steps


def episode_obs(
    key, flat: jax.Array, env, policy: Policy, cfg: RolloutConfig, test=None, obs_stats=None, terms: bool = False,
    skip=None,
):
    """``episode`` that also returns the ObsStats of the observations the policy acted on (none
    for a test episode). With ``obs_stats`` the policy sees them normalised by those statistics.
    ``terms``: also return the episode's sum of each reward term (``reward_terms``), a dict.
    ``skip``: see ``play``."""
    deterministic = cfg.deterministic if test is None or cfg.deterministic else test
    counted = ~jnp.asarray(deterministic if test is None else test | cfg.deterministic, bool)
    obs_size = policy.observation_size
    shift = jnp.zeros((obs_size,)) if obs_stats is None else obs_stats.mean
    watch = None
    if cfg.normalize_obs:  # the statistics cost nothing where nobody reads them

        def update(moments, obs, alive):
            return normalizer.moments_add(moments, obs, shift, (alive & counted).astype(jnp.float32))

        watch = (normalizer.moments_init(obs_size), update)
    out = play(key, env, agent_act(policy, flat, deterministic, obs_stats), cfg.horizon,
               exit_check=cfg.exit_check, unroll=cfg.unroll, reward_shift=cfg.reward_shift, terms=terms, watch=watch,
               skip=skip)
    ret = out.ret
    moments = out.watched if cfg.normalize_obs else normalizer.moments_init(obs_size)
    result = (ret, out.steps, normalizer.moments_stats(moments, shift))
    return (*result, out.terms) if terms else result


def agent_keys(key, n: int, cfg: RolloutConfig, test_mask: jax.Array | None = None) -> jax.Array:
    """One key per agent row of a fitness call: ``split(key, n)``; with ``cfg.common_keys`` every
    training row gets the same key, or with ``cfg.key_groups`` that of its group (test rows, which act
    with the mean, keep distinct ones)."""
    keys = jax.random.split(key, n)
    if not cfg.common_keys or cfg.deterministic:
        return keys
    common = jax.random.fold_in(key, n)
    if cfg.key_groups:
        groups = (tuple(cfg.key_groups) + (0,) * n)[:n]
        same = jax.random.split(common, max(groups) + 1)[jnp.asarray(groups)]
    else:
        same = jnp.broadcast_to(common, keys.shape)
    if test_mask is None:
        return same
    return jnp.where(test_mask.reshape((n,) + (1,) * (keys.ndim - 1)), keys, same)


def evaluate(key, theta: jax.Array, env, cfg: RolloutConfig, test_mask: jax.Array | None = None, obs_stats=None,
             skip=None):
    """Returns and true step counts of every agent: ``theta: [P, D] -> ([P], [P])``.
    ``test_mask: [P]`` bool marks test episodes (mean action) batched with training ones.
    With ``cfg.normalize_obs`` also the pooled ObsStats of the training episodes. ``skip``: a
    bool scalar, True plays no episode (every return and step count 0; a finished seed's call)."""
    keys = agent_keys(key, theta.shape[0], cfg, test_mask)
    out = evaluate_keys(keys, theta, env, cfg, test_mask, obs_stats, skip=skip)
    if not cfg.normalize_obs:
        return out
    returns, steps, stats = out
    return returns, steps, normalizer.merge_batch(stats)


def evaluate_keys(
    keys: jax.Array, theta: jax.Array, env, cfg: RolloutConfig, test_mask: jax.Array | None = None, obs_stats=None,
    terms: bool = False, skip=None,
):
    """``evaluate`` with one key per agent (``keys: [P]``): what a device shard runs. With
    ``cfg.normalize_obs`` the third output holds every row's ObsStats (``[P]`` leaves).
    ``terms`` (one episode per row): a last output ``{term: [P]}`` of reward-term sums."""
    policy = policy_for(env, cfg)
    if theta.shape[-1] != policy.dim:
        raise ValueError(
            f"theta has {theta.shape[-1]} parameters per agent, the policy needs {policy.dim}"
        )
    if terms and cfg.episodes != 1:
        raise ValueError("reward terms are reported for one episode per row")
    stats = obs_stats if cfg.normalize_obs else None

    def run(key, flat, test=None):
        if cfg.episodes == 1:
            return episode_obs(key, flat, env, policy, cfg, test, stats, terms, skip)
        rets, steps, obs = jax.vmap(
            lambda k: episode_obs(k, flat, env, policy, cfg, test, stats, skip=skip)
        )(jax.random.split(key, cfg.episodes))
        return jnp.mean(rets), jnp.sum(steps), normalizer.merge_batch(obs)

    args = (keys, theta) if test_mask is None else (keys, theta, test_mask)
    if cfg.chunk_size is None or cfg.chunk_size >= theta.shape[0]:
        out = jax.vmap(run)(*args)
    else:
        out = jax.lax.map(lambda a: run(*a), args, batch_size=cfg.chunk_size)
    if terms:
        returns, steps, obs, sums = out
        return (returns, steps, obs, sums) if cfg.normalize_obs else (returns, steps, sums)
    returns, steps, obs = out
    return (returns, steps, obs) if cfg.normalize_obs else (returns, steps)


def fitness_fn(env, cfg: RolloutConfig):
    """``f(key, theta, test_mask=None[, obs_stats]) -> (returns, steps[, stats])`` for
    ``isl.step``; rows marked in ``test_mask`` (batched test episodes, ``ISLConfig.test_overlap``)
    use the mean action."""
    return partial(evaluate, env=env, cfg=cfg)


def test_cfg(cfg: RolloutConfig) -> RolloutConfig:
    """The settings of test episodes: the mean action, one episode per row, distinct keys."""
    return cfg.replace(deterministic=True, episodes=1, common_keys=False)


def true_reward(cfg: RolloutConfig) -> RolloutConfig:
    """The settings of a reported evaluation: test episodes of the whole episode limit, scored by
    the task's own reward."""
    return test_cfg(cfg).replace(reward_shift=0.0, train_horizon=0)

def evaluate_terms(key, theta: jax.Array, env, cfg: RolloutConfig, obs_stats=None):
    """``evaluate`` of ``theta: [N, D]``, one episode per row, that also sums the task's reward
    terms: ``(returns [N], steps [N], {term: [N]})``."""
    keys = agent_keys(key, theta.shape[0], cfg)
    out = evaluate_keys(keys, theta, env, cfg, None, obs_stats, terms=True)
    return out[0], out[1], out[-1]


def test_fn(env, cfg: RolloutConfig):
    """The deterministic (mean-action) evaluator for the best agent's test episodes."""
    return partial(evaluate, env=env, cfg=test_cfg(cfg))
