"""The error taxonomy, the one table of ranges, validity flags, and the failures seen escaping (issue 12)."""

from __future__ import annotations

import csv
import errno
import io
import json
import os
import re

import pytest

from shellbuckle import cli, errors, formats, params, sweep, validity
from shellbuckle.errors import InputError
from shellbuckle.params import RANGES, Range

NUMBER_WORD = re.compile(r"(?<![A-Za-z_])[-+]?(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    assert code in errors.EXIT_CODES, (code, err)
    return code, out, err


# ----------------------------------------------------------------------------- the table


def test_range_text_check_and_messages():
    r = Range("x", 0.0, 1.0, lo_open=True)
    assert r.text() == "(0, 1]"
    assert r.check(1) == 1.0
    for bad in (0.0, 1.5, float("nan"), float("inf"), "abc", None, True):
        with pytest.raises(InputError, match=r"x = .* (outside the allowed range|not a number|must be).*\(0, 1\]"):
            r.check(bad)
    n = Range("n", 1, 10, integer=True)
    assert n.check(3.0) == 3 and isinstance(n.check(3.0), int)
    with pytest.raises(InputError, match=r"n = 2\.5 is not a whole number"):
        n.check(2.5)
    assert "(whole numbers)" in n.text()


def test_register_refuses_a_second_different_range_of_one_name():
    params.register(RANGES["tbar"])  # the same: fine
    with pytest.raises(ValueError, match="registered twice"):
        params.register(Range("tbar", 0.0, 1.0))


def test_accuracy_and_api_read_the_table():
    from shellbuckle.api import pc_record
    from shellbuckle.rg.flow import Accuracy

    with pytest.raises(InputError) as exc:
        Accuracy(rtol=1.0)
    with pytest.raises(InputError) as ref:
        RANGES["rtol"].check(1.0, "accuracy.rtol")
    assert str(exc.value) == str(ref.value)
    with pytest.raises(InputError, match=r"gamma = 50 is outside the allowed range \(97\.4"):
        pc_record("activation", 1.0, 50)  # the activation criterion too rejects gamma < pi^4
    with pytest.raises(InputError, match="ln_time_ratio = 1e\\+308"):
        pc_record("activation", 1.0, 1e8, ln_time_ratio=1e308)


@pytest.mark.parametrize("argv", [["pc"], ["flow"], ["barrier"], ["curve"], ["bench"], ["sweep"], ["accuracy"]])
def test_help_shows_the_allowed_ranges(capsys, argv):
    assert cli.main(argv + ["--help"]) == 0
    out = capsys.readouterr().out
    assert out.count("allowed") >= 2, out


def test_ranges_command_lists_table_and_exit_codes(capsys):
    code, out, _ = run(capsys, "ranges")
    assert code == 0
    for name, r in RANGES.items():
        assert re.search(rf"^{name}\s+{re.escape(r.text())}", out, re.MULTILINE), name
    for c in errors.EXIT_CODES:
        assert f"exit {c}" in out


# ----------------------------------------------------------------------------- classification


class FutureCancelledError(Exception):
    pass


FutureCancelledError.__module__ = "distributed.client"


@pytest.mark.parametrize(
    "exc, code",
    [
        (InputError("x"), 2),
        (ValueError("x"), 2),
        (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "bad"), 2),
        (FileNotFoundError(errno.ENOENT, "No such file", "a.toml"), 2),
        (IsADirectoryError(errno.EISDIR, "Is a directory", "out"), 2),
        (RuntimeError("bracket"), 3),
        (ZeroDivisionError("float division"), 3),
        (OverflowError("big"), 3),
        (errors.NumericalError("x"), 3),
        (PermissionError(errno.EACCES, "Permission denied", "/ro/x.csv"), 4),
        (OSError(errno.ENOSPC, "No space left on device"), 4),
        (FutureCancelledError("scheduler died"), 4),
        (MemoryError(), 4),
        (TypeError("unsupported operand"), 1),
        (KeyboardInterrupt(), 130),
    ],
)
def test_classify(exc, code):
    got, kind, msg = errors.classify(exc)
    assert got == code and msg and kind
    if code == 2 and isinstance(exc, OSError):
        assert exc.filename in msg


def test_real_dask_failures_are_cluster_failures():
    client = pytest.importorskip("distributed.client")
    from distributed.comm.core import CommClosedError

    for exc in (client.FutureCancelledError("k", "scheduler-connection-lost"), CommClosedError("closed")):
        code, _, msg = errors.classify(exc)
        assert code == 4 and "--resume" in msg


