"""Grids of simulation points (collapse ramps, spectra) on worker processes, journaled for resume.

Every point is a dict of inputs with a stable id (hash of the inputs); its result is
appended as one JSON line (flush + fsync) to the journal, and ``resume`` skips the
ids already there.  One point is one independent simulation (embarrassingly parallel).

    PYTHONPATH=. python research/simulation_study.py ramps  --out docs/data/sim_ramps.jsonl [--workers 2]
    PYTHONPATH=. python research/simulation_study.py spectra --out docs/data/sim_spectra.jsonl
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

DT = 0.2  # BAOAB step (units R0 sqrt(m/Y) per unit vertex mass): omega_max dt ~ 0.5 on these meshes
FRICTION = 0.2  # near critical damping of the softest (l = 2) modes


def point_id(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


_SYSTEMS: dict = {}
_PC0: dict = {}
_HARM: dict = {}


def model_key(model=None, model_params=None) -> tuple | None:
    """The cache key of a model: None for the paper's (model None or "paper": its keys and calls stay as they
    were), else (name, folder, sorted resolved parameters); InputError for an unknown model or parameter."""
    if model is None and not model_params:
        return None
    from shellbuckle.models import load

    m = load(model)
    if m.name == "paper" and not model_params:
        return None
    return (m.name, str(m.folder), tuple(sorted(m.resolve(model_params).items())))


def _system(gamma, n_vertices, nu=1.0 / 3.0, model=None, model_params=None):
    """shell_system once per process and (gamma, V, nu) and model (model_key): the paper's as it was."""
    from shellbuckle.simulate.model import shell_system

    mk = model_key(model, model_params)
    key = (gamma, n_vertices, nu) if mk is None else (gamma, n_vertices, nu, mk)
    if key not in _SYSTEMS:
        _SYSTEMS[key] = (shell_system(gamma, nu, "ico", n_vertices) if mk is None else
                         shell_system(gamma, nu, "ico", n_vertices, model=model, model_params=model_params))
    return _SYSTEMS[key]


PC0_STORE = os.environ.get("SHELLBUCKLE_MESH_PC0_STORE", "")  # a JSON file: mesh p_c(0) across processes
# Keys "gamma V nu kernel_hash": a regenerated kernel misses every entry; mesh_pc0_cached then says so on stderr,
# and tests/test_simulate_contract.py checks that docs/data/sim_mesh_pc0.json and docs/notes/simulation/ name the
# current kernel (a stale doc or store fails the suite instead of passing silently).  A model's threshold has the key
# "gamma V nu name:k=v,...:folder-hash kernel_hash+model_kernel_hash" (its own entry; the paper's keys unchanged).


def _store_key(gamma, sy, nu, mk) -> str:
    if mk is None:
        return f"{gamma:g} {sy.n_vertices} {nu!r} {sy.info['input_hash']}"
    name, folder, params = mk
    tag = f"{name}:{','.join(f'{k}={v!r}' for k, v in params)}:{hashlib.sha256(folder.encode()).hexdigest()[:8]}"
    return f"{gamma:g} {sy.n_vertices} {nu!r} {tag} {sy.info['input_hash']}+{sy.info.get('model_input_hash', '')}"


