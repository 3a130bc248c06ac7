"""Training-fitness shaping (the reward shift) and the reward terms of every reported evaluation.

The shift changes what selection sees, never what is reported: the final evaluation scores the
returned policy with the task's own reward and splits that return into the task's reward terms."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs
import isl_jax as isl
from isl_jax import rollout, train

ENV = envs.make("point")
RCFG = rollout.RolloutConfig(episode_length=100, noise="none", param="fan_in", output_gain=0.1)


def _population(n=8, seed=0):
    policy = rollout.policy_for(ENV, RCFG)
    # Large weights: agents leave the square at different times, so episode lengths differ.
    return 3.0 * jax.random.normal(jax.random.key(seed), (n, policy.dim))


def test_the_shaped_fitness_is_the_return_less_the_shift_times_the_steps():
    theta, key = _population(), jax.random.key(1)
    true, steps = jax.jit(rollout.fitness_fn(ENV, RCFG))(key, theta)
    shaped, shaped_steps = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(reward_shift=0.75)))(key, theta)
    steps = np.asarray(steps)
    assert len(set(steps.tolist())) > 1 and steps.min() < 100  # some agents end early
    np.testing.assert_array_equal(shaped_steps, steps)
    np.testing.assert_allclose(np.asarray(shaped), np.asarray(true) - 0.75 * steps, rtol=0, atol=2e-4)


def test_reward_terms_sum_to_the_return():
    theta = _population()
    returns, steps, terms = jax.jit(lambda k, t: rollout.evaluate_terms(k, t, ENV, RCFG))(jax.random.key(2), theta)
    assert set(terms) == {"reward_ctrl", "reward_distance"}
    np.testing.assert_allclose(terms["reward_ctrl"] + terms["reward_distance"], returns, rtol=1e-5, atol=1e-4)
    assert np.all(np.asarray(terms["reward_distance"]) < 0) and np.all(np.asarray(terms["reward_ctrl"]) <= 0)
    # The same episodes as the evaluator training uses, and the same return.
    same, same_steps = jax.jit(rollout.fitness_fn(ENV, RCFG))(jax.random.key(2), theta)
    np.testing.assert_array_equal(returns, same)
    np.testing.assert_array_equal(steps, same_steps)


def test_the_final_evaluation_uses_the_true_reward():
    shaped = RCFG.replace(reward_shift=1.0, episode_length=30)
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=2, max_env_steps=600)
    trainer = train.make_trainer(ENV, cfg, shaped, generations_per_chunk=2)
    carry, _ = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(0, 2)))
    keys = train.eval_keys(0, 2)
    returns, steps, terms = jax.jit(trainer.final_evaluation, static_argnums=2)(carry, keys, 6)
    thetas = carry.isl.archive.theta[:, 0]
    true_cfg = rollout.test_cfg(shaped).replace(reward_shift=0.0)
    for i in range(2):
        batch = jnp.broadcast_to(thetas[i], (6, thetas.shape[-1]))
        expect, _ = rollout.evaluate(keys[i], batch, ENV, true_cfg)
        np.testing.assert_array_equal(returns[i], expect)
        scored, _ = rollout.evaluate(keys[i], batch, ENV, rollout.test_cfg(shaped))
        np.testing.assert_allclose(scored, np.asarray(expect) - np.asarray(steps[i]), atol=2e-4)
    np.testing.assert_allclose(terms["reward_distance"] + terms["reward_ctrl"], returns, rtol=1e-5, atol=1e-4)
    final = train.summarize_final(returns, steps, terms)
    assert set(final["terms"]) == {"reward_ctrl", "reward_distance"} and final["length"]["mean"] > 0


def test_a_fixed_action_noise_perturbs_training_episodes_only_and_every_agent_alike():
    theta, key = _population(), jax.random.key(3)
    noisy = RCFG.replace(action_std=0.3, common_keys=True)
    plain, _ = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(common_keys=True)))(key, theta)
    shaken, _ = jax.jit(rollout.fitness_fn(ENV, noisy))(key, theta)
    assert np.all(np.asarray(shaken) != np.asarray(plain))
    # Every agent meets the same noise: two copies of one agent score alike.
    twins, _ = jax.jit(rollout.fitness_fn(ENV, noisy))(key, theta.at[1].set(theta[0]))
    assert twins[0] == twins[1] == shaken[0]
    # Test episodes act with the mean: the noise changes nothing there.
    for cfg in (rollout.test_cfg(noisy), rollout.true_reward(noisy)):
        test, _ = jax.jit(rollout.fitness_fn(ENV, cfg))(key, theta)
        np.testing.assert_array_equal(test, jax.jit(rollout.fitness_fn(ENV, rollout.test_cfg(RCFG)))(key, theta)[0])
    with pytest.raises(ValueError, match="noise 'none'"):
        rollout.policy_for(ENV, RCFG.replace(noise="state", action_std=0.3))


def test_a_fall_penalty_takes_its_size_off_each_episode_that_ended_early_and_nothing_off_a_report():
    theta, key = _population(), jax.random.key(4)
    true, steps = jax.jit(rollout.fitness_fn(ENV, RCFG))(key, theta)
    shaped, shaped_steps = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(fall_penalty=7.0)))(key, theta)
    fell = np.asarray(steps) < RCFG.episode_length
    assert fell.any() and not fell.all()  # some agents leave the square, some stay
    np.testing.assert_array_equal(shaped_steps, steps)
    np.testing.assert_array_equal(np.asarray(shaped), np.where(fell, np.asarray(true) - 7.0, np.asarray(true)))
    # With the shift too, and several episodes a row (the mean of each episode's shaped score).
    both = RCFG.replace(fall_penalty=7.0, reward_shift=0.5, episodes=3)
    plain3 = RCFG.replace(episodes=3)
    per_episode = jax.vmap(lambda k: jax.vmap(lambda t: rollout.episode(k, t, ENV, rollout.policy_for(ENV, plain3),
                                                                        plain3))(theta))
    rets, lens = per_episode(jax.random.split(rollout.agent_keys(key, 8, both)[0], 3))  # common keys off: row 0's
    got, _ = jax.jit(rollout.fitness_fn(ENV, both))(key, theta)
    want = (np.asarray(rets) - 0.5 * np.asarray(lens) - 7.0 * (np.asarray(lens) < 100))[:, 0].mean()
    assert float(got[0]) == pytest.approx(want, abs=2e-4)
    # Test episodes keep the penalty (they rank the archive); reported evaluations drop it.
    assert rollout.test_cfg(both).fall_penalty == 7.0 and rollout.true_reward(both).fall_penalty == 0.0
    for bad in (-1.0, float("inf"), float("nan"), True, "1"):
        with pytest.raises(ValueError, match="fall_penalty"):
            rollout.RolloutConfig(fall_penalty=bad)


def test_a_shift_must_be_a_finite_number():
    for bad in (float("nan"), float("inf"), True, "1"):
        with pytest.raises(ValueError, match="reward_shift"):
            rollout.RolloutConfig(reward_shift=bad)


BASE = ["--env", "point", "--pop", "6", "--split", "3,2,1", "--chunk", "1", "--quiet", "--seeds", "2", "--seed", "1",
        "--max-steps", "12000", "--reward-shift", "0.5", "--hidden", "linear", "--test-episodes", "2"]


def _cli(capsys, *args) -> str:
    """The CLI in this process (test_cli.py runs it as a program of its own): its stdout."""
    from isl_jax import run

    capsys.readouterr()
    assert run.main(list(args)) == 0, capsys.readouterr().err
    return capsys.readouterr().out


def _straight_and_resumed(capsys, tmp_path, *args):
    """The run of ``args`` straight through (folder a) and cut at its first chunk, then resumed (folder b)."""
    _cli(capsys, *args, "--out", str(tmp_path / "a"))
    (a,) = (tmp_path / "a").iterdir()
    _cli(capsys, *args, "--time-limit", "1e-6", "--out", str(tmp_path / "b"))
    (b,) = (tmp_path / "b").iterdir()
    _cli(capsys, "--resume", str(b), "--time-limit", "100")
    return a, b


def _rows(run):
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def test_a_shaped_linear_run_resumes_bit_for_bit_and_reports_the_true_return(tmp_path, capsys):
    straight = _cli(capsys, *BASE, "--out", str(tmp_path / "a"))
    (a,) = (tmp_path / "a").iterdir()
    _cli(capsys, *BASE, "--time-limit", "1e-6", "--out", str(tmp_path / "b"))
    (b,) = (tmp_path / "b").iterdir()
    assert json.loads((b / "summary.json").read_text())["stopped"] == "time_limit"
    _cli(capsys, "--resume", str(b), "--time-limit", "100")
    assert _rows(a) == _rows(b)
    fa, fb = (json.loads((r / "summary.json").read_text())["final_eval"] for r in (a, b))
    assert fa == {**fb, "seconds": fa["seconds"]}
    settings = json.loads((a / "config.json").read_text())["settings"]
    assert settings["reward_shift"] == 0.5 and settings["hidden"] == []
    # The archive scores the shaped test return; the final evaluation the true one, split into terms.
    summary = json.loads((a / "summary.json").read_text())
    terms = fa["terms"]
    np.testing.assert_allclose(terms["reward_distance"]["mean"] + terms["reward_ctrl"]["mean"], fa["mean"], atol=1e-3)
    assert "shaped" in summary["best_test_return_note"]
    last = straight.strip().splitlines()[-1]
    assert last.startswith(f"done: final evaluation {fa['mean']:.2f} +- {fa['std']:.2f}")
    assert f"reward_distance {terms['reward_distance']['mean']:.2f}" in last
    # --eval replays the best seed's policy (by the archive's score) on that seed's final-evaluation
    # episodes: its return is that seed's final-evaluation mean, true reward, with the same terms.
    best = int(np.argmax(summary["best_test_return"]))
    assert best == 1  # with base seed 1 the second seed's policy is returned: playing the first would show
    assert json.loads((a / "policy.json").read_text())["seed"] == best
    line = _cli(capsys, "--eval", str(a)).strip().splitlines()[-1]
    result = json.loads((a / "eval.json").read_text())
    assert result["seed_index"] == best and line.startswith("point: return ")
    assert np.mean(result["returns"]) == pytest.approx(fa["per_seed_mean"][best], abs=1e-3)
    assert np.mean(result["terms"]["reward_distance"]) == pytest.approx(
        terms["reward_distance"]["per_seed_mean"][best], abs=1e-3)


def test_a_scheduled_shift_is_the_rollout_at_that_shift_and_moves_with_the_budget():
    theta, key = _population(), jax.random.key(3)
    cfg = RCFG.replace(reward_shift=0.2, reward_shift_end=1.0)
    assert float(rollout.shift_at(cfg, 0.0)) == pytest.approx(0.2)
    assert float(rollout.shift_at(cfg, 0.5)) == pytest.approx(0.6)
    assert float(rollout.shift_at(cfg, 2.0)) == pytest.approx(1.0)  # past the budget: the end value
    assert float(rollout.shift_at(RCFG.replace(reward_shift=0.3), 0.7)) == pytest.approx(0.3)  # constant
    # Taking the extra shift off each row's return is rolling out with the larger shift.
    shifted = rollout.reshift(rollout.fitness_fn(ENV, cfg), 0.4, 1)
    got, got_steps = jax.jit(shifted)(key, theta)
    want, want_steps = jax.jit(rollout.fitness_fn(ENV, RCFG.replace(reward_shift=0.6)))(key, theta)
    np.testing.assert_array_equal(got_steps, want_steps)
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0, atol=2e-4)
    # Rows of several episodes: the return is their mean, the steps their sum.
    three = cfg.replace(episodes=3)
    got, _ = jax.jit(rollout.reshift(rollout.fitness_fn(ENV, three), 0.4, 3))(key, theta)
    want, _ = jax.jit(rollout.fitness_fn(ENV, three.replace(reward_shift=0.6)))(key, theta)
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0, atol=2e-4)
    for bad in (float("nan"), True, "1"):
        with pytest.raises(ValueError, match="reward_shift_end"):
            rollout.RolloutConfig(reward_shift_end=bad)
    # The final evaluation's settings drop the schedule with the shift.
    assert rollout.true_reward(cfg).reward_shift_end is None and rollout.true_reward(cfg).reward_shift == 0.0


def test_a_scheduled_run_scores_each_generation_at_its_progress_and_resumes_bit_for_bit(tmp_path, capsys):
    args = [*BASE, "--reward-shift-end", "1.5", "--fall-penalty", "3", "--pair-step", "0.5", "--pair-agents", "2",
            "--pair-momentum", "0.5", "--centre-step", "0.5", "--pair-top", "1", "--test-centre", "true",
            "--pair-starts", "true", "--pair-std", "pairs"]
    a, b = _straight_and_resumed(capsys, tmp_path, *args)
    rows = _rows(a)
    assert rows == _rows(b)
    settings = json.loads((a / "config.json").read_text())["settings"]
    assert (settings["reward_shift_end"], settings["fall_penalty"], settings["pair_step"],
            settings["pair_momentum"], settings["centre_step"], settings["pair_top"]) == (1.5, 3.0, 0.5, 0.5, 0.5, 1)
    assert settings["test_centre"] is True and (settings["pair_starts"], settings["pair_std"]) == (True, "pairs")
    assert "pair_step" in {r["best_style"] for r in rows}
    assert "3 less for an episode that fell" in json.loads((a / "summary.json").read_text())["best_test_return_note"]
    # Each generation's shift: 0.5 moving to 1.5 with the env steps spent before it.
    by_seed = {}
    for r in rows:
        by_seed.setdefault(r["seed"], []).append(r)
    for seq in by_seed.values():
        shifts = [r["reward_shift"] for r in seq]
        assert shifts[0] == pytest.approx(0.5) and shifts == sorted(shifts) and shifts[-1] > 1.0
        for before, r in zip(seq, seq[1:], strict=False):
            assert r["reward_shift"] == pytest.approx(0.5 + min(before["env_steps"] / 12000, 1.0), abs=1e-5)
    # The reported return is the true one: the terms sum to it.
    fa = json.loads((a / "summary.json").read_text())["final_eval"]
    terms = fa["terms"]
    np.testing.assert_allclose(terms["reward_distance"]["mean"] + terms["reward_ctrl"]["mean"], fa["mean"], atol=1e-3)
