"""What ISL needs to learn: variants x tasks x 5 seeds, each scored by a fresh evaluation.

Every ISL cell is one CLI run (``python -m isl_jax.run``, all seeds vmapped in one program) of the
``default`` preset with one or more settings changed, so each variant isolates one choice; its
score is the run's final evaluation (100 fresh episodes per seed, mean action, keys never used in
training), mean +- std over seeds. An OpenES cell runs Table 1's OpenES (``table1.run_population``)
at the cell's budget and is scored the same way.

Cells are resumable: a cell's run folder lives under ``--runs`` and a cell cut by ``--time-limit``
resumes from its last checkpoint on the next call. Results merge into
``benchmarks/results/ablation-<device>.json`` as each cell finishes.

    python -m benchmarks.ablation --tasks reacher --variants default,paper --time-limit 60
    python -m benchmarks.ablation --plan          # what is left
    python -m benchmarks.ablation --table --readme docs/ablation.md   # the table and plot from the results file
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from benchmarks.harness import (
    EXIT_INTERRUPTED,
    RESULTS,
    ROOT,
    CellInterrupted,
    budget,
    cell_dir,
    load_results,
    run_folder,
    run_settings,
    save_result,
    write_between_markers,
)
from benchmarks.harness import run_isl_cell as _run_isl_cell
from isl_jax.presets import retired_used

# Each variant: CLI settings over the default preset (the measured best; see docs/ablation.md). The preset
# may differ per task (settings.ENV_PRESETS): for swimmer "default" is plain-1.0's settings.
# A linear policy, imitation within +-0.3 and one test episode; with ARS's shift (0.9 here, so
# survival still pays a little), the best hopper cell of the screen, which its variants change.
_LINEAR_IMITATE_03_TESTS_1 = {"hidden": "linear", "imitate_low": -0.3, "imitate_high": 0.3, "test_episodes": 1}
_BEST_HOPPER = {"reward_shift": 0.9, **_LINEAR_IMITATE_03_TESTS_1}
# Halfcheetah's default entry before its final selection (settings.ENV_PRESETS), the base of its later cells:
# its archive of 5 and no selection named, so each cell keeps what it ran as the entry moves on.
# The settings walker2d's and halfcheetah's entries set since their centre cells, as they were before: the
# bases below name them, so each cell keeps what it ran as the entries move on.
_BEFORE_CENTRE = {"pop": 10, "split": "5,3,2", "clip": 1.5, "p_full": 0.5, "centre_step": 0.0, "pair_top": 0,
                  "train_horizon": 0, "param": "fan_in", "init_scale": 1.0, "imitate_noise": "relative"}
_HALFCHEETAH = {**_LINEAR_IMITATE_03_TESTS_1, **_BEFORE_CENTRE, "alpha_max": 2.0, "paired_shift": False,
                "archive_size": 5, "final_select": 0, "output_gain": 0.1}
# Walker2d's best screened cell (shift 0.95, gain 0.03), the base of its later screens.
_WALKER = {**_BEST_HOPPER, **_BEFORE_CENTRE, "reward_shift": 0.95, "alpha_max": 1.0, "paired_shift": False,
           "output_gain": 0.03}
# Ant's best screened cell (gain 0.01, alpha_max 2), with what ant's entry sets since its centre cell as it was before
# (its clock and the centre tested came last).
_ANT = {**_BEST_HOPPER, **_BEFORE_CENTRE, "alpha_max": 2.0, "paired_shift": False, "output_gain": 0.01,
        "archive_size": 5, "final_select": 0, "clock": "none", "test_centre": False, "pair_starts": False,
        "pair_std": "all", "imitate_schedule": "constant", "alpha_schedule": "cos_p2", "symmetry": "none"}

# The cells the pair-step variants (--pair-step) start from: walker2d's, ant's and halfcheetah's, by name.
_HOPPER_ENTRY = {**_BEST_HOPPER, "reward_shift": 0.95, "alpha_max": 1.0, "paired_shift": False}
_PAIR_BASES = (
    ("shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03", _WALKER),
    ("shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01", _ANT),
    ("linear-imitate-0.3-tests-1-alpha-2-own-retests", _HALFCHEETAH),
)

VARIANTS = {
    "default": {},
    "paper": {"preset": "paper"},
    # Issue U's first screen (the entries that follow a centre): the group follows its best performer, a learner
    # or self-study agent that leads its generation becoming the centre.
    "follows": {"centre_follows": "fittest"},
    "follows-leader": {"centre_follows": "leader"},
    # ... with nine learners and nine self-study agents of the 82 (walker2d) or 66 (halfcheetah), so that they
    # lead more often; and the control without them, all agents in the same pairs ("the entry less ISL's agents").
    "follows-styles-9": {"centre_follows": "fittest", "split": "9,64,9"},
    "follows-styles-9-p66": {"centre_follows": "fittest", "split": "9,48,9"},
    # Issue U's second screen: the learning style sizes the centre's step (``--centre-strides``): five learners
    # test 1/2 .. 2 times its last step; with the entry's step and with a third of it (walker2d 1.2 -> 0.4,
    # halfcheetah 0.667 -> 0.222), against the same thirds without them. P as the entry's (two pairs fewer).
    "strides-5": {"centre_strides": 5, "split": "5,76,1"},
    "strides-5-p66": {"centre_strides": 5, "split": "5,60,1"},
    "strides-5-step-0.4": {"centre_strides": 5, "split": "5,76,1", "centre_step": 0.4},
    "strides-5-p66-step-0.222": {"centre_strides": 5, "split": "5,60,1", "centre_step": 0.222},
    "step-0.4": {"centre_step": 0.4},
    "step-0.222": {"centre_step": 0.222},
    # ... and with three times the entry's step (walker2d 3.6, halfcheetah 2).
    "strides-5-step-3.6": {"centre_strides": 5, "split": "5,76,1", "centre_step": 3.6},
    "strides-5-p66-step-2": {"centre_strides": 5, "split": "5,60,1", "centre_step": 2.0},
    "step-3.6": {"centre_step": 3.6},
    "step-2": {"centre_step": 2.0},
    # ... and walker2d's step on halfcheetah (one step for both tasks).
    "strides-5-p66-step-1.2": {"centre_strides": 5, "split": "5,60,1", "centre_step": 1.2},
    "step-1.2": {"centre_step": 1.2},
    # ... and on ant at a third of its entry's step (1.2 -> 0.4), its 38 pairs all in the estimate with the strides.
    "strides-5-top-38-step-0.4": {"centre_strides": 5, "split": "5,76,1", "pair_top": 38, "centre_step": 0.4},
    # Issue U's third screen: one configuration for hopper, walker2d, halfcheetah and ant, every setting the entries
    # tune per task named once. The step is one for all (1 noise std), sized by the strides or fixed (the
    # control, two pairs more); the shift is the alive bonus (1 a step on hopper, walker2d and ant; on halfcheetah,
    # whose episodes all last 1000 steps, a constant that changes no ranking); noise std 0.025 (0.0433 = 0.025 x
    # sqrt 3); all pairs in the estimate, as centred ranks, each on its own start state. Only the body's own facts
    # stay per task: ant's glide symmetry and the clock it runs on.
    **{f"recipe-{name}": {"reward_shift": 1.0, "hidden": "linear", "imitate_low": -0.0433, "imitate_high": 0.0433,
                          "imitate_noise": "absolute", "imitate_schedule": "constant", "test_episodes": 1,
                          "alpha_max": 1.0, "paired_shift": False, "archive_size": 10, "final_select": 20,
                          "train_horizon": 0, "param": "plain", "output_gain": 1.0, "init_scale": 0.01, "pop": 82,
                          "centre_step": 1.0, "pair_top": 0, "p_full": 1.0, "clip": 100.0, "test_centre": True,
                          "pair_starts": True, "pair_std": "ranks", **change}
       for name, change in (("strides", {"split": "5,76,1", "centre_strides": 5}),
                            ("fixed", {"split": "1,80,1", "centre_strides": 0}),
                            # halfcheetah's 1000-step episodes left 12 generations in 1M steps: training episodes
                            # cut at 250 steps, as halfcheetah's and ant's entries train.
                            ("h250-strides", {"split": "5,76,1", "centre_strides": 5, "train_horizon": 250}),
                            ("h250-fixed", {"split": "1,80,1", "centre_strides": 0, "train_horizon": 250}),
                            # hopper and walker2d fell at ~270 steps with the whole alive bonus taken off: a tenth
                            # of it left to pay for surviving (ant's entry's 0.9).
                            ("h250-s09-strides", {"split": "5,76,1", "centre_strides": 5, "train_horizon": 250,
                                                  "reward_shift": 0.9}),
                            ("h250-s09-fixed", {"split": "1,80,1", "centre_strides": 0, "train_horizon": 250,
                                                "reward_shift": 0.9}),
                            # walker2d far below its entry (785 against 1,434): without ant's extras (the pairs on
                            # one start state, the estimate by the fitnesses' std, the centre not tested), and
                            # without the final selection (its 186K steps are a fifth of a 1M screen's budget).
                            ("h250-plain-strides", {"split": "5,76,1", "centre_strides": 5, "train_horizon": 250,
                                                    "pair_starts": False, "pair_std": "all", "test_centre": False}),
                            ("h250-noselect-strides", {"split": "5,76,1", "centre_strides": 5, "train_horizon": 250,
                                                       "final_select": 0, "archive_size": 5}),
                            # ... and the fittest three quarters of the pairs in the estimate (28 of 38; walker2d's
                            # entry, as ARS's walker2d, takes 30 of 40).
                            ("h250-top-28-strides", {"split": "5,76,1", "centre_strides": 5, "train_horizon": 250,
                                                     "pair_top": 28}),
                            ("h250-top-30-fixed", {"split": "1,80,1", "centre_strides": 0, "train_horizon": 250,
                                                   "pair_top": 30}),
                            # Walker2d's entry lost most with 250-step training episodes (667) and with ant's extras
                            # (922): without the extras, whole episodes where the task pays for surviving (hopper,
                            # walker2d, ant) and 250 steps where it does not (halfcheetah, whose episodes never end).
                            *((f"{h}plain-{name}", {"train_horizon": 250 if h else 0, "pair_starts": False,
                                                    "pair_std": "all", "test_centre": False, **split})
                              for h in ("", "h250-") for name, split in (
                                  ("strides", {"split": "5,76,1", "centre_strides": 5}),
                                  ("fixed", {"split": "1,80,1", "centre_strides": 0}))
                              if (h, name) != ("h250-", "strides")),
                            # The extras helped ant and halfcheetah and cost walker2d: each alone on the second
                            # form (whole training episodes where the body falls without control, 250 steps
                            # where it stands: hopper and walker2d fall in 90-200 steps at zero action, ant and
                            # halfcheetah last all 1000).
                            *((f"{h}plain-{extra}-strides", {"train_horizon": 250 if h else 0, "pair_starts": False,
                                                             "pair_std": "all", "test_centre": False,
                                                             "split": "5,76,1", "centre_strides": 5, **change})
                              for h in ("", "h250-") for extra, change in (
                                  ("starts", {"pair_starts": True}),
                                  ("ranks", {"pair_std": "ranks"}),
                                  ("testc", {"test_centre": True}))))},
    # The recipe as its preset (``--preset recipe``: the second form, with the horizon and the shift read from the
    # task's facts) and its control, the step fixed: at the paper's budget, 5 tuning seeds.
    "recipe": {"preset": "recipe"},
    "recipe-fixed": {"preset": "recipe", "split": "1,80,1", "centre_strides": 0},
    # Hopper's recipe at the full budget (3,347) trails ARS's (3,621 on tuning seeds), which runs 8 pairs: fewer
    # pairs, more generations. The population as a rule of the parameter count D (hopper's linear policy: 36):
    # D/4 pairs (9, P 24) and D/2 (19, P 44).
    "recipe-p24": {"preset": "recipe", "pop": 24, "split": "5,18,1"},
    "recipe-p44": {"preset": "recipe", "pop": 44, "split": "5,38,1"},
    # The strides at the paper's budget ended below the fixed step where the fixed one did better (halfcheetah's
    # multipliers 0.18-0.55 against the fixed 1): a one-generation test favours short steps. The learners test
    # half the centre's last step, so that the centre steps twice what the test finds fittest.
    "recipe-test-half": {"preset": "recipe", "stride_test": 0.5},
    # Walker2d's entry with the strides (1,511 at 1M) against the recipe (~750): each of the recipe's changes alone.
    **{f"strides-5-recipe-{name}": {"centre_strides": 5, "split": "5,76,1", **change} for name, change in (
        ("select", {"archive_size": 10, "final_select": 20}),
        ("extras", {"pair_starts": True, "pair_std": "ranks", "test_centre": True}),
        ("h250", {"train_horizon": 250}),
        ("shift-1", {"reward_shift": 1.0}),
        ("top-all", {"pair_top": 0}),
        ("step-1", {"centre_step": 1.0}))},
    "no-styles-64": {"pop": 64, "split": "0,64,0"},
    # The default before the learning style took the ranked agents and imitation a narrow range.
    "own-imitate-1": {"learners": "own", "imitate_low": -1.0, "imitate_high": 1.0},
    # Parameterisation and scale.
    "fan-in": {"param": "fan_in"},
    "plain-1.0": {"param": "plain", "init_scale": 1.0},
    "plain-0.1": {"param": "plain", "init_scale": 0.1},
    "out-gain-1": {"output_gain": 1.0},
    "out-gain-0.01": {"output_gain": 0.01},
    # The training episodes' action noise.
    "noise-state": {"noise": "state"},
    "noise-bounded": {"noise": "bounded"},
    # Observation normalisation.
    "no-obs-norm": {"normalize_obs": "false"},
    # Selection noise.
    "archive-1": {"archive_size": 1},
    "no-common-keys": {"common_keys": "false"},
    "no-retest": {"retest": "false"},
    "episodes-3": {"episodes": 3},
    # The imitation range and the clamp.
    "imitate-0.5": {"imitate_low": -0.5, "imitate_high": 0.5},
    "imitate-0.2": {"imitate_low": -0.2, "imitate_high": 0.2},
    "imitate-0.1": {"imitate_low": -0.1, "imitate_high": 0.1},
    "imitate-0.2-episodes-3": {"imitate_low": -0.2, "imitate_high": 0.2, "episodes": 3},
    "clip-3": {"clip": 3.0},
    # The network and the population.
    "hidden-32": {"hidden": "32,32"},
    "hidden-16": {"hidden": "16,16"},
    "pop-20": {"pop": 20, "split": "10,6,4"},
    # Which agents the learning style moves.
    "ranked": {"learners": "ranked"},
    "ranked-imitate-0.2": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2},
    "ranked-imitate-0.1": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1},
    "ranked-imitate-0.2-episodes-3": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2, "episodes": 3},
    "ranked-imitate-0.05": {"learners": "ranked", "imitate_low": -0.05, "imitate_high": 0.05},
    "ranked-imitate-0.1-episodes-3": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1, "episodes": 3},
    "ranked-imitate-0.1-tests-2": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1, "test_episodes": 2},
    "ranked-imitate-0.1-tests-3": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1, "test_episodes": 3},
    "ranked-imitate-0.1-tests-10": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                    "test_episodes": 10},
    "ranked-imitate-0.1-alpha-0.03": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                      "alpha_max": 0.03},
    "ranked-imitate-0.1-archive-10": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                      "archive_size": 10},
    "ranked-imitate-0.1-episodes-5": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1, "episodes": 5},
    "ranked-imitate-0.1-episodes-3-tests-10": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                               "episodes": 3, "test_episodes": 10},
    "ranked-imitate-0.1-episodes-3-pfull-1": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                              "episodes": 3, "p_full": 1.0},
    "ranked-imitate-0.1-episodes-3-pfull-0": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                              "episodes": 3, "p_full": 0.0},
    "ranked-imitate-0.05-episodes-3": {"learners": "ranked", "imitate_low": -0.05, "imitate_high": 0.05, "episodes": 3},
    "ranked-imitate-0.1-episodes-3-relu": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                           "episodes": 3, "activation": "relu"},
    "ranked-imitate-0.1-episodes-3-hidden-gain-2": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                                    "episodes": 3, "hidden_gain": 2.0},
    "ranked-imitate-0.1-episodes-3-hidden-128": {"learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1,
                                                 "episodes": 3, "hidden": "128,128"},
    "ranked-imitate-0.2-alpha-0.5": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2,
                                     "alpha_max": 0.5},
    "ranked-imitate-0.2-split-631": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2,
                                     "split": "6,3,1"},
    "ranked-imitate-0.2-split-730": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2,
                                     "split": "7,3,0"},
    "ranked-imitate-0.2-pop-20": {"learners": "ranked", "imitate_low": -0.2, "imitate_high": 0.2, "pop": 20,
                                  "split": "10,6,4"},
    # The imitation range narrowing with the learning step's schedule (Eq. 10).
    "imitate-anneal": {"imitate_schedule": "alpha"},
    "imitate-0.2-anneal": {"imitate_low": -0.2, "imitate_high": 0.2, "imitate_schedule": "alpha"},
    "imitate-0.3-anneal": {"imitate_low": -0.3, "imitate_high": 0.3, "imitate_schedule": "alpha"},
    # More imitators, fewer learners (the paper's split is 5/3/2).
    "split-352": {"split": "3,5,2"},
    "split-262": {"split": "2,6,2"},
    "split-361": {"split": "3,6,1"},
    # Width and population again, over today's default (hidden-32, hidden-16, pop-20 ran over the
    # preset of that time: the paper's learners and imitation range, one episode).
    "default-hidden-32": {"hidden": "32,32"},
    "default-pop-20": {"pop": 20, "split": "10,6,4"},
    # A second set of seeds (5..9) for a variant that looked better than the default.
    "imitate-anneal-seed-5": {"imitate_schedule": "alpha", "seed": 5},
    # The generation's best and the archived best tested on the same start states (paired, the
    # default since it was measured), and the default before it (independent test episodes).
    "unpaired": {"paired_tests": "false"},
    "default-seed-5": {"seed": 5},
    # UR3 (issue N): the grasp and place boxes' half sizes (the paper leaves them open; 1 cm is
    # the env's default), e.g. --tasks ur3_pick_place_kinematic --budget 1e6; cubes placed by
    # benchmarks/ur3.py --run on each cell's run folder.
    "near-1cm": {},
    "near-2cm": {"env_options": "near1=0.02,0.02,0.02;near2=0.02,0.02,0.02"},
    "near-3cm": {"env_options": "near1=0.03,0.03,0.03;near2=0.03,0.03,0.03"},
    "obs-full": {"env_options": "obs=full"},
    # What limits ISL on UR3: the paper's r1 drops at a grasp (the target jumps to the dot); the
    # progress reward (minus the distance still to go) never does. Cubes placed count the same.
    "reward-progress": {"env_options": "reward=progress"},
    "near-2cm-4m": {"env_options": "near1=0.02,0.02,0.02;near2=0.02,0.02,0.02"},  # the paper's reward, full budget
    "reward-progress-near-2cm": {"env_options": "near1=0.02,0.02,0.02;near2=0.02,0.02,0.02;reward=progress"},
    "reward-progress-near-3cm": {"env_options": "near1=0.03,0.03,0.03;near2=0.03,0.03,0.03;reward=progress"},
    "reward-progress-near-3cm-seed-5": {"env_options": "near1=0.03,0.03,0.03;near2=0.03,0.03,0.03;reward=progress",
                                        "seed": 5},
    # Locomotion: the training fitness shifted by the alive bonus (ARS's shift), the
    # network (a linear policy, as ARS's), the test budget. Screened at 1M steps x 3 seeds on hopper.
    "shift-1": {"reward_shift": 1.0},
    "linear": {"hidden": "linear"},
    "shift-1-linear": {"reward_shift": 1.0, "hidden": "linear"},
    "shift-1-linear-tests-2": {"reward_shift": 1.0, "hidden": "linear", "test_episodes": 2},
    "shift-1-hidden-16": {"reward_shift": 1.0, "hidden": "16,16"},
    "shift-1-linear-imitate-0.3": {"reward_shift": 1.0, "hidden": "linear", "imitate_low": -0.3,
                                   "imitate_high": 0.3},
    "shift-1-linear-pop-20": {"reward_shift": 1.0, "hidden": "linear", "pop": 20, "split": "10,6,4"},
    "shift-0.5-linear": {"reward_shift": 0.5, "hidden": "linear"},
    # Survival still paid a little (0.2 or 0.1 a step): a policy that falls at once is no longer on
    # a plateau of equal fitness, and standing still pays less than moving.
    "shift-0.8-linear": {"reward_shift": 0.8, "hidden": "linear"},
    "shift-0.9-linear": {"reward_shift": 0.9, "hidden": "linear"},
    "shift-0.8-linear-out-gain-1": {"reward_shift": 0.8, "hidden": "linear", "output_gain": 1.0},
    # The widest exploration screened first (imitation +-0.3) with the plateau-free shift, and wider.
    "shift-0.8-linear-imitate-0.3": {"reward_shift": 0.8, "hidden": "linear", "imitate_low": -0.3,
                                     "imitate_high": 0.3},
    "shift-1-linear-imitate-0.5": {"reward_shift": 1.0, "hidden": "linear", "imitate_low": -0.5, "imitate_high": 0.5},
    "shift-0.8-linear-imitate-0.3-tests-2": {"reward_shift": 0.8, "hidden": "linear", "imitate_low": -0.3,
                                             "imitate_high": 0.3, "test_episodes": 2},
    "shift-1-hidden-8": {"reward_shift": 1.0, "hidden": "8,8"},
    "shift-1-hidden-32": {"reward_shift": 1.0, "hidden": "32,32"},
    "shift-1-linear-tests-1": {"reward_shift": 1.0, "hidden": "linear", "test_episodes": 1},
    "shift-1-linear-no-retest": {"reward_shift": 1.0, "hidden": "linear", "retest": "false"},
    "shift-1-linear-split-730": {"reward_shift": 1.0, "hidden": "linear", "split": "7,3,0"},
    "shift-1-linear-alpha-0.5": {"reward_shift": 1.0, "hidden": "linear", "alpha_max": 0.5},
    "shift-1-linear-clip-3": {"reward_shift": 1.0, "hidden": "linear", "clip": 3.0},
    "shift-1-linear-episodes-3": {"reward_shift": 1.0, "hidden": "linear", "episodes": 3},
    # ISL's operators are scale-equivariant: the initial weight scale (the output gain of a linear
    # policy) sets the size of every later perturbation.
    "shift-1-linear-out-gain-1": {"reward_shift": 1.0, "hidden": "linear", "output_gain": 1.0},
    "shift-1-linear-out-gain-0.3": {"reward_shift": 1.0, "hidden": "linear", "output_gain": 0.3},
    "shift-1-linear-imitate-1": {"reward_shift": 1.0, "hidden": "linear", "imitate_low": -1.0, "imitate_high": 1.0},
    # The two best screened choices together: survival paid a little (no plateau where every
    # policy falls at once) and the wider imitation that found a gait; then wider still, and the
    # test budget cut (hopper's start states differ by 0.005: one test episode says most).
    "shift-0.9-linear-imitate-0.3": {"reward_shift": 0.9, "hidden": "linear", "imitate_low": -0.3,
                                     "imitate_high": 0.3},
    "shift-0.9-linear-imitate-0.5": {"reward_shift": 0.9, "hidden": "linear", "imitate_low": -0.5,
                                     "imitate_high": 0.5},
    "shift-0.9-linear-imitate-1": {"reward_shift": 0.9, "hidden": "linear", "imitate_low": -1.0, "imitate_high": 1.0},
    "shift-0.9-linear-imitate-0.3-tests-1": _BEST_HOPPER,
    "shift-0.9-linear-imitate-0.3-pop-20": {"reward_shift": 0.9, "hidden": "linear", "imitate_low": -0.3,
                                            "imitate_high": 0.3, "pop": 20, "split": "10,6,4"},
    # Around the best screened cell (shift 0.9, linear, +-0.3, one test episode): the imitation
    # range between, the learners' step, every element perturbed, more imitators; and for
    # halfcheetah (no healthy reward, ARS's shift 0) the same without the shift.
    "shift-0.9-linear-imitate-0.2-tests-1": {**_BEST_HOPPER, "imitate_low": -0.2, "imitate_high": 0.2},
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-0.5": {**_BEST_HOPPER, "alpha_max": 0.5},
    "shift-0.9-linear-imitate-0.3-tests-1-p-full-1": {**_BEST_HOPPER, "p_full": 1.0},
    "shift-0.9-linear-imitate-0.3-tests-1-split-352": {**_BEST_HOPPER, "split": "3,5,2"},
    # Imitation that can change a weight's sign (best + U(a, b) * the layer's RMS): the relative
    # change of Eq. 11 keeps the signs of the first archived agent, and with them its basin.
    "shift-0.9-linear-imitate-0.3-tests-1-layer": {**_BEST_HOPPER, "imitate_noise": "layer"},
    "shift-0.9-linear-imitate-0.1-tests-1-layer": {**_BEST_HOPPER, "imitate_low": -0.1, "imitate_high": 0.1,
                                                   "imitate_noise": "layer"},
    # The imitation range narrowing with alpha (+-0.3 at the start, +-0.03 at the end): a hopping
    # seed stops improving once found, where +-30% changes may be too coarse to refine its gait.
    "shift-0.9-linear-imitate-0.3-tests-1-anneal": {**_BEST_HOPPER, "imitate_schedule": "alpha"},
    # The learners' step (Eq. 10's alpha_max), wider; with the annealed imitation range; with ten
    # generations of initial sampling (100 random policies to start from instead of 10).
    **{f"shift-0.9-linear-imitate-0.3-tests-1-alpha-{a:g}": {**_BEST_HOPPER, "alpha_max": a} for a in (1.0, 2.0, 4.0)},
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-0.5-anneal": {**_BEST_HOPPER, "alpha_max": 0.5,
                                                              "imitate_schedule": "alpha"},
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-1-init-10": {**_BEST_HOPPER, "alpha_max": 1.0,
                                                             "init_generations": 10},
    # Newcomers scored by their own test episode, not paired with the archive's best: on a start state
    # where the best falls, a newcomer that falls a little later scores above it, and the retest shift
    # then carries every archive entry down with it (the archived curves collapse to ~25 at once).
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-1-unpaired": {**_BEST_HOPPER, "alpha_max": 1.0,
                                                              "paired_tests": False},
    # Walker2d: with a shift of 0.9 most seeds never stay up (a random linear walker falls in ~20 steps,
    # a still one in ~106): half the alive bonus left pays for staying up longer.
    "shift-0.5-linear-imitate-0.3-tests-1-alpha-1": {**_BEST_HOPPER, "reward_shift": 0.5, "alpha_max": 1.0},
    # Or paired newcomers, but a re-test moves the best's own score only (--paired-shift false).
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-1-own-retests": {**_BEST_HOPPER, "alpha_max": 1.0,
                                                                 "paired_shift": False},
    # Hopper's standing basin (one seed in five sits at standing's 0.1 x 1,000 + ~28 for 4M steps):
    # with survival paid 0.05 a step, a lunge that falls after 150 steps outscores standing.
    "shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests": {**_BEST_HOPPER, "reward_shift": 0.95,
                                                                  "alpha_max": 1.0, "paired_shift": False},
    # A shift that rises over the run (--reward-shift-end): survival paid early, while a random policy
    # falls at once, and less and less later, when standing is the basin a seed has to leave.
    **{f"shift-{a:g}-to-1-linear-imitate-0.3-tests-1-alpha-1-own-retests": {
        **_BEST_HOPPER, "reward_shift": a, "reward_shift_end": 1.0, "alpha_max": 1.0, "paired_shift": False}
       for a in (0.5, 0.9)},
    # A walker whose first policies fall at once (~20 steps; with zero actions it stays up ~106): ISL's
    # operators are scale-equivariant, so a smaller initial output gain starts next to the zero policy
    # and every later change is as small until a step makes the weights larger.
    **{f"shift-0.9-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-{g:g}": {
        **_BEST_HOPPER, "alpha_max": 1.0, "paired_shift": False, "output_gain": g} for g in (0.01, 0.03)},
    **{f"shift-0.9-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-{g:g}-split-262": {
        **_BEST_HOPPER, "alpha_max": 1.0, "paired_shift": False, "output_gain": g, "split": "2,6,2"}
       for g in (0.01, 0.03)},
    # The walker cell at gain 0.03 with hopper's lesson: four seeds of five sat at ~150 shaped (upright,
    # barely moving) for their first 0.3M steps at shift 0.9; standing pays half as much at 0.95.
    "shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03": _WALKER,
    # Its fresh walkers fall after 268-528 steps (lunges): each agent scored by three episodes (reacher's
    # remedy), so a lunge that works from one start state no longer wins a generation on its own.
    "shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03-episodes-3": {**_WALKER, "episodes": 3},
    # Walker2d's shift-0.95 gain-0.03 cell (its walkers lunge and fall): the learners' step that suited
    # hopper and halfcheetah (alpha_max 2); imitation at +-0.1, finer changes for balance; a population
    # of 20 with the same split ratios (more candidates around the best each generation, as ARS's 80
    # rollouts an iteration are).
    **{f"shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03-{name}": {
        **_WALKER, **change} for name, change in (
            ("alpha-2", {"alpha_max": 2.0}),
            ("imitate-0.1", {"imitate_low": -0.1, "imitate_high": 0.1}),
            ("pop-20", {"pop": 20, "split": "10,6,4"}),
            # A fixed Gaussian on the training episodes' actions (the same draws for every agent): the
            # generation's best is then the one that walks on under perturbed actions, not a lunge that
            # works on one deterministic path (ARS's step averages 30 directions, a smoothed return).
            ("action-std-0.1", {"action_std": 0.1}),
            ("action-std-0.3", {"action_std": 0.3}),
            # Imitation that adds to each weight (best + U(-0.3, 0.3) x its layer's RMS) instead of scaling it:
            # every other operator here is relative to the best's weights (the learners' differences are those
            # of its perturbed copies), so a weight's sign and a near-zero weight's size stay as the first
            # archived walker had them, and a gait may need others.
            ("layer", {"imitate_noise": "layer"}),
            # The two best screens together: additive imitation (one seed of three walks, 995 steps upright)
            # and the training action noise of 0.3 (788 ± 244, fresh episodes within 7-150 of each other).
            ("layer-action-std-0.3", {"imitate_noise": "layer", "action_std": 0.3}),
            # Around the additive imitation: a narrower and a wider range, and hopper's larger learners' step.
            ("layer-imitate-0.1", {"imitate_noise": "layer", "imitate_low": -0.1, "imitate_high": 0.1}),
            ("layer-imitate-0.5", {"imitate_noise": "layer", "imitate_low": -0.5, "imitate_high": 0.5}),
            ("layer-alpha-2", {"imitate_noise": "layer", "alpha_max": 2.0}),
            # The styles follow the mean of the archive's top 3 (or all 5) instead of its best: a lunge that
            # tops the archive on one lucky test moves the population a third of the way to it (a (mu + lambda)
            # evolution strategy's recombination; ARS's step averages its best directions).
            # Halfcheetah's final selection (an archive of 10, 20 episodes an agent at the end) over the additive
            # imitation's cell: its archived walkers differ by up to 470 on the same fresh episodes
            # (archive-spread-walker2d-layer-cpu.json).
            ("layer-archive-10-select-20", {"imitate_noise": "layer", "archive_size": 10, "final_select": 20}),
            ("leaders-3", {"leaders": 3}),
            ("leaders-5", {"leaders": 5}),
            # The additive-imitation cell's walkers that move lean forward and fall after 213-467 steps at
            # 1.7-3.3 m/s; the one that stays up shuffles at 0.24 (gait-walker2d-layer-cpu.json). With the
            # shift of 0.95 a lunge that falls at step 213 (~700 shaped) outscores that shuffle (~280): a fall
            # costs 300 or 1,000 of the training fitness, so only a gait that keeps going pays for its speed.
            ("fall-300", {"fall_penalty": 300.0}),
            ("fall-1000", {"fall_penalty": 1000.0}))},
    # Ant at gain 0.01 with halfcheetah's larger learners' step; and with walker2d's additive imitation
    # (its first walker that stays up).
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01": _ANT,
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-layer": {**_ANT, "imitate_noise": "layer"},
    # Halfcheetah's training horizon on ant (250 or 500 of the 1,000 steps; the final evaluation runs whole
    # episodes): four or two times the generations, where a fall after the horizon goes unseen in training.
    **{f"shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-horizon-{h}": {
        **_ANT, "train_horizon": h} for h in (250, 500)},
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-leaders-3": {**_ANT, "leaders": 3},
    # Ant's final-selection cell falls in some episodes (838 of 1,000 steps on average, episode stds 400-550):
    # walker2d's fall penalty on its best linear cell.
    **{f"shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-fall-{x}": {
        **_ANT, "fall_penalty": float(x)} for x in (300, 1000)},
    # Halfcheetah's final selection on ant's best linear cell (an archive of 10, 20 episodes an agent at the end).
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20": {
        **_ANT, "archive_size": 10, "final_select": 20},
    "shift-0.7-linear-imitate-0.3-tests-1-alpha-1-own-retests": {**_BEST_HOPPER, "reward_shift": 0.7,
                                                                 "alpha_max": 1.0, "paired_shift": False},
    **{f"linear-imitate-0.3-tests-1-alpha-{a:g}": {**_LINEAR_IMITATE_03_TESTS_1, "alpha_max": a} for a in (1.0, 2.0)},
    # Halfcheetah's best screen with hopper's own re-tests (a start state's luck stays with its entry).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests": _HALFCHEETAH,
    # Its two slow seeds (2,045 and 2,310 at 4M) settle on a slower gait early: larger learning steps.
    "linear-imitate-0.3-tests-1-alpha-3-own-retests": {**_HALFCHEETAH, "alpha_max": 3.0},
    # Seeds 1 and 2 of the default entry's cell score 3,224 and 2,976 fresh with an episode std of 515 and
    # 665 (others 74-203): a policy good from one start state and poor from another. Each agent's fitness
    # the mean of two episodes (reacher's remedy, 3 there).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-episodes-2": {**_HALFCHEETAH, "episodes": 2},
    # Imitators made most of the archive's new tops in the alpha_max-3 run (303 of 406, 69,514 of the
    # 100,042 points the top rose by, from 3 of 10 agents; the 5 learners 97 and 29,456): more of them.
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-split-262": {**_HALFCHEETAH, "split": "2,6,2"},
    # Seeds 1 and 2 still score 800-1,100 below their archived tests fresh: a small MLP (16-16, ~660
    # weights against the linear policy's 108) with the same settings; imitation at +-0.5 (halfcheetah
    # never falls, so wider changes cost no episode); alpha_max 1.5, between 1 and 2's screens.
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-hidden-16": {**_HALFCHEETAH, "hidden": "16,16"},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-imitate-0.5": {**_HALFCHEETAH, "imitate_low": -0.5,
                                                                   "imitate_high": 0.5},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-alpha-1.5": {**_HALFCHEETAH, "alpha_max": 1.5},
    # The initial scale (every ISL operator is scale-equivariant, so it sets the size of every later change)
    # and, at gain 1, actions that start near the clip: bang-bang gaits, as ES policies on this task often are.
    **{f"linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-{g:g}": {**_HALFCHEETAH, "output_gain": g}
       for g in (0.3, 1.0)},
    # Seeds 1 and 2 of the default score 515 and 665 apart from one start state to the next: a fixed training
    # action noise scores each policy under perturbed actions (see walker2d's action-std cells).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-action-std-0.1": {**_HALFCHEETAH, "action_std": 0.1},
    # Walker2d's additive imitation (a weight's sign can change); and a population of 6 (3/2/1): the
    # archived scores still rise at 4M, so more generations for the same steps.
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-layer": {**_HALFCHEETAH, "imitate_noise": "layer"},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-pop-6": {**_HALFCHEETAH, "pop": 6, "split": "3,2,1"},
    # The other way: a population of 20 (10/6/4), more candidates around the best each generation (ARS
    # scores 16-32 rollouts an iteration); and each learner moving its own vector (swimmer's choice)
    # instead of the last generation's fittest.
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-pop-20": {**_HALFCHEETAH, "pop": 20, "split": "10,6,4"},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-learners-own": {**_HALFCHEETAH, "learners": "own"},
    # The returned policy chosen by ten fresh episodes of each of the archive's five agents (the task's own
    # reward, 50,000 steps kept out of training): the archive ranks them by one test episode each, and the
    # entry's archived scores overrate its returned policies by ~390 against the fresh evaluation.
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-select-10": {**_HALFCHEETAH, "final_select": 10},
    # The entry's returned policies are bimodal on seeds 5-9 (archive-spread-halfcheetah-entry-seed-5-cpu.json:
    # ~3,300 from most start states, -450 to 70 from a tenth to a quarter of them): two or three test
    # episodes a generation, so a newcomer enters the archive on that many start states, not one, and the
    # best's re-tested mean sees a failing start state sooner.
    **{f"linear-imitate-0.3-tests-{t}-alpha-2-own-retests": {**_HALFCHEETAH, "test_episodes": t} for t in (2, 3)},
    # On seeds 5-9 the archive's other entries score up to 1,300 above the returned one on the final evaluation's
    # episodes (3,014-3,185 against 1,887 on seed 5; archive-spread-halfcheetah-entry-seed-5-cpu.json), and near
    # copies fail from different start states (correlation 0.01-0.30): a final selection over twice the archive
    # with twenty episodes an agent (200,000 steps, 5% of the budget, kept out of training).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20": {**_HALFCHEETAH, "archive_size": 10,
                                                                            "final_select": 20},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20-seed-5": {
        **_HALFCHEETAH, "archive_size": 10, "final_select": 20, "seed": 5},
    # The selection gave +389 (seeds 0-4, against this machine's run of the entry) and +443 (seeds 5-9); what is
    # left are seeds whose whole archive is slow. Twice the archive with half the episodes an agent (the same
    # 200,000 steps), and the selection with a population of 6 (3/2/1: 501 generations against 334, consistent
    # gaits: episode stds 151-307).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-20-select-10": {**_HALFCHEETAH, "archive_size": 20,
                                                                            "final_select": 10},
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-pop-6-archive-10-select-20": {
        **_HALFCHEETAH, "pop": 6, "split": "3,2,1", "archive_size": 10, "final_select": 20},
    **{f"{name}-seed-5": {**VARIANT, "seed": 5} for name, VARIANT in (
        ("linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-20-select-10",
         {**_HALFCHEETAH, "archive_size": 20, "final_select": 10}),
        ("linear-imitate-0.3-tests-1-alpha-2-own-retests-pop-6-archive-10-select-20",
         {**_HALFCHEETAH, "pop": 6, "split": "3,2,1", "archive_size": 10, "final_select": 20}))},
    # The slow seeds run upright at 2.2-2.7 m/s from every start state (the fast ones at 3.2-3.6): a slower gait,
    # not a flip, and it keeps improving to the end. Over the entry (archive 10, selection 20): the learners'
    # Levy steps with a heavier tail (beta 1, Cauchy-like: more long jumps out of the gait's basin) or a lighter
    # one (1.9, near Gaussian); a small MLP (16-16); and training episodes cut at 250 steps (4x the generations).
    **{f"linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20-{suffix}": {
        **_HALFCHEETAH, "archive_size": 10, "final_select": 20, **change} for suffix, change in (
        ("beta-1", {"beta": 1.0}), ("beta-1.9", {"beta": 1.9}), ("hidden-16", {"hidden": "16,16"}),
        ("horizon-250", {"train_horizon": 250}))},
    # The selected gaits spend a control cost of ~240 an episode (mean a^2 ~0.4 a joint) from policies that start
    # at a tenth of that scale (output gain 0.1), and every operator keeps a layer's scale but for drift: the
    # entry from an initial scale of 0.3, and of 1 (actions at the clip from the start, bang-bang gaits).
    **{f"linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20-out-gain-{g:g}": {
        **_HALFCHEETAH, "archive_size": 10, "final_select": 20, "output_gain": g} for g in (0.3, 1.0)},
    # The styles follow the mean of the archive's top 3 (walker2d's leaders-3 cell).
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-leaders-3": {**_HALFCHEETAH, "leaders": 3},
    # The entry again on five other seeds (base seed 5): its recorded 2,840 against every later 4M cell's
    # 2,179-2,459 and its own re-run's 2,051 here: the entry's mean, or its luck?
    "linear-imitate-0.3-tests-1-alpha-2-own-retests-seed-5": {**_HALFCHEETAH, "seed": 5},
    # Training and test episodes cut at 100, 250 or 500 of the 1,000 steps (the final evaluation runs whole
    # ones): halfcheetah never falls and its return is the speed summed over the steps, so a shorter episode
    # ranks the same gaits for a fraction of the steps, and the budget buys 2-10 times the generations.
    **{f"linear-imitate-0.3-tests-1-alpha-2-own-retests-horizon-{h}": {**_HALFCHEETAH, "train_horizon": h}
       for h in (100, 250, 500)},
    # Halfcheetah's start states change a linear policy's return by thousands (a training return of
    # 2,469 tested at 4,282): five test episodes a generation again, or newcomers unpaired.
    "linear-imitate-0.3-alpha-2": {**_LINEAR_IMITATE_03_TESTS_1, "test_episodes": 5, "alpha_max": 2.0},
    "linear-imitate-0.3-tests-1-alpha-2-unpaired": {**_LINEAR_IMITATE_03_TESTS_1, "alpha_max": 2.0,
                                                    "paired_tests": False},
    "linear-imitate-0.3-tests-1": _LINEAR_IMITATE_03_TESTS_1,
    # Steps along the imitators' pairs (--pair-step): the imitators drawn as antithetic pairs about best, and
    # the last learners placed at best + j x step x the pairs' ARS estimate. ISL follows one agent's test
    # luck (walker2d's lunges, ant's drift); ARS, which walks here, follows the average of many differences.
    # Split 4,4,2 (two pairs, two steps at strides 1 and 2) or 3,6,1 (three pairs); P 20 with 7 pairs.
    **{f"{prefix}-pairs-{step:g}-split-{split.replace(',', '')}": {
        **base, "split": split, "pair_step": step, "pair_agents": 2}
       for prefix, base in _PAIR_BASES
       for step in (1.0, 2.0) for split in ("4,4,2", "3,6,1")},
    **{f"{prefix}-pairs-{step:g}-pop-20": {**base, "pop": 20, "split": "5,14,1", "pair_step": step, "pair_agents": 3}
       for prefix, base in _PAIR_BASES
       for step in (1.0, 2.0)},
    # Walker2d's lunges, the other way round: the shift falls over the run (1 -> 0.5 or 0), so early selection pays
    # for forward motion alone (lunges) and later survival pays more and more: a lunge that keeps going
    # outscores one that falls, where a fixed shift leaves the lunge the best and a fall penalty leaves standing.
    **{f"shift-1-to-{e:g}-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03": {
        **_WALKER, "reward_shift": 1.0, "reward_shift_end": e} for e in (0.5, 0.0)},
    # The same with the direction averaged over generations (--pair-momentum 0.9: about ten generations' pairs).
    **{f"{prefix}-pairs-{step:g}-mom-{m:g}-split-442": {
        **base, "split": "4,4,2", "pair_step": step, "pair_agents": 2, "pair_momentum": m}
       for prefix, base in _PAIR_BASES
       for step in (1.0, 2.0, 4.0) for m in (0.9,)},
    # Hopper's entry with the pair steps: does the step help where ISL already moves?
    "shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-pairs-1-split-442": {
        **_BEST_HOPPER, "reward_shift": 0.95, "alpha_max": 1.0, "paired_shift": False, "split": "4,4,2",
        "pair_step": 1.0, "pair_agents": 2},
    # ARS's regime inside ISL's: imitation within 10% (ARS perturbs by a small fixed noise) with the averaged
    # pair direction.
    "shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03-imitate-0.1-pairs-1-mom-0.9-split-442": {
        **_WALKER, "imitate_low": -0.1, "imitate_high": 0.1, "split": "4,4,2", "pair_step": 1.0, "pair_agents": 2,
        "pair_momentum": 0.9},
    # ARS's update as the group's own move (--centre-step): the styles follow a centre that moves by eta x the
    # imitation pairs' estimate each generation; imitation an absolute U(-a, a) of ARS's noise std nu (a = nu
    # sqrt 3), every element (p_full 1), eta = ARS's alpha / nu, the top pairs of ARS's table; one learner and
    # one self-study agent beside the pairs; no clamp to speak of (ARS has none). P 10 (4 pairs) or ARS's
    # directions (walker2d 40, top 30; ant 60, top 20; halfcheetah 32, top 4; hopper 8, top 4).
    # "-plain": theta the weights themselves, from near zero (ARS's start, theta = 0): ARS's noise is in weight
    # units, and the base cells' fan_in gains (0.03 / sqrt(fan_in) on walker2d) shrink it a hundredfold.
    **{f"{prefix}-centre{suffix}-pop-{2 * n + 2}": {
        **base, "pop": 2 * n + 2, "split": f"1,{2 * n},1", "centre_step": alpha / nu, "pair_top": top,
        "imitate_noise": "absolute", "imitate_low": -round(nu * 3 ** 0.5, 4), "imitate_high": round(nu * 3 ** 0.5, 4),
        "p_full": 1.0, "clip": 100.0, **extra}
       for suffix, extra in (("", {}), ("-plain", {"param": "plain", "output_gain": 1.0, "init_scale": 0.01}))
       for prefix, base, ars, alpha, nu in (
           ("shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests-out-gain-0.03", _WALKER, (40, 30), 0.03, 0.025),
           ("shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01", _ANT, (60, 20), 0.015, 0.025),
           ("shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20",
            {**_ANT, "archive_size": 10, "final_select": 20}, (60, 20), 0.015, 0.025),
           ("shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20-horizon-250",
            {**_ANT, "archive_size": 10, "final_select": 20, "train_horizon": 250}, (60, 20), 0.015, 0.025),
           ("shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20-horizon-250",
            {**_ANT, "archive_size": 10, "final_select": 20, "train_horizon": 250}, (20, 10), 0.015, 0.025),
           ("linear-imitate-0.3-tests-1-alpha-2-own-retests", _HALFCHEETAH, (32, 4), 0.02, 0.03),
           ("linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20",
            {**_HALFCHEETAH, "archive_size": 10, "final_select": 20}, (32, 4), 0.02, 0.03),
           ("linear-imitate-0.3-tests-1-alpha-2-own-retests-archive-10-select-20-horizon-250",
            {**_HALFCHEETAH, "archive_size": 10, "final_select": 20, "train_horizon": 250}, (32, 4), 0.02, 0.03),
           ("shift-0.95-linear-imitate-0.3-tests-1-alpha-1-own-retests", _HOPPER_ENTRY, (8, 4), 0.01, 0.025))
       for n, top in ((4, 0), ars)},
    "OpenES": {"algo": "OpenES"},
}
# Ant with the controller's clock (--clock N: sin and cos of 2 pi t / N observed beside the task's state): every
# ant cell so far stands or drifts (forward 4-330 of ~1,000), a gait being a rhythm its linear feedback has to make
# out of the body's own motion. Periods of 10 and 20 steps (2 and 1 Hz at ant's 0.05 s a step), over the best
# selection cell (1,144 at 6M) and the centre cell that moved most at 1M (20 pairs, 250-step episodes: forward 300).
_ANT_CLOCK_BASES = (
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20",
    "shift-0.9-linear-imitate-0.3-tests-1-alpha-2-own-retests-out-gain-0.01-archive-10-select-20-horizon-250"
    "-centre-plain-pop-42",
)
# Ant's entry from its 6M cell on to the clocks' (-clock-20, -clock-10, then -clock-10-top-20-test-centre).
_ANT_ENTRY = _ANT_CLOCK_BASES[1]
VARIANTS.update({f"{name}-clock-{c}": {**VARIANTS[name], "clock": c} for name in _ANT_CLOCK_BASES
                 for c in ("10", "20")})
# Neither clock helped at 1M (centre 909 against 972, selection 926 against the base's archive). The centre cell of
# 20 pairs at 6M (1,206, forward 483) plateaus from 3M on (archived 164 at 3M, 178 at 6M); its policies walk at
# ~0.6 m/s, jump out of the healthy range at the start from some states (z > 1 after 25 steps) and from others stop
# after ~250 steps, which training's 250-step episodes never see. Twice ARS's step (alpha 0.03: E 1.2), with
# 250-step and 500-step episodes.
VARIANTS.update({f"{_ANT_ENTRY.replace('horizon-250', f'horizon-{h}')}-step-0.03": {
    **VARIANTS[_ANT_ENTRY], "train_horizon": h, "centre_step": 0.03 / 0.025} for h in (250, 500)})
# The same step with 10 pairs (top 5, P 22: twice the generations), and with the clock of 20 steps (a gait that stops
# cannot stop with a rhythm to follow).
_ANT_STEP = f"{_ANT_ENTRY}-step-0.03"
VARIANTS.update({
    _ANT_STEP.replace("pop-42", "pop-22"): {**VARIANTS[_ANT_STEP], "pop": 22, "split": "1,20,1", "pair_top": 5},
    f"{_ANT_STEP}-clock-20": {**VARIANTS[_ANT_STEP], "clock": "20"},
})
# Twice the step learns slower from the start (archived 20-22 at 0.2-0.4M with 10 or 20 pairs, against 31-61): half
# ARS's step instead (alpha 0.0075: E 0.3).
VARIANTS[f"{_ANT_ENTRY}-step-0.0075"] = {**VARIANTS[_ANT_ENTRY], "centre_step": 0.0075 / 0.025}
# Around ant's entry (the centre cell of 20 pairs above) at 1M x 3: ARS's shift of 1; twice the noise at the same step
# (+-0.0866: nu 0.05, E 0.3); 40 pairs, the best 20 (P 82); episodes of 100 or 500 steps; a small MLP.
VARIANTS.update({f"{_ANT_ENTRY}-{suffix}": {**VARIANTS[_ANT_ENTRY], **change} for suffix, change in (
    ("shift-1", {"reward_shift": 1.0}),
    ("noise-0.05", {"imitate_low": -0.0866, "imitate_high": 0.0866, "centre_step": 0.015 / 0.05}),
    ("pop-82", {"pop": 82, "split": "1,80,1", "pair_top": 20}),
    ("horizon-100", {"train_horizon": 100}),
    ("horizon-500", {"train_horizon": 500}),
    ("hidden-16", {"hidden": "16,16"}),
)})
# Every one of those screened at or below the entry (docs/locomotion.md). The entry's policies score ~1,500 a
# 1,000 steps at the pace of their first 250 (archived ~150 a 250-step episode, shaped), yet 1,206 whole: some stop or
# fall after the 250 steps training sees. Training and test episodes growing from 250 steps to the whole 1,000 over
# the budget (--train-horizon-end): the early generations rank gaits as cheaply as the entry's, the late ones see
# the episode the evaluation plays.
VARIANTS[f"{_ANT_ENTRY}-horizon-to-1000"] = {**VARIANTS[_ANT_ENTRY], "train_horizon_end": 1000}
# With the clock of 20 steps as well (a rhythm that the longer episodes can hold).
VARIANTS[f"{_ANT_ENTRY}-horizon-to-1000-clock-20"] = {**VARIANTS[f"{_ANT_ENTRY}-horizon-to-1000"], "clock": "20"}
# The entry's archived score plateaus from 3M on at a constant step and noise, as SGD's loss does at a constant rate:
# the imitation range (ARS's noise, and with it the centre's step, E x the pairs' noise) narrowing with the learning
# step's schedule (--imitate-schedule alpha: slowly at first, to ~0 at the budget's end), alone and with the horizon.
VARIANTS.update({f"{name}-anneal": {**VARIANTS[name], "imitate_schedule": "alpha"}
                 for name in (_ANT_ENTRY, f"{_ANT_ENTRY}-horizon-to-1000")})
# A 16-16 MLP screened lower (940 at 1M, forward 107). The centre's step from a running average of its pairs'
# estimates (--pair-momentum 0.9: the same mean step, the noise of a generation's 20 pairs averaged over ~19
# generations' worth), at ARS's step and twice it.
VARIANTS.update({f"{_ANT_ENTRY}-mom-0.9{suffix}": {**VARIANTS[_ANT_ENTRY], "pair_momentum": 0.9, **change}
                 for suffix, change in (("", {}), ("-step-0.03", {"centre_step": 0.03 / 0.025}))})
# At 6M x 5 the clock of 20 steps (1,341, forward 579) beat the entry (1,206) and became ant's entry; the growing
# horizon (1,177), momentum (841 at 1M) and the MLP (940 at 1M) did not. Around the clock's entry: the annealed
# imitation range (999 against 972 at 1M without the clock: more steps upright) and a clock of two periods.
_ANT_CLOCK_ENTRY = f"{_ANT_ENTRY}-clock-20"
VARIANTS.update({
    f"{_ANT_CLOCK_ENTRY}-anneal": {**VARIANTS[_ANT_CLOCK_ENTRY], "imitate_schedule": "alpha"},
    f"{_ANT_ENTRY}-clock-10-20": {**VARIANTS[_ANT_ENTRY], "clock": "10,20"},
})
# The clock of 10 steps (2 Hz) passed the 20's archived score from 2M on (172 against 143 at 2M, 217 against 185 at
# 4M, shaped): a faster rhythm, a faster gait. A period of 7 steps (~2.9 Hz), and 5 and 10 together.
VARIANTS.update({f"{_ANT_ENTRY}-clock-{c.replace(',', '-')}": {**VARIANTS[_ANT_ENTRY], "clock": c}
                 for c in ("7", "5,10")})
# The 10-step clock at 6M (1,436, forward 839, 820 steps an episode): 35 of its 200 episodes in
# gait-ant-clock-10-cpu.json end early, 28 within their first 40 steps (thrown up or onto the back).
# A training or test episode that ends before its horizon scored 300 lower (--fall-penalty; a flip costs the
# 250-step fitness ~200 already, out of ~240 for a walk).
_ANT_CLOCK_10 = f"{_ANT_ENTRY}-clock-10"
VARIANTS[f"{_ANT_CLOCK_10}-fall-300"] = {**VARIANTS[_ANT_CLOCK_10], "fall_penalty": 300.0}
# The penalty of 300 slowed learning from the start (archived 69 at 2M against 172; the population's mean fitness
# below 0: most of its 20 pairs fall) and was stopped. The 10-step clock's archived score still climbs at 6M (217 at
# 4M, 276 at 5.9M, shaped) where the 20-step one's is flat from 3M on: the budget limits it. More progress a step:
# the centre's step at 0.025 (E 1.0, 1.67 x ARS's 0.015), or 150-step episodes (~1.6 x the generations).
VARIANTS.update({f"{_ANT_CLOCK_10}-{suffix}": {**VARIANTS[_ANT_CLOCK_10], **change} for suffix, change in (
    ("step-0.025", {"centre_step": 0.025 / 0.025}),
    ("horizon-150", {"train_horizon": 150}),
)})
# The larger step left the first policies falling (seed 0: 0.26M steps in 100 generations against 0.73M, archived
# ~22 against 97) and was stopped at 0.36M.
# Its full-length episodes walk at a steady 1.0-1.25 m/s from the first 250 steps to the last (no drift over the
# episode) and ~14% end in their first 40 steps. Around the 10-step clock: every pair's difference in the
# estimate (top 20 of 20: ARS's V1, less noise from a few pairs); a step between 0.015 and the 0.025 that broke the
# first generations (0.02).
VARIANTS.update({f"{_ANT_CLOCK_10}-{suffix}": {**VARIANTS[_ANT_CLOCK_10], **change} for suffix, change in (
    ("top-20", {"pair_top": 20}),
    ("step-0.02", {"centre_step": 0.02 / 0.025}),
)})
# The early ends are the task's resets: zero actions on the same 200 episodes end 30 of them within 48 steps
# (gait-ant-zero-cpu.json; those that end started low, torso at z ~0.48 against ~0.56), the returned policies 35.
# So the gait's speed is what is left to gain. The agent each generation tests for the archive (and so the
# returned policy) is the fittest of 42 one-episode scores, a perturbed agent; ARS returns its centre, free of
# the pairs' noise: the centre tested instead (--test-centre).
VARIANTS[f"{_ANT_CLOCK_10}-test-centre"] = {**VARIANTS[_ANT_CLOCK_10], "test_centre": True}
# Every pair in the estimate and the centre tested, together: ARS's top directions keep the pairs with the
# highest return, which leaves out the pairs whose shared reset starts low (both ends score little), the only
# ones that measure how to survive such a start.
VARIANTS[f"{_ANT_CLOCK_10}-top-20-test-centre"] = {**VARIANTS[_ANT_CLOCK_10], "pair_top": 20, "test_centre": True}
# That cell (1,618, ant's entry since) with twice the pairs, all of them in the estimate (40, P 82: half the
# generations, each step measured by twice the directions; ARS's ant takes 60).
_ANT_TC = f"{_ANT_CLOCK_10}-top-20-test-centre"
VARIANTS[f"{_ANT_TC}-pop-82"] = {**VARIANTS[_ANT_TC], "pop": 82, "split": "1,80,1", "pair_top": 40}
# At 3.5M it trailed the entry (archived 195 against 238, shaped): twice the pairs at ARS's step take half the
# generations. Walker2d's entry pairs them with twice the step (E 1.2, 0.03: the 40 pairs' estimate is less noisy,
# so a larger step stays stable); here with all 40 pairs in the estimate. And the entry's imitation range (and with
# it the centre's step) narrowing with the learning step's schedule (--imitate-schedule alpha; 999 against 972 at
# 1M on the entry without the clock): coarse steps while the gait forms, fine ones once it walks.
VARIANTS.update({
    f"{_ANT_TC}-pop-82-step-0.03": {**VARIANTS[f"{_ANT_TC}-pop-82"], "centre_step": 0.03 / 0.025},
    f"{_ANT_TC}-anneal": {**VARIANTS[_ANT_TC], "imitate_schedule": "alpha"},
})
# Every agent of a generation meets one start state (common keys), and ~15% of ant's resets throw the torso out
# of its healthy range within 40 steps whatever it does (gait-ant-zero-cpu.json): in those generations every
# pair's difference is noise, which the division by the fitnesses' std scales up to a whole step in a random
# direction (seed 0 of the entry, generation 480 at 4.1M: the fittest of 42 scored 9, the mean -5); in the others
# the estimate is the gradient on that one start state. Each pair on a start state of its own (--pair-starts;
# both its agents the same one, so a pair's difference still measures only its direction) averages the estimate
# over 20 start states; dividing by the spread about each pair's mean (--pair-std pairs) keeps the step as large as
# with one start state (the std of all 40 would count how the starts differ, thrown ones most).
VARIANTS[f"{_ANT_TC}-pair-starts"] = {**VARIANTS[_ANT_TC], "pair_starts": True, "pair_std": "pairs"}
# At 6M x 5 each pair on its own start state gave 1,503 (forward 778: upright longer, slower), below the entry's
# 1,618; the annealed range 1,756 (forward 1,064), ant's entry since.
# The annealed imitation range ran ahead of the entry from 3M on (archived 320 against 250 at 4.5M, shaped), as the
# range narrowed (alpha's cos(pi/2 p^2): 0.92 of the range at half the budget, 0.63 at 3/4). Narrowing earlier
# (--alpha-schedule cos2, cos(pi/2 p)^2: 0.5 at half the budget, 0.15 at 3/4); and the 40 pairs at twice the step,
# annealed (larger steps while the gait forms, small ones after).
VARIANTS.update({
    f"{_ANT_TC}-anneal-cos2": {**VARIANTS[f"{_ANT_TC}-anneal"], "alpha_schedule": "cos2"},
    f"{_ANT_TC}-pop-82-step-0.03-anneal": {**VARIANTS[f"{_ANT_TC}-pop-82-step-0.03"], "imitate_schedule": "alpha"},
})
# Narrowing earlier (cos2) gave 1,686, below cos_p2's 1,756; the 40 pairs at twice the step, annealed, 1,851
# (forward 1,185), the best ant cell.
# Around that cell, one change each: 60 pairs (P 122, ARS's ant directions, every pair in the estimate: a third
# fewer generations, each step measured by more directions); the step at E 1.5 (0.0375: annealing shrinks it
# late, so a larger start may form the gait sooner).
_ANT_P82A = f"{_ANT_TC}-pop-82-step-0.03-anneal"
VARIANTS.update({
    f"{_ANT_P82A}-pop-122": {**VARIANTS[_ANT_P82A], "pop": 122, "split": "1,120,1", "pair_top": 60},
    f"{_ANT_P82A}-step-0.0375": {**VARIANTS[_ANT_P82A], "centre_step": 0.0375 / 0.025},
})
# 60 pairs trailed at 3.5M (archived 219 against 271, shaped) and was stopped; E 1.5 gave 1,801 +- 287 (two seeds
# above 2,100, two below 1,610), below E 1.2's 1,851. In the P-82 cell's generations after
# 2M the population's mean fitness sits far below its fittest (medians 120-187 against 210-308 a seed, shaped):
# some agents fall, and a pair with a faller makes most of the estimate. Its fitnesses as centred ranks (--pair-std
# ranks, OpenES's shaping): each pair's difference at most one rank span.
VARIANTS[f"{_ANT_P82A}-ranks"] = {**VARIANTS[_ANT_P82A], "pair_std": "ranks"}
# Ranks, 6M x 5: 1,862 +- 65 (forward 1,241 against 1,185, survive 804 against 845): faster and down sooner, level
# with the raw fitnesses' 1,851; its archived score ran ahead from 3M (423 against 348 at 5.5M, shaped).
# Its gait (gait-ant-p82-ranks-cpu.json against gait-ant-p82-cpu.json, 40 episodes a seed): 22 of 200 episodes fall
# after their first 60 steps (at 101-844, most beyond the 250 steps that training sees) against 8; full-length
# episodes 2,176-2,483 a seed against 2,020-2,445. Ranks with training and test episodes growing from 250 to 500
# steps over the budget.
VARIANTS[f"{_ANT_P82A}-ranks-horizon-to-500"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "train_horizon_end": 500}
# Policies around the P-82 cell's returned ones save ~2 of the 11-15 episodes in 100 that end in their first 60
# steps and end ~4 others (gait-ant-p82-perturb-cpu.json): the early ends stay. Two test episodes for the centre
# (the archive's scores, from which the final selection draws, less at the mercy of one start state); and ranks
# with each pair on a start state of its own (a pair on a reset that throws the body differs by at most a rank span).
VARIANTS.update({
    f"{_ANT_P82A}-tests-2": {**VARIANTS[_ANT_P82A], "test_episodes": 2},
    f"{_ANT_P82A}-ranks-pair-starts": {**VARIANTS[f"{_ANT_P82A}-ranks"], "pair_starts": True},
})
# Two test episodes gave 1,808 +- 244 (1,444-2,069 a seed), below one episode's 1,851.
# The training fitness pays 0.1 a step for staying up (shift 0.9) where the true reward pays 1: once the gait has
# formed, a fall late in an episode costs the evaluation ~10 times what it costs training. The shift falling from
# 0.9 to 0.5 over the budget (--reward-shift-end; walker2d's lunges, the same idea): the early generations find the
# gait as the entry does, the late ones pay more and more for staying up.
VARIANTS[f"{_ANT_P82A}-ranks-shift-to-0.5"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "reward_shift_end": 0.5}
# Ranks with the growing horizon gave 1,734 +- 144 (forward 1,041, survive 838 against the ranked cell's 1,241 and
# 804): upright longer, slower (fewer generations). E 1.5 without ranks put two seeds above 2,100 and two below
# 1,610; ranks, whose seeds lie within 1,752-1,932, with the same larger step.
VARIANTS[f"{_ANT_P82A}-ranks-step-0.0375"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "centre_step": 0.0375 / 0.025}
# The falling shift gave 1,732 +- 194 (forward 1,022, survive 841): upright longer and slower, as the horizon. The
# ranked cell's archived score still climbs late in the run (392 at 5M, 402 at 5.5M, shaped) while the annealed
# range (and with it the step) shrinks to ~0: the range narrowing to 30% of its width and no further (--alpha-min
# 0.6, alpha_max 2: alpha(t) / alpha_max >= 0.3).
VARIANTS[f"{_ANT_P82A}-ranks-floor-0.3"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "alpha_min": 0.6}
# Ranks at E 1.5 gave 1,733 +- 136 (forward 1,138, survive 793), below E 1.2's 1,862 (it trailed from 2M on: archived
# 303 against 332 at 4M, shaped). Late in the ranked cell's run its population's mean fitness sits below its centre's
# test score (shaped): the perturbed agents at +-0.0433 fall or stray where the centre walks. Half the noise at the
# same step (imitation +-0.0217, ARS's nu 0.0125, E 2.4: the centre's step 0.03 as before): the pairs measure the
# gait the centre has.
VARIANTS[f"{_ANT_P82A}-ranks-noise-0.0125"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "imitate_low": -0.0217,
                                               "imitate_high": 0.0217, "centre_step": 2.4}
# Half the noise trailed from the start (archived 124 against 142 at 1.3M, shaped) and was stopped there.
# The range floored at 30% gave 1,703 +- 243 (forward 1,008, survive 824): larger late steps do not help either.
# The ranked cell's seeds lie within 1,752-1,932 and every one-change cell around it within 1,703-1,862 (5 seeds,
# standard errors 30-110): the larger steps (E 1.5, the floor) lost, and ranks' normalisation divides by the ranks'
# spread, so E 1.2 there is a larger step than with the raw fitnesses' long tail of fallers. Smaller steps with
# ranks: E 1.0 (0.025, ARS's noise) and E 0.9.
VARIANTS.update({f"{_ANT_P82A}-ranks-step-{s}": {**VARIANTS[f"{_ANT_P82A}-ranks"], "centre_step": e}
                 for s, e in (("0.025", 1.0), ("0.0225", 0.9))})
# E 0.9 trailed the ranked cell (archived 163 against 202 at 2M, 244 against 269 at 3M, shaped) and was stopped at
# 3.0M (resumable) for the cell below.
# The ranked cell's returned policies end 22 of 200 episodes after their first 60 steps (gait-ant-p82-ranks-cpu.json,
# most beyond the 250 steps that training and tests see) where the raw fitnesses' end 8: ~15% of the episodes end
# within 60 steps on a body thrown by its reset whatever it does (30 of 200 for zero actions and for the ranked
# policies alike), the late falls are what a policy can still save. The horizon growing from 250 to 500 over the
# whole budget kept the ant up (survive 838) but slowed the gait (fewer generations while it forms). Growing it only
# over the last fifth of the budget (--train-horizon-from 0.8, to the whole 1,000 steps): the gait forms as in the
# ranked cell, and the last generations (small annealed steps; the archived score gains ~4% over the last 1M steps)
# and the tests that fill the archive see the whole episode.
VARIANTS[f"{_ANT_P82A}-ranks-horizon-late"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "train_horizon_end": 1000,
                                               "train_horizon_from": 0.8}
# The late horizon (its settings the ranked cell's until 4.8M) gave 1,846 +- 248 (1,548-2,203 a seed; forward 1,170,
# survive 830): its policies fall late in 9 of 200 episodes against the ranked cell's 22 (gait-ant-p82-ranks-late-
# cpu.json), but two seeds walk slower (full-length episodes 1,894 and 1,951 against 2,176-2,287) and the early ends
# stay (34 of 200 within 60 steps).
# E 1.0 gave 1,754 +- 179 (forward 1,102, survive 802, ctrl -150), below E 1.2's 1,862: both smaller steps lost.
# From 0.8 the longer episodes come while the annealed step is small (alpha / alpha_max 0.46 at 0.8, 0.2 at 0.93):
# they fill the archive more than they teach the gait. Growing from 0.6 on (0.84 of the step there): the falls
# after 250 steps are seen while the steps still move the gait, at the cost of fewer late generations.
VARIANTS[f"{_ANT_P82A}-ranks-horizon-from-0.6"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "train_horizon_end": 1000,
                                                   "train_horizon_from": 0.6}
# Ranks walk faster (forward 1,241 against 1,185) and the raw fitnesses fall less (8 late falls in 200 against 22):
# ranks while the gait forms, the raw fitnesses from 0.6 of the budget on (--pair-std-late all --pair-std-from 0.6;
# a pair with a faller then weighs what the fall costs).
VARIANTS[f"{_ANT_P82A}-ranks-to-raw-0.6"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "pair_std_late": "all",
                                             "pair_std_from": 0.6}
# (stopped at 0.6M, resumable, for the ranks with the pairs' own start states, above, resumed from 0.1M.)
# The early ends are not the reset's alone: on the episodes zero actions end within 100 steps (30 of 200 on the final
# evaluation's keys), some of 64 random action sequences plays 19 through (gait-ant-open-loop-cpu.json; 9% of the
# sequences on average). On the final evaluation's 100 episodes a seed zero actions run 853, 872, 882, 853 and 845
# steps on average (gait-ant-zero-100-cpu.json); the ranked cell's policies 783-840, and every cell's seeds but one
# at most 47 steps longer than zero's (most shorter): they save few throws if any. The one is seed 4 of each pair on
# a start state of its own (1,503: slow, forward 778), 935 steps against zero's 845: with one start state a
# generation, a throw reaches every agent of 15% of the generations (all fall, the ranks say little); with one a
# pair, every generation has thrown pairs whose agent that stays up decides the pair. Ranks with the pairs' own
# start states (the cell above, resumed from 0.1M) gave 1,911 +- 109 (2,032, 1,716, 1,979, 1,944, 1,882 a seed;
# forward 1,237, survive 837), the best ant cell, ahead of the ranked cell's archived score from 0.5M to 4M (233
# against 202 at 2M, shaped); its seeds run 82 steps shorter to 34 longer than zero actions: few throws saved. Its
# gait (gait-ant-p82-ranks-pair-starts-cpu.json): 5 of 200 episodes fall after their first 60 steps (the ranked
# cell's 22), 28 end within them (30), full-length episodes 2,103-2,500 a seed: fast and up late; the throws are
# what is left. Ranks with half the pairs on start states of their own (--pair-starts-share 0.5), the other half
# on the generation's: the gait's estimate from the shared start as before, a throw in some pair of every generation.
VARIANTS[f"{_ANT_P82A}-ranks-pair-starts-half"] = {**VARIANTS[f"{_ANT_P82A}-ranks"], "pair_starts": True,
                                                   "pair_starts_share": 0.5}
# Half the pairs on their own gave 1,780 +- 159 (forward 1,079, survive 842), below both (it trailed from 2M on).
# Around the pairs' own start states, the best cell: the same settings on five other seeds (base seed 5: is 1,911 its
# mean, or one sample of ~1,850's?); ranks while the gait forms and the raw fitnesses from 0.6 on, with the pairs'
# own starts (a faller's pair weighs what the fall costs, late); 60 pairs (ARS's ant directions: the estimate
# averaged over 60 start states, a third fewer generations); and a hidden layer of 16 (a reflex on the resets that
# throw the body, which a linear map of the observation may not hold). With them, on the H100 as well (the
# GPU was lent): a clock of 8 steps (2.5 Hz), the late horizon, and a shift of 0.95.
_ANT_PS = f"{_ANT_P82A}-ranks-pair-starts"
VARIANTS.update({f"{_ANT_PS}-{suffix}": {**VARIANTS[_ANT_PS], **change} for suffix, change in (
    ("seed-5", {"seed": 5}),
    ("to-raw-0.6", {"pair_std_late": "all", "pair_std_from": 0.6}),
    ("pop-122", {"pop": 122, "split": "1,120,1", "pair_top": 60}),
    ("hidden-16", {"hidden": "16"}),
    ("clock-8", {"clock": "8"}),
    ("horizon-late", {"train_horizon_end": 1000, "train_horizon_from": 0.8}),
    ("shift-0.95", {"reward_shift": 0.95}),
    ("drop-early-60", {"pair_drop_early": 60}),
    ("drop-early-60-seed-5", {"pair_drop_early": 60, "seed": 5}),
    ("drop-early-30", {"pair_drop_early": 30}),
    ("drop-early-60-horizon-late", {"pair_drop_early": 60, "train_horizon_end": 1000, "train_horizon_from": 0.8}),
    ("mirror", {"symmetry": "mirror"}),
    ("mirror-seed-5", {"symmetry": "mirror", "seed": 5}),
    ("glide", {"symmetry": "glide"}),
    ("glide-seed-5", {"symmetry": "glide", "seed": 5}),
    ("horizon-late-seed-5", {"train_horizon_end": 1000, "train_horizon_from": 0.8, "seed": 5}),
)})
# On the H100 (ablation-NVIDIA-H100-80GB-HBM3.json, docs/ablation-gpu.md; another sample of each setting, not the
# CPU's numbers): five other seeds 2,156 +- 124 (forward 1,496), the late horizon 2,002 +- 209, the 8-step clock
# 1,979 +- 162, raw from 0.6 1,884 +- 129, shift 0.95 1,869 +- 287, 60 pairs 1,798 +- 145, the hidden layer of 16
# 1,550 +- 97 (forward 821: slower from the first 0.5M steps); the settings' own cell, seeds 0-4, was cut at 5.0M
# (resumable under runs/gpu). Zero actions on seeds 5-9's final-evaluation episodes run 863, 932, 864, 873 and 863
# steps (gait-ant-zero-100-seed-5-cpu.json) against 853-882 on seeds 0-4's: fewer throws there account for ~2% of
# the return, the rest is a faster gait (forward 1,496 against the CPU cell's 1,237).
# On the CPU the 8-step clock gave 1,698 +- 233 (1,817, 1,674, 1,709, 1,291, 1,998 a seed; forward 1,055, survive
# 816), the H100's 1,979: one sample of 5 seeds moves by ~280 from device to device. The five other seeds on the CPU
# gave 1,833 +- 169 (1,662, 1,642, 1,997, 1,810, 2,057; forward 1,190, survive 832), the H100's 2,156: over 10 CPU
# seeds the settings score ~1,870. The hidden layer of 16 was stopped at 1.9M (resumable).
# On the H100 the settings' own cell on seeds 0-4 finished at 1,790 +- 260 (the CPU's 1,911): pair-starts scores
# 1,790-2,156 a 5-seed sample on either device. Pairs with an agent the task ended before step 60 (30) left out of
# the estimate (a throw spares one agent of a pair by chance, and its rank gap then outweighs the gait's):
# 1,804 +- 161 (1,842 +- 270), on seeds 5-9 1,865 +- 133, with the late horizon 1,752: no better. The policy's
# symmetry (--symmetry, envs/symmetry.py: the mean action averaged with the mirror of the mirrored state's, so
# the left legs act as the mirror of the right ones; the same weights, half of what the search must find given):
# mirror (a bound) 2,074 +- 200 on seeds 0-4, 2,159 +- 309 on 5-9; glide (the mirror half a clock period
# later: a trot or pace) 2,155 +- 259 and 2,299 +- 114 (forward 1,583 and 1,635), +365 and +143 over the
# settings' own cells on the same seeds and device. On the CPU glide gave 2,185.6 +- 97.4 on seeds 0-4 (2,078,
# 2,334, 2,078, 2,230, 2,207; forward 1,503, survive 852, ctrl -170) against 1,911: ant's entry now.


# The variants of settings removed since (``presets.RETIRED``): their cells stay in the results files and the docs
# above tell what they gave; they no longer run.
_ORDER = {name: i for i, name in enumerate(VARIANTS)}  # the order the variants were added, the retired ones too
RETIRED_VARIANTS = {name: v for name, v in VARIANTS.items() if retired_used(v)}
VARIANTS = {name: v for name, v in VARIANTS.items() if name not in RETIRED_VARIANTS}


def run_isl_cell(task, variant, budget, seeds, runs: Path, minutes, extra=(), overrides=None,
                 record_cut: bool = False) -> dict | None:
    """``harness.run_isl_cell`` of a variant (its settings ``VARIANTS[variant]`` unless ``overrides``)."""
    return _run_isl_cell(task, variant, budget, seeds, runs, minutes, extra,
                         VARIANTS[variant] if overrides is None else overrides, record_cut)


def run_openes_cell(task, budget, seeds, runs: Path) -> dict | None:
    """Table 1's OpenES (``table1.run_population``: evosax Open_ES, P = 256, acting with ISL's
    default policy and training fitness) at this cell's budget, scored like ISL's cells; None if
    cut (it resumes from its folder under ``runs``)."""
    from benchmarks import table1

    recs = table1.run_population(task, "OpenES", budget, list(range(seeds)), runs / "openes", minutes=1e9,
                                 quick=False)
    if recs is None:
        return None
    cell = table1.cell_of(recs)
    return {**cell, "algo": "OpenES", "run_seconds": 60 * cell["wall_minutes"], "jit_seconds": 0.0}


def reevaluate(path: Path, tasks, variants, runs: Path, seeds: int):
    """Finished cells whose final evaluation predates the current protocol (every seed on the
    same start states): evaluate again, from the cell's last checkpoint (OpenES: rerun)."""
    from isl_jax import job, train

    for task in tasks:
        for variant in variants:
            cell = load_results(path).get("cells", {}).get(task, {}).get(variant)
            if cell is None or train.eval_protocol(cell["final_eval"]) >= 2:  # distinct episodes per seed
                continue
            if cell["algo"] == "OpenES":
                new = run_openes_cell(task, cell["budget"], seeds, runs)
                cell = {**new, "budget": cell["budget"]}
            else:
                cell = {**cell, "final_eval": job.reevaluate_run(cell_dir(runs, task, variant) / cell["run_folder"])}
            save_result(path, task, variant, cell)
            print(f"{task}/{variant}: fresh eval {cell['final_eval']['mean']:.2f} +- {cell['final_eval']['std']:.2f}",
                  flush=True)


