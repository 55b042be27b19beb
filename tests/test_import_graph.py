"""The import graph of shellbuckle/ and derive/, counting imports inside functions (issue 21).

No import cycle may be added.  The cycles that remain are listed in KNOWN_CYCLES and may only shrink: a
cycle that is broken must be removed from the list (the test says so), a new one fails.
"""

import ast
import os
from collections import defaultdict

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("shellbuckle", "derive")

# strongly connected components left: none.  Broken in issue 21: the 7-module cycle api/barrier.axisym/plots/
# scenes/shell3d.* (the `barrier` command moved to shellbuckle/cli/barrier.py, the scene figures to
# shellbuckle/scenes/figures.py), derive.build/derive.jacobian, errors/rg.flow, sweep/sweep.dataset (the package
# split into spec/rows/journal/backends/driver; no part imports the package).
KNOWN_CYCLES: list = []


def modules() -> dict:
    out = {}
    for pkg in PACKAGES:
        for dp, _, fns in os.walk(os.path.join(ROOT, pkg)):
            for fn in fns:
                if fn.endswith(".py"):
                    rel = os.path.relpath(os.path.join(dp, fn), ROOT)[:-3].replace(os.sep, ".")
                    out[rel[: -len(".__init__")] if rel.endswith(".__init__") else rel] = os.path.join(dp, fn)
    return out


def graph(mods: dict) -> dict:
    """module -> the project modules it imports (anywhere in the file, also inside functions)."""

    def known(name):
        while name and name not in mods:
            name = name.rsplit(".", 1)[0] if "." in name else ""
        return name

    g = defaultdict(set)
    for m, path in mods.items():
        is_pkg = path.endswith("__init__.py")
        for node in ast.walk(ast.parse(open(path).read(), path)):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = m if is_pkg else m.rsplit(".", 1)[0]
                    for _ in range(node.level - 1):
                        pkg = pkg.rsplit(".", 1)[0]
                    base = pkg + ("." + base if base else "")
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                t = known(t)
                if t and t != m:
                    g[m].add(t)
    return g


def cycles(g: dict, nodes) -> list:
    """Strongly connected components with more than one module (Tarjan; the depth of the recursion is at most the
    number of modules, ~150, so the interpreter's limit is not touched)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return out


def test_no_new_import_cycle():
    mods = modules()
    found = cycles(graph(mods), mods)
    new = [sorted(c) for c in found if not any(c <= k for k in KNOWN_CYCLES)]
    assert not new, f"new import cycles: {new}"
    gone = [sorted(k) for k in KNOWN_CYCLES if not any(k & c for c in found)]
    assert not gone, f"cycles broken (remove them from KNOWN_CYCLES): {gone}"


def test_the_walker_finds_a_cycle_inside_functions(tmp_path):
    """The walker counts an import inside a function (a cycle hidden there is still a cycle)."""
    pkg = tmp_path / "shellbuckle"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from shellbuckle import b\n")
    (pkg / "b.py").write_text("def f():\n    from . import a\n")
    mods = {"shellbuckle": str(pkg / "__init__.py"), "shellbuckle.a": str(pkg / "a.py"),
            "shellbuckle.b": str(pkg / "b.py")}
    assert cycles(graph(mods), mods) == [{"shellbuckle.a", "shellbuckle.b"}]
