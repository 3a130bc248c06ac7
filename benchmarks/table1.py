"""The paper's Table 1, side by side: ISL vs PPO, SAC, DDPG and EA (+ ISL-large, OpenES).

Every algorithm runs on the same MJX envs (``envs.make``, the same solver preset and episode
length) on the same device, with the paper's step budgets and seeds. Per run: the max and final
test return (mean of ``--test-episodes`` deterministic episodes), env steps, wall minutes with
and without compilation. Results merge into ``benchmarks/results/table1-<device>.json`` (so the
table fills up over several runs), then the markdown table and learning curves are redrawn.

    python -m benchmarks.table1 --tasks reacher,swimmer --algos ISL,OpenES --seeds 5
    python -m benchmarks.table1 --quick        # 2 tasks, small budgets, 2 seeds (CPU smoke)

Population methods (ISL, ISL-large, EA = evosax SimpleGA, OpenES) share our rollout engine and
run their seeds vmapped in one program; PPO and SAC are brax's (``brax.training.agents``), one
seed after another.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import envs
import isl_jax as isl
from isl_jax import rollout
from isl_jax.train import device_name, device_slug

TASKS = ("halfcheetah", "swimmer", "hopper", "ant", "walker2d", "reacher")
ALGOS = ("ISL", "ISL-large", "PPO", "SAC", "DDPG", "EA", "OpenES")
PAPER_ALGOS = ("ISL", "DDPG", "SAC", "PPO", "EA")
ISL_LARGE_POP = 256

# brax's published hyperparameters (brax/notebooks/training.ipynb, "train_fn" per env).
# Envs without an entry there use the halfcheetah (PPO) / hopper (SAC) settings.
PPO_HPARAMS = {
    "halfcheetah": dict(reward_scaling=1, unroll_length=20, num_minibatches=32, num_updates_per_batch=8,
                        discounting=0.95, learning_rate=3e-4, entropy_cost=1e-3, num_envs=2048, batch_size=512),
    "ant": dict(reward_scaling=10, unroll_length=5, num_minibatches=32, num_updates_per_batch=4,
                discounting=0.97, learning_rate=3e-4, entropy_cost=1e-2, num_envs=4096, batch_size=2048),
    "reacher": dict(reward_scaling=5, unroll_length=50, num_minibatches=32, num_updates_per_batch=8,
                    discounting=0.95, learning_rate=3e-4, entropy_cost=1e-3, num_envs=2048, batch_size=256),
}
SAC_HPARAMS = {
    "hopper": dict(reward_scaling=30, discounting=0.997, learning_rate=6e-4, num_envs=128, batch_size=512,
                   grad_updates_per_step=64, max_replay_size=1_048_576, min_replay_size=8192),
}


# ---------------------------------------------------------------------------------------------
# Population methods on our rollout engine.


def _population_run(env, rcfg, init_fn, gen_fn, solution_fn, budget, seeds, test_episodes, chunk):
    """Generic loop: ``chunk`` generations per jitted call, all seeds vmapped; after each chunk
    every seed's current solution is tested with ``test_episodes`` deterministic episodes."""
    test = rollout.test_fn(env, rcfg)

    def run_chunk(carry):
        def one(carry):
            def body(carry, _):
                key, state, steps = carry
                key, sub = jax.random.split(key)
                new, used = gen_fn(sub, state)
                active = steps < budget
                state = jax.tree.map(lambda n, o: jnp.where(active, n, o), new, state)
                return (key, state, steps + jnp.where(active, used, 0)), None

            carry, _ = jax.lax.scan(body, carry, None, chunk)
            key, state, steps = carry
            sol = solution_fn(state)
            returns, _ = test(jax.random.fold_in(key, 7), jnp.broadcast_to(sol, (test_episodes, sol.shape[0])))
            return carry, returns.mean()

        return jax.vmap(one)(carry)

    keys = jax.random.split(jax.random.key(0), seeds)
    carry = jax.vmap(lambda k: (k, init_fn(k), jnp.zeros((), jnp.int32)))(keys)
    t0 = time.time()
    compiled = jax.jit(run_chunk).lower(carry).compile()
    jit_s = time.time() - t0
    curves, run_s = [], 0.0
    while True:
        t = time.time()
        carry, returns = compiled(carry)
        jax.block_until_ready(returns)
        run_s += time.time() - t
        steps = np.asarray(carry[2])
        curves.append((steps.tolist(), np.asarray(returns).tolist()))
        if np.all(steps >= budget):
            break
    return _summarise(curves, seeds, jit_s, run_s)


