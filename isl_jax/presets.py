"""The presets: the values a preset fills for every setting left unset, per task where a task needs other
choices, and the ``recipe`` preset's rules on a task's facts (``envs.facts``).

``default`` holds the per-task entries (their evidence: docs/locomotion.md, docs/ablation.md), ``recipe`` one
configuration for every task (docs/recipe.md), ``paper`` the literal reading of the paper.
"""

from __future__ import annotations

# Settings both presets fill with the paper's values (a task's entry may set them otherwise).
_PAPER_SEARCH = {"pop": 10, "split": (5, 3, 2), "clip": 1.5, "p_full": 0.5, "centre_step": 0.0, "pair_top": 0,
                 "train_horizon": 0, "clock": (), "test_centre": False, "pair_starts": False,
                 "pair_std": "all", "alpha_schedule": "cos_p2", "centre_strides": 0,
                 "stride_test": 1.0}

# The choices the paper leaves open (see docs/design.md). A preset fills every
# such setting that is left unset; "paper" is the literal reading of the paper's text.
PRESETS = {
    "default": {
        **_PAPER_SEARCH,
        "param": "fan_in",
        "hidden_gain": 1.0,
        "output_gain": 0.1,
        "init_scale": 1.0,
        "noise": "none",
        "normalize_obs": True,
        "common_keys": True,
        "episodes": 1,
        "retest": True,
        "paired_tests": True,
        "paired_shift": True,
        "archive_size": 5,
        "learners": "ranked",
        "imitate_low": -0.1,
        "imitate_high": 0.1,
        "imitate_schedule": "constant",
        "imitate_noise": "relative",
        "reward_shift": 0.0,
        "final_select": 0,
        "hidden": (64, 64),
        "alpha_max": 0.1,
        "test_episodes": 5,
    },
    "paper": {
        **_PAPER_SEARCH,
        "param": "plain",
        "hidden_gain": 1.0,
        "output_gain": 1.0,
        "init_scale": 1.0,
        "noise": "state",
        "normalize_obs": False,
        "common_keys": False,
        "episodes": 1,
        "retest": False,
        "paired_tests": False,
        "paired_shift": True,
        "archive_size": 1,
        "learners": "own",
        "imitate_low": -1.0,
        "imitate_high": 1.0,
        "imitate_schedule": "constant",
        "imitate_noise": "relative",
        "reward_shift": 0.0,
        "final_select": 0,
        "hidden": (64, 64),
        "alpha_max": 0.1,
        "test_episodes": 5,
    },
}
# One configuration for every task (issue U; the screens: docs/recipe.md): a linear policy, 38 antithetic
# imitation pairs about a centre whose step (1 noise std to start) five learners size by testing strides of it,
# and one self-study agent. What differs between tasks are facts about the task (``envs.facts``), read by rules
# written once in ``recipe_rules``: the shift is the alive bonus, and training episodes are cut at
# ``RECIPE_HORIZON`` steps where the body stands without control.
RECIPE_HORIZON = 250
RECIPE_RULES = {"reward_shift": "the task's alive bonus",
                "train_horizon": f"{RECIPE_HORIZON} where the body stands at zero action, else 0"}
PRESETS["recipe"] = {
    **{k: v for k, v in PRESETS["default"].items() if k not in RECIPE_RULES},
    "hidden": (), "param": "plain", "output_gain": 1.0, "init_scale": 0.01, "pop": 82, "split": (5, 76, 1),
    "centre_step": 1.0, "centre_strides": 5, "pair_top": 0, "p_full": 1.0, "clip": 100.0,
    "imitate_low": -0.0433, "imitate_high": 0.0433, "imitate_noise": "absolute", "imitate_schedule": "constant",
    "alpha_max": 1.0, "test_episodes": 1, "paired_shift": False, "archive_size": 10, "final_select": 20,
}


def recipe_rules(env: str, episode_length: int) -> dict:
    """The recipe's settings that follow from ``env``'s facts: the shift is its alive bonus (what a step pays for
    staying up no longer ranks agents), and where its body lasts a whole episode at zero action, training episodes
    end after ``RECIPE_HORIZON`` steps (four times the generations; where the body falls without control, a
    quarter episode pays for lurching forward and falling, so it trains on whole episodes)."""
    import envs.facts

    facts = envs.facts.facts(env)
    short = facts.stands and episode_length > RECIPE_HORIZON
    return {"reward_shift": facts.alive_bonus, "train_horizon": RECIPE_HORIZON if short else 0}