def test_the_numerical_failure_code_wins_over_outside_validity():
    assert validity.exit_code_of(["cutoff", "not_converged"]) == errors.EXIT_NUMERICAL
    assert validity.exit_code_of(["boundary", "non_interval"]) == 0
    assert validity.exit_code_of(["outside_validity"]) == 5
    assert validity.exit_code_of(["outside_validity"], best_effort=True) == 0
    assert validity.exit_code_of(["no_answer"], best_effort=True, answered=False) == 3


# ----------------------------------------------------------------------------- the boundary catches everything


def test_main_catches_every_exception_of_every_subcommand(capsys, monkeypatch):
    def boom(a):
        return 1 / 0

    def add_cli(sub):  # a subcommand registered later, by another module
        sub.add_parser("boom").set_defaults(func=boom)

    real = cli._sub
    monkeypatch.setattr(cli, "_sub", lambda name, module: add_cli if name == "sweep" else real(name, module))
    code, _, err = run(capsys, "boom")
    assert code == 3 and err.startswith("shellbuckle boom: error (numerical failure): ZeroDivisionError")
    assert cli.main(["--debug", "boom"]) == 3
    assert "Traceback" in capsys.readouterr().err
    assert cli.main(["boom", "--debug"]) == 3  # also after the subcommand
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, words",
    [
        (["pc", "--tbar", "1e308", "--criterion", "dr"], ["--tbar = 1e308", "[0, 1e+06]"]),
        (["pc", "--tbar", "1", "--criterion", "activation", "--ln-time-ratio", "1e308"], ["--ln-time-ratio"]),
        (["pc", "--tbar", "1", "--criterion", "activation", "--gamma", "50"], ["--gamma = 50", "97.4"]),
        (["pc", "--tbar", "nan"], ["--tbar = nan"]),
        (["pc", "--tbar", "x"], ["--tbar = 'x' is not a number"]),
        (["barrier", "--gamma", "0", "--p-ratio", "0.5"], ["--gamma = 0"]),
        (["barrier", "--gamma", "-1", "--p-ratio", "0.5"], ["--gamma = -1"]),
        (["barrier", "--gamma", "1e4", "--p-ratio", "1.2"], ["--p-ratio = 1.2", "(0, 1.05)"]),
        (["curve", "--points", "-5"], ["--points = -5", "[2, 100000]"]),
        (["bench", "--processes", "-1"], ["--processes = -1", "[1, 1024]"]),
        (["flow", "--tbar", "1", "--p-ratio", "1e9"], ["--p-ratio = 1e9"]),
        (["sweep", "s.toml", "--out", "o.csv", "--workers", "0"], ["--workers = 0"]),
        (["sweep", "s.toml", "--out", "o.csv", "--chunk", "0"], ["--chunk = 0"]),
    ],
)
def test_bad_input_exits_2_naming_the_option_value_and_range(capsys, argv, words):
    code, _, err = run(capsys, *argv)
    assert code == 2
    for w in words:
        assert w in err, (w, err)


def test_files_that_are_directories_or_cannot_be_written(capsys, tmp_path):
    code, _, err = run(capsys, "flow", "--tbar", "1", "--p-ratio", "0.5", "--csv", str(tmp_path))
    assert code == 2 and str(tmp_path) in err and "is a directory" in err
    code, _, err = run(capsys, "barrier", "--gamma", "1e4", "--p-ratio", "0.5", "--plot", "/nonexistent/dir/b.png")
    assert code == 2 and "/nonexistent/dir does not exist" in err  # before the (seconds-long) barrier
    if os.path.exists("/dev/full"):
        code, _, err = run(capsys, "flow", "--tbar", "1", "--p-ratio", "0.5", "--csv", "/dev/full")
        assert code == 4 and "/dev/full" in err and "disk is full" in err
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            code, _, err = run(capsys, "flow", "--tbar", "1", "--p-ratio", "0.5", "--csv", str(ro / "f.csv"))
            assert code == 4 and "Permission denied" in err
        finally:
            ro.chmod(0o700)
    code, _, err = run(capsys, "sweep", str(tmp_path), "--out", str(tmp_path / "o.csv"))
    assert code == 2 and str(tmp_path) in err
    spec = tmp_path / "s.toml"
    spec.write_text('[axes]\ncriterion = "kn"\ntbar = [1.0]\ngamma = [1e8]\n')
    code, _, err = run(capsys, "sweep", str(spec), "--out", str(tmp_path))
    assert code == 2 and "is a directory" in err
    (tmp_path / "afile").write_text("")
    code, _, err = run(capsys, "curve", "--out", str(tmp_path / "afile"), "--points", "2")
    assert code == 2 and "afile" in err and "is a file" in err
    code, _, err = run(capsys, "run", str(tmp_path / "missing.toml"))
    assert code == 2 and "missing.toml" in err


