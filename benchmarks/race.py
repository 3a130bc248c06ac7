"""Return against wall time on one device: ISL at any population, brax's PPO and ARS at any number of directions.

A run trains one seed for ``--seconds`` of wall time from the call that builds it (compiling included), keeping its
returned policy every ``--every`` seconds; after it, off the clock, each kept policy plays 100 fresh episodes on the
seed's final-evaluation keys (``train.eval_keys(seed, 1)``), the mean action, the true reward. Rows (task, algorithm,
population, seed, device, the curve as ``[wall seconds, env steps, fresh mean]``) merge into
``results/race-<device>.json`` (a tuning seed's run, a screen's: ``race-screen-<device>.json``).

    python -m benchmarks.race --task ant --algo ISL --seed 1000 -- --pop 1026 --split 1,1024,1 --search pair_top=0
    python -m benchmarks.race --task ant --algo PPO --seed 1000 --seconds 300    # ARS: --pop 1024, 512 directions
    python -m benchmarks.race --table benchmarks/results/race-NVIDIA-H200.json --summary README.md  # tables, plot
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import harness, table1
from benchmarks import seeds as report

EPISODES = 100
ALGOS = ("ISL", "PPO", "ARS")


def _keeper(t0: float, every: float):
    """(kept, offer): ``offer(steps, fetch, last=False)`` keeps ``(wall s, steps, *fetch())`` if ``every`` seconds
    have passed since the last one kept, or, with ``last``, if the last one kept is not at ``steps``."""
    kept = []

    def offer(steps, fetch, last=False):
        steps, now = int(steps), time.time() - t0  # int() waits for the device: the time is the work's end
        if not kept or (kept[-1][1] != steps if last else now - kept[-1][0] >= every):
            kept.append((now, steps, *fetch()))

    return kept, offer


def isl_run(task, seed, seconds, every, options):
    """ISL with the CLI settings ``options`` over the task's entry, ``--seed seed --seeds 1``; (kept policies: (wall s,
    env steps, theta [1, D], stats or None), env, rcfg, P): the archive's best after each chunk (no final selection)."""
    import jax

    from isl_jax import job, sharding, train
    from isl_jax.run import build_parser, settings_from_args

    t0 = time.time()
    settings = settings_from_args(vars(build_parser().parse_args(
        ["--env", task, "--seed", str(seed), "--seeds", "1", "--quiet", *options])))
    trainer, carry, env = job.build(settings)
    chunk, _ = job.compile_chunk(trainer, carry)
    kept, offer = _keeper(t0, every)
    norm = trainer.rollout_cfg.normalize_obs

    def keep(carry, *_, last=False):
        a = carry.isl.archive
        offer(sharding.to_host(carry.isl.env_steps)[0], lambda: (jax.device_get(a.theta[:, 0]), jax.device_get(
            jax.tree.map(lambda x: x[:, 0], a.context)) if norm else None), last)

    carry, _ = train.fit(chunk, carry, trainer.cfg, keep, lambda: "time" if time.time() - t0 > seconds else None)
    keep(carry, last=True)
    return kept, env, trainer.rollout_cfg, trainer.cfg.pop_size