# Per-task entries of a preset, where a task needs other choices (the evidence: docs/ablation.md).
ENV_PRESETS = {
    "default": {
        # The entries' history (what each setting gave, on tuning seeds): docs/locomotion.md, "The entries".
        "swimmer": dict(PRESETS["paper"]),
        "reacher": {"episodes": 3},
        "hopper": {"reward_shift": 0.95, "hidden": (), "imitate_low": -0.3, "imitate_high": 0.3,
                   "test_episodes": 1, "alpha_max": 1.0, "paired_shift": False},
        # halfcheetah, ant and walker2d: "ISL + ARS update" (all agents but two in antithetic pairs about a centre).
        "halfcheetah": {"hidden": (), "imitate_low": -0.052, "imitate_high": 0.052, "test_episodes": 1,
                        "alpha_max": 2.0, "paired_shift": False, "archive_size": 10, "final_select": 20,
                        "train_horizon": 250, "param": "plain", "output_gain": 1.0, "init_scale": 0.01,
                        "pop": 66, "split": (1, 64, 1), "centre_step": 0.02 / 0.03, "pair_top": 4,
                        "imitate_noise": "absolute", "p_full": 1.0, "clip": 100.0},
        "ant": {"reward_shift": 0.9, "hidden": (), "imitate_low": -0.0433, "imitate_high": 0.0433, "test_episodes": 1,
                "alpha_max": 2.0, "paired_shift": False, "archive_size": 10, "final_select": 20, "train_horizon": 250,
                "param": "plain", "output_gain": 1.0, "init_scale": 0.01, "pop": 82, "split": (1, 80, 1),
                "centre_step": 1.2, "pair_top": 40, "imitate_noise": "absolute", "p_full": 1.0, "clip": 100.0,
                "clock": (10,), "test_centre": True, "imitate_schedule": "alpha", "pair_starts": True,
                "pair_std": "ranks", "symmetry": "glide"},
        "walker2d": {"reward_shift": 0.95, "hidden": (), "imitate_low": -0.0433, "imitate_high": 0.0433,
                     "test_episodes": 1, "alpha_max": 1.0, "paired_shift": False, "param": "plain",
                     "output_gain": 1.0, "init_scale": 0.01, "pop": 82, "split": (1, 80, 1), "centre_step": 1.2,
                     "pair_top": 30, "imitate_noise": "absolute", "p_full": 1.0, "clip": 100.0},
    },
    "paper": {},
    # The body's own symmetry (its tables: envs/symmetry.py) and the clock it runs on.
    "recipe": {"ant": {"clock": (10,), "symmetry": "glide"}},
}


def preset_values(preset: str, env: str, episode_length: int) -> dict:
    """The settings a preset fills for a task: the preset's, the recipe's rules over them, the task's entry over
    both."""
    rules = recipe_rules(env, episode_length) if preset == "recipe" else {}
    return {**PRESETS[preset], **rules, **ENV_PRESETS[preset].get(env, {})}


# Settings added after run folders were first saved, with the value those runs used.
RUN_FOLDER_DEFAULTS = {"learners": "own", "imitate_schedule": "constant", "imitate_noise": "relative",
                       "env_options": {}, "paired_tests": False, "init_generations": 1,
                       "reward_shift": 0.0, "paired_shift": True, "final_select": 0, "train_horizon": 0,
                       "centre_step": 0.0, "pair_top": 0, "clock": (), "test_centre": False,
                       "pair_starts": False, "pair_std": "all", "alpha_schedule": "cos_p2", "symmetry": "none",
                       "centre_strides": 0, "stride_test": 1.0}

# Settings removed (studies no entry kept; docs/ablation.md and docs/locomotion.md keep what they gave), with
# the value that left them off: a run folder that saved one at that value loads without it.
RETIRED = {"centre_follows": "none", "leaders": 1, "pair_step": 0.0, "pair_agents": 1, "pair_momentum": 0.0,
           "pair_starts_share": 1.0, "pair_std_late": "", "pair_std_from": 0.0, "pair_drop_early": 0,
           "fall_penalty": 0.0, "reward_shift_end": None, "train_horizon_end": 0, "train_horizon_from": 0.0,
           "action_std": 0.0}


def retired_used(data: dict) -> list[str]:
    """The removed settings (``RETIRED``) that saved settings ``data`` set to anything but off."""
    return sorted(k for k, off in RETIRED.items() if k in data and data[k] != off)
