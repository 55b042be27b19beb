"""Property-based test of the whole command line (issue 12, part 4).

Random argument vectors for every subcommand -- also those registered later through add_cli --
with finite, huge, tiny, negative, NaN, infinite and string values.  Asserted: the exit code is 0
or a documented one (shellbuckle.errors.EXIT_CODES), no traceback, no nan or inf printed as a number.

The options and their allowed ranges are read from the parser itself (every ranged option's type
carries its params.Range).  To stay cheap, only `pc` and `flow` (with loose tolerances) and
`ranges` may get all-valid vectors; every other subcommand gets at least one invalid value, so
that its validation path runs but no long work.  Profiles (tests/conftest.py): "ci" (default,
fixed seed, few examples) and `pytest --hypothesis-profile=long`.
"""

from __future__ import annotations

import argparse
import math
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from shellbuckle import cli, errors, params

NUMBER_WORD = re.compile(r"(?<![A-Za-z_])[-+]?(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)
CHEAP = {"pc", "flow", "ranges"}
# valid values that keep pc/flow cheap; out-of-range ones are drawn besides
CHEAP_VALID = {
    "rtol": ["1e-6", "1e-7"], "atol": ["1e-9", "1e-8"], "p_tol": ["1e-4", "1e-3"],
    "dr_threshold": ["1e-3", "0.01", "0.5"], "cutoff_factor": ["30", "100"],
}
# choices that start long work (e.g. a simulated criterion, minutes per point) are left out of the cheap runs
CHEAP_CHOICES = {"--criterion": ("dr", "kn", "kappa", "activation", "combined-dr", "combined-kn"),
                 "--barrier-model": ("num", "app", "pogorelov")}
# options that the cheap (fully valid, computing) runs of pc/flow may draw; options added later by other
# modules (a model to compile, a method that simulates) are drawn only in the other subcommands' invalid runs
CHEAP_OPTIONS = {"--tbar", "--gamma", "--criterion", "--nu", "--ln-time-ratio", "--barrier-model", "--json",
                 "--rtol", "--atol", "--dr-threshold", "--p-tol", "--cutoff-factor", "--dr-extrapolate",
                 "--p-ratio", "--through"}
HOSTILE = ["nan", "NaN", "inf", "-inf", "1e309", "-1e309", "abc", "", "0x10", "1,5", "--", "1e-320", "-0"]


def subcommands():
    ap = cli.build_parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


SUBS = subcommands()


def _options(p: argparse.ArgumentParser):
    opts = [a for a in p._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]
    pos = [a for a in p._actions if not a.option_strings]
    return opts, pos


def _range(action):
    return getattr(action.type, "range", None)


def _rejected(r: params.Range, s: str) -> bool:
    try:
        r.argtype("--x")(s)
    except argparse.ArgumentTypeError:
        return True
    return False


def _invalid(r: params.Range):
    """Values the range rejects (the hostile strings, beyond the ends, the open ends, fractions)."""
    out = list(HOSTILE)
    if r.lo is not None:
        out += [repr(r.lo - max(1.0, abs(r.lo))), repr(-1e308)]
        if r.lo_open:
            out.append(repr(r.lo))
    if r.hi is not None:
        out += [repr(r.hi * 10 + 1), repr(1e308)]
        if r.hi_open:
            out.append(repr(r.hi))
    if r.integer:
        out += ["2.5", "1e3.5"]
    return st.sampled_from([x for x in out if _rejected(r, x)])


def _valid(r: params.Range, cheap: bool):
    if cheap and r.name in CHEAP_VALID:
        return st.sampled_from(CHEAP_VALID[r.name])
    lo = -1e300 if r.lo is None else r.lo
    hi = 1e300 if r.hi is None else r.hi
    if r.integer:
        return st.integers(math.ceil(lo), int(min(hi, 10**9))).map(str)
    edges = [repr(v) for v, op in ((r.lo, r.lo_open), (r.hi, r.hi_open)) if v is not None and not op]
    f = st.floats(lo, hi, exclude_min=r.lo_open, exclude_max=r.hi_open, allow_nan=False).map(repr)
    return st.one_of(f, st.sampled_from(edges)) if edges else f


@st.composite
def argv_for(draw, name):
    p = SUBS[name]
    opts, pos = _options(p)
    cheap = name in CHEAP
    argv = [name]
    for _a in pos:
        argv.append(draw(st.sampled_from(["x.toml", "/nonexistent/x.toml", "", "-", "/", "nan"])))
    bad_done = False
    must_be_bad = not cheap
    ranged = [a for a in opts if _range(a) is not None]
    if must_be_bad and not ranged:  # no ranged option to break: an unknown option
        return argv + ["--no-such-option", draw(st.sampled_from(HOSTILE))]
    force = draw(st.sampled_from(ranged)) if must_be_bad else None
    for a in opts:
        flag = a.option_strings[-1]
        if flag in ("--version",):
            continue
        r = _range(a)
        required = getattr(a, "required", False)
        if cheap and flag not in CHEAP_OPTIONS and not required:
            continue
        if not (required or a is force or draw(st.booleans())):
            continue
        if a.nargs == 0:  # store_true
            if name in CHEAP or flag not in ("--plot",):
                argv.append(flag)
            continue
        if r is not None:
            bad = a is force or draw(st.integers(0, 11 if cheap else 3)) == 0
            bad_done |= bad
            value = draw(_invalid(r) if bad else _valid(r, cheap))
        elif a.choices:
            allowed = [c for c in a.choices if not cheap or flag not in CHEAP_CHOICES or c in CHEAP_CHOICES[flag]]
            value = draw(st.sampled_from(allowed + ["nope", ""]))
        elif cheap and flag in ("--csv", "--plot", "--out"):  # cheap commands: no files written
            continue
        else:
            value = draw(st.sampled_from(["/nonexistent/dir/f", "", "nan", "-1"]))
        argv += [flag, value] if not value.startswith("-") else [f"{flag}={value}"]
    if cheap and name in ("pc", "flow"):  # loose tolerances unless drawn above
        for flag, v in (("--rtol", "1e-6"), ("--atol", "1e-9"), ("--p-tol", "1e-4")):
            if flag not in argv and not any(x.startswith(flag + "=") for x in argv):
                argv += [flag, v]
    return argv


def check(argv, capsys):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert code in errors.EXIT_CODES, (argv, code, err)
    assert code != errors.EXIT_INTERNAL, (argv, err)  # an exception outside the taxonomy is a bug
    assert "Traceback" not in err and "Traceback" not in out, (argv, err)
    assert not NUMBER_WORD.search(out), (argv, out)
    return code


@pytest.mark.parametrize("name", sorted(SUBS))
def test_random_argument_vectors(name, capsys):
    @given(argv_for(name))
    def prop(argv):
        check(argv, capsys)

    prop()


def test_every_subcommand_is_fuzzed():
    # the fuzz reads the parser: a subcommand registered later is covered with no change here
    assert {"pc", "flow", "barrier", "curve", "bench", "accuracy", "run", "sweep", "ranges"} <= set(SUBS)
    ranged = {n: [a.option_strings[-1] for a in _options(p)[0] if _range(a)] for n, p in SUBS.items()}
    assert {"--tbar", "--gamma", "--nu", "--ln-time-ratio", "--rtol"} <= set(ranged["pc"])
    assert {"--gamma", "--p-ratio", "--nodes"} <= set(ranged["barrier"])
    assert {"--workers", "--chunk"} <= set(ranged["sweep"])


# ----------------------------------------------------------------------------- sweep specs

_scalar = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12), st.text(max_size=4), st.booleans(),
    st.sampled_from([0.0, -1.0, 1e308, 5e-324, 50.0, 1e8, 0.5, 1]),
)
_axis = st.one_of(
    _scalar, st.lists(_scalar, max_size=3),
    st.fixed_dictionaries({"start": _scalar, "stop": _scalar, "num": _scalar}, optional={"log": _scalar, "x": _scalar}),
)


