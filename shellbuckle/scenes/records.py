"""How a scene row gets its record: api.pc_record, api.barrier, the 3D saddle record (shell3d.records), the
scene-only simulated activation p_c, and the record of a builder that raised."""

from __future__ import annotations

import math
import time

from shellbuckle import validity
from shellbuckle.errors import InputError
from shellbuckle.params import FIT_MODELS, RANGES
from shellbuckle.rg import flow as _flow
from shellbuckle.scenes.results import Cost

_ROW_ERRORS = (RuntimeError, ValueError, ArithmeticError)  # numpy's LinAlgError is a ValueError


def _failure(exc: Exception) -> dict:
    """The validity keys of a row whose builder raised: a method that refuses the scene's inputs (InputError,
    e.g. the thermal simulation above its gamma) is outside validity, anything else a numerical failure;
    either way the row has no answer (validity: no_answer) and the note says why."""
    if isinstance(exc, InputError):
        return {"flags": ["outside_validity"], "converged": True, "note": f"refused: {exc}"}
    return {"flags": [], "converged": False, "note": f"failed: {exc}"}


def _computed(fn, criterion: str, scene) -> dict:
    """fn() -> a record; a builder that raises gives a record without an answer (see _failure)."""
    try:
        return fn()
    except _ROW_ERRORS as exc:  # InputError is a ValueError
        return {"tbar": scene.tbar, "gamma": scene.gamma, "criterion": criterion, "pc_ratio": None,
                "q_star_over_q_el": None, "l_star_over_l_el": None, "l_star_over_R0": None, "boundary": None,
                **_failure(exc)}



def _pc_record(scene, criterion: str, **kw) -> dict:
    """api.pc_record of the scene's shell, conditions, accuracy and model (the record `shellbuckle pc` prints)."""
    from shellbuckle.api import pc_record

    return pc_record(criterion, scene.tbar, scene.gamma, nu=scene.shell.nu,
                     ln_time_ratio=scene.conditions.ln_time_ratio, accuracy=scene.accuracy,
                     model=scene.model, model_params=scene.model_params or None, **kw)


def scene_trajectory(scene, p_ratio: float):
    """The renormalized flow of the scene's model at p/p_c(0) = p_ratio (what the flow rows and the flow
    figure show): rg.flow.renormalized_flow with the scene's kernels and accuracy."""
    return _flow.renormalized_flow(scene.tbar, scene.gamma, p_ratio, scene.accuracy, kernels=scene.kernels())


def model_kw(scene) -> dict:
    """model=, model_params= for the closed-surface solvers (axisym, shell3d): {} for the paper's scene (its calls
    stay as they were, bit for bit), else the scene's model and its parameters."""
    if scene.paper_model:
        return {}
    return {"model": scene.model, "model_params": dict(scene.model_params) or None}


def pc_scale(scene) -> float:
    """p_c(model)/p_c(0), the model's classical p_c (1.0 for the paper): the closed-surface solvers take
    p/p_c(model) = x / pc_scale for the scene's x = p/p_c(0)."""
    if scene.paper_model:
        return 1.0
    from shellbuckle.models import load

    return load(scene.model).classical_pc_ratio(scene.model_params or None)


def _simulated_barrier_over_YR0sq(scene, y: float, cost: Cost):
    """axisym.barrier of the scene's model at p/p_c(model) = y."""
    from shellbuckle.barrier import axisym

    cost.simulated_barriers += 1
    return axisym.barrier(scene.gamma, scene.shell.nu, y, **model_kw(scene))


