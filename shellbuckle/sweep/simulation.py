"""Simulation sweeps (``kind = "simulation"``): collapse ramps over gamma, meshes, Tbar, ramp rates and seeds.

One point is one pressure ramp of the thermal sampler (shellbuckle.simulate.grid.ramp_point), so a simulation
study runs on the sweep engine: the same CRC-sealed journal, the same ``--resume`` after any kill, the same
process pool and ``--scheduler`` (Dask) path.  The spec (docs/reference/sweeps.md, "Simulation sweeps"):

    kind = "simulation"
    title = "..."
    model = "tension"                 # optional (shellbuckle.models); [model_params] as for any sweep
    [axes]                            # all five; a value, a list or a range {start, stop, num, log}
    gamma = [1e5]
    n_vertices = [7292, 10242]        # about this many vertices (icosphere)
    tbar = [1.0, 10.0, 100.0]
    rate = [5e-4]                     # d(p/p_c)/dt, p_c = p_c(0) (the paper's) or p_c(model)
    seed = {start = 1, stop = 4, num = 4}
    [simulation]                      # settings of every point (SETTINGS: defaults and ranges)
    p_start = "auto"                  # or p/p_c; "auto": grid.default_p_start(tbar)
    mass_scaled = true                # mass 642/V per coordinate, dt and the equilibration scaled with it

The grid runs gamma slowest, then n_vertices, tbar, rate, seed (a worker keeps one mesh's system and its mesh
threshold cached from point to point).  A point's id is grid.point_id of its ramp spec: the research journals'
id of the same ramp.  Rows (SIM_COLUMNS) hold the point's inputs, the ramp's result, the validity flags
(under_resolved, no_answer, collapsed) and a status ("ok" only for a trusted collapse pressure).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field

from shellbuckle import params, validity
from shellbuckle.errors import InputError
from shellbuckle.simulate import ranges as _ranges  # noqa: F401  (registers the sim_* ranges)
from shellbuckle.sweep.rows import _plain, cell, encode, seal
from shellbuckle.sweep.spec import SpecError, SweepSpec

KIND = "simulation"
SIM_AXES = ("gamma", "n_vertices", "tbar", "rate", "seed")
_AXIS_RANGES = {"gamma": "sim_gamma", "n_vertices": "sim_vertices", "tbar": "tbar", "rate": "p_rate", "seed": "seed"}
TOP_KEYS = ("kind", "title", "axes", "simulation", "model", "model_params")
# name: (default, table range or kind); "auto" p_start is the studies' rule (grid.default_p_start)
SETTINGS = {
    "p_start": ("auto", "p_ratio"),
    "span": (1.6, "span"),  # the ramp runs at most span / rate time units (span p_c of pressure)
    "equilibration_steps": (2000, "equilibration_steps"),
    "dt": (None, "sim_dt"),  # None: grid.DT
    "friction": (None, "friction"),  # None: grid.FRICTION
    "mass_scaled": (False, bool),
    "drop": (0.05, "drop"),
    "mesh_pc0": (True, bool),
    "nu": (1.0 / 3.0, "sim_nu"),
}
_LOCAL_RANGES = {"span": (0.0, 20.0), "drop": (0.0, 0.5)}

INPUT_COLUMNS = ("point_id", "index") + SIM_AXES + (
    "nu", "p_start", "max_steps", "dt", "friction", "mass", "equilibration_steps", "drop", "mesh_pc0", "model",
    "model_params")
RECORD_COLUMNS = (
    "p_ratio", "p_ratio_mesh", "p_ratio_model", "p_onset_ratio", "p_onset_ratio_mesh", "p_collapse",
    "pc0_mesh_ratio", "pc_model_mesh_ratio", "classical_pc_ratio", "steps", "V_eq_start", "V_std_start", "crumpled",
    "note", "mesh_vertices", "mean_edge", "edges_per_l_el", "resolved", "kernel_hash", "model_kernel_hash",
    "converged", "flags", "trusted", "seconds", "cpu_seconds")
SIM_COLUMNS = INPUT_COLUMNS + ("status",) + RECORD_COLUMNS + ("extra", "row_crc")
SIM_HEADER = ",".join(SIM_COLUMNS) + "\n"
VOLATILE_SIM_COLUMNS = ("seconds", "cpu_seconds", "row_crc")  # differ between two runs of one point
_ALREADY_INPUTS = {"tbar", "seed", "rate"}  # the ramp's own copies (its rate is in p_c(0) per time): not repeated


@dataclass(frozen=True)
class SimPoint:
    """One ramp of the grid: its index, id, axis values and the ramp spec handed to grid.ramp_point."""

    index: int
    point_id: str
    values: tuple  # in SIM_AXES order
    ramp: dict = field(hash=False, compare=False)


def _setting(name: str, value):
    default, kind = SETTINGS[name]
    where = f"simulation.{name}"
    if kind is bool:
        if not isinstance(value, bool):
            raise SpecError(f"{where} = {value!r}: must be true or false")
        return value
    if name == "p_start" and value == "auto":
        return value
    if name in _LOCAL_RANGES:
        lo, hi = _LOCAL_RANGES[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo < value <= hi:
            raise SpecError(f"{where} = {value!r}: must be a number in ({lo:g}, {hi:g}]")
        return float(value)
    try:
        return params.check(kind, value, where)
    except InputError as exc:
        extra = " or \"auto\"" if name == "p_start" else ""
        raise SpecError(f"{exc}{extra}") from None


def _axis(name: str, value) -> tuple:
    from shellbuckle.sweep.spec import MAX_GRID_POINTS, _no_duplicates

    where = f"axes.{name}"
    if not (isinstance(value, (dict, list)) or (isinstance(value, (int, float)) and not isinstance(value, bool))):
        raise SpecError(f"{where} = {value!r}: must be a number, a list, or a table {{start, stop, num, log}}")
    vals = params.range_values(where, value, error=SpecError, max_points=MAX_GRID_POINTS)
    out = []
    for v in vals:
        try:
            out.append(params.check(_AXIS_RANGES[name], v, where))
        except InputError as exc:
            raise SpecError(str(exc)) from None
        if name == "rate" and not out[-1] > 0.0:
            raise SpecError(f"{where} = {v!r}: a ramp needs a rate > 0 (p/p_c per time unit)")
    return _no_duplicates(name, tuple(out))


@dataclass
class SimulationSpec:
    """A validated simulation sweep: axes (SIM_AXES, each a tuple), settings (SETTINGS), model."""

    axes: dict
    settings: dict
    title: str = ""
    model: str | None = None
    model_params: dict = field(default_factory=dict)
    kind: str = KIND
    header: str = SIM_HEADER

    @classmethod
    def from_dict(cls, d: dict) -> SimulationSpec:
        from shellbuckle.sweep.spec import MAX_SPEC_DEPTH, _nesting_exceeds

        if not isinstance(d, dict) or _nesting_exceeds(d, MAX_SPEC_DEPTH):
            raise SpecError("spec: must be a table, nested at most a few levels deep (docs/reference/sweeps.md)")
        unknown = sorted(set(d) - set(TOP_KEYS))
        if unknown:
            raise SpecError(f"spec: unknown key(s) {', '.join(unknown)} of a simulation sweep; valid keys: "
                            f"{', '.join(TOP_KEYS)}")
        axes_in = d.get("axes")
        if not isinstance(axes_in, dict):
            raise SpecError(f"spec: the table [axes] is required (a simulation sweep's axes: {', '.join(SIM_AXES)})")
        unknown = sorted(set(axes_in) - set(SIM_AXES))
        missing = [k for k in SIM_AXES if k not in axes_in]
        if unknown or missing:
            raise SpecError(f"axes: {'unknown key(s) ' + ', '.join(unknown) + '; ' if unknown else ''}"
                            f"{'missing ' + ', '.join(missing) + '; ' if missing else ''}"
                            f"a simulation sweep has the axes {', '.join(SIM_AXES)}")
        axes = {k: _axis(k, axes_in[k]) for k in SIM_AXES}
        size = math.prod(len(v) for v in axes.values())
        from shellbuckle.sweep.spec import MAX_GRID_POINTS

        if size > MAX_GRID_POINTS:
            raise SpecError(f"axes: the grid has {size:,} points, more than the limit of {MAX_GRID_POINTS:,.0f}")
        s_in = d.get("simulation", {})
        if not isinstance(s_in, dict):
            raise SpecError(f"simulation = {s_in!r}: must be a table of settings ({', '.join(SETTINGS)})")
        unknown = sorted(set(s_in) - set(SETTINGS))
        if unknown:
            raise SpecError(f"simulation: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(SETTINGS)}")
        settings = {k: _setting(k, s_in[k]) if k in s_in else SETTINGS[k][0] for k in SETTINGS}
        title = d.get("title", "")
        if not isinstance(title, str):
            raise SpecError(f"title = {title!r}: must be a string")
        from shellbuckle.models import checked

        try:
            model, mparams = checked(d.get("model"), d.get("model_params", {}))
        except ValueError as exc:
            raise SpecError(str(exc)) from None
        return cls(axes=axes, settings=settings, title=title, model=model, model_params=mparams)

    def ramp_spec(self, gamma, n_vertices, tbar, rate, seed) -> dict:
        """The grid.ramp_point spec of one point (every setting explicit: its id covers what sets the result)."""
        from shellbuckle.simulate.grid import DT, FRICTION, default_p_start, mass_scaled

        s = self.settings
        dt = DT if s["dt"] is None else s["dt"]
        eq, mass = s["equilibration_steps"], 1.0
        if s["mass_scaled"]:
            ms = mass_scaled(n_vertices, dt=dt, equilibration_steps=eq)
            mass, dt, eq = ms["mass"], ms["dt"], ms["equilibration_steps"]
        p_start = default_p_start(tbar) if s["p_start"] == "auto" else s["p_start"]
        spec = {"kind": "ramps", "gamma": gamma, "n_vertices": n_vertices, "tbar": tbar, "rate": rate,
                "p_start": p_start, "seed": seed, "max_steps": int(s["span"] / rate / dt), "onset": True,
                "dt": dt, "friction": FRICTION if s["friction"] is None else s["friction"], "mass": mass,
                "equilibration_steps": eq, "drop": s["drop"], "mesh_pc0": s["mesh_pc0"], "nu": s["nu"]}
        if self.model is not None:
            spec.update(model=self.model, model_params=dict(sorted(self.model_params.items())))
        return spec

    def points(self) -> list[SimPoint]:
        """The grid in a fixed order: gamma slowest, then n_vertices, tbar, rate, seed."""
        import itertools

        from shellbuckle.simulate.grid import point_id

        out = []
        for i, vals in enumerate(itertools.product(*(self.axes[k] for k in SIM_AXES))):
            ramp = self.ramp_spec(*vals)
            out.append(SimPoint(i, point_id(ramp), vals, ramp))
        return out


def is_simulation(d) -> bool:
    return isinstance(d, dict) and d.get("kind") == KIND


def _from_dict(d):
    return SimulationSpec.from_dict(d) if is_simulation(d) else SweepSpec.from_dict(d)


def load_any(spec, overrides: dict | None = None):
    """A SweepSpec or, for ``kind = "simulation"``, a SimulationSpec: from a TOML path, a dict or a spec.

    overrides: top-level keys that replace the file's or dict's (the command line's --model/--set: model,
    model_params); not with a spec object."""
    if isinstance(spec, (SweepSpec, SimulationSpec)):
        if overrides:
            raise TypeError("overrides apply to a TOML path or a dict, not to a validated spec")
        return spec
    if isinstance(spec, dict):
        return _from_dict({**spec, **(overrides or {})})
    return SweepSpec.from_toml(spec, from_dict=lambda d: _from_dict({**d, **(overrides or {})}))


def _record(out: dict) -> dict:
    """The ramp's result through the validity contract: no collapse is no_answer, a crumpled mesh collapsed."""
    from shellbuckle.simulate import checks

    rec = dict(out)
    flags = [] if out.get("p_collapse") is not None or out.get("crumpled") else ["no_answer"]
    rec.update(flags=flags, converged=True)
    return checks.record(rec)


