"""The scene effect ``simulation = ["thermal"]``: p_c(T)/p_c(0) from simulated pressure ramps.

Settings (fixed, so that a scene's cost is predictable): icosahedral mesh with the mean
edge at most l_el/2 (at least 642, at most 2562 vertices; larger gamma is refused),
two seeds, ramp rate 1e-3 p_c(0) per time unit from p = 0.2 p_c(0) (Tbar <= 1), 0
(Tbar <= 10) or -0.4 p_c(0) (above), 0.4 p_c(0) lower again if the shell collapses while
equilibrating.  p_c is reported over the mesh's own T = 0 threshold
(collapse.mesh_pc0); the error is the standard error over the seeds.  The mesh follows the
sampler's resolution rule (checks.py, mean edge <= l_el/2: ``resolved``); a ramp whose mesh
crumpled (checks.Integrity) makes the answer ``collapsed`` (untrusted), one without a collapse
pressure makes it ``no_answer``.  The record goes through shellbuckle.validity.simulation.
With a model (thermal_pc(model=, model_params=)) the ramps run its shell, every pressure of the protocol above in
units of p_c(model) instead of p_c(0), over the model's own mesh threshold; kappa6 (no surface energy) is refused.
"""

from __future__ import annotations

import math

SIMULATIONS = ("thermal",)
MAX_SCENE_VERTICES = 2562
RATE = 1e-3
SEEDS = (1, 2)
EQUILIBRATION_STEPS = 2000  # per ramp, at its start pressure


def scene_vertices(gamma: float) -> int | None:
    """Vertices of the smallest icosphere of (642, 1002, 1442, 1962, 2562) that the sampler's resolution rule
    (checks.py: mean edge <= l_el/2) calls resolved; None if it needs more than 2562."""
    from shellbuckle.simulate.checks import resolved_vertices

    need = resolved_vertices(gamma, "ico")
    for n in (642, 1002, 1442, 1962, 2562):
        if n >= need:
            return n
    return None


def thermal_pc(gamma: float, tbar: float, nu: float, model=None, model_params=None) -> dict:
    """Simulated collapse pressure of a scene: pc_ratio, error, cost, note (module docstring).

    With a model (``model`` a name or folder, ``model_params``; not the paper's): its shell (shell_system(model=)),
    the same dimensionless protocol in units of p_c(model) = pc_ratio p_c(0) (start, lowering and rate scaled by the
    model's classical ratio), over the model's own mesh threshold (mesh_pc0 searched about p_c(model), cached per
    model and parameters); pc_over_pc_model = p_c / p_c,mesh(model) and pc_ratio = pc_over_pc_model p_c(model)/p_c(0)
    (the mesh threshold takes out the mesh's discretisation error of the T = 0 threshold, the classical ratio puts
    the answer in units of the continuum p_c(0) like every other criterion).  A model the triangulated shell cannot
    take (kappa6: no closed-surface energy) is an InputError naming why.  The paper's path is the same calls as
    before, bit for bit."""
    from shellbuckle.errors import InputError
    from shellbuckle.simulate.checks import l_el
    from shellbuckle.simulate.collapse import compression_slope, ramp_collapse
    from shellbuckle.simulate.grid import DT, FRICTION, _system, mesh_pc0_cached, model_key
    from shellbuckle.simulate.langevin import Integrator

    n = scene_vertices(gamma)
    if n is None:
        raise InputError(f"gamma = {gamma:.4g}: l_el/R0 = {l_el(gamma):.3g} needs more than "
                         f"{MAX_SCENE_VERTICES} vertices for 2 edges per l_el; the simulation allows gamma <= ~1.9e5")
    if not (-1.0 < nu <= 0.5):
        raise InputError(f"nu = {nu!r}: the triangulated shell allows nu in (-1, 0.5]")
    mk = model_key(model, model_params)
    if mk is None:  # the paper's shell: mesh and its p_c(0) cached per process (a sweep worker computes them once)
        sy = _system(gamma, n, nu)
        pc0 = mesh_pc0_cached(gamma, n, nu)
        scale = None
    else:  # the model's shell and its own mesh threshold, cached per model and parameters
        sy = _system(gamma, n, nu, model, model_params)
        pc0 = mesh_pc0_cached(gamma, n, nu, model, model_params)
        scale = sy.pc_ratio  # p_c(model)/p_c(0): the ramp's pressures in units of p_c(model)
    it = Integrator(dt=DT, kT=sy.kT_of_tbar(tbar), friction=FRICTION)
    p_start = 0.2 if tbar <= 1 else (0.0 if tbar <= 10 else -0.4)
    runs = []
    for seed in SEEDS:
        start = p_start
        for _ in range(3):  # a collapse while equilibrating means p_c < start: start lower
            if scale is None:
                r = ramp_collapse(sy, it, tbar, start, RATE, seed, EQUILIBRATION_STEPS, int(1.6 / RATE / DT), pc0_mesh=pc0,
                                  slope=compression_slope(sy, start * sy.pc0))
            else:
                r = ramp_collapse(sy, it, tbar, start * scale, RATE * scale, seed, EQUILIBRATION_STEPS, int(1.6 / RATE / DT),
                                  pc0_mesh=pc0, slope=compression_slope(sy, start * scale * sy.pc0))
            if "while equilibrating" not in r.note:
                break
            start -= 0.4
        runs.append(r)
    return _summary(sy, it, n, runs, pc0, scale)


