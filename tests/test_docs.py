"""The docs stay true: guide examples print what they say, the command reference is the parsers' help, links resolve.

- Every ```console block of docs/guide/*.md is run (`$ shellbuckle ...` lines, in-process through
  shellbuckle.cli.main) and its output compared with the block: numbers at the precision the block prints them,
  `...` for a value that changes from run to run (seconds), at the end of a line for the rest of it, and
  a line `...` for any number of lines.  A ```toml
  block whose first line is `# file: NAME` is written to NAME in the directory the commands run in.
- docs/reference/commands.md is `shellbuckle CMD --help` of every subcommand; regenerate it with
  `python tests/test_docs.py --write` when a parser changes.
- Every relative Markdown link of docs/ and README.md, and every path `docs/...` they (and the example
  notebook) mention, names a file that exists.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
COMMANDS_MD = DOCS / "reference" / "commands.md"
HELP_WIDTH = "100"  # argparse wraps help to $COLUMNS; fixed, so the reference does not depend on the terminal


# ------------------------------------------------------------------ the command reference


def _subparsers(parser):
    import argparse

    for act in parser._actions:
        if isinstance(act, argparse._SubParsersAction):
            yield from act.choices.items()


def render_commands() -> str:
    """docs/reference/commands.md: the top-level help, then every subcommand's (and nested subcommands')."""
    from shellbuckle.cli import build_parser

    env = {"COLUMNS": HELP_WIDTH, "NO_COLOR": "1", "PYTHON_COLORS": "0"}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        top = build_parser()
        out = ["# Command reference", "",
               ("Generated from the argparse parsers by `python tests/test_docs.py --write` (Python "
                f"{sys.version_info.major}.{sys.version_info.minor}); `tests/test_docs.py` fails"),
               "when this page differs from `shellbuckle CMD --help`. What the options mean physically: the guide",
               "([guide/README.md](../guide/README.md)) and the other reference pages; allowed ranges:",
               "`shellbuckle ranges` ([errors.md](errors.md)).", ""]
        names = [n for n, _ in _subparsers(top)]
        out += ["Commands: " + ", ".join(f"[`{n}`](#shellbuckle-{n})" for n in names) + ".", ""]
        out += ["## shellbuckle", "", "```text", top.format_help().rstrip(), "```", ""]

        def walk(prefix, parser):
            for name, sub in _subparsers(parser):
                out.extend([f"## {prefix} {name}", "", "```text", sub.format_help().rstrip(), "```", ""])
                walk(f"{prefix} {name}", sub)

        walk("shellbuckle", top)
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return "\n".join(out)


def test_commands_reference_is_the_parsers_help():
    """Byte for byte on the Python that wrote the page; on another (argparse wraps and words its help a
    little differently between versions) the same words in the same order."""
    want = render_commands()
    have = COMMANDS_MD.read_text() if COMMANDS_MD.exists() else ""
    m = re.search(r"\(Python (\d+)\.(\d+)\)", have)
    if m is None or (int(m.group(1)), int(m.group(2))) != sys.version_info[:2]:
        def words(s):
            return re.sub(r"\(Python \d+\.\d+\)", "", re.sub(r"\boptional arguments:", "options:", s)).split()

        have, want = words(have), words(want)
    assert have == want, "docs/reference/commands.md is stale: python tests/test_docs.py --write"


def test_commands_reference_names_every_subcommand():
    from shellbuckle.cli import build_parser

    text = COMMANDS_MD.read_text()
    for name, _ in _subparsers(build_parser()):
        assert f"## shellbuckle {name}\n" in text and f"usage: shellbuckle {name}" in text


# ------------------------------------------------------------------ the guide's examples

_NUM = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _token_matches(want: str, got: str) -> bool:
    """A token of a documented output against the printed one: `...` anything; a number equal at the precision
    the document shows (one unit of its last digit, or 1e-8 relative); anything else exactly."""
    if want == "...":
        return True
    w, g = want.rstrip(",;"), got.rstrip(",;")
    if _NUM.match(w) and _NUM.match(g):
        mant = w.lower().split("e")[0]
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        exp = int(w.lower().split("e")[1]) if "e" in w.lower() else 0
        unit = 10.0 ** (exp - decimals)
        a, b = float(w), float(g)
        return math.isclose(a, b, rel_tol=1e-8, abs_tol=0) or abs(a - b) <= unit * (1 + 1e-9)
    return want == got


def _lines_match(want: list[str], got: list[str]) -> str | None:
    """None when the printed lines match the documented ones, else the first difference."""
    i = j = 0
    while i < len(want):
        if want[i].strip() == "...":
            if i + 1 == len(want):
                return None
            nxt = want[i + 1]
            while j < len(got) and _line_diff(nxt, got[j]) is not None:
                j += 1
            i += 1
            continue
        if j >= len(got):
            return f"documented line {want[i]!r} is not printed"
        d = _line_diff(want[i], got[j])
        if d is not None:
            return d
        i, j = i + 1, j + 1
    return None if j == len(got) else f"printed line {got[j]!r} is not documented"


def _line_diff(want: str, got: str) -> str | None:
    w, g = want.split(), got.split()
    if w and w[-1] == "..." and len(g) >= len(w) - 1:  # a trailing `...`: the rest of the line
        w, g = w[:-1], g[:len(w) - 1]
    if len(w) == len(g) and all(_token_matches(a, b) for a, b in zip(w, g)):
        return None
    return f"documented {want!r}, printed {got!r}"


def guide_examples():
    """(page, files, [(command, expected lines)]) of every guide page with a ```console block."""
    for page in sorted((DOCS / "guide").glob("*.md")):
        text = page.read_text()
        files = {}
        for body in re.findall(r"```toml\n(.*?)```", text, re.DOTALL):
            m = re.match(r"# file: (\S+)\n", body)
            if m:
                files[m.group(1)] = body
        runs = []
        for body in re.findall(r"```console\n(.*?)```", text, re.DOTALL):
            for chunk in re.split(r"^\$ ", body, flags=re.MULTILINE)[1:]:
                cmd, *out = chunk.rstrip("\n").split("\n")
                runs.append((cmd, out))
        if runs:
            yield page, files, runs


def _run(cmd: str) -> tuple[int, list[str]]:
    from shellbuckle.cli import main

    argv = shlex.split(cmd)
    assert argv[0] == "shellbuckle", f"a guide example runs shellbuckle, not {argv[0]!r}"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(argv[1:])
    return code, buf.getvalue().rstrip("\n").split("\n")


def test_guide_examples_print_what_the_guide_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pages = list(guide_examples())
    assert len(pages) >= 3, "the guide's examples (```console blocks) are missing"
    for page, files, runs in pages:
        for name, body in files.items():
            (tmp_path / name).write_text(body)
        for cmd, want in runs:
            code, got = _run(cmd)
            assert code == 0, f"{page.name}: `{cmd}` exited {code}"
            d = _lines_match(want, got)
            assert d is None, f"{page.name}: `{cmd}`: {d}\nprinted:\n" + "\n".join(got)