def render_sim_row(point: SimPoint, rec: dict | None, status: str, seconds: float, cpu: float) -> str:
    """One sealed output line of a simulation sweep."""
    r = point.ramp
    cells = {"point_id": point.point_id, "index": str(point.index), "status": " ".join(status.split())}
    for k in INPUT_COLUMNS[2:]:
        cells[k] = cell(r.get(k, "paper" if k == "model" else None))
    extra = {}
    for k, v in (rec or {}).items():
        key = "mesh_vertices" if k == "n_vertices" else k
        if key in RECORD_COLUMNS:
            cells[key] = cell(v)
        elif k not in _ALREADY_INPUTS and k not in INPUT_COLUMNS:
            extra[k] = _plain(v)
    if rec is not None:
        extra["rate_over_pc0"] = _plain(rec.get("rate"))
    cells["seconds"], cells["cpu_seconds"] = cell(seconds), cell(cpu)
    cells["extra"] = json.dumps(extra, sort_keys=True) if extra else ""
    return seal(encode([cells.get(c, "") for c in SIM_COLUMNS[:-1]]))


_FRESH = {"first_point_seconds": None}


def compute_sim_chunk(points: list) -> dict:
    """Compute a chunk of ramps (in any process); the shape of backends.compute_chunk's answer."""
    from shellbuckle.simulate.grid import ramp_point

    lines, n_errors, untrusted, first = [], 0, 0, None
    t_chunk, cpu_chunk = time.perf_counter(), time.process_time()
    for p in points:
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            rec = _record(ramp_point(p.ramp))
            status = validity.status_of(rec)
            untrusted += status != "ok"
        except Exception as exc:  # noqa: BLE001 - a failed ramp is that point's status
            rec, status = None, f"{type(exc).__name__}: {exc}"
            n_errors += 1
        dt = time.perf_counter() - t0
        if _FRESH["first_point_seconds"] is None:  # a process's first point: loads the kernels, the mesh threshold
            first = _FRESH["first_point_seconds"] = dt
        lines.append(render_sim_row(p, rec, status, dt, time.process_time() - c0))
    return {"lines": lines, "n": len(points), "errors": n_errors, "untrusted": untrusted,
            "compute_seconds": time.perf_counter() - t_chunk, "cpu_seconds": time.process_time() - cpu_chunk,
            "first_point_seconds": first, "pid": os.getpid()}


