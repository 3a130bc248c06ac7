"""Property: any combination of the CLI's flags either reaches a job (its ISL config, rollout
config and trainer built, the population initialised) or exits 2 with one line; never a traceback.
The job runs on the cheap toy env (MJX compiles are for the CLI tests)."""


import jax
import pytest
import toy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from envs import symmetry
from isl_jax import job as jobs_module
from isl_jax import run, train
from isl_jax.sections import section_options
from isl_jax.settings import FIELDS, OWN

VALUES = {
    "--env": ["reacher", "hopper", "nope"],
    "--pop": ["1", "6", "10", "0", "-3", "2.5", "x"],
    "--split": ["5,3,2", "3,2,1", "0.5,0.3,0.2", "0.6,0.3,0.2", "1,1", "a,b,c", "4,1,1", "1,0,0"],
    "--seeds": ["1", "2", "0"],
    "--seed": ["0", "7", "-1"],
    "--max-steps": ["1000", "3000000000", "0", "-5", "1e3"],
    "--episode-length": ["10", "0", "abc"],
    "--test-episodes": ["1", "5", "0"],
    "--hidden": ["8,8", "4", "0,4", "x", ""],
    "--activation": ["tanh", "relu", "elu", "sigmoid"],
    "--alpha-max": ["0.1", "0.005", "nan", "-1"],
    "--alpha-min": ["0.01", "0.5"],
    "--alpha-schedule": ["cos_p2", "cos2", "linear"],
    "--clip": ["1.5", "0", "-2", "inf"],
    "--p-full": ["0.5", "1.5"],
    "--preset": ["default", "paper", "best"],
    "--param": ["plain", "fan_in", "xavier"],
    "--hidden-gain": ["1", "0", "-1"],
    "--output-gain": ["0.1", "2"],
    "--init-scale": ["1", "0.1", "0"],
    "--noise": ["none", "state", "bounded", "loud"],
    "--normalize-obs": ["true", "false", "maybe"],
    "--common-keys": ["on", "off", "2"],
    "--episodes": ["1", "3", "0"],
    "--retest": ["yes", "no"],
    "--paired-tests": ["true", "false"],
    "--paired-shift": ["true", "false", "x"],
    "--beta": ["1.5", "2.5", "0"],
    "--imitate-low": ["-1", "-0.2", "1"],
    "--imitate-high": ["1", "0.2", "-2"],
    "--learners": ["own", "ranked", "all"],
    "--archive-size": ["1", "5", "0"],
    "--final-episodes": ["10", "0"],
    "--final-select": ["2", "0", "-1", "100000"],
    "--chunk": ["1", "0"],
    "--devices": ["1", "64"],
    "--time-limit": ["1", "0", "-1"],
}


@pytest.fixture(scope="module")
def jobs():
    return []


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flags=st.dictionaries(st.sampled_from(sorted(VALUES)), st.none(), max_size=8).flatmap(
    lambda picked: st.fixed_dictionaries({k: st.sampled_from(VALUES[k]) for k in picked})))
def test_any_flags_reach_a_job_or_exit_2_with_one_line(flags, tmp_path, monkeypatch, capsys, jobs):
    def job(settings, run_dir=None, env=None, **_):
        cfg = settings.isl_config()
        trainer = train.make_trainer(toy.ToyEnv(), cfg, settings.rollout_config(), settings.chunk)
        carry = trainer.init(train.seed_keys(settings.seed, min(settings.seeds, 2)))
        assert carry.isl.theta.shape[-2:] == (cfg.pop_size, trainer.policy.dim)
        jobs.append(settings)

    monkeypatch.setattr(jobs_module, "train_run", job)
    argv = section_options({k[2:].replace("-", "_"): v for k, v in flags.items()}) + ["--out", str(tmp_path), "--quiet"]
    before = len(jobs)
    code = run.main(argv)
    err = capsys.readouterr().err.strip()
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        assert len(err.splitlines()) == 1 and err.startswith("isl_jax.run: error: "), (argv, err)
        assert len(jobs) == before
    else:
        assert len(jobs) == before + 1 and "Traceback" not in err, (argv, err)


def test_the_property_reached_jobs(tmp_path, monkeypatch, capsys):
    """Some generated flags reached a job (a property that only ever refuses proves little): the
    property run again here, on a list of its own, so this holds whichever tests ran before."""
    reached = []
    test_any_flags_reach_a_job_or_exit_2_with_one_line(tmp_path=tmp_path, monkeypatch=monkeypatch, capsys=capsys,
                                                       jobs=reached)
    assert len(reached) > 0
    jax.clear_caches()


