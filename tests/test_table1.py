"""The Table 1 harness (benchmarks/table1.py) in its quick CPU mode and its bookkeeping (no timing asserts)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from benchmarks import harness, table1
from benchmarks import seeds as report

R = list(report.REPORT_SEEDS)


def _records(folder: Path, algo: str) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(folder.glob(f"point--{report.slug(algo)}--seed-*.json"))]


def test_table1_quick_seeds_hold_a_fresh_evaluation_and_are_not_run_twice(tmp_path, capsys):
    """The harness's plumbing on point, the pure-JAX task (its compiles take seconds, not minutes)."""
    out = tmp_path / "t1"
    args = ["--quick", "--tasks", "point", "--algos", "ISL,OpenES", "--seeds", "2", "--results", str(out),
            "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    for algo in ("ISL", "OpenES"):
        recs = _records(out, algo)
        assert [r["seed"] for r in recs] == R[:2] and [r["train_seeds"] for r in recs] == [[R[0]], [R[1]]]
        for r in recs:
            ev = r["eval"]
            assert ev["episodes"] == 100 and -100 < ev["mean"] < 0  # point's reward is a negative distance
            assert f"key({r['seed']})" in ev["keys"] and set(ev["terms"]) == {"reward_ctrl", "reward_distance"}
            assert math.isclose(sum(ev["terms"].values()), ev["mean"], rel_tol=1e-4, abs_tol=1e-3)
            assert r["env_steps"] >= 2000 == r["budget"] and r["complete"] and r["curve"]["points"] and r["device"]
    # OpenES (and EA, the same code path) acts with ISL's default policy from its N(0, 1).
    es = _records(out, "OpenES")[0]["settings"]
    assert es["param"] == "fan_in" and es["normalize_obs"] is True and es["init"] == "theta ~ N(0, 1)"
    # Done seeds are kept: a second call runs nothing and the plan is empty.
    before = {p.name: p.read_text() for p in out.iterdir()}
    assert table1.main(args) == 0
    assert {p.name: p.read_text() for p in out.iterdir()} == before
    capsys.readouterr()
    assert table1.main(args + ["--plan"]) == 0
    assert capsys.readouterr().out.strip() == "nothing left"
    assert table1.main([*args[:6], "3", *args[7:], "--plan"]) == 0  # a third seed is left
    left = capsys.readouterr().out.strip().splitlines()
    assert left == [f"point/ISL: seeds {R[2]} at 2,000 steps", f"point/OpenES: seeds {R[2]} at 2,000 steps"]
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- table1 -->\nold\n<!-- /table1 -->\ny\n")
    assert table1.main(args + ["--table", "--readme", str(readme)]) == 0
    text = readme.read_text()
    row = text.split("| point |")[1].split("\n")[0]
    assert "not run" not in row and "(2 seeds)" in row and "[" in row  # the interval
    assert "old" not in text and text.startswith("x\n") and text.endswith("y\n")
    assert (out / "table1-point.png").read_bytes()[:4] == b"\x89PNG"
    assert table1.main(args + ["--table", "--readme", str(tmp_path / "missing.md")]) == 2
    capsys.readouterr()
    assert table1.main(args + ["--table", "--summary", str(readme)]) == 2  # no results markers
    assert capsys.readouterr().err.startswith("table1: error:") and readme.read_text() == text


def test_table1_refuses_a_tuning_seed_in_one_line(tmp_path, capsys):
    base = ["--quick", "--tasks", "point", "--algos", "EA", "--results", str(tmp_path / "t1")]
    for seeds in (["--seed", "0"], ["--seed", "5", "--seeds", "1"], ["--seed", str(R[-1]), "--seeds", "2"]):
        assert table1.main(base + seeds) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("table1: error: seed") and "tuning seed" in err and "\n" not in err
    assert not (tmp_path / "t1").exists()
    # Below the harness: a seed record of a tuning seed is never written.
    rec = {"task": "point", "algo": "EA", "seed": 3, "train_seeds": [3]}
    with pytest.raises(report.TuningSeedError):
        report.save_seed(tmp_path / "t1", rec)
    assert not (tmp_path / "t1").exists()


def test_ablations_and_screens_refuse_a_report_seed(tmp_path):
    path = tmp_path / "ablation.json"
    harness.save_result(path, "point", "v", {"settings": {"seed": 5}, "final_eval": {}})
    assert json.loads(path.read_text())["cells"]["point"]["v"]["train_seeds"] == [5]
    harness.save_result(path, "point", "w", {"settings": {}, "final_eval": {}})  # the CLI's default seed, 0
    assert json.loads(path.read_text())["cells"]["point"]["w"]["train_seeds"] == [0]
    with pytest.raises(ValueError, match="report seed"):
        harness.save_result(path, "point", "x", {"settings": {"seed": R[0]}, "final_eval": {}})
    assert "x" not in json.loads(path.read_text())["cells"]["point"]


def test_the_committed_results_keep_the_two_seed_sets_apart():
    """Every cell of every ablation, screen or earlier table file lists its train_seeds, none of them a report
    seed; every Table 1 seed record is a report seed's, in its device's folder."""
    results = table1.RESULTS
    tuning = set()
    for path in sorted(results.glob("*.json")):
        data = json.loads(path.read_text())
        if not isinstance(data, dict) or "cells" not in data:
            continue
        for task, cells in data["cells"].items():
            for name, cell in cells.items():
                assert cell.get("train_seeds"), f"{path.name}: {task}/{name} lists no train_seeds"
                tuning.update(cell["train_seeds"])
    assert tuning and not tuning & set(R)
    records = report.load_seeds(results / "table1")
    assert records
    for rec in records:
        assert rec["train_seeds"] == [rec["seed"]] and rec["seed"] in R
    assert not {s for r in records for s in r["train_seeds"]} & tuning
    for path in results.glob("race-*.json"):  # the race's report seeds; its screens' tuning seeds
        rows = json.loads(path.read_text())["rows"]
        assert all(report.is_report(r["seed"]) != path.name.startswith("race-screen-") for r in rows), path.name


def test_a_report_seed_gives_the_same_numbers_whatever_runs_beside_it(tmp_path):
    """Seed s trains from key(s) and is evaluated from eval_keys(s, 1): vmapped beside another seed or alone,
    its record's numbers are the same (so a cell's seeds may run in one process or in five)."""
    both = table1.run_population("point", "EA", 2000, R[:2], tmp_path / "a", 1e9, True)
    alone = table1.run_population("point", "EA", 2000, R[1:2], tmp_path / "b", 1e9, True)
    assert both[1]["seed"] == alone[0]["seed"] == R[1]
    np.testing.assert_allclose(both[1]["eval"]["mean"], alone[0]["eval"]["mean"], rtol=1e-5)
    assert both[0]["eval"]["mean"] != both[1]["eval"]["mean"]


def _rec(algo, seed, mean, task="reacher", steps=2_000_000, **kw):
    return {"task": task, "algo": algo, "seed": seed, "train_seeds": [seed], "budget": 2_000_000,
            "env_steps": steps, "complete": True, "wall_seconds": 60.0, "device": "cpu:cpu",
            "eval": {"episodes": 100, "mean": mean, "std": 1.0, "length": 50.0,
                     "terms": {"reward_a": mean - 1, "reward_b": 1.0}, "keys": f"key({seed})"},
            "paper_max_test_return": mean, "settings": kw.pop("settings", {}),
            "curve": {"kind": "k", "points": [[0, mean - 1], [steps, mean]]}, **kw}


def test_a_cell_has_the_sample_std_the_interval_and_welchs_test():
    recs = [_rec("PPO", s, m) for s, m in zip(R, [1.0, 2.0, 3.0, 4.0, 5.0], strict=True)]
    cell = table1.cell_of(recs)
    fe = cell["final_eval"]
    assert fe["mean"] == 3.0 and math.isclose(fe["std"], math.sqrt(2.5))  # ddof 1
    half = 2.7764451 * math.sqrt(2.5) / math.sqrt(5)  # t(0.975, 4)
    np.testing.assert_allclose(fe["ci95"], [3.0 - half, 3.0 + half], rtol=1e-6)
    assert fe["terms"]["reward_a"]["mean"] == 2.0 and fe["length"]["mean"] == 50.0
    assert cell["train_seeds"] == R and table1.full(cell)
    # Welch's test: equal samples p = 1; far apart p < 0.05; scipy's value for a textbook pair.
    assert table1.welch([1, 2, 3], [1, 2, 3]) == 1.0 and table1.welch([1, 2, 3], [10, 11, 12.5]) < 0.05
    # By hand: t = (2.5 - 6) / sqrt(1.667 / 4 + 10 / 5) = -2.251 on Welch-Satterthwaite's 5.52 degrees of
    # freedom (the pooled test's 7 would give 0.059).
    assert math.isclose(table1.welch([1, 2, 3, 4], [2, 4, 6, 8, 10]), 0.0691, abs_tol=5e-4)
    # Bold only where a column is above every other by the test.
    far = {"PPO": cell, "SAC": table1.cell_of([_rec("SAC", s, 100.0 + s % 2) for s in R])}
    close = {"PPO": cell, "SAC": table1.cell_of([_rec("SAC", s, 3.0 + s % 2) for s in R])}
    assert table1.significantly_best(far) == "SAC" and table1.significantly_best(close) is None
    text = table1.markdown({"cells": {"reacher": far}}, ["reacher"], ["PPO", "SAC"])
    assert "**100.4 ± 0.5**" in text and "**3.0" not in text


def test_an_isl_cells_final_selection_reserve_is_not_counted_as_steps_it_is_due():
    """An ISL column with a final selection keeps archive x episodes x episode limit steps out of training for it;
    a selection whose episodes end early spends less, and the cell is still at its budget."""
    reserve = table1._column_settings("walker2d", "ISL (recipe)").final_select_steps()
    assert reserve == 10 * 20 * 1000
    assert table1.steps_due("ISL (recipe)", "walker2d", 4_000_000) == 4_000_000 - reserve
    assert table1.steps_due("ARS+", "walker2d", 4_000_000) == 4_000_000 - reserve  # ARS+ selects as the recipe
    assert table1.steps_due("ISL (paper)", "walker2d", 4_000_000) == 4_000_000  # no selection
    assert table1.steps_due("ARS", "walker2d", 4_000_000) == 4_000_000


def test_readmes_summary_has_a_row_per_task_and_isl_column_against_the_best_other():
    """README's results table: each task's entry and the recipe, one row each (a column not run says so), with its
    cell, its reward terms and Welch's test against the best column outside the ISL family."""
    recipe = table1.cell_of([_rec("ISL (recipe)", s, 3.0 + s % 2) for s in R])
    cells = {"ISL (recipe)": recipe, "PPO": table1.cell_of([_rec("PPO", s, 100.0 + s % 2) for s in R]),
             "SAC": table1.cell_of([_rec("SAC", s, 1.0) for s in R])}
    text = table1.summary({"cells": {"reacher": cells}}, ["reacher"], quick=True)
    rows = text.splitlines()[2:]
    assert rows[0] == "| reacher | ISL | not run yet | — | — | — | — | — |"
    assert rows[1].startswith("| reacher | ISL (recipe) | 3.4 ± 0.5 [") and "| PPO 100.4 | 0.000 | — | — |" in rows[1]
    assert "a 2, b 1; 50 steps" in rows[1] and len(rows) == 2 and "ISL's own parts" not in text
    # Beside ARS+ (ARS with the recipe's extras), complete cells both: the sentence below says what the parts add.
    for plus, said in ((3.0, "On reacher, ISL's own parts add nothing measurable"),  # level: p >= 0.05
                       (5.0, "On reacher, ISL's own parts add nothing measurable"),  # ARS+ ahead
                       (1.0, "On reacher, the recipe is above ARS+ (Welch p < 0.05)")):
        cells["ARS+"] = table1.cell_of([_rec("ARS+", s, plus + s % 2) for s in R])
        text = table1.summary({"cells": {"reacher": cells}}, ["reacher"], quick=True)
        assert said in text and text.count("On reacher") == 1
        assert f"| {table1._cell_text(cells['ARS+'], False)} |" in text.splitlines()[3]


def test_a_cell_short_of_its_budget_or_seeds_says_so():
    short = table1.cell_of([_rec("SAC", s, 1.0, steps=500_000) for s in R[:3]])
    assert not table1.full(short)
    row = table1.markdown({"cells": {"reacher": {"SAC": short}}}, ["reacher"], ["SAC"]).splitlines()[2]
    assert "3 seeds" in row and "0.50M of 2M steps" in row
    # PPO is due what brax's schedule fits into the budget (whole training steps), no more.
    due = table1.steps_due("PPO", "reacher", 2_000_000)
    assert due == table1.ppo_schedule(2_000_000, table1.PPO_HPARAMS["reacher"])[0] < 2_000_000
    assert table1.full(table1.cell_of([_rec("PPO", s, 1.0, steps=due) for s in R]))
    assert not table1.full(table1.cell_of([_rec("SAC", s, 1.0, steps=due) for s in R]))


def test_a_cell_takes_only_report_seeds_and_each_columns_current_settings():
    wanted = {k: list(v) if isinstance(v, tuple) else v for k, v in _wanted_settings("hopper", "ISL").items()}
    isl = [_rec("ISL", s, 1.0, task="hopper", settings={**wanted, "seed": s}) for s in R]
    # Before paired tests a record's settings did not list them: such a record ran without them.
    before = _rec("ISL (paper)", R[0], 1.0, task="hopper",
                  settings={k: v for k, v in wanted.items() if k != "paired_tests"})
    tuning = _rec("PPO", 0, 9.0, task="hopper")
    cells = table1.assemble([*isl, before, tuning, _rec("PPO", R[0], 2.0, task="hopper")])["cells"]["hopper"]
    assert set(cells) == {"ISL", "PPO"} and cells["PPO"]["train_seeds"] == [R[0]]
    assert cells["ISL"]["train_seeds"] == R
    # EA and OpenES act with the policy ISL's default has: a record of another one is not current.
    ran = {"param": "fan_in", "output_gain": 0.1, "normalize_obs": True, "common_keys": True, "hidden": [64, 64],
           "reward_shift": 0.0, "clock": [], "symmetry": "none"}
    assert table1.pop_policy("hopper")["hidden"] == [] and table1.pop_policy("hopper")["reward_shift"] == 0.95
    assert not table1.assemble([_rec("EA", R[0], 1.0, task="hopper", settings=ran)])["cells"]
    assert table1.assemble([_rec("EA", R[0], 1.0, task="hopper", settings=table1.pop_policy("hopper"))])["cells"]
    assert table1.assemble([_rec("EA", R[0], 1.0, task="reacher", settings=ran)])["cells"]  # reacher's is that one
    unlisted = {k: v for k, v in ran.items() if k != "reward_shift"}  # a record must list what it ran
    assert not table1.assemble([_rec("EA", R[0], 1.0, task="reacher", settings=unlisted)])["cells"]
    # Ant's controller has a clock; ARS, with its own policy of the task's observation alone, plays without it.
    assert table1.pop_policy("ant")["clock"] == [10] and table1._pop_settings_today("ant", "ARS", False).clock == ()
    # ARS as ARS runs: each rollout from its own start state; a record of the shared-start variant is another one.
    assert not table1.assemble([_rec("ARS", R[0], 1.0, settings={"common_keys": True})])["cells"]
    assert table1.assemble([_rec("ARS", R[0], 1.0, settings={"common_keys": False})])["cells"]


def test_ars_rollouts_each_start_from_a_state_of_their_own():
    from isl_jax import rollout

    cfg = rollout.RolloutConfig(episode_length=50, common_keys=True)
    ars = table1.ars_rollout(cfg, table1.ars_hparams("hopper"))
    assert ars.common_keys is False
    import jax

    keys = rollout.agent_keys(jax.random.key(0), 4, ars)
    assert len({tuple(np.asarray(jax.random.key_data(k)).tolist()) for k in keys}) == 4


def test_rows_are_named_for_what_ran():
    """A column is called ISL only where the group follows its best performer; an entry moving a centre by its
    pairs' estimate is named so, with the share of the population each part controls."""
    assert table1.entry_label("hopper") == "ISL"
    label = table1.entry_label("walker2d")
    assert label.startswith("ISL + ARS update (80 of 82 agents antithetic pairs")
    assert "1 learning, 1 self-study" in label
    assert table1.entry_label("hopper", "ISL (paper)") == "ISL (paper)"
    assert table1.entry_label("ant", "ISL (recipe)") == ("ISL (recipe) + ARS update (80 of 82 agents antithetic pairs "
                                                         "about a centre moved by their estimate; 1 learning, "
                                                         "1 self-study)")


def test_the_recipes_controls_take_out_its_isl_agents_or_its_selection_and_nothing_else():
    recipe = table1._column_settings("hopper", "ISL (recipe)")
    pairs = table1._column_settings("hopper", "recipe (pairs only)")
    plain = table1._column_settings("hopper", "recipe (no selection)")
    assert pairs.split == (0, 82, 0) and pairs.pop == recipe.pop and pairs.centre_step == recipe.centre_step
    assert (plain.final_select, plain.archive_size) == (0, 1) and recipe.final_select > 0
    for control, changed in ((pairs, {"split"}), (plain, {"final_select", "archive_size"})):
        assert {k for k in harness.RECORDED_SETTINGS if getattr(control, k) != getattr(recipe, k)} == changed
    assert table1.entry_label("hopper", "recipe (pairs only)").endswith("(82 of 82 agents antithetic pairs about a "
                                                                       "centre moved by their estimate; 0 learning, "
                                                                       "0 self-study)")
    assert table1.steps_due("recipe (no selection)", "hopper", 4_000_000) == 4_000_000  # nothing kept for selection
    # A control is of the ISL family: the recipe is tested against the best column outside it.
    cells = {"recipe (pairs only)": {"final_eval": {"mean": 9.0}}, "ARS": {"final_eval": {"mean": 1.0}}}
    assert table1.best_other(cells, "ISL (recipe)") == "ARS"


def _wanted_settings(task: str, algo: str) -> dict:
    """The settings an ablation record lists (``harness.record``), as the column runs them."""
    resolved = table1._column_settings(task, algo)
    return {k: getattr(resolved, k) for k in harness.RECORDED_SETTINGS}


def test_table1_refuses_unknown_names(capsys):
    assert table1.main(["--algos", "ISL,A2C"]) == 2
    assert "A2C" in capsys.readouterr().err


def test_the_cells_file_names_a_runner_for_every_column_and_the_papers_table_for_every_task():
    """benchmarks/cells/table1.json is the table's data: each column runs as an ISL column, a population
    strategy or a gradient trainer; every task has ARS settings and the paper's row; the ISL columns' settings
    are the CLI's."""
    from isl_jax.run import build_parser, settings_from_args
    from isl_jax.sections import section_options

    runners = set(table1.ISL_COLUMNS) | set(table1.POPULATION_ALGOS) | {"PPO", "SAC", "DDPG"}
    assert set(table1.ALGOS) == runners and len(table1.ALGOS) == len(set(table1.ALGOS))
    assert set(table1.PAPER_ALGOS) <= set(table1.ALGOS) and table1.ARS_PLUS_OF in table1.ISL_COLUMNS
    for task in table1.TASKS:
        assert set(table1.PAPER_MAXIMUM[task]) == set(table1.PAPER_ALGOS)
        assert set(table1.ars_hparams(task)) == {"number_of_directions", "top_directions", "step_size",
                                                 "exploration_noise_std", "reward_shift"}
    for algo in table1.ISL_COLUMNS:
        options = ["--env", "hopper", *section_options(table1.isl_column("hopper", algo))]
        settings_from_args(vars(build_parser().parse_args(options)))  # raises on a setting the CLI does not know


def test_ppo_schedule_keeps_brax_ppo_within_the_budget():
    """brax's PPO runs at least (num_evals - 1) training steps: the schedule fits them in."""
    hp = table1.PPO_HPARAMS["reacher"]
    s = hp["batch_size"] * hp["unroll_length"] * hp["num_minibatches"]  # 409,600
    assert table1.ppo_schedule(2_000_000, hp) == (4 * s, 5)  # 4 training steps, one per epoch
    for budget in (s, 2 * s + 1, 2_000_000, 6_000_000, 50 * s + 5, 10**9):
        steps, evals = table1.ppo_schedule(budget, hp)
        epochs = evals - 1
        assert 2 <= evals <= 20 and steps % (epochs * s) == 0  # brax's ceil() adds nothing
        assert budget - s < steps <= budget or budget < 20 * s and steps > budget - epochs * s
    assert table1.ppo_schedule(100, hp) == (s, 2)  # below one training step: one


def test_table1_gradient_seed_runs_within_its_budget(tmp_path):
    out = tmp_path / "t1"
    args = ["--quick", "--tasks", "point", "--algos", "PPO", "--seeds", "2", "--results", str(out),
            "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    recs = _records(out, "PPO")
    assert [r["seed"] for r in recs] == R[:2] and all(r["eval"]["episodes"] == 100 for r in recs)
    assert recs[0]["settings"]["library"] == "brax.training" and recs[0]["eval"]["mean"] != recs[1]["eval"]["mean"]
    assert all(0 < r["env_steps"] <= 2000 for r in recs)
    assert set(recs[0]["eval"]["terms"]) == {"reward_ctrl", "reward_distance"}


def test_ddpg_seeds_in_one_program_train_as_their_own_runs():
    """DDPG's seeds side by side in one program (vmapped, as Table 1 runs them on a GPU): each lane is its seed's
    own run (its first evaluation, before float differences of the batched matmuls grow, the single-seed run's),
    with a record of its own that names the program's seeds."""
    import dataclasses

    import envs
    from benchmarks.baselines import ddpg

    recs = table1.run_gradient_seeds("point", "DDPG", 2000, R[:2], True, 50)
    assert [r["seed"] for r in recs] == R[:2] and all(r["eval"]["episodes"] == 100 for r in recs)
    assert all(r["seeds_together"] == R[:2] and r["eval"]["keys"] == table1.eval_seed_note(r["seed"])
               for r in recs)  # each seed its own evaluation keys
    first = [r["curve"]["points"][0] for r in recs]
    assert first[0][1] != first[1][1] and recs[0]["eval"]["mean"] != recs[1]["eval"]["mean"]
    cfg = dataclasses.replace(ddpg.DDPGConfig(), num_envs=8, updates_per_iteration=1, batch_size=32, warmup_steps=200)
    alone = []
    ddpg.train(envs.make("point"), 2000, 50, R[1], cfg, num_evals=6, eval_episodes=table1.CURVE_EPISODES,
               progress_fn=lambda step, m: alone.append([step, m["eval/episode_reward"]]))
    assert first[1][0] == alone[0][0] and first[1][1] == pytest.approx(alone[0][1], rel=1e-4)


def test_ars_is_v2t_with_the_papers_settings_and_its_column_runs_seeds_at_once(tmp_path):
    import jax
    import jax.numpy as jnp

    assert table1.ARS_HPARAMS["hopper"] == dict(number_of_directions=8, top_directions=4, step_size=0.01,
                                                exploration_noise_std=0.025, reward_shift=1.0)
    # A task the ARS paper leaves out: hopper's directions, step and noise, and ARS's shift rule, the alive bonus.
    assert table1.ars_hparams("humanoid") == {**table1.ARS_HPARAMS["hopper"], "reward_shift": 5.0}
    assert table1.ars_hparams("point")["reward_shift"] == 0.0
    # Every task's top-b count survives evosax's int(ratio * 2N // 2).
    for task, hp in table1.ARS_HPARAMS.items():
        assert table1.ars_strategy(hp, jnp.zeros(3)).num_elites == hp["top_directions"], task
    # One update by hand: theta += alpha / (b sigma_R) sum over the b best directions (r+ - r-) delta.
    hp = dict(number_of_directions=3, top_directions=2, step_size=0.5, exploration_noise_std=0.1, reward_shift=0.0)
    es = table1.ars_strategy(hp, jnp.zeros(2))
    state = es.init(jax.random.key(0), jnp.zeros(2), es.default_params)
    x, state = es.ask(jax.random.key(1), state, es.default_params)
    delta = np.asarray((x[:3] - 0.0) / 0.1)
    r_plus, r_minus = np.array([1.0, 5.0, 2.0]), np.array([0.0, 1.0, 4.0])  # best by max(r+, r-): 1 and 2
    state, _ = es.tell(jax.random.key(2), x, -jnp.asarray(np.r_[r_plus, r_minus]), state, es.default_params)
    top = [1, 2]
    sigma = np.r_[r_plus[top], r_minus[top]].std()
    want = 0.5 / (2 * sigma) * ((r_plus[top] - r_minus[top])[:, None] * delta[top]).sum(0)
    np.testing.assert_allclose(np.asarray(state.mean), want, rtol=1e-5)
    # The column: evosax's ARS over vmapped seeds in the population harness, fresh evaluation with terms.
    out = tmp_path / "t1"
    args = ["--quick", "--tasks", "point", "--algos", "ARS", "--seeds", "2", "--results", str(out),
            "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    cell = table1.cell_of(_records(out, "ARS"))
    fe = cell["final_eval"]
    assert cell["complete"] and len(fe["per_seed_mean"]) == 2 and fe["episodes"] == 100
    assert all(n >= 2000 for n in cell["env_steps"])
    s = cell["settings"]
    assert s["library"] == "evosax" and s["strategy"] == "ARS" and s["hidden"] == [] and s["normalize_obs"] is True
    assert s["param"] == "plain" and s["output_gain"] == 1.0  # theta is the weight matrix
    hp = s["hyperparameters"]
    assert s["pop"] == 4 and (hp["number_of_directions"], hp["top_directions"]) == (2, 1) and s["common_keys"] is False
    # The reward terms of the fresh evaluation sum to its return.
    total = sum(np.asarray(t["per_seed_mean"]) for t in fe["terms"].values())
    np.testing.assert_allclose(total, fe["per_seed_mean"], rtol=1e-4, atol=1e-3)


def test_table1_population_cells_act_without_normalisation_where_the_default_has_none(tmp_path, monkeypatch):
    """Swimmer's default preset is the paper's reading (no observation normalisation): EA and
    OpenES act with that policy definition too (on point here, its preset changed to match)."""
    from isl_jax import presets

    monkeypatch.setitem(presets.ENV_PRESETS["default"], "point", {"normalize_obs": False})
    out = tmp_path / "t1"
    assert table1.main(["--quick", "--tasks", "point", "--algos", "EA", "--seeds", "1", "--results", str(out),
                        "--runs", str(tmp_path / "runs")]) == 0
    (rec,) = _records(out, "EA")
    assert rec["settings"]["normalize_obs"] is False and rec["complete"]
    assert rec["eval"]["episodes"] == 100 and -100 < rec["eval"]["mean"] < 0


def _spy_steps_played(monkeypatch) -> list:
    """Every population fitness call's steps played per seed (a list of lists, filled as they run)."""
    import jax
    import jax.numpy as jnp

    from isl_jax import rollout

    played = []
    real = rollout.fitness_fn

    def spying(env, cfg):
        fit = real(env, cfg)

        def spy(key, x, **kw):
            out = fit(key, x, **kw)
            jax.debug.callback(lambda s: played.append(np.asarray(s).reshape(-1).tolist()), jnp.sum(out[1]))
            return out

        return spy

    monkeypatch.setattr(rollout, "fitness_fn", spying)
    return played


def test_a_population_cells_seed_past_its_budget_plays_no_episode_and_leaves_the_others_unchanged(monkeypatch):
    """Seeds run vmapped: one that has spent its budget plays nothing (the early exit then waits only
    for the others' episodes), keeps its state, and the other seed's numbers are what they were."""
    import jax
    import jax.numpy as jnp

    played = _spy_steps_played(monkeypatch)
    budget = 10**6
    _, _, _, init, gen, _, _, _ = table1._pop_setup("point", "ARS", budget, 2, True)
    step = jax.jit(jax.vmap(lambda c: gen(c, None)[0]))
    carry = step(jax.vmap(init)(jax.vmap(lambda i: jax.random.fold_in(jax.random.key(0), i))(jnp.arange(2))))
    both = step(carry)
    spent = dict(carry, steps=carry["steps"].at[0].set(budget))
    played.clear()
    one = step(spent)
    jax.effects_barrier()
    steps = sum(played, [])
    assert min(steps) == 0 < max(steps)  # seed 0 played no step, seed 1 did
    for before, after, full in zip(jax.tree.leaves(spent), jax.tree.leaves(one), jax.tree.leaves(both), strict=True):
        np.testing.assert_array_equal(np.asarray(after[0]), np.asarray(before[0]))
        np.testing.assert_array_equal(np.asarray(after[1]), np.asarray(full[1]))


def test_a_population_cell_runs_the_seeds_short_of_the_budget_alone_and_keeps_the_others(tmp_path, monkeypatch):
    """Resumed with seed 0 done and seed 1 sent back to step 0: seed 1 runs on, in a batch of one
    (seed 0 is not in it, not even as a seed that plays nothing), to the budget; seed 0's state is
    what it was."""
    import pickle

    import jax

    budget = 2000
    assert table1.run_population("point", "ARS", budget, R[:2], tmp_path, 1e9, True) is not None
    ckpt = tmp_path / f"point--ARS--{R[0]}-{R[1]}" / "carry.pkl"
    saved = pickle.loads(ckpt.read_bytes())
    _, _, _, init, _, _, _, _ = table1._pop_setup("point", "ARS", budget, 2, True)
    names = [jax.tree_util.keystr(p) for p, _ in jax.tree_util.tree_flatten_with_path(init(jax.random.key(0)))[0]]
    steps = names.index("['steps']")
    saved["leaves"][steps][1] = 0
    ckpt.write_bytes(pickle.dumps(saved))
    played = _spy_steps_played(monkeypatch)
    recs = table1.run_population("point", "ARS", budget, R[:2], tmp_path, 1e9, True)
    assert all(r["complete"] for r in recs)
    assert recs[0]["env_steps"] == saved["leaves"][steps][0] and recs[1]["env_steps"] >= budget
    jax.effects_barrier()
    assert played and min(sum(played, [])) > 0
    after = pickle.loads(ckpt.read_bytes())["leaves"]
    for i, (old, new) in enumerate(zip(saved["leaves"], after, strict=True)):
        np.testing.assert_array_equal(new[0], old[0])
        if names[i] in ("['es'].mean", "['key']"):
            assert not np.array_equal(new[1], old[1])  # seed 1 went on learning


def test_a_population_cell_saved_with_another_policy_starts_again(tmp_path):
    """A cell's state from before its policy definition changed (ISL's default moved on) is not resumed:
    the cell starts from scratch, as a fresh run would."""
    import pickle

    budget = 2000
    fresh = table1.run_population("point", "ARS", budget, R[:2], tmp_path / "fresh", 1e9, True)
    assert table1.run_population("point", "ARS", budget, R[:2], tmp_path, 1e9, True) is not None
    ckpt = tmp_path / f"point--ARS--{R[0]}-{R[1]}" / "carry.pkl"
    saved = pickle.loads(ckpt.read_bytes())
    ckpt.write_bytes(pickle.dumps({**saved, "policy": {**saved["policy"], "hidden": [7]},
                                   "leaves": [x * 0 + 1e3 for x in saved["leaves"]]}))
    again = table1.run_population("point", "ARS", budget, R[:2], tmp_path, 1e9, True)
    assert [r["eval"]["mean"] for r in again] == [r["eval"]["mean"] for r in fresh]


def test_ars_plays_whole_episodes_and_ea_plays_isls_horizon(monkeypatch):
    """ARS keeps its own protocol (whole episodes) whatever ISL's training horizon; EA and OpenES act
    with ISL's rollout, its training horizon included."""
    import jax
    import jax.numpy as jnp

    from isl_jax import rollout
    from isl_jax.settings import Settings

    cut = rollout.RolloutConfig(episode_length=50, train_horizon=20)
    ars = table1.ars_rollout(cut, table1.ars_hparams("point", True))
    assert (ars.train_horizon, ars.horizon, ars.hidden) == (0, 50, ())
    real = Settings.rollout_config
    monkeypatch.setattr(Settings, "rollout_config", lambda self, **kw: real(self, **kw).replace(train_horizon=20))
    budget = 10**6
    _, rcfg, _, init, gen, _, _, pop = table1._pop_setup("point", "EA", budget, 1, True)
    step = jax.jit(jax.vmap(lambda c: gen(c, None)[0]))
    carry = jax.vmap(init)(jax.random.key(0)[None])
    # Small weights: every agent stays in the square, so each episode runs to its horizon.
    carry = dict(carry, es=carry["es"].replace(population=0.01 * carry["es"].population))
    for progress in (0.0, 0.5):
        start = dict(carry, steps=jnp.full((1,), int(progress * budget), jnp.int32))
        after = step(start)
        assert int(after["steps"][0] - start["steps"][0]) == pop * 20


def test_ars_plus_is_ars_with_the_extras_of_the_recipe(tmp_path, monkeypatch):
    """ARS+ (issue T's control): ARS's policy and settings with the extras of the recipe (here: its entry for point):
    clock, shift, training horizon, a start state per antithetic pair and its final selection, whose episodes count
    against the budget."""
    import jax

    from isl_jax import presets, rollout

    entry = {"clock": (10,), "reward_shift": 0.5, "train_horizon": 30, "centre_step": 1.0, "pop": 10,
             "split": (1, 8, 1), "pair_starts": True, "final_select": 2, "archive_size": 3}
    monkeypatch.setitem(presets.ENV_PRESETS["recipe"], "point", entry)
    env, rcfg, policy, *_, pop = table1._pop_setup("point", "ARS+", 2000, 1, True)
    assert pop == 4 and rcfg.reward_shift == 0.5 and rcfg.train_horizon == 30 and rcfg.hidden == ()
    plain = table1._pop_setup("point", "ARS", 2000, 1, True)[0]
    assert policy.observation_size == env.observation_size == plain.observation_size + 2  # the clock's sin, cos
    keys = np.asarray(jax.random.key_data(rollout.agent_keys(jax.random.key(0), 4, rcfg)))
    assert (keys[0] == keys[2]).all() and (keys[1] == keys[3]).all() and not (keys[0] == keys[1]).all()
    reserve = table1.selection_reserve("point", "ARS+", 2000, True)
    assert reserve == 3 * 2 * 50  # candidates x episodes x the quick episode length
    out = tmp_path / "t1"
    assert table1.main(["--quick", "--tasks", "point", "--algos", "ARS+", "--seeds", "1", "--results", str(out),
                        "--runs", str(tmp_path / "runs")]) == 0
    (rec,) = _records(out, "ARS+")
    extras = rec["settings"]["extras"]
    assert extras["clock"] == [10] and extras["pair_starts"] is True and extras["final_select"] == 2
    sel = rec["final_select"]
    assert len(sel["means"]) == 3 and sel["picked"] == int(np.argmax(sel["means"]))
    assert rec["env_steps"] >= 2000 - reserve + 300 - 50 and rec["complete"]  # training, then 300 selection steps
    assert table1.assemble([rec], quick=True)["cells"]  # current with today's entry
    monkeypatch.setitem(presets.ENV_PRESETS["recipe"], "point", {**entry, "final_select": 3})
    assert not table1.assemble([rec], quick=True)["cells"]  # the entry moved on: run again


def test_a_record_lists_what_its_run_computes_and_a_changed_solver_is_another_run():
    recorded = set(harness.RECORDED_SETTINGS)
    assert {"solver_preset", "episode_length", "final_episodes", "centre_step", "pop", "symmetry"} <= recorded
    assert not {"out", "time_limit", "quiet", "chunk", "exit_check", "unroll", "checkpoint_every"} & recorded
    wanted = {"settings": _wanted_settings("hopper", "ISL (recipe)")}
    assert table1.ran_column_settings("hopper", "ISL (recipe)", wanted)
    brax = {"settings": {**wanted["settings"], "solver_preset": "brax"}}
    assert not table1.ran_column_settings("hopper", "ISL (recipe)", brax)


def test_a_seed_record_names_the_xla_gpu_flags_it_ran_under(monkeypatch):
    def rec():
        return table1.seed_record("hopper", "SAC", 1000, 10, 10, 1.0, "gpu:x", {}, [[0, 1.0]], "k", "n", {})

    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=false")
    assert "xla_gpu_flags" not in rec()  # the package's own CPU flag is not a choice of the run's
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=false --xla_gpu_enable_command_buffer=+WHILE")
    assert rec()["xla_gpu_flags"] == ["--xla_gpu_enable_command_buffer=+WHILE"]