def mesh_pc0_cached(gamma, n_vertices, nu=1.0 / 3.0, model=None, model_params=None):
    """collapse.mesh_pc0 once per process, and once per kernel if PC0_STORE names a JSON file (the studies); with a
    model its own threshold (searched about p_c(model)), cached per model and parameters (model_key)."""
    from shellbuckle.simulate.collapse import mesh_pc0

    mk = model_key(model, model_params)
    key = (gamma, n_vertices, nu) if mk is None else (gamma, n_vertices, nu, mk)
    if key not in _PC0:
        sy = _system(gamma, n_vertices, nu, model, model_params)
        skey = _store_key(gamma, sy, nu, mk)
        store = json.loads(Path(PC0_STORE).read_text()) if PC0_STORE and os.path.exists(PC0_STORE) else {}
        if skey not in store:
            stale = sorted(k.split()[-1][:8] for k in store if k.rsplit(" ", 1)[0] == skey.rsplit(" ", 1)[0])
            if stale:  # never silently: the store (docs/data) holds this mesh for other kernels only
                warnings.warn(f"mesh_pc0_cached: {PC0_STORE} has p_c,mesh(0) of gamma {gamma:g}, V {sy.n_vertices} for "
                      f"kernel(s) {', '.join(stale)} only, not for the current generated/shell3d.py "
                      f"({sy.info['input_hash'][:8]}): computing it (15-90 s) and adding it; numbers and docs "
                      "citing the old kernel's value are stale until compared", stacklevel=2)
            store[skey] = mesh_pc0(sy)
            if PC0_STORE:
                with open(PC0_STORE + ".tmp", "w") as fh:
                    json.dump(store, fh, indent=1, sort_keys=True)
                os.replace(PC0_STORE + ".tmp", PC0_STORE)
        _PC0[key] = store[skey]["pc0_mesh"]
    return _PC0[key]


def _integrator(spec: dict, kT: float):
    """BAOAB settings of a point: dt, friction and the mass per vertex coordinate (default 1) from the spec."""
    from shellbuckle.simulate.langevin import Integrator

    return Integrator(dt=spec.get("dt", DT), kT=kT, friction=spec.get("friction", FRICTION), mass=spec.get("mass", 1.0))


def _model_of(spec: dict) -> tuple:
    """(model, model_params, model_key, nu) of a point: spec keys model (a name or folder; absent or "paper": the
    paper's shell), model_params and nu (default 1/3)."""
    model, mp = spec.get("model"), spec.get("model_params") or None
    return model, mp, model_key(model, mp), spec.get("nu", 1.0 / 3.0)


def _model_facts(sy, mk, pc0m) -> dict:
    """The keys that name a point's model in its result: "paper", or the model, its resolved parameters, its
    classical p_c/p_c(0) and its mesh threshold over p_c(model)."""
    if mk is None:
        return {"model": "paper"}
    return {"model": sy.info["model"], "model_params": sy.info["model_params"], "classical_pc_ratio": sy.pc_ratio,
            "pc_model_mesh_ratio": None if pc0m is None else pc0m / sy.pc_model}


def ramp_point(spec: dict) -> dict:
    """One collapse ramp: spec keys gamma, n_vertices, tbar, rate, p_start, seed, max_steps (optional: nu, model,
    model_params, dt, friction, mass, equilibration_steps, drop, mesh_pc0).

    With a model (not the paper's) its shell runs (shell_system(model=)), p_start and rate are in units of its
    classical p_c(model) (as ``shellbuckle simulate --model`` and the scene's thermal_pc), and p_ratio_mesh is over
    the model's own mesh threshold (mesh_pc0 searched about p_c(model)); p_ratio stays over the paper's continuum
    p_c(0) and p_ratio_model = p_ratio / (p_c(model)/p_c(0)).  The paper's point makes the calls it made before."""
    from shellbuckle.simulate.checks import resolution
    from shellbuckle.simulate.collapse import compression_slope, ramp_collapse

    model, mp, mk, nu = _model_of(spec)
    if mk is None:  # the paper's shell, as it was
        sy = _system(spec["gamma"], spec["n_vertices"], nu)
        scale = 1.0
        pc0m = mesh_pc0_cached(spec["gamma"], spec["n_vertices"], nu) if spec.get("mesh_pc0", True) else None
    else:
        sy = _system(spec["gamma"], spec["n_vertices"], nu, model, mp)
        scale = sy.pc_ratio
        pc0m = mesh_pc0_cached(spec["gamma"], spec["n_vertices"], nu, model, mp) if spec.get("mesh_pc0", True) else None
    it = _integrator(spec, sy.kT_of_tbar(spec["tbar"]))
    p_start, rate = (spec["p_start"], spec["rate"]) if mk is None else (spec["p_start"] * scale, spec["rate"] * scale)
    slope = compression_slope(sy, p_start * sy.pc0)
    r = ramp_collapse(sy, it, spec["tbar"], p_start, rate, spec["seed"],
                      spec.get("equilibration_steps", 2000), spec["max_steps"], drop=spec.get("drop", 0.05),
                      pc0_mesh=pc0m, slope=slope)
    out = r.as_dict()
    out["pc0_mesh_ratio"] = None if pc0m is None else pc0m / sy.pc0
    out["n_vertices"] = sy.n_vertices
    out["mean_edge"] = sy.mean_edge()
    out["kernel_hash"] = sy.info["input_hash"]
    out.update(resolution(sy))  # edges per l_el and the sampler's resolution rule (checks.py)
    out.update(_model_facts(sy, mk, pc0m))
    if mk is not None:
        out["p_ratio_model"] = None if r.p_ratio is None else r.p_ratio / scale
        out["p_onset_ratio_model"] = None if r.p_onset_ratio is None else r.p_onset_ratio / scale
        out["model_kernel_hash"] = sy.info.get("model_input_hash")
    return out


