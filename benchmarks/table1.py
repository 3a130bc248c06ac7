"""The paper's Table 1 on the report seeds: ISL's columns beside PPO, SAC, DDPG, EA, OpenES, ARS and ARS+.

Every column runs the same MJX envs (``envs.make``), the paper's step budgets and only the report seeds of
``benchmarks/seeds.py``. Each finished seed is one record, ``results/table1/<device>/<task>--<algo>--seed-<s>.json``,
headed by the fresh evaluation of its returned policy (100 episodes on ``train.eval_keys(s, 1)``'s start states,
which no training uses, the mean action, the true reward and its terms; the paper's statistic, the maximum test
return seen in training, beside it, labelled so). A cell: mean +- sample std over its seeds, the 95% interval of the
mean, Welch's test against the best column outside the ISL family. Seeds resume: ISL's are the CLI's runs in
process (``--runs``, ``--time-limit``), evosax's (EA, OpenES, ARS) vmapped and checkpointed after each chunk; a PPO,
SAC or DDPG seed restarts if cut (DDPG's seeds on a GPU: vmapped in one program).

    python -m benchmarks.table1 --tasks reacher --algos ISL,EA,OpenES --time-limit 60   # --plan: what is left
    python -m benchmarks.table1 --tasks hopper --algos SAC --seed 1002 --seeds 1    # one seed (one process each)
    python -m benchmarks.table1 --table --readme docs/table1.md --summary README.md   # tables and curves
    python -m benchmarks.table1 --quick --tasks point --seeds 2                   # small budgets (CPU smoke)

How each column runs, and what makes the comparison fair: docs/table1.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import harness
from benchmarks import seeds as report
from isl_jax.values import SettingsError

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
# The table's cells as data: columns, the ISL columns' settings, the baselines' hyperparameters, the paper's table.
CELLS = json.loads((Path(__file__).parent / "cells" / "table1.json").read_text())
_data = lambda name: {k: v for k, v in CELLS[name].items() if k not in ("note", "fields")}  # noqa: E731
TASKS, ALGOS, PAPER_ALGOS = tuple(CELLS["tasks"]), tuple(CELLS["columns"]), tuple(CELLS["paper_columns"])
ISL_COLUMNS = _data("isl_columns")  # CLI settings over the default preset
ARS_PLUS_OF = CELLS["ars_plus_of"]  # the column whose extras ARS+ takes (issue U: the recipe against ARS+)
POP_LARGE = CELLS["pop_large"]  # ISL-large, EA and OpenES
POPULATION_ALGOS = ("EA", "OpenES", "ARS", "ARS+")  # evosax's, in one jitted loop over vmapped seeds
CURVE_EPISODES = 10  # fresh episodes per curve point of EA and OpenES (counted for nobody)
PPO_HPARAMS, SAC_HPARAMS, PAPER_MAXIMUM = _data("ppo"), _data("sac"), _data("paper_maximum")
# ARS (evosax's, ``ars_strategy``: a linear policy from zeros, observation normalisation) with the ARS paper's
# per-task settings.
ARS_HPARAMS = {task: dict(zip(CELLS["ars"]["fields"], row, strict=True)) for task, row in _data("ars").items()}


def ars_hparams(task: str, quick: bool = False) -> dict:
    """ARS's settings on ``task``; a task ARS's paper leaves out (reacher, humanoid, pusher, UR3) takes hopper's
    directions, step and noise, and ARS's shift rule: the task's alive bonus (``envs.facts``: 0 for reacher, 5 for
    humanoid); a quick run has two directions, its best one kept."""
    if task in ARS_HPARAMS:
        hp = dict(ARS_HPARAMS[task])
    else:
        from envs import facts

        hp = {**ARS_HPARAMS["hopper"], "reward_shift": facts.facts(task).alive_bonus}
    if quick:
        hp.update(number_of_directions=2, top_directions=1)
    return hp


def ars_strategy(hp: dict, solution):
    """evosax's ARS as ARS V2-t: N antithetic directions θ ± ν δ, the b best by max(r+, r-) kept,
    θ += α / (b σ_R) Σ (r+ - r-) δ (σ_R: the std of those 2b returns; plain SGD at step α)."""
    import evosax.algorithms as ea
    import optax

    n, b = hp["number_of_directions"], hp["top_directions"]
    strategy = ea.ARS(2 * n, solution, optimizer=optax.sgd(hp["step_size"]),
                      std_schedule=optax.constant_schedule(hp["exploration_noise_std"]))
    strategy.elite_ratio = (b + 0.5) / n  # evosax keeps int(ratio * 2N // 2) = b directions
    assert strategy.num_elites == b
    return strategy


slug = report.slug


# ISL: training jobs (the CLI's runs, in process). What --quick changes in an ISL column's runs:
QUICK_ISL = {"episode_length": 50, "test_episodes": 2}


def _column_settings(task: str, algo: str, quick: bool = False):
    from isl_jax.settings import Settings

    return Settings.from_dict({"env": task, **isl_column(task, algo), **(QUICK_ISL if quick else {})})


def isl_column(task: str, algo: str) -> dict:
    """An ISL column's settings on ``task``: ``ISL_COLUMNS``'s, except that ISL-large keeps a centre's
    shape where the task's entry follows one (one learner, one self-study agent, the rest its pairs)."""
    from isl_jax.settings import Settings

    column = dict(ISL_COLUMNS[algo])
    if algo == "ISL-large" and Settings(env=task).centre_step:
        column["split"] = f"1,{POP_LARGE - 2},1"
    return column


def ran_column_settings(task: str, algo: str, rec: dict, quick: bool = False) -> bool:
    """Whether an ISL run record (an ablation cell or an ISL column's) ran this column's settings
    as they stand today."""
    # The record's settings read as a run folder's: a setting an older record does not list is
    # what a run folder of that time resumes with, the rest of its preset filled in.
    from isl_jax.presets import retired_used

    if retired_used(rec.get("settings", {})):
        return False
    ran = harness.run_settings(task, rec.get("settings", {}))
    wanted = _column_settings(task, algo, quick)
    # A preset only fills the other settings: those are compared.
    return all(getattr(ran, k) == getattr(wanted, k) for k in harness.RECORDED_SETTINGS if k not in ("preset", "seed"))


# What EA and OpenES take from ISL's default settings (their policy and training fitness), as a record lists it.
POP_POLICY = ("param", "output_gain", "normalize_obs", "common_keys", "hidden", "reward_shift")


def _policy_of(rcfg, clock=(), symmetry="none") -> dict:
    """The ``POP_POLICY`` entries of a rollout config, the controller's clock and the policy's symmetry."""
    out = {k: list(getattr(rcfg, k)) if k == "hidden" else getattr(rcfg, k) for k in POP_POLICY}
    return {**out, "clock": list(clock), "symmetry": symmetry}


