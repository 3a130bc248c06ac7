"""The generation loop: jitted chunks of generations, vmapped over seeds, stopped on a step budget.

``make_train(env, cfg, rollout_cfg)`` returns pure ``init(seed_keys)`` and ``chunk(carry)``
functions. A chunk is a ``lax.scan`` over ``generations_per_chunk`` generations of every seed
at once (``vmap`` over seeds); a seed whose step budget is spent stops changing, so a chunk is
a pure function of the carry and a run resumed from any chunk boundary repeats an
uninterrupted one bit for bit. The host only logs, checkpoints and updates progress between
chunks.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from isl_jax import isl, normalizer, rollout, search
from isl_jax.config import ConfigError, ISLConfig

INT32_MAX = 2**31 - 1
# The final evaluation's keys come from fold_in(key(seed), EVAL_TAG); training's from
# fold_in(key(seed), i) for the seed index i < --seeds, so the two never meet.
EVAL_TAG = INT32_MAX
# The final selection's (``--final-select``) from fold_in(key(seed), SELECT_TAG): apart from both.
SELECT_TAG = INT32_MAX - 1
# The true-return curve's (``curve_keys``) from fold_in(key(seed), CURVE_TAG): apart from all three.
CURVE_TAG = INT32_MAX - 2
CURVE_POINTS = 10  # points of the true-return curve a run measures before its final evaluation
CURVE_EPISODES = 5  # fresh episodes per seed at each point
FINAL_EPISODES = 100
# The final evaluation's protocol, recorded with every evaluation (``final_eval["protocol"]``):
# 1, every seed on one shared set of start states; 2, seed i on its own (``eval_keys``), scored
# with the task's own reward and split into its reward terms.
EVAL_PROTOCOL = 2


@struct.dataclass
class TrainState:
    """One seed's optimiser state, its PRNG key (raw key data, so it checkpoints as uint32) and
    the running statistics of the observations its training episodes saw (unused, count 0,
    unless the rollout normalises observations)."""

    isl: isl.ISLState
    key: jax.Array
    obs_stats: normalizer.ObsStats


@dataclasses.dataclass(frozen=True)
class Trainer:
    """The jittable pieces of a training run and what they were built from."""

    env: object
    cfg: ISLConfig
    rollout_cfg: rollout.RolloutConfig
    policy: object
    generations_per_chunk: int
    mesh: object = None  # a jax.sharding.Mesh over the agent axis, or None for one device
    # Seeds past their budget play no episode (one device): the same numbers, a shorter tail.
    skip_finished: bool = True

    def fitness_fns(self):
        """(fitness_fn, test_fn) of ``search.step``: sharded over ``mesh`` when there is one."""
        if self.mesh is not None:
            from isl_jax import sharding

            return sharding.sharded_fitness_fns(self.env, self.rollout_cfg, self.mesh)
        return rollout.fitness_fn(self.env, self.rollout_cfg), rollout.test_fn(self.env, self.rollout_cfg)

    def init(self, seed_keys: jax.Array) -> TrainState:
        """``seed_keys: [S]`` typed keys -> a TrainState with a leading seed axis."""

        def one(key):
            k_init, k_run = jax.random.split(key)
            stats = normalizer.init(self.policy.observation_size)
            context = stats if self.rollout_cfg.normalize_obs else None
            state = search.init(k_init, self.policy.template, self.cfg, context)
            return TrainState(isl=state, key=jax.random.key_data(k_run), obs_stats=stats)

        return jax.vmap(one)(seed_keys)

    def _generation(self, carry: TrainState, _):
        key, sub = jax.random.split(jax.random.wrap_key_data(carry.key))
        fitness_fn, test_fn = self.fitness_fns()
        obs_stats = carry.obs_stats
        active = carry.isl.env_steps < self.cfg.training_steps
        if self.mesh is None and self.skip_finished:
            # A seed past its budget plays no step (its generation is discarded below), so a
            # vmapped batch's episode loop waits only for the seeds still running.
            fitness_fn = partial(fitness_fn, skip=~active)
            test_fn = partial(test_fn, skip=~active)
        if self.rollout_cfg.normalize_obs:
            # This generation's episodes (tests included) see the statistics as they stand; its
            # training episodes' observations are merged in afterwards.
            fitness_fn = partial(fitness_fn, obs_stats=carry.obs_stats)
            test_fn = partial(test_fn, obs_stats=carry.obs_stats)
            new, metrics, seen = search.step(
                sub, carry.isl, fitness_fn, self.cfg, test_fn, has_aux=True, context=carry.obs_stats
            )
            obs_stats = normalizer.merge(carry.obs_stats, seen)
        else:
            new, metrics = search.step(sub, carry.isl, fitness_fn, self.cfg, test_fn)
        state, obs_stats = jax.tree.map(
            lambda n, o: jnp.where(active, n, o), (new, obs_stats), (carry.isl, carry.obs_stats)
        )
        metrics["active"] = active
        return TrainState(isl=state, key=jax.random.key_data(key), obs_stats=obs_stats), metrics

    def chunk(self, carry: TrainState) -> tuple[TrainState, dict]:
        """``generations_per_chunk`` generations of every seed; metrics are ``[K, S]``."""

        def one_seed(carry):
            return jax.lax.scan(self._generation, carry, None, self.generations_per_chunk)

        carry, metrics = jax.vmap(one_seed)(carry)
        return carry, jax.tree.map(lambda m: jnp.swapaxes(m, 0, 1), metrics)

    def best_params(self, carry: TrainState):
        """The best agent over all seeds (by archived test fitness): its network weights (a
        pytree), the observation statistics it acts with (None without normalisation) and the seed."""
        from isl_jax.sharding import to_host

        scores = to_host(carry.isl.archive.test_fitness[:, 0])
        seed = int(np.argmax(scores))
        weights = self.policy.params(jnp.asarray(to_host(carry.isl.archive.theta[seed, 0])))
        stats = None
        if self.rollout_cfg.normalize_obs:
            stats = jax.tree.map(lambda x: jnp.asarray(to_host(x[seed, 0])), carry.isl.archive.context)
        return weights, stats, seed

    def select_final(self, carry: TrainState, keys, episodes: int):
        """The final selection: every seed's archived agents play ``episodes`` episodes each (mean
        action, the task's own reward, seed i's from ``keys[i]``, the same start states for all its
        entries), and the archive is re-ordered by their mean returns, best first, those means its
        scores. Returns ``(carry, means [S, k] in the archive's old order, steps [S])``; the steps are
        added to ``env_steps``. An empty entry (score -inf) stays last."""
        archive = carry.isl.archive
        stats = archive.context if self.rollout_cfg.normalize_obs else None

        def one_seed(thetas, key, seed_stats):  # [k, D]: every entry on the start states of one key
            keys = jnp.broadcast_to(key, thetas.shape[:1])
            returns, steps, _ = evaluate_policies(self.env, self.rollout_cfg, thetas, keys, episodes, seed_stats)
            return returns.mean(axis=1), steps.sum(axis=1)

        means, steps = jax.vmap(one_seed)(archive.theta, keys, stats)
        means = jnp.where(jnp.isfinite(archive.test_fitness), isl.sanitize(means), -jnp.inf)
        order = jnp.argsort(-means, axis=1, stable=True)
        take = jax.vmap(lambda x, o: x[o])
        archive = archive.replace(
            theta=take(archive.theta, order),
            test_fitness=take(means, order),
            test_count=jnp.full_like(archive.test_count, float(episodes)),
            context=jax.tree.map(lambda x: take(x, order), archive.context),
        )
        total = steps.sum(axis=1)
        state = carry.isl.replace(archive=archive, env_steps=carry.isl.env_steps + total)
        return carry.replace(isl=state), means, total

    def final_evaluation(self, carry: TrainState, keys, episodes: int = FINAL_EPISODES):
        """Every seed's returned policy (its archive's best, with the observation statistics it
        was tested with) on ``episodes`` fresh episodes, mean action, seed i's from ``keys[i]``
        (``eval_keys``): ``(returns [S, N], steps [S, N], {term: [S, N]})``."""
        archive = carry.isl.archive
        stats = jax.tree.map(lambda x: x[:, 0], archive.context) if self.rollout_cfg.normalize_obs else None
        return evaluate_policies(self.env, self.rollout_cfg, archive.theta[:, 0], keys, episodes, stats)


def evaluate_policies(env, rollout_cfg, thetas: jax.Array, keys, episodes: int = FINAL_EPISODES, obs_stats=None):
    """``thetas: [S, D]`` (one returned policy per seed) on ``episodes`` episodes each, mean
    action, the task's own reward (no training shift), policy i's episodes from ``keys[i]``:
    ``(returns [S, N], steps [S, N], {term: [S, N]})``, the last the reward terms' sums.
    ``obs_stats``: per-policy observation statistics (``[S, ...]`` leaves) or None."""
    cfg = rollout.true_reward(rollout_cfg)

    def one(theta, key, stats):
        batch = jnp.broadcast_to(theta, (episodes, theta.shape[-1]))
        return rollout.evaluate_terms(key, batch, env, cfg, obs_stats=stats)

    if obs_stats is None:
        return jax.vmap(lambda t, k: one(t, k, None))(thetas, keys)
    return jax.vmap(one)(thetas, keys, obs_stats)


def eval_key(seed: int) -> jax.Array:
    """The root of the final evaluation's keys, apart from every key training uses."""
    return jax.random.fold_in(jax.random.key(seed), EVAL_TAG)


