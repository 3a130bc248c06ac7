"""The CLI, continued (a file of its own so the two test workers share the CLI runs): the paper
preset's numbers, several devices, and a damaged checkpoint."""

import json
import os

import numpy as np
import pytest
from test_cli import BASE, STEPS, cli, comparable, only_run, straight_run


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """test_cli.py's uninterrupted reference run (made once per session, shared)."""
    return straight_run(tmp_path_factory)


# The paper preset's reference numbers are reacher's (physics, not plumbing).
REACHER = ["--env", "reacher", "--pop", "10", "--rollout", "chunk=1", "--quiet", "--seed", "3"]


@pytest.fixture(scope="module")
def paper_reacher(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_reacher")
    cli(*REACHER, "--max-steps", "6000", "--preset", "paper", "--out", str(out))
    return only_run(out)


def _literal_paper_run(seed: int, budget: int):
    """The paper read literally, written out here rather than taken from any preset: ISL's
    printed defaults (P = 10, 5/3/2, alpha 0.1 -> 0.01 by cos(pi/2 p^2), beta 1.5, U(-1, 1), p_full
    0.5, clamp 1.5, 5 test episodes, one archived agent, each learner its own vector), raw N(0, 1)
    weights of a 64-64 tanh MLP with a log-variance head, no observation normalisation, every
    agent on its own episode. Its metrics rows, as the CLI logs them (seed 0)."""
    import jax

    import envs
    import isl_jax as isl
    from isl_jax import rollout, train

    cfg = isl.ISLConfig(
        pop_size=10, split=(5, 3, 2), alpha_max=0.1, alpha_min=0.01, alpha_schedule="cos_p2", beta=1.5,
        imitate_low=-1.0, imitate_high=1.0, p_full=0.5, clip=1.5, test_episodes=5, init_generations=1,
        init_scale=1.0, max_env_steps=budget, archive_size=1, retest=False, paired_tests=False, learners="own",
        imitate_schedule="constant",
    )
    rcfg = rollout.RolloutConfig(
        episode_length=50, hidden=(64, 64), activation="tanh", param="plain", noise="state", common_keys=False,
        episodes=1, normalize_obs=False, reward_shift=0.0, exit_check=None,
    )
    trainer = train.make_trainer(envs.make("reacher"), cfg, rcfg, generations_per_chunk=1)
    carry, chunk, rows = trainer.init(train.seed_keys(seed, 1)), jax.jit(trainer.chunk), []
    while not train.finished(carry, cfg):
        carry, metrics = chunk(carry)
        rows.append({k: np.asarray(metrics[k])[0, 0].item() for k in ("gen_best", "mean_fitness", "test_fitness")})
    return rows, cfg, rcfg


def test_paper_preset_reproduces_the_literal_reading(paper_reacher):
    """``--preset paper`` is the literal reading: the same numbers, generation by generation, as a
    run built here from the paper's values (same machine, same program: exact; a run of the
    default preset, or any preset entry changed, differs from the first generations on)."""
    import dataclasses

    from isl_jax.settings import Settings

    got = [{k: r[k] for k in ("gen_best", "mean_fitness", "test_fitness")} for r in comparable(paper_reacher)]
    want, cfg, rcfg = _literal_paper_run(seed=3, budget=6000)
    assert len(got) == len(want) == 8
    assert got == want
    # And every setting, also those with no effect on these 8 generations (the archive's size
    # without re-tests, say): the run's own record of its configs is the literal reading's.
    config = json.loads((paper_reacher / "config.json").read_text())
    assert config["isl_config"] == json.loads(json.dumps(dataclasses.asdict(cfg)))
    ran = Settings.from_run(config["settings"]).rollout_config()
    assert ran == rcfg.replace(exit_check=ran.exit_check)  # early exit: one scan either way at 50 steps


def test_render_and_export_play_the_episode_of_the_given_key(paper_reacher, tmp_path):
    run = str(paper_reacher)
    line = cli("--render", run, "--render-frames", "2", "--render-key", "7").stdout.strip().splitlines()[-1]
    assert line.startswith(f"wrote {run}/render.png (2 frames, key 7, return ")
    seven = float(line.split("return ")[1].rstrip(")"))
    assert (paper_reacher / "render.png").stat().st_size > 1000
    # The default key is the run's seed (3): another key, another start state, another return.
    default = cli("--render", run, "--render-frames", "1").stdout.strip().splitlines()[-1]
    assert ", key 3, " in default and float(default.split("return ")[1].rstrip(")")) != seven
    cli("--export-trajectory", run, str(tmp_path / "traj"), "--render-key", "7")
    traj = json.loads((tmp_path / "traj.json").read_text())
    assert len(traj["time"]) == len(traj["q"]) == 50  # reacher's 50-step episodes
    assert traj["return"] == pytest.approx(seven, abs=0.01)  # the episode --render-key 7 drew
    bad = cli("--render", run, "--render-key", "-1", check=False)
    assert bad.returncode == 2 and bad.stderr.strip() == "isl_jax.run: error: render-key must be >= 0, got -1"


def test_four_devices_for_several_chunks_and_a_resume_equal_one_device(straight, tmp_path):
    env = {**os.environ, "XLA_FLAGS": f"{os.environ['XLA_FLAGS']} --xla_force_host_platform_device_count=4"}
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


def test_a_resume_with_no_readable_checkpoint_is_one_line(straight, tmp_path):
    import shutil

    run = tmp_path / straight.name
    shutil.copytree(straight, run)
    for f in (run / "checkpoints").rglob("*"):
        if f.is_file() and f.stat().st_size > 0 and f.parent.name == "d":
            f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    proc = cli("--resume", str(run), check=False)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if "warning" not in ln]
    assert len(lines) == 1 and lines[0].startswith("isl_jax.run: error: cannot restore checkpoint ")
    assert "Traceback" not in proc.stderr


def test_the_reference_fingerprint_ignores_wall_time_and_sees_any_change_of_a_number(straight, tmp_path):
    """The reference runs' fingerprint of a run (what a change that must not move a number is checked by)
    is the same for a copy whose times differ, and differs where a metric, the final evaluation or a policy byte
    does."""
    import shutil

    from benchmarks.cli_runs import fingerprint

    want = fingerprint(straight)
    copy = tmp_path / "copy"
    shutil.copytree(straight, copy)
    rows = [json.loads(line) for line in (copy / "metrics.jsonl").read_text().splitlines()]
    (copy / "metrics.jsonl").write_text("".join(json.dumps({**r, "wall_time": 9.9}) + "\n" for r in rows))
    summary = json.loads((copy / "summary.json").read_text())
    summary["final_eval"]["seconds"], summary["run_seconds"] = 99.0, 99.0
    (copy / "summary.json").write_text(json.dumps(summary))
    assert fingerprint(copy) == want
    rows[-1]["gen_best"] += 1e-6
    (copy / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert fingerprint(copy)["metrics"] != want["metrics"]
    summary["final_eval"]["per_seed_mean"][0] += 1e-9
    (copy / "summary.json").write_text(json.dumps(summary))
    assert fingerprint(copy)["final_eval"] != want["final_eval"]
    policy = bytearray((copy / "best_policy.msgpack").read_bytes())
    policy[-1] ^= 1
    (copy / "best_policy.msgpack").write_bytes(bytes(policy))
    assert fingerprint(copy)["policy"] != want["policy"]