@given(st.fixed_dictionaries(
    {"axes": st.fixed_dictionaries({"criterion": st.sampled_from(["kn", "dr", ["activation"], "bad", 3])},
                                   optional={"tbar": _axis, "gamma": _axis, "nu": _axis, "ln_time_ratio": _axis})},
    optional={"accuracy": st.dictionaries(st.sampled_from(["rtol", "p_tol", "max_steps", "scan_points", "bogus"]),
                                          _scalar, max_size=2),
              "barrier_model": st.sampled_from(["num", "app", "x"])},
))
def test_random_sweep_specs_are_valid_or_named_input_errors(d):
    from shellbuckle.sweep import SpecError, SweepSpec

    try:
        spec = SweepSpec.from_dict(d)
    except SpecError as exc:
        assert isinstance(exc, errors.InputError) and str(exc)
        return
    n = math.prod(len(v) for v in spec.axes.values())
    assert 1 <= n <= params.RANGES["grid_points"].hi
    for k in ("tbar", "gamma", "nu", "ln_time_ratio"):
        assert all(params.RANGES[k].contains(v) for v in spec.axes[k])
        assert len(set(spec.axes[k])) == len(spec.axes[k])  # no point twice (issue 20: "1 rows for 2 points")
    a = spec.accuracy
    for f in ("rtol", "p_tol", "max_steps", "scan_points"):
        assert type(getattr(a, f)) is (int if params.RANGES[f].integer else float)  # typed, not "1e-8"


