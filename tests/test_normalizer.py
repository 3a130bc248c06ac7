"""Observation normalisation: the parallel merge against NumPy, through the rollout (chunked and
not), and its place in the trainer's state."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import toy

from isl_jax import normalizer, rollout


def _stats_of(batch):
    """ObsStats of an ``[N, O]`` NumPy batch through the episode accumulator (around a shift)."""
    shift = jnp.asarray(batch[0])
    moments = normalizer.moments_init(batch.shape[1])
    for row in batch:
        moments = normalizer.moments_add(moments, jnp.asarray(row), shift, jnp.ones(()))
    return normalizer.moments_stats(moments, shift)


def test_merge_of_uneven_chunks_equals_numpy():
    rng = np.random.default_rng(0)
    data = rng.normal([3.0, -50.0, 0.1], [1.0, 10.0, 0.01], size=(97, 3)).astype(np.float32)
    chunks = np.split(data, [5, 6, 40, 71])
    stats = normalizer.init(3)
    for c in chunks[:2]:  # one at a time ...
        stats = normalizer.merge(stats, _stats_of(c))
    rest = jax.tree.map(lambda *xs: jnp.stack(xs), *[_stats_of(c) for c in chunks[2:]])
    stats = normalizer.update(stats, rest)  # ... then a batch of them at once
    assert float(stats.count) == 97
    np.testing.assert_allclose(stats.mean, data.mean(0), rtol=1e-5)
    np.testing.assert_allclose(stats.var, data.var(0), rtol=1e-4)


def test_normalize_is_the_identity_before_any_observation_and_clips_after():
    obs = jnp.array([1.0, -2.0, 40.0])
    np.testing.assert_array_equal(normalizer.normalize(obs, normalizer.init(3)), obs)
    stats = normalizer.ObsStats(count=jnp.array(4.0), mean=jnp.zeros(3), m2=jnp.full(3, 4.0))
    np.testing.assert_allclose(normalizer.normalize(obs, stats), [1.0, -2.0, normalizer.CLIP], rtol=1e-5)


def _reference(key, pop, cfg):
    """NumPy mean and variance of every observation the training episodes acted on."""
    seen = []
    for agent_key in rollout.agent_keys(key, pop, cfg):
        seed = jax.random.key_data(jax.random.split(agent_key)[0])
        length = min(int(toy.episode_length(seed, toy.ToyEnv.limit)), cfg.episode_length)
        seen += [np.asarray(toy.observation(seed, t)) for t in range(length)]
    seen = np.stack(seen)
    return len(seen), seen.mean(0), seen.var(0)


@pytest.mark.parametrize("chunk_size", [None, 3])
def test_rollout_statistics_equal_numpy_over_agents_and_chunks(chunk_size):
    env = toy.ToyEnv()
    cfg = rollout.RolloutConfig(episode_length=10, normalize_obs=True, chunk_size=chunk_size, noise="none")
    policy = rollout.policy_for(env, cfg)
    theta = 0.1 * jax.random.normal(jax.random.key(1), (7, policy.dim))
    key = jax.random.key(2)
    _, steps, stats = jax.jit(rollout.fitness_fn(env, cfg))(key, theta, obs_stats=normalizer.init(toy.OBS))
    count, mean, var = _reference(key, 7, cfg)
    assert float(stats.count) == count == int(np.sum(steps))
    np.testing.assert_allclose(stats.mean, mean, rtol=1e-5)
    np.testing.assert_allclose(stats.var, var, rtol=1e-4)


def test_test_episodes_add_nothing_to_the_statistics():
    env = toy.ToyEnv()
    cfg = rollout.RolloutConfig(episode_length=10, normalize_obs=True, noise="none")
    policy = rollout.policy_for(env, cfg)
    theta = jnp.zeros((6, policy.dim))
    mask = jnp.arange(6) >= 4
    fit = jax.jit(rollout.fitness_fn(env, cfg))
    _, steps, stats = fit(jax.random.key(0), theta, test_mask=mask, obs_stats=normalizer.init(toy.OBS))
    assert float(stats.count) == int(np.sum(np.asarray(steps)[:4]))
    _, _, none = jax.jit(rollout.test_fn(env, cfg))(jax.random.key(0), theta, obs_stats=normalizer.init(toy.OBS))
    assert float(none.count) == 0


def test_common_keys_give_every_training_row_the_same_episode():
    cfg = rollout.RolloutConfig(common_keys=True)
    mask = jnp.arange(5) >= 3
    keys = jax.random.key_data(rollout.agent_keys(jax.random.key(0), 5, cfg, mask))
    assert (keys[:3] == keys[0]).all()
    assert len({tuple(k) for k in np.asarray(keys[3:])} | {tuple(np.asarray(keys[0]))}) == 3
    plain = jax.random.key_data(rollout.agent_keys(jax.random.key(0), 5, cfg.replace(common_keys=False)))
    assert len({tuple(k) for k in np.asarray(plain)}) == 5


class _DivergesAfterItsEnd(toy.ToyEnv):
    """The toy env whose observations turn NaN once the episode is over (a physics engine stepped on
    past a fall may diverge): the steps after ``done`` are never counted, so nothing changes."""

    def step(self, state, action):
        out = super().step(state, action)
        return out.replace(obs=jnp.where(state.done > 0, jnp.nan, out.obs))


def test_observations_after_an_episodes_end_never_reach_the_statistics():
    cfg = rollout.RolloutConfig(episode_length=10, normalize_obs=True, noise="none", exit_check=5)
    policy = rollout.policy_for(toy.ToyEnv(), cfg)
    theta = 0.1 * jax.random.normal(jax.random.key(1), (7, policy.dim))
    key, start = jax.random.key(2), normalizer.init(toy.OBS)
    plain = jax.jit(rollout.fitness_fn(toy.ToyEnv(), cfg))(key, theta, obs_stats=start)
    diverging = jax.jit(rollout.fitness_fn(_DivergesAfterItsEnd(), cfg))(key, theta, obs_stats=start)
    assert np.isnan(np.asarray(jax.jit(lambda: _DivergesAfterItsEnd().step(
        _DivergesAfterItsEnd().step(toy.ToyEnv().reset(key), jnp.zeros(2)).replace(done=jnp.ones(())),
        jnp.zeros(2)))().obs)).all()  # the stub does diverge
    for a, b in zip(jax.tree.leaves(plain), jax.tree.leaves(diverging), strict=True):
        np.testing.assert_array_equal(a, b)
    # A non-finite observation of a counted step is left out as well.
    moments = normalizer.moments_add(normalizer.moments_init(2), jnp.array([1.0, 2.0]), jnp.zeros(2), jnp.ones(()))
    moments = normalizer.moments_add(moments, jnp.array([jnp.nan, 5.0]), jnp.zeros(2), jnp.ones(()))
    stats = normalizer.moments_stats(moments, jnp.zeros(2))
    assert float(stats.count) == 1 and np.array_equal(stats.mean, [1.0, 2.0])