def _summarise(curves, seeds, jit_s, run_s):
    per_seed = []
    for s in range(seeds):
        xs = [c[0][s] for c in curves]
        ys = [c[1][s] for c in curves]
        finite = [y for y in ys if y is not None and math.isfinite(y)]
        per_seed.append({
            "curve": list(zip(xs, ys, strict=True)),
            "max_return": max(finite) if finite else None,
            "final_return": ys[-1],
            "env_steps": xs[-1],
        })
    return {"seeds": per_seed, "jit_minutes": jit_s / 60, "run_minutes": run_s / 60,
            "wall_minutes": (jit_s + run_s) / 60}


def _chunk_for(budget, per_gen, points=20):
    return int(max(1, budget // (points * per_gen)))


def run_isl(env, rcfg, budget, seeds, test_episodes, pop=10):
    split = (5, 3, 2) if pop == 10 else (0.5, 0.3, 0.2)
    cfg = isl.ISLConfig(pop_size=pop, split=split, max_env_steps=budget)
    policy = rollout.policy_for(env, rcfg)
    fit, tst = rollout.fitness_fn(env, rcfg), rollout.test_fn(env, rcfg)

    def gen(key, state):
        new, metrics = isl.step(key, state, fit, cfg, tst)
        return new, metrics["env_steps"] - state.env_steps

    per_gen = (pop + cfg.test_episodes) * rcfg.episode_length
    out = _population_run(
        env, rcfg, lambda k: isl.init(k, policy.template, cfg), gen, lambda s: s.archive.best,
        budget, seeds, test_episodes, _chunk_for(budget, per_gen),
    )
    out["config"] = {"pop": pop, "split": list(cfg.split), "steps_include_isl_test_episodes": True}
    return out


def _evosax_run(env, rcfg, budget, seeds, test_episodes, strategy_name, pop):
    import evosax.algorithms as ea

    policy = rollout.policy_for(env, rcfg)
    fit = rollout.fitness_fn(env, rcfg)
    dummy = jnp.zeros(policy.dim)
    if strategy_name == "OpenES":
        import optax

        strategy = ea.Open_ES(pop, dummy, optimizer=optax.adam(1e-2),
                              std_schedule=optax.constant_schedule(0.05))
    else:
        import optax

        strategy = ea.SimpleGA(pop, dummy, std_schedule=optax.constant_schedule(0.1))
    params = strategy.default_params

    def init(key):
        k1, k2 = jax.random.split(key)
        theta0 = 0.1 * jax.random.normal(k1, (policy.dim,))
        if strategy_name == "OpenES":
            state = strategy.init(k2, theta0, params)
        else:
            popn = theta0 + 0.1 * jax.random.normal(k2, (pop, policy.dim))
            state = strategy.init(k2, popn, jnp.full((pop,), jnp.inf), params)
        return state

    def gen(key, state):
        k_ask, k_eval, k_tell = jax.random.split(key, 3)
        x, state = strategy.ask(k_ask, state, params)
        returns, steps = fit(k_eval, x)
        # evosax minimises; a NaN return is the worst.
        loss = jnp.where(jnp.isfinite(returns), -returns, jnp.inf)
        state, _ = strategy.tell(k_tell, x, loss, state, params)
        return state, jnp.sum(steps).astype(jnp.int32)

    def solution(state):
        if strategy_name == "OpenES":
            return state.mean
        return state.best_solution

    out = _population_run(env, rcfg, init, gen, solution, budget, seeds, test_episodes,
                          _chunk_for(budget, pop * rcfg.episode_length))
    out["config"] = {"pop": pop, "library": "evosax", "strategy": strategy_name,
                     "steps_include_test_episodes": False}
    return out


# ---------------------------------------------------------------------------------------------
# brax's PPO and SAC.


def _patch_jax_for_brax():
    """brax 0.14.2's trainers call ``jax.device_put_replicated``, which jax 0.10 removed; give
    them the drop-in replacement (a leading device axis, as pmap expects)."""
    try:
        jax.device_put_replicated  # noqa: B018
    except AttributeError:
        def device_put_replicated(x, devices):
            return jax.tree.map(lambda a: jnp.stack([jnp.asarray(a)] * len(devices)), x)

        jax.device_put_replicated = device_put_replicated


def _brax_run(env, rcfg, budget, seeds, test_episodes, algo, quick):
    _patch_jax_for_brax()
    from brax.training.agents.ppo import train as ppo
    from brax.training.agents.sac import train as sac

    name = getattr(env, "_isl_name", None) or "halfcheetah"
    if algo == "PPO":
        hp = dict(PPO_HPARAMS.get(name, PPO_HPARAMS["halfcheetah"]))
        train = ppo.train
    else:
        hp = dict(SAC_HPARAMS.get(name, SAC_HPARAMS["hopper"]))
        train = sac.train
    if quick:
        hp.update(num_envs=16, batch_size=16)
        if algo == "PPO":
            hp.update(num_minibatches=4, unroll_length=5, num_updates_per_batch=1)
        else:
            hp.update(min_replay_size=64, max_replay_size=4096, grad_updates_per_step=1)
    per_seed, jit_s, run_s = [], 0.0, 0.0
    for seed in range(seeds):
        curve, times = [], [time.time()]

        def progress(step, metrics, curve=curve, times=times):
            times.append(time.time())
            curve.append((int(step), float(metrics.get("eval/episode_reward", float("nan")))))

        train(
            environment=env, num_timesteps=budget, episode_length=rcfg.episode_length,
            num_evals=6 if quick else 20, num_eval_envs=test_episodes, normalize_observations=True,
            action_repeat=1, seed=seed, progress_fn=progress, **hp,
        )
        # brax evaluates once before training: time to the first report includes its compile.
        jit_s += times[1] - times[0] if len(times) > 1 else 0.0
        run_s += times[-1] - (times[1] if len(times) > 1 else times[0])
        ys = [y for _, y in curve if math.isfinite(y)]
        per_seed.append({"curve": curve, "max_return": max(ys) if ys else None,
                         "final_return": curve[-1][1] if curve else None,
                         "env_steps": curve[-1][0] if curve else 0})
    return {"seeds": per_seed, "jit_minutes": jit_s / 60, "run_minutes": run_s / 60,
            "wall_minutes": (jit_s + run_s) / 60,
            "config": {"library": "brax.training", "hyperparameters": hp,
                       "note": "jit_minutes is the time to brax's first evaluation (compile + one eval)"}}


def _ddpg_run(env, rcfg, budget, seeds, test_episodes, quick):
    from benchmarks.baselines import ddpg

    cfg = ddpg.DDPGConfig()
    if quick:
        cfg = dataclasses.replace(cfg, num_envs=8, updates_per_iteration=1, batch_size=32, warmup_steps=200)
    per_seed, run_s, jit_s = [], 0.0, 0.0
    for seed in range(seeds):
        curve, times = [], [time.time()]

        def progress(step, metrics, curve=curve, times=times):
            times.append(time.time())
            curve.append((int(step), float(metrics["eval/episode_reward"])))

        ddpg.train(env, budget, rcfg.episode_length, seed, cfg, num_evals=6 if quick else 20,
                   eval_episodes=test_episodes, progress_fn=progress)
        jit_s += times[1] - times[0]
        run_s += times[-1] - times[1]
        ys = [y for _, y in curve if math.isfinite(y)]
        per_seed.append({"curve": curve, "max_return": max(ys) if ys else None,
                         "final_return": curve[-1][1], "env_steps": curve[-1][0]})
    return {"seeds": per_seed, "jit_minutes": jit_s / 60, "run_minutes": run_s / 60,
            "wall_minutes": (jit_s + run_s) / 60,
            "config": {"library": "benchmarks/baselines/ddpg.py", "hyperparameters": dataclasses.asdict(cfg),
                       "note": "jit_minutes is the time to the first evaluation (compile + first chunk)"}}


# ---------------------------------------------------------------------------------------------


def run_algo(algo, task, budget, seeds, test_episodes, quick, preset):
    env = envs.make(task, solver_preset=preset)
    object.__setattr__(env, "_isl_name", task)
    length = envs.spec(task).episode_length
    # 50-step early exit, as the CLI's default: the same returns, fewer simulated steps after every
    # agent has fallen (ISL, EA and OpenES share this engine).
    rcfg = rollout.RolloutConfig(episode_length=length if not quick else min(length, 50), exit_check=50)
    if algo == "ISL":
        return run_isl(env, rcfg, budget, seeds, test_episodes)
    if algo == "ISL-large":
        return run_isl(env, rcfg, budget, seeds, test_episodes, pop=16 if quick else ISL_LARGE_POP)
    if algo in ("EA", "OpenES"):
        return _evosax_run(env, rcfg, budget, seeds, test_episodes, algo, 16 if quick else 256)
    if algo in ("PPO", "SAC"):
        return _brax_run(env, rcfg, budget, seeds, test_episodes, algo, quick)
    if algo == "DDPG":
        return _ddpg_run(env, rcfg, budget, seeds, test_episodes, quick)
    raise NotImplementedError(f"{algo} is not implemented in this harness yet")


def _stats(cell):
    if not cell or "seeds" not in cell:
        return None
    finals = [s["final_return"] for s in cell["seeds"] if s["final_return"] is not None]
    maxes = [s["max_return"] for s in cell["seeds"] if s["max_return"] is not None]
    if not maxes:
        return None
    return {"max": float(np.max(maxes)), "mean": float(np.mean(finals)), "std": float(np.std(finals)),
            "minutes": cell["wall_minutes"], "n": len(cell["seeds"])}


def markdown(results) -> str:
    """The paper's layout: value (rank) per task and algorithm, wall minutes [time rank]."""
    algos = [a for a in ALGOS]
    lines = [f"Device: {results['device']}. Max test return over seeds, mean +- std of the final test "
             "return, (rank by max); wall minutes incl. compile [rank by time]. \"not run\" = no result yet.",
             "", "| task | " + " | ".join(algos) + " |", "|---|" + "---|" * len(algos)]
    for task in TASKS:
        cells = {a: _stats(results["cells"].get(task, {}).get(a)) for a in algos}
        done = [a for a in algos if cells[a]]
        rank = {a: i + 1 for i, a in enumerate(sorted(done, key=lambda a: -cells[a]["max"]))}
        trank = {a: i + 1 for i, a in enumerate(sorted(done, key=lambda a: cells[a]["minutes"]))}
        row = []
        for a in algos:
            c = cells[a]
            if not c:
                row.append("not run")
            else:
                row.append(f"{c['max']:.1f} ({rank[a]}); {c['mean']:.1f} ± {c['std']:.1f}; "
                           f"{c['minutes']:.1f} min [{trank[a]}]; {c['n']} seeds")
        lines.append(f"| {task} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(results, out_dir: Path, slug: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for task, cells in results["cells"].items():
        fig, ax = plt.subplots(figsize=(6, 4))
        for algo, cell in cells.items():
            curves = [np.asarray([(x, y) for x, y in s["curve"] if y is not None], float) for s in cell["seeds"]]
            curves = [c for c in curves if len(c)]
            if not curves:
                continue
            lo, hi = max(c[0, 0] for c in curves), min(c[-1, 0] for c in curves)
            grid = np.linspace(lo, hi, 100) if hi > lo else np.array([lo])
            ys = np.stack([np.interp(grid, c[:, 0], c[:, 1]) for c in curves])
            ax.plot(grid, ys.mean(0), label=algo)
            ax.fill_between(grid, ys.mean(0) - ys.std(0), ys.mean(0) + ys.std(0), alpha=0.2)
        ax.set_xlabel("env steps")
        ax.set_ylabel("test return")
        ax.set_title(f"{task} ({results['device']})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out_dir / f"table1-{slug}-{task}.png", dpi=90)
        plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default=",".join(TASKS))
    p.add_argument("--algos", default=",".join(ALGOS))
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--test-episodes", type=int, default=10)
    p.add_argument("--budget-scale", type=float, default=1.0, help="multiply the paper's budgets")
    p.add_argument("--preset", default=envs.DEFAULT_PRESET)
    p.add_argument("--quick", action="store_true", help="2 tasks, small budgets, 2 seeds (CPU smoke run)")
    p.add_argument("--out", default=str(Path(__file__).parent / "results"))
    p.add_argument("--time-limit-min", type=float, default=1e9, help="start no new cell after this")
    p.add_argument("--render-only", metavar="JSON", help="redraw the table and curves of a results file")
    args = p.parse_args(argv)
    if args.render_only:
        path = Path(args.render_only)
        results = json.loads(path.read_text())
        slug = path.stem.removeprefix("table1-")
        (path.parent / f"{path.stem}.md").write_text(markdown(results))
        plot_curves(results, path.parent, slug)
        print(markdown(results))
        return results
    tasks = [t for t in args.tasks.split(",") if t]
    algos = [a for a in args.algos.split(",") if a]
    for a in algos:
        if a not in ALGOS:
            p.error(f"unknown algorithm {a!r}; valid: {', '.join(ALGOS)}")
    if args.quick:
        tasks = tasks if args.tasks != ",".join(TASKS) else ["reacher", "swimmer"]
        args.seeds, args.test_episodes = 2, 2

    device = device_name()
    slug = device_slug(device) + ("-quick" if args.quick else "")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"table1-{slug}.json"
    results = json.loads(path.read_text()) if path.exists() else {"device": device, "cells": {}}
    t_start = time.time()
    for task in tasks:
        budget = int(envs.spec(task).max_env_steps * args.budget_scale)
        if args.quick:
            budget = 2000
        for algo in algos:
            if (time.time() - t_start) / 60 > args.time_limit_min:
                print(f"time limit: skipping {task}/{algo}", flush=True)
                continue
            t0 = time.time()
            try:
                cell = run_algo(algo, task, budget, args.seeds, args.test_episodes, args.quick, args.preset)
            except NotImplementedError as err:
                print(f"{task}/{algo}: {err}", flush=True)
                continue
            cell.update(budget=budget, preset=args.preset, device=device,
                        episode_length=envs.spec(task).episode_length if not args.quick else 50)
            results["cells"].setdefault(task, {})[algo] = cell
            path.write_text(json.dumps(results, indent=1))
            s = _stats(cell)
            print(f"{task}/{algo}: max {s['max'] if s else None} in {time.time() - t0:.0f} s", flush=True)
    (out / f"table1-{slug}.md").write_text(markdown(results))
    plot_curves(results, out, slug)
    print(markdown(results))
    return results


if __name__ == "__main__":
    main()