_INT = {"index", "n_vertices", "seed", "max_steps", "equilibration_steps", "steps", "mesh_vertices"}
_BOOL = {"mesh_pc0", "crumpled", "resolved", "converged", "trusted"}
_STR = {"point_id", "status", "note", "kernel_hash", "model_kernel_hash", "flags", "model", "model_params", "extra",
        "row_crc"}


def _typed(name: str, text: str):
    if text == "" and name not in _STR:
        return None
    if name in _STR:
        return text
    if name in _BOOL:
        return text == "True"
    return int(text) if name in _INT else float(text)


def read_sim_rows(path) -> list[dict]:
    """The rows of a simulation sweep's CSV (finished or a journal; torn lines dropped) as typed dicts, by index."""
    import csv

    from shellbuckle.sweep.journal import ResultsFile

    bodies, _ = ResultsFile(path, SIM_HEADER).load()
    rows = [dict(zip(SIM_COLUMNS[:-1], next(csv.reader([b])))) for b in bodies.values()]
    return sorted(({k: _typed(k, v) for k, v in r.items()} for r in rows), key=lambda r: r["index"])


def sim_dataset(rows: list[dict], source: str = ""):
    """Rows of a simulation sweep as an xarray.Dataset over the axes SIM_AXES (values in grid order): every
    numeric column a variable, NaN where the row is missing or its status is not "ok" (as sweep.load)."""
    import numpy as np
    import xarray as xr

    coords = {d: list(dict.fromkeys(r[d] for r in rows)) for d in SIM_AXES}
    pos = {d: {v: i for i, v in enumerate(coords[d])} for d in SIM_AXES}
    shape = tuple(len(coords[d]) for d in SIM_AXES)
    where = [tuple(pos[d][r[d]] for d in SIM_AXES) for r in rows]
    data = {}
    status = np.full(shape, "missing", dtype=object)
    for w, r in zip(where, rows):
        status[w] = r["status"]
    data["status"] = (SIM_AXES, status.astype(str))
    for c in SIM_COLUMNS:
        if c in SIM_AXES or c in _STR or c == "index":
            continue
        arr = np.full(shape, math.nan)
        for w, r in zip(where, rows):
            v = r.get(c)
            arr[w] = math.nan if v is None or (r["status"] != "ok" and c in RECORD_COLUMNS and c not in
                                                ("seconds", "cpu_seconds", "steps")) else float(v)
        data[c] = (SIM_AXES, arr)
    return xr.Dataset(data, coords=coords, attrs={"source": str(source), "kind": KIND, "points": int(np.prod(shape)),
                                                  "points_ok": int((status == "ok").sum())})