def _saddle_barrier_over_YR0sq(scene, x: float, cost: Cost) -> dict:
    """F_B = E(index-1 saddle) - E(compressed sphere) on the scene's 3D mesh (shellbuckle.shell3d.records) of the
    scene's model at p/p_c(model) = x, one evaluation of the activation "saddle" p_c; RuntimeError unless resolved
    and exactly one negative eigenvalue."""
    from shellbuckle.shell3d.mesh import frequency_for
    from shellbuckle.shell3d.records import MIN_EDGES_PER_ELASTIC_LENGTH, min_resolved_vertices, saddle_barrier

    ef = scene.effects
    if not RANGES["shape_p_ratio"].contains(x):
        raise ValueError(f"p_ratio = {x!r}: the 3D saddle needs p/p_c{_unit(scene)} in "
                         f"{RANGES['shape_p_ratio'].text()}")
    t0 = time.perf_counter()
    cost.saddle_barriers += 1
    try:
        r = saddle_barrier(scene.gamma, scene.shell.nu, x, ef.saddle_mesh,
                           frequency_for(ef.saddle_mesh, scene.saddle_vertices), **model_kw(scene))
    finally:
        cost.saddle_seconds += time.perf_counter() - t0
    if not r["resolved"]:
        raise RuntimeError(f"3D mesh of {r['n_vertices']} vertices has {r['edges_per_elastic_length']:.2f} edges per "
                           f"elastic length gamma^(-1/4) at gamma = {scene.gamma:.4g}; the saddle needs >= "
                           f"{MIN_EDGES_PER_ELASTIC_LENGTH}: effects.saddle_vertices >= "
                           f"{min_resolved_vertices(scene.gamma, ef.saddle_mesh)}")
    if not r["is_saddle"]:
        raise RuntimeError(f"3D saddle search at p/p_c{_unit(scene)} = {x:.4g} on {r['n_vertices']} vertices not accepted "
                           f"(converged {r['converged']}, {r['n_negative']} negative eigenvalues)")
    r["F_B_over_YR2"] = float(r["F_B_over_YR2"])
    return r


def _unit(scene) -> str:
    """The pressure unit of the closed-surface solvers: "(0)" for the paper, "(model)" for another model."""
    return "(0)" if scene.paper_model else "(model)"


def _simulated_activation_pc(scene, cost: Cost, saddle: bool = False) -> tuple[float | None, list, str]:
    """p/p_c(0) with F_B(p)/kT = ln(t_exp/tau) (F_B decreases with p) for the simulated axisymmetric barrier
    or (saddle) the 3D saddle of the scene's model: bracket in y = p/p_c(model) from the paper's num fit (a start
    only), Brent in y, the root returned as p/p_c(0) = y p_c(model)/p_c(0) (the paper: y itself)."""
    from scipy.optimize import brentq

    from shellbuckle.barrier.activation import activation_pc
    from shellbuckle.barrier.axisym import NoDimpleState

    g, T, L = scene.gamma, scene.tbar, scene.conditions.ln_time_ratio
    to_kT = g**1.5 / T
    scale, unit = pc_scale(scene), _unit(scene)
    no_dimple = []  # pressures below the shell's dimple onset (a substrate): no barrier there, F_B infinite

    def h(x):
        if saddle:
            return _saddle_barrier_over_YR0sq(scene, x, cost)["F_B_over_YR2"] * to_kT - L
        try:
            return _simulated_barrier_over_YR0sq(scene, x, cost).F_B_over_YR2 * to_kT - L
        except NoDimpleState:
            no_dimple.append(x)
            return _NO_DIMPLE  # finite for Brent: the sign says "more pressure"

    x = activation_pc(T, min(scene.shell.nu, 0.5), L, "num", gamma=g).pc_ratio  # a start only
    x = min(max(x, 0.02), 0.97)
    hx = h(x)
    lo = hi = None
    for _ in range(10):
        if hx > 0.0:  # barrier still too high: more pressure
            lo, x = x, x + 0.5 * (1.0 - x) if hi is None else hi
        else:
            hi, x = x, 0.7 * x if lo is None else lo
        if lo is not None and hi is not None:
            break
        hx = h(x)
    else:
        return None, ["no_bracket"], f"simulated F_B/kT - ln(t_exp/tau) keeps its sign down/up to p/p_c{unit} = {x:.4g}"
    of = "" if scene.paper_model else f" of the model {scene.model_name!r} (p_c(model) = {scale:.6g} p_c(0))"
    if saddle:
        root = brentq(h, lo, hi, xtol=1e-3, rtol=1e-4, maxiter=40)
        return float(root) * scale if of else float(root), [], (
            f"3D saddle barrier{of} ({scene.effects.saddle_mesh}, ~{scene.saddle_vertices} vertices, mesh error of "
            f"F_B several % on coarse meshes: docs/notes/shapes/), p/p_c{unit} to 1e-3")
    note = f"simulated barrier (axisym){of}, p/p_c{unit} to 1e-4"
    if no_dimple:  # lo lies below the dimple onset: bracket from the onset, where the barrier is born in a fold
        lo, at_onset, on = _above_onset(scene, h, lo, hi)
        if at_onset:
            return on * scale if of else on, ["in_jump"], (
                f"simulated barrier (axisym){of}: the root is the shell's dimple onset p/p_c{unit} = {on:.5g} (to "
                f"{ONSET_STEP:g}): no dimple state below it, F_B/kT already below ln(t_exp/tau) just above it")
    root = brentq(h, lo, hi, xtol=1e-4, rtol=1e-6, maxiter=40)
    return float(root) * scale if of else float(root), [], note