def eval_keys(seed: int, seeds: int) -> jax.Array:
    """``[S]`` keys of the final evaluation: seed index i's episodes from ``fold_in(eval_key(seed), i)``,
    so the seeds are evaluated on distinct start states (and seed i of any run on the same ones)."""
    return _per_seed(eval_key(seed), seeds)


def select_keys(seed: int, seeds: int) -> jax.Array:
    """``[S]`` keys of ``--final-select``: seed index i's from ``fold_in(fold_in(key(seed), SELECT_TAG), i)``,
    never used in training or in the final evaluation."""
    return _per_seed(jax.random.fold_in(jax.random.key(seed), SELECT_TAG), seeds)


def curve_keys(seed: int, seeds: int, point: int) -> jax.Array:
    """``[S]`` keys of the true-return curve's ``point``-th measurement: seed index i's from
    ``fold_in(fold_in(fold_in(key(seed), CURVE_TAG), point), i)``, never used in training or by the final
    evaluation or selection."""
    root = jax.random.fold_in(jax.random.fold_in(jax.random.key(seed), CURVE_TAG), point)
    return _per_seed(root, seeds)


def _per_seed(root, seeds: int) -> jax.Array:
    """``[S]`` keys ``fold_in(root, i)``, one per seed index."""
    return jax.vmap(lambda i: jax.random.fold_in(root, i))(jnp.arange(seeds))