def ars_run(task, seed, seconds, every, pop, steps):
    """ARS (Table 1's, evosax's V2-t) with ``pop // 2`` directions, the best half of them kept, the task's step and
    noise, at most ``steps`` env steps; the search mean after each chunk of generations."""
    import jax

    env, rcfg, _, init, gen, returned, per_gen, pop = table1._pop_setup(
        task, "ARS", steps, 1, False, {"number_of_directions": pop // 2, "top_directions": max(1, pop // 4)})
    t0 = time.time()
    chunk = max(1, min(200_000, steps // 20) // per_gen)  # generations between looks at the clock
    step = jax.jit(jax.vmap(lambda c: jax.lax.scan(gen, c, None, chunk)[0]))
    carry = jax.vmap(init)(jax.random.fold_in(jax.random.key(seed), 0)[None])
    kept, offer = _keeper(t0, every)
    fetch = lambda: jax.device_get(jax.vmap(returned)(carry))  # noqa: E731
    while time.time() - t0 < seconds and int(carry["steps"][0]) < steps:
        carry = step(carry)
        offer(carry["steps"][0], fetch)
    offer(carry["steps"][0], fetch, last=True)
    return kept, env, rcfg, pop


def ppo_run(task, seed, seconds, every, steps):
    """brax's PPO with Table 1's settings for the task, its parameters after each epoch (no evaluation on the clock);
    the run is cut at ``seconds``. The kept policies are (wall s, env steps, params, make_policy); its envs."""
    import jax
    from brax.training.agents.ppo import train as ppo

    import envs

    table1._patch_jax_for_brax()
    env, hp, t0 = envs.make(task), table1.ppo_hparams(task), time.time()
    kept, offer = _keeper(t0, every)
    latest = []

    def keep(step, make_policy, params):
        latest[:] = [step, params, make_policy]
        offer(step, lambda: (jax.device_get(params), make_policy))
        if time.time() - t0 > seconds:
            raise TimeoutError  # ends brax's PPO at the wall-time limit

    try:  # 100 epochs of steps / 100 env steps each
        ppo.train(environment=env, num_timesteps=steps, episode_length=envs.spec(task).episode_length, num_evals=100,
                  normalize_observations=True, action_repeat=1, seed=seed, run_evals=False, policy_params_fn=keep, **hp)
    except TimeoutError:
        pass
    offer(latest[0], lambda: (jax.device_get(latest[1]), latest[2]), last=True)
    return kept, env, hp["num_envs"]


def score(task, algo, seed, kept, env, rcfg=None) -> list[list[float]]:
    """Each kept policy on ``EPISODES`` fresh episodes (one compiled evaluation for all of them; PPO's as
    ``table1.evaluate_act`` plays its seeds): ``[wall s, env steps, mean return]``."""
    import jax

    import envs
    from isl_jax import rollout
    from isl_jax.train import eval_keys, evaluate_policies

    keys = eval_keys(seed, 1)
    if algo == "PPO":
        length, make_policy = envs.spec(task).episode_length, kept[0][3]

        def episode(params, k):
            policy = make_policy(params, deterministic=True)
            return rollout.play(k, env, lambda _, obs: policy(obs, jax.random.key(0))[0], length).ret

        run = jax.jit(lambda p, _: jax.vmap(lambda k: episode(p, k))(jax.random.split(keys[0], EPISODES)))
    else:
        run = jax.jit(lambda th, st: evaluate_policies(env, rcfg, th, keys, EPISODES, st)[0])
    return [[round(wall, 2), steps, float(np.mean(run(params, extra if algo != "PPO" else None)))]
            for wall, steps, params, extra in kept]


def by_run(rows, task):
    """``task``'s runs by (algorithm, population, options), in the order the file first lists them."""
    out = {}
    for r in (r for r in rows if r["task"] == task):
        out.setdefault((r["algorithm"], r["population"], " ".join(r["options"])), []).append(r)
    return out


def table(rows, task, targets=(2000, 3000), seconds=300.0) -> str:
    """Per algorithm, population and options on ``task``: the seeds' mean wall time to each target (where every
    seed reached it), and the fresh mean of each seed's last kept point by ``seconds`` (mean ± sample std)."""
    out = [f"| {task} | P | options | seeds | " + " | ".join(f"time to {t:,}" for t in targets)
           + f" | return at {seconds:.0f} s |", "|---" * (5 + len(targets)) + "|"]
    for (algo, pop, opts), rs in by_run(rows, task).items():
        times = [[next((w for w, _, m in r["curve"] if m >= t), None) for r in rs] for t in targets]
        at = [next((m for w, _, m in reversed(r["curve"]) if w <= seconds), np.nan) for r in rs]
        spread = f" ± {np.std(at, ddof=1):,.0f}" if len(at) > 1 else ""
        out.append(f"| {algo} | {pop:,} | {opts or '—'} | {len(rs)} | " + " | ".join(
            f"{np.mean(ts):.0f} s" if None not in ts else f"{len(ts) - ts.count(None)} of {len(ts)} seeds"
            for ts in times) + f" | {np.mean(at):,.0f}{spread} |")
    return "\n".join(out)


def plot(rows, path: Path):
    """Each task's fresh return against wall time, one line a seed, one colour a run's algorithm, P and options."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(r["task"] for r in rows))
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.6), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for i, ((algo, pop, opts), rs) in enumerate(by_run(rows, task).items()):
            for j, r in enumerate(rs):
                ax.plot(*np.asarray(r["curve"])[:, [0, 2]].T, color=f"C{i}", lw=1,
                        label=None if j else f"{algo} P={pop} {opts}".strip())
        ax.set(title=task, xlabel="wall seconds (compiling included)", ylabel="fresh return (100 episodes)")
        ax.legend(fontsize=6)
    fig.savefig(path, dpi=90, bbox_inches="tight")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.race", description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="ant")
    ap.add_argument("--algo", default="ISL", help=f"one of {', '.join(ALGOS)}")
    ap.add_argument("--seed", type=int, default=report.REPORT_SEEDS[0], help="a report seed (a tuning seed: a screen)")
    ap.add_argument("--seconds", type=float, default=300.0, help="wall time of the run, compiling included")
    ap.add_argument("--every", type=float, default=10.0, help="seconds between kept policies")
    ap.add_argument("--pop", type=int, default=0, help="ARS: 2 x its directions (ISL: give --pop after --)")
    ap.add_argument("--steps", type=float, default=2e8, help="PPO's num_timesteps (100 epochs), ARS's most env steps "
                    "(ISL: --max-steps after --)")
    ap.add_argument("--results", default=None, help="results file (default: results/race-<device>.json)")
    ap.add_argument("--table", type=Path, help="print this results file's tables, write its plot beside it, exit")
    ap.add_argument("--summary", type=Path, help="with --table: ant's table into this file's race markers too")
    ap.add_argument("isl", nargs="*", help="after --: ISL's CLI options over the task's entry")
    args = ap.parse_args(argv)
    if args.table:
        try:
            rows = json.loads(args.table.read_text())["rows"]
            print("\n\n".join(table(rows, t) for t in dict.fromkeys(r["task"] for r in rows)))
            plot(rows, args.table.with_suffix(".png"))
            if args.summary:
                harness.write_between_markers(args.summary, "race", table(rows, "ant"))
        except (OSError, KeyError, ValueError) as e:  # no such file, not a results file, no race markers
            return harness.error("race", f"--table: {e}")
        return 0
    import envs

    if args.algo not in ALGOS or args.task not in envs.names():
        return harness.error("race", f"unknown task or algorithm: {args.task}, {args.algo}")
    if (args.seconds <= 0 or args.every <= 0 or not 0 < args.steps < 2**31 or (args.algo == "ARS" and args.pop < 2)
            or (args.isl and args.algo != "ISL")):
        return harness.error("race", "--seconds, --every and --steps (below 2^31) must be positive, ARS needs "
                                     "--pop >= 2, options after -- are ISL's")
    from isl_jax import cache
    from isl_jax.train import device_name, device_slug

    cache.enable()
    pop, rcfg = args.pop, None
    if args.algo == "ISL":
        kept, env, rcfg, pop = isl_run(args.task, args.seed, args.seconds, args.every, args.isl)
    elif args.algo == "ARS":
        kept, env, rcfg, pop = ars_run(args.task, args.seed, args.seconds, args.every, args.pop, int(args.steps))
    else:
        kept, env, pop = ppo_run(args.task, args.seed, args.seconds, args.every, int(args.steps))
    row = {"task": args.task, "algorithm": args.algo, "population": pop, "seed": args.seed, "train_seeds": [args.seed],
           "device": device_name(), "options": args.isl, "seconds": args.seconds, "episodes": EPISODES,
           "curve": score(args.task, args.algo, args.seed, kept, env, rcfg)}
    screen = "" if report.is_report(args.seed) else "-screen"  # a tuning seed's run is a screen's, in its own file
    path = Path(args.results) if args.results else harness.RESULTS / f"race{screen}-{device_slug()}.json"
    harness.merge_row(path, row, ("task", "algorithm", "population", "seed", "options"))  # runs beside it under MPS
    last = row["curve"][-1]
    print(f"{args.task}/{args.algo} P={pop} seed {args.seed}: {last[2]:.1f} at {last[0]:.0f} s ({last[1]:,} steps); "
          f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
