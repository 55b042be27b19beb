"""The command layer of the benches, the 3D shell and the simulation (issue 21): `shellbuckle bench [rg|sweep|shell3d]`
checks its options before any work, and the solver packages neither print nor parse argv."""

import ast
import os

import pytest

from shellbuckle import cli, errors

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("argv, words", [
    (["bench", "sweep", "--points", "3"], ["--points", "bench rg", "bench sweep"]),
    (["bench", "--tbar-num", "3"], ["--tbar-num", "bench sweep", "bench rg"]),
    (["bench", "rg", "--dr2", "12"], ["--dr2", "bench shell3d"]),
    (["bench", "sweep", "--json"], ["--json", "bench sweep"]),
    (["bench", "shell3d", "--frequencies", "16,x"], ["--frequencies", "'16,x'", "whole numbers"]),
    (["bench", "shell3d", "--dr2", "1.5"], ["--dr2", "whole numbers"]),
    (["bench", "gpu"], ["invalid choice", "'gpu'"]),
])
def test_bench_rejects_options_of_another_bench_before_any_work(argv, words, capsys):
    assert cli.main(argv) == errors.EXIT_INPUT
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1, (out, err)
    for w in words:
        assert w in err, (w, err)


def _calls(path):
    tree = ast.parse(open(path).read(), path)
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            names.add(node.func.id)
        if isinstance(node, ast.FunctionDef) and (node.name == "add_cli" or node.name.startswith("cmd_")):
            names.add("def " + node.name)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            names.update("import " + m for m in mods if m.split(".")[0] == "argparse")
            names.update("import " + m for m in mods if m.startswith("shellbuckle.cli"))
    return names


def test_solver_packages_do_not_print_parse_argv_or_define_commands():
    """shell3d/, simulate/ and bench/ return values (progress through shellbuckle.progress); the commands are in
    shellbuckle/cli/.  The one exception: bench/shell3d.py's `python -m` entry calls shellbuckle.cli.main."""
    bad = {}
    for pkg in ("shell3d", "simulate", "bench"):
        d = os.path.join(ROOT, "shellbuckle", pkg)
        for fn in sorted(os.listdir(d)):
            if not fn.endswith(".py") or fn == "__main__.py":
                continue
            found = _calls(os.path.join(d, fn)) & {"print", "input", "def add_cli", "import argparse",
                                                   "import shellbuckle.cli"}
            found |= {n for n in _calls(os.path.join(d, fn)) if n.startswith("def cmd_")}
            if (pkg, fn) == ("bench", "shell3d.py"):
                found.discard("import shellbuckle.cli")
            if found:
                bad[f"{pkg}/{fn}"] = sorted(found)
    assert not bad, bad


def test_the_walker_sees_a_print():
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as fh:
        fh.write("def f():\n    print('x')\n\ndef cmd_x(a):\n    import argparse\n")
    try:
        assert {"print", "def cmd_x", "import argparse"} <= _calls(fh.name)
    finally:
        os.unlink(fh.name)
