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
"""

from __future__ import annotations

import math

SIMULATIONS = ("thermal",)
MAX_SCENE_VERTICES = 2562
RATE = 1e-3
SEEDS = (1, 2)


def scene_vertices(gamma: float) -> int | None:
    """Vertices of the smallest icosphere of (642, 1002, 1442, 1962, 2562) that the sampler's resolution rule
    (checks.py: mean edge <= l_el/2) calls resolved; None if it needs more than 2562."""
    from shellbuckle.simulate.checks import resolved_vertices

    need = resolved_vertices(gamma, "ico")
    for n in (642, 1002, 1442, 1962, 2562):
        if n >= need:
            return n
    return None


def thermal_pc(gamma: float, tbar: float, nu: float) -> dict:
    """Simulated collapse pressure of a scene: pc_ratio (over the mesh's p_c(0)), error, cost, note."""
    from shellbuckle.errors import InputError
    from shellbuckle.simulate.checks import l_el
    from shellbuckle.simulate.collapse import compression_slope, ramp_collapse
    from shellbuckle.simulate.grid import DT, FRICTION, _system, mesh_pc0_cached
    from shellbuckle.simulate.langevin import Integrator

    n = scene_vertices(gamma)
    if n is None:
        raise InputError(f"gamma = {gamma:.4g}: l_el/R0 = {l_el(gamma):.3g} needs more than "
                         f"{MAX_SCENE_VERTICES} vertices for 2 edges per l_el; the simulation allows gamma <= ~1.9e5")
    if not (-1.0 < nu <= 0.5):
        raise InputError(f"nu = {nu!r}: the triangulated shell allows nu in (-1, 0.5]")
    sy = _system(gamma, n, nu)  # mesh and its p_c(0) cached per process: a sweep worker computes them once
    pc0 = mesh_pc0_cached(gamma, n, nu)
    it = Integrator(dt=DT, kT=sy.kT_of_tbar(tbar), friction=FRICTION)
    p_start = 0.2 if tbar <= 1 else (0.0 if tbar <= 10 else -0.4)
    runs = []
    for seed in SEEDS:
        start = p_start
        for _ in range(3):  # a collapse while equilibrating means p_c < start: start lower
            r = ramp_collapse(sy, it, tbar, start, RATE, seed, 2000, int(1.6 / RATE / DT), pc0_mesh=pc0,
                              slope=compression_slope(sy, start * sy.pc0))
            if "while equilibrating" not in r.note:
                break
            start -= 0.4
        runs.append(r)
    from shellbuckle.simulate.checks import mesh_strain, resolution

    facts = {**resolution(sy), "mesh_strain": mesh_strain(sy, it.kT), "n_vertices": n,
             "crumpled": any(r.crumpled for r in runs)}
    if facts["crumpled"]:  # a crumpled mesh is not a buckled shell: no collapse pressure from it
        why = "; ".join(sorted({r.note for r in runs if r.crumpled}))
        return {"pc_ratio": None, "error": None, "steps": sum(r.steps for r in runs) + 2000 * len(runs), **facts,
                "flags": ["collapsed"], "note": f"the mesh crumpled (not a buckling): {why}"}
    vals = [r.p_ratio_mesh for r in runs if r.p_ratio_mesh is not None]
    steps = sum(r.steps for r in runs) + 2000 * len(runs)
    if len(vals) < len(runs):
        why = "; ".join(sorted({r.note for r in runs if r.p_ratio_mesh is None}))
        return {"pc_ratio": None, "error": None, "steps": steps, **facts, "flags": ["no_answer"],
                "note": f"{len(runs) - len(vals)} of {len(runs)} ramps without a collapse pressure: {why}"}
    mean = sum(vals) / len(vals)
    err = math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1) / len(vals))
    return {"pc_ratio": mean, "error": err, "steps": steps, **facts, "flags": [], "pc0_mesh_ratio": pc0 / sy.pc0,
            "note": f"simulated: {n} vertices, {len(vals)} ramps at {RATE:g} p_c(0)/time, +- {err:.3f} (seeds); "
                    f"over the mesh's p_c(0) = {pc0 / sy.pc0:.4f} p_c(0)"}


def thermal_pc_record(tbar: float, gamma: float, nu: float = 1.0 / 3.0, model=None, model_params=None) -> dict:
    """thermal_pc as an api.pc_record record (criterion "simulation"; sweeps run it per grid point), through
    shellbuckle.validity.simulation (flags collapsed, under_resolved, no_answer as the command's).

    The ramps run the paper's shell: the sampler's shell_system takes a model, but the scene's ramp settings
    (start, rate, the cached mesh p_c(0) of grid.py) are the paper's.  With another ``model`` (a name or folder,
    ``model_params``) the record is flagged paper_component and its note says so, never a silent paper answer."""
    from shellbuckle.simulate.checks import record

    other = None
    if model is not None or model_params:
        from shellbuckle.models import load

        name = load(model).name
        other = name if name != "paper" else None
    r = thermal_pc(gamma, tbar, nu)
    rec = {"tbar": float(tbar), "gamma": float(gamma), "criterion": "simulation", "pc_ratio": r["pc_ratio"],
           "q_star_over_q_el": None, "l_star_over_l_el": None, "l_star_over_R0": None, "boundary": None,
           "pc_error": r["error"], "steps": r["steps"], "n_vertices": r["n_vertices"],
           "pc0_mesh_ratio": r.get("pc0_mesh_ratio"), "note": r["note"],
           "edges_per_l_el": r["edges_per_l_el"], "min_edges_per_l_el": r["min_edges_per_l_el"],
           "resolved": r["resolved"], "mesh_strain": r["mesh_strain"], "crumpled": r["crumpled"],
           "converged": True, "flags": list(r["flags"])}  # the ramps ran; a missing value is no_answer
    if other is not None:
        rec["flags"] = sorted(set(rec["flags"]) | {"paper_component"})
        rec["note"] = "; ".join(n for n in (rec["note"], f"the paper's thermal simulation of the shell (its ramps "
                                            f"know only the paper's shell energy) used for the model {other!r}: "
                                            "flagged paper_component, not trusted") if n)
    return record(rec)