def eval_protocol(final: dict) -> int:
    """The protocol a recorded final evaluation ran under (records without the field: by their keys note)."""
    if "protocol" in final:
        return int(final["protocol"])
    return 2 if str(final.get("keys", "")).startswith("seed index i") else 1


def eval_keys_note(seed: int) -> str:
    """How ``eval_keys(seed, S)`` derives its keys, as ``final_eval["keys"]`` records it."""
    return f"seed index i: fold_in(fold_in(key({seed}), {EVAL_TAG}), i), never used in training; mean action"


def summarize_final(returns, steps=None, terms=None) -> dict:
    """Per-seed mean and std of a final evaluation ``[S, N]``, and mean +- std over seeds; with
    ``steps`` and ``terms`` (``{name: [S, N]}``) the episode length and each reward term's
    per-episode sum the same way (``length``, ``terms``)."""
    returns = np.asarray(returns, float)
    per_seed = returns.mean(axis=1)
    out = {
        "episodes": int(returns.shape[1]),
        "per_seed_mean": per_seed.tolist(),
        "per_seed_std": returns.std(axis=1).tolist(),
        "mean": float(per_seed.mean()),
        "std": float(per_seed.std()),
    }
    if steps is not None:
        out["length"] = _over_seeds(steps)
    if terms is not None:
        out["terms"] = {name: _over_seeds(values) for name, values in sorted(terms.items())}
    return out


def _over_seeds(values) -> dict:
    """``[S, N]`` per-episode values: each seed's mean, and mean +- std of those over seeds."""
    per_seed = np.asarray(values, float).mean(axis=1)
    return {"per_seed_mean": per_seed.tolist(), "mean": float(per_seed.mean()), "std": float(per_seed.std())}


def describe_terms(final: dict) -> str:
    """``final_eval``'s episode length and reward terms in words: "length 1000; reward_forward
    2,607 +- 40, ..."; "" for an evaluation that recorded none."""
    parts = []
    if "length" in final:
        parts.append(f"length {final['length']['mean']:.0f} +- {final['length']['std']:.0f}")
    for name, value in final.get("terms", {}).items():
        parts.append(f"{name} {value['mean']:.2f} +- {value['std']:.2f}")
    return ", ".join(parts)


def steps_per_generation(cfg: ISLConfig, episode_length: int, episodes: int = 1) -> int:
    """The most env steps one generation can take (every episode runs to the limit)."""
    tests = cfg.test_episodes * (2 if cfg.retest else 1)
    return (cfg.pop_size * episodes + tests) * episode_length


