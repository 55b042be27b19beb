"""The sweep bench (`shellbuckle bench sweep`): points per second on one core, all cores, a Dask LocalCluster.

    shellbuckle bench sweep [--tbar-num 16 --gamma-num 12] [--criterion kn] [--default-accuracy]
                            [--compile-check] [--prange] [--workers N]

All backends run the same grid through ``run_sweep`` (calibration, writing and
fsync of the rows included) and must agree row for row.  Printed side by side:
points/s, speed-up against one core, tasks, compute and overhead per task, the
no-op round trip of the backend, and the time of the first point in a fresh
(spawned) worker, which loads the numba kernels from the on-disk cache.

--compile-check also times the first point in a process with an empty numba
cache (what every worker would pay without the cache).  --prange compares numba
threads (``prange`` over a batch of flows, 1 and all threads) with processes on
the same flows: points themselves cannot run under prange, because their root
finding (scipy's brentq) is Python.
"""

from __future__ import annotations

import csv
import io
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shellbuckle import sweep
from shellbuckle.rg.flow import Accuracy

_STALL_DS = Accuracy().stall_ds  # the flows below use the default stall guard

_FIRST_POINT = (
    "import time; t = time.perf_counter(); from shellbuckle.api import pc_record; from shellbuckle.rg.flow import Accuracy;"
    "pc_record('kn', 1.0, 1e8, accuracy=Accuracy(rtol=1e-8, atol=1e-10)); print(time.perf_counter() - t)"
)


def _rows(path):
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k not in sweep.VOLATILE_COLUMNS} for r in csv.DictReader(fh)]


def first_point_seconds(empty_cache: bool) -> float:
    """Import + first point in a new interpreter, with numba's cache as it is or empty (compiling)."""
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    with tempfile.TemporaryDirectory() as d:
        if empty_cache:
            env["NUMBA_CACHE_DIR"] = d
        out = subprocess.run([sys.executable, "-c", _FIRST_POINT], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def prange_vs_processes(n_flows: int = 400, workers: int = 2) -> list[tuple[str, float]]:
    """Flows per second: numba prange on 1 and `workers` threads against a process pool on the same flows."""
    import numba
    import numpy as np

    from generated import rg_flow as g
    from shellbuckle.rg.flow import boundary_x, cutoff_x

    rng = np.random.default_rng(0)
    tbar = 10 ** rng.uniform(-1, 2, n_flows)
    p = rng.uniform(0.3, 1.0, n_flows)
    s0 = np.array([-math.log(cutoff_x(t)) for t in tbar])
    s_end = -math.log(boundary_x(1e8))

    @numba.njit(parallel=True)
    def batch(s0, s_end, p, tbar, out):
        traj = np.zeros((0, 5))
        for i in numba.prange(s0.size):
            r = g.integrate(s0[i], s_end, 1.0, p[i], 1.0, tbar[i], 1e-8, 1e-10, 200000, -np.inf, -0.05, -np.inf, _STALL_DS, traj)
            out[i] = r[g.OUT_MIN_H]

    res = np.empty(n_flows)
    t0 = time.perf_counter()
    batch(s0[:2], s_end, p[:2], tbar[:2], res[:2])
    compile_s = time.perf_counter() - t0
    rows = [("numba prange compile (not cached)", compile_s)]
    for nt in (1, workers):
        numba.set_num_threads(nt)
        t0 = time.perf_counter()
        batch(s0, s_end, p, tbar, res)
        rows.append((f"prange, {nt} thread(s): flows/s", n_flows / (time.perf_counter() - t0)))
    ref = res.copy()
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    parts = np.array_split(np.arange(n_flows), 4 * workers)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as ex:
        list(ex.map(_flows, [(s0[:1], s_end, p[:1], tbar[:1])] * workers))  # start the workers
        t0 = time.perf_counter()
        got = np.concatenate(list(ex.map(_flows, [(s0[i], s_end, p[i], tbar[i]) for i in parts])))
        rows.append((f"processes x {workers}: flows/s", n_flows / (time.perf_counter() - t0)))
    if not np.array_equal(got, ref):
        rows.append(("WARNING: prange and process results differ", float(np.max(np.abs(got - ref)))))
    return rows


def _flows(args):
    import numpy as np

    from generated import rg_flow as g

    s0, s_end, p, tbar = args
    traj = np.zeros((0, 5))
    return np.array(
        [
            g.integrate(a, s_end, 1.0, b, 1.0, t, 1e-8, 1e-10, 200000, -np.inf, -0.05, -np.inf, _STALL_DS, traj)[g.OUT_MIN_H]
            for a, b, t in zip(s0, p, tbar)
        ]
    )


def bench_spec(tbar_num: int = 16, gamma_num: int = 12, criterion: str = "kn", default_accuracy: bool = False) -> dict:
    """The sweep of the bench: tbar_num x gamma_num points of one criterion, rtol 1e-8 (or the default accuracy)."""
    return {
        "axes": {
            "criterion": criterion,
            "tbar": {"start": 0.1, "stop": 100.0, "num": tbar_num, "log": True},
            "gamma": {"start": 1e4, "stop": 1e10, "num": gamma_num, "log": True},
        },
        "accuracy": {} if default_accuracy else {"rtol": 1e-8, "atol": 1e-10},
    }


def run_backends(spec: dict, workers: int, note=lambda line: None) -> dict:
    """Run ``spec`` on every backend (serial, processes by fork and spawn, Dask LocalCluster when installed).

    Returns {"results": [(name, SweepReport)], "mismatches": [names whose rows differ from the serial ones]};
    ``note(line)`` receives one line per backend as it finishes, and the LocalCluster remarks."""
    # load the kernels in this process first, as a long sweep would have done after its first point
    warm = sweep.load_spec(spec).points()[0]
    from shellbuckle.api import pc_record
    from shellbuckle.rg.flow import Accuracy

    pc_record(warm.criterion, warm.tbar, warm.gamma, accuracy=Accuracy(**spec["accuracy"]))

    results = []
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)

        def run(name, **kw):
            out = d / f"{len(results)}.csv"
            rep = sweep.run_sweep(spec, out, progress=False, stream=io.StringIO(), **kw)
            results.append((name, rep, out))
            note(f"  {name:<28s} {rep.points_per_second:8.1f} points/s")
            return rep

        run("serial (1 core)", workers=1)
        run(f"processes x {workers} (fork)", workers=workers)
        os.environ["SHELLBUCKLE_SWEEP_START"] = "spawn"
        try:
            run(f"processes x {workers} (spawn)", workers=workers)
        finally:
            del os.environ["SHELLBUCKLE_SWEEP_START"]
        try:
            from distributed import LocalCluster
        except ImportError:
            note("  (dask.distributed not installed: no LocalCluster row; pip install 'shellbuckle[dask]')")
        else:
            t0 = time.perf_counter()
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
                startup = time.perf_counter() - t0
                run(f"LocalCluster x {workers} (cold)", scheduler=cl.scheduler_address)
                run(f"LocalCluster x {workers} (warm)", scheduler=cl.scheduler_address)
                # one point per task: what the per-task scheduling cost does without chunking
                run(f"LocalCluster x {workers} chunk 1", scheduler=cl.scheduler_address, chunk=1)
            note(f"  (LocalCluster start-up {startup:.2f} s, not included; cold = workers load kernels in the run)")
        ref = _rows(results[0][2])
        mismatches = [name for name, _, out in results[1:] if _rows(out) != ref]
    return {"results": [(name, rep) for name, rep, _ in results], "mismatches": mismatches}