def test_an_internal_value_error_is_not_reported_as_bad_input(monkeypatch, tmp_path):
    """Only the settings' own validation becomes a one-line usage error; a ValueError from deeper
    down (JAX, flax, our own code) keeps its traceback."""

    def job(settings, run_dir=None, env=None, **_):
        raise ValueError("an internal error")

    monkeypatch.setattr(jobs_module, "train_run", job)
    with pytest.raises(ValueError, match="an internal error"):
        run.main(["--env", "point", "--out", str(tmp_path)])


def test_an_internal_value_error_in_eval_keeps_its_traceback(monkeypatch, tmp_path):
    import json

    from isl_jax import replay
    from isl_jax.settings import Settings

    (tmp_path / "config.json").write_text(json.dumps({"settings": Settings(env="point").to_json()}))
    (tmp_path / "best_policy.msgpack").write_bytes(b"")

    def evaluate_policy(*args, **kwargs):
        raise ValueError("an internal error")

    monkeypatch.setattr(replay, "evaluate_policy", evaluate_policy)
    with pytest.raises(ValueError, match="an internal error"):
        run.main(["--eval", str(tmp_path)])


def test_rollout_config_resolves_the_settings_itself():
    from isl_jax.settings import Settings

    assert Settings(env="hopper").rollout_config().episode_length == 1000
    assert Settings(env="reacher").rollout_config().episodes == 3  # reacher's entry of the default preset