def plan(results, tasks, variants, runs: Path):
    left = []
    for task in tasks:
        for variant in variants:
            if variant in results.get("cells", {}).get(task, {}):
                continue
            folder = run_folder(cell_dir(runs, task, variant))
            state = "not started"
            if folder is not None and (folder / "metrics.jsonl").is_file():
                rows = (folder / "metrics.jsonl").read_text().splitlines()
                if rows:
                    last = json.loads(rows[-1])
                    state = f"at {last['env_steps']:,} of {budget(task):,} steps, {last['wall_time']/60:.1f} min run"
            left.append(f"{task}/{variant}: {state}")
    return left


def _other(st: dict) -> str:
    """The settings a cell changed beyond the table's columns (the paper's values otherwise)."""
    out = []
    if (st.get("episodes") or 1) != 1:
        out.append(f"{st['episodes']} episodes")
    if st.get("hidden") is not None and list(st["hidden"]) != [64, 64]:
        out.append("hidden " + (",".join(map(str, st["hidden"])) or "none (linear)"))
    if st.get("reward_shift_end") is not None:
        out.append(f"reward shift {st.get('reward_shift') or 0:g} → {st['reward_shift_end']:g} over the budget")
    elif st.get("reward_shift"):
        out.append(f"reward shift {st['reward_shift']:g}")
    if st.get("pop") not in (None, 10):
        out.append(f"P {st['pop']} ({','.join(f'{x:g}' for x in st['split'])})")
    elif st.get("split") and list(st["split"]) != [5, 3, 2]:
        out.append("split " + ",".join(f"{x:g}" for x in st["split"]))
    if st.get("alpha_max") not in (None, 0.1):
        out.append(f"α_max {st['alpha_max']:g}")
    if st.get("alpha_min") not in (None, 0.01):
        out.append(f"α_min {st['alpha_min']:g}")
    if st.get("test_episodes") not in (None, 5):
        out.append(f"{st['test_episodes']} test episodes")
    if st.get("activation") not in (None, "tanh"):
        out.append(st["activation"])
    if st.get("p_full") not in (None, 0.5):
        out.append(f"p_full {st['p_full']:g}")
    if st.get("clip") not in (None, 1.5):
        out.append(f"clip {st['clip']:g}")
    if st.get("imitate_schedule") not in (None, "constant"):
        out.append("a, b × α(t)/α_max")
    if st.get("init_generations") not in (None, 1):
        out.append(f"{st['init_generations']} sampling generations")
    if st.get("action_std"):
        out.append(f"training action noise std {st['action_std']:g}")
    if st.get("imitate_noise") not in (None, "relative"):
        out.append(f"imitation noise {st['imitate_noise']} (best + U(a, b)"
                   + (" · layer RMS)" if st["imitate_noise"] == "layer" else ")"))
    if st.get("train_horizon_end"):
        start = f", moving from {st['train_horizon_from']:.0%} of it" if st.get("train_horizon_from") else ""
        out.append(f"training and test episodes cut at {st.get('train_horizon') or st.get('episode_length')} steps "
                   f"at the start, {st['train_horizon_end']} at the end of the budget{start}")
    elif st.get("train_horizon"):
        out.append(f"training and test episodes cut at {st['train_horizon']} steps")
    if st.get("fall_penalty"):
        out.append(f"a fall costs {st['fall_penalty']:g}")
    if st.get("clock"):
        out.append(f"a clock of {', '.join(str(p) for p in st['clock'])} steps (sin, cos)")
    if st.get("beta") not in (None, 1.5):
        out.append(f"Lévy β {st['beta']:g}")
    if st.get("leaders") not in (None, 1):
        out.append(f"styles follow the mean of the archive's top {st['leaders']}")
    if st.get("pair_step"):
        n = st.get("pair_agents") or 1
        strides = ", ".join(f"{j * st['pair_step']:g}" for j in range(1, n + 1))
        out.append(f"imitators in antithetic pairs, {n} learner{'s' if n > 1 else ''} step{'' if n > 1 else 's'} "
                   f"along their estimate ({strides})"
                   + (f" averaged with momentum {st['pair_momentum']:g}" if st.get("pair_momentum") else ""))
    if st.get("centre_step"):
        out.append(f"styles follow a centre moved by {st['centre_step']:.3g} x its pairs' estimate"
                   + (f" (top {st['pair_top']})" if st.get("pair_top") else ""))
    if st.get("centre_strides"):
        out.append(f"{st['centre_strides']} learners test strides of its last step and size the next")
        if (st.get("stride_test") or 1.0) != 1.0:
            out.append(f"the learners test {st['stride_test']:g} x its strides")
    if st.get("test_centre"):
        out.append("the centre tested for the archive")
    if st.get("centre_follows") in (True, "fittest"):
        out.append("the centre jumps to a learner or self-study agent that is the generation's fittest")
    elif st.get("centre_follows") == "leader":
        out.append("the centre jumps to a tested agent that tops the archive")
    if st.get("alpha_schedule") not in (None, "cos_p2"):
        out.append(f"α schedule {st['alpha_schedule']}")
    if st.get("pair_starts"):
        share = st.get("pair_starts_share") or 1.0
        out.append("each pair its own start state" if share >= 1
                   else f"{share:.0%} of the pairs their own start states")
    if st.get("pair_std") == "pairs":
        out.append("the estimate divided by the spread about each pair's mean")
    if st.get("pair_std") == "ranks":
        out.append("the pairs' fitnesses as centred ranks")
    if st.get("pair_std_late"):
        late = {"all": "raw", "pairs": "divided by the spread about each pair's mean", "ranks": "as centred ranks"}
        out.append(f"the pairs' fitnesses {late[st['pair_std_late']]} from {st['pair_std_from']:.0%} of the budget")
    if st.get("symmetry") not in (None, "", "none"):
        out.append({"mirror": "the left legs the mirror of the right ones", "glide": "the left legs the mirror of "
                    "the right ones half a clock period later"}[st["symmetry"]])
    if st.get("pair_drop_early"):
        out.append(f"pairs with an agent ended before step {st['pair_drop_early']} left out of the estimate")
    if st.get("final_select"):
        out.append(f"final selection over {st['final_select']} episodes per archived agent")
    if st.get("env_options"):
        out.append("env " + ";".join(f"{k}={v}" for k, v in st["env_options"].items()))
    if st.get("seed"):
        out.append(f"base seed {st['seed']}")
    return ", ".join(out) or "—"


