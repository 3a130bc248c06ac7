"""The trainer on a cheap env: the final evaluation's keys, observation statistics in the state,
and chunked runs that equal straight ones."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import toy

import isl_jax as isl
from isl_jax import checkpoints, outputs, rollout, train

CFG = isl.ISLConfig(pop_size=6, split=(3, 2, 1), test_episodes=2, max_env_steps=2_000, retest=True)
RCFG = rollout.RolloutConfig(episode_length=10, normalize_obs=True, common_keys=True, noise="none",
                             param="fan_in", output_gain=0.1)


def _trainer(env, cfg=CFG, rcfg=RCFG, k=3):
    return train.make_trainer(env, cfg, rcfg, generations_per_chunk=k)


def test_final_evaluation_never_reuses_a_training_key():
    seen = []
    env = toy.ToyEnv()
    env.on_reset = lambda seed: seen.append(np.asarray(seed).reshape(-1, 2).copy())
    trainer = _trainer(env)
    carry = trainer.init(train.seed_keys(0, 2))
    for _ in range(3):
        carry, _ = jax.jit(trainer.chunk)(carry)
    jax.effects_barrier()
    training = {tuple(k) for batch in seen for k in batch}
    seen.clear()
    returns = jax.jit(trainer.final_evaluation, static_argnums=2)(carry, train.eval_keys(0, 2), 20)[0]
    jax.effects_barrier()
    final = {tuple(k) for batch in seen for k in batch}
    assert returns.shape == (2, 20)
    assert len(training) > 50 and len(final) == 40  # 20 distinct start states per seed, none shared
    assert not training & final


def test_observation_statistics_count_every_training_step_and_travel_with_the_archive():
    env = toy.ToyEnv()
    trainer = _trainer(env)
    carry = trainer.init(train.seed_keys(1, 2))
    carry, metrics = jax.jit(trainer.chunk)(carry)
    # Every training step of every generation was merged in (no test step).
    np.testing.assert_array_equal(carry.obs_stats.count, np.asarray(carry.isl.train_steps, np.float32))
    assert (carry.isl.env_steps > carry.isl.train_steps).all()
    # The archive keeps the statistics its best was tested with: an earlier generation's.
    ctx = carry.isl.archive.context
    assert (ctx.count[:, 0] <= carry.obs_stats.count).all() and (ctx.count[:, 0] > 0).all()


def test_chunks_of_any_size_give_the_same_run():
    env = toy.ToyEnv()
    a, b = _trainer(env, k=2), _trainer(env, k=3)
    ca, cb = a.init(train.seed_keys(5, 2)), b.init(train.seed_keys(5, 2))
    for _ in range(3):
        ca, _ = jax.jit(a.chunk)(ca)
    for _ in range(2):
        cb, _ = jax.jit(b.chunk)(cb)
    for x, y in zip(jax.tree.leaves(ca), jax.tree.leaves(cb), strict=True):
        np.testing.assert_array_equal(x, y)


def test_retest_scores_the_archived_best_by_all_its_test_episodes():
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=3, retest=True)
    ones = jnp.ones(4, jnp.int32)
    state = isl.init(jax.random.key(0), 8, cfg)
    theta0 = jax.random.normal(jax.random.key(1), (4, 8))
    state, m0 = isl.tell(state, theta0, jnp.arange(4.0), ones, jnp.array([3.0, 4.0, 5.0]), jnp.ones(3, jnp.int32),
                         cfg, retest_fitness=jnp.zeros(3), retest_steps=jnp.ones(3, jnp.int32))
    # Nothing to re-test yet: only the generation's best (agent 3) is archived, its retest uncounted.
    assert float(state.archive.test_fitness[0]) == 4.0 and float(state.archive.test_count[0]) == 3
    assert int(m0["env_steps"]) == 4 + 3
    np.testing.assert_array_equal(state.archive.best, theta0[3])
    # Its fresh tests score 1, 1, 1: its score becomes the mean of all six, (12 + 3) / 6 = 2.5, and a
    # challenger tested at 2.0 stays behind it.
    theta1 = theta0 + 1.0
    state, m1 = isl.tell(state, theta1, jnp.arange(4.0), ones, jnp.full(3, 2.0), jnp.ones(3, jnp.int32),
                         cfg, retest_fitness=jnp.ones(3), retest_steps=jnp.ones(3, jnp.int32))
    assert float(state.archive.test_fitness[0]) == 2.5 and float(state.archive.test_count[0]) == 6
    np.testing.assert_array_equal(state.archive.best, theta0[3])
    assert int(m1["env_steps"]) == 7 + 4 + 3 + 3
    # Fresh tests at -10 sink it below a challenger at 2.0: the challenger takes its place.
    state, _ = isl.tell(state, theta1, jnp.arange(4.0), ones, jnp.full(3, 2.0), jnp.ones(3, jnp.int32),
                        cfg, retest_fitness=jnp.full(3, -10.0), retest_steps=jnp.ones(3, jnp.int32))
    assert float(state.archive.test_fitness[0]) == 2.0 and float(state.archive.test_count[0]) == 3
    np.testing.assert_array_equal(state.archive.best, theta1[3])


def test_paired_tests_score_a_newcomer_by_its_difference_from_the_retested_best():
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=3, retest=True, paired_tests=True,
                         archive_size=5)
    ones, three = jnp.ones(4, jnp.int32), jnp.ones(3, jnp.int32)
    state = isl.init(jax.random.key(0), 8, cfg)
    theta0 = jax.random.normal(jax.random.key(1), (4, 8))
    state, _ = isl.tell(state, theta0, jnp.arange(4.0), ones, jnp.array([3.0, 4.0, 5.0]), three,
                        cfg, retest_fitness=jnp.zeros(3), retest_steps=three)
    assert float(state.archive.test_fitness[0]) == 4.0  # nothing to pair with: its own mean
    # The best re-tests at 1, 1, 1 (score (12 + 3) / 6 = 2.5); a challenger at 2, 2, 2 on the same
    # start states beats it by 1: it enters at 3.5 and leads (unpaired, its 2.0 stayed behind).
    theta1 = theta0 + 1.0
    state, _ = isl.tell(state, theta1, jnp.arange(4.0), ones, jnp.full(3, 2.0), three,
                        cfg, retest_fitness=jnp.ones(3), retest_steps=three)
    np.testing.assert_allclose(state.archive.test_fitness[:2], [3.5, 2.5])
    np.testing.assert_array_equal(state.archive.best, theta1[3])
    # Its re-test at 0, 0, 0 lowers it to (10.5 + 0) / 6 = 1.75, and the entry behind it moves by the
    # same -1.75 (to 0.75): the order stays; a challenger 2 worse than the best enters at -0.25.
    theta2 = theta0 - 1.0
    state, _ = isl.tell(state, theta2, jnp.arange(4.0), ones, jnp.full(3, -2.0), three,
                        cfg, retest_fitness=jnp.zeros(3), retest_steps=three)
    np.testing.assert_allclose(state.archive.test_fitness[:3], [1.75, 0.75, -0.25])
    np.testing.assert_array_equal(state.archive.theta[:3], jnp.stack([theta1[3], theta0[3], theta2[3]]))


def test_without_the_paired_shift_a_retest_moves_only_the_best_and_a_bad_top_sinks_below_the_others():
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=3, retest=True, paired_tests=True,
                         paired_shift=False, archive_size=5)
    ones, three = jnp.ones(4, jnp.int32), jnp.ones(3, jnp.int32)
    state = isl.init(jax.random.key(0), 8, cfg)
    theta0 = jax.random.normal(jax.random.key(1), (4, 8))
    state, _ = isl.tell(state, theta0, jnp.arange(4.0), ones, jnp.array([3.0, 4.0, 5.0]), three,
                        cfg, retest_fitness=jnp.zeros(3), retest_steps=three)
    theta1 = theta0 + 1.0  # enters at 2.5 + 1 = 3.5 over the re-tested best's 2.5, as with the shift
    state, _ = isl.tell(state, theta1, jnp.arange(4.0), ones, jnp.full(3, 2.0), three,
                        cfg, retest_fitness=jnp.ones(3), retest_steps=three)
    np.testing.assert_allclose(state.archive.test_fitness[:2], [3.5, 2.5])
    # Its re-test at 0, 0, 0 lowers it to 1.75 and nothing else: the entry it displaced (2.5) leads
    # again; a challenger 2 worse than the re-tested one (1.75) on the same start states enters at -0.25.
    theta2 = theta0 - 1.0
    state, _ = isl.tell(state, theta2, jnp.arange(4.0), ones, jnp.full(3, -2.0), three,
                        cfg, retest_fitness=jnp.zeros(3), retest_steps=three)
    np.testing.assert_allclose(state.archive.test_fitness[:3], [2.5, 1.75, -0.25])
    np.testing.assert_array_equal(state.archive.theta[:3], jnp.stack([theta0[3], theta1[3], theta2[3]]))
    with pytest.raises(isl.ConfigError, match="needs paired_tests"):
        isl.ISLConfig(paired_shift=False)


def test_paired_tests_meet_the_same_start_states():
    # A test return of start-state noise (from the episode's key) plus the agent's first weight:
    # paired, the noise cancels and the archive's two entries differ by their weights exactly.
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=3, retest=True, paired_tests=True,
                         archive_size=5)

    def fitness(key, theta):
        noise = 10.0 * jax.vmap(lambda k: jax.random.normal(k))(jax.random.split(key, theta.shape[0]))
        return noise + theta[:, 0], jnp.ones(theta.shape[0], jnp.int32)

    state = isl.init(jax.random.key(0), 8, cfg)
    for i in range(6):
        state, _ = isl.step(jax.random.key(10 + i), state, fitness, cfg)
    a = state.archive
    np.testing.assert_allclose(a.test_fitness[0] - a.test_fitness[1], a.theta[0, 0] - a.theta[1, 0], atol=1e-4)
    with pytest.raises(isl.ConfigError, match="needs retest"):
        isl.ISLConfig(paired_tests=True)


def test_paper_preset_is_the_plain_reading():
    from isl_jax.settings import Settings

    s = Settings(preset="paper")
    r, c = s.rollout_config(), s.isl_config()
    assert (r.param, r.noise, r.normalize_obs, r.common_keys, r.episodes, c.retest, c.init_scale) == (
        "plain", "state", False, False, 1, False, 1.0)
    assert Settings(preset="paper", noise="none").noise == "none"  # a flag beats the preset


def test_a_preset_can_choose_per_task():
    from isl_jax.settings import Settings

    assert Settings(env="swimmer").param == "plain"
    assert Settings(env="swimmer").normalize_obs is False
    assert Settings(env="reacher").param == "fan_in"
    assert Settings(env="swimmer", param="fan_in").param == "fan_in"


def test_step_counts_pass_2_to_the_31_without_wrapping_and_alpha_keeps_falling():
    """The library path: a budget past int32 (P = 65,536 at 1,000-step episodes passes 2^31 in
    33 generations). Counts stay exact, the budget check holds, alpha only decreases."""
    budget = 2**34
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=1, max_env_steps=budget)
    per_gen = 2**30  # each agent "takes" 2^28 steps, the test episode 2^28 more

    def fitness(key, theta):
        return -jnp.sum(theta**2, axis=1), jnp.full(theta.shape[0], 2**28, jnp.int32)

    state = isl.init(jax.random.key(0), 5, cfg)
    state, metrics = jax.jit(lambda s: isl.evolve(jax.random.key(1), s, fitness, cfg, 8))(state)
    steps = np.asarray(metrics["env_steps"])
    assert steps.dtype == np.uint64
    np.testing.assert_array_equal(steps, (per_gen + 2**28) * np.arange(1, 9, dtype=np.uint64))
    assert int(state.env_steps) == 8 * (per_gen + 2**28) > 2**32
    assert int(state.train_steps) == 8 * per_gen
    assert np.all(np.diff(np.asarray(metrics["alpha"])) <= 0) and float(metrics["alpha"][-1]) < cfg.alpha_max
    assert not bool(state.env_steps >= budget) and bool(state.env_steps >= 8 * (per_gen + 2**28))
    assert bool(state.env_steps > state.train_steps)
    assert int(metrics["env_steps"][1] - metrics["env_steps"][0]) == per_gen + 2**28


def test_a_checkpoint_with_int32_step_counts_still_resumes(tmp_path):
    """Run folders written before the 64-bit counts hold int32 ``env_steps``/``train_steps``."""
    from isl_jax.count import Count

    trainer = _trainer(toy.ToyEnv())
    carry, _ = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(2, 2)))
    is_count = lambda x: isinstance(x, Count)  # noqa: E731
    old = jax.tree.map(lambda x: jnp.asarray(np.asarray(x), jnp.int32) if is_count(x) else x, carry, is_leaf=is_count)
    manager = checkpoints.checkpoint_manager(tmp_path)
    checkpoints.save_checkpoint(manager, 1, old, {"chunk": 1, "elapsed": 0.0})
    restored, meta, damaged = checkpoints.restore_checkpoint(manager, carry)
    manager.close()
    assert meta["chunk"] == 1 and damaged == []
    assert isinstance(restored.isl.env_steps, Count)
    np.testing.assert_array_equal(np.asarray(restored.isl.env_steps), np.asarray(carry.isl.env_steps))
    np.testing.assert_array_equal(np.asarray(restored.isl.train_steps), np.asarray(carry.isl.train_steps))
    np.testing.assert_array_equal(restored.isl.theta, carry.isl.theta)


def test_a_checkpoint_from_before_an_optional_state_field_still_resumes(tmp_path):
    """ISLState fields that are None unless their option is on (the centre) have no key in a checkpoint
    written before they existed; it still restores, and a run with them on restores them."""
    trainer = _trainer(toy.ToyEnv())
    carry, _ = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(2, 2)))
    assert carry.isl.centre is None
    manager = checkpoints.checkpoint_manager(tmp_path / "old")
    # no such keys:
    checkpoints.save_checkpoint(manager, 1, checkpoints._without_none(carry), {"chunk": 1, "elapsed": 0.0})
    restored, _, damaged = checkpoints.restore_checkpoint(manager, carry)
    manager.close()
    assert damaged == [] and restored.isl.centre is None
    jax.tree.map(np.testing.assert_array_equal, restored, carry)
    on = carry.replace(isl=carry.isl.replace(centre=jnp.arange(3.0)))
    manager = checkpoints.checkpoint_manager(tmp_path / "on")
    checkpoints.save_checkpoint(manager, 1, on, {"chunk": 1, "elapsed": 0.0})
    restored, _, _ = checkpoints.restore_checkpoint(manager, on)
    manager.close()
    np.testing.assert_array_equal(restored.isl.centre, np.arange(3.0))
    # One from before a field was added and after two were removed (checkpoints.RETIRED_STATE): it recorded the
    # removed fields' None (the pairs' direction, the stride learners' stride) and the centre's.
    old = checkpoints._without_none(carry)
    old["isl"] = {**old["isl"], "direction": None, "stride": None, "centre": None}
    manager = checkpoints.checkpoint_manager(tmp_path / "older")
    checkpoints.save_checkpoint(manager, 1, old, {"chunk": 1, "elapsed": 0.0})
    restored, _, damaged = checkpoints.restore_checkpoint(manager, carry)
    manager.close()
    assert damaged == [] and restored.isl.centre is None
    jax.tree.map(np.testing.assert_array_equal, restored, carry)


def test_a_checkpoint_written_on_another_device_restores_onto_this_one(tmp_path):
    """A run saved on a GPU resumes (and is read by the benchmarks) on a CPU: orbax records each array's device
    (``cuda:0``) beside it, and the restore places every array on the template's devices instead."""
    trainer = _trainer(toy.ToyEnv())
    carry, _ = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(2, 2)))
    manager = checkpoints.checkpoint_manager(tmp_path)
    checkpoints.save_checkpoint(manager, 1, carry, {"chunk": 1, "elapsed": 0.0})
    manager.close()
    (sharding,) = tmp_path.glob("checkpoints/1/state/_sharding")
    here = jax.devices()[0]
    text = sharding.read_text()
    assert f"{here.platform}:{here.id}" in text
    sharding.write_text(text.replace(f"{here.platform}:{here.id}", "cuda:0"))  # as a GPU's run writes it
    manager = checkpoints.checkpoint_manager(tmp_path)
    restored, meta, damaged = checkpoints.restore_checkpoint(manager, carry)
    manager.close()
    assert damaged == [] and meta["chunk"] == 1
    jax.tree.map(np.testing.assert_array_equal, restored, carry)
    assert all(leaf.devices() == {here} for leaf in jax.tree.leaves(restored))


