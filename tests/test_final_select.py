"""``--final-select N``: at the budget's end every archived agent plays N episodes with the task's own
reward and the best mean is returned; those steps come out of the budget, and a resume neither repeats
nor loses the selection."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import test_shaping as shaping

import envs
import isl_jax as isl
from isl_jax import rollout, train
from isl_jax.settings import Settings

ENV = envs.make("point")
RCFG = rollout.RolloutConfig(episode_length=40, noise="none", param="fan_in", output_gain=0.1,
                             reward_shift=0.5, normalize_obs=True)


def test_the_selection_returns_the_entry_with_the_best_mean_true_return_and_counts_its_steps():
    cfg = isl.ISLConfig(pop_size=4, split=(2, 1, 1), test_episodes=1, max_env_steps=400, archive_size=4)
    trainer = train.make_trainer(ENV, cfg, RCFG, generations_per_chunk=2)
    carry = trainer.init(train.seed_keys(0, 2))
    # Entries of very different quality (large random weights leave the square at different times),
    # scored in the reverse of their true order, and an empty last entry.
    dim = carry.isl.archive.theta.shape[-1]
    thetas = 3.0 * jax.random.normal(jax.random.key(5), (2, 4, dim))
    archive = carry.isl.archive.replace(theta=thetas, test_fitness=jnp.array([[3.0, 2.0, 1.0, -jnp.inf]] * 2))
    carry = carry.replace(isl=carry.isl.replace(archive=archive))
    keys = train.select_keys(0, 2)
    out, means, steps = jax.jit(trainer.select_final, static_argnums=2)(carry, keys, 3)

    true_cfg = rollout.true_reward(RCFG)
    for s in range(2):
        want, want_steps = [], 0
        for j in range(3):
            stats = jax.tree.map(lambda x, s=s, j=j: x[s, j], archive.context)
            r, n = rollout.evaluate(keys[s], jnp.broadcast_to(thetas[s, j], (3, dim)), ENV, true_cfg,
                                    obs_stats=stats)[:2]
            want.append(float(np.mean(r)))
            want_steps += int(np.sum(n))
        np.testing.assert_allclose(np.asarray(means[s, :3]), want, rtol=1e-6)
        order = np.argsort(-np.asarray(want), kind="stable")
        assert len(set(np.round(want, 4))) == 3  # distinct means: the order below is a real one
        np.testing.assert_array_equal(out.isl.archive.theta[s, :3], thetas[s, order])
        np.testing.assert_allclose(out.isl.archive.test_fitness[s, :3], np.asarray(want)[order], rtol=1e-6)
        assert out.isl.archive.test_fitness[s, 3] == -np.inf  # the empty entry stays last
        np.testing.assert_array_equal(out.isl.archive.theta[s, 3], thetas[s, 3])
        assert int(steps[s]) >= want_steps  # the empty entry's episodes ran too
        assert int(np.asarray(out.isl.env_steps)[s]) == int(np.asarray(carry.isl.env_steps)[s]) + int(steps[s])
    # Its keys are neither training's nor the final evaluation's.
    data = lambda k: np.asarray(jax.random.key_data(k))  # noqa: E731
    for other in (train.eval_keys(0, 2), train.seed_keys(0, 2)):
        assert not np.any(np.all(data(keys)[:, None] == data(other)[None], axis=-1))


def test_the_selection_is_kept_out_of_the_training_budget():
    s = Settings(env="point", max_steps=10_000, episode_length=50, archive_size=5, final_select=4)
    assert s.final_select_steps() == 5 * 4 * 50
    cfg = s.isl_config()
    assert cfg.training_steps == 10_000 - 1_000 and cfg.max_env_steps == 10_000  # the schedules' budget stays
    assert Settings(env="point", max_steps=10_000, episode_length=50).isl_config().training_steps == 10_000


# test_shaping.py's shaped run with a selection of 3 episodes per entry (5 entries x 3 x 100 steps).
BUDGET, RESERVE = 12_000, 1_500
BASE = [*shaping.BASE, "--final-select", "3"]


def test_a_run_with_a_final_selection_returns_its_pick_and_resumes_bit_for_bit(tmp_path, capsys):
    out = shaping._cli(capsys, *BASE, "--out", str(tmp_path / "a"))
    (a,) = (tmp_path / "a").iterdir()
    summary = json.loads((a / "summary.json").read_text())
    sel = summary["final_select"]
    assert "final selection: archive entries" in out and sel["episodes"] == 3
    assert "final selection's best mean (3 episodes)" in out.strip().splitlines()[-1]
    means = np.asarray(sel["means"])
    assert means.shape == (2, 5)
    # The returned policy is the entry with the best selection mean; its score is that mean, true reward.
    np.testing.assert_array_equal(sel["picked"], np.argmax(means, axis=1))
    np.testing.assert_allclose(summary["best_test_return"], means.max(axis=1), rtol=1e-6)
    assert "final selection" in summary["best_test_return_note"]
    # Training stopped at its first generation past the budget less the selection's reserve (a run
    # without a selection stops at its first past the budget): the whole overshoots no more than that.
    saved = json.loads((a / "config.json").read_text())
    length = saved["settings"]["episode_length"]
    assert RESERVE == 5 * 3 * length and saved["isl_config"]["train_env_steps"] == BUDGET - RESERVE
    assert saved["isl_config"]["max_env_steps"] == BUDGET
    generation = (6 + 2 * 2) * length
    for spent, sel_steps in zip(summary["env_steps"], sel["steps"], strict=True):
        assert BUDGET - RESERVE <= spent - sel_steps < BUDGET - RESERVE + generation
        assert spent < BUDGET + generation
    assert sum(sel["steps"]) > 0
    # Up to there, training is that of the same run without a selection (the schedules read the whole budget).
    shaping._cli(capsys, *shaping.BASE, "--out", str(tmp_path / "plain"))
    (plain,) = (tmp_path / "plain").iterdir()
    rows, plain_rows = shaping._rows(a), shaping._rows(plain)
    assert len(rows) < len(plain_rows)
    for seed in (0, 1):  # seed by seed (on a CPU the seeds run one after another)
        mine, theirs = ([r for r in rs if r["seed"] == seed] for rs in (rows, plain_rows))
        assert mine and len(mine) < len(theirs) and mine == theirs[:len(mine)]

    # Cut before the end, resumed: the same run, the same selection.
    shaping._cli(capsys, *BASE, "--time-limit", "1e-6", "--out", str(tmp_path / "b"))
    (b,) = (tmp_path / "b").iterdir()
    assert "final_select" not in json.loads((b / "summary.json").read_text())
    shaping._cli(capsys, "--resume", str(b), "--time-limit", "100")
    sb = json.loads((b / "summary.json").read_text())
    assert {**sb["final_select"], "seconds": 0} == {**sel, "seconds": 0}
    assert sb["final_eval"] == {**summary["final_eval"], "seconds": sb["final_eval"]["seconds"]}
    assert sb["env_steps"] == summary["env_steps"]
    # A finished run resumed selects nothing again: its steps and its pick stay.
    again = shaping._cli(capsys, "--resume", str(a))
    sa = json.loads((a / "summary.json").read_text())
    assert "final selection:" not in again and sa["env_steps"] == summary["env_steps"]
    assert {**sa["final_select"], "seconds": 0} == {**sel, "seconds": 0}
