"""The sweep driver: run_sweep (check, lock, resume, calibrate, run the backend, rewrite in grid order) and its
SweepReport."""

from __future__ import annotations

import dataclasses
import math
import os
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from shellbuckle import params
from shellbuckle.errors import InputError
from shellbuckle.progress import Progress, format_duration
from shellbuckle.sweep.backends import (
    DaskBackend,
    ProcessBackend,
    SerialBackend,
    _chunks,
    compute_chunk,
    default_workers,
)
from shellbuckle.sweep.journal import Lock, ResultsFile, parquet_bodies, require_pyarrow, write_parquet
from shellbuckle.sweep.rows import HEADER, reindex
from shellbuckle.sweep.simulation import SimulationSpec, compute_sim_chunk, load_any
from shellbuckle.sweep.spec import OutputMismatch, SpecError, SweepError, require_regular


@dataclass
class SweepReport:
    """What a sweep did: counts, timings, and the per-task overhead of the backend."""

    out: str
    total: int
    resumed: int = 0
    computed: int = 0
    errors: int = 0
    untrusted: int = 0  # rows with an answer whose status is not "ok" (not converged, outside validity)
    dropped_lines: int = 0
    backend: str = "serial"
    workers: int = 1
    chunk: int = 0
    tasks: int = 0
    wall_seconds: float = 0.0
    compute_seconds: float = 0.0
    cpu_seconds: float = 0.0
    calibration_seconds_per_point: float | None = None
    calibration_points: int = 0
    first_point_seconds: float | None = None
    worker_first_point_seconds: list = field(default_factory=list)
    parallel_seconds: float = 0.0
    roundtrip_seconds: float | None = None
    interrupted: bool = False

    @property
    def points_per_second(self) -> float:
        return self.computed / self.wall_seconds if self.wall_seconds > 0 else 0.0

    @property
    def compute_per_task(self) -> float:
        return self.compute_seconds / self.tasks if self.tasks else 0.0

    @property
    def overhead_per_task(self) -> float:
        """(wall x workers - compute) / tasks over the parallel phase: scheduling, transfer, writing, idling."""
        if not self.tasks:
            return 0.0
        return max(0.0, self.parallel_seconds * self.workers - self.compute_seconds) / self.tasks

    def summary(self) -> str:
        s = (
            f"sweep: {self.total} points ({self.resumed} resumed, {self.computed} computed, {self.errors} with errors, "
            f"{self.untrusted} untrusted) "
            f"in {self.wall_seconds:.2f} s: {self.points_per_second:.1f} points/s, {self.backend} x {self.workers}"
        )
        if self.tasks:
            s += (
                f"; {self.tasks} tasks of <= {self.chunk} points, compute {1e3 * self.compute_per_task:.1f} ms/task, "
                f"overhead {1e3 * self.overhead_per_task:.1f} ms/task"
            )
            if self.roundtrip_seconds is not None:
                s += f" (no-op task round trip {1e3 * self.roundtrip_seconds:.2f} ms)"
        if self.worker_first_point_seconds:
            s += f"; first point in a fresh worker {max(self.worker_first_point_seconds):.2f} s"
        return s


def _calibrate(pending, fn, args, report, out_file, k: int = 4):
    """Time up to k points spread over the pending ones (their rows are kept); seconds per point (None: k = 0)."""
    k = min(k, len(pending))
    if k == 0:
        return pending, None
    picks = sorted({round(i * (len(pending) - 1) / max(1, k - 1)) for i in range(k)})
    chosen = [pending[i] for i in picks]
    times, lines = [], []
    for p in chosen:
        t0 = time.perf_counter()
        res = fn([p], *args)
        times.append(time.perf_counter() - t0)
        lines += res["lines"]
        report.errors += res["errors"]
        report.untrusted += res.get("untrusted", 0)
    out_file.append(lines)
    report.computed += len(chosen)
    report.first_point_seconds = times[0]
    per_point = statistics.mean(times[1:]) if len(times) > 1 else times[0]
    report.calibration_seconds_per_point = per_point
    report.calibration_points = len(chosen)
    chosen_ids = {p.point_id for p in chosen}
    return [p for p in pending if p.point_id not in chosen_ids], per_point


_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def _check_scheduler(scheduler) -> None:
    if scheduler is None or not isinstance(scheduler, str):
        return  # None, or a Client / Cluster object
    if not scheduler.startswith(_SCHEMES) or len(scheduler) <= scheduler.index("://") + 3:
        raise InputError(
            f"scheduler = {scheduler!r}: a Dask scheduler address is SCHEME://HOST:PORT with SCHEME one of "
            f"{', '.join(x[:-3] for x in _SCHEMES)} (e.g. tcp://127.0.0.1:8786)"
        )


def _checked_options(workers, chunk, scheduler) -> tuple:
    """(workers, chunk) through the table of ranges, and the scheduler's address: every option is checked before
    anything is written (a corrected rerun must not meet "exists")."""
    if workers is not None:
        workers = params.check("workers", workers)
    if chunk is not None:
        chunk = params.check("chunk", chunk)
    _check_scheduler(scheduler)
    return workers, chunk


