"""``--train-horizon H``: training and test episodes end after H steps, every reported evaluation
runs whole episodes."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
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


BASE = [*shaping.BASE, "--train-horizon", "40", "--init-scale", "0.3"]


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


@pytest.mark.parametrize("name", ["train_horizon", "train_horizon_end"])
def test_a_horizon_longer_than_the_episode_or_negative_is_a_one_line_error(capsys, name):
    for value in ("101", "-1"):
        capsys.readouterr()
        assert run.main(["--env", "point", "--" + name.replace("_", "-"), value]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0]


def test_a_limit_ends_each_episode_where_that_horizon_would():
    theta, key = jnp.concatenate([_small(), shaping._population(4)]), jax.random.key(5)
    for exit_check in (None, 50, 7):  # one scan; blocks past the limit; a limit inside a block
        cfg = RCFG.replace(exit_check=exit_check, reward_shift=0.25, fall_penalty=2.0)
        moving = jax.jit(rollout.fitness_fn(ENV, cfg.replace(train_horizon_end=100)))
        for horizon in (30, 64):
            cut = jax.jit(rollout.fitness_fn(ENV, cfg.replace(train_horizon=horizon)))(key, theta)
            got = moving(key, theta, limit=jnp.int32(horizon))
            for a, b in zip(jax.tree.leaves(got), jax.tree.leaves(cut), strict=True):
                np.testing.assert_array_equal(a, b)
            assert int(got[1].max()) == horizon


def test_a_moving_horizon_goes_from_the_start_to_the_end_with_the_budget():
    cfg = RCFG.replace(train_horizon=20, train_horizon_end=100)
    assert cfg.horizon == 100  # the compiled loop's length: the longer end
    assert [int(rollout.horizon_at(cfg, p)) for p in (0.0, 0.5, 0.26, 2.0)] == [20, 60, 41, 100]
    shrinking = RCFG.replace(train_horizon_end=40)  # from the episode limit down
    assert shrinking.horizon == 100 and int(rollout.horizon_at(shrinking, 0.25)) == 85
    assert rollout.true_reward(cfg).train_horizon_end == 0 and rollout.true_reward(cfg).horizon == 100
    for bad in (-1, 101, 2.5, True):
        with pytest.raises(ValueError, match="train_horizon_end"):
            RCFG.replace(train_horizon_end=bad)


MOVING = [*shaping.BASE, "--train-horizon", "20", "--train-horizon-end", "60", "--init-scale", "0.3"]


def test_a_run_with_a_moving_horizon_cuts_each_generation_at_its_progress_and_resumes_bit_for_bit(tmp_path, capsys):
    a, b = shaping._straight_and_resumed(capsys, tmp_path, *MOVING)
    rows = shaping._rows(a)
    assert rows == shaping._rows(b)
    assert json.loads((a / "config.json").read_text())["settings"]["train_horizon_end"] == 60
    by_seed = {}
    for r in rows:
        by_seed.setdefault(r["seed"], []).append(r)
    for seq in by_seed.values():
        assert seq[0]["train_horizon"] == 20 and seq[-1]["train_horizon"] > 50
        for before, r in zip(seq, seq[1:], strict=False):
            assert r["train_horizon"] == round(20 + 40 * min(before["env_steps"] / 12000, 1.0))
            # population, tests and re-tests (2 each), no episode past this generation's horizon
            assert r["env_steps"] - before["env_steps"] <= (6 + 2 * 2) * r["train_horizon"]
    summary = json.loads((a / "summary.json").read_text())
    assert "moving to 60" in summary["best_test_return_note"] and summary["final_eval"]["length"]["mean"] > 60
    # A horizon that does not move is the constant one: the same run, generation for generation.
    runs = {}
    for name, extra in (("fixed", ["--train-horizon-end", "40"]), ("constant", [])):
        shaping._cli(capsys, *BASE, *extra, "--out", str(tmp_path / name))
        (runs[name],) = (tmp_path / name).iterdir()
    fixed = shaping._rows(runs["fixed"])
    assert {r["train_horizon"] for r in fixed} == {40}
    assert [{k: v for k, v in r.items() if k != "train_horizon"} for r in fixed] == shaping._rows(runs["constant"])


def test_a_horizon_moving_from_a_share_of_the_budget_stays_until_then():
    cfg = RCFG.replace(train_horizon=20, train_horizon_end=100, train_horizon_from=0.5)
    assert [int(rollout.horizon_at(cfg, p)) for p in (0.0, 0.3, 0.5, 0.75, 1.0, 2.0)] == [20, 20, 20, 60, 100, 100]
    assert rollout.true_reward(cfg).train_horizon_from == 0.0
    for bad in (-0.1, 1.0, 2, True, "0.5"):
        with pytest.raises(ValueError, match="train_horizon_from"):
            RCFG.replace(train_horizon_from=bad)


def test_a_run_with_a_late_moving_horizon_keeps_the_start_until_its_share(tmp_path, capsys):
    shaping._cli(capsys, *MOVING, "--train-horizon-from", "0.5", "--out", str(tmp_path / "late"))
    (late,) = (tmp_path / "late").iterdir()
    assert json.loads((late / "config.json").read_text())["settings"]["train_horizon_from"] == 0.5
    by_seed = {}
    for r in shaping._rows(late):
        by_seed.setdefault(r["seed"], []).append(r)
    for seq in by_seed.values():
        for before, r in zip(seq, seq[1:], strict=False):
            p = min(max((before["env_steps"] / 12000 - 0.5) / 0.5, 0.0), 1.0)
            assert r["train_horizon"] == round(20 + 40 * p)
        assert {r["train_horizon"] for r in seq[: len(seq) // 3]} == {20} and seq[-1]["train_horizon"] > 40
    assert "from 50% of the budget" in json.loads((late / "summary.json").read_text())["best_test_return_note"]
    for value in ("1", "-0.5"):
        capsys.readouterr()
        assert run.main(["--env", "point", "--train-horizon-from", value]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "train_horizon_from" in err[0]
