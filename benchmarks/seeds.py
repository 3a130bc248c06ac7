"""The two seed sets, and Table 1's results kept seed by seed.

Tuning seeds choose: every screen, ablation and default is decided on them (the ablation's base
seeds 0 and 5, screens' 0-2, the checks on 100-104). Report seeds only report: Table 1 and the
README's headline figures come from them, after every choice is made, and no tuning run uses one.

A report seed ``s`` trains and evaluates as the CLI's ``--seed s --seeds 1`` does, whatever else
runs beside it: training from ``fold_in(key(s), 0)`` (brax's trainers and DDPG from their own
``seed=s``), the final evaluation from ``train.eval_keys(s, 1)``, whose root ``key(s)`` no tuning run
shares. So a cell's seeds can run in one process or in five, on one call or over many, with the same keys
(DDPG's seeds vmapped in one program on a GPU: floats of batched matmuls, which differ from one seed's and
grow over training); each finished seed is one file, ``<task>--<algo>--seed-<s>.json``, under the
device's folder of ``benchmarks/results/table1/``.
"""

from __future__ import annotations

import json
from pathlib import Path

REPORT_SEEDS = (1000, 1001, 1002, 1003, 1004)


class TuningSeedError(ValueError):
    """A report cell asked for a seed outside the report set (a tuning seed)."""


def is_report(seed: int) -> bool:
    return int(seed) in REPORT_SEEDS


def check_report(seeds) -> list[int]:
    """``seeds`` as a list, if every one is a report seed; else ``TuningSeedError``."""
    seeds = [int(s) for s in seeds]
    if bad := [str(s) for s in seeds if not is_report(s)]:
        raise TuningSeedError(f"seed {', '.join(bad)} is a tuning seed: Table 1 cells take only the "
                              f"report seeds {REPORT_SEEDS[0]}-{REPORT_SEEDS[-1]}")
    return seeds


def check_tuning(seeds) -> list[int]:
    """``seeds`` as a list, if none of them is a report seed (what a screen or ablation may use)."""
    seeds = [int(s) for s in seeds]
    if bad := [str(s) for s in seeds if is_report(s)]:
        raise ValueError(f"seed {', '.join(bad)} is a report seed: screens and ablations take tuning seeds only")
    return seeds


def slug(algo: str) -> str:
    return algo.replace(" (", "-").replace(")", "").replace(" ", "-").replace("+", "plus")


def seed_path(folder: Path, task: str, algo: str, seed: int) -> Path:
    return Path(folder) / f"{task}--{slug(algo)}--seed-{int(seed)}.json"


def save_seed(folder: Path, record: dict) -> Path:
    """Write one finished seed's record (``task``, ``algo``, ``seed`` and ``train_seeds`` in it)."""
    check_report(record["train_seeds"])
    assert record["train_seeds"] == [record["seed"]]
    path = seed_path(folder, record["task"], record["algo"], record["seed"])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1))
    tmp.replace(path)
    return path


def load_seed(folder: Path, task: str, algo: str, seed: int) -> dict | None:
    path = seed_path(folder, task, algo, seed)
    return json.loads(path.read_text()) if path.is_file() else None


def load_seeds(folder: Path) -> list[dict]:
    """Every seed record under ``folder`` (a device's folder, or the parent of several)."""
    return [json.loads(p.read_text()) for p in sorted(Path(folder).rglob("*--seed-*.json"))]