def _pop_settings_today(task: str, algo: str, quick: bool):
    """The settings a population cell takes from ISL's: ISL's own for EA and OpenES; ARS's without the
    controller's clock (ARS acts with its own policy of the task's observation alone); ARS+'s those of the ISL
    column's preset as they are (its extras: ``ars_plus_rollout``)."""
    import dataclasses

    from isl_jax.settings import Settings

    of = {"preset": ISL_COLUMNS[ARS_PLUS_OF]["preset"]} if algo == "ARS+" else {}
    settings = Settings(env=task, episode_length=50 if quick else None, **of)
    return dataclasses.replace(settings, clock=(), symmetry="none") if algo == "ARS" else settings


def pop_policy(task: str, quick: bool = False) -> dict:
    """The policy definition and training fitness EA and OpenES run on ``task`` today: ISL's."""
    settings = _pop_settings_today(task, "EA", quick)
    return _policy_of(settings.rollout_config(), settings.clock, settings.symmetry)


def ars_rollout(rcfg, hp: dict):
    """ARS's rollout from ISL's: its own policy (theta the weight matrix of a linear policy, so ARS's
    steps and noise are in weight units; observation normalisation; the mean action), its own shift,
    whole episodes (ISL's training horizon is ISL's, not ARS's protocol) and, as ARS runs, each rollout
    from a start state of its own."""
    return rcfg.replace(hidden=(), param="plain", output_gain=1.0, normalize_obs=True, noise="none",
                        reward_shift=hp["reward_shift"], train_horizon=0, common_keys=False)


def ars_plus_rollout(rcfg, hp: dict, settings):
    """ARS+ (issue T's control): ARS's policy (linear from zeros, observation normalisation, the mean action),
    directions, top directions, step and noise, with every extra the task's ISL entry has beside its search:
    its controller's clock and policy symmetry (``settings.make_env``, ``rcfg.symmetry``), its training shift
    and training horizon, its start states (each antithetic pair a start state of its own where the entry gives
    its pairs one: ``--pair-starts``; else as the entry's generations share them) and its final selection
    (``ars_plus_candidates``)."""
    n = hp["number_of_directions"]
    groups = tuple(range(1, n + 1)) * 2 if settings.pair_starts else ()  # evosax's pair j: rows j and j + n
    return rcfg.replace(hidden=(), param="plain", output_gain=1.0, normalize_obs=True, noise="none", key_groups=groups)


