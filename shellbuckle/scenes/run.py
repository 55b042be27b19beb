"""run_scene: compute what a scene asks for (and nothing else), one row per answer, each from its record."""

from __future__ import annotations

import contextlib
import functools
import math
import time
import types
import warnings

from generated import classical as _cl
from shellbuckle import api, validity
from shellbuckle.rg import flow as _flow
from shellbuckle.scenes.checks import SceneWarning, _safe
from shellbuckle.scenes.records import (
    _ROW_ERRORS,
    _barrier_record,
    _computed,
    _failure,
    _pc_record,
    _simulated_activation_pc,
    barrier_component,
    pc_scale,
    scene_trajectory,
)
from shellbuckle.scenes.results import BarrierEntry, Cost, CriticalPressureEntry, FlowEntry, SceneResult
from shellbuckle.scenes.units import K_B

FLOW_POINTS = 101  # points kept of a flow's trajectory in a result


@contextlib.contextmanager
def _timed(entry):
    t0 = time.perf_counter()
    yield
    entry.seconds = time.perf_counter() - t0


def _fill_lengths(e: CriticalPressureEntry, scene, x_star):
    if x_star is None or not (math.isfinite(x_star) and x_star > 0):
        return
    sh = scene.shell
    e.q_star_over_q_el = float(x_star)
    e.l_star_over_l_el = 1.0 / x_star
    e.l_star_over_R0 = _flow.boundary_x(scene.gamma) / x_star
    if sh.physical:
        e.q_star_per_m = x_star * _cl.qel_R0(scene.gamma) / sh.R0
        e.l_star_m = sh.l_el / x_star


def _pc_Pa(scene, x):
    return None if x is None or not scene.shell.physical else x * scene.shell.pc0


def _from_record(e: CriticalPressureEntry, rec: dict, scene, shared: dict | None = None) -> None:
    """Copy a critical-pressure record into a scene row (the record's own numbers, flags and validity)."""
    rec = validity.pc(rec, scene.accuracy.cutoff_factor) if "trusted" not in rec else rec
    e.pc_ratio, e.boundary = rec["pc_ratio"], rec.get("boundary")
    e.flags, e.converged, e.trusted = list(rec["flags"]), rec["converged"], rec["trusted"]
    e.note = rec.get("note") or ""
    e.flows = int(rec.get("flows") or 0) - int((shared or {}).get("flows") or 0)
    e.rhs_evaluations = int(rec.get("nfev") or 0) - int((shared or {}).get("nfev") or 0)
    _fill_lengths(e, scene, rec.get("q_star_over_q_el"))
    e.pc_Pa = _pc_Pa(scene, e.pc_ratio)


def _barrier_entry(scene, model: str, x: float, cost: Cost) -> BarrierEntry:
    co, t0 = scene.conditions, time.perf_counter()
    kT = K_B * co.temperature if co.temperature is not None else None
    try:
        rec = _barrier_record(scene, model, x, cost)
    except _ROW_ERRORS as exc:
        rec = validity.barrier({"F_B_over_YR2": None, **_failure(exc)})
    fy = rec["F_B_over_YR2"]
    fkT = None if fy is None else _safe(lambda: fy * _cl.YR2_over_kT(scene.gamma, scene.tbar))
    if fkT is not None and not math.isfinite(fkT):
        fkT = None
    t_ratio = None if fkT is None else (math.exp(fkT) if fkT < 700.0 else math.inf)
    what, used = barrier_component(scene, model)
    return BarrierEntry(
        model, x, _pc_Pa(scene, x), fy, fkT, fkT * kT if (kT and fkT is not None) else None, fkT, t_ratio,
        co.tau * t_ratio if (co.tau is not None and t_ratio is not None) else None,
        (fkT <= co.ln_time_ratio) if fkT is not None else None, rec.get("error_estimate"), rec.get("note") or "",
        time.perf_counter() - t0, list(rec["flags"]), rec["converged"], rec["trusted"],
        x if scene.paper_model else _safe(lambda: x / pc_scale(scene)), scene.model_name,
        dict(scene.model_params), {what: used},
    )


def _flow_entry(scene, x: float) -> FlowEntry:
    tr = scene_trajectory(scene, x)
    sm = tr.summary
    step = max(1, math.ceil(len(tr.x) / FLOW_POINTS))
    idx = list(range(0, len(tr.x), step))
    if idx and idx[-1] != len(tr.x) - 1:
        idx.append(len(tr.x) - 1)
    keys = ("x_end", "k_end", "y_end", "P_end", "min_r", "x_min_r")
    rec = validity.flow({"status": sm.status, "value_keys": keys, **{k: getattr(sm, k) for k in keys}})
    return FlowEntry(
        x, _pc_Pa(scene, x), sm.status, sm.status in ("stopped", "singular"), rec["x_end"], rec["k_end"],
        rec["y_end"], rec["P_end"], rec["min_r"], rec["x_min_r"], sm.nfev,
        *([float(getattr(tr, a)[i]) for i in idx] for a in ("x", "k", "P", "y", "d")),
        flags=list(rec["flags"]), converged=rec["converged"], trusted=rec["trusted"],
    )