def _summary(sy, it, n, runs, pc0, scale) -> dict:
    """thermal_pc's answer from its ramps (scale None: the paper's keys and note, as they were)."""
    from shellbuckle.simulate.checks import mesh_strain, resolution

    facts = {**resolution(sy), "mesh_strain": mesh_strain(sy, it.kT), "n_vertices": n,
             "crumpled": any(r.crumpled for r in runs)}
    steps = sum(r.steps for r in runs) + EQUILIBRATION_STEPS * len(runs)
    if facts["crumpled"]:  # a crumpled mesh is not a buckled shell: no collapse pressure from it
        why = "; ".join(sorted({r.note for r in runs if r.crumpled}))
        return {"pc_ratio": None, "error": None, "steps": steps, **facts,
                "flags": ["collapsed"], "note": f"the mesh crumpled (not a buckling): {why}"}
    vals = [r.p_ratio_mesh for r in runs if r.p_ratio_mesh is not None]
    if len(vals) < len(runs):
        why = "; ".join(sorted({r.note for r in runs if r.p_ratio_mesh is None}))
        return {"pc_ratio": None, "error": None, "steps": steps, **facts, "flags": ["no_answer"],
                "note": f"{len(runs) - len(vals)} of {len(runs)} ramps without a collapse pressure: {why}"}
    mean = sum(vals) / len(vals)
    err = math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1) / len(vals))
    if scale is None:
        return {"pc_ratio": mean, "error": err, "steps": steps, **facts, "flags": [], "pc0_mesh_ratio": pc0 / sy.pc0,
                "note": f"simulated: {n} vertices, {len(vals)} ramps at {RATE:g} p_c(0)/time, +- {err:.3f} (seeds); "
                        f"over the mesh's p_c(0) = {pc0 / sy.pc0:.4f} p_c(0)"}
    name = sy.info["model"]
    return {"pc_ratio": mean * scale, "error": err * scale, "pc_over_pc_model": mean, "pc_over_pc_model_error": err,
            "steps": steps, **facts, "flags": [], "pc0_mesh_ratio": pc0 / sy.pc0,
            "pc_model_mesh_ratio": pc0 / sy.pc_model, "classical_pc_ratio": scale,
            "note": f"simulated ({name!r} shell): {n} vertices, {len(vals)} ramps at {RATE:g} p_c(model)/time, "
                    f"p_c/p_c,mesh(model) = {mean:.4f} +- {err:.3f} (seeds) over the mesh's p_c(model) = "
                    f"{pc0 / sy.pc_model:.4f} p_c(model), pc_ratio = that times p_c(model)/p_c(0) = {scale:.6g}"}


def thermal_pc_record(tbar: float, gamma: float, nu: float = 1.0 / 3.0, model=None, model_params=None) -> dict:
    """thermal_pc as an api.pc_record record (criterion "simulation"; sweeps run it per grid point), through
    shellbuckle.validity.simulation (flags collapsed, under_resolved, no_answer as the command's).

    The ramps run the shell of ``model`` (a name or folder, ``model_params``; thermal_pc): the record then also
    carries pc_over_pc_model (and its error), the mesh's threshold over p_c(model) (pc_model_mesh_ratio).  A model
    the triangulated shell refuses (kappa6) raises InputError naming why.  The paper's record is as it was."""
    from shellbuckle.simulate.checks import record
    from shellbuckle.simulate.grid import model_key

    if model is None and not model_params:
        r = thermal_pc(gamma, tbar, nu)
    else:
        r = thermal_pc(gamma, tbar, nu, model=model, model_params=model_params)
    rec = {"tbar": float(tbar), "gamma": float(gamma), "criterion": "simulation", "pc_ratio": r["pc_ratio"],
           "q_star_over_q_el": None, "l_star_over_l_el": None, "l_star_over_R0": None, "boundary": None,
           "pc_error": r["error"], "steps": r["steps"], "n_vertices": r["n_vertices"],
           "pc0_mesh_ratio": r.get("pc0_mesh_ratio"), "note": r["note"],
           "edges_per_l_el": r["edges_per_l_el"], "min_edges_per_l_el": r["min_edges_per_l_el"],
           "resolved": r["resolved"], "mesh_strain": r["mesh_strain"], "crumpled": r["crumpled"],
           "converged": True, "flags": list(r["flags"])}  # the ramps ran; a missing value is no_answer
    if model_key(model, model_params) is not None:  # the model's answer over p_c(model) (None without an answer)
        rec.update({k: r.get(k) for k in ("pc_over_pc_model", "pc_over_pc_model_error", "pc_model_mesh_ratio")})
    return record(rec)