def test_seeds_past_their_budget_play_no_episode_and_change_no_number():
    import envs

    env = envs.make("point")
    rcfg = rollout.RolloutConfig(episode_length=60, exit_check=10, noise="none", normalize_obs=True, common_keys=True)
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=1, max_env_steps=1_500, retest=True)
    # A finished seed's call: no step played, every return 0.
    theta = jax.random.normal(jax.random.key(0), (3, rollout.policy_for(env, rcfg).dim))
    ret, steps, _ = rollout.evaluate(jax.random.key(1), theta, env, rcfg, skip=jnp.bool_(True))
    assert not np.any(np.asarray(steps)) and not np.any(np.asarray(ret))
    # Seeds whose episodes differ in length reach the budget in different generations; skipping the
    # finished ones changes no number of any seed.
    runs = {}
    for skip in (True, False):
        trainer = dataclasses.replace(train.make_trainer(env, cfg, rcfg, generations_per_chunk=4), skip_finished=skip)
        carry, rows = trainer.init(train.seed_keys(3, 3)), []
        chunk = jax.jit(trainer.chunk)
        while not bool(np.all(np.asarray(carry.isl.env_steps.to_float()) >= cfg.max_env_steps)):
            carry, metrics = chunk(carry)
            rows.append(np.asarray(metrics["active"]))
        runs[skip] = (carry, rows)
    (a, rows), (b, _) = runs[True], runs[False]
    mixed = [r for r in rows if r.any() and not r.all()]
    assert mixed, "no chunk ran with one seed finished and another not"
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def test_seeds_one_after_another_give_each_seed_the_numbers_of_the_batch():
    """On a CPU the job runs seeds one after another (``one_seed_at_a_time``): the final carry is the one the
    vmapped batch reaches, and every (generation, seed) row of the metrics is logged once, in the batch's order."""
    import envs
    from isl_jax import job

    env = envs.make("point")
    rcfg = rollout.RolloutConfig(episode_length=60, exit_check=10, noise="none", normalize_obs=True, common_keys=True)
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=1, max_env_steps=1_500, retest=True)
    trainer = train.make_trainer(env, cfg, rcfg, generations_per_chunk=4)
    runs = {}
    for sequential in (True, False):
        carry = trainer.init(train.seed_keys(3, 3))
        chunk, _ = job.compile_chunk(trainer, carry, sequential)
        rows = []
        carry, why = train.fit(chunk, carry, cfg, lambda c, m, s, rows=rows: rows.extend(outputs.metric_rows(m, 0.0)))
        runs[sequential] = (carry, rows, why)
    (a, rows_a, why), (b, rows_b, _) = runs[True], runs[False]
    assert why == "budget"
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_allclose(np.asarray(x, float), np.asarray(y, float), rtol=1e-5, atol=1e-6)
    key = lambda r: (r["seed"], r["generation"])  # noqa: E731
    assert sorted(map(key, rows_a)) == sorted(map(key, rows_b)) and len(set(map(key, rows_a))) == len(rows_a)
    assert [key(r) for r in rows_a] == [key(r) for r in rows_b]  # a chunk of every running seed per call
    # Two seeds at a time, each on a thread of its own: the same numbers, bit for bit.
    carry = trainer.init(train.seed_keys(3, 3))
    one = jax.tree.map(lambda x: x[:1], carry)
    chunk = train.one_seed_at_a_time(jax.jit(trainer.chunk).lower(one).compile(), cfg, workers=2)
    c, why = train.fit(chunk, carry, cfg)
    assert why == "budget"
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(c), strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
