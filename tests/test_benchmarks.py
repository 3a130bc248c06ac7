"""Smoke test of the Table 1 harness in its quick CPU mode (no timing asserts)."""

import json
import math

from benchmarks import table1


def test_table1_quick_mode_writes_results_table_and_curves(tmp_path):
    results = table1.main(["--quick", "--tasks", "reacher", "--algos", "ISL,OpenES", "--out", str(tmp_path)])
    (json_file,) = tmp_path.glob("table1-*-quick.json")
    saved = json.loads(json_file.read_text())
    assert saved == json.loads(json.dumps(results))
    for algo in ("ISL", "OpenES"):
        cell = saved["cells"]["reacher"][algo]
        assert len(cell["seeds"]) == 2
        for seed in cell["seeds"]:
            assert seed["env_steps"] >= 2000
            assert math.isfinite(seed["max_return"]) and seed["max_return"] >= seed["final_return"]
            assert seed["max_return"] < 0  # reacher's reward is a negative distance
    table = (tmp_path / json_file.name.replace(".json", ".md")).read_text()
    assert "| reacher |" in table and "not run" in table and saved["device"] in table
    assert (tmp_path / json_file.name.replace(".json", "-reacher.png")).read_bytes()[:4] == b"\x89PNG"


def test_protocol_runs_the_tasks_and_projects_each_to_its_budget(tmp_path):
    from benchmarks import protocol

    result = protocol.main(
        ["--tasks", "reacher", "--minutes", "0.01", "--seeds", "1", "--mps", "--out", str(tmp_path)]
    )
    (saved,) = [json.loads(p.read_text()) for p in tmp_path.glob("protocol-*.json")]
    assert saved == json.loads(json.dumps(result))
    (row,) = saved["concurrent"]
    assert row["task"] == "reacher" and row["seeds"] == 1 and row["concurrent_tasks"] == 1
    assert row["budget"] == 2_000_000 and row["env_steps_min_seed"] > 0
    assert math.isclose(row["projected_min_to_budget"], row["budget"] / row["real_steps_per_s_per_seed"] / 60)
    assert saved["projected_protocol_min"] == row["projected_min_to_budget"]
    # The floor if every episode ran to its limit: 2M steps / ((10 agents x their episodes + 5
    # tests of the generation's best + 5 re-tests of the archived best) x 50 steps).
    from isl_jax.settings import preset_values

    episodes = preset_values("default", "reacher")["episodes"]
    assert math.isclose(row["generations_full_length"], 2_000_000 / ((10 * episodes + 10) * 50))
    assert math.isclose(row["projected_min_full_length"],
                        row["generations_full_length"] / row["generations_per_s"] / 60)
    assert row["exit_check"] == 50
    # Without the MPS daemon (no GPU here) the MPS group is a recorded failure, not a crash.
    assert "concurrent" in saved["mps"] or "error" in saved["mps"]


def test_memory_plan_grows_with_the_population_and_counts_the_state(tmp_path):
    from benchmarks import memory_plan

    rows = memory_plan.main(
        ["--env", "point", "--pops", "4,64", "--episode-length", "20", "--out", str(tmp_path)]
    )
    (saved,) = [json.loads(p.read_text()) for p in tmp_path.glob("memory-plan-point-*.json")]
    assert saved["rows"] == json.loads(json.dumps(rows))
    small, big = (next(r for r in rows if r["pop"] == p and not r["test_overlap"]) for p in (4, 64))
    for r in (small, big):
        # The state (at least theta: P x D float32) is an argument of the generation.
        assert r["argument_bytes"] >= r["pop"] * r["dim"] * 4
        assert r["isl_program_bytes"] >= r["argument_bytes"] and r["bare_program_bytes"] > 0
        assert r["ask_program_bytes"] >= r["pop"] * r["dim"] * 4  # ask returns the new theta
    for key in ("isl_program_bytes", "bare_program_bytes", "rollout_program_bytes", "ask_program_bytes"):
        assert big[key] > small[key]
    assert {(r["pop"], r["test_overlap"]) for r in rows} == {(4, False), (4, True), (64, False), (64, True)}


def test_protocol_task_processes_keep_the_callers_python_path(tmp_path, monkeypatch):
    from benchmarks import protocol

    seen = {}
    monkeypatch.setenv("PYTHONPATH", "/opt/site-packages")
    monkeypatch.setattr(protocol.subprocess, "Popen", lambda cmd, **kw: seen.update(cmd=cmd, **kw))
    protocol.launch("reacher", 0.1, 2, tmp_path, [], 0.15)
    path = seen["env"]["PYTHONPATH"].split(":")
    assert path == [str(protocol.ROOT), "/opt/site-packages"]
    assert seen["env"]["XLA_PYTHON_CLIENT_MEM_FRACTION"] == "0.150"
    assert seen["cmd"][seen["cmd"].index("--env") + 1] == "reacher"


def test_ablation_table_lists_each_cells_settings_and_goes_into_the_readme(tmp_path):
    from benchmarks import ablation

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
    assert "| 3 episodes, P 20 (10,6,4) |" in row and "**-6.25 ± 0.50** (2 seeds)" in row
    assert "| -5.50 | 2.00M | 1.5 | cpu |" in row
    readme = tmp_path / "README.md"
    readme.write_text("before\n<!-- ablation-table -->\nold\n<!-- /ablation-table -->\nafter\n")
    ablation.write_between_markers(readme, "ablation-table", text)
    assert readme.read_text() == f"before\n<!-- ablation-table -->\n{text}\n<!-- /ablation-table -->\nafter\n"