def selection_reserve(task: str, algo: str, budget: int, quick: bool) -> int:
    """The env steps a cell keeps for its final selection (ARS+'s, as the task's ISL entry has one), at most
    half the budget; 0 for every other column."""
    if algo != "ARS+":
        return 0
    settings = _pop_settings_today(task, algo, quick)
    return min(settings.final_select_steps(), budget // 2)


def _pop_setup(task, algo, budget, seeds, quick, ars=None):
    import evosax.algorithms as ea
    import jax
    import jax.numpy as jnp
    import optax

    from isl_jax import normalizer, rollout

    settings = _pop_settings_today(task, algo, quick)
    # ISL's default policy and rollout (its clock too), one training episode per agent; ARS its own policy (linear,
    # from zeros, normalised observations, deterministic) and training shift, in the same rollout.
    rcfg = settings.rollout_config().replace(episodes=1)
    hp = {**ars_hparams(task, quick), **(ars or {})} if algo in ("ARS", "ARS+") else None  # ars: the race's
    if algo == "ARS":
        rcfg = ars_rollout(rcfg, hp)
    elif algo == "ARS+":
        rcfg = ars_plus_rollout(rcfg, hp, settings)
    budget = budget - selection_reserve(task, algo, budget, quick)  # training's
    env = settings.make_env()
    policy = rollout.policy_for(env, rcfg)
    fit = rollout.fitness_fn(env, rcfg)
    pop = 16 if quick else POP_LARGE
    dummy = jnp.zeros(policy.dim)
    if algo == "OpenES":
        strategy = ea.Open_ES(pop, dummy, optimizer=optax.adam(1e-2), std_schedule=optax.constant_schedule(0.05))
    elif algo in ("ARS", "ARS+"):
        pop = 2 * hp["number_of_directions"]  # antithetic pairs
        strategy = ars_strategy(hp, dummy)
    else:
        strategy = ea.SimpleGA(pop, dummy, std_schedule=optax.constant_schedule(0.1))
    params = strategy.default_params

    def init(key):
        k1, k2 = jax.random.split(key)
        if algo in ("ARS", "ARS+"):
            state = strategy.init(k2, jnp.zeros(policy.dim), params)
        elif algo == "OpenES":
            state = strategy.init(k2, jax.random.normal(k1, (policy.dim,)), params)
        else:
            state = strategy.init(k2, jax.random.normal(k1, (pop, policy.dim)), jnp.full((pop,), jnp.inf), params)
        stats = normalizer.init(policy.observation_size)
        return {"es": state, "stats": stats, "steps": jnp.zeros((), jnp.int32),
                "best": jnp.zeros(policy.dim), "best_fit": jnp.array(-jnp.inf), "best_stats": stats,
                "key": jax.random.key_data(jax.random.fold_in(key, 1))}

    def gen(c, _):
        key, k_ask, k_eval, k_tell = jax.random.split(jax.random.wrap_key_data(c["key"]), 4)
        x, es = strategy.ask(k_ask, c["es"], params)
        active = c["steps"] < budget
        # A seed past its budget plays no episode: vmapped beside it, the others' early exit then
        # waits only for their own episodes (their numbers are the same either way).
        out = fit(k_eval, x, obs_stats=c["stats"] if rcfg.normalize_obs else None, skip=~active)
        returns, used = out[0], out[1]
        stats = normalizer.merge(c["stats"], out[2]) if rcfg.normalize_obs else c["stats"]  # (unused then)
        returns = jnp.where(jnp.isfinite(returns), returns, -jnp.inf)
        es, _ = strategy.tell(k_tell, x, -returns, es, params)  # evosax minimises
        i = jnp.argmax(returns)
        better = returns[i] > c["best_fit"]
        new = {"es": es, "stats": stats, "steps": c["steps"] + jnp.sum(used),
               "best": jnp.where(better, x[i], c["best"]), "best_fit": jnp.maximum(returns[i], c["best_fit"]),
               "best_stats": jax.tree.map(lambda n, o: jnp.where(better, n, o), c["stats"], c["best_stats"]),
               "key": jax.random.key_data(key)}
        return jax.tree.map(lambda n, o: jnp.where(active, n, o), new, c), None

    def returned(c):
        """OpenES returns its search mean (with the latest statistics); EA its fittest agent
        (with the statistics it was evaluated with). Neither needs extra episodes to choose it.
        Without observation normalisation (swimmer's default), no statistics."""
        searched = algo in ("OpenES", "ARS", "ARS+")
        theta, stats = (c["es"].mean, c["stats"]) if searched else (c["best"], c["best_stats"])
        return theta, stats if rcfg.normalize_obs else None

    per_gen = pop * rcfg.episode_length
    return env, rcfg, policy, init, gen, returned, per_gen, pop


_STRATEGY = {"EA": "SimpleGA", "OpenES": "Open_ES", "ARS": "ARS", "ARS+": "ARS"}


def _pop_settings(task: str, algo: str, quick: bool) -> dict:
    """What a population cell's record says of its strategy beyond the policy and population."""
    if algo in ("ARS", "ARS+"):
        out = {"init": "theta = 0", "policy": "linear, from zeros",
               "version": "ARS V2-t (observation normalisation, top b)", "hyperparameters": ars_hparams(task, quick),
               "returned": "search mean"}
        if algo == "ARS+":
            s = _pop_settings_today(task, algo, quick)
            out["extras"] = {"of": f"the ISL column's preset ({s.preset})", "clock": list(s.clock),
                             "symmetry": s.symmetry, "reward_shift": s.reward_shift, "train_horizon": s.train_horizon,
                             "pair_starts": s.pair_starts, "final_select": s.final_select,
                             "candidates": s.archive_size if s.final_select else 0}
            if s.final_select:
                out["returned"] = (f"the best by {s.final_select} selection episodes each of the search means at the "
                                   f"last {s.archive_size} chunk ends")
        return out
    if algo == "OpenES":
        return {"init": "theta ~ N(0, 1)", "optimizer": "adam 1e-2", "sigma": 0.05, "returned": "search mean"}
    return {"init": "theta ~ N(0, 1)", "sigma": 0.1, "returned": "fittest agent by training return"}


def seed_record(task, algo, seed, budget, env_steps, wall_seconds, device, ev, curve, curve_kind, max_note,
                settings, complete=True, **more) -> dict:
    """One report seed's record: its fresh evaluation ``ev``, the paper's statistic (the best point of ``curve``,
    ``[[steps, return]]``, what ``max_note`` says it is), the settings it ran, any XLA GPU flags, and ``more``."""
    finite = [y for _, y in curve if y is not None and math.isfinite(y)]
    gpu_flags = [f for f in os.environ.get("XLA_FLAGS", "").split() if f.startswith("--xla_gpu")]
    return {"task": task, "algo": algo, "seed": seed, "train_seeds": [seed], "budget": budget,
            "env_steps": env_steps, "complete": complete, "wall_seconds": wall_seconds, "device": device, "eval": ev,
            "paper_max_test_return": max(finite, default=None), "paper_max_note": max_note, "settings": settings,
            **more, **({"xla_gpu_flags": gpu_flags} if gpu_flags else {}),
            "curve": {"kind": curve_kind, "points": curve}}


def run_population(task, algo, budget, seed_list, runs: Path, minutes, quick) -> list[dict] | None:
    """The report seeds ``seed_list`` of an evosax cell, vmapped in one program, resumed from their carry;
    their seed records, or None if cut by the time limit (the carry kept for the next call)."""
    import jax
    import jax.numpy as jnp

    from isl_jax.train import device_name, evaluate_policies

    seeds = len(seed_list)
    env, rcfg, _, init, gen, returned, per_gen, pop = _pop_setup(task, algo, budget, seeds, quick)
    reserve = selection_reserve(task, algo, budget, quick)
    train_budget = budget - reserve
    keep = _pop_settings_today(task, algo, quick).archive_size if reserve else 0  # ARS+'s selection candidates
    folder = runs / f"{task}--{slug(algo)}--{'-'.join(map(str, seed_list))}"
    folder.mkdir(parents=True, exist_ok=True)
    ckpt = folder / "carry.pkl"
    gens_total = -(-train_budget // per_gen)
    chunk = max(1, gens_total // 20)
    # Seed s trains from fold_in(key(s), 0), the CLI's key for --seed s --seeds 1.
    keys = jnp.stack([jax.random.fold_in(jax.random.key(s), 0) for s in seed_list])
    final_keys = jnp.stack([eval_seed_key(s) for s in seed_list])
    carry = jax.vmap(init)(keys)
    today = _pop_settings_today(task, algo, quick)
    policy = _policy_of(rcfg, today.clock, today.symmetry)
    saved = {"curve": [], "run_seconds": 0.0, "jit_seconds": 0.0, "budget": budget, "policy": policy, "candidates": []}
    if ckpt.is_file():
        old = pickle.loads(ckpt.read_bytes())
        if old.get("budget") == budget and old.get("policy") == policy:  # else: start again
            saved = {"candidates": [], **old}
            carry = jax.tree.unflatten(jax.tree.structure(carry), [jnp.asarray(x) for x in saved.pop("leaves")])
    t0 = time.time()
    step = jax.jit(jax.vmap(lambda c: jax.lax.scan(gen, c, None, chunk)[0]))
    compiled = step.lower(carry).compile()
    test = jax.jit(lambda th, k, st: evaluate_policies(env, rcfg, th, k, CURVE_EPISODES, st)[0])
    saved["jit_seconds"] += time.time() - t0
    t_end = time.time() + 60 * minutes
    while not bool(np.all(np.asarray(carry["steps"]) >= train_budget)):
        if time.time() > t_end:
            return None
        t = time.time()
        active = np.flatnonzero(np.asarray(carry["steps"]) < train_budget)
        if len(active) == seeds:
            carry = compiled(carry)
        else:
            # Once a seed is done, the others one at a time (one more compile, a batch of one): a vmapped
            # batch steps every row until its longest episode ends, so a seed whose episodes end early
            # (an ant that flips) would wait on another's 1,000-step ones, chunk after chunk.
            for i in active:
                part = step(jax.tree.map(lambda x, i=i: x[i:i + 1], carry))
                carry = jax.tree.map(lambda x, y, i=i: x.at[i:i + 1].set(y), carry, part)
        jax.block_until_ready(carry["steps"])
        saved["run_seconds"] += time.time() - t
        theta, stats = jax.vmap(returned)(carry)
        # Curve points on start states of the final evaluation's stream, folded apart from its own.
        point_keys = jax.vmap(lambda k: jax.random.fold_in(k, len(saved["curve"]) + 1))(final_keys)
        ys = np.asarray(test(theta, point_keys, stats)).mean(1)
        saved["curve"].append([np.asarray(carry["steps"]).tolist(), ys.tolist()])
        if reserve:  # ARS+'s final selection: the search means (and statistics) at the last chunk ends
            kept = saved["candidates"] + [jax.tree.map(np.asarray, (theta, stats))]
            saved["candidates"] = kept[-keep:]
        leaves = [np.asarray(x) for x in jax.tree.leaves(carry)]
        tmp = ckpt.with_suffix(".tmp")
        tmp.write_bytes(pickle.dumps({**saved, "leaves": leaves}))
        tmp.replace(ckpt)
    theta, stats = jax.vmap(returned)(carry)
    steps = np.asarray(carry["steps"])
    selection = None
    if reserve:
        theta, stats, selection, used = _select(env, rcfg, saved["candidates"], seed_list, task, quick)
        steps = steps + used
    t = time.time()
    returns, lengths, terms = jax.jit(lambda th, st: evaluate_policies(env, rcfg, th, final_keys, 100, st))(
        theta, stats)
    steps = steps.tolist()
    seconds = time.time() - t
    settings = {"library": "evosax", "strategy": _STRATEGY[algo], "pop": pop, **policy,
                **_pop_settings(task, algo, quick)}
    out = []
    for i, seed in enumerate(seed_list):
        curve = [[c[0][i], c[1][i]] for c in saved["curve"]]
        ev = seed_eval(returns[i], lengths[i], {k: v[i] for k, v in terms.items()})
        # Complete: the loop above ends when every seed's training has (ARS+'s selection episodes after it may
        # end early and spend less than the budget kept for them).
        out.append(seed_record(
            task, algo, seed, budget, steps[i], (saved["run_seconds"] + saved["jit_seconds"]) / seeds, device_name(),
            {**ev, "keys": eval_seed_note(seed), "seconds": seconds / seeds}, curve,
            f"fresh evaluation, {CURVE_EPISODES} episodes",
            f"the best curve point ({CURVE_EPISODES} fresh episodes each, after every chunk)", settings,
            seeds_together=list(seed_list),
            **({"final_select": {k: v[i] for k, v in selection.items()}} if selection else {})))
    return out


def _select(env, rcfg, candidates, seed_list, task, quick):
    """ARS+'s final selection, as the task's ISL entry makes its own: each candidate (``[K]`` of (theta [S, D],
    stats)) plays the entry's ``final_select`` episodes, the mean action, the true reward, on seed s's selection
    keys (``train.select_keys(s, 1)``, apart from training and the final evaluation); the best mean is returned.
    Returns (theta [S, D], stats, the record per seed, the env steps it used per seed)."""
    import jax
    import jax.numpy as jnp

    from isl_jax.train import evaluate_policies, select_keys

    episodes = _pop_settings_today(task, "ARS+", quick).final_select
    keys = jnp.stack([select_keys(s, 1)[0] for s in seed_list])
    thetas = jnp.stack([jnp.asarray(c[0]) for c in candidates])  # [K, S, D]
    stats = jax.tree.map(lambda *x: jnp.stack([jnp.asarray(a) for a in x]), *[c[1] for c in candidates])
    run = jax.jit(lambda th, st: evaluate_policies(env, rcfg, th, keys, episodes, st)[:2])
    means, used = [], []
    for k in range(len(candidates)):
        ret, n = run(thetas[k], jax.tree.map(lambda x, k=k: x[k], stats))
        means.append(np.asarray(ret).mean(1))
        used.append(np.asarray(n).sum(1))
    means = np.stack(means)  # [K, S]
    pick = means.argmax(0)
    theta = thetas[pick, np.arange(len(seed_list))]
    picked_stats = jax.tree.map(lambda x: x[pick, np.arange(len(seed_list))], stats)
    record = {"picked": pick.tolist(), "means": means.T.tolist(), "episodes": [episodes] * len(seed_list)}
    return theta, picked_stats, record, np.sum(used, axis=0).astype(int)


# Gradient methods: brax's PPO and SAC, our DDPG; seed by seed.


def _patch_jax_for_brax():
    """brax 0.14.2's trainers call ``jax.device_put_replicated``, removed in jax 0.10: its drop-in (a device axis)."""
    import jax
    import jax.numpy as jnp

    if not hasattr(jax, "device_put_replicated"):
        jax.device_put_replicated = lambda x, devices: jax.tree.map(
            lambda a: jnp.stack([jnp.asarray(a)] * len(devices)), x)


def ppo_hparams(task: str) -> dict:
    """brax's PPO settings for ``task`` (halfcheetah's where the notebook has none)."""
    return dict(PPO_HPARAMS.get(task, PPO_HPARAMS["halfcheetah"]))


def ppo_schedule(budget: int, hp: dict, max_evals: int = 20) -> tuple[int, int]:
    """``(num_timesteps, num_evals)`` for brax's PPO that keep it within ``budget`` env steps.

    brax runs ``num_evals - 1`` epochs of ``ceil(num_timesteps / ((num_evals - 1) * S))`` training
    steps of ``S = batch_size * unroll_length * num_minibatches`` env steps each, so with 20
    evaluations it takes at least 19 S (7.8M steps with reacher's settings, against a 2M budget).
    Here: the most whole training steps K = budget // S (at least one), split into the epoch count
    E <= max_evals - 1 that uses most of them (E * (K // E), the larger E on a tie)."""
    s = hp["batch_size"] * hp["unroll_length"] * hp["num_minibatches"]
    k = max(1, budget // s)
    e = max(range(1, min(max_evals - 1, k) + 1), key=lambda e: (e * (k // e), e))
    return e * (k // e) * s, e + 1


def _gradient_seeds(env, task, algo, budget, length, seeds, quick):
    """Train ``seeds`` (one, or DDPG's several side by side in one program); for each, (act(obs) -> mean action,
    curve [(steps, return)], hyperparameters)."""
    curves, t0 = [[] for _ in seeds], time.time()

    def progress(step, metrics):
        for s, c, r in zip(seeds, curves, np.ravel(metrics.get("eval/episode_reward", np.nan)), strict=True):
            c.append([int(step), float(r)])
            print(f"{task}/{algo} seed {s}: {int(step):,} steps, eval {r:.1f}, {time.time() - t0:.0f} s", flush=True)

    if algo == "DDPG":
        from benchmarks.baselines import ddpg

        cfg = ddpg.DDPGConfig()
        if quick:
            cfg = dataclasses.replace(cfg, num_envs=8, updates_per_iteration=1, batch_size=32, warmup_steps=200)
        trained = ddpg.train(env, budget, length, seeds if len(seeds) > 1 else seeds[0], cfg,
                             num_evals=6 if quick else 20, eval_episodes=CURVE_EPISODES, progress_fn=progress)
        actor, hp = ddpg.Actor(env.action_size), dataclasses.asdict(cfg)
        return [(lambda obs, p=p: actor.apply(p, obs), c, hp)
                for p, c in zip(trained if len(seeds) > 1 else [trained], curves, strict=True)]
    (seed,) = seeds
    _patch_jax_for_brax()
    if algo == "PPO":
        from brax.training.agents.ppo import train as trainer

        hp = ppo_hparams(task)
    else:
        from brax.training.agents.sac import train as trainer

        hp = dict(SAC_HPARAMS.get(task, SAC_HPARAMS["hopper"]))
    if quick:
        hp.update(num_envs=16, batch_size=16)
        if algo == "PPO":
            hp.update(num_minibatches=4, unroll_length=5, num_updates_per_batch=1)
        else:
            hp.update(min_replay_size=64, max_replay_size=4096, grad_updates_per_step=1)
    num_timesteps, num_evals = budget, 6 if quick else 20
    if algo == "PPO":
        num_timesteps, num_evals = ppo_schedule(budget, hp, num_evals)
    make_policy, params, _ = trainer.train(
        environment=env, num_timesteps=num_timesteps, episode_length=length, num_evals=num_evals,
        num_eval_envs=CURVE_EPISODES, normalize_observations=True, action_repeat=1, seed=seed,
        deterministic_eval=True, progress_fn=progress, **hp)
    policy = make_policy(params, deterministic=True)
    import jax

    return [((lambda obs: policy(obs, jax.random.key(0))[0]), curves[0], hp)]


def eval_seed_key(seed: int):
    """The final evaluation's key of report seed ``seed``: ``train.eval_keys(seed, 1)[0]``, the CLI's for
    ``--seed seed --seeds 1``."""
    from isl_jax.train import eval_keys

    return eval_keys(seed, 1)[0]


def eval_seed_note(seed: int) -> str:
    from isl_jax.train import EVAL_TAG

    return f"seed index 0: fold_in(fold_in(key({seed}), {EVAL_TAG}), 0), never used in training; mean action"


def evaluate_act(env, act, key, length: int, episodes: int = 100) -> dict:
    """``episodes`` fresh episodes of ``act(obs)`` (the mean action) from ``key``, the task's own
    reward: a seed record's ``eval`` (returns, lengths and every reward term, per episode)."""
    import jax

    from isl_jax import rollout

    def one(k):
        ep = rollout.play(k, env, lambda _, obs: act(obs), length, terms=True)
        return ep.ret, ep.steps, ep.terms

    ret, steps, terms = jax.jit(jax.vmap(one))(jax.random.split(key, episodes))
    return seed_eval(ret, steps, terms)


def seed_eval(returns, steps, terms) -> dict:
    """One seed's final evaluation from its episodes (``[N]`` each): the mean and std of the return over
    the episodes, the mean length and each reward term's mean per-episode sum."""
    returns = np.asarray(returns, float)
    return {"episodes": int(returns.size), "mean": float(returns.mean()), "std": float(returns.std()),
            "length": float(np.mean(steps)), "terms": {k: float(np.mean(v)) for k, v in sorted(terms.items())}}


def run_gradient_seeds(task, algo, budget, seeds, quick, length) -> list[dict]:
    """Report seeds of a gradient method, trained (one, or DDPG's several in one program: their records say so,
    each the program's wall time over the seeds, as the population cells') and evaluated: their seed records."""
    import envs
    from isl_jax.train import device_name

    env, t0 = envs.make(task), time.time()
    trained = _gradient_seeds(env, task, algo, budget, length, seeds, quick)
    train_s, recs = (time.time() - t0) / len(seeds), []
    for s, (act, curve, hp) in zip(seeds, trained, strict=True):
        t = time.time()
        ev = evaluate_act(env, act, eval_seed_key(s), length)
        recs.append(seed_record(task, algo, s, budget, curve[-1][0] if curve else 0, train_s, device_name(),
            {**ev, "keys": eval_seed_note(s), "seconds": time.time() - t}, curve,
            f"the trainer's evaluations, {CURVE_EPISODES} episodes",
            f"the best of the trainer's evaluations ({CURVE_EPISODES} episodes each, deterministic)",
            {"library": "benchmarks/baselines/ddpg.py" if algo == "DDPG" else "brax.training", "hyperparameters": hp,
             "normalize_obs": algo != "DDPG", "returned": "the final parameters, mean action"},
            **({"seeds_together": list(seeds)} if len(seeds) > 1 else {})))
    return recs


def run_isl_seed(task, algo, budget, seed, runs: Path, minutes, quick) -> dict | None:
    """One report seed of an ISL column: the run of ``--seed seed --seeds 1`` (resumed if its folder
    exists); its seed record, or None if cut by the time limit."""
    from isl_jax.sections import section_options

    extra = section_options(QUICK_ISL) if quick else []
    rec = harness.run_isl_cell(task, f"{slug(algo)}-seed-{seed}", budget, 1, runs, minutes, extra,
                                {**isl_column(task, algo), "seed": seed})
    if rec is None:
        return None
    fe = rec["final_eval"]  # a one-seed run's (summary.json's format)
    ev = {"episodes": fe["episodes"], "mean": fe["per_seed_mean"][0], "std": fe["per_seed_std"][0],
          "length": fe["length"]["per_seed_mean"][0] if "length" in fe else None,
          "terms": {k: v["per_seed_mean"][0] for k, v in fe.get("terms", {}).items()}, "keys": fe.get("keys")}
    curve = next(iter(rec.get("archived_curve", {}).values()), [])
    return seed_record(
        task, algo, seed, budget, rec["env_steps"][0], rec["run_seconds"] + rec["jit_seconds"], rec["device"], ev,
        curve, "archived best test return",
        "the archive's best test return over training (5 test episodes per generation)", rec["settings"],
        complete=rec.get("complete", True), generations=rec["generations"])


def seed_done(folder: Path, task: str, algo: str, seed: int, budget: int, quick: bool = False) -> bool:
    """Whether ``folder`` holds a finished record of this seed at ``budget`` steps or more, of the column's
    settings as they stand today (an ISL column's or the policy EA and OpenES take from ISL's)."""
    rec = report.load_seed(folder, task, algo, seed)
    if rec is None or not rec.get("complete") or rec.get("budget", 0) < budget:
        return False
    return _current(rec, quick)


def run_seeds(task, algo, budget, todo, folder: Path, runs: Path, minutes, quick) -> int:
    """Run the report seeds ``todo`` of one cell, saving each finished seed's record under ``folder``;
    the number saved. A gradient seed starts only if the time left covers the last one's measured time."""
    import jax

    import envs

    length = 50 if quick else envs.spec(task).episode_length
    t_end = time.time() + 60 * minutes
    if algo in POPULATION_ALGOS or algo == "DDPG" and len(todo) > 1 and jax.default_backend() != "cpu":
        recs = (run_population(task, algo, budget, todo, runs, minutes, quick) or [] if algo in POPULATION_ALGOS
                else run_gradient_seeds(task, algo, budget, list(todo), quick, length))  # DDPG's, on a GPU
        for rec in recs:
            report.save_seed(folder, rec)
        return len(recs)
    n, last = 0, 0.0
    for seed in todo:
        left = (t_end - time.time()) / 60
        if time.time() + last > t_end or left <= 0:
            break
        if algo in ISL_COLUMNS:
            rec = run_isl_seed(task, algo, budget, seed, runs, left, quick)
        else:
            (rec,) = run_gradient_seeds(task, algo, budget, [seed], quick, length)
        if rec is None:
            break
        report.save_seed(folder, rec)
        last, n = rec["wall_seconds"], n + 1
    return n


# Cells from seed records; statistics; tables.


def entry_label(task: str, algo: str = "ISL") -> str:
    """What an ISL-family column runs on ``task``, named for it: the column's name where the paper's
    styles drive the search (the group follows its best performer); "<column> + ARS update" where a
    centre moves by its antithetic pairs' estimate, with the share of the population each part controls."""
    s = _column_settings(task, algo)
    if not s.centre_step:
        return algo
    learn, pairs, self_study = s.split
    return (f"{algo} + ARS update ({pairs} of {s.pop} agents antithetic pairs about a centre moved by their "
            f"estimate; {learn} learning, {self_study} self-study)")


def _current(rec: dict, quick: bool) -> bool:
    """Whether a seed record ran its column's settings as they stand today."""
    task, algo = rec["task"], rec["algo"]
    if algo in ("EA", "OpenES"):
        today = pop_policy(task, quick)
        return {k: rec["settings"].get(k) for k in today} == today
    if algo in ISL_COLUMNS:
        return ran_column_settings(task, algo, rec, quick)
    if algo == "ARS":  # a record from the time ARS's rollouts shared one start state per iteration is another variant
        return rec["settings"].get("common_keys") is False
    if algo == "ARS+":  # the extras of the task's ISL entry as they stand today
        return rec["settings"].get("extras") == _pop_settings(task, algo, quick)["extras"]
    return True


def assemble(records, quick: bool = False) -> dict:
    """Cells ``{"cells": {task: {algo: cell}}}`` from seed records: each cell its report seeds' records (one per
    seed, the first found; records of other seeds or of a column's former settings left out)."""
    by_cell = {}
    for rec in records:
        if report.is_report(rec["seed"]) and _current(rec, quick):
            by_cell.setdefault((rec["task"], rec["algo"]), {}).setdefault(rec["seed"], rec)
    cells = {}
    for (task, algo), recs in by_cell.items():
        cells.setdefault(task, {})[algo] = cell_of([recs[k] for k in sorted(recs)])
    return {"cells": cells}


def interval(values, level: float = 0.95) -> tuple[float, float]:
    """The t interval of the mean of ``values`` (sample std, n - 1 degrees of freedom); nan for one value."""
    from scipy import stats

    x = np.asarray(values, float)
    if len(x) < 2:
        return float("nan"), float("nan")
    half = stats.t.ppf(0.5 + level / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return float(x.mean() - half), float(x.mean() + half)


def welch(a, b) -> float:
    """The two-sided p-value of Welch's t test of ``a``'s mean against ``b``'s (nan below two values each)."""
    from scipy import stats

    if len(a) < 2 or len(b) < 2:
        return float("nan")
    return float(stats.ttest_ind(np.asarray(a, float), np.asarray(b, float), equal_var=False).pvalue)


def _spread(values) -> dict:
    x = np.asarray(values, float)
    return {"per_seed_mean": x.tolist(), "mean": float(x.mean()),
            "std": float(x.std(ddof=1)) if len(x) > 1 else float("nan")}


def cell_of(recs: list[dict]) -> dict:
    """One cell from its seeds' records: per seed the fresh evaluation's mean; over seeds the mean, the
    sample std (ddof 1) and the 95% t interval of the mean; the reward terms and length the same way."""
    evs = [r["eval"] for r in recs]
    fe = {**_spread([e["mean"] for e in evs]), "episodes": min(e["episodes"] for e in evs),
          "ci95": interval([e["mean"] for e in evs]), "keys": [e["keys"] for e in evs]}
    if all(e.get("length") is not None for e in evs):
        fe["length"] = _spread([e["length"] for e in evs])
    names = sorted(set.intersection(*(set(e.get("terms", {})) for e in evs)))
    fe["terms"] = {k: _spread([e["terms"][k] for e in evs]) for k in names}
    return {"task": recs[0]["task"], "algo": recs[0]["algo"], "final_eval": fe,
            "train_seeds": [r["seed"] for r in recs], "budget": recs[0]["budget"],
            "env_steps": [r["env_steps"] for r in recs],
            "complete": all(r["complete"] for r in recs), "wall_minutes": sum(r["wall_seconds"] for r in recs) / 60,
            "device": ", ".join(sorted({r["device"] for r in recs})), "settings": recs[0]["settings"],
            "paper_max_test_return": [r.get("paper_max_test_return") for r in recs],
            "curve": {"kind": recs[0]["curve"]["kind"], "points": {str(r["seed"]): r["curve"]["points"] for r in recs}}}


def steps_due(algo: str, task: str, budget: int) -> int:
    """The env steps a cell at ``budget`` is due: the budget, except PPO's, which is as many as brax's schedule
    fits into it (whole training steps of its batch, ``ppo_schedule``), and an ISL column's with a final
    selection, whose training is due the budget less the selection's reserve (every selection episode at the
    episode limit; one that ends early spends less of it), and ARS+'s the same way."""
    if algo == "PPO":
        return ppo_schedule(budget, ppo_hparams(task))[0]
    if algo in ISL_COLUMNS and task in TASKS:
        reserve = _column_settings(task, algo).final_select_steps()
        return budget - reserve if reserve < budget else budget
    if algo == "ARS+" and task in TASKS:  # its final selection as the recipe's: the same reserve
        return budget - selection_reserve(task, algo, budget, False)
    return budget


def full(cell: dict) -> bool:
    """At the paper's budget with all five report seeds."""
    return (cell["complete"] and len(cell["train_seeds"]) == len(report.REPORT_SEEDS)
            and min(cell["env_steps"]) >= steps_due(cell["algo"], cell["task"], cell["budget"]))


def best_other(cells: dict, algo: str) -> str | None:
    """The column with the highest mean among those outside the ISL family (for an ISL-family ``algo``)."""
    others = {a: c for a, c in cells.items() if a not in ISL_COLUMNS}
    return max(others, key=lambda a: others[a]["final_eval"]["mean"], default=None)


def significantly_best(cells: dict) -> str | None:
    """The column whose mean is highest and above every other column's by Welch's test at p < 0.05."""
    if len(cells) < 2:
        return None
    order = sorted(cells, key=lambda a: -cells[a]["final_eval"]["mean"])
    top = cells[order[0]]["final_eval"]["per_seed_mean"]
    return order[0] if all(welch(top, cells[a]["final_eval"]["per_seed_mean"]) < 0.05 for a in order[1:]) else None


def _fmt(x, digits=1):
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:,.{digits}f}"


def _cell_text(c: dict, bold: bool) -> str:
    fe = c["final_eval"]
    lo, hi = fe["ci95"]
    text = f"{_fmt(fe['mean'])} ± {_fmt(fe['std'])}"
    text = (f"**{text}**" if bold else text) + f" [{_fmt(lo)}, {_fmt(hi)}]"
    notes = []
    if (n := len(c["train_seeds"])) != len(report.REPORT_SEEDS):
        notes.append(f"{n} seed{'s' * (n != 1)}")
    if min(c["env_steps"]) < steps_due(c["algo"], c["task"], c["budget"]):
        notes.append(f"{min(c['env_steps']) / 1e6:.2f}M of {c['budget'] / 1e6:g}M steps")
    return text + (f" ({'; '.join(notes)})" if notes else "")


def markdown(results: dict, tasks=TASKS, algos=ALGOS, quick: bool = False) -> str:
    """Per cell: the fresh evaluation's mean ± sample std over the report seeds and the 95% interval of the
    mean; bold where a column is above every other of its row by Welch's test (p < 0.05). Below: each
    ISL-family cell against the best other column, and what each cell ran on."""
    lines = ["| task | " + " | ".join(algos) + " |", "|---|" + "---|" * len(algos)]
    tests, where = [], []
    for task in tasks:
        cells = {a: c for a in algos if (c := results.get("cells", {}).get(task, {}).get(a)) is not None}
        bold = significantly_best(cells)
        lines.append(f"| {task} | " + " | ".join(_cell_text(cells[a], a == bold) if a in cells else "not run"
                                                  for a in algos) + " |")
        for a in (a for a in algos if a in ISL_COLUMNS and a in cells):
            other = best_other(cells, a)
            if other is not None:
                p = welch(cells[a]["final_eval"]["per_seed_mean"], cells[other]["final_eval"]["per_seed_mean"])
                d = cells[a]["final_eval"]["mean"] - cells[other]["final_eval"]["mean"]
                tests.append(f"| {task} | {entry_label(task, a) if not quick else a} | {other} | {d:+,.1f} | "
                             f"{_fmt(p, 3)} |")
        for a, c in cells.items():
            where.append(f"{task}/{a}: {c['device'].replace('NVIDIA ', '')}, {c['wall_minutes']:.0f} min; "
                         f"seeds {', '.join(map(str, c['train_seeds']))}")
    out = "\n".join(lines) + "\n"
    if tests:
        out += ("\n| task | ISL-family entry (what ran) | best other column | difference | Welch p |\n"
                "|---|---|---|---|---|\n" + "\n".join(tests) + "\n")
    if where:
        out += "\n<details><summary>devices, wall time and seeds of each cell</summary>\n\n" + "<br>\n".join(where)
        out += "\n</details>\n"
    return out


def _order(scores: dict, marked=()) -> str:
    return " > ".join(a + "*" * (a in marked) for a in sorted(scores, key=lambda a: -scores[a]))


def comparison(results: dict, tasks=TASKS, quick: bool = False) -> str:
    """The paper's order of its five algorithms per task (its maximum test return, Gym: a different
    measure) beside ours (the fresh evaluation on the report seeds; * = short of the paper's budget or seeds)."""
    lines = ["| task | the paper's order (maximum test return; Gym) | here (fresh evaluation, report seeds; MJX) |",
             "|---|---|---|"]
    for task in tasks:
        cells = {a: c for a in PAPER_ALGOS if (c := results.get("cells", {}).get(task, {}).get(a)) is not None}
        short = [a for a, c in cells.items() if not full(c)]
        ours = _order({a: c["final_eval"]["mean"] for a, c in cells.items()}, short)
        paper = _order(PAPER_MAXIMUM[task]) if task in PAPER_MAXIMUM else "—"
        lines.append(f"| {task} | {paper} | {ours or 'nothing measured yet'} |")
    cells = [c for t in tasks for c in results.get("cells", {}).get(t, {}).values()]
    lines.append("")
    lines.append(f"{len(cells)} of {len(tasks) * len(ALGOS)} cells measured, {sum(map(full, cells))} of them at the "
                 f"paper's budget with the {len(report.REPORT_SEEDS)} report seeds.")
    return "\n".join(lines) + "\n"


SUMMARY_COLUMNS = ("ISL", "ISL (recipe)")  # README's rows: each task's entry, and the one recipe for every task


def summary(results: dict, tasks=TASKS, quick: bool = False, columns=SUMMARY_COLUMNS) -> str:
    """README's short results table: per task and ISL-family column the entry that ran (named for what it is), its
    fresh evaluation on the report seeds with its interval and reward terms, the test against the best other
    column and, for the recipe, against ARS+ (ARS with the recipe's extras); below it, where both cells are
    complete, whether ISL's own parts add anything measurable."""
    lines = ["| task | entry that ran | fresh eval. (report seeds) [95% interval] | what the return is made of "
             "| best other column | Welch p | ARS+ (the recipe's extras) | Welch p |",
             "|---|---|---|---|---|---|---|---|"]
    level, above = [], []
    for task in tasks:
        cells = results.get("cells", {}).get(task, {})
        for algo in columns:
            label = algo if quick else entry_label(task, algo)
            cell = cells.get(algo)
            if cell is None:
                lines.append(f"| {task} | {label} | not run yet | — | — | — | — | — |")
                continue
            fe = cell["final_eval"]
            terms = ", ".join(f"{k.removeprefix('reward_')} {v['mean']:,.0f}" for k, v in fe.get("terms", {}).items())
            if "length" in fe:
                terms = f"{terms}; {fe['length']['mean']:.0f} steps" if terms else f"{fe['length']['mean']:.0f} steps"
            other = best_other(cells, algo)
            p = (welch(fe["per_seed_mean"], cells[other]["final_eval"]["per_seed_mean"]) if other else None)
            other_text = "—" if other is None else f"{other} {cells[other]['final_eval']['mean']:,.1f}"
            plus, plus_p = cells.get("ARS+") if algo == ARS_PLUS_OF else None, None
            if plus is not None:
                plus_p = welch(fe["per_seed_mean"], plus["final_eval"]["per_seed_mean"])
                if full(cell) and full(plus):
                    better = fe["mean"] > plus["final_eval"]["mean"] and plus_p < 0.05
                    (above if better else level).append(task)
            plus_text = "—" if plus is None else _cell_text(plus, False)
            lines.append(f"| {task} | {label} | {_cell_text(cell, False)} | {terms or '—'} | {other_text} | "
                         f"{_fmt(p, 3)} | {plus_text} | {_fmt(plus_p, 3)} |")
    text = "\n".join(lines) + "\n"
    if level:
        text += (f"\nOn {_and(level)}, ISL's own parts add nothing measurable: ARS with the recipe's extras "
                 "(ARS+) does as well as the recipe, or better (5 report seeds each, Welch p ≥ 0.05 or ARS+ ahead).\n")
    if above:
        text += f"\nOn {_and(above)}, the recipe is above ARS+ (Welch p < 0.05).\n"
    return text


def _and(names: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


def plot_curves(results: dict, out_dir: Path, stem: str, quick: bool = False) -> list[Path]:
    """One PNG per task: each current cell's curve (mean over seeds, ± std shaded) and its final
    fresh evaluation as a point at the steps it reached (cells the table leaves out are left out)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for task in results.get("cells", {}):
        cells = {a: c for a in ALGOS if (c := results["cells"][task].get(a)) is not None}
        if not cells:
            continue
        fig, ax = plt.subplots(figsize=(6, 4))
        for algo, cell in cells.items():
            pts = [np.asarray(p, float) for p in cell.get("curve", {}).get("points", {}).values() if len(p)]
            pts = [q for p in pts if len(q := p[np.isfinite(p[:, 1])])]
            line = None
            if pts:
                lo, hi = max(p[0, 0] for p in pts), min(p[-1, 0] for p in pts)
                grid = np.linspace(lo, hi, 100) if hi > lo else np.array([lo])
                ys = np.stack([np.interp(grid, p[:, 0], p[:, 1]) for p in pts])
                (line,) = ax.plot(grid, ys.mean(0), label=f"{algo} ({cell['curve']['kind']})", lw=1)
                ax.fill_between(grid, ys.mean(0) - ys.std(0), ys.mean(0) + ys.std(0), alpha=0.15,
                                color=line.get_color())
            fe = cell["final_eval"]
            x = float(np.mean(cell.get("env_steps") or [0]))
            ax.errorbar([x], [fe["mean"]], yerr=[fe["std"]], fmt="o", ms=4, capsize=3,
                        color=None if line is None else line.get_color(),
                        label=None if line is not None else f"{algo} (fresh evaluation)")
        ax.set(xlabel="env steps per seed", ylabel="return")
        ax.set_title(f"{task}: curves (report seeds); points = final fresh evaluation (100 episodes/seed)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
        fig.tight_layout()
        path = out_dir / f"{stem}-{task}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.table1", description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default=",".join(TASKS))
    p.add_argument("--algos", default=",".join(ALGOS), help=f"comma-separated, of: {', '.join(ALGOS)}")
    p.add_argument("--seed", type=int, default=report.REPORT_SEEDS[0],
                   help=f"the first report seed (report seeds: {', '.join(map(str, report.REPORT_SEEDS))})")
    p.add_argument("--seeds", type=int, default=5, help="how many report seeds from --seed")
    p.add_argument("--time-limit", type=float, default=60.0, help="minutes for this call, all cells together")
    p.add_argument("--runs", default=str(ROOT / "runs" / "table1"), help="parent of the cells' resumable state")
    p.add_argument("--results", default=None, help="folder of the seed records (default: results/table1/<device>; "
                   "--table reads every device's folder under results/table1)")
    p.add_argument("--quick", action="store_true", help="2,000-step budgets, 50-step episodes (smoke run)")
    p.add_argument("--plan", action="store_true", help="print the seeds not yet done, exit")
    p.add_argument("--table", action="store_true", help="print the markdown table, write the curves, exit")
    p.add_argument("--readme", default=None, help="with --table: also write the table into this file's table1 markers")
    p.add_argument("--summary", default=None, help="with --table: the short table into the file's results markers too")
    args = p.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    import envs

    # The table's tasks; any other task of envs.names() runs too (e.g. point, the harness's smoke test).
    bad = [a for a in algos if a not in ALGOS] + [t for t in tasks if t not in TASKS and t not in envs.names()]
    if bad:
        return harness.error("table1", f"unknown task or algorithm: {', '.join(bad)}")
    if args.seeds <= 0 or args.time_limit <= 0:
        return harness.error("table1", "--seeds and --time-limit must be positive")
    try:
        seed_list = report.check_report(range(args.seed, args.seed + args.seeds))
    except report.TuningSeedError as e:
        return harness.error("table1", str(e))
    from isl_jax.train import device_slug

    budgets = {t: 2000 if args.quick else harness.budget(t) for t in tasks}
    top = RESULTS / ("table1-quick" if args.quick else "table1")
    folder = Path(args.results) if args.results else top / device_slug()
    if missing := [f for f in (args.readme, args.summary) if f and not Path(f).is_file()]:
        return harness.error("table1", f"no such file: {missing[0]}")
    if args.table:
        results = assemble(report.load_seeds(Path(args.results) if args.results else top), args.quick)
        text = markdown(results, tasks, [a for a in ALGOS if a in algos], args.quick)
        text += "\n" + comparison(results, tasks, args.quick)
        print(text)
        plot_curves(results, folder if args.results else top, "table1", args.quick)
        try:
            if args.readme:
                harness.write_between_markers(Path(args.readme), "table1", text)
            if args.summary:
                harness.write_between_markers(Path(args.summary), "results", summary(results, quick=args.quick))
        except ValueError as e:
            return harness.error("table1", str(e))
        return 0
    todo = {(t, a): [s for s in seed_list if not seed_done(folder, t, a, s, budgets[t], args.quick)]
            for t in tasks for a in algos}
    if args.plan:
        print("\n".join(f"{t}/{a}: seeds {', '.join(map(str, ss))} at {budgets[t]:,} steps"
                        for (t, a), ss in todo.items() if ss) or "nothing left")
        return 0
    from isl_jax import cache

    cache.enable()  # brax's trainers and the evosax loops compile once per shape, then load
    runs = Path(args.runs)
    t_end = time.time() + 60 * args.time_limit
    for (task, algo), ss in todo.items():
        if not ss:
            continue
        minutes = (t_end - time.time()) / 60
        if minutes <= 0:
            print("time limit reached", flush=True)
            return 0
        t0 = time.time()
        try:
            n = run_seeds(task, algo, budgets[task], ss, folder, runs, minutes, args.quick)
        except harness.CellInterrupted as err:  # an ISL seed's run stopped by a signal, its checkpoint saved
            print(f"table1: {err}", file=sys.stderr)
            return harness.EXIT_INTERRUPTED
        except SettingsError as err:  # a run folder under --runs this version cannot resume
            return harness.error("table1", f"{task}/{algo}: {err}")
        left = len(ss) - n
        print(f"{task}/{algo}: {n} seed{'s' * (n != 1)} done ({time.time() - t0:.0f} s)"
              + (f"; {left} left, resumed next call" if left else ""), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
