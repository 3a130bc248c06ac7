"""The harness the benchmarks share: a cell's ISL run through the job API (resumed from its run folder,
its settings checked against what the cell asks for), its record, and the results file it merges
into under a lock. ``ablation`` (screens and ablations on tuning seeds) and ``table1`` (report seeds)
both run their ISL cells through ``run_isl_cell``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks import seeds as report
from isl_jax.settings import COMPUTED

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


def error(prog: str, message: str) -> int:
    """A harness's one-line error on stderr; its exit status, 2."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2


def budget(task: str) -> int:
    """A task's budget: the paper's (``envs.SPECS``, the table the CLI and Table 1 read)."""
    import envs

    return int(envs.spec(task).max_env_steps)


def cell_dir(runs: Path, task: str, variant: str) -> Path:
    return runs / f"{task}--{variant}"


def load_results(path: Path) -> dict:
    return json.loads(path.read_text()) if path.is_file() else {"cells": {}}


def train_seeds(record: dict) -> list[int]:
    """The root seeds a cell's runs trained from: its CLI runs' ``--seed`` (seed index i of ``--seeds N``
    trains from ``fold_in(key(seed), i)``, so one root serves all N), 0 for a record that lists none."""
    return [int(record.get("settings", {}).get("seed") or 0)]


def save_result(path: Path, task: str, variant: str, record: dict):
    """Merge one cell into the results file (``update_json``: processes that fill other cells of the same file at
    the same time lose nothing). The cell lists its ``train_seeds``; a cell trained from a report seed is refused
    (screens and ablations choose on tuning seeds only)."""
    record = {**record, "train_seeds": report.check_tuning(record.get("train_seeds") or train_seeds(record))}
    update_json(path, lambda results: results.setdefault("cells", {}).setdefault(task, {}).update({variant: record}))


def update_json(path: Path, change, empty=None):
    """Re-read the JSON file ``path`` (``empty``, default ``{"cells": {}}``, if there is none), ``change`` it in place
    and write it back, under a lock: processes that fill the same file at the same time lose nothing."""
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        data = json.loads(path.read_text()) if path.is_file() else (empty or {"cells": {}})
        change(data)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(path)


def merge_row(path: Path, row: dict, keys: tuple, **head):
    """``update_json`` that puts ``row`` into the file's ``rows`` in place of any with the same ``keys``; ``head``:
    the file's other entries."""
    same = lambda r: [r.get(k) for k in keys]  # noqa: E731
    update_json(path, lambda d: d.update(head, rows=[r for r in d["rows"] if same(r) != same(row)] + [row]),
                {"rows": []})


def run_folder(parent: Path) -> Path | None:
    folders = sorted(p for p in parent.glob("*-2*") if (p / "config.json").is_file())
    return folders[-1] if folders else None


def run_isl_cell(task, variant, budget, seeds, runs: Path, minutes, extra, overrides: dict) -> dict | None:
    """One ISL run through the job API, in this process (resumed if its folder exists); the record, or None if
    cut by the time limit.
    ``overrides``: the cell's CLI settings over the task's entry, ``extra`` more CLI options; ``variant`` names
    its folder. Ctrl-C or SIGTERM checkpoints the run and raises CellInterrupted."""
    import dataclasses
    import shutil

    from isl_jax import cache, job
    from isl_jax.run import build_parser, load_run_settings, settings_from_args
    from isl_jax.sections import section_options

    parent = cell_dir(runs, task, variant)
    parent.mkdir(parents=True, exist_ok=True)
    folder = run_folder(parent)
    options = ["--env", task, "--seeds", str(seeds), "--max-steps", str(budget), *section_options(overrides),
               *extra, "--out", str(parent)]
    if folder is not None:
        ran = json.loads((folder / "config.json").read_text())["settings"]
        if not ran_settings(task, ran, options):
            folder = None  # another budget, seed count or settings (a default moved on): a new run folder beside it
    if folder is not None and (folder / "summary.json").is_file():
        summary = json.loads((folder / "summary.json").read_text())
        if summary["stopped"] == "budget":
            return record(folder, summary)
    if folder is not None and not any(p.name.isdigit() for p in (folder / "checkpoints").glob("*")):
        shutil.rmtree(folder)  # cut before its first checkpoint: start the cell again
        folder = None
    settings = load_run_settings(folder) if folder is not None else settings_from_args(
        vars(build_parser().parse_args(options)))
    settings = dataclasses.replace(settings, time_limit=minutes, quiet=True)  # the call's limit, as --resume's
    cache.enable()
    print(f"{task}/{variant}: {'resuming ' + str(folder) if folder else 'a new run under ' + str(parent)}", flush=True)
    try:
        summary, folder = job.train_run(settings, folder, say=lambda *_: None,
                                        warn=lambda m: print(f"{task}/{variant}: warning: {m}", flush=True))
    except (job.Interrupted, KeyboardInterrupt):
        raise CellInterrupted(f"{task}/{variant}: interrupted; its checkpoint is saved and the next call resumes it") \
            from None
    return record(folder, summary) if summary["stopped"] == "budget" else None


