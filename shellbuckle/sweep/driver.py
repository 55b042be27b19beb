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
from shellbuckle.sweep.spec import OutputMismatch, SpecError, SweepError, load_spec, require_regular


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


def _calibrate(pending, args, report, out_file, progress_stream):
    """Time a few points spread over the pending ones (their rows are kept); seconds per point."""
    k = min(4, len(pending))
    picks = sorted({round(i * (len(pending) - 1) / max(1, k - 1)) for i in range(k)})
    chosen = [pending[i] for i in picks]
    times, lines = [], []
    for p in chosen:
        t0 = time.perf_counter()
        res = compute_chunk([p], *args)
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


def run_sweep(
    spec,
    out,
    resume: bool = False,
    workers: int | None = None,
    scheduler=None,
    chunk: int | None = None,
    progress: bool = True,
    stream=None,
) -> SweepReport:
    """Run (or resume) the sweep ``spec`` into ``out`` (CSV, or Parquet if it ends in .parquet).

    spec: path to a TOML file, a dict or a SweepSpec.  workers: processes on this
    machine (default: all cores; 1 = in this process).  scheduler: a Dask address
    tcp://HOST:PORT, a Cluster or a Client (then ``workers`` is ignored).  chunk:
    points per task (default: from a calibration, ~0.25 s of work per task, 1 s on
    Dask).  Raises KeyboardInterrupt after saving what was done when interrupted.
    """
    stream = stream if stream is not None else sys.stderr
    t_start = time.perf_counter()
    # every option is checked before anything is written (a corrected rerun must not meet "exists")
    if workers is not None:
        workers = params.check("workers", workers)
    if chunk is not None:
        chunk = params.check("chunk", chunk)
    _check_scheduler(scheduler)
    spec = load_spec(spec)
    # the output is its real file: the lock, the journal and the atomic rewrite all go through the
    # resolved path, so two sweeps writing one file through two (symlinked) names exclude each other
    shown_out = Path(out)
    out = Path(os.path.realpath(out))
    parquet = out.suffix == ".parquet"
    if parquet:
        require_pyarrow()
    journal = out.with_name(out.name + ".journal.csv") if parquet else out
    points = spec.points()
    by_id = {p.point_id: p for p in points}
    report = SweepReport(out=str(shown_out), total=len(points))
    backend = None
    if out.is_dir() or journal.is_dir():
        raise OutputMismatch(f"--out {out}: is a directory; give a file name, e.g. {out / 'results.csv'}")
    if not out.parent.is_dir():
        raise OutputMismatch(f"--out {shown_out}: the directory {out.parent} does not exist")
    for f in (out, journal):  # /dev/full, /dev/zero, a FIFO: never read or written as a sweep output
        try:
            require_regular(f, "--out")
        except SpecError as exc:
            raise OutputMismatch(str(exc)) from None
    if scheduler is not None:  # connect first: a cluster that is not there fails before anything is written
        backend = DaskBackend(scheduler)
    try:
        with Lock(out):
            rf = ResultsFile(journal)
            done: dict = {}
            if journal.exists() or (parquet and out.exists()):
                if not resume:
                    raise OutputMismatch(f"{out} exists: pass --resume to continue that sweep, or choose another --out")
                if journal.exists():
                    done, report.dropped_lines = rf.load()
                else:
                    done = {b.split(",", 1)[0]: b for b in parquet_bodies(out)}
                foreign = [pid for pid in done if pid not in by_id]
                if foreign:
                    raise OutputMismatch(
                        f"{journal}: {len(foreign)} rows (e.g. point_id {foreign[0]}) are not points of this spec "
                        "(other axes, accuracy or barrier model): resume with the spec that wrote them, or another --out"
                    )
                if report.dropped_lines or not journal.exists():
                    rf.rewrite(done.values())  # drop a torn tail before appending after it
                    if report.dropped_lines:
                        print(f"sweep: dropped {report.dropped_lines} torn or duplicate lines of {journal}", file=stream)
            else:
                rf.create()
            report.resumed = len(done)
            pending = [p for p in points if p.point_id not in done]
            spec_cells = (spec.barrier_model, tuple(spec.accuracy_cells()))
            args = (spec_cells, dataclasses.asdict(spec.accuracy), spec.barrier_model, spec.model, spec.model_params)
            bar = None
            try:
                if pending:
                    pending, per_point = _calibrate(pending, args, report, rf, stream)
                    if backend is None:
                        n = default_workers() if workers is None else workers
                        backend = SerialBackend() if n == 1 or len(pending) <= 1 else ProcessBackend(n)
                    report.backend, report.workers = backend.name, backend.workers
                    w = backend.workers
                    target = {"serial": 0.5, "processes": 0.25, "dask": 1.0}[backend.name]
                    if chunk is None:
                        size = max(1, round(target / max(per_point, 1e-6)))
                        if backend.name != "serial":  # enough tasks to keep every worker busy to the end
                            size = min(size, max(1, math.ceil(len(pending) / (4 * w))))
                    else:
                        size = chunk
                    size = min(size, len(pending)) if pending else size
                    report.chunk = size
                    eta = len(pending) * per_point / w
                    print(
                        f"sweep: {len(points)} points, {report.resumed} already done; calibration "
                        f"{1e3 * per_point:.1f} ms/point (first {report.first_point_seconds:.2f} s incl. loading kernels); "
                        f"{len(pending)} to go on {backend.name} x {w} in chunks of {size}: "
                        f"ETA {format_duration(eta)}",
                        file=stream,
                    )
                    if backend.name != "serial" and pending:
                        report.roundtrip_seconds = backend.roundtrip()
                    bar = Progress(len(points), done=len(points) - len(pending), stream=stream, enabled=progress,
                                   seconds_per_unit=per_point / w)
                    chunks = _chunks(pending, size)
                    t_par = time.perf_counter()
                    for res in backend.run(chunks, args):
                        rf.append(res["lines"])
                        report.computed += res["n"]
                        report.errors += res["errors"]
                        report.untrusted += res.get("untrusted", 0)
                        report.tasks += 1
                        report.compute_seconds += res["compute_seconds"]
                        report.cpu_seconds += res["cpu_seconds"]
                        if res["first_point_seconds"] is not None and backend.name != "serial":
                            report.worker_first_point_seconds.append(res["first_point_seconds"])
                        bar.update(res["n"])
                    bar.close()
                    par_wall = time.perf_counter() - t_par
                else:
                    par_wall = 0.0
                # all points done: one atomic rewrite in grid order
                rows, _ = rf.load()
                if len(rows) != len(points):  # pragma: no cover - would be a bug
                    raise SweepError(f"{journal}: {len(rows)} rows for {len(points)} points")
                bodies = [reindex(rows[p.point_id], p.index) for p in points]
                if parquet:
                    write_parquet([b.rsplit(",", 1)[0] for b in bodies], out)
                    journal.unlink()
                else:
                    rf._atomic_write(HEADER + "".join(bodies))
            except KeyboardInterrupt:
                report.interrupted = True
                if bar is not None:
                    bar.close()
                print(
                    f"\nsweep: interrupted; {report.resumed + report.computed} of {len(points)} rows are saved in "
                    f"{journal}: rerun with --resume to finish",
                    file=stream,
                )
                raise
    finally:
        if backend is not None:
            backend.close()
    report.wall_seconds = time.perf_counter() - t_start
    report.parallel_seconds = par_wall
    return report
