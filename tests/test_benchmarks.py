"""Smoke test of the Table 1 harness in its quick CPU mode (no timing asserts)."""

import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks import table1  # noqa: E402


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
