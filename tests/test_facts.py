"""A task's facts (``envs.facts``) and the rules of the ``recipe`` preset that read them."""


import jax.numpy as jnp
import pytest

import envs
from envs import facts
from envs.point import Point
from isl_jax.presets import PRESETS, RECIPE_HORIZON
from isl_jax.settings import FIELDS, Settings, SettingsError
from tests.conftest import make_env


class _Drifting(Point):
    """``point`` pushed off its square at zero action: it leaves it (and its episode ends) after ~25 steps."""

    def step(self, state, action):
        state = state.replace(info={**state.info, "vel": state.info["vel"] + 0.5})
        return super().step(state, action)


def test_stands_measures_whether_zero_action_lasts_the_episode():
    assert facts.measure(Point(), 100) == facts.Facts(0.0, True)
    steps = facts.zero_action_steps(_Drifting(), 100)
    assert bool(jnp.all((steps > 5) & (steps < 100))), steps
    assert facts.measure(_Drifting(), 100) == facts.Facts(0.0, False)


@pytest.mark.parametrize("name", ["hopper", "walker2d", "ant", "halfcheetah", "humanoid", "swimmer", "reacher"])
def test_known_alive_bonuses_are_what_the_tasks_declare(name):
    assert facts.alive_bonus(make_env(name)) == facts.KNOWN[name].alive_bonus


def test_hopper_falls_at_zero_action():
    """KNOWN's "hopper stands: false", measured (hopper falls after 127-203 steps of its 1000 at zero action)."""
    steps = facts.zero_action_steps(make_env("hopper"), 300, episodes=2)
    assert bool(jnp.all(steps < 300)), steps


def test_unknown_task_is_measured(monkeypatch):
    monkeypatch.delitem(facts.KNOWN, "point")
    facts.facts.cache_clear()
    try:
        assert facts.facts("point") == facts.Facts(0.0, True)
    finally:
        facts.facts.cache_clear()


@pytest.mark.parametrize("name, shift, horizon", [("hopper", 1.0, 0), ("walker2d", 1.0, 0), ("humanoid", 5.0, 0),
                                                  ("ant", 1.0, RECIPE_HORIZON), ("halfcheetah", 0.0, RECIPE_HORIZON),
                                                  ("reacher", 0.0, 0)])
def test_recipe_shift_is_the_alive_bonus_and_horizon_short_where_the_body_stands(name, shift, horizon):
    s = Settings(env=name, preset="recipe")
    assert (s.reward_shift, s.train_horizon) == (shift, horizon)  # reacher's 50-step episodes stay whole


def test_recipe_is_one_configuration_for_every_task():
    """Every task gets the same search; only the rules' two settings and ant's body (clock, glide) differ."""
    rules = {"reward_shift", "train_horizon", "clock", "symmetry", "env", "max_steps", "episode_length"}
    shared = [f.name for f in FIELDS.values() if f.name not in rules]
    tasks = ["hopper", "walker2d", "ant", "halfcheetah", "swimmer", "humanoid", "point"]
    resolved = [Settings(env=name, preset="recipe") for name in tasks]
    for s in resolved[1:]:
        assert [getattr(s, k) for k in shared] == [getattr(resolved[0], k) for k in shared], s.env
    ant = resolved[tasks.index("ant")]
    assert (ant.clock, ant.symmetry) == ((10,), "glide")
    assert (resolved[0].split, resolved[0].centre_step, resolved[0].hidden) == ((1, 80, 1), 1.0, ())
    assert "reward_shift" not in PRESETS["recipe"] and "train_horizon" not in PRESETS["recipe"]


def test_recipe_rules_fill_only_what_is_unset():
    s = Settings(env="ant", preset="recipe", reward_shift=0.5, train_horizon=100, split=(5, 76, 1))
    assert (s.reward_shift, s.train_horizon, s.split) == (0.5, 100, (5, 76, 1))
    assert Settings(env="ant", preset="recipe", episode_length=200).train_horizon == 0
    with pytest.raises(SettingsError, match="train_horizon 300 is longer"):
        Settings(env="ant", preset="recipe", episode_length=200, train_horizon=300)


def test_recipe_runs_with_its_isl_config():
    cfg = Settings(env="hopper", preset="recipe").isl_config()
    assert (cfg.pop_size, cfg.split, cfg.centre_step, cfg.pair_top) == (82, (1, 80, 1), 1.0, 0)
    assert envs.spec("hopper").max_env_steps - cfg.train_env_steps == 10 * 20 * 1000  # the final selection's


def test_the_presets_and_entries_are_data_files_whose_values_the_settings_take(tmp_path):
    """``isl_jax/configs/<preset>.yaml`` and ``<preset>/<task>.yaml``: every key a setting, every value of its
    field's type (lists read as tuples), and a run resolves to the entry's value over the preset's."""

    from isl_jax import presets
    from isl_jax.settings import Settings
    from isl_jax.values import coerce

    fields = {f.name: f for f in FIELDS.values()}
    path = tmp_path / "entry.yaml"
    path.write_text("# a comment\nsplit: [5, 76, 1]\nhidden: []\nclip: 100.0  # beside a value\n")
    assert presets._read(path) == {"split": (5, 76, 1), "hidden": (), "clip": 100.0}
    files = sorted(presets.CONFIGS.glob("*.yaml")) + sorted(presets.CONFIGS.glob("*/*.yaml"))
    assert {p.stem for p in files} >= {"default", "paper", "recipe", "hopper", "ant"}
    for p in files:
        for k, v in presets._read(p).items():
            assert k in fields, (p, k)
            assert coerce(fields[k], v) == v and type(coerce(fields[k], v)) is type(v), (p, k, v)
    hopper = presets._read(presets.CONFIGS / "default" / "hopper.yaml")
    s = Settings(env="hopper")
    assert all(getattr(s, k) == v for k, v in hopper.items())
    assert s.pop == presets._read(presets.CONFIGS / "default.yaml")["pop"]  # hopper's entry leaves pop to the preset