def test_hoppers_default_is_the_measured_locomotion_setting_and_a_flag_or_the_paper_preset_wins():
    from isl_jax.settings import Settings

    hopper = Settings(env="hopper")
    assert (hopper.reward_shift, hopper.hidden, hopper.imitate_low, hopper.imitate_high) == (0.95, (), -0.3, 0.3)
    assert (hopper.test_episodes, hopper.alpha_max, hopper.paired_tests, hopper.paired_shift) == (1, 1.0, True, False)
    assert hopper.isl_config().test_episodes == 1 and hopper.rollout_config().hidden == ()
    given = Settings(env="hopper", hidden=(8,), alpha_max=0.5, test_episodes=2)
    assert (given.hidden, given.alpha_max, given.test_episodes, given.reward_shift) == ((8,), 0.5, 2, 0.95)
    # Halfcheetah's entry: a linear policy and a centre (ARS's halfcheetah settings), no shift (no alive bonus).
    cheetah = Settings(env="halfcheetah")
    assert (cheetah.reward_shift, cheetah.hidden, cheetah.imitate_high, cheetah.alpha_max) == (0.0, (), 0.052, 2.0)
    assert (cheetah.pop, cheetah.split, cheetah.pair_top, cheetah.param) == (66, (1, 64, 1), 4, "plain")
    assert cheetah.isl_config().centre_step == pytest.approx(2 / 3)
    assert (cheetah.test_episodes, cheetah.paired_shift) == (1, False)
    assert (cheetah.archive_size, cheetah.final_select, cheetah.train_horizon) == (10, 20, 250)
    assert cheetah.rollout_config().train_horizon == 250 and Settings(env="hopper").train_horizon == 0
    assert Settings(env="halfcheetah", train_horizon=0).train_horizon == 0  # a flag wins
    assert cheetah.isl_config().train_env_steps == 4_000_000 - 10 * 20 * 1000  # the selection's steps kept out
    assert Settings(env="halfcheetah", final_select=0).final_select == 0  # a flag wins
    assert Settings(env="halfcheetah", preset="paper").final_select == 0
    # --test-overlap turns paired tests off, and with them the preset's choice of how they re-test.
    overlap = Settings(env="hopper", test_overlap=True)
    assert (overlap.paired_tests, overlap.paired_shift) == (False, True) and overlap.isl_config().test_overlap
    with pytest.raises(ValueError, match="needs paired_tests"):  # the CLI: one line, exit 2
        Settings(env="hopper", test_overlap=True, paired_shift=False).isl_config()
    paper = Settings(env="hopper", preset="paper")
    assert (paper.reward_shift, paper.hidden, paper.test_episodes, paper.alpha_max) == (0.0, (64, 64), 5, 0.1)
    assert paper.isl_config().paired_tests is False and paper.isl_config().paired_shift is True
    # Walker2d's entry: the centre moved by ARS's update over 40 pairs, theta the weights of a linear policy.
    walker = Settings(env="walker2d")
    assert (walker.pop, walker.split, walker.centre_step, walker.pair_top, walker.imitate_noise) == (
        82, (1, 80, 1), 1.2, 30, "absolute")
    assert (walker.param, walker.hidden, walker.reward_shift, walker.p_full, walker.clip) == (
        "plain", (), 0.95, 1.0, 100.0)
    cfg = walker.isl_config()
    assert (cfg.pop_size, cfg.split, cfg.centre_step, cfg.pair_top) == (82, (1, 80, 1), 1.2, 30)
    assert Settings(env="walker2d", preset="paper").isl_config().centre_step == 0.0
    smaller = Settings(env="walker2d", pop=10, split=(1, 8, 1), pair_top=3).isl_config()  # flags win
    assert (smaller.pop_size, smaller.split, smaller.pair_top, smaller.centre_step) == (10, (1, 8, 1), 3, 1.2)
    with pytest.raises(ValueError, match=r"pair_top \(30\) must be <= the pairs' count \(4\)"):  # one line, exit 2
        Settings(env="walker2d", pop=10, split=(1, 8, 1)).isl_config()
    # Ant's entry: the centre over 40 pairs (all in the estimate) and tested for the archive, the shift of 0.9, the
    # selection, 250-step episodes and a clock of 10 steps; a flag takes the clock off, and the paper's preset has none.
    ant = Settings(env="ant")
    assert ant.clock == (10,) and Settings(env="ant", clock=()).clock == ()
    assert Settings(env="ant", preset="paper").clock == ()
    assert Settings(env="hopper").clock == ()
    assert (ant.pop, ant.split, ant.centre_step, ant.pair_top, ant.reward_shift, ant.train_horizon) == (
        82, (1, 80, 1), 1.2, 40, 0.9, 250)
    assert ant.test_centre is True and ant.isl_config().test_centre is True
    assert Settings(env="ant", test_centre=False).test_centre is False
    assert Settings(env="ant", preset="paper").test_centre is False
    assert Settings(env="walker2d").test_centre is False
    # Its imitation range narrows with alpha's schedule; a flag keeps it constant, as the paper's preset does.
    assert ant.imitate_schedule == "alpha" and ant.isl_config().imitate_schedule == "alpha"
    assert Settings(env="ant", imitate_schedule="constant").isl_config().imitate_schedule == "constant"
    assert Settings(env="ant", preset="paper").imitate_schedule == "constant"
    assert Settings(env="walker2d").imitate_schedule == "constant"
    # Each pair on a start state of its own, its fitnesses as centred ranks, the glide symmetry; flags undo them.
    assert ant.rollout_config().key_groups == (0, *range(1, 41), *range(1, 41), 0)
    assert ant.isl_config().pair_std == "ranks" and ant.symmetry == "glide"
    assert ant.rollout_config().symmetry == symmetry.tables("ant", "glide", (10,))
    plain = Settings(env="ant", pair_starts=False, pair_std="all", symmetry="none")
    assert plain.rollout_config().key_groups == () and plain.isl_config().pair_std == "all"
    assert plain.rollout_config().symmetry == ()
    paper = Settings(env="ant", preset="paper")
    assert (paper.pair_starts, paper.pair_std, paper.rollout_config().symmetry) == (False, "all", ())
    # One start state a generation unless --pair-starts, which needs the pairs and common keys (one line, exit 2).
    starts = Settings(env="ant", pair_starts=True, pair_std="pairs")
    assert starts.rollout_config().key_groups == (0, *range(1, 41), *range(1, 41), 0)
    assert starts.isl_config().pair_std == "pairs"
    with pytest.raises(ValueError, match="needs centre_step"):
        Settings(env="hopper", pair_starts=True).rollout_config()
    with pytest.raises(ValueError, match="needs common_keys true"):
        Settings(env="ant", pair_starts=True, common_keys=False).rollout_config()
    with pytest.raises(ValueError, match="unknown pair_std 'x'; valid: all, pairs, ranks"):
        Settings(env="ant", pair_std="x")
    assert (ant.archive_size, ant.final_select, ant.hidden, ant.param, ant.imitate_high) == (
        10, 20, (), "plain", 0.0433)
    assert ant.isl_config().train_env_steps == 6_000_000 - 10 * 20 * 1000
    assert Settings(env="ant", preset="paper").hidden == (64, 64)
    other = Settings(env="reacher")  # reacher keeps the MLP, five tests, alpha_max 0.1
    assert (other.reward_shift, other.hidden, other.test_episodes, other.alpha_max) == (0.0, (64, 64), 5, 0.1)
    assert other.paired_shift is True
    # The population, its split, the clamp and p_full are preset fields too (10, 5,3,2, 1.5, 0.5 in both presets).
    for preset in ("default", "paper"):
        plain = Settings(env="reacher", preset=preset)
        assert (plain.pop, plain.split, plain.clip, plain.p_full, plain.centre_step, plain.pair_top) == (
            10, (5, 3, 2), 1.5, 0.5, 0.0, 0)
    assert Settings(env="reacher", pop=20, split=(10, 6, 4)).isl_config().split == (10, 6, 4)
    # A run folder saved these settings resolved: it resumes with what it ran, whatever the preset says now.
    saved = Settings.from_run(Settings(env="hopper", preset="paper").to_json() | {"preset": "default"})
    assert (saved.hidden, saved.alpha_max) == ((64, 64), 0.1)


