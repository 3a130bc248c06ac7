"""The benchmark harnesses' plumbing on the CPU (no timing asserts)."""

import json

import pytest


def test_ablation_table_lists_each_cells_settings_and_goes_into_the_readme(tmp_path):
    from benchmarks import ablation, harness

    settings = {"preset": "default", "param": "fan_in", "hidden_gain": 1.0, "output_gain": 0.1, "init_scale": 1.0,
                "noise": "none", "normalize_obs": True, "common_keys": True, "episodes": 3, "retest": True,
                "archive_size": 5, "learners": "ranked", "imitate_low": -0.1, "imitate_high": 0.1, "clip": 1.5,
                "pop": 20, "split": [10, 6, 4], "hidden": [64, 64], "alpha_max": 0.1, "test_episodes": 5}
    cell = {"algo": "ISL", "settings": settings, "device": "cpu:cpu", "run_seconds": 60.0, "jit_seconds": 30.0,
            "env_steps": [2_000_000, 2_000_500], "archived_best_test_return": [-5.0, -6.0],
            "final_eval": {"mean": -6.25, "std": 0.5, "per_seed_mean": [-5.75, -6.75]}}
    text = ablation.table({"cells": {"reacher": {"some-variant": cell}}})
    row = text.splitlines()[2]
    assert row.startswith(
        "| reacher | some-variant | fan_in (1, 0.1) | none | yes | yes | yes, 5 | ranked | -0.1, 0.1 |"
    )
    # Beyond the columns: what differs from the paper preset's reacher (1 episode, P 10, split 5,3,2).
    assert "| episodes=3, pop=20, split=10,6,4 |" in row and "**-6.25 ± 0.50** (2 seeds)" in row
    assert "| -5.50 | 2.00M | 1.5 | cpu |" in row
    readme = tmp_path / "README.md"
    readme.write_text("before\n<!-- ablation-table -->\nold\n<!-- /ablation-table -->\nafter\n")
    harness.write_between_markers(readme, "ablation-table", text)
    assert readme.read_text() == f"before\n<!-- ablation-table -->\n{text}\n<!-- /ablation-table -->\nafter\n"


def test_the_readmes_locomotion_table_lists_full_budget_cells_with_their_terms():
    from benchmarks import ablation

    st = {"reward_shift": 0.95, "hidden": [], "imitate_low": -0.3, "imitate_high": 0.3, "alpha_max": 1.0,
          "test_episodes": 1, "paired_tests": True, "paired_shift": False}
    terms = {"reward_ctrl": {"mean": -1.0}, "reward_forward": {"mean": 1905.3}, "reward_healthy": {"mean": 980.9}}
    full = {"algo": "ISL", "settings": st, "env_steps": [4_000_100] * 5, "complete": True,
            "final_eval": {"mean": 2885.3, "std": 415.7, "per_seed_mean": [1.0] * 5, "terms": terms}}
    screen = {**full, "env_steps": [1_000_000] * 3, "final_eval": {**full["final_eval"], "per_seed_mean": [1.0] * 3}}
    short = {**full, "env_steps": [4_000_100] * 4 + [2_000_000]}  # one seed short of the budget
    cheetah = {**full, "settings": {"hidden": [], "imitate_high": 0.3, "alpha_max": 2.0},
               "final_eval": {"mean": 3001.0, "std": 10.0, "per_seed_mean": [1.0] * 5,
                              "terms": {"reward_ctrl": {"mean": -200.0}, "reward_run": {"mean": 3201.0}}}}
    # A final selection keeps its steps out of training; where episodes fall it plays fewer than it kept.
    select = {**full, "settings": {**st, "archive_size": 10, "final_select": 20}, "env_steps": [3_850_000] * 5}
    results = {"cells": {"hopper": {"a": full, "b": screen, "c": short, "f": select, "g": {**select, "settings": st}},
                         "halfcheetah": {"d": cheetah}, "reacher": {"e": full}}}
    rows = ablation.locomotion_summary(results).splitlines()[2:]
    assert [r.split(" | ")[1] for r in rows] == ["a", "f", "d"]  # not the screen, the short cells, reacher
    # Beyond the default preset's base, in the record's order (paired tests are the base's).
    assert rows[0] == ("| hopper | a | reward_shift=0.95, hidden=none, imitate_low=-0.3, imitate_high=0.3, "
                       "alpha_max=1, test_episodes=1, paired_shift=False | **2,885 ± 416** | 1905 | 981 |")
    assert rows[2].startswith("| halfcheetah | d |") and rows[2].endswith("| **3,001 ± 10** | 3201 | — |")
    # Each task's best cells by fresh mean, and its default cell, in the order the variants were added.
    many = {name: {**full, "final_eval": {**full["final_eval"], "mean": mean}}
            for name, mean in (("default", 100.0), ("a", 500.0), ("b", 900.0), ("c", 700.0), ("d", 300.0))}
    rows = ablation.locomotion_summary({"cells": {"hopper": many}}, best=2).splitlines()[2:]
    assert [r.split(" | ")[1] for r in rows] == ["default", "b", "c"]
    assert len(ablation.locomotion_summary({"cells": {"hopper": many}}, best=None).splitlines()) == 2 + 5