ONSET_STEP = 2e-3  # above the dimple onset the force-free states are born in a fold: Newton is resolved from here


def _above_onset(scene, h, lo: float, hi: float):
    """(new lo, root at the onset?, onset) for a bracket whose lo lies below the shell's dimple onset
    (axisym.dimple_onset, Brent on the force minimum): h at onset + ONSET_STEP decides."""
    from shellbuckle.barrier.axisym import dimple_onset

    on = dimple_onset(scene.gamma, scene.shell.nu, bracket=(lo, hi), **model_kw(scene))["p_on_over_p_c_model"]
    y = min(on + ONSET_STEP, 0.5 * (on + hi))
    if h(y) <= 0.0:
        return lo, True, float(on)
    return y, False, float(on)


_NO_DIMPLE = 1e300  # h(x) below the dimple onset (F_B infinite; a finite stand-in keeps Brent's arithmetic)


PAPER_COMPONENT_NOTE = ("the paper's {what} (model-independent) used for the model {model!r}: flagged "
                        "paper_component, not trusted")


def _paper_component(scene, rec: dict, what: str) -> dict:
    """A component that knows only the paper produced ``rec`` for another model: flag it (validity.FLAGS)."""
    if not scene.paper_model:
        rec["flags"] = sorted(set(rec.get("flags") or ()) | {"paper_component"})
        note = PAPER_COMPONENT_NOTE.format(what=what, model=scene.model_name)
        rec["note"] = "; ".join(n for n in (rec.get("note") or "", note) if n)
    return rec


def _saddle_record(scene, x: float, cost: Cost) -> dict:
    """The record of `barrier --method saddle` (shell3d.records.barrier_record) on the scene's 3D mesh, of the
    scene's model at p/p_c(0) = x (p/p_c(model) = x / pc_scale), its cost (searches, seconds) counted and a note
    that says the mesh and the ratio to the axisymmetric F_B."""
    from shellbuckle.shell3d.records import MIN_EDGES_PER_ELASTIC_LENGTH, barrier_record, min_resolved_vertices

    ef = scene.effects
    y = x if scene.paper_model else x / pc_scale(scene)
    t0 = time.perf_counter()
    try:
        rec = dict(barrier_record("saddle", scene.gamma, scene.shell.nu, y, ef.saddle_mesh, scene.saddle_vertices,
                                  **model_kw(scene)))
    finally:
        cost.saddle_seconds += time.perf_counter() - t0
    seq = rec.get("sequence")  # the record's mesh sequence (or a fine and a coarse mesh)
    cost.saddle_barriers += len(seq) if seq else (2 if rec.get("n_vertices_coarse") else 1)
    if not _validated(rec) and (rec.get("is_saddle") is False or rec.get("n_negative") not in (None, 1)):
        rec["flags"] = sorted(set(rec.get("flags") or ()) | {"not_a_saddle"})  # validity.barrier cannot see it
    ratio = rec.get("ratio_to_axisym")
    rec["note"] = (f"3D saddle, {rec.get('n_vertices')} vertices, {rec.get('n_dimples', '?')} dimple(s), "
                   + (f"{ratio:.4f} x axisym" if isinstance(ratio, float) and math.isfinite(ratio) else "no F_B"))
    if rec.get("resolved") is False:
        rec["note"] += (f"; under-resolved: {rec['edges_per_elastic_length']:.2f} edges per elastic length < "
                        f"{MIN_EDGES_PER_ELASTIC_LENGTH}: effects.saddle_vertices >= "
                        f"{min_resolved_vertices(scene.gamma, ef.saddle_mesh)}")
    return rec