# One program shape for the in-process runs below (the compilation cache serves the second).
SMALL_RUN = ["--env", "point", "--pop", "4", "--split", "2,1,1", "--max-steps", "3000", "--episode-length", "20",
             "--test-episodes", "1", "--final-episodes", "2", "--rollout", "chunk=1", "--quiet"]


def test_two_runs_started_in_the_same_second_get_their_own_folders(monkeypatch, tmp_path, capsys):
    from isl_jax import outputs

    monkeypatch.setattr(outputs, "timestamp", lambda: "20260101-000000")
    args = [*SMALL_RUN, "--time-limit", "1e-6", "--out", str(tmp_path)]
    assert run.main(args) == 0 and run.main(args) == 0
    capsys.readouterr()
    folders = sorted(p.name for p in tmp_path.iterdir())
    assert folders == ["point-20260101-000000", "point-20260101-000000-2"]
    assert all((tmp_path / f / "summary.json").is_file() for f in folders)


def test_on_resume_only_process_0_rewrites_the_metrics(monkeypatch, tmp_path, capsys):
    import json

    from isl_jax import sharding

    assert run.main([*SMALL_RUN, "--time-limit", "1e-6", "--out", str(tmp_path)]) == 0
    (folder,) = tmp_path.iterdir()
    metrics = folder / "metrics.jsonl"
    lost = json.dumps({"seed": 0, "generation": 99}) + "\n"  # a row of work lost to a kill
    metrics.write_text(metrics.read_text() + lost)
    monkeypatch.setattr(sharding, "is_main_process", lambda: False)
    assert run.main(["--resume", str(folder), "--time-limit", "1e-6"]) == 0
    assert metrics.read_text().endswith(lost)  # another process's resume leaves the file alone
    monkeypatch.setattr(sharding, "is_main_process", lambda: True)
    assert run.main(["--resume", str(folder), "--time-limit", "1e-6"]) == 0
    capsys.readouterr()
    assert lost not in metrics.read_text()  # process 0 drops it


def test_env_options_parse_round_trip_and_resume_from_old_run_folders():
    from isl_jax.settings import Settings, SettingsError
    from isl_jax.values import format_options, parse_options

    options = parse_options("obs=full; near1=0.02,0.02,0.03;steps=3;flag=true")
    assert options == (("flag", True), ("near1", (0.02, 0.02, 0.03)), ("obs", "full"), ("steps", 3))
    assert parse_options(format_options(options)) == options
    s = Settings(env="ur3_pick_place", env_options=options)
    saved = s.to_json()
    assert saved["env_options"] == {"flag": True, "near1": [0.02, 0.02, 0.03], "obs": "full", "steps": 3}
    assert Settings.from_run(saved) == s
    old = {k: v for k, v in saved.items() if k != "env_options"}  # a run folder from before the option
    assert Settings.from_run(old).env_options == ()
    # config.json names its schema: this one lists every setting; one with no schema (1) may lack newer ones.
    assert Settings.from_config({"schema": 3, "settings": saved}) == s
    assert Settings.from_config({"settings": old}).env_options == ()
    with pytest.raises(SettingsError, match="lacks env_options: a damaged file"):
        Settings.from_config({"schema": 2, "settings": old})
    # A folder of schema 2 lacks only what schema 3 added (step_tests), which its run had off.
    before = {k: v for k, v in saved.items() if k != "step_tests"}
    assert Settings.from_config({"schema": 2, "settings": before}) == s and s.step_tests == 0
    with pytest.raises(SettingsError, match="lacks step_tests: a damaged file"):
        Settings.from_config({"schema": 3, "settings": before})
    for bad in ("near1", "=3", "a=1;a=2", "1x=2"):
        with pytest.raises(SettingsError):
            parse_options(bad)


