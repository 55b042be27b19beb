"""A sweep's results as an ``xarray.Dataset``: ``shellbuckle.sweep.load(path)``.

    import shellbuckle as sb
    ds = sb.sweep.load("results.csv")          # or .parquet, .nc, or an unfinished journal
    ds.pc_ratio.sel(criterion="kn", nu=1/3, ln_time_ratio=1.0).plot(x="tbar", hue="gamma", xscale="log")

Dimensions are the five sweep axes in the order of the grid (criterion, tbar,
gamma, nu, ln_time_ratio), each with the values of the spec in the spec's order
(an axis of one value is a dimension of length 1; ``ds.squeeze()`` drops them).
Variables: the outputs of the record (pc_ratio, q_star_over_q_el, ...), numeric
keys of ``extra`` as ``extra.KEY``, and ``status`` ("ok", the error of a failed
point, or "missing" for a point of the grid without a row, e.g. in an unfinished
journal).  Where a point failed or is missing its numeric outputs are NaN.
Booleans (boundary, converged, non_interval, trusted) are stored as floats 1/0/NaN so that
a missing value stays visible.  The accuracy settings and the barrier model,
constant over a sweep, are attributes (``ds.attrs["accuracy.rtol"]``).

The CSV journal stays the crash-safe write path (docs/reference/sweeps.md); this module
only reads it (and Parquet, netCDF), and writes the other formats from it.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

from shellbuckle.rg.flow import Accuracy
from shellbuckle.sweep.journal import ResultsFile
from shellbuckle.sweep.rows import COLUMNS, INT_COLUMNS, STR_COLUMNS, typed_column
from shellbuckle.sweep.spec import AXES, SweepError, load_spec

DIMS = AXES  # criterion, tbar, gamma, nu, ln_time_ratio
MISSING = "missing"
_DESCRIPTION = {
    "pc_ratio": ("p_c(T)/p_c(0), p_c(0) = 4 sqrt(kappa Y)/R0^2", "1"),
    "q_star_over_q_el": ("q*/q_el, q_el = gamma^(1/4)/R0", "1"),
    "l_star_over_l_el": ("l*/l_el, l* = pi/q*, l_el = pi R0 gamma^(-1/4)", "1"),
    "l_star_over_R0": ("l*/R0", "1"),
    "boundary": ("q* sits at pi/R0 (1 = yes, 0 = no)", "1"),
    "non_interval": ("buckling pressures above p_c do not form an interval (1 = yes)", "1"),
    "converged": ("the root search converged (1 = yes)", "1"),
    "flows": ("flows integrated for this point", "1"),
    "nfev": ("right-hand-side evaluations", "1"),
    "seconds": ("wall time of the point", "s"),
    "status": ("'ok', the error of the point, or 'missing' (no row)", ""),
    "trusted": ("converged and inside the validity of its model (1 = yes; docs/reference/errors.md)", "1"),
    "flags": ("validity flags of the record (JSON list; docs/reference/errors.md)", ""),
}


def _require_xarray():
    try:
        import xarray  # noqa: F401
    except ImportError:
        raise SweepError(
            "shellbuckle.sweep.load needs xarray, which is not installed: pip install 'shellbuckle[data]'"
        ) from None


def read_rows(path) -> list[dict]:
    """The rows of a sweep output (CSV, its journal, Parquet or netCDF) as typed dicts, sorted by index."""
    path = Path(path)
    journal = path.with_name(path.name + ".journal.csv")
    if path.suffix in (".parquet", ".nc") and not path.exists() and journal.exists():
        path = journal  # an unfinished sweep: read what its journal holds
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such sweep output")
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        rows = pq.read_table(path).to_pylist()
    else:
        bodies, _ = ResultsFile(path).load()  # drops torn or corrupt lines, as --resume does
        names = COLUMNS[:-1]
        cells = [next(csv.reader([b])) for b in bodies.values()]
        cols = {n: typed_column(n, [r[j] for r in cells]) for j, n in enumerate(names)}
        rows = [{n: cols[n][i] for n in names} for i in range(len(cells))]
    return sorted(rows, key=lambda r: r["index"])


def _axis_values(rows, name):
    seen = {}
    for r in rows:  # rows are in grid order: first appearance = the spec's order
        seen.setdefault(r[name], None)
    return list(seen)


def _as_float(v):
    if v is None or v == "":
        return math.nan
    if isinstance(v, bool):
        return 1.0 if v else 0.0
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _attr(column: str, v):
    """An accuracy setting as an attribute of its Accuracy type (netCDF has no booleans: those become
    'True'/'False')."""
    if v is None:
        return ""
    name = column.split(".", 1)[1] if column.startswith("accuracy.") else None
    want = {f.name: type(f.default) for f in dataclasses.fields(Accuracy)}.get(name)
    if want is bool or isinstance(v, bool):
        return str(v in (True, "True", 1, 1.0))
    if want is int and isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def to_dataset(rows: list[dict], source: str = "", spec=None):
    """Rows of a sweep (read_rows) as an xarray.Dataset (see the module doc).

    spec (a SweepSpec, dict or TOML path): take the axes from it, so that the points
    of an unfinished sweep without any row still appear (status "missing").
    """
    _require_xarray()
    import numpy as np
    import xarray as xr

    if spec is not None:
        coords = {d: list(v) for d, v in load_spec(spec).axes.items()}
        for r in rows:
            for d in DIMS:
                if r[d] not in coords[d]:
                    raise SweepError(f"{source}: row {r['index']} has {d} = {r[d]!r}, not a value of the spec's axis")
    elif not rows:
        raise SweepError(f"{source or 'sweep'}: no rows to load (pass spec= to see the grid of an unfinished sweep)")
    else:
        coords = {d: _axis_values(rows, d) for d in DIMS}
    pos = {d: {v: i for i, v in enumerate(coords[d])} for d in DIMS}
    shape = tuple(len(coords[d]) for d in DIMS)
    where = [tuple(pos[d][r[d]] for d in DIMS) for r in rows]

    attrs = {"source": str(source), "dims": ", ".join(DIMS)}
    constant = [c for c in COLUMNS if c.startswith("accuracy.")] + ["barrier_model"]
    varying_inputs = []
    for c in constant:
        vals = {r.get(c) for r in rows}
        if not vals:
            continue
        if len(vals) == 1:
            attrs[c] = _attr(c, vals.pop())
        else:
            varying_inputs.append(c)

    skip = set(DIMS) | {"index", "row_crc"} | (set(constant) - set(varying_inputs))
    data = {}
    ok = np.zeros(shape, dtype=bool)
    for w, r in zip(where, rows):
        ok[w] = r["status"] == "ok"
    for c in COLUMNS:
        if c in skip:
            continue
        if c in STR_COLUMNS:
            arr = np.full(shape, MISSING if c == "status" else "", dtype=object)
            for w, r in zip(where, rows):
                v = r.get(c)
                arr[w] = "" if v is None else str(v)
            data[c] = (DIMS, arr.astype(str))
        else:
            arr = np.full(shape, math.nan)
            for w, r in zip(where, rows):
                arr[w] = _as_float(r.get(c))
            if c not in INT_COLUMNS and c not in ("seconds",):
                arr[~ok] = math.nan  # a failed point has no outputs, only its status
            data[c] = (DIMS, arr)
    # numeric keys of the record that have no column of their own (activation criteria, ...)
    extras = [json.loads(r["extra"]) if r.get("extra") else {} for r in rows]
    keys = sorted({k for e in extras for k in e})
    for k in keys:
        vals = [e.get(k) for e in extras]
        if all(v is None or isinstance(v, (int, float)) for v in vals):
            arr = np.full(shape, math.nan)
            for w, v in zip(where, vals):
                arr[w] = _as_float(v)
            data[f"extra.{k}"] = (DIMS, arr)
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    for name, (long_name, units) in _DESCRIPTION.items():
        if name in ds:
            ds[name].attrs.update(long_name=long_name, units=units)
    for d, text in (("tbar", "Tbar = kB T sqrt(gamma)/kappa"), ("gamma", "gamma = Y R0^2/kappa"),
                    ("nu", "Poisson ratio"), ("ln_time_ratio", "ln(t_exp/tau)"), ("criterion", "criterion")):
        ds[d].attrs["long_name"] = text
    ds.attrs["points"] = int(np.prod(shape))
    ds.attrs["points_ok"] = int(ok.sum())
    ds.attrs["points_missing"] = int(np.prod(shape)) - len(rows)
    return ds


def _first_line(path: Path) -> str:
    with open(path, "rb") as fh:
        return fh.readline().decode("utf-8", "replace")


def load(path, squeeze: bool = False, spec=None):
    """A sweep output (CSV, Parquet, netCDF, or the journal of an unfinished sweep) as an xarray.Dataset; a
    simulation sweep's CSV (``kind = "simulation"``) over its own axes (sweep/simulation.py, sim_dataset).

    squeeze=True drops the axes with a single value.  spec: the sweep's spec, for
    an unfinished sweep (without it the axes hold only the values some row has).
    """
    path = Path(path)
    _require_xarray()
    from shellbuckle.sweep import simulation

    if path.suffix == ".csv" and path.exists() and _first_line(path) == simulation.SIM_HEADER:
        ds = simulation.sim_dataset(simulation.read_sim_rows(path), source=str(path))  # a simulation sweep
        return ds.squeeze() if squeeze else ds
    if path.suffix == ".nc" and path.exists():
        import xarray as xr

        ds = xr.load_dataset(path)
    else:
        ds = to_dataset(read_rows(path), source=str(path), spec=spec)
    return ds.squeeze() if squeeze else ds


__all__ = ["DIMS", "MISSING", "load", "read_rows", "to_dataset"]