def spectrum_point(spec: dict) -> dict:
    """<f_lm^2> at fixed (tbar, p_ratio): spec keys gamma, n_vertices, tbar, p_ratio, seed, steps, l_max (optional:
    nu, model, model_params as ramp_point: with a model its shell, p_ratio in units of p_c(model))."""
    from shellbuckle.simulate.run import block_error, integrated_time, sample
    from shellbuckle.simulate.spectrum import Projector, discrete_spectrum, minimize_enthalpy

    model, mp, mk, nu = _model_of(spec)
    sy = _system(spec["gamma"], spec["n_vertices"], nu) if mk is None else _system(spec["gamma"], spec["n_vertices"],
                                                                                  nu, model, mp)
    p = spec["p_ratio"] * (sy.pc0 if mk is None else sy.pc_model)
    kT = sy.kT_of_tbar(spec["tbar"])
    it = _integrator(spec, kT)
    proj = Projector(sy.x_ref, sy.tris, spec["l_max"], l_min=2)
    xm = minimize_enthalpy(sy.force, sy.params, sy.x_ref, p)
    every = spec.get("sample_every", 10)
    burn = spec.get("burn_in", 4000)
    tr = sample(sy, it, burn + spec["steps"], every, seed=spec["seed"], pressure=p, projector=proj, x0=xm)
    f = tr.flm[burn // every:]
    collapsed = bool(tr.stopped) or bool(np.any(tr.volume < 0.8 * sy.volume(xm)))
    if f.shape[0] < 32:
        return {"collapsed": collapsed, "stopped": tr.stopped, "samples": int(f.shape[0]), "seconds": tr.seconds,
                "steps_done": int(tr.final_state.step), "n_vertices": sy.n_vertices, **_model_facts(sy, mk, None)}
    f = f - f.mean(axis=0)
    ls, per = proj.per_l(f * f)  # (samples, l)
    mean, err = block_error(per, 16)
    hkey = (spec["gamma"], spec["n_vertices"], p, spec["l_max"]) + (() if mk is None else (nu, mk))
    if hkey not in _HARM:  # the mesh's harmonic <f_lm^2>/kT: the same for every seed and Tbar
        harm1, _ = discrete_spectrum(sy.hessian(xm, p), xm, proj, 1.0)
        _HARM[hkey] = proj.per_l(harm1)[1]
    harm_l = kT * _HARM[hkey]
    taus = [integrated_time(per[:, i]) for i in range(min(4, per.shape[1]))]
    return {
        "l": ls.tolist(), "flm2": mean.tolist(), "flm2_err": err.tolist(), "flm2_harmonic": harm_l.tolist(),
        "kT": kT, "p": p, "R0": sy.R0, "kappa": sy.kappa, "Y": sy.Y, "nu": sy.nu, "collapsed": collapsed,
        "tau_int_samples_l2_to_l5": taus, "sample_every": every, "samples": int(f.shape[0]), "seconds": tr.seconds,
        "gram_error": proj.gram_error(), "n_vertices": sy.n_vertices, "mean_edge": sy.mean_edge(),
        "stopped": tr.stopped, "kernel_hash": sy.info["input_hash"], **_model_facts(sy, mk, None),
    }


def wait_point(spec: dict) -> dict:
    """Waiting time to collapse at fixed p: spec keys gamma, n_vertices, tbar, p_ratio_mesh, seed, max_steps
    (optional: nu, model, model_params as ramp_point: p_ratio_mesh over the model's own mesh threshold, the
    equilibration_ratio in units of p_c(model))."""
    from shellbuckle.simulate.collapse import compression_slope, waiting_time

    model, mp, mk, nu = _model_of(spec)
    if mk is None:
        sy = _system(spec["gamma"], spec["n_vertices"], nu)
        pc0m = mesh_pc0_cached(spec["gamma"], spec["n_vertices"], nu)
    else:
        sy = _system(spec["gamma"], spec["n_vertices"], nu, model, mp)
        pc0m = mesh_pc0_cached(spec["gamma"], spec["n_vertices"], nu, model, mp)
    it = _integrator(spec, sy.kT_of_tbar(spec["tbar"]))
    p_ratio = spec["p_ratio_mesh"] * pc0m / sy.pc0
    pe = spec.get("equilibration_ratio", 0.0) * (1.0 if mk is None else sy.pc_ratio)
    t = waiting_time(sy, it, p_ratio, spec["seed"], pe, spec.get("equilibration_steps", 2000), spec["max_steps"],
                     slope=compression_slope(sy, pe * sy.pc0))
    return {"waiting_time": t if math.isfinite(t) else None, "censored_at": spec["max_steps"] * it.dt,
            "p_ratio": p_ratio, "pc0_mesh_ratio": pc0m / sy.pc0, **_model_facts(sy, mk, pc0m)}


KINDS = {"ramps": ramp_point, "spectra": spectrum_point, "waits": wait_point}


def ramp_grid() -> list[dict]:
    """The p_c(T) comparison grid of docs/notes/simulation/."""
    pts = []
    for gamma, nv in ((1e3, 642), (1e4, 1002)):
        for tbar in ((1.0, 10.0, 100.0, 1000.0) if gamma == 1e3 else (1.0, 10.0, 100.0)):
            p_start = 0.2 if tbar <= 1 else (0.0 if tbar <= 10 else -0.4)
            rates = (2e-4, 1e-3) if gamma == 1e3 else (5e-4,)
            for rate in rates:
                for seed in (1, 2, 3):
                    pts.append({"kind": "ramps", "gamma": gamma, "n_vertices": nv, "tbar": tbar, "rate": rate,
                                "p_start": p_start, "seed": seed, "max_steps": int(1.6 / rate / DT)})
    return pts


def extra_ramp_grid() -> list[dict]:
    """More seeds where the first three scattered (activation), and Tbar = 1000 at gamma = 1e4."""
    pts = [{"kind": "ramps", "gamma": 1e3, "n_vertices": 642, "tbar": 10.0, "rate": 2e-4, "p_start": 0.0,
            "seed": s, "max_steps": int(1.6 / 2e-4 / DT)} for s in (4, 5, 6)]
    pts += [{"kind": "ramps", "gamma": 1e4, "n_vertices": 1002, "tbar": 1000.0, "rate": 5e-4, "p_start": -0.4,
             "seed": s, "max_steps": int(1.6 / 5e-4 / DT)} for s in (1, 2)]
    # gamma = 1e3, Tbar = 1 again with the collapse onset recorded (the first runs predate it)
    pts += [{"kind": "ramps", "gamma": 1e3, "n_vertices": 642, "tbar": 1.0, "rate": r, "p_start": 0.2, "seed": s,
             "max_steps": int(1.6 / r / DT), "onset": True} for r in (2e-4, 1e-3) for s in (1, 2, 3)]
    # gamma = 1e4, Tbar = 100 decides between the readings of Eq. (bcT3): more seeds, and a slower rate
    pts += [{"kind": "ramps", "gamma": 1e4, "n_vertices": 1002, "tbar": 100.0, "rate": 5e-4, "p_start": -0.4,
             "seed": s, "max_steps": int(1.6 / 5e-4 / DT)} for s in (4, 5, 6, 7, 8)]
    pts += [{"kind": "ramps", "gamma": 1e4, "n_vertices": 1002, "tbar": 100.0, "rate": 2e-4, "p_start": -0.4,
             "seed": s, "max_steps": int(1.6 / 2e-4 / DT)} for s in (1, 2, 3)]
    return pts


def wait_grid() -> list[dict]:
    """Waiting times at gamma = 1e3, Tbar = 10, fixed p = 0.2 and 0.3 p_c,mesh(0), 5 seeds, censored at t = 2000."""
    return [{"kind": "waits", "gamma": 1e3, "n_vertices": 642, "tbar": 10.0, "p_ratio_mesh": pm, "seed": s,
             "max_steps": 10000} for pm in (0.2, 0.3) for s in (1, 2, 3, 4, 5)]


def spectrum_grid() -> list[dict]:
    pts = []
    for tbar, p_ratio in ((0.01, 0.0), (10.0, 0.0), (10.0, 0.2), (100.0, 0.0)):
        pts.append({"kind": "spectra", "gamma": 1e3, "n_vertices": 642, "tbar": tbar, "p_ratio": p_ratio,
                    "seed": 1, "steps": 30000, "l_max": 12})
    pts.append({"kind": "spectra", "gamma": 1e4, "n_vertices": 1002, "tbar": 10.0, "p_ratio": 0.0, "seed": 1,
                "steps": 30000, "l_max": 14})
    return pts


# ---------------------------------------------------------------- session 3: the current (principal-stretch) kernels
# New journals (docs/data/sim_*_ps.jsonl) so that the first measurements (Saint-Venant-Kirchhoff kernel, d016c8b)
# stay where they are; every result records the kernel's input hash.


def default_p_start(tbar: float) -> float:
    """The studies' starting pressure of a ramp (p/p_c(0), or p/p_c(model)): 0.2 up to Tbar 1, 0 up to 10, -0.4
    above (a thermal shell collapses below p_c(0) there)."""
    return 0.2 if tbar <= 1 else (0.0 if tbar <= 10 else -0.4)


def _ramp(gamma, nv, tbar, rate, seed, **kw):
    p_start = default_p_start(tbar)
    dt = kw.pop("dt", DT)
    return {"kind": "ramps", "gamma": gamma, "n_vertices": nv, "tbar": tbar, "rate": rate, "p_start": p_start,
            "seed": seed, "max_steps": int(1.6 / rate / dt), "onset": True, "kernel": "principal-stretch",
            **({"dt": dt} if dt != DT else {}), **kw}


def ps_ramp_grid() -> list[dict]:
    """The p_c(T) table re-measured on the current kernels: independent seeds, two rates at every point."""
    pts = []
    for tbar, rates, seeds in ((1.0, (2e-4, 1e-3), 6), (10.0, (2e-4, 1e-3), 8)):
        pts += [_ramp(1e3, 642, tbar, r, s) for r in rates for s in range(1, seeds + 1)]
    for tbar, rates, seeds in ((1.0, (5e-4,), 4), (10.0, (5e-4, 2e-4), 6), (100.0, (5e-4, 2e-4), 8)):
        pts += [_ramp(1e4, 1002, tbar, r, s) for r in rates for s in range(1, seeds + 1)]
    return pts


def mass_scaled(nv: int, ref: int = 642, dt: float = DT, equilibration_steps: int = 2000) -> dict:
    """Mass per coordinate ref/nv (the shell's total mass, hence its slow dynamics, fixed) and dt ~ sqrt(mass).

    The stiffest (stretching) modes have omega_max^2 ~ Y/m independent of the mesh, so dt = DT sqrt(m) keeps
    omega_max dt; the equilibration keeps its duration in time units (2000 DT)."""
    m = ref / nv
    return {"mass": m, "dt": dt * math.sqrt(m), "equilibration_steps": round(equilibration_steps / math.sqrt(m))}


def ps_mesh_grid() -> list[dict]:
    """Mesh convergence of p_c(T)/p_c,mesh(0) at gamma = 1e3, Tbar = 1, slow ramps, three meshes, same total mass."""
    pts = []
    for nv, seeds in ((642, 6), (1442, 6), (2562, 4)):
        kw = mass_scaled(nv) if nv != 642 else {}
        pts += [_ramp(1e3, nv, 1.0, 2e-4, s, **kw) for s in range(1, seeds + 1)]
    return pts


def ps_spectrum_grid() -> list[dict]:
    """Spectra at Tbar = 10, p = 0, with independent seeds (gamma 1e3 on V = 642, gamma 1e4 on V = 1002)."""
    pts = [{"kind": "spectra", "gamma": 1e3, "n_vertices": 642, "tbar": 10.0, "p_ratio": pr, "seed": s,
            "steps": 30000, "l_max": 12, "kernel": "principal-stretch"} for pr, n in ((0.0, 4),)
           for s in range(1, n + 1)]
    pts += [{"kind": "spectra", "gamma": 1e4, "n_vertices": 1002, "tbar": 10.0, "p_ratio": 0.0, "seed": s,
             "steps": 30000, "l_max": 14, "kernel": "principal-stretch"} for s in range(1, 5)]
    return pts


def ps_g1e5_grid() -> list[dict]:
    """gamma = 1e5, Tbar = 100 (the bcT3 readings differ most there): 4 edges per l_el (V = 7292), 3 seeds.

    Over the continuum p_c(0): the mesh's own p_c(0) (collapse.mesh_pc0, L-BFGS minima near the critical
    point) would cost more than the ramps at this size; at 3.7 edges per l_el (gamma 1e3, V 642) it is 0.996."""
    return [_ramp(1e5, 7292, 100.0, 5e-4, s, mesh_pc0=False, **mass_scaled(7292)) for s in range(1, 4)]


GRIDS = {
    "ramps": lambda: ramp_grid() + extra_ramp_grid(), "spectra": spectrum_grid, "waits": wait_grid,
    "ps-ramps": ps_ramp_grid, "ps-mesh": ps_mesh_grid, "ps-spectra": ps_spectrum_grid, "ps-g1e5": ps_g1e5_grid,
}


def _run_one(spec):
    t0 = time.perf_counter()
    try:
        res, status = KINDS[spec["kind"]](spec), "ok"
    except Exception as exc:  # noqa: BLE001 - the point's failure is its status
        res, status = {}, f"{type(exc).__name__}: {exc}"
    return {"id": point_id(spec), "spec": spec, "status": status, "result": res, "wall": time.perf_counter() - t0}


def load_journal(path) -> dict:
    done = {}
    if os.path.exists(path):
        with open(path) as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a torn last line
                if rec["id"] not in done or rec["status"] == "ok":
                    done[rec["id"]] = rec
    return done


def run_grid(points, out, workers: int = 1, resume: bool = True, progress: bool = True):
    """Run the points not yet in the journal ``out`` on ``workers`` processes, appending one line per point.

    progress: a bar of the points on stderr (shellbuckle.progress), labelled by the last point's status; a
    point that failed is also written as one line above the bar."""
    from shellbuckle.progress import Progress

    done = {k: r for k, r in (load_journal(out) if resume else {}).items() if r["status"] == "ok"}
    todo = [p for p in points if point_id(p) not in done]
    bar = Progress(len(points), done=len(points) - len(todo), enabled=progress, label=f"points on {workers} workers")
    with open(out, "a") as fh, ProcessPoolExecutor(max_workers=workers) as ex:
        futs = [ex.submit(_run_one, p) for p in todo]
        for f in as_completed(futs):
            rec = f.result()
            fh.write(json.dumps(rec, sort_keys=True, allow_nan=False, default=_plain) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            bar.set_label(f"{rec['status']} {rec['wall']:.1f}s")
            if rec["status"] != "ok":
                bar.write(f"{rec['status']} {rec['spec']}", log=lambda text: sys.stderr.write(text + "\n"))
            bar.update()
    bar.close()
    return load_journal(out)


def _plain(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    raise TypeError(type(v))