def test_a_run_folder_with_a_removed_setting_loads_where_it_was_off_and_is_refused_where_it_was_on(capsys):
    """Settings removed since a run was saved (``RETIRED``): at their off value the folder loads as before, at any
    other it is refused in one line; the ablation refuses the variants that set them, and the CLI the flag."""
    from benchmarks import ablation
    from isl_jax.presets import RETIRED
    from isl_jax.settings import Settings, SettingsError

    saved = Settings(env="point").to_json()
    assert Settings.from_run({**saved, **RETIRED}) == Settings(env="point")
    with pytest.raises(SettingsError, match="this run folder used pair_step, removed since"):
        Settings.from_run({**saved, **RETIRED, "pair_step": 0.5})
    assert ablation.RETIRED_VARIANTS and not set(ablation.RETIRED_VARIANTS) & set(ablation.VARIANTS)
    name = next(iter(ablation.RETIRED_VARIANTS))
    assert ablation.main(["--tasks", "point", "--variants", name, "--plan"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "used settings removed since" in err[0]
    assert run.main(["--env", "point", "--pair-step", "0.5"]) == 2
    # --centre-follows (removed) first saved a bool: false loads as off, true (fittest) is refused.
    assert Settings.from_run({**saved, "centre_follows": False}) == Settings(env="point")
    from isl_jax.presets import retired_used

    assert retired_used({"centre_follows": False}) == []  # so Table 1 counts such a seed's record as off
    assert retired_used({"centre_strides": None}) == []  # a record from before the setting existed
    assert retired_used({"centre_follows": True, "pair_step": 0.0}) == ["centre_follows"]
    for used in (True, "fittest", "leader"):
        with pytest.raises(SettingsError, match="this run folder used centre_follows, removed since"):
            Settings.from_run({**saved, "centre_follows": used})


def test_env_options_reach_the_task_constructor_or_exit_2_with_one_line(monkeypatch, tmp_path, capsys):
    import envs
    from envs.point import Point

    made = []

    def make(name, solver_preset="fast", **kwargs):
        if set(kwargs) - {"near1", "obs"}:
            raise TypeError(f"__init__() got an unexpected keyword argument {sorted(kwargs)[0]!r}")
        made.append((name, kwargs))
        return Point()

    jobs = []
    monkeypatch.setattr(envs, "make", make)
    monkeypatch.setattr(jobs_module, "train_run",
                        lambda settings, run_dir=None, env=None, **_: jobs.append((settings, env)))
    base = ["--env", "point", "--out", str(tmp_path), "--quiet"]
    assert run.main([*base, "--env-options", "near1=0.02,0.02,0.02;obs=full"]) == 0
    assert made == [("point", {"near1": (0.02, 0.02, 0.02), "obs": "full"})]
    settings, env = jobs[0]
    assert isinstance(env, Point) and dict(settings.env_options)["obs"] == "full"
    capsys.readouterr()
    for bad, word in (("bogus=1", "bogus"), ("near1", "KEY=VALUE")):
        assert run.main([*base, "--env-options", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith("isl_jax.run: error: ") and word in err, err
    assert len(jobs) == 1


def test_section_options_set_their_settings_and_refuse_another_sections_keys(capsys):
    """``--search``, ``--policy`` and ``--rollout`` take ``KEY=VALUE;...`` of their own section's settings, each read
    by its field's kind (repeatable, the later value winning); a key of another section or none, or an item without
    ``=``, is one line naming the valid keys and exit 2; ``section_options`` writes what they read."""
    from isl_jax.sections import SECTIONS

    parser = run.build_parser()
    values = {"centre_step": "1.2", "pair_top": "4", "test_centre": "true", "clock": "10,20", "test_overlap": "true",
              "chunk": "3", "pop": "12", "split": "2,8,2"}
    options = section_options(values)
    assert options[:4] == ["--pop", "12", "--split", "2,8,2"] and options.count("--search") == 1
    s = run.settings_from_args(vars(parser.parse_args(["--env", "point", *options, "--search", "pair_top=6"])))
    assert (s.centre_step, s.pair_top, s.test_centre, s.clock, s.test_overlap, s.chunk) == (1.2, 6, True, (10, 20),
                                                                                            True, 3)
    assert (s.search.centre_step, s.policy.clock, s.rollout.chunk) == (1.2, (10, 20), 3)  # each in its section
    assert "pop" not in SECTIONS["search"] and set(FIELDS) == set(OWN).union(*SECTIONS.values())
    for argv, match in ((["--search", "clock=10"], "unknown setting 'clock' (it is under --policy)"),
                        (["--policy", "centre_step"], "expected KEY=VALUE, got 'centre_step'"),
                        (["--rollout", "nope=1"], "--rollout: unknown setting 'nope'; valid: common_keys"),
                        (["--search", "pair_top=x"], "pair_top")):
        assert run.main(["--env", "point", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and match in err[0], (argv, err)


def test_each_section_owns_its_settings_validates_them_and_is_read_and_replaced_flat():
    """``Settings`` holds the run's own settings and one frozen section each (search, policy, rollout): a section's
    setting given flat lands in its section, is read flat or through it, and ``dataclasses.replace`` of the
    settings changes it there alone; a bad value is refused by the section that owns it, built alone or through
    ``Settings``; no settings class has more than 30 fields."""
    import dataclasses

    from isl_jax.sections import CLASSES, Policy, Rollout, Search
    from isl_jax.settings import Settings, SettingsError

    s = Settings(env="point", pop=12, centre_step=0.02, clock=(10,), unroll=2)  # point: no entry
    assert (s.search, s.policy, s.rollout) == (Search(centre_step=0.02), Policy(clock=(10,)), Rollout(unroll=2))
    assert (s.pop, s.centre_step, s.clock, s.unroll) == (12, 0.02, (10,), 2)
    t = dataclasses.replace(s, pair_top=4, seed=3)
    assert (t.search, t.policy, t.rollout, t.seed) == (Search(centre_step=0.02, pair_top=4), s.policy, s.rollout, 3)
    assert Settings(search=Search(pair_top=4), pair_top=6).pair_top == 6  # a flat value over a section given
    assert Settings.from_dict(s.to_json()) == s and hash(Settings.from_dict(s.to_json())) == hash(s)
    for cls, bad, word in ((Search, {"pair_std": "median"}, "pair_std"), (Policy, {"init_scale": -1.0}, "init_scale"),
                           (Rollout, {"exit_check": -1}, "exit_check"), (Search, {"archive_size": 0}, "archive_size")):
        for make in (cls, Settings):
            with pytest.raises(SettingsError, match=word):
                make(**bad)
    with pytest.raises(TypeError, match="nope"):
        Settings(nope=1)
    assert not hasattr(s, "nope")
    assert max(len(dataclasses.fields(c)) for c in (Settings, *CLASSES.values())) <= 30


def test_what_is_built_is_what_runs_a_preset_fills_only_what_is_not_given_and_no_setting_waits_for_it():
    """A preset fills, at construction, the settings a run does not give (None counts as not given): each task's
    entry over its preset, the task's episode limit and budget; no default is a placeholder for a preset (None
    only where it means off or automatic); what a run folder saved (every setting given) is rebuilt as it was,
    whatever the presets say now, and ``dataclasses.replace`` changes what it names alone."""
    import dataclasses

    import envs
    from isl_jax import presets
    from isl_jax.settings import Settings

    assert {n for n, f in FIELDS.items() if f.default is None} == {
        "max_steps", "episode_length", "time_limit", "devices", "num_processes", "process_id", "chunk", "agent_chunk"}
    for preset in presets.PRESETS:
        for env in ("point", "hopper", "ant", "halfcheetah"):
            s = Settings(env=env, preset=preset)
            want = presets.preset_values(preset, env, envs.spec(env).episode_length)
            assert {k: getattr(s, k) for k in want if k not in ("paired_tests", "paired_shift")} == {
                k: v for k, v in want.items() if k not in ("paired_tests", "paired_shift")}, (env, preset)
            assert (s.max_steps, s.episode_length) == (envs.spec(env).max_env_steps, envs.spec(env).episode_length)
            assert Settings(env=env, preset=preset, pop=None) == s  # None: not given
    ant = Settings(env="ant")
    assert ant.symmetry == "glide" and Settings(env="ant", symmetry="none").symmetry == "none"
    saved = ant.to_json()
    assert Settings.from_dict({**saved, "pop": 7}).pop == 7 and Settings.from_dict(saved) == ant
    moved = dataclasses.replace(ant, env="hopper")  # a replaced setting alone: hopper with ant's settings
    assert (moved.env, moved.symmetry, moved.pop) == ("hopper", "glide", ant.pop)
