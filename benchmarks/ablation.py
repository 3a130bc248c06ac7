"""What ISL needs to learn: variants x tasks x 5 seeds, each scored by a fresh evaluation.

Every ISL cell is one training job (``harness.run_isl_cell``: the CLI's run, in process) of the ``default`` preset
with one or more settings changed, so each variant isolates one choice (the cells are data:
``benchmarks/cells/ablation.json``, a cell's changes over its base, with a note per group); its score is the run's
final evaluation (100 fresh episodes per seed, mean action, keys never used in training), mean +- std over seeds.
An OpenES cell runs Table 1's OpenES (``table1.run_population``) at the cell's budget, scored the same way. A cell's
run folder lives under ``--runs``; one cut by ``--time-limit`` resumes from its last checkpoint on the next call.
Results merge into ``benchmarks/results/ablation-<device>.json`` as each cell finishes.

    python -m benchmarks.ablation --tasks reacher --variants default,paper --time-limit 60   # --plan: what is left
    python -m benchmarks.ablation --table --readme docs/ablation.md   # the table from the results file
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from pathlib import Path

from benchmarks import harness
from isl_jax.presets import RETIRED, retired_used
from isl_jax.values import SettingsError

# The cells, as data: each a settings change over its base cell (none: the task's entry of the default preset), in
# the order they were added, grouped with the note of what they asked (benchmarks/cells/ablation.json).
CELLS = Path(__file__).parent / "cells" / "ablation.json"


def load_cells(path: Path = CELLS) -> dict:
    """Each cell's CLI settings over the default preset, by id, in the order the file lists them: its base's
    settings, then its own changes (a base must come before the cells built on it)."""
    out = {}
    for group in json.loads(path.read_text())["groups"]:
        for cell in group["cells"]:
            if cell["id"] in out:
                raise ValueError(f"{path.name}: cell {cell['id']!r} is listed twice")
            if "base" in cell and cell["base"] not in out:
                raise ValueError(f"{path.name}: cell {cell['id']!r} names base {cell['base']!r}, not listed before it")
            out[cell["id"]] = {**(out[cell["base"]] if "base" in cell else {}), **cell["changes"]}
    return out


VARIANTS = load_cells()
# The variants of settings removed since (``presets.RETIRED``): their cells stay in the results files and the docs
# tell what they gave; they no longer run.
_ORDER = {name: i for i, name in enumerate(VARIANTS)}  # the order the variants were added, the retired ones too
RETIRED_VARIANTS = {name: v for name, v in VARIANTS.items() if retired_used(v)}
# The others without the removed settings they name at their off value (they ran without them).
VARIANTS = {name: {k: x for k, x in v.items() if k not in RETIRED} for name, v in VARIANTS.items()
            if name not in RETIRED_VARIANTS}


def run_openes_cell(task, budget, seeds, runs: Path) -> dict | None:
    """Table 1's OpenES (``table1.run_population``: evosax Open_ES, P = 256, acting with ISL's
    default policy and training fitness) at this cell's budget, scored like ISL's cells; None if
    cut (it resumes from its folder under ``runs``)."""
    from benchmarks import table1

    recs = table1.run_population(task, "OpenES", budget, list(range(seeds)), runs / "openes", minutes=1e9, quick=False)
    if recs is None:
        return None
    cell = table1.cell_of(recs)
    return {**cell, "algo": "OpenES", "run_seconds": 60 * cell["wall_minutes"], "jit_seconds": 0.0}


def plan(results, tasks, variants, runs: Path):
    left = []
    for task in tasks:
        for variant in variants:
            if variant in results.get("cells", {}).get(task, {}):
                continue
            folder = harness.run_folder(harness.cell_dir(runs, task, variant))
            left.append(f"{task}/{variant}: " + (f"resumes {folder}" if folder else "not started"))
    return left


# The settings the ablation table shows in columns of their own.
COLUMNS = ("preset", "param", "hidden_gain", "output_gain", "init_scale", "noise", "normalize_obs", "common_keys",
           "retest", "paired_tests", "paired_shift", "archive_size", "learners", "imitate_low", "imitate_high")
# The removed settings whose value was "off" at 1.
NEUTRAL_AT_1 = ("leaders", "pair_agents", "pair_starts_share", "stride_test")


def _norm(x):
    if isinstance(x, (list, tuple, dict)) and not x:
        return None  # an empty list or mapping: nothing set
    if isinstance(x, (list, tuple)):
        return [_norm(v) for v in x]
    if isinstance(x, dict):
        return {k: _norm(v) for k, v in sorted(x.items())}
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x


def _text(x) -> str:
    x = _norm(x)
    if x is None:
        return "none"
    if isinstance(x, list):
        return ",".join(map(_text, x)) or "none"
    if isinstance(x, dict):
        return ";".join(f"{k}={_text(v)}" for k, v in x.items())
    return f"{x:g}" if isinstance(x, float) else str(x)


@functools.cache
def _preset_settings(task: str, preset: str):
    from isl_jax.settings import Settings

    return Settings(env=task, preset=preset)


def changed(st: dict, task: str, preset: str = "paper", shown=COLUMNS) -> str:
    """The settings a cell's record lists with a value other than ``preset`` gives ``task``, as name=value (a
    removed setting, ``presets.RETIRED``, where it was on), except those in ``shown``."""
    base = _preset_settings(task, preset)
    out = []
    for k, v in st.items():
        if k in shown or v is None:
            continue
        if k in RETIRED:
            if v not in (False, 0, "", [], "none") and not (k in NEUTRAL_AT_1 and v == 1):
                out.append(f"{k}={_text(v)}")
        elif _norm(v) != _norm(getattr(base, k, None)):
            out.append(f"{k}={_text(v)}")
    return ", ".join(out) or "—"


def terms_text(final: dict) -> str:
    """A final evaluation's reward terms and episode length (means over seeds), "—" if unrecorded."""
    parts = [f"{k.removeprefix('reward_')} {v['mean']:.1f}" for k, v in final.get("terms", {}).items()]
    if "length" in final:
        parts.append(f"{final['length']['mean']:.0f} steps")
    return ", ".join(parts) or "—"


