"""The CLI, continued (a file of its own so the two test workers share the CLI runs): the paper
preset's numbers, several devices, and a damaged checkpoint."""

import json
import os

import numpy as np
import pytest
from test_cli import BASE, STEPS, cli, comparable, only_run

# The paper preset's reference numbers are reacher's (physics, not plumbing).
REACHER = ["--env", "reacher", "--pop", "10", "--chunk", "1", "--quiet", "--seed", "3"]


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The same uninterrupted reference run as test_cli's (the compilation cache serves it)."""
    out = tmp_path_factory.mktemp("straight")
    cli(*BASE, "--max-steps", STEPS, "--checkpoint-every", "1", "--out", str(out))
    return only_run(out)


# Generation by generation (gen best, mean fitness, test return) of the same command at commit
# 29dd274, before the paper's choices became options: ``--preset paper`` reproduces them. XLA's
# CPU code (vector width, fused multiply-adds) follows the host's instruction set, and a reacher
# episode is chaotic enough that one return of generation 1 differs between an AVX-512 and an
# AVX2 host (-95.70 vs -96.60), so both the reference and the test pin XLA to AVX2, which every
# x86-64 CI host has.
PINNED_ISA = "--xla_cpu_max_isa=AVX2"
PAPER_REFERENCE = [
    (-95.58879089355469, -101.79166412353516, -94.56073760986328),
    (-96.60218811035156, -101.44086456298828, -100.7707748413086),
    (-95.07633972167969, -103.7284927368164, -96.83153533935547),
    (-100.00501251220703, -103.32475280761719, -104.537353515625),
    (-100.67359161376953, -104.3339614868164, -100.10384368896484),
    (-95.29723358154297, -100.79586029052734, -101.3668441772461),
    (-91.84031677246094, -101.24691009521484, -101.98135375976562),
    (-98.29110717773438, -103.28629302978516, -102.52178955078125),
]


@pytest.fixture(scope="module")
def paper_reacher(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_reacher")
    env = {**os.environ, "XLA_FLAGS": f"{os.environ.get('XLA_FLAGS', '')} {PINNED_ISA}".strip()}
    cli(*REACHER, "--max-steps", "6000", "--preset", "paper", "--out", str(out), env=env)
    return only_run(out)


def test_paper_preset_reproduces_the_literal_reading(paper_reacher):
    rows = comparable(paper_reacher)
    got = [(r["gen_best"], r["mean_fitness"], r["test_fitness"]) for r in rows]
    np.testing.assert_allclose(got, PAPER_REFERENCE, rtol=1e-5)


def test_render_and_export_play_the_episode_of_the_given_key(paper_reacher, tmp_path):
    run = str(paper_reacher)
    seen = {}
    for key in ("7", "8"):
        line = cli("--render", run, "--render-frames", "2", "--render-key", key).stdout.strip().splitlines()[-1]
        assert line.startswith(f"wrote {run}/render.png (2 frames, key {key}, return ")
        seen[key] = float(line.split("return ")[1].rstrip(")"))
        assert (paper_reacher / "render.png").stat().st_size > 1000
    assert seen["7"] != seen["8"]  # another key, another start state
    # The default key is the run's seed (3), the same episode as --render-key 3.
    default = cli("--render", run, "--render-frames", "1").stdout.strip().splitlines()[-1]
    assert ", key 3, " in default
    cli("--export-trajectory", run, str(tmp_path / "traj"), "--render-key", "8")
    traj = json.loads((tmp_path / "traj.json").read_text())
    assert len(traj["time"]) == len(traj["q"]) == 50  # reacher's 50-step episodes
    assert traj["return"] == pytest.approx(seen["8"], abs=0.01)  # the episode --render-key 8 drew
    bad = cli("--render", run, "--render-key", "-1", check=False)
    assert bad.returncode == 2 and bad.stderr.strip() == "isl_jax.run: error: render-key must be >= 0, got -1"


def test_four_devices_for_several_chunks_and_a_resume_equal_one_device(straight, tmp_path):
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=4"}
    # Stopped after its first chunk, then resumed: P = 10 on 4 devices is padded to 12.
    cli(*BASE, "--max-steps", STEPS, "--devices", "4", "--time-limit", "1e-6", "--out", str(tmp_path), env=env)
    run = only_run(tmp_path)
    assert json.loads((run / "config.json").read_text())["devices"] == 4
    cli("--resume", str(run), "--time-limit", "100", env=env)
    got, want = comparable(run), comparable(straight)
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):  # float reassociation in partitioned code only
        assert g["env_steps"] == w["env_steps"] and g["best_style"] == w["best_style"]
        np.testing.assert_allclose([g["gen_best"], g["best_test_fitness"]], [w["gen_best"], w["best_test_fitness"]],
                                   rtol=1e-5)

def test_a_damaged_latest_checkpoint_falls_back_to_the_one_before(straight, tmp_path):
    import shutil

    run = tmp_path / straight.name
    shutil.copytree(straight, run)
    (run / "summary.json").unlink()
    steps = sorted(int(p.name) for p in (run / "checkpoints").iterdir() if p.name.isdigit())
    assert len(steps) == 2
    for f in (run / "checkpoints" / str(steps[-1])).rglob("*"):
        if f.is_file() and f.stat().st_size > 0 and f.parent.name == "d":  # the array files
            f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    proc = cli("--resume", str(run))
    assert f"checkpoint {steps[-1]} is damaged" in proc.stderr
    assert "Traceback" not in proc.stderr and "Event loop is closed" not in proc.stderr
    assert comparable(run) == comparable(straight)
