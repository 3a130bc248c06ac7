"""The README's layer table is the code's: every import in envs/, isl_jax/ and benchmarks/ (at module level
or inside a function) goes to a module of its own row or of a row above it, and no modules import each
other round a circle."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("envs", "isl_jax", "benchmarks")


def modules() -> dict[str, Path]:
    """Every module of the three packages by its dotted name (a package by its own name)."""
    out = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = f.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def _known(name: str, mods) -> str | None:
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def imports(source: str, mods) -> set[str]:
    """The modules of ``mods`` that ``source`` imports (``from pkg import sub`` counts as ``pkg.sub``)."""
    got = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            got.update(_known(a.name, mods) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            got.update(_known(f"{node.module}.{a.name}", mods) for a in node.names)
    return got - {None}


def readme_layers(mods) -> dict[str, int]:
    """Each module's row in the README's layer table, counted from the top."""
    text = (ROOT / "README.md").read_text()
    table = text[text.index("| layer | modules | what it is |"):].split("\n\n")[0].splitlines()[2:]
    layer = {}
    for row, line in enumerate(table):
        for name in line.split("|")[2].split("`")[1::2]:
            if name.endswith("/") or name == "envs":  # a whole package
                pkg = name.rstrip("/")
                for m in mods:
                    if m == pkg or m.startswith(pkg + "."):
                        layer.setdefault(m, row)
            else:
                layer[name if name == "isl_jax" else f"isl_jax.{name}"] = row
    return layer


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The import graph's strongly connected parts of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def _edges(mods):
    return {name: imports(path.read_text(), mods) - {name} for name, path in mods.items()}


def test_every_module_has_a_row_of_the_layer_table():
    mods = modules()
    layer = readme_layers(mods)
    assert sorted(set(mods) - set(layer)) == []
    assert sorted(set(layer) - set(mods)) == []  # no row names a module that is gone


def test_no_import_goes_up_the_layer_table():
    mods = modules()
    layer = readme_layers(mods)
    up = [f"{a} ({layer[a]}) imports {b} ({layer[b]})" for a, targets in _edges(mods).items()
          for b in sorted(targets) if layer[b] > layer[a]]
    assert up == []


def test_no_modules_import_each_other_round_a_circle():
    assert circles(_edges(modules())) == []


def test_the_checks_see_an_import_inside_a_function_a_circle_and_an_upward_import():
    mods = {"envs": None, "isl_jax": None, "isl_jax.isl": None, "isl_jax.run": None, "benchmarks.a": None}
    src = "import numpy\ndef f():\n    from isl_jax import run\n    import envs\n"
    assert imports(src, mods) == {"isl_jax.run", "envs"}
    assert imports("from isl_jax.isl import step", mods) == {"isl_jax.isl"}
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []
    layer = readme_layers(modules())
    assert layer["envs"] < layer["isl_jax.isl"] < layer["isl_jax.train"] < layer["isl_jax.run"]
    assert layer["benchmarks.harness"] > layer["isl_jax.run"]