@dataclass(frozen=True)
class _Output:
    """Where a sweep writes.  ``path`` is the real file: the lock, the journal and the atomic rewrite all go through
    the resolved path, so two sweeps writing one file through two (symlinked) names exclude each other."""

    shown: Path  # the name as given (messages, SweepReport.out)
    path: Path
    journal: Path  # the CSV journal: ``path`` itself, or next to a Parquet output
    parquet: bool

    @classmethod
    def of(cls, out) -> _Output:
        """The output ``out``, checked: OutputMismatch for a directory, a missing directory or a device."""
        path = Path(os.path.realpath(out))
        parquet = path.suffix == ".parquet"
        if parquet:
            require_pyarrow()
        o = cls(Path(out), path, path.with_name(path.name + ".journal.csv") if parquet else path, parquet)
        if path.is_dir() or o.journal.is_dir():
            raise OutputMismatch(f"--out {path}: is a directory; give a file name, e.g. {path / 'results.csv'}")
        if not path.parent.is_dir():
            raise OutputMismatch(f"--out {o.shown}: the directory {path.parent} does not exist")
        for f in (path, o.journal):  # /dev/full, /dev/zero, a FIFO: never read or written as a sweep output
            try:
                require_regular(f, "--out")
            except SpecError as exc:
                raise OutputMismatch(str(exc)) from None
        return o


def _lines_to(stream):
    """run_sweep's default ``log``: each message as a line on ``stream``, where the progress bar is drawn."""

    def log(text: str) -> None:
        stream.write(text + "\n")
        stream.flush()

    return log


def _chunk_size(backend, per_point: float, pending: list, chunk: int | None) -> int:
    """Points per task: ``chunk``, or ~0.5 s (serial), 0.25 s (processes), 1 s (Dask) of work, and on a parallel
    backend at least 4 tasks per worker (every worker busy to the end)."""
    target = {"serial": 0.5, "processes": 0.25, "dask": 1.0}[backend.name]
    if chunk is None and per_point is None:  # not calibrated (a simulation sweep on Dask): one point per task
        size = 1
    elif chunk is None:
        size = max(1, round(target / max(per_point, 1e-6)))
        if backend.name != "serial":  # enough tasks to keep every worker busy to the end
            size = min(size, max(1, math.ceil(len(pending) / (4 * backend.workers))))
    else:
        size = chunk
    return min(size, len(pending)) if pending else size