MODEL_BARRIERS = ("simulate", "saddle", "pogorelov")  # barrier models that follow a scene's model (fits: the paper's)


def barrier_component(scene, model: str) -> tuple[str, str]:
    """(the component that gives the barrier of ``model``, the model it computes with): the scene's model for
    the axisymmetric and 3D shell energies and the Pogorelov barrier (the model's own derivation, its ridge the
    paper's), "paper" for the paper's barrier fits num and app (flagged paper_component for another model)."""
    what = {"simulate": "axisymmetric shell energy", "saddle": "3D shell energy"}.get(model)
    if what is None:
        what = "Pogorelov barrier" if model == "pogorelov" else f"barrier fit {model}"
    return what, (scene.model_name if model in MODEL_BARRIERS else "paper")


def _api_barrier_record(scene, model: str, x: float, cost: Cost) -> dict:
    """The record of api.barrier (a fit model, the model's own Pogorelov barrier, or "simulate": the axisymmetric
    shell of the scene's model), its evaluation counted; the model's barriers at p/p_c(model) = x / pc_scale."""
    from shellbuckle import api

    if model == "simulate":
        cost.simulated_barriers += 1
    else:
        cost.barrier_evaluations += 1
    kw = {}
    if model in MODEL_BARRIERS and not scene.paper_model:
        kw = {"shell_model": scene.model, "model_params": dict(scene.model_params) or None}
        x = x / pc_scale(scene)
    b = api.barrier(x, scene.gamma, scene.shell.nu, model, tbar=scene.tbar,
                    exponent=scene.effects.exponent(model) if model in FIT_MODELS else None, **kw)
    note = "simulated barrier (axisym)" if model == "simulate" else ""
    if kw:
        note = "; ".join(n for n in (note, f"{b.model} at p/p_c(model) = {x:.6g}") if n)
    rec = {"F_B_over_YR2": b.F_B_over_YR0sq, "error_estimate": b.error_estimate,
           "flags": list(getattr(b, "flags", None) or ()), "converged": getattr(b, "converged", True),
           "note": note}
    if hasattr(b, "trusted"):
        rec["trusted"] = b.trusted
    return rec


def _barrier_record(scene, model: str, x: float, cost: Cost) -> dict:
    """The barrier record at p/p_c(0) = x, built as `barrier` builds it: api.barrier for the fits, the model's
    Pogorelov barrier and the axisymmetric simulation, shell3d.records.barrier_record (`barrier --method saddle`)
    for the 3D saddle (both with the scene's model); then validity.barrier.  A fit of another model's scene is
    flagged paper_component.  F_B_over_kT = F_B/(Y R0^2) * Y R0^2/kT."""
    rec = _saddle_record(scene, x, cost) if model == "saddle" else _api_barrier_record(scene, model, x, cost)
    what, used = barrier_component(scene, model)
    if _validated(rec) and (scene.paper_model or used != "paper"):
        return rec  # the builder's record as it is: its flags, its validity
    _paper_component(scene, rec, "barrier fit" if model in FIT_MODELS else what)
    return validity.barrier(rec)
def _validated(rec: dict) -> bool:
    """The record went through shellbuckle.validity already (its builder called it)."""
    return "flags" in rec and "trusted" in rec and "converged" in rec

