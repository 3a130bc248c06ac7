"""Run-folder outputs: config.json, metrics.jsonl, orbax checkpoints, best policy, curve, TensorBoard."""

from __future__ import annotations

import json
from pathlib import Path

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


def truncate_metrics(path: Path, generations: np.ndarray):
    """Keep only rows before each seed's checkpointed generation (drops work lost to a kill)."""
    rows = [r for r in read_metrics(path) if r["generation"] < int(generations[r["seed"]])]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))


def plot_curve(metrics_path: Path, out: Path, title: str):
    """Best test return vs env steps, mean +- std over seeds (interpolated on a common grid)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_metrics(metrics_path)
    fig, ax = plt.subplots(figsize=(6, 4))
    seeds = sorted({r["seed"] for r in rows})
    curves = []
    for s in seeds:
        pts = [(r["env_steps"], r["best_test_fitness"]) for r in rows if r["seed"] == s]
        pts = [(x, y) for x, y in pts if y is not None]
        if pts:
            curves.append(np.asarray(pts, dtype=float))
    if curves:
        lo = max(c[0, 0] for c in curves)
        hi = min(c[-1, 0] for c in curves)
        grid = np.linspace(lo, hi, 200) if hi > lo else np.array([lo])
        ys = np.stack([np.interp(grid, c[:, 0], c[:, 1]) for c in curves])
        mean, std = ys.mean(0), ys.std(0)
        ax.plot(grid, mean, label=f"ISL, {len(curves)} seed(s)")
        ax.fill_between(grid, mean - std, mean + std, alpha=0.3)
        ax.legend()
    ax.set_xlabel("env steps (incl. test episodes)")
    ax.set_ylabel("best test return")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


class TensorBoard:
    """Scalars per seed under brax-style names; a no-op if tensorboardX is missing."""

    def __init__(self, log_dir: Path):
        try:
            from tensorboardX import SummaryWriter
        except ImportError:  # pragma: no cover - tensorboardX is a dependency
            self.writer = None
            return
        self.writer = SummaryWriter(str(log_dir))

    def log(self, rows: list[dict]):
        if self.writer is None:
            return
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

    def close(self):
        if self.writer is not None:
            self.writer.close()


def save_policy(run_dir: Path, params, meta: dict, obs_stats=None):
    """Best policy as flax msgpack (no pickle) plus a JSON description of the network; with
    observation normalisation also ``obs_stats.msgpack`` (count, mean, m2; std = sqrt(m2 / count))."""
    from flax import serialization

    (run_dir / "best_policy.msgpack").write_bytes(serialization.to_bytes(params))
    if obs_stats is not None:
        (run_dir / "obs_stats.msgpack").write_bytes(serialization.to_bytes(obs_stats))
    (run_dir / "policy.json").write_text(json.dumps(meta, indent=2))


def load_policy(run_dir: Path, template):
    from flax import serialization

    return serialization.from_bytes(template, (run_dir / "best_policy.msgpack").read_bytes())


def load_obs_stats(run_dir: Path, size: int):
    """The saved observation statistics of a run's policy, or None if it has none."""
    from flax import serialization

    from isl_jax import normalizer

    path = run_dir / "obs_stats.msgpack"
    if not path.is_file():
        return None
    return serialization.from_bytes(normalizer.init(size), path.read_bytes())


def timestamp() -> str:
    """The run folder's suffix: local time to the second (a collision gets -2, -3, ...)."""
    import datetime as dt

    return dt.datetime.now().strftime("%Y%m%d-%H%M%S")
