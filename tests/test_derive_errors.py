"""python -m derive's error boundary and the printed equations (issue 20, items 6 and 9).

Item 6: every bad model file (does not exist, does not parse, raises, calls sys.exit, defines
no ShellModel, misdeclares a field) is one line on stderr naming the file or model and what is
wrong, exit 2 (bad input) as in shellbuckle; a model folder for ``shellbuckle --model DIR`` the
same.  Item 9: every equation of docs/equations/*.md is printed from one SymPy expression, and
its text form parses back to an expression whose LaTeX is the printed LaTeX and which equals
the derivation; the comparison with the print is made term by term and as whole expressions.
"""

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from derive import errors as derrors
from derive.__main__ import main as derive_main

ROOT = Path(__file__).resolve().parent.parent
EQ_DIR = ROOT / "docs" / "equations"

HEADER = """\
import sympy as sp
from derive.model import PAPER_VERTEX_TERMS, R0, Coupling, Parameter, ShellModel, Y, kappa, paper_couplings, paper_vertices
sigma = sp.Symbol("sigma", real=True)
V3, V4 = paper_vertices()
"""


def tension_file(value="t.symbol * 2 * sp.sqrt(kappa * Y) / R0", default=1.0, lo=-0.9, hi=1e3, extra=""):
    return HEADER + textwrap.dedent(f"""\
        t = Parameter("tension", {default!r}, {lo!r}, {hi!r}, "surface tension")
        MODEL = ShellModel(name="user-tension", couplings=paper_couplings() + (Coupling("sigma", sigma, 2, sigma,
            (1, -2), False, value={value}),), cubic=V3, quartic=V4, vertex_terms=PAPER_VERTEX_TERMS,
            parameters=(t,){extra})
        """)