def table(results) -> str:
    """docs/ablation.md's table: per task and variant, the settings that run used and its fresh evaluation
    (mean +- std over seeds of each seed's 100-episode mean) beside the archive's own score."""
    lines = ["| task | variant | param (gains) | noise | obs norm | common keys | re-test, archive | learners | a, b "
             "| other | fresh eval (100 ep./seed) | reward terms, length | archived best | env steps | wall min "
             "| device |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    order = _ORDER
    for task, cells in results.get("cells", {}).items():
        for variant, c in sorted(cells.items(), key=lambda kv: order.get(kv[0], len(order))):
            fe, st = c["final_eval"], c["settings"]
            arch = c.get("archived_best_test_return")
            arch_s = f"{sum(arch) / len(arch):.2f}" if arch else "—"
            steps = sum(c["env_steps"]) / len(c["env_steps"])
            wall = (c["run_seconds"] + c.get("jit_seconds", 0)) / 60
            seeds = len(fe["per_seed_mean"])
            if c["algo"] == "OpenES":
                init = st.get("init", "theta ~ N(0, 1)")
                param = st.get("param", "plain") + (f" ({st['output_gain']:g})" if "output_gain" in st else "")
                norm = {True: "yes", False: "no"}[bool(st.get("normalize_obs"))]
                cols = f"{param}, {init} | — | {norm} | — | — | — | — | evosax OpenES, P = {st['pop']}"
            else:
                param = st["param"] + (f" ({st['hidden_gain']:g}, {st['output_gain']:g})" if st["param"] == "fan_in"
                                       else f" (init {st['init_scale']:g})")
                yes = {True: "yes", False: "no"}
                paired = ""
                if st.get("paired_tests"):
                    paired = " (paired, own re-tests)" if st.get("paired_shift") is False else " (paired)"
                retest = f"{yes[st['retest']]}{paired}, {st.get('archive_size') or 1}"
                cols = (f"{param} | {st['noise']} | {yes[st['normalize_obs']]} | {yes[st['common_keys']]} | {retest} "
                        f"| {st.get('learners') or 'own'} | {st['imitate_low']:g}, {st['imitate_high']:g} "
                        f"| {changed(st, task)}")
            lines.append(
                f"| {task} | {variant} | {cols} | **{fe['mean']:.2f} ± {fe['std']:.2f}** ({seeds} seeds) "
                f"| {terms_text(fe)} | {arch_s} | {steps / 1e6:.2f}M | {wall:.1f} | {c['device'].split(':')[-1]} |"
            )
    return "\n".join(lines)


LOCOMOTION = ("hopper", "walker2d", "ant", "halfcheetah")


def locomotion_summary(results: dict, seeds: int = 5, best: int | None = 3) -> str:
    """The README's table: the locomotion cells at their task's full budget and ``seeds`` seeds (each
    task's ``best`` by fresh mean and its ``default`` cell; None: all), in the order the variants were
    added (each a step from the ones before), with what it set beyond the ``default`` preset's base and
    its fresh evaluation with the terms for moving and staying up ("—": a cell evaluated before the
    terms were recorded)."""
    lines = ["| task | cell | settings (beyond the `default` preset's base) | fresh eval (100 ep./seed, 5 seeds) "
             "| moving term | healthy / survive term (1 a step upright) |", "|---|---|---|---|---|---|"]
    order = _ORDER
    for task in LOCOMOTION:
        full = {}
        for variant, c in results.get("cells", {}).get(task, {}).items():
            fe, st = c["final_eval"], c.get("settings", {})
            # A cell with --final-select stops training that selection's steps early; where episodes fall,
            # the selection's own steps add less than it kept.
            reserve = harness.run_settings(task, st).final_select_steps()
            if not (c.get("algo") == "OpenES" or not c.get("complete", True) or len(fe["per_seed_mean"]) != seeds
                    or min(c["env_steps"]) < harness.budget(task) - reserve):
                full[variant] = c
        if best is not None:
            top = sorted(full, key=lambda v: -full[v]["final_eval"]["mean"])[:best]
            full = {v: c for v, c in full.items() if v in top or v == "default"}
        for variant, c in sorted(full.items(), key=lambda kv: order.get(kv[0], len(order))):
            fe, st = c["final_eval"], c.get("settings", {})
            setting = changed(st, "point", "default", shown=("preset",))  # a task with no entry: the base
            terms = fe.get("terms", {})
            alive = next((v for k, v in terms.items() if "healthy" in k or "survive" in k), None)
            # The term that pays for moving: brax's reward_forward, halfcheetah's reward_run.
            moving = next((v for k, v in terms.items() if "forward" in k or k.endswith("_run")), None)
            alive_s, moving_s = ("—" if t is None else f"{t['mean']:.0f}" for t in (alive, moving))
            lines.append(
                f"| {task} | {variant} | {setting} | **{fe['mean']:,.0f} ± {fe['std']:,.0f}** "
                f"| {moving_s} | {alive_s} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.ablation", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="reacher")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=None, help="env steps per seed (default: the paper's, envs.SPECS)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="minutes for this call, all cells together")
    ap.add_argument("--runs", default=str(harness.ROOT / "runs" / "ablation"), help="parent of the cells' run folders")
    ap.add_argument("--results", default=None, help="results file (default: results/ablation-<device>.json)")
    ap.add_argument("--plan", action="store_true", help="print the cells not yet done and exit")
    ap.add_argument("--table", action="store_true", help="print the markdown table, exit")
    ap.add_argument("--readme", default=None, help="with --table: also write it into the file's ablation-table markers")
    ap.add_argument("--summary", default=None,
                    help="with --table: write the locomotion cells at full budget and 5 seeds into this file "
                    "between its locomotion markers (README.md)")
    args = ap.parse_args(argv)
    tasks = [t for t in args.tasks.split(",") if t]
    variants = [v for v in args.variants.split(",") if v]
    import envs

    retired = [v for v in variants if v in RETIRED_VARIANTS]
    if retired:
        removed = sorted({k for v in retired for k in retired_used(RETIRED_VARIANTS[v])})
        return harness.error("ablation", f"{', '.join(retired)} used settings removed since ({', '.join(removed)}): "
                             "their cells stay in the results files")
    unknown = [v for v in variants if v not in VARIANTS] + [t for t in tasks if t not in envs.SPECS]
    if unknown:
        return harness.error("ablation", f"unknown task or variant: {', '.join(unknown)}")
    from isl_jax.train import device_slug

    path = Path(args.results) if args.results else harness.RESULTS / f"ablation-{device_slug()}.json"
    runs = Path(args.runs)
    results = harness.load_results(path)
    if args.plan:
        print("\n".join(plan(results, tasks, variants, runs)) or "nothing left")
        return 0
    if args.table:
        text = table(results)
        print(text)
        try:
            if args.readme:
                harness.write_between_markers(Path(args.readme), "ablation-table", text)
            if args.summary:
                harness.write_between_markers(Path(args.summary), "locomotion", locomotion_summary(results))
        except (OSError, ValueError) as e:
            return harness.error("ablation", str(e))
        return 0
    try:
        return _run_cells(args, tasks, variants, path, runs)
    except harness.CellInterrupted as err:
        print(f"ablation: {err}", file=sys.stderr)
        return harness.EXIT_INTERRUPTED
    except SettingsError as err:  # a run folder under --runs this version cannot resume
        return harness.error("ablation", str(err))


def _run_cells(args, tasks, variants, path, runs) -> int:
    t_end = time.time() + 60 * args.time_limit
    for task in tasks:
        cell_budget = int(args.budget or harness.budget(task))
        for variant in variants:
            if variant in harness.load_results(path).get("cells", {}).get(task, {}):
                continue
            minutes = (t_end - time.time()) / 60
            if minutes < 1:
                print("time limit reached", flush=True)
                return 0
            if VARIANTS[variant].get("algo") == "OpenES":
                record = run_openes_cell(task, cell_budget, args.seeds, runs)
            else:
                record = harness.run_isl_cell(task, variant, cell_budget, args.seeds, runs, minutes, [],
                                              VARIANTS[variant])
            if record is None:
                print(f"{task}/{variant}: cut by the time limit; resumes next call", flush=True)
                return 0
            record["budget"] = cell_budget
            harness.save_result(path, task, variant, record)
            fe = record["final_eval"]
            print(f"{task}/{variant}: fresh eval {fe['mean']:.2f} +- {fe['std']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