class _Run:
    """One call of run_sweep, as steps: open the journal (resume), compute the pending points, rewrite in grid order.

    Holds the backend (closed by run_sweep, also when a step fails) and the progress bar."""

    def __init__(self, spec, out: _Output, log, stream, progress: bool):
        self.spec, self.out, self.log, self.stream, self.progress = spec, out, log, stream, progress
        self.points = spec.points()
        self.report = SweepReport(out=str(out.shown), total=len(self.points))
        self.backend = None
        self.bar = None
        self.simulation = isinstance(spec, SimulationSpec)
        if self.simulation:  # collapse ramps: their own rows (sweep/simulation.py), CSV only
            if out.parquet:
                raise OutputMismatch(f"--out {out.shown}: a simulation sweep writes CSV; give a name not ending "
                                     "in .parquet")
            self.fn, self.args = compute_sim_chunk, ()
            self.rf = ResultsFile(out.journal, spec.header)
        else:
            spec_cells = (spec.barrier_model, tuple(spec.accuracy_cells()))
            self.fn, self.args = compute_chunk, (spec_cells, dataclasses.asdict(spec.accuracy), spec.barrier_model,
                                                 spec.model, spec.model_params)
            self.rf = ResultsFile(out.journal, HEADER)

    def open(self, resume: bool) -> list:
        """Create the journal, or (resume) read the rows done and drop a torn tail; the points still to compute."""
        o, rf, report = self.out, self.rf, self.report
        done: dict = {}
        if o.journal.exists() or (o.parquet and o.path.exists()):
            if not resume:
                raise OutputMismatch(f"{o.path} exists: pass --resume to continue that sweep, or choose another --out")
            if o.journal.exists():
                done, report.dropped_lines = rf.load()
            else:
                done = {b.split(",", 1)[0]: b for b in parquet_bodies(o.path)}
            by_id = {p.point_id for p in self.points}
            foreign = [pid for pid in done if pid not in by_id]
            if foreign:
                raise OutputMismatch(
                    f"{o.journal}: {len(foreign)} rows (e.g. point_id {foreign[0]}) are not points of this spec "
                    "(other axes, accuracy or barrier model): resume with the spec that wrote them, or another --out"
                )
            if report.dropped_lines or not o.journal.exists():
                rf.rewrite(done.values())  # drop a torn tail before appending after it
                if report.dropped_lines:
                    self.log(f"sweep: dropped {report.dropped_lines} torn or duplicate lines of {o.journal}")
        else:
            rf.create()
        report.resumed = len(done)
        return [p for p in self.points if p.point_id not in done]

    def compute(self, pending: list, workers: int | None, chunk: int | None) -> float:
        """Calibrate on a few points, choose the backend and the chunk size, compute the rest; returns the wall
        time of the parallel phase."""
        report = self.report
        # a simulation point runs for minutes to hours: one calibration point here, none before a Dask cluster
        k = (0 if self.backend is not None else 1) if self.simulation else 4
        pending, per_point = _calibrate(pending, self.fn, self.args, report, self.rf, k)
        if self.backend is None:
            n = default_workers() if workers is None else workers
            self.backend = SerialBackend() if n == 1 or len(pending) <= 1 else ProcessBackend(n, log=self.log)
        backend = self.backend
        report.backend, report.workers = backend.name, backend.workers
        w = backend.workers
        size = report.chunk = _chunk_size(backend, per_point, pending, chunk)
        cal = ("no calibration (a simulation sweep on Dask)" if per_point is None else
               f"calibration {1e3 * per_point:.1f} ms/point (first {report.first_point_seconds:.2f} s incl. loading "
               "kernels)")
        eta = "" if per_point is None else f": ETA {format_duration(len(pending) * per_point / w)}"
        self.log(f"sweep: {len(self.points)} points, {report.resumed} already done; {cal}; "
                 f"{len(pending)} to go on {backend.name} x {w} in chunks of {size}{eta}")
        if backend.name != "serial" and pending:
            report.roundtrip_seconds = backend.roundtrip()
        self.bar = Progress(len(self.points), done=len(self.points) - len(pending), stream=self.stream,
                            enabled=self.progress, seconds_per_unit=None if per_point is None else per_point / w)
        t_par = time.perf_counter()
        for res in backend.run(_chunks(pending, size), self.args, self.fn):
            self._add(res)
        self.bar.close()
        return time.perf_counter() - t_par

    def _add(self, res: dict) -> None:
        """A finished chunk: its rows into the journal, its counts and timings into the report."""
        report = self.report
        self.rf.append(res["lines"])
        report.computed += res["n"]
        report.errors += res["errors"]
        report.untrusted += res.get("untrusted", 0)
        report.tasks += 1
        report.compute_seconds += res["compute_seconds"]
        report.cpu_seconds += res["cpu_seconds"]
        if res["first_point_seconds"] is not None and self.backend.name != "serial":
            report.worker_first_point_seconds.append(res["first_point_seconds"])
        self.bar.update(res["n"])

    def finish(self) -> None:
        """All points done: one atomic rewrite in grid order (Parquet: the file, then the journal goes)."""
        o, points = self.out, self.points
        rows, _ = self.rf.load()
        if len(rows) != len(points):  # pragma: no cover - would be a bug
            raise SweepError(f"{o.journal}: {len(rows)} rows for {len(points)} points")
        bodies = [reindex(rows[p.point_id], p.index) for p in points]
        if o.parquet:
            write_parquet([b.rsplit(",", 1)[0] for b in bodies], o.path)
            o.journal.unlink()
        else:
            self.rf.write_sealed(bodies)

    def interrupted(self) -> None:
        self.report.interrupted = True
        if self.bar is not None:
            self.bar.close()
        self.log(
            f"\nsweep: interrupted; {self.report.resumed + self.report.computed} of {len(self.points)} rows are saved "
            f"in {self.out.journal}: rerun with --resume to finish"
        )


def run_sweep(
    spec,
    out,
    resume: bool = False,
    workers: int | None = None,
    scheduler=None,
    chunk: int | None = None,
    progress: bool = True,
    stream=None,
    log=None,
) -> SweepReport:
    """Run (or resume) the sweep ``spec`` into ``out`` (CSV, or Parquet if it ends in .parquet).

    spec: path to a TOML file, a dict or a SweepSpec.  workers: processes on this
    machine (default: all cores; 1 = in this process).  scheduler: a Dask address
    tcp://HOST:PORT, a Cluster or a Client (then ``workers`` is ignored).  chunk:
    points per task (default: from a calibration, ~0.25 s of work per task, 1 s on
    Dask).  Raises KeyboardInterrupt after saving what was done when interrupted.
    progress: draw the progress bar on ``stream`` (default stderr).  log: called with
    each message (the calibration and ETA, dropped lines, a restarted pool, an
    interruption); default: a line on ``stream``.
    """
    stream = stream if stream is not None else sys.stderr
    t_start = time.perf_counter()
    workers, chunk = _checked_options(workers, chunk, scheduler)
    spec = load_any(spec)
    run = _Run(spec, _Output.of(out), log if log is not None else _lines_to(stream), stream, progress)
    if scheduler is not None:  # connect first: a cluster that is not there fails before anything is written
        run.backend = DaskBackend(scheduler)
    try:
        with Lock(run.out.path):
            pending = run.open(resume)
            try:
                par_wall = run.compute(pending, workers, chunk) if pending else 0.0
                run.finish()
            except KeyboardInterrupt:
                run.interrupted()
                raise
    finally:
        if run.backend is not None:
            run.backend.close()
    run.report.wall_seconds = time.perf_counter() - t_start
    run.report.parallel_seconds = par_wall
    return run.report
