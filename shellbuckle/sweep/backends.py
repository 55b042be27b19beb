"""Where a sweep's points are computed: compute_chunk (one chunk of points, in any process), the worker
lifecycle (die with the parent, never hold the lock), and the backends SerialBackend, ProcessBackend and DaskBackend."""

from __future__ import annotations

import os
import statistics
import sys
import time

from shellbuckle import errors, logs, validity
from shellbuckle.rg.flow import Accuracy
from shellbuckle.sweep.journal import LOCK_FDS
from shellbuckle.sweep.rows import render_row
from shellbuckle.sweep.spec import SweepError

_FRESH = {"first_point_seconds": None}


def compute_chunk(points: list, spec_cells: tuple, accuracy_kwargs: dict, barrier_model: str,
                  model: str | None = None, model_params: dict | None = None) -> dict:
    """Compute a chunk of points; returns sealed lines and timings.  Runs in worker processes.

    A point whose pc_record raises (bad input, a criterion not importable yet, a
    failed root search) gets its error as status; the others are not affected.
    """
    from shellbuckle.api import pc_record

    accuracy = Accuracy(**accuracy_kwargs)
    lines, n_errors, untrusted, first = [], 0, 0, None
    t_chunk, cpu_chunk = time.perf_counter(), time.process_time()
    for p in points:
        t0 = time.perf_counter()
        try:
            rec = pc_record(
                p.criterion,
                p.tbar,
                p.gamma,
                nu=p.nu,
                ln_time_ratio=p.ln_time_ratio,
                accuracy=accuracy,
                barrier_model=barrier_model,
                model=model,
                model_params=model_params,
            )
            status = validity.status_of(rec)  # "ok" only for a trusted answer (converged, inside validity)
            untrusted += status != "ok"
        except Exception as exc:  # noqa: BLE001 - any failure of one point is that point's status
            rec, status = None, f"{type(exc).__name__}: {exc}"
            n_errors += 1
        if _FRESH["first_point_seconds"] is None:
            first = _FRESH["first_point_seconds"] = time.perf_counter() - t0
        lines.append(render_row(p, spec_cells, rec, status))
    return {
        "lines": lines,
        "n": len(points),
        "errors": n_errors,
        "untrusted": untrusted,
        "compute_seconds": time.perf_counter() - t_chunk,
        "cpu_seconds": time.process_time() - cpu_chunk,  # < compute_seconds when other processes share the core
        "first_point_seconds": first,  # set only by a process's first chunk: includes loading kernels
        "pid": os.getpid(),
    }


def _noop(i):
    return i


def _set_pdeathsig() -> bool:
    """Linux: have the kernel SIGKILL this process when its parent dies (prctl PR_SET_PDEATHSIG)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # pragma: no cover
        return False


def _watch_parent(parent_pid: int, period: float = 0.5) -> None:
    """Everywhere: a daemon thread that ends this process once the parent is gone (re-parented)."""
    import threading

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(period)

    threading.Thread(target=watch, name="shellbuckle-parent-watchdog", daemon=True).start()


def _worker_init(parent_pid: int, lock_fds: tuple) -> None:
    """Initializer of every pool worker: die with the parent, never hold the sweep's lock file open."""
    for fd in lock_fds:  # inherited by fork; the lock (lockf) is the parent's, but close the copy anyway
        try:
            os.close(fd)
        except OSError:
            pass
    _set_pdeathsig()
    if os.getppid() != parent_pid:  # the parent died before this worker got here
        os._exit(1)
    _watch_parent(parent_pid)


def _chunks(points: list, size: int) -> list:
    return [points[i : i + size] for i in range(0, len(points), size)]


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        return os.cpu_count() or 1


class SerialBackend:
    name = "serial"

    def __init__(self):
        self.workers = 1

    def run(self, chunks, args, fn=compute_chunk):
        for c in chunks:
            yield fn(c, *args)

    def roundtrip(self) -> float:
        return 0.0

    def close(self):
        pass


