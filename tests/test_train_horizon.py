"""``--train-horizon H``: training and test episodes end after H steps, every reported evaluation
runs whole episodes."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import test_shaping as shaping

import isl_jax as isl
from isl_jax import rollout, run, train

ENV, RCFG = shaping.ENV, shaping.RCFG.replace(normalize_obs=True)


def _small(n=6, seed=0):
    # Small weights: the agents stay in the square for the whole 100 steps.
    return 0.3 * jax.random.normal(jax.random.key(seed), (n, rollout.policy_for(ENV, RCFG).dim))


def test_an_episode_cut_at_the_horizon_is_the_episode_of_that_length():
    theta, key = jnp.concatenate([_small(), shaping._population(4)]), jax.random.key(2)
    cut = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(train_horizon=30, reward_shift=0.25)))(key, theta)
    short = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(episode_length=30, reward_shift=0.25)))(key, theta)
    for a, b in zip(jax.tree.leaves(cut), jax.tree.leaves(short), strict=True):
        np.testing.assert_array_equal(a, b)
    assert int(cut[1].max()) == 30
    # A horizon of 0 or of the episode limit is no horizon.
    whole = jax.jit(rollout.fitness_fn(ENV, RCFG))(key, theta)
    for horizon in (0, 100):
        out = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(train_horizon=horizon)))(key, theta)
        for a, b in zip(jax.tree.leaves(out), jax.tree.leaves(whole), strict=True):
            np.testing.assert_array_equal(a, b)
    assert int(whole[1].max()) == 100


def test_training_counts_the_cut_episodes_and_the_final_evaluation_runs_whole_ones():
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=2, max_env_steps=2_000, init_scale=0.3)
    trainer = train.make_trainer(ENV, cfg, RCFG.replace(train_horizon=20), generations_per_chunk=3)
    carry, metrics = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(0, 2)))
    per_generation = np.diff(np.asarray(metrics["env_steps"]), axis=0, prepend=0)
    assert per_generation.max() <= (4 + 2 * 2) * 20  # population, test and re-test episodes, 20 steps at most
    assert np.all(np.asarray(carry.isl.env_steps.to_float()) == per_generation.sum(axis=0))
    returns, steps, _ = jax.jit(trainer.final_evaluation, static_argnums=2)(carry, train.eval_keys(0, 2), 4)
    assert int(np.max(steps)) == 100  # whole episodes of the task's limit
    stats = jax.tree.map(lambda x: x[:, 0], carry.isl.archive.context)
    expect = train.evaluate_policies(ENV, RCFG, carry.isl.archive.theta[:, 0], train.eval_keys(0, 2), 4, stats)[0]
    np.testing.assert_array_equal(returns, expect)


BASE = [*shaping.BASE, "--train-horizon", "40", "--policy", "init_scale=0.3"]


def test_a_run_with_a_horizon_reports_whole_episodes_and_resumes_bit_for_bit(tmp_path, capsys):
    a, b = shaping._straight_and_resumed(capsys, tmp_path, *BASE)
    assert shaping._rows(a) == shaping._rows(b)
    saved = json.loads((a / "config.json").read_text())["settings"]
    assert saved["train_horizon"] == 40 and saved["episode_length"] == 100
    final = json.loads((a / "summary.json").read_text())["final_eval"]
    assert final["length"]["mean"] > 40  # the evaluation is not cut
    # The same run without the horizon trains otherwise.
    plain = [x for x in BASE if x not in ("--train-horizon", "40")]
    shaping._cli(capsys, *plain, "--out", str(tmp_path / "c"))
    (c,) = (tmp_path / "c").iterdir()
    assert shaping._rows(c) != shaping._rows(a)


def test_a_horizon_longer_than_the_episode_or_negative_is_a_one_line_error(capsys):
    for value in ("101", "-1"):
        capsys.readouterr()
        assert run.main(["--env", "point", "--train-horizon", value]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "train_horizon" in err[0]
