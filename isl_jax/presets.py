"""The presets: the values a preset fills for every setting left unset, per task where a task needs other
choices, and the ``recipe`` preset's rules on a task's facts (``envs.facts``).

``default`` holds the per-task entries (their evidence: docs/locomotion.md, docs/ablation.md), ``recipe`` one
configuration for every task (docs/recipe.md), ``paper`` the literal reading of the paper.
"""

from __future__ import annotations

from pathlib import Path

# The presets and their per-task entries are data (isl_jax/configs/): <preset>.yaml fills every setting the preset
# names that a run leaves unset, <preset>/<task>.yaml is that task's entry over it (docs/design.md says why each
# choice; docs/locomotion.md and docs/recipe.md what each entry gave).
CONFIGS = Path(__file__).parent / "configs"


def _read(path: Path) -> dict:
    """A preset or entry file's settings, lists read as the tuples the settings hold."""
    import yaml

    data = yaml.safe_load(path.read_text()) or {}
    return {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}


PRESETS = {name: _read(CONFIGS / f"{name}.yaml") for name in ("default", "paper", "recipe")}
ENV_PRESETS = {name: {p.stem: _read(p) for p in sorted((CONFIGS / name).glob("*.yaml"))} for name in PRESETS}

# The recipe (configs/recipe.yaml): what differs between tasks are facts about the task (``envs.facts``), read by
# rules written once in ``recipe_rules``: the shift is the alive bonus, and training episodes are cut at
# ``RECIPE_HORIZON`` steps where the body stands without control.
RECIPE_HORIZON = 250
RECIPE_RULES = {"reward_shift": "the task's alive bonus",
                "train_horizon": f"{RECIPE_HORIZON} where the body stands at zero action, else 0"}


def recipe_rules(env: str, episode_length: int) -> dict:
    """The recipe's settings that follow from ``env``'s facts: the shift is its alive bonus (what a step pays for
    staying up no longer ranks agents), and where its body lasts a whole episode at zero action, training episodes
    end after ``RECIPE_HORIZON`` steps (four times the generations; where the body falls without control, a
    quarter episode pays for lurching forward and falling, so it trains on whole episodes)."""
    import envs.facts

    facts = envs.facts.facts(env)
    short = facts.stands and episode_length > RECIPE_HORIZON
    return {"reward_shift": facts.alive_bonus, "train_horizon": RECIPE_HORIZON if short else 0}


def preset_values(preset: str, env: str, episode_length: int) -> dict:
    """The settings a preset fills for a task: the preset's, the recipe's rules over them, the task's entry over
    both."""
    rules = recipe_rules(env, episode_length) if preset == "recipe" else {}
    return {**PRESETS[preset], **rules, **ENV_PRESETS[preset].get(env, {})}


# Schema 1 of config.json (before it named its schema): the settings added after its first run folders, with the
# value those runs used. A setting added from now on raises ``settings.SCHEMA`` and goes in ``ADDED_IN``.
RUN_FOLDER_DEFAULTS = {"learners": "own", "imitate_schedule": "constant", "imitate_noise": "relative",
                       "env_options": {}, "paired_tests": False, "init_generations": 1,
                       "reward_shift": 0.0, "paired_shift": True, "final_select": 0, "train_horizon": 0,
                       "centre_step": 0.0, "pair_top": 0, "clock": (), "test_centre": False,
                       "pair_starts": False, "pair_std": "all", "alpha_schedule": "cos_p2", "symmetry": "none"}
# The settings each later schema added, with the value the folders of the schemas before it ran with.
ADDED_IN = {3: {"step_tests": 0}}

# Settings removed (studies no entry kept; docs/ablation.md and docs/locomotion.md keep what they gave), with
# the value that left them off: a run folder that saved one at that value loads without it.
RETIRED = {"centre_follows": "none", "leaders": 1, "pair_step": 0.0, "pair_agents": 1, "pair_momentum": 0.0,
           "pair_starts_share": 1.0, "pair_std_late": "", "pair_std_from": 0.0, "pair_drop_early": 0,
           "fall_penalty": 0.0, "reward_shift_end": None, "train_horizon_end": 0, "train_horizon_from": 0.0,
           "action_std": 0.0, "centre_strides": 0, "stride_test": 1.0}


# Other ways saved settings wrote a removed setting's off value: ``--centre-follows``'s first run folders wrote false.
RETIRED_OFF_TOO = {"centre_follows": False}


def retired_used(data: dict) -> list[str]:
    """The removed settings (``RETIRED``) that saved settings ``data`` set to anything but off (None: a record of a
    run folder made before the setting existed, so off)."""
    return sorted(k for k, off in RETIRED.items() if data.get(k) is not None and data[k] != off
                  and not (k in RETIRED_OFF_TOO and data[k] is RETIRED_OFF_TOO[k]))