# ----------------------------------------------------------------------------- issue 20, item 8: the command line

HUGE = "1" + "0" * 400  # above 1.8e308: int() takes it, float() overflows


def _int_options():
    """(subcommand, option) of every option that takes an integer (ranged or not)."""
    out = []
    for name, p in SUBS.items():
        for a in _options(p)[0]:
            r = _range(a)
            if (r is not None and r.integer) or getattr(a.type, "bounded", None):
                out.append((name, a.option_strings[-1]))
    return out


INT_OPTIONS = _int_options()


def test_integer_options_are_found():
    assert {("curve", "--points"), ("sweep", "--workers"), ("sweep", "--chunk")} <= set(INT_OPTIONS)


@pytest.mark.parametrize("name, flag", INT_OPTIONS)
def test_integers_beyond_every_float_are_bad_input_naming_the_option(name, flag, capsys):
    """Was: exit 3 "OverflowError: int too large to convert to float", naming no option."""
    code = cli.main([name, flag, HUGE])
    err = capsys.readouterr().err
    assert code == errors.EXIT_INPUT, err
    assert flag in err and "OverflowError" not in err and len(err.strip().splitlines()) == 1
    assert len(err) < 400  # the 401-digit value is not repeated whole


@pytest.mark.parametrize("argv", [
    ["pc"], ["pc", "--tbar", "x"], ["pc", "--tbar", "1", "--criterion", "nope"], ["pc", "--tbar", "1", "--nope"],
    ["nope"], [], ["sweep"], ["flow", "--tbar", "1"], ["pc", "--tbar"],
])
def test_every_argparse_rejection_is_one_line_with_a_hint(argv, capsys):
    """Was: the 7-10-line usage block of argparse."""
    code = cli.main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == errors.EXIT_INPUT and len(lines) == 1, err
    assert re.match(r"shellbuckle( \w+)?: error \(bad input\): ", lines[0]) and "--help" in lines[0], lines[0]
    assert "usage:" not in err and out == ""


def test_sweep_module_entry_point_is_one_line_too(capsys):
    from shellbuckle.cli import sweep as sweep_cli

    assert sweep_cli.main(["--chunk", HUGE]) == errors.EXIT_INPUT
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--chunk" in err and "--help" in err


@pytest.mark.parametrize("deep", ["[" * 5000 + "]" * 5000, "{a = " * 5000 + "1" + "}" * 5000])
def test_deeply_nested_sweep_spec_is_bad_input(deep, tmp_path, capsys):
    """Was: exit 3 RecursionError."""
    f = tmp_path / "deep.toml"
    f.write_text(f'[axes]\ncriterion = "kn"\ngamma = 1e8\ntbar = {deep}\n')
    code = cli.main(["sweep", str(f), "--out", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == errors.EXIT_INPUT and "nested too deeply" in err and "Recursion" not in err
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("argv, words", [
    (["pc", "--tbar", "1", "--atol", "1"], ["--atol", "[1e-300, 1e-08]"]),
    (["pc", "--tbar", "1", "--rtol", "0.1"], ["--rtol", "[1e-15, 1e-06]"]),
    (["pc", "--tbar", "1", "--cutoff-factor", "10"], ["--cutoff-factor", "[30, 1e+06]"]),
])
def test_accuracy_the_method_cannot_honour_is_refused_at_the_command_line(argv, words, capsys):
    """pc --tbar 1 --atol 1 gave 0.771129 and --rtol 0.1 0.762457, trusted, exit 0."""
    assert cli.main(argv) == errors.EXIT_INPUT
    err = capsys.readouterr().err
    for w in words:
        assert w in err


def test_text_output_prints_paper_component(capsys):
    code = cli.main(["pc", "--tbar", "1", "--criterion", "activation", "--model", "tension", "--set", "tension=2"])
    out = capsys.readouterr().out
    assert code == errors.EXIT_OUTSIDE_VALIDITY
    assert "NOT TRUSTED: paper_component" in out and re.search(r"^flags\s+paper_component", out, re.M)


def test_a_later_plain_int_option_is_bounded_too(capsys, monkeypatch):
    """An add_cli subcommand's plain type=int option outside the table gets options.bounded_int."""
    def add_cli(sub):
        p = sub.add_parser("count")
        p.add_argument("--copies", type=int, default=1)
        p.set_defaults(func=lambda a: 0)

    real = cli._sub
    monkeypatch.setattr(cli, "_sub", lambda name, module: add_cli if name == "sweep" else real(name, module))
    assert cli.main(["count", "--copies", HUGE]) == errors.EXIT_INPUT
    err = capsys.readouterr().err
    assert "--copies" in err and "too large" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["count", "--copies", str(2**63 - 1)]) == 0