def test_the_matcher_can_fail():
    assert _token_matches("0.72512", "0.725121143") and not _token_matches("0.72512", "0.72514")
    assert _token_matches("1.2e-3", "1.24e-3") and not _token_matches("1.2e-3", "1.4e-3")
    assert _token_matches("...", "2.8") and not _token_matches("boundary", "-")
    assert _lines_match(["a 1", "...", "z 2"], ["a 1", "b", "c", "z 2"]) is None
    assert _lines_match(["a 1"], ["a 1", "b"]) is not None
    assert _line_diff("cost ...", "cost 1 2 3") is None and _line_diff("cost 1 ...", "cost 5 3") is not None


# ------------------------------------------------------------------ record keys


def _record_keys(argv):
    import json

    code, out = _run(" ".join(["shellbuckle", *argv, "--json"]))
    assert code == 0, argv
    return set(json.loads("\n".join(out)))


def test_records_reference_lists_every_key():
    """Every key of `pc --json` (an RG, the activation and a combined criterion) and `barrier --json` is in
    docs/reference/records.md (loose accuracy: the keys, not the numbers, are checked)."""
    documented = set(re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", (DOCS / "reference" / "records.md").read_text()))
    loose = ["--rtol", "1e-6", "--atol", "1e-8", "--p-tol", "1e-6"]
    keys = set()
    for crit in ("kn", "dr", "activation", "combined-dr"):
        keys |= _record_keys(["pc", "--tbar", "1", "--criterion", crit, *loose])
    keys |= _record_keys(["barrier", "--gamma", "1e3", "--p-ratio", "0.5", "--nodes", "100"])
    missing = sorted(keys - documented)
    assert not missing, f"docs/reference/records.md does not list {missing}"


# ------------------------------------------------------------------ links


def _markdown_files():
    return sorted(DOCS.rglob("*.md")) + [ROOT / "README.md"]


def test_relative_links_resolve():
    bad = []
    for f in _markdown_files():
        text = re.sub(r"```.*?```", "", f.read_text(), flags=re.DOTALL)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = target.split("#")[0]
            if not (f.parent / path).exists():
                bad.append(f"{f.relative_to(ROOT)}: ({target})")
    assert not bad, "links to missing files:\n" + "\n".join(bad)


def test_mentioned_docs_paths_exist():
    """`docs/...` in the text (a path from the repository root, as code and tests write them) names a file."""
    bad = []
    for f in _markdown_files() + sorted((ROOT / "examples").glob("*.ipynb")):
        if f == COMMANDS_MD:
            continue  # generated from the parsers' help strings, which live in shellbuckle/
        text = f.read_text()
        for m in re.finditer(r"(?<![\w/.])(docs/[\w./-]*\w)", text):
            if text[m.end():m.end() + 1] in ("*", "{", "<"):
                continue  # a pattern (docs/data/shell3d_saddle_*.jsonl), not a file
            if not (ROOT / m.group(1)).exists():
                bad.append(f"{f.relative_to(ROOT)}: {m.group(1)}")
    assert not bad, "mentions of missing docs files:\n" + "\n".join(bad)


def test_readme_keeps_the_ci_test_command():
    assert "pip install -e '.[test]' && python -m pytest" in (ROOT / "README.md").read_text()


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        sys.path.insert(0, str(ROOT))
        COMMANDS_MD.write_text(render_commands())
        print(f"wrote {COMMANDS_MD.relative_to(ROOT)}")
    else:
        print("usage: python tests/test_docs.py --write   (regenerates docs/reference/commands.md)")