# ----------------------------------------------------------------------------- the rows
# A critical-pressure row's builder: (scene, cost, rg, name) -> (record, shared, label); ``rg`` holds the scene's
# renormalization-only records (reused by its combined rows), ``shared`` the record whose flows a row reuses.


def _rg_row(scene, cost, rg, crit):
    """A renormalization-only criterion (dr | kn | kappa): api.pc_record, kept for the scene's combined rows."""
    rec = _computed(lambda: _pc_record(scene, crit), crit, scene)
    if rec.get("pc_ratio") is not None:
        rg[crit] = rec
    return rec, None, f"pc:{crit}"


def _scene_only_activation(scene, cost, model) -> dict:
    """The record of activation "simulate" or "saddle" (no `pc` criterion of their own): the root of
    records._simulated_activation_pc (the scene's model's axisymmetric or 3D shell; a model the closed-surface
    solvers refuse, e.g. kappa6, makes the row an error row naming why), with the gamma rule of api.pc_record
    (api.regime_flags)."""
    root, flags, note = _simulated_activation_pc(scene, cost, model == "saddle")
    rf, rn = api.regime_flags(scene.gamma)  # the same gamma rule as pc_record's
    rec = {"tbar": scene.tbar, "gamma": scene.gamma, "criterion": f"activation-{model}",
           "pc_ratio": root, "q_star_over_q_el": None, "l_star_over_l_el": None,
           "l_star_over_R0": None, "boundary": None, "flags": sorted(set(flags) | rf),
           "note": "; ".join(x for x in [note] + rn if x)}
    return rec


def _activation_row(scene, cost, rg, model):
    """Thermal activation with one barrier model: api.pc_record for the fits, the scene-only root otherwise."""
    if model in ("simulate", "saddle"):
        rec = _computed(lambda: _scene_only_activation(scene, cost, model), f"activation-{model}", scene)
    else:
        cost.activation_solves += 1
        rec = _computed(lambda: _pc_record(scene, "activation", barrier_model=model,
                                           exponent=scene.effects.exponent(model)), "activation", scene)
    return rec, None, f"pc:activation-{model}"


def _combined_row(scene, cost, rg, cc):
    """A combined criterion: api.pc_record with the scene's own RG record of the same criterion (not computed
    twice); the row's flows are those beyond the shared record's."""
    ef = scene.effects
    base = cc.split("-", 1)[1]
    shared = rg.get(base)
    opts = {"tbar_mode": ef.combination_tbar_mode, "exponent": ef.exponent(ef.combination_barrier)}
    if shared is not None:
        opts["rg_result"] = types.SimpleNamespace(**shared)
    rec = _computed(lambda: _pc_record(scene, cc, barrier_model=ef.combination_barrier, **opts), cc, scene)
    label = f"pc:{cc}" + (f" (q* of pc:{base})" if shared is not None else "")
    return rec, (shared if rec.get("flows") else None), label


def _simulation_row(scene, cost, rg, sim):
    """The thermal simulation (api.pc_record "simulation"): ramps on the scene's model's triangulated shell
    (shellbuckle.simulate.scene.thermal_pc); a model the triangulated shell refuses (kappa6) is an error row."""
    rec = _computed(lambda: _pc_record(scene, "simulation"), "simulation", scene)
    cost.simulated_steps += int(rec.get("steps") or 0)
    if rec.get("pc_ratio") is not None:
        rec.pop("trusted", None)
    return rec, None, f"pc:simulation-{sim}"


def _pc_rows(ef):
    """(effect, criterion, barrier model, builder, name) of every critical-pressure row, in the table's order."""
    yield from (("renormalization", c, None, _rg_row, c) for c in ef.renormalization)
    yield from (("activation", f"activation-{m}", m, _activation_row, m) for m in ef.activation)
    yield from (("combination", c, ef.combination_barrier, _combined_row, c) for c in ef.combination)
    yield from (("simulation", f"simulation-{s}", None, _simulation_row, s) for s in ef.simulation)


def _pc_components(scene, e: CriticalPressureEntry) -> dict:
    """The components of a critical-pressure row and the model each computed with: the RG flow the scene's
    model, a barrier records.barrier_component, the thermal simulation the scene's model (shellbuckle.simulate.scene)."""
    out = {}
    if e.effect in ("renormalization", "combination"):
        out["RG flow"] = scene.model_name
    if e.effect in ("activation", "combination"):
        what, used = barrier_component(scene, e.barrier_model)
        out[what] = used
    if e.effect == "simulation":
        out["thermal simulation (triangulated shell)"] = scene.model_name
    return out