def test_ur3_table_reads_each_results_files_reward_boxes_and_both_variants(tmp_path, capsys):
    from benchmarks import ur3

    def variant(cubes, shares, grasp):
        return {"cubes_placed": {"mean": cubes, "std": 0.1}, "share_of_episodes": shares,
                "share_of_episodes_with_a_grasp": grasp, "closest_distance_m": {"mean": 0.023}}

    result = {"trained_on": "ur3_pick_place_kinematic", "env_steps": [2_000_000, 2_000_000], "budget": 4_000_000,
              "stopped": "time_limit", "run_seconds": 600.0, "device": "cpu:cpu",
              "settings": {"env_options": {"near1": [0.02] * 3, "near2": [0.02] * 3, "reward": "progress"}},
              "fresh_evaluation": {
                  "ur3_pick_place_kinematic": variant(0.38, {"0": 0.7, "1": 0.25, "2": 0.05, "3": 0.0}, 0.886),
                  "ur3_pick_place": variant(0.0, {"0": 1.0, "1": 0.0, "2": 0.0, "3": 0.0}, 0.202)}}
    paper = {**result, "stopped": "budget", "settings": {}}  # a file of before env_options were recorded
    (tmp_path / "a.json").write_text(json.dumps(result))
    (tmp_path / "b.json").write_text(json.dumps(paper))
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- ur3-study -->\nold\n<!-- /ur3-study -->\ny\n")
    files = [str(tmp_path / "a.json"), str(tmp_path / "b.json")]
    assert ur3.main(["--table", *files, "--readme", str(readme)]) == 0
    rows = capsys.readouterr().out.strip().splitlines()
    assert len(rows) == 4 and all(r.count("|") == rows[0].count("|") for r in rows)
    assert ("| progress | 2 cm | 2.00M of 4M | 2 | **0.38 ± 0.10** | 25.0% / 5.0% / 0.0% | 88.6% | 2.3 cm "
            "| 0.00, 20.2% | 10.0 |") in rows[2]
    assert "| paper | 1 cm | 2.00M | 2 |" in rows[3]  # the env's defaults; a run stopped at its budget
    doc = readme.read_text()
    assert "old" not in doc and doc.startswith("x\n<!-- ur3-study -->\n| trained on") and doc.endswith("y\n")
    assert ur3.main(["--table", str(tmp_path / "missing.json")]) == 2
    assert ur3.main(["--table", *files, "--readme", str(tmp_path / "a.json")]) == 2  # no markers

