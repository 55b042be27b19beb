"""run_scene: compute what a scene asks for (and nothing else), one row per answer, each from its record."""

from __future__ import annotations

import contextlib
import math
import time
import types
import warnings

from generated import classical as _cl
from shellbuckle import api, validity
from shellbuckle.scenes.checks import SceneWarning, _safe
from shellbuckle.scenes.records import (
    _ROW_ERRORS, _barrier_record, _computed, _failure, _paper_component, _pc_record, _simulated_activation_pc,
    scene_trajectory,
)
from shellbuckle.rg import flow as _flow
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
    return BarrierEntry(
        model, x, _pc_Pa(scene, x), fy, fkT, fkT * kT if (kT and fkT is not None) else None, fkT, t_ratio,
        co.tau * t_ratio if (co.tau is not None and t_ratio is not None) else None,
        (fkT <= co.ln_time_ratio) if fkT is not None else None, rec.get("error_estimate"), rec.get("note") or "",
        time.perf_counter() - t0, list(rec["flags"]), rec["converged"], rec["trusted"],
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


def run_scene(scene) -> SceneResult:
    """Compute what the scene asks for (and nothing else)."""
    t_start = time.perf_counter()
    sh, co, ef = scene.shell, scene.conditions, scene.effects
    gamma, tbar, L = scene.gamma, scene.tbar, co.ln_time_ratio
    kT = K_B * co.temperature if co.temperature is not None else None
    warn_list = scene.check()
    for w in warn_list:
        warnings.warn(w, SceneWarning, stacklevel=2)
    parameters = {
        "nu": sh.nu, "gamma": gamma, "tbar": tbar, "E_Pa": sh.E, "h_m": sh.h,
        "kappa_J": sh.kappa, "Y_N_per_m": sh.Y, "R0_m": sh.R0,
        "temperature_K": co.temperature, "kT_J": kT, "kappa_over_kT": sh.kappa / kT if kT else None,
        "tbar_scaling_kTR0_over_Eh4": sh.tbar_scaling(co.temperature) if co.temperature else None,
        "pc0_Pa": sh.pc0, "l_el_m": sh.l_el, "l_el_over_R0": _cl.boundary_x(gamma),
        "ln_time_ratio": L, "tau_s": co.tau,
        "pressures_Pa": list(co.pressures) if co.pressures else ([x * sh.pc0 for x in co.p_ratios] if sh.physical else None),
        "p_ratios": list(scene.p_ratios),
        "model": scene.model_name, "model_params": dict(scene.model_params),
    }
    res = SceneResult(
        name=scene.name, description=scene.description, source=scene.source, outputs=list(scene.outputs),
        parameters=parameters, assumptions=list(scene.assumptions),
    )
    cost = res.cost
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rg = {}  # the scene's RG records, reused by its combined criteria
        if scene.wants_pc:
            for crit in ef.renormalization:
                e = CriticalPressureEntry("renormalization", crit, None, None, None)
                with _timed(e):
                    rec = _computed(lambda: _pc_record(scene, crit), crit, scene)
                    _from_record(e, rec, scene)
                if rec.get("pc_ratio") is not None:
                    rg[crit] = rec
                cost.computed.append(f"pc:{crit}")
                res.critical_pressures.append(e)
            for model in ef.activation:
                e = CriticalPressureEntry("activation", f"activation-{model}", model, None, None)
                with _timed(e):
                    if model in ("simulate", "saddle"):  # scene-only: no `pc` criterion of its own

                        def sim(model=model):
                            root, flags, note = _simulated_activation_pc(scene, cost, model == "saddle")
                            rf, rn = api.regime_flags(gamma)  # the same gamma rule as pc_record's
                            rec = {"tbar": tbar, "gamma": gamma, "criterion": f"activation-{model}",
                                   "pc_ratio": root, "q_star_over_q_el": None, "l_star_over_l_el": None,
                                   "l_star_over_R0": None, "boundary": None, "flags": sorted(set(flags) | rf),
                                   "note": "; ".join(x for x in [note] + rn if x)}
                            what = "3D shell energy" if model == "saddle" else "axisymmetric shell energy"
                            return _paper_component(scene, rec, what)

                        rec = _computed(sim, f"activation-{model}", scene)
                    else:
                        cost.activation_solves += 1
                        rec = _computed(lambda model=model: _pc_record(
                            scene, "activation", barrier_model=model, exponent=ef.exponent(model)),
                            "activation", scene)
                    _from_record(e, rec, scene)
                cost.computed.append(f"pc:activation-{model}")
                res.critical_pressures.append(e)
            for cc in ef.combination:
                base = cc.split("-", 1)[1]
                e = CriticalPressureEntry("combination", cc, ef.combination_barrier, None, None)
                shared = rg.get(base)  # the scene's own RG record of the same criterion: not computed twice
                opts = {"tbar_mode": ef.combination_tbar_mode, "exponent": ef.exponent(ef.combination_barrier)}
                if shared is not None:
                    opts["rg_result"] = types.SimpleNamespace(**shared)
                with _timed(e):
                    rec = _computed(lambda cc=cc, opts=opts: _pc_record(
                        scene, cc, barrier_model=ef.combination_barrier, **opts), cc, scene)
                    _from_record(e, rec, scene, shared if rec.get("flows") else None)
                cost.computed.append(f"pc:{cc}" + (f" (q* of pc:{base})" if shared is not None else ""))
                res.critical_pressures.append(e)
            for sim in ef.simulation:
                e = CriticalPressureEntry("simulation", f"simulation-{sim}", None, None, None)
                with _timed(e):
                    rec = _computed(lambda: _pc_record(scene, "simulation"), "simulation", scene)
                    cost.simulated_steps += int(rec.get("steps") or 0)
                    if rec.get("pc_ratio") is not None:
                        _paper_component(scene, rec, "thermal simulation of the shell")
                        rec.pop("trusted", None)
                    _from_record(e, rec, scene)
                cost.computed.append(f"pc:simulation-{sim}")
                res.critical_pressures.append(e)
            for e in res.critical_pressures:
                cost.flows += e.flows
                cost.rhs_evaluations += e.rhs_evaluations

        if "barrier" in scene.outputs or "kramers_time" in scene.outputs:
            for model in ef.activation:
                for x in scene.p_ratios:
                    res.barriers.append(_barrier_entry(scene, model, x, cost))
                    cost.computed.append(f"barrier:{model}@p/p_c(0)={x:.6g}")

        if "flow" in scene.outputs:
            for x in scene.p_ratios:
                f = _flow_entry(scene, x)
                res.flows.append(f)
                cost.flows += 1
                cost.rhs_evaluations += f.rhs_evaluations
                cost.computed.append(f"flow@p/p_c(0)={x:.6g}")
    for w in caught:
        msg = str(w.message)
        if "barrier fit is for nu" in msg and any("barrier fit" in m for m in warn_list):
            continue  # already said by Scene.check
        if msg not in res.warnings:
            res.warnings.append(msg)
    res.warnings = warn_list + [m for m in res.warnings if m not in warn_list]
    cost.seconds = time.perf_counter() - t_start
    return res