# ----------------------------------------------------------------------------- validity


def test_pc_at_the_cutoff_is_flagged_in_json_and_text_and_exits_5(capsys):
    # Tbar = 1e4, gamma = 1e3, KN: q* sits at the cutoff Lambda = 100 max(q_el, q_th), so p_c depends on that
    # arbitrary choice: outside validity.  (Tbar = 0 was the example before issue 20; it is now answered in
    # closed form, the classical double zero, q* = q_el: tests/test_roots_certified.py.)
    argv = ("pc", "--tbar", "1e4", "--gamma", "1e3", "--criterion", "kn", "--p-tol", "1e-6")
    code, out, _ = run(capsys, *argv, "--json")
    rec = json.loads(out)
    assert code == 5 and "cutoff" in rec["flags"] and rec["trusted"] is False and rec["converged"] is True
    from shellbuckle.rg.flow import cutoff_x

    assert abs(rec["q_star_over_q_el"] / cutoff_x(1e4, 100.0) - 1.0) < 1e-9
    code, out, _ = run(capsys, *argv)
    assert code == 5 and "NOT TRUSTED" in out and "cutoff" in out
    code, out, _ = run(capsys, "--best-effort", *argv)
    assert code == 0 and "NOT TRUSTED" in out


def test_pc_at_zero_temperature_is_the_classical_value_and_trusted(capsys):
    code, out, _ = run(capsys, "pc", "--tbar", "0", "--criterion", "kn", "--json")
    rec = json.loads(out)
    assert code == 0 and rec["pc_ratio"] == 1.0 and rec["trusted"] and "cutoff" not in rec["flags"]


def test_pc_outside_the_fit_range_is_flagged_in_text(capsys):
    argv = ["pc", "--criterion", "activation", "--barrier-model", "pogorelov", "--tbar", "1e-6"]
    code, out, _ = run(capsys, *argv)
    assert code == 5 and re.search(r"p_c\(T\)/p_c\(0\)\s+109\.36\d+\s+\(NOT TRUSTED: outside_validity\)", out)
    code, out, _ = run(capsys, *argv, "--best-effort")
    assert code == 0


def test_pc_without_an_answer_exits_3(capsys):
    code, out, _ = run(capsys, "pc", "--tbar", "1", "--gamma", "1e3", "--criterion", "kappa", "--json",
                       "--p-tol", "1e-6", "--rtol", "1e-8")
    rec = json.loads(out)
    if rec["pc_ratio"] is None:
        assert code == 3 and rec["converged"] is False and "no_answer" in rec["flags"]
    else:  # kappa_R reaches 0 at this point: then the answer is trusted (boundary only)
        assert code == 0 and rec["trusted"]


def test_boundary_is_a_flag_but_trusted(capsys):
    from shellbuckle.api import pc_record
    from shellbuckle.rg.flow import Accuracy

    rec = pc_record("kn", 1.0, 1e8, accuracy=Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-6))
    assert rec["boundary"] and rec["flags"] == ["boundary"] and rec["trusted"] and rec["converged"]


def test_sweep_status_ok_only_for_trusted_rows(tmp_path):
    spec = {"axes": {"criterion": "kn", "tbar": [1e4, 1.0], "gamma": [1e3]},
            "accuracy": {"rtol": 1e-8, "atol": 1e-10, "p_tol": 1e-6}}
    out = tmp_path / "o.csv"
    rep = sweep.run_sweep(spec, out, workers=1, progress=False, stream=io.StringIO())
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [r["status"] for r in rows] == ["untrusted: cutoff", "ok"]
    assert rows[0]["trusted"] == "False" and json.loads(rows[0]["flags"]) == ["cutoff"]
    assert rep.untrusted == 1 and rep.errors == 0