def default_start_method() -> str:
    """fork where it is safe and cheap (Linux): workers inherit the kernels this process loaded.

    Otherwise (other threads running, macOS, Windows) a spawned worker imports
    numpy/scipy/numba and loads the compiled kernels from numba's on-disk cache
    (~1 s, against ~13 s to compile them).
    SHELLBUCKLE_SWEEP_START=spawn|forkserver|fork overrides.
    """
    import multiprocessing
    import threading

    env = os.environ.get("SHELLBUCKLE_SWEEP_START")
    if env:
        return env
    # forking a process that runs other threads (a Dask client, a notebook) can deadlock the child
    safe = threading.active_count() == 1 and sys.platform.startswith("linux")
    return "fork" if safe and "fork" in multiprocessing.get_all_start_methods() else "spawn"


def _stderr_line(text: str) -> None:
    sys.stderr.write(text + "\n")


class ProcessBackend:
    """A ProcessPoolExecutor over chunks of points."""

    name = "processes"
    max_restarts = 2

    def __init__(self, workers: int, start_method: str | None = None, log=None):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers
        self.log = log if log is not None else _stderr_line  # a restarted pool is reported here
        self._ctx = multiprocessing.get_context(start_method or default_start_method())
        self._make = lambda: ProcessPoolExecutor(
            max_workers=workers, mp_context=self._ctx, initializer=_worker_init,
            initargs=(os.getpid(), tuple(LOCK_FDS)),
        )
        self.pool = self._make()

    def roundtrip(self) -> float:
        # start every worker, then time no-op tasks one at a time
        list(self.pool.map(_noop, range(2 * self.workers)))
        times = []
        for i in range(8):
            t0 = time.perf_counter()
            self.pool.submit(_noop, i).result()
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    def run(self, chunks, args, fn=compute_chunk):
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        remaining = dict(enumerate(chunks))
        restarts = 0
        while remaining:
            futures = {self.pool.submit(fn, c, *args): i for i, c in remaining.items()}
            try:
                for f in as_completed(futures):
                    res = f.result()
                    del remaining[futures[f]]
                    yield res
            except BrokenProcessPool as exc:
                restarts += 1
                self.pool.shutdown(wait=False, cancel_futures=True)
                if restarts > self.max_restarts:
                    raise SweepError(
                        f"worker processes died {restarts} times ({exc}); the finished rows are saved, "
                        "rerun with --resume"
                    ) from None
                self.log(f"sweep: a worker process died; restarting the pool, {len(remaining)} chunks to go")
                self.pool = self._make()
            finally:
                for f in futures:
                    f.cancel()

    def close(self):
        self.pool.shutdown(wait=False, cancel_futures=True)


class DaskBackend:
    """A dask.distributed cluster: a scheduler address, a Cluster object or a Client."""

    name = "dask"

    def __init__(self, scheduler):
        try:
            from distributed import Client
        except ImportError:
            raise SweepError(
                "--scheduler needs dask.distributed, which is not installed: "
                "`pip install 'shellbuckle[dask]'` (or run without --scheduler on this machine)"
            ) from None
        self._own = not isinstance(scheduler, Client)
        if self._own:
            logs.quiet_library_logging()  # a lost scheduler: one line from the boundary, not Dask's tracebacks
        self.client = Client(scheduler) if self._own else scheduler
        self.workers = max(1, sum(self.client.nthreads().values()))

    def roundtrip(self) -> float:
        self.client.gather(self.client.map(_noop, range(2 * self.workers), pure=False))
        times = []
        for i in range(8):
            t0 = time.perf_counter()
            self.client.submit(_noop, i, pure=False).result()
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    def run(self, chunks, args, fn=compute_chunk):
        from distributed import as_completed

        futures = self.client.map(fn, chunks, *[[a] * len(chunks) for a in args], pure=False, retries=2)
        try:
            for f in as_completed(futures):
                res = f.result()
                f.release()
                yield res
        except Exception as exc:
            if not errors._is_dask_failure(exc) and not isinstance(exc, OSError):
                raise
            raise SweepError(
                f"the Dask cluster failed ({type(exc).__name__}: {exc}); the finished rows are saved: "
                "check the scheduler, then rerun with --resume"
            ) from None
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    def close(self):
        if self._own:
            self._own = False  # once
            self.client.close()
