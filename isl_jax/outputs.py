"""The run folder: config.json, metrics.jsonl, best policy, curve, TensorBoard, summary.json: what a training job
writes, and reads back when it resumes (its orbax checkpoints: ``checkpoints``)."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from isl_jax.isl import STYLE_NAMES

METRIC_KEYS = (
    "env_steps",
    "train_steps",
    "best_test_fitness",
    "test_fitness",
    "gen_best",
    "mean_fitness",
    "alpha",
    "nan_count",
)


def _clean(x):
    """JSON-safe scalar: non-finite floats become null."""
    x = x.item() if hasattr(x, "item") else x
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def metric_rows(metrics: dict, wall_time: float) -> list[dict]:
    """One row per active (generation, seed) of a chunk's ``[K, S]`` metrics."""
    m = {k: np.asarray(v) for k, v in metrics.items()}
    rows = []
    for g, s in zip(*np.nonzero(m["active"]), strict=True):
        row = {"seed": int(s), "generation": int(m["generation"][g, s])}
        row.update({k: _clean(m[k][g, s]) for k in METRIC_KEYS})
        if "step_multiplier" in m:  # the centre's step size, sized by its learners (``--search step_tests=N``)
            row["step_multiplier"] = round(float(m["step_multiplier"][g, s]), 6)
        row["best_style"] = STYLE_NAMES[int(m["best_style"][g, s])]
        row["wall_time"] = round(wall_time, 3)
        rows.append(row)
    rows.sort(key=lambda r: (r["generation"], r["seed"]))
    return rows


def append_metrics(path: Path, rows: list[dict]):
    with path.open("a") as f:
        for row in rows:
            f.write(json.dumps(row) + "\n")


