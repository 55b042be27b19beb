"""Parameter sweeps: spec validation, rows, resume after a kill, and equality across backends."""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from shellbuckle import sweep
from shellbuckle.api import pc_record
from shellbuckle.cli import sweep as sweep_cli
from shellbuckle.progress import Progress, format_duration
from shellbuckle.rg.flow import Accuracy
from shellbuckle.sweep import COLUMNS, VOLATILE_COLUMNS, SpecError, SweepError, journal, run_sweep
from shellbuckle.sweep import rows as row_format

ROOT = Path(__file__).resolve().parents[1]
LOOSE = {"rtol": 1e-8, "atol": 1e-10}
LOOSE_ACC = Accuracy(**LOOSE)


def small_spec(**axes):
    a = {"criterion": "kn", "tbar": {"start": 0.1, "stop": 100.0, "num": 4, "log": True}, "gamma": [1e6, 1e9]}
    a.update(axes)
    return {"axes": a, "accuracy": dict(LOOSE)}


def rows(path):
    """Rows of a sweep output without the columns that differ between runs (wall time, CRC)."""
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        assert tuple(r.fieldnames) == COLUMNS
        return [{k: v for k, v in row.items() if k not in VOLATILE_COLUMNS} for row in r]


@pytest.fixture(scope="module")
def serial_csv(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "serial.csv"
    rep = run_sweep(small_spec(), out, workers=1, progress=False, stream=io.StringIO())
    assert rep.computed == 8 and rep.errors == 0
    return out


# ----------------------------------------------------------------------------- spec


@pytest.mark.parametrize(
    "spec, words",
    [
        ({"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8]}, "grid": {}}, ["grid", "valid keys", "axes"]),
        ({"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8], "temp": [1]}}, ["temp", "ln_time_ratio"]),
        ({"axes": {"criterion": "kn", "tbar": [1.0]}}, ["gamma", "required"]),
        ({"axes": {"criterion": ["kn", "foo"], "tbar": [1.0], "gamma": [1e8]}}, ["'foo'", "combined-kn"]),
        ({"axes": {"criterion": "kn", "tbar": {"start": 1, "stop": 2, "n": 3}, "gamma": [1e8]}}, ["n", "start, stop"]),
        (
            {"axes": {"criterion": "kn", "tbar": {"start": 0, "stop": 2, "num": 3, "log": True}, "gamma": [1e8]}},
            ["log", "start = 0"],
        ),
        ({"axes": {"criterion": "kn", "tbar": {"start": 1, "stop": 2, "num": 0}, "gamma": [1e8]}}, ["num = 0"]),
        ({"axes": {"criterion": "kn", "tbar": ["1"], "gamma": [1e8]}}, ["axes.tbar", "'1'"]),
        (
            {"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8]}, "accuracy": {"rtl": 1e-8}},
            ["rtl", "rtol", "scan_points"],
        ),
        (
            {"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8]}, "accuracy": {"rtol": 1.0}},
            ["accuracy.rtol", "1.0", "allowed range"],
        ),
        (
            {"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8]}, "accuracy": {"max_steps": 1.5}},
            ["accuracy.max_steps", "whole number"],
        ),
        (
            {"axes": {"criterion": "kn", "tbar": [1.0], "gamma": [1e8]}, "barrier_model": "exact"},
            ["'exact'", "pogorelov"],
        ),
    ],
)
def test_spec_errors_name_key_value_and_allowed(spec, words):
    with pytest.raises(SpecError) as exc:
        sweep.load_spec(spec)
    for w in words:
        assert w in str(exc.value)


def test_axes_grid_order_and_ids():
    spec = sweep.load_spec(small_spec(nu=[0.3, 0.5]))
    tbar = spec.axes["tbar"]
    assert tbar[0] == 0.1 and tbar[-1] == 100.0  # end points exactly as written
    assert all(math.isclose(a, b, rel_tol=1e-14) for a, b in zip(tbar, (0.1, 1.0, 10.0, 100.0)))
    pts = spec.points()
    assert len(pts) == 4 * 2 * 2 and [p.index for p in pts] == list(range(16))
    assert (pts[0].tbar, pts[0].gamma, pts[0].nu) == (0.1, 1e6, 0.3) and pts[1].nu == 0.5
    assert len({p.point_id for p in pts}) == len(pts)
    # an id depends on the point, not on where it sits in the grid ...
    other = sweep.load_spec(small_spec(nu=[0.5], gamma=[1e9, 1e6])).points()
    ids = {(p.tbar, p.gamma, p.nu): p.point_id for p in pts}
    assert all(ids[(p.tbar, p.gamma, p.nu)] == p.point_id for p in other)
    # ... and changes with the accuracy
    d = small_spec()
    d["accuracy"]["p_tol"] = 1e-9
    assert sweep.load_spec(d).points()[0].point_id != sweep.load_spec(small_spec()).points()[0].point_id


def test_example_spec_is_valid():
    spec = sweep.load_spec(ROOT / "examples" / "sweep_small.toml")
    assert len(spec.points()) == 12 and spec.accuracy == LOOSE_ACC


# ----------------------------------------------------------------------------- rows


def test_invalid_axis_values_are_refused_before_anything_is_written(tmp_path):
    # gamma = 50 < pi^4 is invalid input: refused with the table's range, and no file is created
    spec = small_spec(criterion=["kn", "activation"], tbar=[1.0], gamma=[50.0, 1e8])
    out = tmp_path / "r.csv"
    with pytest.raises(SpecError, match=r"axes\.gamma = 50\.0 is outside the allowed range \(97\.4"):
        run_sweep(spec, out, workers=1, progress=False, stream=io.StringIO())
    assert not out.exists()


def test_rows_hold_inputs_record_and_per_point_errors(tmp_path, monkeypatch):
    from shellbuckle import api

    real = api.pc_record

    def flaky(criterion, tbar, gamma, **kw):  # one point fails at run time: its error is its status
        if criterion == "kn" and gamma == 1e6:
            raise RuntimeError("no bracket (simulated)")
        return real(criterion, tbar, gamma, **kw)

    monkeypatch.setattr(api, "pc_record", flaky)
    spec = small_spec(criterion=["kn", "activation"], tbar=[1.0], gamma=[1e6, 1e8])
    out = tmp_path / "r.csv"
    rep = run_sweep(spec, out, workers=1, progress=False, stream=io.StringIO())
    got = rows(out)
    assert [r["index"] for r in got] == ["0", "1", "2", "3"] and rep.total == 4
    bad = got[0]
    assert bad["gamma"] == "1000000.0" and bad["status"] == "RuntimeError: no bracket (simulated)"
    assert bad["pc_ratio"] == ""
    ok = got[1]
    rec = real("kn", 1.0, 1e8, accuracy=LOOSE_ACC)
    assert ok["status"] == "ok" and ok["converged"] == "True" and ok["flags"] == json.dumps(rec["flags"])
    assert ok["pc_ratio"] == repr(rec["pc_ratio"]) and ok["boundary"] == str(rec["boundary"])
    assert ok["accuracy.rtol"] == "1e-08" and ok["accuracy.scan_points"] == "16"
    assert ok["method"] == rec["method"] and ok["pc_error_estimate"] == repr(rec["pc_error_estimate"])
    # keys of the record that have no column of their own travel in `extra`, and only those
    rest = {k: v for k, v in rec.items() if k not in sweep.COLUMNS and k != "accuracy"}  # accuracy.* columns
    assert json.loads(ok["extra"] or "{}") == rest
    assert ok["windows"] == "[]"
    act = got[3]
    assert act["status"] == ("ok" if rec_trusted("activation", 1.0, 1e8) else act["status"])
    assert rep.errors == 1 and rep.errors + rep.untrusted == sum(r["status"] != "ok" for r in got)


def rec_trusted(*args):
    return pc_record(*args)["trusted"]


def test_crc_detects_torn_and_altered_lines():
    line = row_format.seal('a,"b,c",1.5')
    assert row_format.check_line(line) == 'a,"b,c",1.5'
    assert row_format.check_line(line[:-1]) is None  # no newline: torn
    assert row_format.check_line(line[:-4] + "\n") is None
    assert row_format.check_line(line.replace("1.5", "1.6")) is None


# ----------------------------------------------------------------------------- resume


def test_resume_drops_torn_tail_and_recomputes_only_missing(tmp_path, serial_csv):
    out = tmp_path / "r.csv"
    lines = serial_csv.read_text().splitlines(keepends=True)
    # three finished rows out of grid order, then a row torn in the middle
    out.write_text(lines[0] + lines[5] + lines[2] + lines[7] + lines[3][:40])
    with pytest.raises(SweepError, match="--resume"):
        run_sweep(small_spec(), out, workers=1, progress=False, stream=io.StringIO())
    log = io.StringIO()
    rep = run_sweep(small_spec(), out, resume=True, workers=1, progress=False, stream=log)
    assert rep.resumed == 3 and rep.computed == 5 and rep.dropped_lines == 1
    assert "dropped 1 torn" in log.getvalue()
    assert rows(out) == rows(serial_csv)
    # the resumed rows are kept as they were (not recomputed): their wall times survive
    kept = {line.split(",", 1)[0]: line for line in (lines[5], lines[2], lines[7])}
    assert all(
        line in kept.values() for line in out.read_text().splitlines(keepends=True)[1:] if line.split(",", 1)[0] in kept
    )
    # resuming a finished sweep computes nothing
    rep = run_sweep(small_spec(), out, resume=True, workers=1, progress=False, stream=io.StringIO())
    assert rep.computed == 0 and rep.resumed == 8 and rows(out) == rows(serial_csv)


def test_resume_refuses_rows_of_another_spec(tmp_path, serial_csv):
    out = tmp_path / "r.csv"
    out.write_bytes(serial_csv.read_bytes())
    d = small_spec()
    d["accuracy"]["p_tol"] = 1e-9
    with pytest.raises(SweepError, match="not points of this spec"):
        run_sweep(d, out, resume=True, workers=1, progress=False, stream=io.StringIO())


def test_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    """SIGKILL the whole process group of a running 2-worker sweep, then --resume it."""
    spec = tmp_path / "slow.toml"
    # ~60 ms per point at the default accuracy: long enough to be killed midway
    spec.write_text(
        '[axes]\ncriterion = "dr"\ntbar = {start = 0.1, stop = 100.0, num = 12, log = true}\ngamma = [1e6, 1e9]\n'
    )
    out = tmp_path / "killed.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [
        sys.executable,
        "-m",
        "shellbuckle.sweep",
        str(spec),
        "--out",
        str(out),
        "--workers",
        "2",
        "--chunk",
        "1",
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, env=env, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    t0 = time.monotonic()
    n = 0
    while time.monotonic() - t0 < 60:
        n = out.read_text().count("\n") - 1 if out.exists() else 0
        if n >= 7 or proc.poll() is not None:
            break
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL, "the sweep finished before it could be killed"
    partial = out.read_text().count("\n") - 1
    assert 7 <= partial < 24
    done = subprocess.run(
        cmd + ["--resume"], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    resumed = int(re.search(r"\((\d+) resumed", done.stderr).group(1))
    assert partial - 1 <= resumed <= partial  # at most a torn last line is dropped, nothing recomputed
    ref = tmp_path / "ref.csv"
    run_sweep(spec, ref, workers=1, progress=False, stream=io.StringIO())
    got, want = rows(out), rows(ref)
    assert len(got) == 24 and len({r["point_id"] for r in got}) == 24
    assert got == want


# ----------------------------------------------------------------------------- kill harness


def _children(pid: int) -> list[int]:
    kids = []
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return kids
    for t in tasks:
        try:
            kids += [int(x) for x in (t / "children").read_text().split()]
        except OSError:
            pass
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def _data_rows(out: Path) -> int:
    return out.read_bytes().count(b"\n") - 1 if out.exists() else 0


def _start(argv: list, log: Path) -> int:
    """The sweep command line in a forked copy of this process (modules and kernels already loaded: no
    start-up cost), in its own process group, as a batch scheduler would run it."""
    import threading

    if threading.active_count() > 1:  # forking a process that runs threads is unsafe: a fresh interpreter
        env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        with open(log, "ab") as fh:
            return subprocess.Popen([sys.executable, "-m", "shellbuckle.sweep", *argv], env=env, stdout=fh,
                                    stderr=fh, start_new_session=True).pid
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        code = 1
        try:
            os.setsid()
            fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            sys.stdout = sys.stderr = open(fd, "w", buffering=1)  # noqa: SIM115 - past pytest's capture
            code = sweep_cli.main(argv)
            sys.stderr.flush()
        finally:
            os._exit(code)
    return pid


def _wait_until(cond, pid: int, timeout: float = 30.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        if os.waitpid(pid, os.WNOHANG)[0] == pid:
            return False  # it finished
        time.sleep(0.003)
    return False


@pytest.mark.skipif(not Path("/proc/self/task").exists() or not hasattr(os, "fork"), reason="needs Linux /proc, fork")
def test_kill_parent_then_a_worker_then_the_group_and_resume_row_for_row(tmp_path):
    """Batch-scheduler faults at random moments: SIGTERM or SIGKILL of the parent alone (its workers must die with it and
    must not keep the lock), of one worker alone (the pool restarts), of the whole process group; after each,
    --resume goes on, and the final output equals the uninterrupted run row for row."""
    import random

    rng = random.Random(int(os.environ.get("SHELLBUCKLE_KILL_SEED", "12")))
    spec = tmp_path / "kill.toml"
    spec.write_text(
        '[axes]\ncriterion = "dr"\ntbar = {start = 0.1, stop = 100.0, num = 12, log = true}\ngamma = [1e6, 1e9]\n'
    )
    n_points = 24
    pc_record("dr", 1.0, 1e8)  # load the kernels once, before forking
    out, log = tmp_path / "killed.csv", tmp_path / "log.txt"
    argv = [str(spec), "--out", str(out), "--workers", "2", "--chunk", "1", "--no-progress"]

    def reap(pid):
        try:
            os.waitpid(pid, 0)
        except ChildProcessError:
            pass

    # 1. the parent alone, once its workers compute
    pid = _start(argv, log)
    target = 4 + rng.randint(1, 6)  # 4 calibration rows come from the parent itself
    assert _wait_until(lambda: _data_rows(out) >= target and _children(pid), pid), log.read_text()
    workers = _children(pid)
    os.kill(pid, rng.choice([signal.SIGTERM, signal.SIGKILL]))  # what a batch scheduler sends
    reap(pid)
    t0 = time.monotonic()
    while any(_alive(w) for w in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.01)
    assert not any(_alive(w) for w in workers), "orphaned workers outlived their parent"
    # 2. resume at once (the lock must be free), kill one worker alone, later the whole group
    before = _data_rows(out)
    pid = _start(argv + ["--resume"], log)
    target = before + 4 + rng.randint(1, 3)
    finished = not _wait_until(lambda: _data_rows(out) >= target and _children(pid), pid)
    if not finished:
        kids = _children(pid)
        if kids:
            os.kill(rng.choice(kids), signal.SIGKILL)
        finished = not _wait_until(lambda: "a worker process died" in log.read_text(), pid)
        target = _data_rows(out) + rng.randint(1, 3)
        finished = finished or not _wait_until(lambda: _data_rows(out) >= target, pid)
        if not finished:
            os.killpg(pid, signal.SIGKILL)
    reap(pid)
    assert "another sweep" not in log.read_text()
    # 3. resume to the end
    pid = _start(argv + ["--resume"], log)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, log.read_text()
    assert "a worker process died" in log.read_text() or finished or not kids
    ref = tmp_path / "ref.csv"
    run_sweep(spec, ref, workers=1, progress=False, stream=io.StringIO())
    got, want = rows(out), rows(ref)
    assert len(got) == n_points and got == want
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_worker_never_holds_the_lock(tmp_path):
    """A sweep killed while a forked child lives on: the next sweep gets the lock (lockf, not flock)."""
    out = tmp_path / "o.csv"
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - a sweep parent that is killed holding the lock
        code = 1
        try:
            os.close(r)
            lock = journal.Lock(out).__enter__()  # noqa: F841 - kept open (a dropped one closes its file)
            if os.fork() == 0:  # its worker, which outlives it with a copy of every descriptor
                time.sleep(2.0)
                os._exit(0)
            os.write(w, b"x")
            code = 0
        finally:
            os._exit(code)  # no __exit__: the lock file stays, as after SIGKILL
    os.close(w)
    assert os.read(r, 1) == b"x"
    os.close(r)
    os.waitpid(pid, 0)
    assert (tmp_path / ".o.csv.lock").exists()
    with journal.Lock(out):  # raises "another sweep is writing this output" if the orphan held it
        pass
    with journal.Lock(out), pytest.raises(SweepError, match="another sweep"):
        journal.Lock(out).__enter__()  # and a second sweep in this process is refused


# ----------------------------------------------------------------------------- hostile specs and outputs (issue 20)

ACT = {"criterion": "activation", "tbar": [1.0, 2.0], "gamma": [1e8]}  # cheap points (no flow)


@pytest.mark.parametrize("axes, name, value", [
    ({"tbar": [1.0, 1.0]}, "tbar", "1.0"),
    ({"tbar": [1, 2.0, 1.0]}, "tbar", "1.0"),
    ({"gamma": {"start": 1e8, "stop": 1e8, "num": 3}}, "gamma", "100000000.0"),
    ({"nu": [0.3, 0.3]}, "nu", "0.3"),
    ({"criterion": ["kn", "activation", "kn"]}, "criterion", "'kn'"),
    ({"tbar": [0.0, -0.0]}, "tbar", "-0.0"),
])
def test_duplicate_axis_values_are_refused_naming_the_axis(tmp_path, axes, name, value):
    """Was: computed, then exit 4 "1 rows for 2 points", and --resume repeated that for ever."""
    out = tmp_path / "d.csv"
    with pytest.raises(SpecError) as exc:
        run_sweep({"axes": {**ACT, **axes}}, out, workers=1, progress=False, stream=io.StringIO())
    assert f"axes.{name}" in str(exc.value) and value in str(exc.value) and "twice" in str(exc.value)
    assert not out.exists()


def test_a_spec_dict_nested_thousands_deep_is_a_spec_error():
    """The API's spec dict: the repr of a 5000-deep list raised RecursionError (exit 3)."""
    deep = 1.0
    for _ in range(5000):
        deep = [deep]
    for d in ({"axes": {**ACT, "tbar": deep}}, {"axes": {**ACT, "criterion": deep}}, {"axes": ACT, "title": deep},
              {"axes": ACT, "accuracy": {"rtol": deep}}):
        with pytest.raises(SpecError, match="nested too deeply|accuracy.rtol"):
            sweep.load_spec(d)


def test_accuracy_of_a_spec_is_typed_by_field():
    ok = sweep.load_spec({"axes": ACT, "accuracy": {"scan_points": 16.0, "dr_extrapolate": True}})
    assert type(ok.accuracy.scan_points) is int and ok.accuracy.dr_extrapolate is True
    with pytest.raises(SpecError, match=r"accuracy\.dr_extrapolate = 'false': must be true or false"):
        sweep.load_spec({"axes": ACT, "accuracy": {"dr_extrapolate": "false"}})
    with pytest.raises(SpecError, match=r"accuracy\.rtol = '1e-8'"):
        sweep.load_spec({"axes": ACT, "accuracy": {"rtol": "1e-8"}})


def test_a_second_sweep_through_a_symlinked_name_is_refused(tmp_path):
    """The lock belongs to the file, not to the --out name: a process holding the lock of o.csv
    excludes a sweep writing it as link.csv (was: both ran, 6 duplicated point_ids)."""
    out, link = tmp_path / "o.csv", tmp_path / "link.csv"
    link.symlink_to(out.name)
    go, held = os.pipe()
    stop_r, stop_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - another sweep holding the lock of the real file
        code = 1
        try:
            os.close(go)
            os.close(stop_w)
            with journal.Lock(out):
                os.write(held, b"x")
                os.read(stop_r, 1)
            code = 0
        finally:
            os._exit(code)
    os.close(held)
    os.close(stop_r)
    try:
        assert os.read(go, 1) == b"x"
        with pytest.raises(SweepError, match="another sweep is writing this output"):
            run_sweep({"axes": ACT}, link, workers=1, progress=False, stream=io.StringIO())
    finally:
        os.write(stop_w, b"x")
        os.waitpid(pid, 0)
    rep = run_sweep({"axes": ACT}, link, workers=1, progress=False, stream=io.StringIO())
    assert rep.computed == 2 and link.is_symlink() and len(rows(out)) == 2  # the link still points at the file


def test_a_lock_path_that_is_a_symlink_is_refused_and_its_target_kept(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me\n")
    (tmp_path / ".o.csv.lock").symlink_to(target)
    with pytest.raises(sweep.OutputMismatch, match="lock file of this output is a symbolic link"):
        run_sweep({"axes": ACT}, tmp_path / "o.csv", workers=1, progress=False, stream=io.StringIO())
    assert target.read_text() == "keep me\n" and not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("argv, words", [
    (["/dev/zero", "--out", "OUT"], ["spec /dev/zero", "not a regular file"]),
    (["SPEC", "--out", "/dev/full", "--resume"], ["--out /dev/full", "not a regular file"]),
    (["SPEC", "--out", "/dev/null"], ["--out /dev/null", "not a regular file"]),
])
def test_devices_are_refused_not_read_without_end(tmp_path, argv, words):
    if not os.path.exists("/dev/zero"):  # pragma: no cover
        pytest.skip("no /dev/zero")
    spec = tmp_path / "s.toml"
    spec.write_text('[axes]\ncriterion = "activation"\ntbar = [1.0]\ngamma = [1e8]\n')
    argv = [str(spec) if a == "SPEC" else str(tmp_path / "o.csv") if a == "OUT" else a for a in argv]
    p = subprocess.run([sys.executable, "-m", "shellbuckle", "sweep", *argv], capture_output=True, text=True,
                       timeout=60, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 2, p.stderr
    for w in words:
        assert w in p.stderr


# ----------------------------------------------------------------------------- backends


def test_processes_equal_serial_bit_for_bit(tmp_path, serial_csv):
    out = tmp_path / "p.csv"
    rep = run_sweep(small_spec(), out, workers=2, chunk=1, progress=False, stream=io.StringIO())
    assert rep.backend == "processes" and rep.tasks >= 2
    assert rows(out) == rows(serial_csv)


def test_local_cluster_equals_serial_bit_for_bit(tmp_path, serial_csv):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "d.csv"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        rep = run_sweep(
            small_spec(), out, scheduler=cl.scheduler_address, chunk=2, progress=False, stream=io.StringIO()
        )
    assert rep.backend == "dask" and rep.workers == 2 and rep.tasks >= 2
    assert rows(out) == rows(serial_csv)
    assert "overhead" in rep.summary()


def test_missing_dask_or_pyarrow_is_a_clear_error(tmp_path, monkeypatch):
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        with pytest.raises(SweepError, match="pip install pyarrow"):
            run_sweep(small_spec(), tmp_path / "x.parquet", workers=1, progress=False)
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(SweepError, match=r"shellbuckle\[dask\]"):
        run_sweep(
            small_spec(tbar=[1.0], gamma=[1e8]),
            tmp_path / "y.csv",
            scheduler="tcp://127.0.0.1:1",
            progress=False,
            stream=io.StringIO(),
        )


# ----------------------------------------------------------------------------- command line, progress


def test_add_cli_registers_sweep(tmp_path):
    import argparse

    ap = argparse.ArgumentParser()
    sweep_cli.add_cli(ap.add_subparsers(dest="command"))
    a = ap.parse_args(
        [
            "sweep",
            "s.toml",
            "--out",
            "r.csv",
            "--resume",
            "--workers",
            "3",
            "--chunk",
            "5",
            "--scheduler",
            "tcp://h:8786",
            "--no-progress",
        ]
    )
    assert (a.spec, a.out, a.resume, a.workers, a.chunk, a.scheduler, a.no_progress) == (
        "s.toml",
        "r.csv",
        True,
        3,
        5,
        "tcp://h:8786",
        True,
    )
    assert a.func is sweep_cli.cmd_sweep
    bad = tmp_path / "bad.toml"
    bad.write_text('[axes]\ncriterion = "kn"\ntbar = [1.0]\ngamma = [1e8]\nsize = 3\n')
    assert sweep_cli.main([str(bad), "--out", str(tmp_path / "o.csv")]) == 2


def test_messages_go_to_the_log_callback_not_the_stream(tmp_path, serial_csv):
    """The library reports through ``log`` (the command passes one that prints); nothing else reaches the stream."""
    out = tmp_path / "r.csv"
    lines = serial_csv.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:3]) + lines[3][:40])  # two rows, then a torn one
    said, stream = [], io.StringIO()
    rep = run_sweep(small_spec(), out, resume=True, workers=1, progress=False, stream=stream, log=said.append)
    assert rep.resumed == 2 and rep.dropped_lines == 1 and rep.computed == 6
    assert any("dropped 1 torn" in m for m in said) and any("calibration" in m and "ETA" in m for m in said)
    assert stream.getvalue() == ""
    assert rows(out) == rows(serial_csv)


def test_the_sweep_package_neither_prints_nor_parses_argv_nor_imports_itself():
    """Issue 21: the command lives in shellbuckle/cli/sweep.py; the parts import each other, never the package
    (bench.py, a benchmark with its own command line, moves to the bench package)."""
    import ast

    parts = sorted(p for p in (ROOT / "shellbuckle" / "sweep").glob("*.py") if p.name not in ("bench.py",))
    assert {p.stem for p in parts} >= {"spec", "rows", "journal", "backends", "driver", "dataset"}
    for path in parts:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            where = f"{path.name}:{getattr(node, 'lineno', '?')}"
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id != "print", where
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                assert (node.value.id, node.attr) != ("sys", "argv"), where
            if isinstance(node, ast.FunctionDef):
                assert node.name not in ("add_cli", "main") and not node.name.startswith("cmd_"), where
            if isinstance(node, ast.Import):
                assert not {a.name for a in node.names} & {"argparse", "shellbuckle.sweep"}, where
            if isinstance(node, ast.ImportFrom) and path.name != "__init__.py":
                assert node.module != "shellbuckle.sweep" or all(
                    (ROOT / "shellbuckle" / "sweep" / f"{a.name}.py").exists() for a in node.names), where
                if path.name != "__main__.py":
                    assert not (node.module or "").startswith("shellbuckle.cli"), where


def test_progress_line():
    s = io.StringIO()
    p = Progress(100, done=20, stream=s, min_interval=0.0)
    p.t0 -= 2.0
    p.update(20, force=True)
    line = s.getvalue()
    assert "40/100 points" in line and "40.0%" in line and "10.0/s" in line and "ETA 0:06" in line
    p.close()
    assert s.getvalue().count("\n") == 1  # not drawn twice
    assert format_duration(3725) == "1:02:05" and format_duration(float("inf")) == "?"


def test_bench_process_flows_match_the_kernel_signature():
    """`shellbuckle bench sweep --prange` runs raw flows; they must call the generated kernel as it is now."""
    import math

    import numpy as np

    from shellbuckle.bench import sweep as bench
    from shellbuckle.rg.flow import boundary_x, cutoff_x

    tbar = np.array([1.0, 10.0])
    s0 = np.array([-math.log(cutoff_x(t)) for t in tbar])
    got = bench._flows((s0, -math.log(boundary_x(1e8)), np.array([0.5, 0.5]), tbar))
    assert got.shape == (2,) and np.all(np.isfinite(got))
    # a colder shell keeps a larger margin at the same pressure
    assert got[0] > got[1]
