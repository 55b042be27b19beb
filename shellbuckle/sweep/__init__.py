"""Parameter sweeps of critical pressures over a grid, on all cores or a Dask cluster, with nothing lost.

    import shellbuckle as sb
    report = sb.sweep.run_sweep("SPEC.toml", "results.csv", resume=False, workers=None)
    ds = sb.sweep.load("results.csv")             # an xarray.Dataset (sweep/dataset.py)

(the command: `shellbuckle sweep SPEC.toml --out results.csv`, shellbuckle/cli/sweep.py)

The grid is the Cartesian product of the axes of a TOML spec (docs/reference/sweeps.md);
every point is one ``shellbuckle.api.pc_record`` call.  Each row of the output
carries the inputs, the accuracy setting, the flattened record, a status ("ok" or
the error of that point) and a stable point id (a hash of the inputs), and ends
with a CRC-32 of the row: rows are appended as whole lines with flush + fsync as
chunks complete, so a torn last line (a killed sweep) fails its CRC and is dropped
on ``--resume``, which recomputes only the points whose rows are missing.  When
all points are done the file is rewritten once, atomically, in grid order.

A spec with ``kind = "simulation"`` sweeps collapse ramps of the thermal sampler instead (seeds, ramp rates,
meshes, gamma and Tbar as axes; simulation.py): the same journal, resume and backends, its own columns.

Its parts: spec.py (SweepSpec, Point, load_spec, the errors), simulation.py (SimulationSpec, its rows),
rows.py (columns, cells, CRC-sealed rows), journal.py (ResultsFile, the lock, Parquet),
backends.py (compute_chunk, serial / processes / Dask), driver.py (run_sweep, SweepReport),
dataset.py (load: an xarray.Dataset).
"""

from __future__ import annotations

from shellbuckle.sweep.backends import compute_chunk, default_start_method
from shellbuckle.sweep.dataset import load
from shellbuckle.sweep.driver import SweepReport, run_sweep
from shellbuckle.sweep.journal import ResultsFile, parquet_bodies, write_parquet
from shellbuckle.sweep.rows import COLUMNS, HEADER, VOLATILE_COLUMNS, render_row
from shellbuckle.sweep.simulation import SIM_COLUMNS, VOLATILE_SIM_COLUMNS, SimulationSpec, load_any
from shellbuckle.sweep.spec import AXES, OutputMismatch, Point, SpecError, SweepError, SweepSpec, load_spec

__all__ = [
    "AXES",
    "COLUMNS",
    "HEADER",
    "VOLATILE_COLUMNS",
    "OutputMismatch",
    "SIM_COLUMNS",
    "SimulationSpec",
    "VOLATILE_SIM_COLUMNS",
    "Point",
    "ResultsFile",
    "SpecError",
    "SweepError",
    "SweepReport",
    "SweepSpec",
    "compute_chunk",
    "default_start_method",
    "load",
    "load_any",
    "load_spec",
    "parquet_bodies",
    "render_row",
    "run_sweep",
    "write_parquet",
]
