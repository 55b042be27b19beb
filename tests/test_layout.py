"""Parts that fit on a screen, and arrows that point down (issue 21).

* No hand-written module of shellbuckle/ or derive/ over MAX_MODULE_LINES lines; no function over
  MAX_FUNCTION_LINES lines of code (its docstring not counted) unless its docstring says why
  ("Long because: ...").
* Every module's docstring starts with a line that says what it is for.
* The layers of shellbuckle/ (LAYERS, top to bottom): a module imports only its own layer or those below
  it, counting imports inside functions (tests/test_import_graph.py has the graph). The one upward edge
  allowed (ALLOWED_UP) says why.
"""

from __future__ import annotations

import ast
import os

from test_import_graph import ROOT, graph, modules

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
REASON = "Long because"

# top to bottom; a module belongs to the layer of its longest matching prefix
LAYERS = [
    ("command line", ["shellbuckle.cli", "shellbuckle.__main__", "shellbuckle.scenes.__main__",
                      "shellbuckle.sweep.__main__", "shellbuckle.bench"]),
    ("studies", ["shellbuckle.scenes", "shellbuckle.sweep", "shellbuckle.figures", "shellbuckle.plots",
                 "shellbuckle.infer"]),
    ("records", ["shellbuckle.api", "shellbuckle"]),
    ("solvers", ["shellbuckle.barrier", "shellbuckle.shell3d", "shellbuckle.simulate"]),
    ("renormalization", ["shellbuckle.rg", "shellbuckle.models"]),
    ("contract", ["shellbuckle.validity", "shellbuckle.params", "shellbuckle.formats", "shellbuckle.progress",
                  "shellbuckle.logs", "shellbuckle.errors"]),
]
ALLOWED_UP = {
    # `sb.barrier(...)` is the API function while shellbuckle.barrier is also a subpackage: the package's
    # module class forwards a call to api.barrier, lazily (a call, not an import at load time).
    ("shellbuckle.barrier", "shellbuckle.api"),
}
# modules and functions over the limits that remain (may only shrink: the test says when one is fixed)
KNOWN_LONG: set[str] = set()


def _layer(m: str):
    best = None
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (m == p or m.startswith(p + ".")) and (best is None or len(p) > best[1]):
                best = (i, len(p))
    return None if best is None else best[0]


def _sizes():
    out = {}
    for m, path in modules().items():
        src = open(path).read()
        n = src.count("\n")
        if n > MAX_MODULE_LINES:
            out[m] = f"{os.path.relpath(path, ROOT)}: {n} lines"
        for node in ast.walk(ast.parse(src, path)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node) or ""
                body = node.body[0]
                doc_lines = (body.end_lineno - body.lineno + 1) if doc and isinstance(body, ast.Expr) else 0
                length = node.end_lineno - node.lineno + 1 - doc_lines  # the code, not its docstring
                if length > MAX_FUNCTION_LINES and REASON not in doc:
                    out[f"{m}.{node.name}"] = f"{os.path.relpath(path, ROOT)}:{node.lineno} {node.name}: {length} lines"
    return out


def test_no_module_or_function_too_long():
    found = _sizes()
    new = {k: v for k, v in found.items() if k not in KNOWN_LONG}
    fixed = sorted(KNOWN_LONG - set(found))
    assert not new, "too long (split it, or say 'Long because: ...' in the docstring):\n" + "\n".join(new.values())
    assert not fixed, f"no longer too long, remove from KNOWN_LONG: {fixed}"


def test_every_module_says_what_it_is_for():
    missing = []
    for path in modules().values():
        doc = ast.get_docstring(ast.parse(open(path).read(), path))
        if not (doc and doc.strip().splitlines()[0].strip()):
            missing.append(os.path.relpath(path, ROOT))
    assert not missing, "modules without a first docstring line: " + ", ".join(sorted(missing))


def test_imports_point_down():
    g = graph(modules())
    up = []
    for m, targets in sorted(g.items()):
        for t in sorted(targets):
            lm, lt = _layer(m), _layer(t)
            if lm is not None and lt is not None and lt < lm and (m, t) not in ALLOWED_UP:
                up.append(f"{m} ({LAYERS[lm][0]}) imports {t} ({LAYERS[lt][0]})")
    assert not up, "imports that point up:\n" + "\n".join(up)


def test_every_shellbuckle_module_has_a_layer():
    assert [m for m in modules() if m.startswith("shellbuckle") and _layer(m) is None] == []