def _pc_entry(scene, cost, rg, e: CriticalPressureEntry, build, name):
    with _timed(e):
        rec, shared, label = build(scene, cost, rg, name)
        _from_record(e, rec, scene, shared)
    e.shell_model, e.model_params, e.components = scene.model_name, dict(scene.model_params), _pc_components(scene, e)
    return e, label


def _barrier_row(scene, model: str, x: float, cost: Cost):
    return _barrier_entry(scene, model, x, cost), f"barrier:{model}@p/p_c(0)={x:.6g}"


def _flow_row(scene, x: float):
    return _flow_entry(scene, x), f"flow@p/p_c(0)={x:.6g}"


def _rows(scene, cost):
    """(the SceneResult list it goes into, build() -> (entry, cost label)) of every row the scene asks for, in the
    order of its table: critical pressures (outputs pc, q_star, l_star), barriers (barrier, kramers_time) of each
    activation model at each scene pressure, flows (flow) at each scene pressure.  Built one after the other: a
    combined row sees the RG rows before it."""
    ef, rg = scene.effects, {}  # rg: the scene's RG records, reused by its combined criteria
    if scene.wants_pc:
        for effect, criterion, model, build, name in _pc_rows(ef):
            e = CriticalPressureEntry(effect, criterion, model, None, None)
            yield "critical_pressures", functools.partial(_pc_entry, scene, cost, rg, e, build, name)
    if "barrier" in scene.outputs or "kramers_time" in scene.outputs:
        for model in ef.activation:
            for x in scene.p_ratios:
                yield "barriers", functools.partial(_barrier_row, scene, model, x, cost)
    if "flow" in scene.outputs:
        for x in scene.p_ratios:
            yield "flows", functools.partial(_flow_row, scene, x)


def _cost_of(entry) -> tuple[int, int]:
    """(flows, RHS evaluations) a row reports: a critical pressure its record's, a flow row one flow."""
    if isinstance(entry, CriticalPressureEntry):
        return entry.flows, entry.rhs_evaluations
    if isinstance(entry, FlowEntry):
        return 1, entry.rhs_evaluations
    return 0, 0


# ----------------------------------------------------------------------------- the scene


def _parameters(scene) -> dict:
    """The scene's derived parameters (SceneResult.parameters): SI values where the shell is physical, else None."""
    sh, co, gamma = scene.shell, scene.conditions, scene.gamma
    kT = K_B * co.temperature if co.temperature is not None else None
    return {
        "nu": sh.nu, "gamma": gamma, "tbar": scene.tbar, "E_Pa": sh.E, "h_m": sh.h,
        "kappa_J": sh.kappa, "Y_N_per_m": sh.Y, "R0_m": sh.R0,
        "temperature_K": co.temperature, "kT_J": kT, "kappa_over_kT": sh.kappa / kT if kT else None,
        "tbar_scaling_kTR0_over_Eh4": sh.tbar_scaling(co.temperature) if co.temperature else None,
        "pc0_Pa": sh.pc0, "l_el_m": sh.l_el, "l_el_over_R0": _cl.boundary_x(gamma),
        "ln_time_ratio": co.ln_time_ratio, "tau_s": co.tau,
        "pressures_Pa": list(co.pressures) if co.pressures else (
            [x * sh.pc0 for x in co.p_ratios] if sh.physical else None),
        "p_ratios": list(scene.p_ratios),
        "model": scene.model_name, "model_params": dict(scene.model_params),
    }


def _merged_warnings(said: list, caught) -> list:
    """The scene's own warnings (Scene.check) first, then those its computation raised, each once."""
    out = []
    for w in caught:
        msg = str(w.message)
        if "barrier fit is for nu" in msg and any("barrier fit" in m for m in said):
            continue  # already said by Scene.check
        if msg not in out:
            out.append(msg)
    return said + [m for m in out if m not in said]


def run_scene(scene) -> SceneResult:
    """Compute what the scene asks for (and nothing else): one loop over its rows (_rows); the cost is what each
    row's record reports."""
    t_start = time.perf_counter()
    warn_list = scene.check()
    for w in warn_list:
        warnings.warn(w, SceneWarning, stacklevel=2)
    res = SceneResult(
        name=scene.name, description=scene.description, source=scene.source, outputs=list(scene.outputs),
        parameters=_parameters(scene), assumptions=list(scene.assumptions),
    )
    cost = res.cost
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for into, build in _rows(scene, cost):
            entry, label = build()
            getattr(res, into).append(entry)
            cost.computed.append(label)
            flows, rhs = _cost_of(entry)
            cost.flows += flows
            cost.rhs_evaluations += rhs
    res.warnings = _merged_warnings(warn_list, caught)
    cost.seconds = time.perf_counter() - t_start
    return res