def read_metrics(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def keep_rows(path: Path, keep):
    """Rewrite a JSON-lines log with only the rows ``keep(row)`` accepts; a missing log stays missing."""
    if path.is_file():
        path.write_text("".join(json.dumps(r) + "\n" for r in read_metrics(path) if keep(r)))


def _mean_curve(ax, curves: list, label: str, **style):
    """Mean +- std over seeds of ``[n, 2]`` (steps, value) curves, interpolated on a common grid."""
    curves = [c for c in curves if len(c)]
    if not curves:
        return
    lo, hi = max(c[0, 0] for c in curves), min(c[-1, 0] for c in curves)
    grid = np.linspace(lo, hi, 200) if hi > lo else np.array([lo])
    ys = np.stack([np.interp(grid, c[:, 0], c[:, 1]) for c in curves])
    mean, std = ys.mean(0), ys.std(0)
    line, = ax.plot(grid, mean, label=label, **style)
    ax.fill_between(grid, mean - std, mean + std, alpha=0.2, color=line.get_color())


def plot_curve(run_dir: Path, out: Path, title: str, final: dict | None = None, final_steps=(), shaped: str = ""):
    """The run's curve, mean +- std over seeds: its main line the true return (``true_curve.jsonl``: fresh
    whole episodes of the returned policy so far, the task's own reward), ending at the final evaluation
    (``final``'s per-seed means at ``final_steps``); beside it the archive's best test score, the training
    signal (``shaped``: how it differs from the true return)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, points = read_metrics(run_dir / "metrics.jsonl"), read_metrics(run_dir / "true_curve.jsonl")
    fig, ax = plt.subplots(figsize=(6, 4))
    seeds = sorted({r["seed"] for r in rows})
    true = []
    for s in seeds:
        pts = [(r["env_steps"], r["true_return"]) for r in points if r["seed"] == s]
        if final is not None and s < len(final_steps):
            pts.append((final_steps[s], final["per_seed_mean"][s]))
        true.append(np.asarray(pts, dtype=float).reshape(-1, 2))
    _mean_curve(ax, true, f"true return, {len(seeds)} seed(s)", lw=2)
    tests = [np.asarray([(r["env_steps"], r["best_test_fitness"]) for r in rows
                         if r["seed"] == s and r["best_test_fitness"] is not None], dtype=float).reshape(-1, 2)
             for s in seeds]
    _mean_curve(ax, tests, "archive's best test score" + (" (shaped)" if shaped else ""), ls="--", lw=1)
    if seeds:
        ax.legend(fontsize=8)
    eval_steps = sum(r["eval_steps"] for r in points)
    note = [f"True return: {points[0]['episodes']} fresh episodes a seed and point ({eval_steps:,} steps, "
            "not in the budget)" if points else "True return: the final evaluation"]
    if final is not None and points:
        note[0] += f"; last point: the final evaluation ({final['episodes']})"
    if shaped:
        note.append(f"Test score shaped: {shaped}")
    ax.set_xlabel("env steps (incl. test episodes)")
    fig.text(0.01, 0.01, ".\n".join(note) + ".", fontsize=6.5, va="bottom")
    ax.set_ylabel("return")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(out, dpi=100)
    plt.close(fig)


class TensorBoard:
    """Scalars per seed under brax-style names."""

    def __init__(self, log_dir: Path):
        from tensorboardX import SummaryWriter

        self.writer = SummaryWriter(str(log_dir))

    def log(self, rows: list[dict]):
        for r in rows:
            step = r["env_steps"]
            tag = f"seed{r['seed']}"
            for key, name in (
                ("best_test_fitness", "eval/episode_reward"),
                ("gen_best", "training/generation_best"),
                ("mean_fitness", "training/mean_fitness"),
                ("alpha", "training/alpha"),
            ):
                if r[key] is not None:
                    self.writer.add_scalar(f"{tag}/{name}", r[key], step)

    def log_true(self, rows: list[dict]):
        """The true-return curve's points (``job.Progress.measure``)."""
        for r in rows:
            self.writer.add_scalar(f"seed{r['seed']}/eval/true_return", r["true_return"], r["env_steps"])

    def close(self):
        self.writer.close()


def save_policy(run_dir: Path, params, meta: dict, obs_stats=None):
    """Best policy as flax msgpack (no pickle) plus a JSON description of the network; with
    observation normalisation also ``obs_stats.msgpack`` (count, mean, m2; std = sqrt(m2 / count))."""
    from flax import serialization

    (run_dir / "best_policy.msgpack").write_bytes(serialization.to_bytes(params))
    if obs_stats is not None:
        (run_dir / "obs_stats.msgpack").write_bytes(serialization.to_bytes(obs_stats))
    (run_dir / "policy.json").write_text(json.dumps(meta, indent=2))


class RunFolderError(ValueError):
    """A run folder's saved file cannot be read as the run's settings describe it (damaged, or another
    run's): the CLI prints its message as one line and exits 2."""


def _read_saved(path: Path, template, run_dir: Path):
    """``path``'s flax msgpack read onto ``template``, its arrays' shapes checked against the template's."""
    from flax import serialization

    try:
        loaded = serialization.from_bytes(template, path.read_bytes())
    except Exception as err:  # noqa: BLE001 - msgpack and flax raise many types for a damaged file
        first = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise RunFolderError(f"{path} cannot be read ({first}): a damaged file; --resume {run_dir} writes it again "
                             "from the last checkpoint") from None
    want = [tuple(jnp.shape(x)) for x in jax.tree.leaves(template)]
    got = [tuple(jnp.shape(x)) for x in jax.tree.leaves(loaded)]
    if want != got:
        raise RunFolderError(f"{path} holds arrays of shapes {got}, the run's settings ({run_dir / 'config.json'}) "
                             f"make {want}: the config does not match the saved policy")
    return loaded


def load_policy(run_dir: Path, template):
    return _read_saved(run_dir / "best_policy.msgpack", template, run_dir)


def load_obs_stats(run_dir: Path, size: int):
    """The saved observation statistics of a run's policy, or None if it has none."""
    from isl_jax import normalizer

    path = run_dir / "obs_stats.msgpack"
    if not path.is_file():
        return None
    return _read_saved(path, normalizer.init(size), run_dir)


def timestamp() -> str:
    """The run folder's suffix: local time to the second (a collision gets -2, -3, ...)."""
    import datetime as dt

    return dt.datetime.now().strftime("%Y%m%d-%H%M%S")


def make_run_folder(out: str, env_name: str, stamp: str, shared: bool = False) -> Path:
    """``out/<env>-<stamp>``, created; two runs started in the same second get folders of their
    own (``-2``, ``-3``, ...). ``shared``: every process of a multi-host job names the same one."""
    run_dir = Path(out) / f"{env_name}-{stamp}"
    if shared:
        run_dir.mkdir(parents=True, exist_ok=True)
        return run_dir
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    for n in range(2, 1000):
        try:
            run_dir.mkdir()
            return run_dir
        except FileExistsError:
            run_dir = Path(out) / f"{env_name}-{stamp}-{n}"
    raise FileExistsError(run_dir)


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("isl_jax", "jax", "jaxlib", "mujoco", "mujoco-mjx", "brax", "flax", "orbax-checkpoint"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out