def test_an_isl_cell_runs_in_process_as_the_cli_runs_it_and_resumes_after_ctrl_c(tmp_path, monkeypatch, capsys):
    """A cell's ISL run goes through the job API in the harness's own process: Ctrl-C during training (SIGINT,
    after the first chunk) checkpoints it, the ablation says so in one line and exits 130 with no cell written;
    the next call resumes it, and the cell's numbers are those of the same run made by the CLI."""
    import os
    import signal

    from benchmarks import ablation
    from isl_jax import job, run

    budget = "20000"
    cli = tmp_path / "cli"
    assert run.main(["--env", "point", "--seeds", "1", "--max-steps", budget, "--quiet", "--out", str(cli)]) == 0
    expected = json.loads(next(cli.glob("point-*/summary.json")).read_text())

    progress = job.Progress.__call__

    def ctrl_c_after_the_first_chunk(self, *args):
        progress(self, *args)
        if self.job.chunk_index == 1:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(job.Progress, "__call__", ctrl_c_after_the_first_chunk)
    results = tmp_path / "r.json"
    args = ["--tasks", "point", "--variants", "default", "--seeds", "1", "--budget", budget,
            "--runs", str(tmp_path / "runs"), "--results", str(results)]
    capsys.readouterr()
    assert ablation.main(args) == 130
    assert capsys.readouterr().err.strip().splitlines() == [
        "ablation: point/default: interrupted; its checkpoint is saved and the next call resumes it"]
    assert not results.exists()
    monkeypatch.undo()
    # A run folder this version cannot resume (here: a newer config.json schema) is one line, exit 2, no traceback.
    (config,) = (tmp_path / "runs" / "point--default").glob("*/config.json")
    saved = config.read_text()
    config.write_text(json.dumps({**json.loads(saved), "schema": 99}))
    assert ablation.main(args) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "ablation: error: config.json of schema 99: this version reads schemas 1 to 3"]
    config.write_text(saved)
    assert ablation.main(args) == 0
    cell = json.loads(results.read_text())["cells"]["point"]["default"]
    # Resumed in its folder from the checkpoint, not run again beside it.
    assert [p.name for p in (tmp_path / "runs" / "point--default").iterdir()] == [cell["run_folder"]]
    assert 1 < cell["generations"][0] == expected["generations"][0]
    assert cell["env_steps"] == expected["env_steps"] and cell["train_seeds"] == [0]
    for k in ("per_seed_mean", "per_seed_std", "terms"):
        assert cell["final_eval"][k] == expected["final_eval"][k]
    assert cell["archived_best_test_return"] == expected["best_test_return"]


def test_the_repository_tracks_results_not_training_state():
    """What the repository keeps of a study is its results files and shipped policies: no checkpoint folder, no
    tarball, no file over 2 MB (run folders stay under the ignored runs/)."""
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists():
        pytest.skip("not a git checkout")
    files = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True, check=True).stdout
    paths = [p for p in files.decode().split("\0") if p]
    assert len(paths) > 100
    assert not [p for p in paths if "/checkpoints/" in p or p.endswith((".tgz", ".tar", ".tar.gz"))]
    assert not [p for p in paths if (root / p).is_file() and (root / p).stat().st_size > 2 * 2**20]


def test_the_ablation_cells_are_data_each_its_bases_settings_then_its_changes(tmp_path):
    """``benchmarks/cells/ablation.json``: a cell's settings are its base's then its own changes, in file order; a
    base listed after its cell, or an id listed twice, is refused; every runnable cell parses as CLI settings."""
    from benchmarks import ablation
    from isl_jax import run
    from isl_jax.sections import section_options

    def write(*cells):
        path = tmp_path / "cells.json"
        path.write_text(json.dumps({"groups": [{"note": "a", "cells": list(cells[:1])},
                                               {"note": "b", "cells": list(cells[1:])}]}))
        return path

    path = write({"id": "a", "changes": {"pop": 20, "clip": 2.0}}, {"id": "b", "base": "a", "changes": {"clip": 3.0}},
                 {"id": "c", "changes": {"clip": 4.0}})
    assert ablation.load_cells(path) == {"a": {"pop": 20, "clip": 2.0}, "b": {"pop": 20, "clip": 3.0},
                                         "c": {"clip": 4.0}}
    assert list(ablation.load_cells(path)) == ["a", "b", "c"]
    with pytest.raises(ValueError, match="names base 'a', not listed before it"):
        ablation.load_cells(write({"id": "b", "base": "a", "changes": {}}, {"id": "a", "changes": {}}))
    with pytest.raises(ValueError, match="cell 'a' is listed twice"):
        ablation.load_cells(write({"id": "a", "changes": {}}, {"id": "a", "changes": {"pop": 4}}))
    cells = ablation.load_cells()
    assert {"default", "recipe", "recipe-fixed"} <= set(ablation.VARIANTS) and set(ablation.VARIANTS) <= set(cells)
    parser = run.build_parser()
    for name, changes in ablation.VARIANTS.items():  # an ISL cell's, as harness.run_isl_cell parses them
        if "algo" in changes:  # an OpenES cell
            continue
        options = section_options(changes)
        # point with whole 1000-step episodes, so that a cell's training horizon (250 steps) fits in one
        settings = run.settings_from_args(vars(parser.parse_args(["--env", "point", "--episode-length", "1000",
                                                                  *options])))
        assert settings.pop == changes.get("pop", settings.pop), name


