"""A training job: the run the CLI starts or resumes, given its resolved settings (any object
with the fields of ``isl_jax.settings.Settings``), and a finished run folder loaded back
(``load_run``). Below it the trainer (``train``) takes configs and the run
folder (``outputs``) takes paths and dicts. The CLI (``run``) owns the messages and exit codes:
errors here are exceptions."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import time
from pathlib import Path

import jax
import numpy as np

from isl_jax import checkpoints, outputs, sharding, train
from isl_jax.settings import SCHEMA, Settings


class ResumeError(ValueError):
    """A run folder that cannot be resumed (no readable checkpoint): one line for the CLI."""


@dataclasses.dataclass
class Job:
    """What a training job holds between chunks (host state; the carry is JAX's)."""

    settings: object
    env: object
    trainer: train.Trainer
    run_dir: Path
    chunk_index: int = 0
    elapsed: float = 0.0
    jit_seconds: float = 0.0
    selection: dict | None = None  # --final-select's record, once it has run

    @property
    def main(self) -> bool:
        return sharding.is_main_process()

    def meta(self) -> dict:
        meta = {"chunk": self.chunk_index, "elapsed": self.elapsed}
        return meta if self.selection is None else {**meta, "selection": self.selection}


def build(settings, env=None) -> tuple[train.Trainer, train.TrainState, object]:
    """The trainer of ``settings`` (sharded over the local devices unless ``--devices 1``), its
    initial carry and the env."""
    env = settings.make_env() if env is None else env
    mesh = sharding.make_mesh(settings.devices) if jax.device_count() > 1 and settings.devices != 1 else None
    trainer = train.make_trainer(env, settings.isl_config(), settings.rollout_config(), settings.chunk, mesh)
    init = lambda: trainer.init(train.seed_keys(settings.seed, settings.seeds))  # noqa: E731
    if trainer.mesh is not None:  # built inside jit, replicated over the mesh: a global array on every process
        return trainer, jax.jit(init, out_shardings=sharding.replicated(trainer.mesh))(), env
    return trainer, init(), env


def new_run_folder(settings, trainer: train.Trainer, env) -> Path:
    """``--out/<env>-<timestamp>`` with its ``config.json`` (written by process 0)."""
    import envs

    stamp = outputs.timestamp()
    if jax.process_count() > 1:  # every process must name the same run folder
        from jax.experimental import multihost_utils

        code = multihost_utils.broadcast_one_to_all(np.frombuffer(stamp.encode(), np.uint8))
        stamp = bytes(np.asarray(code)).decode()
    run_dir = outputs.make_run_folder(settings.out, settings.env, stamp, shared=jax.process_count() > 1)
    config = {
        "schema": SCHEMA,
        "settings": settings.to_json(),
        "isl_config": dataclasses.asdict(trainer.cfg),
        "solver": envs.solver_settings(env),
        "policy_dim": trainer.policy.dim,
        "generations_per_chunk": trainer.generations_per_chunk,
        "env_steps_counting": "all agents' real steps plus the test episodes' steps",
        "device": train.device_name(),
        "versions": outputs.versions(),
        "devices": train.config_devices(trainer),
        "processes": jax.process_count(),
    }
    if sharding.is_main_process():
        (run_dir / "config.json").write_text(json.dumps(config, indent=2))
    return run_dir


def restore(job: Job, manager, carry, warn=print):
    """The carry of ``job``'s newest readable checkpoint; newer damaged ones are reported with
    ``warn`` and deleted (rewritten when the run gets there again). ResumeError if none is readable."""
    try:
        carry, meta, damaged = checkpoints.restore_checkpoint(manager, carry)
    except ValueError as err:
        raise ResumeError(str(err)) from None
    for step, why in damaged:
        warn(f"checkpoint {step} is damaged ({why}); resuming from chunk {int(meta['chunk'])}")
        manager.delete(step)
    job.chunk_index, job.elapsed = int(meta["chunk"]), float(meta["elapsed"])
    job.selection = meta.get("selection")
    if job.main:  # process 0 alone writes the run folder's logs
        # Each seed's rows up to its checkpoint: generations before it, true-curve points it had reached.
        gens, steps = sharding.to_host(carry.isl.generation), sharding.to_host(carry.isl.env_steps)
        outputs.keep_rows(job.run_dir / "metrics.jsonl", lambda r: r["generation"] < int(gens[r["seed"]]))
        outputs.keep_rows(job.run_dir / "true_curve.jsonl", lambda r: r["env_steps"] <= int(steps[r["seed"]]))
    return carry


def compile_chunk(trainer: train.Trainer, carry, sequential: bool | None = None):
    """``trainer.chunk`` compiled for ``carry``'s shapes (and shardings), and the seconds it took.

    ``sequential`` (default: on a CPU, with several seeds and no mesh): compiled for one seed, and each call
    runs a chunk of every seed short of its budget, as many seeds at a time as the process has cores, each on
    a thread of its own (``train.one_seed_at_a_time``): a vmapped batch runs every seed's episode loop until
    the longest episode of any seed ends, which on a CPU costs more than the batch saves, and one seed's
    episode loop leaves cores idle (``benchmarks/cli_runs.py seeds-in-one-run``)."""
    t0 = time.time()
    cpu = jax.default_backend() == "cpu"
    seeds = int(carry.isl.generation.shape[0])
    if sequential is None:
        sequential = cpu and seeds > 1 and trainer.mesh is None
    if sequential:
        one = jax.tree.map(lambda x: x[:1], carry)
        compiled = jax.jit(trainer.chunk).lower(one).compile()
        workers = min(seeds, len(os.sched_getaffinity(0)))
        return train.one_seed_at_a_time(compiled, trainer.cfg, workers), time.time() - t0
    donate = (0,) if not cpu else ()
    # On a mesh the carry stays replicated from chunk to chunk (the rollout shards the agents
    # inside), so every chunk is called with the shardings it was compiled for.
    out = {} if trainer.mesh is None else {"out_shardings": sharding.replicated(trainer.mesh)}
    compiled = jax.jit(trainer.chunk, donate_argnums=donate, **out).lower(carry).compile()
    return compiled, time.time() - t0


class Progress:
    """The host side of each chunk: metrics.jsonl, TensorBoard, periodic checkpoints, a progress
    bar (or one line per chunk with ``quiet``); ``__call__`` is ``train.fit``'s ``on_chunk``."""

    def __init__(self, job: Job, manager, carry, say=print):
        self.job, self.manager, self.say = job, manager, say
        self.tb = outputs.TensorBoard(job.run_dir / "tensorboard") if job.main else None
        self.bar = None
        self.steps = sharding.to_host(carry.isl.env_steps)
        self.call_seconds = 0.0  # this call's run time: --time-limit counts it afresh on every resume
        self.curve_next = self._curve_point(int(self.steps.min())) + 1  # the true-return curve's next point
        self.curve_fn = None
        if not job.settings.quiet and job.main:
            from tqdm import tqdm

            self.bar = tqdm(total=job.trainer.cfg.max_env_steps, unit="step", unit_scale=True, dynamic_ncols=True)
            self.bar.update(int(self.steps.min()))

    def __call__(self, carry, metrics, seconds: float):
        job, host = self.job, sharding.to_host
        job.elapsed += seconds
        self.call_seconds += seconds
        job.chunk_index += 1
        if job.main:
            rows = outputs.metric_rows(jax.tree.map(host, metrics), job.elapsed)
            outputs.append_metrics(job.run_dir / "metrics.jsonl", rows)
            self.tb.log(rows)
        before, self.steps = self.steps, host(carry.isl.env_steps)
        best = float(host(carry.isl.archive.test_fitness[:, 0]).max())
        gen = int(host(carry.isl.generation).max())
        rate = float(np.sum(self.steps - before)) / max(seconds, 1e-9)
        done = int(self.steps.min())
        if self.bar is not None:
            # The last generation runs whole, past the budget: the bar's total grows to the steps that ran.
            self.bar.total = max(self.bar.total, done)
            self.bar.update(done - self.bar.n)
            self.bar.set_postfix(gen=gen, sps=f"{rate:,.0f}", best=f"{best:.1f}")
        else:
            self.say(f"gen {gen} steps {done:,} (budget {job.trainer.cfg.max_env_steps:,}) "
                     f"sps {rate:,.0f} best {best:.2f} elapsed {job.elapsed:.1f}s")
        point = self._curve_point(done)
        if self.curve_next <= point < train.CURVE_POINTS:
            self.measure(carry, point)
            self.curve_next = point + 1
        if job.chunk_index % job.settings.checkpoint_every == 0:
            checkpoints.save_checkpoint(self.manager, job.chunk_index, carry, job.meta())

    def _curve_point(self, steps: int) -> int:
        """How many tenths of the budget ``steps`` have passed."""
        return steps * train.CURVE_POINTS // self.job.trainer.cfg.max_env_steps

    def measure(self, carry, point: int):
        """The true-return curve's ``point``-th measurement: each seed's returned policy so far on
        ``train.CURVE_EPISODES`` fresh episodes (whole, the task's own reward, mean action; keys
        ``train.curve_keys``). Its steps are counted apart (``eval_steps``), not in the budget, and the
        training carry is left as it was. One row a seed in ``true_curve.jsonl``, and TensorBoard."""
        job, host = self.job, sharding.to_host
        if self.curve_fn is None:
            self.curve_fn = jax.jit(job.trainer.final_evaluation, static_argnums=2)
        keys = train.curve_keys(job.settings.seed, job.settings.seeds, point)
        returns, steps, _ = self.curve_fn(carry, keys, train.CURVE_EPISODES)
        returns, steps = np.asarray(host(returns)), np.asarray(host(steps))
        rows = [{"seed": i, "point": point, "env_steps": int(self.steps[i]), "true_return": float(returns[i].mean()),
                 "episodes": train.CURVE_EPISODES, "eval_steps": int(steps[i].sum())} for i in range(len(returns))]
        if job.main:
            outputs.append_metrics(job.run_dir / "true_curve.jsonl", rows)
            self.tb.log_true(rows)

    def close(self):
        if self.bar is not None:
            self.bar.close()
        if self.tb is not None:
            self.tb.close()


def run_final_evaluation(trainer: train.Trainer, carry, settings) -> dict:
    """The final evaluation of a run's carry as ``summary.json`` records it (``final_eval``)."""
    to_host = sharding.to_host
    t0 = time.time()
    evaluate = jax.jit(trainer.final_evaluation, static_argnums=2)
    returns, steps, terms = evaluate(carry, train.eval_keys(settings.seed, settings.seeds), settings.final_episodes)
    final = train.summarize_final(to_host(returns), to_host(steps), jax.tree.map(to_host, terms))
    final["seconds"] = time.time() - t0
    final["keys"] = train.eval_keys_note(settings.seed)
    final["protocol"] = train.EVAL_PROTOCOL
    return final


def finish(job: Job, carry, stopped: str) -> dict:
    """Process 0's outputs of a run that stopped (budget or time limit): best policy, curve,
    final evaluation and ``summary.json``; returns the summary."""
    settings, trainer, host = job.settings, job.trainer, sharding.to_host
    params, stats, seed = trainer.best_params(carry)
    outputs.save_policy(
        job.run_dir,
        jax.tree.map(host, params),
        {
            "env": settings.env,
            "hidden": list(settings.hidden),
            "activation": settings.activation,
            "noise": settings.noise,
            "normalize_obs": settings.normalize_obs,
            "symmetry": settings.symmetry,
            "weights": "best_policy.msgpack holds the network's weights (theta already scaled)",
            "seed": seed,
            "archived_test_return": float(carry.isl.archive.test_fitness[seed, 0]),
        },
        None if stats is None else jax.tree.map(host, stats),
    )
    rcfg = trainer.rollout_cfg
    final = run_final_evaluation(trainer, carry, settings)
    shaped = ", ".join(([f"the reward less {rcfg.reward_shift:g} a step"] if rcfg.reward_shift else [])
                       + ([f"{rcfg.train_horizon}-step episodes"] if rcfg.train_horizon else []))
    outputs.plot_curve(job.run_dir, job.run_dir / "curve.png", f"ISL on {settings.env}", final,
                       [int(x) for x in host(carry.isl.env_steps)], shaped)
    summary = {
        "env": settings.env,
        "jit_seconds": job.jit_seconds,
        "run_seconds": job.elapsed,
        "env_steps": [int(x) for x in host(carry.isl.env_steps)],
        "train_steps": [int(x) for x in host(carry.isl.train_steps)],
        "generations": [int(x) for x in host(carry.isl.generation)],
        "final_eval": final,
        "best_test_return": [float(x) for x in host(carry.isl.archive.test_fitness[:, 0])],
        "best_test_return_note": "the archive's score of each seed's returned policy (its own test episodes"
        + (f"; shaped: the reward less {rcfg.reward_shift:g} a step" if rcfg.reward_shift else "") + ")",
        **({} if job.selection is None else {
            "best_test_return_note": f"each seed's returned policy's mean over the final selection's "
            f"{job.selection['episodes']} episodes (the task's own reward)",
            "final_select": job.selection}),
        "device": train.device_name(),
        "devices": train.config_devices(trainer),
        "stopped": stopped,
    }
    (job.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


class Interrupted(Exception):
    """Ctrl-C or SIGTERM stopped the job after a chunk; its checkpoint is saved."""

    def __init__(self, job: Job):
        super().__init__(
            f"interrupted: checkpoint saved at chunk {job.chunk_index}; continue with --resume {job.run_dir}")
        self.job = job


def train_run(settings, run_dir=None, env=None, say=print, warn=print) -> tuple[dict, Path] | None:
    """Run (or resume, when ``run_dir`` is given) the training job of ``settings`` (resolved);
    returns its summary and run folder (None on a process other than 0). ``say``: progress lines; ``warn``:
    damaged checkpoints. Raises ResumeError (no readable checkpoint) or Interrupted (a signal)."""
    trainer, carry, env = build(settings, env)
    resume = run_dir is not None
    job = Job(settings, env, trainer, Path(run_dir) if resume else new_run_folder(settings, trainer, env))
    manager = checkpoints.checkpoint_manager(job.run_dir)
    try:
        if resume:
            carry = restore(job, manager, carry, warn)
        say = say if job.main else (lambda *a, **k: None)
        compiled, job.jit_seconds = compile_chunk(trainer, carry)
        cfg = trainer.cfg
        say(f"{settings.env}: P={cfg.pop_size} split={cfg.split} seeds={settings.seeds} D={trainer.policy.dim} "
            f"budget={cfg.max_env_steps:,} steps{_reserve_note(settings)} on {train.device_name()}; "
            f"compiled in {job.jit_seconds:.1f} s; "
            f"{trainer.generations_per_chunk} generations per chunk; run folder {job.run_dir}")
        carry, stopped = _loop(job, manager, compiled, carry, say)
        checkpoints.save_checkpoint(manager, job.chunk_index, carry, job.meta())
        if stopped == "budget" and settings.final_select and job.selection is None:
            carry = final_selection(job, carry, say)
            job.chunk_index += 1  # a checkpoint of its own: a resume finds the selection made
            checkpoints.save_checkpoint(manager, job.chunk_index, carry, job.meta())
    finally:
        manager.close()
    return (finish(job, carry, stopped), job.run_dir) if job.main else None


def _reserve_note(settings) -> str:
    reserve = settings.final_select_steps()
    return f" ({reserve:,} of them kept for the final selection)" if reserve else ""


def final_selection(job: Job, carry, say=print):
    """``--final-select``: the archive re-ordered by every entry's mean return over the selection's
    episodes (``Trainer.select_final``); the record (``job.selection``) goes into the checkpoint and
    ``summary.json``."""
    settings, host = job.settings, sharding.to_host
    t0 = time.time()
    select = jax.jit(job.trainer.select_final, static_argnums=2)
    before = host(carry.isl.archive.test_fitness)
    carry, means, steps = select(carry, train.select_keys(settings.seed, settings.seeds), settings.final_select)
    means = host(means)
    job.selection = {
        "episodes": settings.final_select,
        "picked": [int(i) for i in np.argmax(means, axis=1)],  # (an empty entry's mean is -inf)
        "means": [[float(x) for x in row] for row in means],
        "archived_scores": [[float(x) for x in row] for row in before],
        "steps": [int(x) for x in host(steps)],
        "seconds": time.time() - t0,
        "keys": f"seed index i: fold_in(fold_in(key({settings.seed}), {train.SELECT_TAG}), i); mean action, "
                "the task's own reward",
    }
    say(f"final selection: archive entries {job.selection['picked']} returned (mean of {settings.final_select} "
        f"episodes each, {sum(job.selection['steps']):,} steps)")
    return carry


def _loop(job: Job, manager, compiled, carry, say):
    """``train.fit`` with the job's progress, its time limit and Ctrl-C / SIGTERM (checkpoint, Interrupted)."""
    signals = []
    handlers = {s: signal.signal(s, lambda signum, _: signals.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    progress = Progress(job, manager, carry, say)
    limit = job.settings.time_limit

    def stop():
        if limit is not None and progress.call_seconds >= 60 * limit:
            return "time_limit"
        return "interrupted" if signals else None

    try:
        carry, stopped = train.fit(compiled, carry, job.trainer.cfg, progress, stop)
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
        progress.close()
    if stopped == "interrupted":
        checkpoints.save_checkpoint(manager, job.chunk_index, carry, job.meta())
        raise Interrupted(job)
    return carry, stopped


def load_run(run_dir):
    """A run folder's resolved settings, env, trainer and newest readable checkpoint's carry."""
    run_dir = Path(run_dir)
    settings = Settings.from_config(json.loads((run_dir / "config.json").read_text()))
    env = settings.make_env()
    trainer = train.make_trainer(env, settings.isl_config(), settings.rollout_config(), settings.chunk)
    manager = checkpoints.checkpoint_manager(run_dir)
    carry, _, _ = checkpoints.restore_checkpoint(manager, trainer.init(train.seed_keys(settings.seed, settings.seeds)))
    manager.close()
    return settings, env, trainer, carry