EXIT_INTERRUPTED = 130  # after Ctrl-C or SIGTERM, a cell's checkpoint saved


class CellInterrupted(Exception):
    """A cell's run stopped by Ctrl-C or SIGTERM: the harness says so in one line, exit 130."""


# The settings a cell's record lists: what its run computes (``settings.COMPUTED``), less the task, budget and seeds,
# which the record keeps apart.
RECORDED_SETTINGS = tuple(k for k in COMPUTED if k not in ("env", "max_steps", "seeds"))


def record(folder: Path, summary: dict) -> dict:
    config = json.loads((folder / "config.json").read_text())
    curve = []
    with (folder / "metrics.jsonl").open() as f:
        for line in f:
            row = json.loads(line)
            curve.append([row["seed"], row["env_steps"], row["best_test_fitness"]])
    return {"algo": "ISL", "settings": {k: config["settings"].get(k) for k in RECORDED_SETTINGS},
            "final_eval": summary["final_eval"], "archived_best_test_return": summary["best_test_return"],
            **{k: summary[k] for k in ("env_steps", "train_steps", "generations", "run_seconds", "jit_seconds",
                                       "device")},
            "run_folder": folder.name, "complete": summary["stopped"] == "budget", "archived_curve": _thin(curve)}


def _thin(curve, points=40):
    by_seed = {}
    for seed, steps, best in curve:
        by_seed.setdefault(seed, []).append([steps, best])
    out = {}
    for seed, rows in by_seed.items():
        stride = max(1, len(rows) // points)
        out[str(seed)] = rows[::stride] + ([rows[-1]] if (len(rows) - 1) % stride else [])
    return out


def ran_settings(task: str, ran: dict, options: list) -> bool:
    """Whether a run folder's saved settings are what a cell's CLI options give today (read by the
    CLI's own parser; its budget, seeds and every recorded setting): a folder of a variant whose preset
    has moved on is not resumed."""
    from isl_jax.run import build_parser, settings_from_args

    saved = run_settings(task, ran)
    wanted = settings_from_args(vars(build_parser().parse_args(options)))
    return all(getattr(saved, k) == getattr(wanted, k)
               for k in ("max_steps", "seeds", *RECORDED_SETTINGS) if k != "preset")


def run_settings(task: str, st: dict):
    """A record's settings read as its run folder's (a setting it does not list: what such a run used; a
    removed one, ``presets.RETIRED``, left out: ``retired_used`` tells whether the record ran one)."""
    from isl_jax.presets import RETIRED
    from isl_jax.settings import Settings

    kept = {k: v for k, v in st.items() if v is not None and k not in RETIRED}
    return Settings.from_run({**kept, "env": task})


def write_between_markers(path: Path, name: str, text: str):
    """Replace what lies between ``<!-- name -->`` and ``<!-- /name -->`` in ``path``."""
    doc = path.read_text()
    start, end = f"<!-- {name} -->\n", f"<!-- /{name} -->"
    if start not in doc or end not in doc:
        raise ValueError(f"{path} has no <!-- {name} --> ... <!-- /{name} --> markers")
    i, j = doc.index(start) + len(start), doc.index(end)
    path.write_text(doc[:i] + text + "\n" + doc[j:])
