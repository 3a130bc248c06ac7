"""``--clock N,M``: the policy observes sin and cos of each period's phase beside the task's state."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import test_shaping as shaping
from jax.flatten_util import ravel_pytree

import envs
from isl_jax import rollout, run
from isl_jax.settings import Settings, SettingsError


def test_the_clock_joins_each_periods_phase_to_the_unchanged_observation():
    plain, clocked = envs.make("point"), envs.make("point", clock=(4, 10))
    assert envs.observation_size(clocked) == clocked.observation_size == envs.observation_size(plain) + 4
    a, b = plain.reset(jax.random.key(3)), clocked.reset(jax.random.key(3))
    action = jnp.full((plain.action_size,), 0.3)
    for t in range(12):
        phase = 2 * np.pi * t / np.array([4.0, 10.0])
        np.testing.assert_allclose(b.obs, np.concatenate([a.obs, np.sin(phase), np.cos(phase)]), atol=1e-5)
        assert float(b.reward) == float(a.reward) and float(b.done) == float(a.done)  # the task is the same
        a, b = plain.step(a, action), clocked.step(b, action)


def test_a_clocked_policy_with_zero_clock_weights_is_the_plain_policy_on_the_plain_task():
    cfg = shaping.RCFG.replace(param="plain", hidden=())  # a linear policy whose theta are its weights
    plain_env, env = shaping.ENV, envs.make("point", clock=(8,))
    plain, clocked = rollout.policy_for(plain_env, cfg), rollout.policy_for(env, cfg)
    assert clocked.dim == plain.dim + 2 * env.action_size  # two more inputs per action
    theta = 0.5 * jax.random.normal(jax.random.key(0), (4, plain.dim))
    params = jax.vmap(plain.params)(theta)["params"]["mean"]
    kernel = jnp.concatenate([params["kernel"], jnp.zeros((4, 2, env.action_size))], axis=1)
    same = jax.vmap(lambda k, b: ravel_pytree({"params": {"mean": {"bias": b, "kernel": k}}})[0])(
        kernel, params["bias"])
    key = jax.random.key(1)
    a = jax.jit(lambda t: rollout.evaluate(key, t, plain_env, cfg))(theta)
    b = jax.jit(lambda t: rollout.evaluate(key, t, env, cfg))(same)
    np.testing.assert_allclose(b[0], a[0], rtol=1e-5)
    np.testing.assert_array_equal(b[1], a[1])
    # Weights on the clock change the episodes.
    c = jax.jit(lambda t: rollout.evaluate(key, t, env, cfg))(same.at[:, -4:].add(1.0))
    assert not np.allclose(c[0], a[0])


def test_clock_settings_parse_reach_the_env_and_refuse_bad_periods():
    assert Settings.from_dict({"env": "point", "clock": "10,20"}).clock == (10, 20)
    assert Settings.from_dict({"env": "point", "clock": "none"}).clock == ()
    assert Settings(env="point").clock == ()  # off unless asked for, in both presets
    assert Settings(env="point", preset="paper").clock == ()
    env = Settings.from_dict({"env": "point", "clock": [6]}).make_env()
    assert envs.observation_size(env) == envs.observation_size(envs.make("point")) + 2
    # A run folder from before the option ran without a clock.
    assert Settings.from_run({"env": "point"}).clock == ()
    for bad in ("1", "0", "-3", "x", "2.5"):
        with pytest.raises(SettingsError):
            Settings.from_dict({"env": "point", "clock": bad})
    with pytest.raises(SettingsError):
        Settings(env="point", clock=(20, 1))


def test_the_cli_trains_with_a_clock_saves_it_and_resumes_bit_for_bit(tmp_path, capsys):
    args = [*shaping.BASE, "--policy", "clock=10"]
    a, b = shaping._straight_and_resumed(capsys, tmp_path, *args)
    assert shaping._rows(a) == shaping._rows(b)
    assert json.loads((a / "config.json").read_text())["settings"]["clock"] == [10]
    shaping._cli(capsys, *shaping.BASE, "--out", str(tmp_path / "c"))
    (c,) = (tmp_path / "c").iterdir()
    assert shaping._rows(c) != shaping._rows(a)  # the clock's inputs change what the agents do
    # --eval replays the policy on the clocked task it was trained on (the final evaluation's keys).
    shaping._cli(capsys, "--eval", str(a))
    final = json.loads((a / "summary.json").read_text())["final_eval"]
    replay = json.loads((a / "eval.json").read_text())
    assert np.mean(replay["returns"]) == pytest.approx(final["per_seed_mean"][replay["seed_index"]], abs=1e-3)


def test_a_bad_clock_period_is_a_one_line_error(capsys):
    for value in ("1", "ten"):
        capsys.readouterr()
        assert run.main(["--env", "point", "--policy", f"clock={value}"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "clock" in err[0], err
