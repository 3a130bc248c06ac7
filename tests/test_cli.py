"""The CLI end to end: outputs, exact resume, interruption, evaluation and bad input."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from isl_jax.sections import SECTION_OF
from isl_jax.settings import FIELDS, SCHEMA, Settings

# Plumbing runs on ``point`` (pure JAX, compiles in seconds; the physics is tested in
# test_envs.py), all with the same program shape (P = 10, 100-step episodes, one generation per
# chunk), so after the first compile the persistent cache serves the rest.
BASE = ["--env", "point", "--pop", "10", "--rollout", "chunk=1", "--quiet", "--seed", "3"]
STEPS = "100000"  # 51 generations


def cli(*args, check=True, **kw):
    proc = subprocess.run(
        [sys.executable, "-m", "isl_jax.run", *args],
        capture_output=True,
        text=True,
        timeout=600,
        **kw,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
    return proc


def start(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "isl_jax.run", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def only_run(out: Path) -> Path:
    (run,) = [p for p in out.iterdir() if p.is_dir()]
    return run


def comparable(run: Path):
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    for r in rows:
        r.pop("wall_time")
    return rows


def wait_for_checkpoint(run_parent: Path, proc, at_least: int, timeout=300):
    t0 = time.time()
    while time.time() - t0 < timeout:
        for ck in run_parent.glob("*/checkpoints/*"):
            if ck.name.isdigit() and int(ck.name) >= at_least and (ck / "commit_success.txt").exists():
                return only_run(run_parent)
        if proc.poll() is not None:
            raise AssertionError(f"run ended early: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError("no checkpoint appeared")


def wait_for_rows(run_parent: Path, proc, at_least: int, timeout=300):
    """The run folder once its metrics.jsonl has ``at_least`` rows."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        for metrics in run_parent.glob("*/metrics.jsonl"):
            if len(metrics.read_text().splitlines()) >= at_least:
                return metrics.parent
        if proc.poll() is not None:
            raise AssertionError(f"run ended early: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError("no metrics appeared")


def straight_run(tmp_path_factory) -> Path:
    """An uninterrupted reference run: 51 generations. Made once per session and shared by the
    test workers (test_cli_more.py reads it too; no test writes into it: they copy it first)."""
    import fcntl

    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the folder all workers of this session share
    out = root / "straight"
    with open(root / "straight.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "stdout.txt").exists():
            out.mkdir(exist_ok=True)
            proc = cli(*BASE, "--max-steps", STEPS, "--checkpoint-every", "1", "--out", str(out))
            (out / "stdout.txt").write_text(proc.stdout)
    return only_run(out)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    return straight_run(tmp_path_factory)


def test_run_writes_every_output(straight):
    config = json.loads((straight / "config.json").read_text())
    assert config["settings"]["env"] == "point" and config["settings"]["episode_length"] == 100
    assert config["versions"]["jax"] and config["device"].startswith("cpu")
    assert config["settings"]["preset"] == "default" and config["settings"]["normalize_obs"] is True
    rows = comparable(straight)
    # 1,000 training steps a generation, 500 of tests, and from the second one 500 of re-tests.
    assert len(rows) == 51 and rows[0]["env_steps"] == 1500 and rows[1]["env_steps"] == 3500
    assert rows[0]["train_steps"] == 1000 and rows[-1]["env_steps"] >= int(STEPS)
    assert {"best_test_fitness", "gen_best", "mean_fitness", "alpha", "best_style", "nan_count"} <= set(
        rows[0]
    )
    best = [r["best_test_fitness"] for r in rows]
    assert (straight / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (straight / "best_policy.msgpack").stat().st_size > (6 * 64 + 64 * 64 + 64 * 2) * 4
    assert json.loads((straight / "policy.json").read_text())["hidden"] == [64, 64]
    assert list((straight / "tensorboard").glob("events.out.tfevents.*"))
    assert any(p.name.isdigit() for p in (straight / "checkpoints").iterdir())
    assert (straight / "obs_stats.msgpack").is_file()
    summary = json.loads((straight / "summary.json").read_text())
    assert summary["best_test_return"][0] == pytest.approx(best[-1], rel=1e-6)
    final = summary["final_eval"]
    assert final["episodes"] == 100 and len(final["per_seed_mean"]) == 1
    assert -100 < final["mean"] < 0 and final["std"] == 0.0  # one seed: no spread over seeds


def test_the_last_line_is_the_final_evaluation(straight):
    """README: the training run's last line quotes its final evaluation (and --eval's last line the
    same episodes again)."""
    final = json.loads((straight / "summary.json").read_text())["final_eval"]
    last = (straight.parent / "stdout.txt").read_text().strip().splitlines()[-1]
    assert last.startswith(f"done: final evaluation {final['mean']:.2f} +- {final['std']:.2f} (100 fresh episodes")
    assert f"length {final['length']['mean']:.0f}" in last and last.endswith(str(straight))
    for name, term in final["terms"].items():
        assert f"{name} {term['mean']:.2f}" in last
    proc = cli("--eval", str(straight))  # the default: the final evaluation's 100 episodes again
    line = proc.stdout.strip().splitlines()[-1]
    assert "over 100 episodes" in line
    assert float(line.split()[2]) == pytest.approx(final["mean"], abs=0.01)


def test_progress_says_the_steps_that_ran(straight, tmp_path):
    """The last generation runs whole, past the budget: --quiet's lines give the steps and the budget apart,
    and the progress bar ends with its total at the steps that ran (3 generations of 1,500 + 2,000 + 2,000)."""
    summary = json.loads((straight / "summary.json").read_text())
    last = [ln for ln in (straight.parent / "stdout.txt").read_text().splitlines() if ln.startswith("gen ")][-1]
    assert last.startswith(f"gen 51 steps {summary['env_steps'][0]:,} (budget 100,000) sps ")
    base = [a for a in BASE if a != "--quiet"]
    proc = cli(*base, "--max-steps", "4000", "--out", str(tmp_path))
    bar = [ln for ln in proc.stderr.replace("\r", "\n").splitlines() if "step" in ln and "/" in ln][-1]
    assert "5.50k/5.50k" in bar and json.loads((only_run(tmp_path) / "summary.json").read_text())["env_steps"] == [5500]


def true_curve(run: Path) -> list[dict]:
    return [json.loads(x) for x in (run / "true_curve.jsonl").read_text().splitlines()]


def test_the_true_return_curve_measures_fresh_whole_episodes_outside_the_budget(straight):
    """Each tenth of the budget, the returned policy so far on 5 fresh whole episodes of the task's own reward,
    on keys of their own (not training's, not the final evaluation's), its steps apart from the budget's."""
    import jax

    from isl_jax import train

    points = true_curve(straight)
    assert [r["point"] for r in points] == list(range(1, 10))
    rows = comparable(straight)
    for r in points:
        assert r["episodes"] == 5 and r["eval_steps"] == 500  # point's episodes last 100 steps
        assert r["env_steps"] >= r["point"] * 10_000 and r["env_steps"] in {m["env_steps"] for m in rows}
    assert len({r["true_return"] for r in points}) > 1
    data = lambda keys: {tuple(k) for k in np.asarray(jax.random.key_data(keys))}  # noqa: E731
    curve = set().union(*(data(train.curve_keys(3, 1, p)) for p in range(1, 10)))
    assert len(curve) == 9 and not curve & data(train.eval_keys(3, 1)) and not curve & data(train.seed_keys(3, 1))


def test_a_resumed_run_keeps_only_the_true_curve_points_its_checkpoint_had_reached(straight, tmp_path):
    """A run killed after measuring a point but before its next checkpoint measures again from the checkpoint
    on resume: the straight run's folder cut back to its checkpoint at chunk 50, with a point measured past it
    (as a killed run leaves one), resumed, ends with the straight run's curve, that point gone."""
    import shutil

    run = tmp_path / straight.name
    shutil.copytree(straight, run)
    shutil.rmtree(run / "checkpoints" / "51")
    (run / "summary.json").unlink()
    late = {**true_curve(straight)[-1], "point": 10, "env_steps": comparable(straight)[-1]["env_steps"]}
    with (run / "true_curve.jsonl").open("a") as f:
        f.write(json.dumps(late) + "\n")
    cli("--resume", str(run))
    assert true_curve(run) == true_curve(straight) and comparable(run) == comparable(straight)


def checkpoints(run: Path) -> list[int]:
    """The chunk indices of a run's complete checkpoints."""
    return sorted(int(p.name) for p in (run / "checkpoints").iterdir()
                  if p.name.isdigit() and (p / "commit_success.txt").exists())


def first_generation(stdout: str) -> int:
    """The generation count the first chunk line of a --quiet run reports."""
    return int(next(line for line in stdout.splitlines() if line.startswith("gen ")).split()[1])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_signal_saves_and_resume_equals_an_uninterrupted_run(straight, tmp_path, signum):
    # No periodic checkpoint before the budget: any checkpoint there is the signal's.
    proc = start(*BASE, "--max-steps", STEPS, "--checkpoint-every", "1000", "--out", str(tmp_path))
    run = wait_for_rows(tmp_path, proc, 3)
    assert checkpoints(run) == []
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err and f"--resume {run}" in err
    # The chunk it stopped after was saved (not only the periodic checkpoint before it).
    done = len(comparable(run))  # one generation per chunk, one seed
    assert f"checkpoint saved at chunk {done}" in err and checkpoints(run) == [done]
    assert done < len(comparable(straight))
    resumed = cli("--resume", str(run))
    assert first_generation(resumed.stdout) == done + 1  # it went on from there, not from the start
    assert comparable(run) == comparable(straight)
    assert (run / "best_policy.msgpack").read_bytes() == (straight / "best_policy.msgpack").read_bytes()
    # The observation statistics were checkpointed and resumed bit for bit.
    assert (run / "obs_stats.msgpack").read_bytes() == (straight / "obs_stats.msgpack").read_bytes()
    finals = [json.loads((r / "summary.json").read_text())["final_eval"] for r in (run, straight)]
    assert finals[0]["per_seed_mean"] == finals[1]["per_seed_mean"]


def test_killed_run_resumes_from_its_last_checkpoint(straight, tmp_path):
    proc = start(*BASE, "--max-steps", STEPS, "--checkpoint-every", "2", "--out", str(tmp_path))
    run = wait_for_checkpoint(tmp_path, proc, 4)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert not (run / "summary.json").exists()
    last = checkpoints(run)[-1]
    assert last >= 4 and last % 2 == 0 and len(comparable(run)) >= last
    resumed = cli("--resume", str(run))
    assert first_generation(resumed.stdout) == last + 1  # from the newest checkpoint, rows after it redone
    assert "done" in resumed.stdout
    assert comparable(run) == comparable(straight)
    assert true_curve(run) == true_curve(straight)  # each point once, measured as the straight run did


def test_resume_reads_its_config_file_too(straight, tmp_path):
    cfg = tmp_path / "other.yaml"
    cfg.write_text("pop: 20\nsplit: [10, 6, 4]\n")
    proc = cli("--resume", str(straight), "--config", str(cfg), check=False)
    assert proc.returncode == 2 and "pop: 10 != 20" in proc.stderr


def test_resume_refuses_other_settings(straight):
    proc = cli("--resume", str(straight), "--pop", "20", "--split", "10,6,4", check=False)
    assert proc.returncode == 2
    assert "pop: 10 != 20" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_eval_replays_the_best_policy(straight):
    proc = cli("--eval", str(straight), "--eval-episodes", "4")
    line = proc.stdout.strip().splitlines()[-1]
    assert line.startswith("point: return ") and "over 4 episodes" in line
    mean = float(line.split()[2])
    assert np.isfinite(mean) and -200 < mean < 0
    result = json.loads((straight / "eval.json").read_text())
    assert len(result["steps"]) == 4 and max(result["steps"]) <= 100 and not result["stochastic"]
    assert np.mean(result["returns"]) == pytest.approx(mean, abs=0.01)
    # The env's metrics at each episode's last step.
    assert len(result["metrics"]["distance"]) == 4 and min(result["metrics"]["distance"]) >= 0


def test_eval_of_a_damaged_run_folder_is_one_line(straight, tmp_path):
    """A truncated policy file, or a config naming another task than the policy's, is one line and exit 2."""
    import shutil

    damaged = tmp_path / "damaged"
    shutil.copytree(straight, damaged)
    policy = damaged / "best_policy.msgpack"
    policy.write_bytes(policy.read_bytes()[:100])
    proc = cli("--eval", str(damaged), check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "best_policy.msgpack cannot be read (Unpack failed: incomplete input): a damaged file" in proc.stderr
    other = tmp_path / "other"
    shutil.copytree(straight, other)
    config = json.loads((other / "config.json").read_text())
    config["settings"].update(env="reacher", episode_length=50)
    (other / "config.json").write_text(json.dumps(config))
    proc = cli("--eval", str(other), check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "the config does not match the saved policy" in proc.stderr
    # --resume of it: the checkpoint's arrays are not the config's (orbax's abandoned reads print nothing).
    proc = cli("--resume", str(other), "--quiet", check=False)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and proc.stdout == "" and len(lines) == 1, proc.stderr[-2000:]
    assert "the run's settings do not make the arrays its checkpoint holds" in proc.stderr
    # A config.json of this schema lists every setting: one missing is a damaged file; a newer schema is refused.
    config = json.loads((straight / "config.json").read_text())
    assert config["schema"] == SCHEMA == 3 and set(config["settings"]) == set(FIELDS)
    for name, change in (("lacking", lambda c: c["settings"].pop("pop")), ("newer", lambda c: c.update(schema=4))):
        folder = tmp_path / name
        shutil.copytree(straight, folder)
        changed = json.loads((folder / "config.json").read_text())
        change(changed)
        (folder / "config.json").write_text(json.dumps(changed))
        proc = cli("--eval", str(folder), check=False)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr[-2000:]
        assert ("config.json lacks pop: a damaged file" if name == "lacking"
                else "config.json of schema 4: this version reads schemas 1 to 3") in proc.stderr


def test_render_of_a_task_without_a_model_is_one_line(straight):
    proc = cli("--render", str(straight), check=False)
    assert proc.returncode == 2 and proc.stderr.strip() == (
        "isl_jax.run: error: --render and --export-trajectory need a MuJoCo task; point has no model"
    )


def test_time_limit_stops_with_every_output_and_resume_continues(straight, tmp_path):
    cli(*BASE, "--max-steps", STEPS, "--time-limit", "1e-6", "--out", str(tmp_path))
    run = only_run(tmp_path)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["stopped"] == "time_limit" and summary["generations"] == [1]
    assert (run / "best_policy.msgpack").is_file()
    # --time-limit counts this call's run time, not the run's total: a run that has already
    # spent far more than the limit still goes on when resumed.
    (meta,) = (run / "checkpoints").glob("*/meta/metadata")
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "elapsed": 1e6}))
    resumed = cli("--resume", str(run), "--time-limit", "100")
    assert "done" in resumed.stdout
    summary = json.loads((run / "summary.json").read_text())
    assert summary["stopped"] == "budget" and summary["run_seconds"] > 1e6
    assert comparable(run) == comparable(straight)


def test_list_envs():
    proc = cli("--list-envs")
    assert proc.stdout.split()[:6] == ["halfcheetah", "swimmer", "hopper", "ant", "walker2d", "reacher"]


def test_help_documents_every_option():
    text = cli("--help").stdout
    for option in (
        "--env",
        "--pop",
        "--split",
        "--max-steps",
        "--seeds",
        "--episode-length",
        "--test-episodes",
        "--hidden",
        "--alpha-max",
        "--search",
        "--policy",
        "--rollout",
        "--list-settings",
        "--out",
        "--resume",
        "--config",
        "--list-envs",
        "--eval",
        "--quiet",
    ):
        assert option in text
    listed = cli("--list-settings").stdout
    for f in FIELDS.values():  # every setting, with its help line: an option, or a section's key
        if f.name in SECTION_OF:
            assert f.name in text.split(f"--{SECTION_OF[f.name]} KEY=VALUE;...")[-1].split("(--list-settings")[0]
            assert f"  {f.name}  {' '.join(f.metadata['help'].split()[:3])}" in " ".join(listed.split("\n      "))
        else:
            assert "--" + f.name.replace("_", "-") in text and f.metadata["help"].split()[0] in text
    assert len([line for line in text.splitlines() if line.lstrip().startswith("--")]) <= 50


def test_settings_reach_the_optimiser_and_the_rollout():
    s = Settings(env="hopper", test_overlap=True, exit_check=25, agent_chunk=4, init_generations=3,
                 imitate_noise="layer")
    assert s.isl_config().test_overlap and s.isl_config().max_env_steps == 4_000_000
    assert (s.isl_config().init_generations, s.isl_config().imitate_noise) == (3, "layer")
    rcfg = s.rollout_config()
    assert (rcfg.exit_check, rcfg.chunk_size, rcfg.episode_length) == (25, 4, 1000)
    # Early exit is on by default (50-step blocks); 0 turns it off, as does null in an old config.json.
    assert Settings().rollout_config().exit_check == 50
    assert Settings(exit_check=0).rollout_config().exit_check is None
    assert Settings.from_dict({"exit_check": None}).exit_check == 0
    # A run folder saved before --learners existed resumes with the learners it ran with.
    assert Settings.from_run({"env": "reacher"}).learners == "own"
    assert Settings.from_dict({"env": "reacher"}).learners == "ranked"
    assert Settings.from_run({"env": "reacher", "learners": "ranked"}).learners == "ranked"


BAD_INPUT = [
    (["--env", "cheetah"], "unknown env 'cheetah'"),
    (["--pop", "-1"], "pop must be a positive integer"),
    (["--pop", "ten"], "expected an integer"),
    (["--split", "5,3,3"], "sums to 11"),
    (["--max-steps", "1.5"], "expected an integer"),
    (["--search", "alpha_min=0.5"], "alpha_min"),
    (["--alpha-max", "nan"], "finite"),
    (["--seeds", "0"], "seeds must be a positive integer"),
    (["--config", "CONFIG"], "cannot parse config file"),
    (["--config", "/no/such/file.yaml"], "config file not found"),
    (["--resume", "/no/such/run"], "run folder not found"),
    (["--eval", "/no/such/run"], "run folder not found"),
    (["--no-such-option"], "unrecognized arguments"),
    (["--time-limit", "0"], "time_limit must be a positive number"),
    (["--time-limit", "soon"], "expected a number"),
    (["--rollout", "unroll=0"], "unroll must be a positive integer"),
    (["--rollout", "exit_check=-1"], "exit_check must be a non-negative integer"),
    (["--hidden", "0,4"], "hidden sizes must be positive"),
    (["--reward-shift", "nan"], "reward_shift: expected a finite number"),
    (["--fall-penalty", "1"], "unrecognized arguments: --fall-penalty"),
    (["--activation", "swish"], "unknown activation 'swish'"),
    (["--policy", "noise=loud"], "unknown noise 'loud'"),
    (["--search", "imitate_noise=gaussian"], "unknown imitate_noise 'gaussian'"),
    (["--search", "centre_step=-1"], "centre_step must be a finite number >= 0"),
    (["--search", "centre_step=1"],
     "centre_step draws the imitators in pairs: their count must be even and >= 2, got 3"),
    (["--search", "pair_top=1"], "pair_top picks among the imitation pairs: it needs centre_step > 0"),
    (["--search", "centre_strides=3"], "--search: unknown setting 'centre_strides'"),  # retired
    (["--search", "centre_step=1", "--split", "4,4,2", "--search", "pair_top=3"],
     "pair_top (3) must be <= the pairs' count (2)"),
    (["--search", "init_generations=0"], "init_generations must be a positive integer"),
    (["--preset", "fast"], "unknown preset 'fast'"),
    (["--policy", "normalize_obs=maybe"], "expected true or false"),
    (["--out", "/proc/no/such/dir"], "--out /proc/no/such/dir: cannot create it"),
]

# Every bad-input case in one interpreter (one start of Python and JAX instead of one a case):
# ``run.main`` a case, its exit code, its stderr and whether anything was compiled meanwhile.
_DRIVER = """
import contextlib, io, json, sys
from jax import monitoring
from isl_jax import run
compiled = []
monitoring.register_event_duration_secs_listener(lambda event, secs, **kw: compiled.append(event))
report = []
for args in json.loads(sys.argv[1]):
    err, before = io.StringIO(), len(compiled)
    with contextlib.redirect_stderr(err):
        try:
            code = run.main(args)
        except SystemExit as exit:
            code = exit.code
    report.append({"code": code, "stderr": err.getvalue(), "compiled": compiled[before:]})
print(json.dumps(report))
"""


@pytest.fixture(scope="module")
def bad_input_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_input")
    (root / "bad.json").write_text("{not json")
    argvs = []
    for i, (args, _) in enumerate(BAD_INPUT):
        args = [str(root / "bad.json") if a == "CONFIG" else a for a in args]
        argvs.append(args if "--out" in args else [*args, "--out", str(root / f"runs-{i}")])
    env = {**os.environ, "JAX_COMPILATION_CACHE_DIR": str(root / "cache")}
    proc = subprocess.run([sys.executable, "-c", _DRIVER, json.dumps(argvs)], capture_output=True, text=True,
                          timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr  # a traceback anywhere ends the driver here
    return root, json.loads(proc.stdout.strip().splitlines()[-1])


def test_an_env_option_the_task_refuses_is_one_line(tmp_path):
    """Refused by the task's own constructor, after brax's model loader ran: its warning is no second line."""
    proc = subprocess.run([sys.executable, "-m", "isl_jax.run", "--env", "ur3_pick_place", "--env-options",
                           "near1=abc", "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    lines = [ln for ln in proc.stderr.strip().splitlines() if "warp" not in ln]  # MJX's optional Warp backend
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0] == "isl_jax.run: error: env_options 'near1=abc' for ur3_pick_place: could not convert string " \
                       "to float: 'abc'"


@pytest.mark.parametrize("case", range(len(BAD_INPUT)), ids=[m for _, m in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_code_2(case, bad_input_runs):
    root, report = bad_input_runs
    message, got = BAD_INPUT[case][1], report[case]
    assert got["code"] == 2
    lines = got["stderr"].strip().splitlines()
    assert len(lines) == 1 and message in lines[0], got["stderr"]
    assert "Traceback" not in got["stderr"]
    # Refused before anything compiles: no compilation, nothing in the (shared, empty) compilation
    # cache, no run folder.
    assert got["compiled"] == []
    cache = root / "cache"
    assert not cache.exists() or not any(cache.iterdir())
    runs = root / f"runs-{case}"
    assert not runs.exists() or not any(runs.iterdir())


def test_yaml_config_overrides_defaults(tmp_path):
    cfg = tmp_path / "c.yaml"
    # Same program shape as BASE, so the compilation cache serves it.
    cfg.write_text("env: point\npop: 10\nsplit: [5, 3, 2]\nmax_steps: 3000\nseed: 4\nquiet: true\ntest_episodes: 5\n")
    out = tmp_path / "runs"
    cli("--config", str(cfg), "--rollout", "chunk=1", "--out", str(out), env={**os.environ})
    run = only_run(out)
    settings = json.loads((run / "config.json").read_text())["settings"]
    assert settings["seed"] == 4 and settings["split"] == [5, 3, 2] and settings["max_steps"] == 3000


def test_compilation_cache_is_on_by_default_and_can_be_turned_off(tmp_path):
    args = [*BASE, "--max-steps", "2000", "--checkpoint-every", "100"]
    # Both runs compile from nothing, so they run side by side.
    on = start(*args, "--out", str(tmp_path / "a"),
               env={**os.environ, "JAX_COMPILATION_CACHE_DIR": str(tmp_path / "cache")})
    off = start(*args, "--no-compile-cache", "--out", str(tmp_path / "b"),
                env={**os.environ, "JAX_COMPILATION_CACHE_DIR": str(tmp_path / "off")})
    for proc in (on, off):
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err
    assert any((tmp_path / "cache").iterdir())
    assert not (tmp_path / "off").exists() or not any((tmp_path / "off").iterdir())


def test_test_overlap_run_tests_each_best_one_generation_late(tmp_path):
    cli(*BASE, "--max-steps", "8000", "--rollout", "test_overlap=true", "--out", str(tmp_path))
    run = only_run(tmp_path)
    assert json.loads((run / "config.json").read_text())["isl_config"]["test_overlap"] is True
    rows = comparable(run)
    # Generation 0 has nothing to test yet: no test return, and only the population's steps.
    assert rows[0]["test_fitness"] is None and rows[0]["env_steps"] == rows[0]["train_steps"] == 1000
    assert all(r["test_fitness"] is not None for r in rows[1:])
    assert rows[1]["env_steps"] == 2 * 1000 + 5 * 100
    assert (run / "best_policy.msgpack").is_file()