def test_no_nan_or_inf_in_a_flow_csv_or_scene_table(capsys, tmp_path):
    from shellbuckle.scenes.report import _g

    assert _g(float("-inf")) == "n/a" and _g(float("nan")) == "n/a"
    assert formats.csv_cell(float("nan")) == "" and formats.csv_cell(float("-inf")) == ""
    assert formats.csv_cell(0.5) == "0.5" and formats.csv_cell([0.5, float("nan")]) == "[0.5, null]"
    assert formats.json_safe({"a": [1.0, float("inf")], "b": float("nan")}) == {"a": [1.0, None], "b": None}
    code, out, _ = run(capsys, "flow", "--tbar", "1", "--p-ratio", "0.9", "--through", "--rtol", "1e-6")
    assert code in (0, 3) and not NUMBER_WORD.search(out)


# ----------------------------------------------------------------------------- sweep faults


def test_sweep_options_are_checked_before_anything_is_written(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('[axes]\ncriterion = "kn"\ntbar = [1.0, 2.0]\ngamma = [1e8]\n')
    out = tmp_path / "o.csv"
    for kw, word in (({"workers": 0}, "workers = 0"), ({"chunk": 0}, "chunk = 0"),
                     ({"scheduler": "localhost:8786"}, "SCHEME://HOST:PORT")):
        with pytest.raises(InputError, match=word):
            sweep.run_sweep(spec, out, progress=False, stream=io.StringIO(), **kw)
        assert not out.exists() and not list(tmp_path.glob(".*"))


def test_grid_size_is_limited_before_allocation(tmp_path):
    for axes, word in (('tbar = {start = 1.0, stop = 2.0, num = 1000000000}', "num = 1000000000"),
                       ('tbar = {start = 1.0, stop = 2.0, num = 1000}\nnu = {start = 0.1, stop = 0.3, num = 1001}',
                        "1,001,000 points")):
        spec = tmp_path / "big.toml"
        spec.write_text(f'[axes]\ncriterion = "kn"\ngamma = [1e8]\n{axes}\n')
        with pytest.raises(sweep.SpecError, match=word):
            sweep.run_sweep(spec, tmp_path / "o.csv", progress=False, stream=io.StringIO())


def test_resume_drops_only_a_line_with_a_bad_byte_and_names_the_file(tmp_path):
    spec = {"axes": {"criterion": "kn", "tbar": [0.5, 1.0, 2.0], "gamma": [1e8]},
            "accuracy": {"rtol": 1e-8, "atol": 1e-10, "p_tol": 1e-6}}
    out = tmp_path / "o.csv"
    sweep.run_sweep(spec, out, workers=1, progress=False, stream=io.StringIO())
    good = out.read_bytes()
    lines = good.splitlines(keepends=True)
    lines[2] = lines[2][:20] + b"\xff" + lines[2][21:]
    out.write_bytes(b"".join(lines))
    log = io.StringIO()
    rep = sweep.run_sweep(spec, out, resume=True, workers=1, progress=False, stream=log)
    assert rep.resumed == 2 and rep.computed == 1 and rep.dropped_lines == 1
    assert str(out) in log.getvalue()
    strip = [ln.rsplit(b",", 1)[0] for ln in good.splitlines()]
    got = [ln.rsplit(b",", 1)[0] for ln in out.read_bytes().splitlines()]
    seconds = sweep.COLUMNS.index("seconds")

    def cut(rows):
        return [[c for i, c in enumerate(next(csv.reader([r.decode()]))) if i != seconds] for r in rows]

    assert cut(got) == cut(strip)


def test_no_temporary_file_is_left_after_enospc(tmp_path, monkeypatch):
    rf = sweep.ResultsFile(tmp_path / "o.csv")
    real = os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as exc:
        rf.create()
    monkeypatch.setattr(os, "fsync", real)
    assert errors.classify(exc.value)[0] == 4 and "o.csv" in errors.classify(exc.value)[2]
    assert list(tmp_path.iterdir()) == []


def test_run_exits_3_when_a_critical_pressure_did_not_converge(capsys, tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('outputs = ["pc"]\n[shell]\ngamma = 1e8\n[conditions]\ntbar = 1.0\n'
                 '[effects]\nrenormalization = "kn"\n[accuracy]\nmax_steps = 10\n')  # every flow hits max_steps
    code, out, err = run(capsys, "run", str(p))
    assert code == 3 and "NOT TRUSTED" in out and "not converged" in err
    code, out, _ = run(capsys, "run", str(p), "--best-effort")
    assert code == 0 and "NOT TRUSTED" in out
