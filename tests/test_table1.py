"""The Table 1 harness (benchmarks/table1.py) in its quick CPU mode and its bookkeeping (no timing asserts)."""

import json
from pathlib import Path

import numpy as np

from benchmarks import table1


def test_table1_quick_cells_hold_a_fresh_evaluation_and_are_not_run_twice(tmp_path, capsys):
    """The harness's plumbing on point, the pure-JAX task (its compiles take seconds, not minutes)."""
    out = tmp_path / "t1.json"
    args = ["--quick", "--tasks", "point", "--algos", "ISL,OpenES", "--results", str(out),
            "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    saved = json.loads(out.read_text())
    for algo in ("ISL", "OpenES"):
        cell = saved["cells"]["point"][algo]
        fe = cell["final_eval"]
        assert fe["episodes"] == 100 and len(fe["per_seed_mean"]) == 2
        assert fe["keys"].startswith("seed index i")
        assert all(-100 < m < 0 for m in fe["per_seed_mean"])  # point's reward is a negative distance
        assert min(cell["env_steps"]) >= 2000 == cell["budget"]
        assert cell["curve"]["points"] and cell["device"]
    # OpenES (and EA, the same code path) acts with ISL's default policy from its N(0, 1).
    es = saved["cells"]["point"]["OpenES"]["settings"]
    assert es["param"] == "fan_in" and es["normalize_obs"] is True and es["init"] == "theta ~ N(0, 1)"
    # Done cells are kept: a second call runs nothing and the plan is empty.
    before = out.read_text()
    assert table1.main(args) == 0
    assert out.read_text() == before
    capsys.readouterr()
    assert table1.main(args + ["--plan"]) == 0
    assert capsys.readouterr().out.strip() == "nothing left"
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- table1 -->\nold\n<!-- /table1 -->\ny\n")
    assert table1.main(args + ["--table", "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "| point |" in text and "not run" not in text.split("| point |")[1].split("\n")[0]
    assert "old" not in text and text.startswith("x\n") and text.endswith("y\n")
    assert (tmp_path / "t1-point.png").read_bytes()[:4] == b"\x89PNG"


def test_table1_plan_projects_from_measured_rates():
    done = {"env_steps": [1000, 1000], "wall_minutes": 1.0, "budget": 600, "final_eval": {"per_seed_mean": [0, 0]}}
    results = {"cells": {"reacher": {"ISL": done}}}
    lines = table1.plan(results, ["reacher", "swimmer"], ["ISL", "PPO"], 2, {"reacher": 600, "swimmer": 3000})
    assert lines[0] == "reacher/PPO: 1,200 env steps; no rate measured yet"
    # swimmer's ISL projected from reacher's rate: 6,000 steps at 2000/60 steps/s = 3 minutes.
    assert lines[1].startswith("swimmer/ISL: 6,000 env steps; ~3 min") and "rate of reacher/ISL" in lines[1]
    # A population method without a rate: the same task's ISL rate (the same rollout engine).
    lines = table1.plan(results, ["reacher"], ["EA"], 2, {"reacher": 600})
    assert lines[0].startswith("reacher/EA: 1,200 env steps; ~1 min") and "rate of reacher/ISL" in lines[0]


def _wanted_settings(task: str, algo: str) -> dict:
    """The settings an ablation record lists (``ablation._record``), as the column runs them."""
    from benchmarks import ablation

    resolved = table1._column_settings(task, algo)
    return {k: getattr(resolved, k) for k in ablation.RECORDED_SETTINGS}


def test_table1_reuses_an_ablation_cell_only_when_it_ran_the_same_settings():
    from benchmarks import ablation

    wanted = {k: list(v) if isinstance(v, tuple) else v for k, v in _wanted_settings("hopper", "ISL").items()}
    record = {"settings": {**wanted, "env_options": None}, "budget": 4_000_000,
              "final_eval": {"per_seed_mean": [1.0] * 5}}
    results = {"cells": {"hopper": {"some-variant": record}}}
    assert table1.ablation_record("hopper", "ISL", 4_000_000, 5, results)[0] == "some-variant"
    assert table1.ablation_record("hopper", "ISL", 4_000_000, 3, results) is None  # other seeds
    assert table1.ablation_record("hopper", "ISL", 1_000_000, 5, results) is None  # other budget
    other = {**record, "settings": {**wanted, "imitate_high": 0.2}}
    assert table1.ablation_record("hopper", "ISL", 4_000_000, 5, {"cells": {"hopper": {"v": other}}}) is None
    assert table1.ablation_record("hopper", "ISL (paper)", 4_000_000, 5, results) is None
    # An older record lists fewer settings: the missing ones are its preset's.
    old = {**record, "settings": {k: v for k, v in wanted.items() if k not in ("archive_size", "p_full")}}
    assert table1.ablation_record("hopper", "ISL", 4_000_000, 5, {"cells": {"hopper": {"v": old}}})
    assert set(wanted) <= set(ablation.RECORDED_SETTINGS)


def test_table1_runs_an_isl_cell_again_once_its_column_settings_changed():
    wanted = {k: list(v) if isinstance(v, tuple) else v for k, v in _wanted_settings("hopper", "ISL").items()}
    cell = {"settings": wanted, "final_eval": {"mean": 1.0, "std": 0.0, "per_seed_mean": [1.0] * 5}, "budget": 10}
    # Before paired tests a cell's settings did not list them: such a cell ran without them.
    before = {"settings": {k: v for k, v in wanted.items() if k != "paired_tests"}, "final_eval": cell["final_eval"]}
    ea = {"final_eval": cell["final_eval"]}
    results = {"cells": {"hopper": {"ISL": cell, "ISL (paper)": before, "EA": ea}}}
    assert table1.current_cell(results, "hopper", "ISL") is cell
    assert table1.current_cell({"cells": {"hopper": {"ISL": before}}}, "hopper", "ISL") is None
    assert table1.current_cell(results, "hopper", "ISL (paper)") is None  # the paper's settings differ
    assert table1.current_cell(results, "hopper", "EA") is ea  # other columns have no ISL settings
    assert "hopper/ISL:" not in "\n".join(table1.plan(results, ["hopper"], ["ISL"], 5, {"hopper": 10}))
    assert "| hopper | not run |" in table1.markdown({"cells": {"hopper": {"ISL": before}}}, ["hopper"], ["ISL"])
    assert table1.plot_curves({"cells": {"hopper": {"ISL": before}}}, Path("."), "unused") == []  # no curve either


def test_ea_and_openes_cells_run_again_once_the_policy_they_take_from_isl_changed():
    # A cell recorded before hidden and reward_shift were listed ran the 64-64 MLP on the true reward.
    ran = {"param": "fan_in", "output_gain": 0.1, "normalize_obs": True, "common_keys": True, "hidden": None,
           "reward_shift": None}
    cell = {"settings": ran, "final_eval": {"mean": 1.0, "std": 0.0, "per_seed_mean": [1.0] * 5}}
    results = {"cells": {"reacher": {"EA": cell}, "hopper": {"EA": cell, "OpenES": cell}}}
    assert table1.current_cell(results, "reacher", "EA") is cell  # reacher's default policy is that one
    assert table1.pop_policy("hopper")["hidden"] == [] and table1.pop_policy("hopper")["reward_shift"] == 0.95
    assert table1.current_cell(results, "hopper", "EA") is None  # hopper's is linear, shifted by 0.95
    assert table1.current_cell(results, "hopper", "OpenES") is None
    today = {"cells": {"hopper": {"EA": {**cell, "settings": table1.pop_policy("hopper")}}}}
    assert table1.current_cell(today, "hopper", "EA") is not None
    # Ant's controller has a clock: a cell that acted without it (listing none) runs again; ARS, with its own
    # policy of the task's observation alone, plays without it.
    assert table1.pop_policy("ant")["clock"] == [10] and table1.pop_policy("hopper")["clock"] == []
    unclocked = {k: v for k, v in table1.pop_policy("ant").items() if k != "clock"}
    assert table1.current_cell({"cells": {"ant": {"EA": {**cell, "settings": unclocked}}}}, "ant", "EA") is None
    assert table1.current_cell({"cells": {"ant": {"EA": {**cell, "settings": table1.pop_policy("ant")}}}},
                               "ant", "EA") is not None
    assert table1._pop_settings_today("ant", "ARS", False).clock == ()
    assert table1._pop_settings_today("ant", "OpenES", False).clock == (10,)


def test_table1_refuses_unknown_names(capsys):
    assert table1.main(["--algos", "ISL,A2C"]) == 2
    assert "A2C" in capsys.readouterr().err


def test_table1_records_a_cut_cell_as_far_as_it_got_and_resumes_it(tmp_path, capsys):
    """--reached: an ISL cell cut by the time limit (after its first chunk) is recorded with its
    fresh evaluation and the steps it reached, shown short of its budget; a later call resumes it."""
    out = tmp_path / "t1.json"
    args = ["--quick", "--tasks", "point", "--algos", "ISL", "--results", str(out), "--runs", str(tmp_path / "runs")]
    assert table1.main(args + ["--time-limit", "0.0001", "--reached"]) == 0
    cell = json.loads(out.read_text())["cells"]["point"]["ISL"]
    assert cell["complete"] is False and cell["budget"] == cell["run_budget"] == 2000
    assert 0 < min(cell["env_steps"]) < 2000 and cell["final_eval"]["episodes"] == 100
    results = json.loads(out.read_text())
    assert not table1.finished(cell, 2000, 2)
    assert "M of 0.002M steps" in table1.markdown(results, ["point"], ["ISL"], quick=True)
    assert "recorded so far" in "\n".join(table1.plan(results, ["point"], ["ISL"], 2, {"point": 2000}, quick=True))
    assert table1.main(args) == 0  # resumed from the cut run's checkpoint, to the budget
    done = json.loads(out.read_text())["cells"]["point"]["ISL"]
    assert done["complete"] is True and min(done["env_steps"]) >= 2000
    assert done["generations"][0] > cell["generations"][0]
    assert "M of" not in table1.markdown(json.loads(out.read_text()), ["point"], ["ISL"], quick=True)
    # The same cell at another budget is a new run beside the first, not the first one's record.
    from benchmarks import ablation

    rec = ablation.run_isl_cell("point", "ISL", 1000, 2, tmp_path / "runs", 5, ["--episode-length", "50",
                                "--test-episodes", "2"], {})
    assert 1000 <= min(rec["env_steps"]) < min(done["env_steps"])
    assert len(list((tmp_path / "runs").glob("point--ISL/*/config.json"))) == 2
    # And at other settings (a default that moved on) too: the finished folder of the old ones is not its record.
    other = ablation.run_isl_cell("point", "ISL", 1000, 2, tmp_path / "runs", 5, ["--episode-length", "50",
                                  "--test-episodes", "2"], {"alpha_max": 0.5})
    assert other["settings"]["alpha_max"] == 0.5 and rec["settings"]["alpha_max"] != 0.5
    assert len(list((tmp_path / "runs").glob("point--ISL/*/config.json"))) == 3


def test_table1_cell_time_limit_records_each_cut_cell_and_goes_on_to_the_next(tmp_path, capsys):
    """--cell-time-limit with --reached: every cell gets its share, is recorded as far as it got
    and the call goes on; without --reached a cut cell is left for the next call, also going on."""
    out = tmp_path / "t1.json"
    args = ["--quick", "--tasks", "point", "--algos", "ISL,OpenES", "--results", str(out),
            "--runs", str(tmp_path / "runs"), "--cell-time-limit", "0.0001"]
    assert table1.main(args + ["--reached"]) == 0
    cells = json.loads(out.read_text())["cells"]["point"]
    for algo in ("ISL", "OpenES"):
        assert cells[algo]["complete"] is False and 0 < min(cells[algo]["env_steps"]) < 2000
    capsys.readouterr()
    assert table1.main(args) == 0  # not recorded again, but both cells were tried
    printed = capsys.readouterr().out
    assert printed.count("cut by the time limit; resumes next call") == 2
    assert table1.main(["--cell-time-limit", "0"]) == 2


def test_table1_a_cell_run_at_a_smaller_budget_says_so_and_is_not_done_for_the_full_one():
    fe = {"mean": -5.0, "std": 0.1, "per_seed_mean": [-5.0] * 5}
    cell = {"final_eval": fe, "env_steps": [500_000] * 5, "budget": 2_000_000, "run_budget": 500_000,
            "complete": True, "wall_minutes": 3.0, "device": "cpu:cpu"}
    assert table1.finished(cell, 500_000, 5) and not table1.finished(cell, 2_000_000, 5)
    assert not table1.finished(cell, 500_000, 6)  # fewer seeds than asked
    assert "0.50M of 2M steps" in table1.markdown({"cells": {"reacher": {"SAC": cell}}}, ["reacher"], ["SAC"])
    old = {k: v for k, v in cell.items() if k not in ("run_budget", "complete")}  # a record before these fields
    assert table1.finished({**old, "budget": 2_000_000}, 2_000_000, 5)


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


def test_table1_gradient_cell_runs_within_its_budget(tmp_path):
    out = tmp_path / "t1.json"
    args = ["--quick", "--tasks", "point", "--algos", "PPO", "--results", str(out), "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    cell = json.loads(out.read_text())["cells"]["point"]["PPO"]
    assert cell["complete"] and len(cell["final_eval"]["per_seed_mean"]) == 2 and cell["final_eval"]["episodes"] == 100
    assert cell["settings"]["library"] == "brax.training"
    assert all(0 < n <= 2000 for n in cell["env_steps"])


def test_ars_is_v2t_with_the_papers_settings_and_its_column_runs_seeds_at_once(tmp_path):
    import jax
    import jax.numpy as jnp

    assert table1.ARS_HPARAMS["hopper"] == dict(number_of_directions=8, top_directions=4, step_size=0.01,
                                                exploration_noise_std=0.025, reward_shift=1.0)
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
    out = tmp_path / "t1.json"
    args = ["--quick", "--tasks", "point", "--algos", "ARS", "--results", str(out), "--runs", str(tmp_path / "runs")]
    assert table1.main(args) == 0
    cell = json.loads(out.read_text())["cells"]["point"]["ARS"]
    fe = cell["final_eval"]
    assert cell["complete"] and len(fe["per_seed_mean"]) == 2 and fe["episodes"] == 100
    assert all(n >= 2000 for n in cell["env_steps"])
    s = cell["settings"]
    assert s["library"] == "evosax" and s["strategy"] == "ARS" and s["hidden"] == [] and s["normalize_obs"] is True
    assert s["param"] == "plain" and s["output_gain"] == 1.0  # theta is the weight matrix
    hp = s["hyperparameters"]
    assert s["pop"] == 4 and (hp["number_of_directions"], hp["top_directions"]) == (2, 1)
    # The reward terms of the fresh evaluation sum to its return.
    total = sum(np.asarray(t["per_seed_mean"]) for t in fe["terms"].values())
    np.testing.assert_allclose(total, fe["per_seed_mean"], rtol=1e-4, atol=1e-3)


def test_table1_population_cells_act_without_normalisation_where_the_default_has_none(tmp_path, monkeypatch):
    """Swimmer's default preset is the paper's reading (no observation normalisation): EA and
    OpenES act with that policy definition too (on point here, its preset changed to match)."""
    from isl_jax import settings

    monkeypatch.setitem(settings.ENV_PRESETS["default"], "point", {"normalize_obs": False})
    out = tmp_path / "t1.json"
    assert table1.main(["--quick", "--tasks", "point", "--algos", "EA", "--results", str(out),
                        "--runs", str(tmp_path / "runs")]) == 0
    cell = json.loads(out.read_text())["cells"]["point"]["EA"]
    assert cell["settings"]["normalize_obs"] is False and cell["complete"]
    assert cell["final_eval"]["episodes"] == 100 and all(-100 < m < 0 for m in cell["final_eval"]["per_seed_mean"])


def test_table1_comparison_orders_the_papers_algorithms_and_sums_isls_protocol_time():
    fe = {"mean": -5.0, "std": 0.1, "per_seed_mean": [-5.0] * 5}
    isl = {"final_eval": fe, "env_steps": [2_000_000] * 5, "budget": 2_000_000, "complete": True,
           "wall_minutes": 9.0, "device": "cpu:cpu"}
    ea = {**isl, "final_eval": {**fe, "mean": -7.0}, "complete": False, "env_steps": [1_000_000] * 5}
    ppo = {**isl, "final_eval": {**fe, "mean": -6.0}}
    results = {"cells": {"reacher": {"ISL": isl, "EA": ea, "PPO": ppo, "OpenES": {**isl, "final_eval": fe}}}}
    text = table1.comparison(results, ["reacher", "swimmer"])
    rows = {line.split(" | ")[0].strip("| "): line for line in text.splitlines() if line.startswith("| ")}
    # The paper's own order, and ours over its five algorithms only (OpenES is not one), * = short.
    assert rows["reacher"].endswith("| ISL > PPO > DDPG > EA > SAC | ISL > PPO > EA* |")
    assert rows["swimmer"].endswith("| nothing measured yet |")
    assert "1 of 2 tasks at the full budget, 9 min of wall time summed over them (reacher;" in text
    # The whole table: every column counts (OpenES too), wall time summed per device.
    assert f"The whole table: 4 of {2 * len(table1.ALGOS)} cells measured, 3 of them at the full budget" in text
    assert "0.6 h of wall time on the CPU (summed" in text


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
    assert table1.run_population("point", "ARS", budget, 2, tmp_path, 1e9, True) is not None
    ckpt = tmp_path / "point--ARS" / "carry.pkl"
    saved = pickle.loads(ckpt.read_bytes())
    _, _, _, init, _, _, _, _ = table1._pop_setup("point", "ARS", budget, 2, True)
    names = [jax.tree_util.keystr(p) for p, _ in jax.tree_util.tree_flatten_with_path(init(jax.random.key(0)))[0]]
    steps = names.index("['steps']")
    saved["leaves"][steps][1] = 0
    ckpt.write_bytes(pickle.dumps(saved))
    played = _spy_steps_played(monkeypatch)
    rec = table1.run_population("point", "ARS", budget, 2, tmp_path, 1e9, True)
    assert rec["complete"] and rec["env_steps"][0] == saved["leaves"][steps][0] and rec["env_steps"][1] >= budget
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
    fresh = table1.run_population("point", "ARS", budget, 2, tmp_path / "fresh", 1e9, True)
    assert table1.run_population("point", "ARS", budget, 2, tmp_path, 1e9, True) is not None
    ckpt = tmp_path / "point--ARS" / "carry.pkl"
    saved = pickle.loads(ckpt.read_bytes())
    ckpt.write_bytes(pickle.dumps({**saved, "policy": {**saved["policy"], "hidden": [7]},
                                   "leaves": [x * 0 + 1e3 for x in saved["leaves"]]}))
    again = table1.run_population("point", "ARS", budget, 2, tmp_path, 1e9, True)
    assert again["final_eval"]["per_seed_mean"] == fresh["final_eval"]["per_seed_mean"]


def test_ars_plays_whole_episodes_and_ea_plays_isls_moving_horizon(monkeypatch):
    """ARS keeps its own protocol (whole episodes) whatever ISL's training horizon; EA and OpenES act
    with ISL's rollout, a moving horizon included: each generation's episodes end at the horizon of
    its seed's budget progress."""
    import jax
    import jax.numpy as jnp

    from isl_jax import rollout
    from isl_jax.settings import Settings

    cut = rollout.RolloutConfig(episode_length=50, train_horizon=20, train_horizon_end=40)
    ars = table1.ars_rollout(cut, table1.ars_hparams("point", True))
    assert (ars.train_horizon, ars.train_horizon_end, ars.horizon, ars.hidden) == (0, 0, 50, ())
    real = Settings.rollout_config
    monkeypatch.setattr(Settings, "rollout_config",
                        lambda self, **kw: real(self, **kw).replace(train_horizon=20, train_horizon_end=40))
    budget = 10**6
    _, rcfg, _, init, gen, _, _, pop = table1._pop_setup("point", "EA", budget, 1, True)
    step = jax.jit(jax.vmap(lambda c: gen(c, None)[0]))
    carry = jax.vmap(init)(jax.random.key(0)[None])
    # Small weights: every agent stays in the square, so each episode runs to its horizon.
    carry = dict(carry, es=carry["es"].replace(population=0.01 * carry["es"].population))
    for progress, horizon in ((0.0, 20), (0.5, 30), (1.0 - 1e-7, 40)):
        start = dict(carry, steps=jnp.full((1,), int(progress * budget), jnp.int32))
        after = step(start)
        assert int(after["steps"][0] - start["steps"][0]) == pop * horizon