def default_generations_per_chunk(cfg: ISLConfig, episode_length: int, updates: int = 100) -> int:
    """Enough generations per jitted call for about ``updates`` progress updates per run."""
    per_gen = (cfg.pop_size + cfg.test_episodes) * episode_length  # nominal: chunking must not change with options
    return int(max(1, min(50, cfg.max_env_steps // (updates * per_gen))))


def make_trainer(
    env,
    cfg: ISLConfig,
    rollout_cfg: rollout.RolloutConfig,
    generations_per_chunk: int | None = None,
    mesh=None,
) -> Trainer:
    """Build the jittable training pieces for ``env``."""
    # A generation's steps are summed in int32 (the run's total is 64-bit: isl_jax.count).
    if steps_per_generation(cfg, rollout_cfg.horizon, rollout_cfg.episodes) > INT32_MAX:
        raise ConfigError(f"one generation's steps must stay below {INT32_MAX:,}: fewer agents or shorter episodes")
    k = generations_per_chunk or default_generations_per_chunk(cfg, rollout_cfg.horizon)
    return Trainer(
        env=env,
        cfg=cfg,
        rollout_cfg=rollout_cfg,
        policy=rollout.policy_for(env, rollout_cfg),
        generations_per_chunk=int(k),
        mesh=mesh if mesh is not None and mesh.devices.size > 1 else None,
    )


def seed_keys(seed: int, num_seeds: int) -> jax.Array:
    """Independent keys for ``num_seeds`` runs from one integer seed."""
    base = jax.random.key(seed)
    return jax.vmap(lambda i: jax.random.fold_in(base, i))(jnp.arange(num_seeds))


def finished(carry: TrainState, cfg: ISLConfig) -> bool:
    """True once every seed has spent its training budget (``cfg.training_steps``)."""
    return bool(jnp.all(carry.isl.env_steps >= cfg.training_steps))


def config_devices(trainer) -> int:
    return 1 if trainer.mesh is None else int(trainer.mesh.devices.size)


def device_name() -> str:
    d = jax.devices()[0]
    return f"{d.platform}:{getattr(d, 'device_kind', d.platform)}"


def device_slug(name: str | None = None) -> str:
    """The device part of ``device_name()`` as results file names use it: "NVIDIA-H100-80GB-HBM3"."""
    return (name or device_name()).split(":")[-1].replace(" ", "-")


def one_seed_at_a_time(chunk_one, cfg: ISLConfig, workers: int = 1):
    """A chunk function for a carry of S seeds from ``chunk_one``, a chunk compiled for one: each call runs one
    chunk of every seed short of its budget, ``workers`` seeds at a time on threads of their own (a finished
    seed is not run, and no seed waits on another's episodes), so each seed has the numbers it has alone.
    Metrics are ``[K, S]`` as ``Trainer.chunk``'s (a finished seed's rows inactive)."""
    from concurrent.futures import ThreadPoolExecutor

    # Taking seed i out and putting it back: one compiled call each (i traced), not an op per leaf.
    take = jax.jit(lambda carry, i: jax.tree.map(lambda x: jax.lax.dynamic_slice_in_dim(x, i, 1), carry))
    blank = jax.jit(lambda m, seeds: jax.tree.map(lambda x: jnp.zeros(x.shape[:1] + (seeds,) + x.shape[2:], x.dtype),
                                                  m), static_argnums=1)

    @jax.jit
    def put(carry, part, acc, metrics, i):
        carry = jax.tree.map(lambda x, y: jax.lax.dynamic_update_slice_in_dim(x, y, i, 0), carry, part)
        acc = jax.tree.map(lambda a, m: jax.lax.dynamic_update_slice_in_dim(a, m, i, 1), acc, metrics)
        return carry, acc

    pool = ThreadPoolExecutor(workers) if workers > 1 else None
    run = lambda part: jax.block_until_ready(chunk_one(part))  # noqa: E731  (a thread waits on its own seed)

    def chunk(carry: TrainState):
        mask = np.asarray(jax.device_get(carry.isl.env_steps < cfg.training_steps))
        short = [jnp.int32(i) for i in np.flatnonzero(mask)]
        parts = [take(carry, i) for i in short]
        outs = list(pool.map(run, parts)) if pool is not None else [chunk_one(part) for part in parts]
        acc = None
        for i, (part, metrics) in zip(short, outs, strict=True):
            acc = blank(metrics, mask.shape[0]) if acc is None else acc
            carry, acc = put(carry, part, acc, metrics, i)
        return carry, acc

    return chunk


def fit(chunk, carry: TrainState, cfg: ISLConfig, on_chunk=None, stop=None) -> tuple[TrainState, str]:
    """The host loop: ``chunk(carry) -> (carry, metrics)`` (compiled) until every seed has spent
    its budget. After each chunk, ``on_chunk(carry, metrics, seconds)`` (log, checkpoint,
    progress: brax's ``progress_fn``) and ``stop()``, whose answer other than None ends the loop
    early. Returns the carry and why it stopped: "budget" or ``stop``'s answer."""
    import time

    while not finished(carry, cfg):
        t = time.time()
        carry, metrics = chunk(carry)
        jax.block_until_ready(carry)
        if on_chunk is not None:
            on_chunk(carry, metrics, time.time() - t)
        why = None if stop is None else stop()
        if why is not None:
            return carry, why
    return carry, "budget"
