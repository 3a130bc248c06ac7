"""Issue U's screens of the stride learners as tables: each task's centre step fixed and with
``--centre-strides 5`` (five learners test 1/2 .. 2 times the centre's last step; the fittest sizes the
next), at the entry's step, a third of it and three times it (``ROWS``); and the one recipe for every
task (``RECIPE_ROWS``), its step fixed and with the strides; each extra alone (``EXTRA_ROWS``); the recipe
at the paper's budget (``FULL_ROWS``, from ``recipe-full-cpu.json``). Tuning seeds only (the screen's results
file), generated, never filled by hand:

    python -m benchmarks.strides --results benchmarks/results/screen-u-cpu.json --readme docs/recipe.md
    python -m benchmarks.strides --results benchmarks/results/recipe-full-cpu.json --readme docs/recipe.md
    python -m benchmarks.strides --results benchmarks/results/screen-u6-cpu.json --readme docs/recipe.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks import harness, table1

# (task, the centre step as the table names it, the fixed cell's variant, the strides cell's variant)
ROWS = (
    ("walker2d", "1.2 (the entry's)", "default", "strides-5"),
    ("walker2d", "0.4", "step-0.4", "strides-5-step-0.4"),
    ("walker2d", "3.6", "step-3.6", "strides-5-step-3.6"),
    ("halfcheetah", "0.667 (the entry's)", "default", "strides-5-p66"),
    ("halfcheetah", "0.222", "step-0.222", "strides-5-p66-step-0.222"),
    ("halfcheetah", "2", "step-2", "strides-5-p66-step-2"),
    ("halfcheetah", "1.2 (walker2d's)", "step-1.2", "strides-5-p66-step-1.2"),
    ("ant", "0.4", "step-0.4", "strides-5-top-38-step-0.4"),
)

# (task, what the recipe's cell ran, its fixed-step variant, its strides variant)
RECIPE_ROWS = tuple(
    (task, label, f"recipe-{name}fixed", f"recipe-{name}strides")
    for name, label in (("", "whole training episodes, shift 1"), ("h250-", "250-step training episodes, shift 1"),
                        ("h250-s09-", "250-step training episodes, shift 0.9"),
                        ("plain-", "no extras, whole training episodes"),
                        ("h250-plain-", "no extras, 250-step training episodes"))
    for task in ("hopper", "walker2d", "halfcheetah", "ant")
)


# (task, the change, the base cell's variant, the changed cell's variant): walker2d's entry with the strides,
# against each of the first recipe's changes alone.
ELEMENT_ROWS = tuple(("walker2d", label, "strides-5", f"strides-5-recipe-{name}") for name, label in (
    ("select", "an archive of 10 and a final selection over 20 episodes each"),
    ("extras", "ant's extras: each pair its own start state, centred ranks, the centre tested"),
    ("h250", "training episodes cut at 250 steps"), ("shift-1", "shift 1 (the whole alive bonus), not 0.95"),
    ("top-all", "all 38 pairs in the estimate, not the best 30"), ("step-1", "centre step 1, not 1.2")))


# (task, the extra, the second form's variant, the variant with the extra): each of ant's extras alone, on the
# form the recipe's horizon rule picks (whole training episodes where the body falls, 250 steps where it stands).
EXTRA_ROWS = tuple(
    (task, label, f"recipe-{h}plain-strides", f"recipe-{h}plain-{name}-strides")
    for task, h in (("hopper", ""), ("walker2d", ""), ("halfcheetah", "h250-"), ("ant", "h250-"))
    for name, label in (("starts", "each pair its own start state"), ("ranks", "centred ranks"),
                        ("testc", "the centre tested"))
)

# The recipe (``--preset recipe``) against its step fixed, at the paper's budget (``recipe-full-cpu.json``).
FULL_ROWS = tuple((task, "the paper's budget", "recipe-fixed", "recipe")
                  for task in ("hopper", "walker2d", "halfcheetah", "ant"))

# The fifth screen: the learners test half the centre's strides (``stride_test`` 0.5: the centre steps twice what a
# one-generation test finds fittest), against the step fixed, at the paper's budget.
HALF_ROWS = tuple((task, "the paper's budget", "recipe-fixed", "recipe-test-half")
                  for task in ("hopper", "walker2d", "halfcheetah", "ant"))

# The sixth screen: five learners of their own trailing the centre (Eq. 8; ``recipe-own-5``), the step fixed, against
# the step fixed with one ranked learner, at 1M steps (``screen-u6-cpu.json``).
OWN_ROWS = tuple((task, "1M steps", "recipe-fixed", "recipe-own-5")
                 for task in ("hopper", "walker2d", "halfcheetah", "ant"))

# The sixth screen's form at the paper's budget (``recipe-full-cpu.json``).
OWN_FULL_ROWS = (("walker2d", "the paper's budget", "recipe-fixed", "recipe-own-5"),)

# The recipe's population against fewer pairs (hopper: ARS runs 8), at the paper's budget.
POP_ROWS = (("hopper", "9 pairs (P 24)", "recipe", "recipe-p24"), ("hopper", "19 pairs (P 44)", "recipe", "recipe-p44"))


BUDGET_OF = {"1M steps": True, "the paper's budget": False}  # a row's budget label: whether its cells ran 1M steps


def _short(cell: dict) -> bool | None:
    """Whether ``cell`` ran 1M steps (a screen's), None if it records no budget."""
    return None if "budget" not in cell else cell["budget"] == 1_000_000


def table(results: dict, rows=ROWS, label: str = "centre step", columns=("fixed", "with the strides")) -> str:
    """The markdown table of ``rows``' cells that ``results`` holds: fresh means ± sample std over the seeds,
    Welch's p of the two, and each strides seed's step multiplier at the end of its run."""
    cells = results.get("cells", {})
    lines = [f"| task | {label} | {columns[0]} | {columns[1]} | Welch p | the multiplier at the end, a seed |",
             "|---|---|---|---|---|---|"]
    for task, step, fixed, strided in rows:
        a, b = cells.get(task, {}).get(fixed), cells.get(task, {}).get(strided)
        if a is None or b is None or step in BUDGET_OF and _short(a) not in (None, BUDGET_OF[step]):
            continue  # a cell missing, or of another budget than the row names (a cell recording none: any)
        x, y = a["final_eval"]["per_seed_mean"], b["final_eval"]["per_seed_mean"]
        mult = ", ".join(f"{m:.2f}" for m in b.get("step_multiplier", [])) or "—"
        lines.append(f"| {task} | {step} | {_fmt(x)} | {_fmt(y)} | {table1.welch(x, y):.2f} | {mult} |")
    return "\n".join(lines)


def _fmt(per_seed: list) -> str:
    """Mean ± sample std (ddof 1) over the seeds' fresh means."""
    return f"{np.mean(per_seed):,.0f} ± {np.std(per_seed, ddof=1):,.0f} ({len(per_seed)} seeds)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.strides", description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default="benchmarks/results/screen-u-cpu.json")
    ap.add_argument("--readme", help="also write the tables into this file between its strides-table, "
                                     "recipe-table and elements-table markers")
    args = ap.parse_args(argv)
    results = harness.load_results(Path(args.results))
    tables = {
        "strides-table": table(results),
        "recipe-table": table(results, RECIPE_ROWS, "the recipe (centre step 1)"),
        "elements-table": table(results, ELEMENT_ROWS, "the change", ("the entry with the strides", "with the change")),
        "extras-table": table(results, EXTRA_ROWS, "the extra", ("the recipe's form", "with the extra")),
        "recipe-full-table": table(results, FULL_ROWS, "budget", ("the recipe (the step fixed)",
                                                                   "its first form (strides)")),
        "recipe-pop-table": table(results, POP_ROWS, "pairs", ("the recipe (38 pairs, P 82)", "fewer pairs")),
        "recipe-half-table": table(results, HALF_ROWS, "budget", ("the step fixed", "the strides tested at half")),
        "recipe-own-table": table(results, OWN_ROWS, "budget", ("the step fixed, 1 ranked learner",
                                                                "5 learners of their own")),
        "recipe-own-full-table": table(results, OWN_FULL_ROWS, "budget", ("the step fixed, 1 ranked learner",
                                                                          "5 learners of their own")),
    }
    tables = {name: text for name, text in tables.items() if text.count("\n") > 1}  # those with a row
    print("\n\n".join(tables.values()))
    if args.readme:  # each table with rows where the file has its markers
        doc = Path(args.readme)
        for name, table_text in tables.items():
            if f"<!-- {name} -->" in doc.read_text():
                harness.write_between_markers(doc, name, table_text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