def terms_text(final: dict) -> str:
    """A final evaluation's reward terms and episode length (means over seeds), "—" if unrecorded."""
    parts = [f"{k.removeprefix('reward_')} {v['mean']:.1f}" for k, v in final.get("terms", {}).items()]
    if "length" in final:
        parts.append(f"{final['length']['mean']:.0f} steps")
    return ", ".join(parts) or "—"


def table(results) -> str:
    """docs/ablation.md's table: per task and variant, the settings that run used and its fresh evaluation
    (mean +- std over seeds of each seed's 100-episode mean) beside the archive's own score."""
    lines = ["| task | variant | param (gains) | noise | obs norm | common keys | re-test, archive | learners | a, b "
             "| other | fresh eval (100 ep./seed) | reward terms, length | archived best | env steps | wall min "
             "| device |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    order = _ORDER
    for task, cells in results.get("cells", {}).items():
        for variant, c in sorted(cells.items(), key=lambda kv: order.get(kv[0], len(order))):
            fe, st = c["final_eval"], c["settings"]
            arch = c.get("archived_best_test_return")
            arch_s = f"{sum(arch) / len(arch):.2f}" if arch else "—"
            steps = sum(c["env_steps"]) / len(c["env_steps"])
            wall = (c["run_seconds"] + c.get("jit_seconds", 0)) / 60
            seeds = len(fe["per_seed_mean"])
            if c["algo"] == "OpenES":
                init = st.get("init", "theta ~ N(0, 1)")
                param = st.get("param", "plain") + (f" ({st['output_gain']:g})" if "output_gain" in st else "")
                norm = {True: "yes", False: "no"}[bool(st.get("normalize_obs"))]
                cols = f"{param}, {init} | — | {norm} | — | — | — | — | evosax OpenES, P = {st['pop']}"
            else:
                param = st["param"] + (f" ({st['hidden_gain']:g}, {st['output_gain']:g})" if st["param"] == "fan_in"
                                       else f" (init {st['init_scale']:g})")
                yes = {True: "yes", False: "no"}
                paired = ""
                if st.get("paired_tests"):
                    paired = " (paired, own re-tests)" if st.get("paired_shift") is False else " (paired)"
                retest = f"{yes[st['retest']]}{paired}, {st.get('archive_size') or 1}"
                cols = (f"{param} | {st['noise']} | {yes[st['normalize_obs']]} | {yes[st['common_keys']]} | {retest} "
                        f"| {st.get('learners') or 'own'} | {st['imitate_low']:g}, {st['imitate_high']:g} "
                        f"| {_other(st)}")
            lines.append(
                f"| {task} | {variant} | {cols} | **{fe['mean']:.2f} ± {fe['std']:.2f}** ({seeds} seeds) "
                f"| {terms_text(fe)} | {arch_s} | {steps / 1e6:.2f}M | {wall:.1f} | {c['device'].split(':')[-1]} |"
            )
    return "\n".join(lines)


LOCOMOTION = ("hopper", "walker2d", "ant", "halfcheetah")


def _moving_term(final: dict) -> str:
    """The reward term that pays for moving (brax's ``reward_forward``, halfcheetah's ``reward_run``)."""
    terms = final.get("terms", {})
    name = next((k for k in terms if "forward" in k or k.endswith("_run")), None)
    return f"{terms[name]['mean']:.0f}" if name else "—"


def locomotion_summary(results: dict, seeds: int = 5, best: int | None = 3) -> str:
    """The README's table: the locomotion cells at their task's full budget and ``seeds`` seeds (each
    task's ``best`` by fresh mean and its ``default`` cell; None: all), in the order the variants were
    added (each a step from the ones before), with what it set beyond the ``default`` preset's base and
    its fresh evaluation with the terms for moving and staying up ("—": a cell evaluated before the
    terms were recorded)."""
    lines = ["| task | cell | settings (beyond the `default` preset's base) | fresh eval (100 ep./seed, 5 seeds) "
             "| moving term | healthy / survive term (1 a step upright) |", "|---|---|---|---|---|---|"]
    order = _ORDER
    for task in LOCOMOTION:
        full = {}
        for variant, c in results.get("cells", {}).get(task, {}).items():
            fe, st = c["final_eval"], c.get("settings", {})
            # A cell with --final-select stops training that selection's steps early; where episodes fall,
            # the selection's own steps add less than it kept.
            reserve = run_settings(task, st).final_select_steps()
            if not (c.get("algo") == "OpenES" or not c.get("complete", True) or len(fe["per_seed_mean"]) != seeds
                    or min(c["env_steps"]) < budget(task) - reserve):
                full[variant] = c
        if best is not None:
            top = sorted(full, key=lambda v: -full[v]["final_eval"]["mean"])[:best]
            full = {v: c for v, c in full.items() if v in top or v == "default"}
        for variant, c in sorted(full.items(), key=lambda kv: order.get(kv[0], len(order))):
            fe, st = c["final_eval"], c.get("settings", {})
            setting = [_other(st)] if _other(st) != "—" else []
            if st.get("imitate_high") is not None and st["imitate_high"] != 0.1:
                setting.insert(0, f"imitation ±{st['imitate_high']:g}")
            if st.get("archive_size") not in (None, 5):
                setting.append(f"archive {st['archive_size']}")
            if st.get("param") == "plain":
                setting.append("θ the weights (plain)")
            elif st.get("output_gain") not in (None, 0.1):
                setting.append(f"output gain {st['output_gain']:g}")
            if st.get("init_scale") not in (None, 1.0):
                setting.append(f"θ from N(0, {st['init_scale']:g}²)")
            if st.get("paired_tests") and st.get("paired_shift") is False:
                setting.append("own re-tests")
            elif st.get("paired_tests") is False:
                setting.append("unpaired")
            terms = fe.get("terms", {})
            alive = next((v for k, v in terms.items() if "healthy" in k or "survive" in k), None)
            alive_s = "—" if alive is None else f"{alive['mean']:.0f}"
            lines.append(
                f"| {task} | {variant} | {', '.join(setting) or '—'} | **{fe['mean']:,.0f} ± {fe['std']:,.0f}** "
                f"| {_moving_term(fe)} | {alive_s} |")
    return "\n".join(lines)


def plot(results, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = results.get("cells", {})
    fig, axes = plt.subplots(1, max(1, len(cells)), figsize=(5 * max(1, len(cells)), 4), squeeze=False)
    for ax, (task, variants) in zip(axes[0], cells.items(), strict=False):
        names = list(variants)
        means = [variants[v]["final_eval"]["mean"] for v in names]
        stds = [variants[v]["final_eval"]["std"] for v in names]
        ax.barh(names, means, xerr=stds, color=["C1" if v == "default" else "C0" for v in names])
        ax.set_title(f"{task}: fresh evaluation, mean ± std over seeds", fontsize=9)
        ax.tick_params(labelsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.ablation", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="reacher")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=None, help="env steps per seed (default: the paper's, envs.SPECS)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="minutes for this call, all cells together")
    ap.add_argument("--cell-minutes", type=float, default=None,
                    help="a screen: each cell's run stops after this many minutes of run time and is recorded "
                         "where it got (its env steps say how far; a seed that keeps falling at once needs "
                         "thousands of generations to spend its budget)")
    ap.add_argument("--runs", default=str(ROOT / "runs" / "ablation"), help="parent of the cells' run folders")
    ap.add_argument("--results", default=None, help="results file (default: results/ablation-<device>.json)")
    ap.add_argument("--extra", default="", help="more CLI options for new ISL cells, e.g. \"--test-overlap\"")
    ap.add_argument("--plan", action="store_true", help="print the cells not yet done and exit")
    ap.add_argument("--table", action="store_true", help="print the markdown table, write the plot, exit")
    ap.add_argument("--readme", default=None,
                    help="with --table: also write the table into this file between its ablation-table markers")
    ap.add_argument("--summary", default=None,
                    help="with --table: write the locomotion cells at full budget and 5 seeds into this file "
                    "between its locomotion markers (README.md)")
    ap.add_argument("--reevaluate", action="store_true",
                    help="redo the final evaluation of finished cells made with an older protocol, then exit")
    args = ap.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    variants = [v for v in args.variants.split(",") if v]
    import envs

    retired = [v for v in variants if v in RETIRED_VARIANTS]
    if retired:
        removed = sorted({k for v in retired for k in retired_used(RETIRED_VARIANTS[v])})
        print(f"ablation: error: {', '.join(retired)} used settings removed since ({', '.join(removed)}): their "
              "cells stay in the results files", file=sys.stderr)
        return 2
    unknown = [v for v in variants if v not in VARIANTS] + [t for t in tasks if t not in envs.SPECS]
    if unknown:
        print(f"ablation: error: unknown task or variant: {', '.join(unknown)}", file=sys.stderr)
        return 2
    if args.results:
        path = Path(args.results)
    else:
        from isl_jax.train import device_slug

        path = RESULTS / f"ablation-{device_slug()}.json"
    runs = Path(args.runs)
    results = load_results(path)
    if args.plan:
        print("\n".join(plan(results, tasks, variants, runs)) or "nothing left")
        return 0
    if args.reevaluate:
        reevaluate(path, tasks, variants, runs, args.seeds)
        return 0
    if args.table:
        text = table(results)
        print(text)
        plot(results, path.with_suffix(".png"))
        if args.readme:
            write_between_markers(Path(args.readme), "ablation-table", text)
        if args.summary:
            write_between_markers(Path(args.summary), "locomotion", locomotion_summary(results))
        return 0
    try:
        return _run_cells(args, tasks, variants, path, runs)
    except CellInterrupted as err:
        print(f"ablation: {err}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run_cells(args, tasks, variants, path, runs) -> int:
    t_end = time.time() + 60 * args.time_limit
    for task in tasks:
        cell_budget = int(args.budget or budget(task))
        for variant in variants:
            if variant in load_results(path).get("cells", {}).get(task, {}):
                continue
            minutes = (t_end - time.time()) / 60
            if minutes < 1:
                print("time limit reached", flush=True)
                return 0
            cut = args.cell_minutes is not None and args.cell_minutes < minutes
            minutes = min(minutes, args.cell_minutes or minutes)
            if VARIANTS[variant].get("algo") == "OpenES":
                record = run_openes_cell(task, cell_budget, args.seeds, runs)
            else:
                record = run_isl_cell(task, variant, cell_budget, args.seeds, runs, minutes, args.extra.split(),
                                      record_cut=cut)
            if record is None:
                print(f"{task}/{variant}: cut by the time limit; resumes next call", flush=True)
                return 0
            record["budget"] = cell_budget
            save_result(path, task, variant, record)
            fe = record["final_eval"]
            print(f"{task}/{variant}: fresh eval {fe['mean']:.2f} +- {fe['std']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