# (file text, substrings the one line must contain, substrings it must not contain)
BAD_FILES = {
    "syntax": ("MODEL = (\n", ["does not parse", "SyntaxError", "line 1"], []),
    "raises": ("x = 1\nraise RuntimeError('boom')\n", ["raises RuntimeError: boom", "line 2"], []),
    "exits": ("import sys\nsys.exit(7)\n", ["sys.exit(7)"], []),
    "no_vertex_terms": (HEADER + "MODEL = ShellModel(name='nv', couplings=paper_couplings(), cubic=V3, quartic=V4)\n",
                        ["vertex_terms", "line 5"], []),
    "empty_vertex_terms": (HEADER + "MODEL = ShellModel(name='ev', couplings=paper_couplings(), cubic=V3, "
                           "quartic=V4, vertex_terms=())\n", ["'ev'", "vertex_terms = ()", "PAPER_VERTEX_TERMS"], []),
    "routing": (tension_file(extra=", routing='Symmetric'"),
                ["'user-tension'", "routing = 'Symmetric'", "did you mean 'symmetric'"], []),
    "model_is_5": ("MODEL = 5\n", ["MODEL = 5", "ShellModel", "int"], ["neither"]),
    "nothing": ("x = 1\n", ["defines neither MODEL", "model()"], []),
    "typo": (tension_file(value="sp.Symbol('tensoin', real=True) * 2 * sp.sqrt(kappa * Y) / R0"),
             ["unknown symbol 'tensoin'", "did you mean 'tension'", "allowed: kappa, Y, R0, tension"],
             ["{", "'kappa', "]),  # not the set {'tensoin', 'Y', 'R0', 'kappa'} of the old message
    "wrong_dimension": (tension_file(value="t.symbol * 2 * sp.sqrt(kappa * Y)"),
                        ["dimension (E, L) = (1, -1)", "(1, -2)", "R0**-1"], ["still depends"]),
    "default_outside_range": (tension_file(default=5.0, hi=1.0),
                              ["parameter 'tension'", "default = 5.0", "outside its range [-0.9, 1.0]"], []),
    "vertex_raises": (HEADER + "def V3bad(q1, q2, q3, freeze=False):\n    return 1 / 0\n"
                      "MODEL = ShellModel(name='vb', couplings=paper_couplings(), cubic=V3bad, quartic=V4,"
                      " vertex_terms=PAPER_VERTEX_TERMS)\n", ["line 6", "ZeroDivisionError"], []),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_a_bad_model_file_is_one_line_naming_it_and_exit_2(case, tmp_path, capsys):
    text, must, must_not = BAD_FILES[case]
    f = tmp_path / f"{case}.py"
    f.write_text(text)
    out = tmp_path / "out"
    code = derive_main(["--model", str(f), "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == derrors.EXIT_INPUT == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m derive: error (bad input): "), err
    assert "Traceback" not in err
    assert str(f) in err or "model '" in err  # the file, or the model it declares
    for s in must:
        assert s in err, (s, err)
    for s in must_not:
        assert s not in err, (s, err)
    assert not out.exists() or not any(out.iterdir())  # nothing written


def test_a_missing_file_a_folder_and_an_unknown_name_are_bad_input(tmp_path, capsys):
    for arg, must in ((str(tmp_path / "nope.py"), "does not exist"), (str(tmp_path) + "/", "not a built-in"),
                      ("papr", "did you mean 'paper'")):
        assert derive_main(["--model", arg, "--out", str(tmp_path / "o"), "-q"]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and must in err, err
    d = tmp_path / "dir.py"
    d.mkdir()
    assert derive_main(["--model", str(d), "--out", str(tmp_path / "o"), "-q"]) == 2
    assert "is not a file" in capsys.readouterr().err
    assert derive_main(["--no-such-option"]) == 2  # argparse: one line, not the usage block
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--no-such-option" in err


def test_debug_prints_the_traceback_then_the_line(tmp_path, capsys):
    f = tmp_path / "raises.py"
    f.write_text("raise RuntimeError('boom')\n")
    assert derive_main(["--model", str(f), "--out", str(tmp_path / "o"), "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.strip().splitlines()[-1].startswith("python -m derive: error (bad input)")


def test_a_refused_builtin_derivation_is_a_bug_not_bad_input(tmp_path, capsys, monkeypatch):
    """No --model: nothing the user declared, so a ModelError is derive's bug (exit 1), not exit 2."""
    from derive import build
    from derive.model import ModelError

    def refuse(*a, **k):
        raise ModelError("barrier", "f0 is a maximum", "it is not")

    monkeypatch.setattr(build, "generate", refuse)
    assert derive_main(["--out", str(tmp_path / "o"), "-q"]) == derrors.EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "error (internal error)" in err and "bug in derive" in err and "f0 is a maximum" in err


def test_exit_codes_equal_shellbuckles_and_derive_does_not_import_shellbuckle():
    from shellbuckle import errors as sberrors

    for name in ("EXIT_OK", "EXIT_INTERNAL", "EXIT_INPUT", "EXIT_NUMERICAL", "EXIT_RESOURCE",
                 "EXIT_OUTSIDE_VALIDITY", "EXIT_INTERRUPTED"):
        assert getattr(derrors, name) == getattr(sberrors, name), name
    assert set(derrors.EXIT_CODES) <= set(sberrors.EXIT_CODES)
    code = ("import sys; import derive.__main__, derive.models, derive.equations, derive.build; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'shellbuckle'))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stderr


@given(lo=st.floats(-10, 10), width=st.floats(0, 10), where=st.floats(-2, 3))
def test_a_parameter_default_outside_its_range_is_refused(lo, width, where):
    """Hypothesis: default = lo + where * width; inside [lo, lo + width] it validates, outside it is refused."""
    from derive.model import ModelError
    from derive.models import tension

    m = tension()
    hi, default = lo + width, lo + where * width
    p = m.parameters[0].__class__("tension", default, lo, hi, "t")
    mm = m.with_(parameters=(p,))
    if lo <= default <= hi:
        mm.validate()
    else:
        with pytest.raises(ModelError, match=r"default = .* is outside its range"):
            mm.validate()


# ---------------------------------------------------------------- shellbuckle --model DIR
@pytest.mark.parametrize("text, must", [
    ("", "is not a model written by derive"),
    ("import sys\nsys.exit(7)\n", "sys.exit(7)"),
    ("MODEL_NAME = (\n", "does not parse"),
    ("raise ValueError('no')\n", "raises ValueError: no"),
])
def test_shellbuckle_model_folder_failures_are_bad_input_naming_the_file(text, must, tmp_path, capsys):
    from shellbuckle.cli import main as sb_main
    from shellbuckle.errors import InputError
    from shellbuckle.models import load

    (tmp_path / "model.py").write_text(text)
    code = sb_main(["pc", "--model", str(tmp_path), "--tbar", "1", "--criterion", "kn"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and str(tmp_path / "model.py") in err and must in err, err
    for _ in range(2):  # a failed import leaves nothing behind: the second load fails the same way
        with pytest.raises(InputError, match=re.escape(must)):
            load(str(tmp_path))


# ---------------------------------------------------------------- item 9: printed equations
def _equation_problems(lines, table) -> list[str]:
    """Problems of a docs/equations file: a display equation without its SymPy line, or a SymPy line
    whose parsed expression does not print as the LaTeX above it."""
    from derive.equations import SYMPY_PREFIX, tex

    problems, parsed = [], {}
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith(("$", "- $")) and not s.startswith("$$") and " = " in s:
            nxt = next((x.strip() for x in lines[i + 1:] if x.strip()), "")
            if not nxt.startswith(SYMPY_PREFIX):
                problems.append(f"line {i + 1}: an equation without its SymPy form")
            continue
        if not s.startswith(SYMPY_PREFIX):
            continue
        lhs, rhs = s[len(SYMPY_PREFIX):-1].split(" = ", 1)
        latex = next(x.strip() for x in reversed(lines[:i]) if x.strip())
        latex = latex[2:] if latex.startswith("- ") else latex
        rhs_tex = latex.strip("$").split(" = ", 1)[1]
        e = sp.sympify(rhs, locals=table)
        parsed[lhs] = e
        if tex(e) != rhs_tex:
            problems.append(f"line {i + 1}: {lhs}: the LaTeX is not sympy's latex of the expression")
    return problems, parsed


def test_every_printed_equation_round_trips():
    """In every docs/equations/*.md: each equation has a SymPy line, which parses to an expression whose
    LaTeX is exactly the printed one (so no hand-joined LaTeX such as `2 zeta_f - 2\\,kappa`)."""
    from derive.equations import symbol_table
    from derive.models import BUILTIN, slug

    for name, fn in BUILTIN.items():
        lines = (EQ_DIR / f"{slug(name)}.md").read_text().splitlines()
        problems, parsed = _equation_problems(lines, symbol_table(fn()))
        assert problems == [], (name, problems)
        assert {"D(q)", "beta_kappa", "beta_p", "beta_Y", "dk_ds", "dP_ds", "dy_ds", "P_KN"} <= set(parsed), name


def test_the_round_trip_catches_the_missing_parentheses():
    """The old printer's line `beta = 2 zeta_f - 2\\,kappa + ...` (LaTeX joined by hand) is caught."""
    from derive.equations import symbol_table
    from derive.models import paper

    lines = (EQ_DIR / "paper.md").read_text().splitlines()
    i = next(j for j, x in enumerate(lines) if x.startswith("$\\beta_{\\kappa} = "))
    assert lines[i].startswith("$\\beta_{\\kappa} = \\kappa \\left(2 \\zeta_{f} - 2\\right) + ")
    broken = list(lines)
    broken[i] = lines[i].replace("\\kappa \\left(2 \\zeta_{f} - 2\\right)", "2 \\zeta_{f} - 2\\,\\kappa", 1)
    problems, _ = _equation_problems(broken, symbol_table(paper()))
    assert len(problems) == 1 and "beta_kappa" in problems[0]


def test_printed_betas_equal_the_derivation():
    """The parsed SymPy forms of beta_kappa, beta_p (paper.md) are the derived beta-functions (D = D(Lambda)),
    with the rescaling term e_C C as a product: at kT = 0, (2 zeta_f - 2) kappa and (2 zeta_f + 1) p."""
    from derive import loops, rg
    from derive.equations import symbol_table
    from derive.model import kT, paper_model

    m = paper_model()
    fl, shell = rg.flow(m), rg.kernel_on_shell(m)
    _, parsed = _equation_problems((EQ_DIR / "paper.md").read_text().splitlines(), symbol_table(m))
    for c in m.running:
        e = parsed[f"beta_{c.name}"]
        assert sp.expand(e.subs(kT, 0) - fl.exponents[c.name] * c.symbol) == 0
        num, _ = sp.fraction(sp.together(e - fl.betas[c.name]))
        assert sp.expand(num.subs(loops.D0, shell)) == 0, c.name


def test_the_print_is_compared_term_by_term_and_as_a_whole():
    """Only the sum of I_kappa1/D^4 and I_kappa2/D^6 agrees with the print (after erratum 1): the split differs
    term by term, Delta I_kappa2 = -D^2 Delta I_kappa1 (e.g. Lambda^8 kappa^2 in I_kappa1: -49/192 vs -2/3)."""
    from derive import printed, rg
    from derive.equations import coefficients, compare_printed, kappa_split
    from derive.model import Lam, kappa, paper_model

    m = paper_model()
    rows = compare_printed(m, printed)
    differ = {(r.scope, r.what) for r in rows if not r.agrees}
    assert {w for s, w in differ if s == "sum"} == {"β_κ whole, with I_κ1 as printed", "−q dκ_R/dq whole"}
    assert {w for s, w in differ if s == "term"} == {
        "I_κ1 with erratum 1 applied (Λ² in its first term), coefficient by coefficient",
        "I_κ2, coefficient by coefficient"}
    assert any(r.scope == "sum" and r.agrees and "I_κ1 corrected" in r.what for r in rows)
    ks = kappa_split(m, printed)
    d1 = sp.expand(ks["derived"]["I1"] - ks["printed"]["I1"])
    d2 = sp.expand(ks["derived"]["I2"] - ks["printed"]["I2"])
    assert d1 != 0 and sp.expand(d2 + rg.kernel_on_shell(m) ** 2 * d1) == 0
    mono = Lam**8 * kappa**2
    assert coefficients(ks["derived"]["I1"])[mono] == sp.Rational(-49, 192)
    assert coefficients(ks["printed"]["I1"])[mono] == sp.Rational(-2, 3)
    text = (EQ_DIR / "paper.md").read_text()
    assert "| eq:Is | I_κ2, coefficient by coefficient | term | **no** |" in text  # not "agrees"


def test_list_fields_are_refused_with_the_reason():
    """A list where a tuple belongs would fail later as 'unhashable' (an internal error): refused up front."""
    from derive.model import ModelError, paper_model

    m = paper_model()
    for field, value in (("couplings", list(m.couplings)), ("vertex_terms", list(m.vertex_terms)),
                         ("parameters", [])):
        with pytest.raises(ModelError, match=f"{field} = .*must be a .*tuple \\(not a list"):
            m.with_(**{field: value}).validate()