def test_the_race_keeps_the_returned_policy_by_wall_time_and_scores_it_on_fresh_episodes(tmp_path, monkeypatch,
                                                                                         capsys):
    """ISL's last kept policy is the run's returned one: its 100 fresh episodes give the CLI's final evaluation of
    the same run. ARS's and PPO's points come in order of wall time and steps, with the population each ran; a run
    again replaces its row; a tuning seed's run goes to the screens' file; a bad option is a one-line error."""
    from benchmarks import race, table1
    from isl_jax import run

    cli = tmp_path / "cli"
    assert run.main(["--env", "point", "--seed", "1000", "--seeds", "1", "--max-steps", "20000", "--quiet", "--out",
                     str(cli)]) == 0
    expected = json.loads(next(cli.glob("point-*/summary.json")).read_text())
    out = tmp_path / "race.json"
    common = ["--task", "point", "--seed", "1000", "--every", "0.5", "--results", str(out)]
    monkeypatch.setattr(table1, "ppo_hparams", lambda task: dict(
        num_envs=8, batch_size=8, num_minibatches=2, unroll_length=5, num_updates_per_batch=1, learning_rate=3e-4,
        entropy_cost=1e-2, discounting=0.97, reward_scaling=1.0))
    for args in (["--algo", "ISL", "--", "--max-steps", "20000"], ["--algo", "ARS", "--pop", "4", "--steps", "30000"],
                 ["--algo", "PPO", "--steps", "2000"], ["--algo", "ARS", "--pop", "4", "--steps", "30000"]):
        assert race.main([*common, *args]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["algorithm"] for r in rows] == ["ISL", "PPO", "ARS"]  # the second ARS run replaced the first
    isl, ppo, ars = ({k: r[k] for k in ("population", "curve", "train_seeds")} for r in rows)
    assert isl["curve"][-1][1] == expected["env_steps"][0] and isl["population"] == 10
    assert isl["curve"][-1][2] == pytest.approx(expected["final_eval"]["mean"], rel=1e-5)
    assert ars["population"] == 4 and ars["curve"][-1][1] >= 30000 and ppo["population"] == 8
    assert ppo["curve"][0][1] == 0  # brax's first parameters, before any training
    for r in (isl, ppo, ars):
        walls, steps = [p[0] for p in r["curve"]], [p[1] for p in r["curve"]]
        assert len(walls) >= 2 and walls == sorted(walls) and steps == sorted(set(steps)) and r["train_seeds"] == [1000]
    monkeypatch.setattr(race.harness, "RESULTS", tmp_path)  # a tuning seed's run is a screen's, in its own file
    assert race.main(["--task", "point", "--seed", "3", "--every", "5", "--", "--max-steps", "20000"]) == 0
    (screen,) = tmp_path.glob("race-*.json")
    assert screen.name.startswith("race-screen-") and json.loads(screen.read_text())["rows"][0]["train_seeds"] == [3]
    capsys.readouterr()
    assert race.main([*common[:2], "--every", "0"]) == 2 and race.main([*common[:2], "--algo", "SAC"]) == 2
    assert [line.split(":")[0] for line in capsys.readouterr().err.strip().splitlines()] == ["race", "race"]


