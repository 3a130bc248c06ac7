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


def test_the_trainer_selects_on_the_shaped_fitness():
    """Training sees the shift: the same seeds with and without it play the same first generation, and each
    agent's recorded training fitness is lower by the shift times its own steps (which sum to the population's
    train steps)."""
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=2, max_env_steps=600)
    carries = {}
    for shift in (0.0, 0.5):
        trainer = train.make_trainer(ENV, cfg, RCFG.replace(reward_shift=shift, episode_length=30),
                                     generations_per_chunk=1)
        carries[shift], _ = jax.jit(trainer.chunk)(trainer.init(train.seed_keys(0, 2)))
    np.testing.assert_array_equal(carries[0.0].isl.theta, carries[0.5].isl.theta)
    steps = (np.asarray(carries[0.0].isl.fitness) - np.asarray(carries[0.5].isl.fitness)) / 0.5
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-2)
    assert np.round(steps).min() >= 1 and np.round(steps).max() <= 30
    np.testing.assert_allclose(steps.sum(axis=1), np.asarray(carries[0.5].isl.train_steps.to_float()), atol=0.1)


def test_a_shift_must_be_a_finite_number():
    for bad in (float("nan"), float("inf"), True, "1"):
        with pytest.raises(ValueError, match="reward_shift"):
            rollout.RolloutConfig(reward_shift=bad)


BASE = ["--env", "point", "--pop", "6", "--split", "3,2,1", "--rollout", "chunk=1", "--quiet", "--seeds", "2",
        "--seed", "1", "--max-steps", "12000", "--reward-shift", "0.5", "--hidden", "linear", "--test-episodes", "2"]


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
    _cli(capsys, "--resume", str(b))  # a bare resume: the cut call's time limit was that call's, not the run's
    assert json.loads((b / "summary.json").read_text())["stopped"] == "budget"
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


def test_a_centre_run_resumes_bit_for_bit(tmp_path, capsys):
    """A run whose styles follow a centre (its pairs' start states, its tested centre, its step sized by its
    learners) resumes from its checkpoint to the bit, and reports the true reward."""
    args = [*BASE, "--search", "centre_step=0.5;pair_top=1;test_centre=true;pair_starts=true;step_tests=3",
            "--search", "pair_std=pairs"]
    a, b = _straight_and_resumed(capsys, tmp_path, *args)
    rows = _rows(a)
    assert rows == _rows(b) and len({r["step_multiplier"] for r in rows}) > 1  # the step sized by its learners
    settings = json.loads((a / "config.json").read_text())["settings"]
    assert (settings["centre_step"], settings["pair_top"], settings["step_tests"]) == (0.5, 1, 3)
    assert settings["test_centre"] is True and (settings["pair_starts"], settings["pair_std"]) == (True, "pairs")
    # The reported return is the true one: the terms sum to it.
    fa = json.loads((a / "summary.json").read_text())["final_eval"]
    terms = fa["terms"]
    np.testing.assert_allclose(terms["reward_distance"]["mean"] + terms["reward_ctrl"]["mean"], fa["mean"], atol=1e-3)