def test_throughput_times_an_entrys_generation_beside_the_bare_loop(tmp_path):
    from benchmarks import throughput

    out = tmp_path / "t.json"
    args = ["--tasks", "point", "--repeats", "1", "--results", str(out), "--", "--max-steps", "20000"]
    assert throughput.main(args) == 0 and json.loads(out.read_text())["rows"][0]["trace_summary"] is None
    assert throughput.main(["--trace", str(tmp_path / "tr"), *args]) == 0  # measured again: its row replaced
    (row,) = json.loads(out.read_text())["rows"]
    lines = row["trace_summary"]  # the traced chunk is on the host's python timeline, among its costliest events
    assert any(n.startswith("PjitFunction(jit(chunk") and c >= 1 for t in lines.values() for n, c, _ in t["top"])
    assert all(t["events"] >= 1 and t["span_s"] >= 0 and t["busy_s"] >= 0 for t in lines.values())
    assert all(0 <= t["gap_us"][0] <= t["gap_us"][1] <= t["span_s"] * 1e6 for t in lines.values())  # median, p90
    assert any(t["gap_us"][1] > 0 for t in lines.values())
    assert row["pop"] == 10 and row["episode_length"] == 100 and row["options"] == ["--max-steps", "20000"]
    assert row["generation_s"] * row["generations_per_s"] == pytest.approx(1.0)
    assert row["real_steps_per_s"] > 0 and row["bare_sim_steps_per_s"] > 0 and row["compile_cold_s"] > 0
    assert throughput.main(["--tasks", "nope"]) == 2


def test_the_race_table_gives_each_runs_time_to_a_return_and_its_return_by_a_wall_time(tmp_path, capsys):
    from benchmarks import race

    def row(algo, pop, seed, curve, options=()):
        return {"task": "ant", "algorithm": algo, "population": pop, "seed": seed, "options": list(options),
                "curve": curve}

    rows = [row("ISL", 1026, 1000, [[50, 0, 500.0], [200, 1, 2100.0], [290, 2, 3100.0], [310, 3, 3500.0]], ["--x"]),
            row("ISL", 1026, 1001, [[60, 0, 900.0], [250, 1, 2500.0], [305, 2, 3300.0]], ["--x"]),
            row("PPO", 4096, 1000, [[100, 0, 2000.0], [200, 1, 2900.0]])]
    lines = race.table(rows, "ant").splitlines()
    assert lines[0] == "| ant | P | options | seeds | time to 2,000 | time to 3,000 | return at 300 s |"
    # ISL: 2,000 at 200 and 250 s, 3,000 at 290 and 305; at 300 s the last points by then, 3,100 and 2,500
    assert lines[2] == "| ISL | 1,026 | --x | 2 | 225 s | 298 s | 2,800 ± 424 |"
    assert lines[3] == "| PPO | 4,096 | — | 1 | 100 s | 0 of 1 seeds | 2,900 |"
    results, readme = tmp_path / "race-x.json", tmp_path / "README.md"
    results.write_text(json.dumps({"rows": rows}))
    readme.write_text("a\n<!-- race -->\nold\n<!-- /race -->\nb\n")
    assert race.main(["--table", str(results), "--summary", str(readme)]) == 0
    assert lines[2] in capsys.readouterr().out and (tmp_path / "race-x.png").stat().st_size > 0
    assert readme.read_text() == "a\n<!-- race -->\n" + "\n".join(lines) + "\n<!-- /race -->\nb\n"
    capsys.readouterr()
    assert race.main(["--table", str(tmp_path / "none.json")]) == 2 and race.main(["--table", str(results), "--summary",
                                                                                str(results)]) == 2  # no markers
    assert [line.split(":")[0] for line in capsys.readouterr().err.strip().splitlines()] == ["race", "race"]
