"""One entry point for a critical pressure under any criterion, as a JSON-ready record.

``pc_record(criterion, tbar, gamma, ...)`` is what `shellbuckle pc` prints and what
sweeps call per grid point.  Keys always present: tbar, gamma, criterion,
pc_ratio (p_c(T)/p_c(0)), q_star_over_q_el, l_star_over_l_el, l_star_over_R0,
boundary, and the validity: converged, flags, trusted (shellbuckle.validity.pc); further keys depend on the criterion (flows, nfev, seconds, note, ...).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shellbuckle.params import (  # noqa: F401 - the names are defined once, in params; api re-exports them
    ACTIVATION_CRITERIA,
    ALL_CRITERIA,
    BARRIER_MODELS,
    RG_CRITERIA,
    SIMULATION_CRITERIA,
)
from shellbuckle.rg.flow import Accuracy


def _contract_keys():
    from dataclasses import fields

    from shellbuckle.rg.contract import PcContract

    return tuple(f.name for f in fields(PcContract))


CONTRACT_KEYS = _contract_keys()


GAMMA_PAPER_MIN = 1e3  # the paper's shells (and its barrier fits) have gamma >= 1e3: below, p_c depends on gamma
PAPER_MODEL = "paper"


def regime_flags(gamma: float) -> tuple[set, list]:
    """(flags, notes) of an answer at this gamma from the paper's theory or fits: outside_validity below
    gamma = 1e3 (the one place this rule lives; api.pc_record and the scene-only activation rows use it)."""
    if gamma < GAMMA_PAPER_MIN:
        return {"outside_validity"}, [f"gamma = {gamma:.6g} < 1e3: outside the shallow-shell, universal regime of "
                                      "the paper (results depend on gamma, not on Tbar alone; l_el is not small "
                                      "against R0)"]
    return set(), []


def _compute(criterion, tbar, gamma, nu, ln_time_ratio, accuracy, barrier_model, model, model_params, options):
    """(result object, record) of one point: the one path of pc_record and critical_pressure."""
    from shellbuckle import errors, params

    tbar, gamma = params.check("tbar", tbar), params.check("gamma", gamma)
    nu, ln_time_ratio = params.check("nu", nu), params.check("ln_time_ratio", ln_time_ratio)
    if accuracy is not None and not isinstance(accuracy, Accuracy):
        raise errors.InputError(f"accuracy = {accuracy!r}: must be a shellbuckle.Accuracy (or None for the default)")
    accuracy = accuracy or Accuracy()
    if criterion not in ALL_CRITERIA:
        raise errors.InputError(f"criterion = {criterion!r}: must be one of {', '.join(ALL_CRITERIA)}")
    if barrier_model not in BARRIER_MODELS[:3]:
        raise errors.InputError(f"barrier_model = {barrier_model!r}: must be one of {', '.join(BARRIER_MODELS[:3])}")
    from shellbuckle.models import bind as bind_model

    kernels, model_keys = bind_model(model, model_params)  # (None, {}) for the paper: its records stay as they were
    flags, notes = set(), []
    mb = None  # a non-paper model's own Pogorelov barrier (barrier_model "pogorelov"; shellbuckle.barrier.model_pogorelov)
    if criterion in ACTIVATION_CRITERIA and model_keys and model_keys["model"] != PAPER_MODEL \
            and barrier_model == "pogorelov":
        from shellbuckle.barrier.model_pogorelov import bind

        mb = bind(model, model_params)
    if criterion in RG_CRITERIA:
        from shellbuckle.rg.criteria import critical_pressure as _rg_pc

        res = _rg_pc(tbar, gamma, criterion, accuracy, kernels=kernels, **options)
        rec = res.as_dict()
    elif criterion == "activation":
        from shellbuckle.barrier.activation import activation_pc, activation_record

        if mb is not None:
            from shellbuckle.barrier.model_pogorelov import activation_pc as model_activation_pc

            if options:
                raise errors.InputError(f"options {', '.join(sorted(options))}: not used by the model's Pogorelov "
                                        "activation")
            res = model_activation_pc(mb, tbar, nu, ln_time_ratio, gamma)
        else:
            res = activation_pc(tbar, nu, ln_time_ratio, barrier_model, gamma=gamma, **options)
        rec = activation_record(res, gamma)
    elif criterion in ("combined-dr", "combined-kn"):
        from dataclasses import asdict

        from shellbuckle.barrier.combined import combined_pc

        res = combined_pc(tbar, gamma, criterion.split("-")[1], nu, ln_time_ratio, accuracy, barrier_model,
                          kernels=kernels, model_barrier=mb, **options)
        rec = asdict(res)
    else:  # the thermal simulation (minutes): its record (critical_pressure gives it attribute access)
        from shellbuckle.simulate.scene import thermal_pc_record

        if options:
            raise errors.InputError(f"options {', '.join(sorted(options))}: not used by criterion 'simulation'")
        rec = thermal_pc_record(tbar, gamma, nu, model=model, model_params=model_params)
        res = None
    if mb is not None:
        rec["barrier"] = mb.component  # the model's own Pogorelov barrier (its ridge the paper's: the note says so)
        if mb.note:
            notes.append(mb.note)
    elif criterion in ACTIVATION_CRITERIA and model_keys and model_keys["model"] != PAPER_MODEL:
        flags.add("paper_component")  # the barrier fits are the paper's bare shell's (Eqs. bcT1-bcT2)
        notes.append(f"the activation part uses the paper's barrier fits (bare shell, Eqs. bcT1-bcT2): the model "
                     f"{model_keys['model']!r} does not enter it (paper_component); barrier_model 'pogorelov' "
                     "(--barrier-model pogorelov) uses the model's own Pogorelov barrier")
    if criterion not in SIMULATION_CRITERIA:
        f, n = regime_flags(gamma)
        flags |= f
        notes += n
    if flags:
        rec["flags"] = sorted(set(rec.get("flags") or ()) | flags)
    if notes:
        rec["note"] = "; ".join(n for n in [rec.get("note", "")] + notes if n)
    rec.update(model_keys)  # only with a model: the paper's records (and sweep rows) stay as they were
    return res, rec, accuracy


def _validated(rec: dict, criterion: str, accuracy: Accuracy) -> dict:
    from shellbuckle import validity

    rec = validity.pc(rec, accuracy.cutoff_factor)  # converged, flags, trusted
    missing = [k for k in CONTRACT_KEYS if k not in rec]
    if missing:
        raise RuntimeError(f"record for {criterion} lacks the contract keys {missing}")
    return rec


def pc_record(
    criterion: str,
    tbar: float,
    gamma: float,
    nu: float = 1.0 / 3.0,
    ln_time_ratio: float = 1.0,
    accuracy: Accuracy | None = None,
    barrier_model: str = "num",
    model: str | None = None,
    model_params: dict | None = None,
    **options,
) -> dict:
    """Critical pressure record for one (criterion, Tbar, gamma) point.

    ``model``: a built-in model name or a generated model folder (default: the paper's);
    ``model_params``: its parameters (defaults otherwise).  Both are recorded.
    Inputs are checked against shellbuckle.params.RANGES (InputError names the field);
    the record carries its validity: converged, flags, trusted (validity.pc), with
    ``outside_validity`` for gamma < 1e3 and ``paper_component`` for an activation or
    combined answer of another model (the barrier fits are the paper's)."""
    _, rec, accuracy = _compute(criterion, tbar, gamma, nu, ln_time_ratio, accuracy, barrier_model, model,
                                model_params, options)
    return _validated(rec, criterion, accuracy)


def pc_point(criterion: str, tbar: float, gamma: float, nu: float = 1.0 / 3.0, ln_time_ratio: float = 1.0,
             accuracy: Accuracy | None = None, barrier_model: str = "num", model: str | None = None,
             model_params: dict | None = None, **options):
    """(result object, record) of one point, on the one path of pc_record: for callers that reuse the
    result (a curve passes the D_R result on as the kappa criterion's bracket, and each p_c as the next
    point's hint)."""
    res, rec, accuracy = _compute(criterion, tbar, gamma, nu, ln_time_ratio, accuracy, barrier_model, model,
                                  model_params, options)
    return res, _validated(rec, criterion, accuracy)


# ----------------------------------------------------------------------------- the first functions a user calls
# (re-exported lazily as shellbuckle.critical_pressure, .flow, .barrier; docs/reference/api.md)


def critical_pressure(tbar: float, gamma: float = 1e8, criterion: str = "dr", accuracy: Accuracy | None = None,
                      nu: float = 1.0 / 3.0, ln_time_ratio: float = 1.0, barrier_model: str = "num",
                      model: str | None = None, model_params: dict | None = None, **options):
    """p_c(T)/p_c(0) of a shell at Tbar = kB T sqrt(gamma)/kappa and gamma = Y R0^2/kappa under ``criterion``.

    criterion: "dr" (D_R(q*) = 0, Eq. eq:bc0), "kn" (Kosmrlj-Nelson), "kappa"
    (kappa_R = 0), "activation" (F_B/kT = ln(t_exp/tau), Eq. bcT2, barrier_model
    num | app | pogorelov), "combined-dr" / "combined-kn" (Eq. bcT3) or "simulation"
    (the thermal simulation of issue 14, minutes per point; docs/notes/simulation/).  Returns the
    result object of that criterion; every one has ``pc_ratio`` (p_c(T)/p_c(0),
    p_c(0) = 4 sqrt(kappa Y)/R0^2) and the validity of the answer, the same as pc_record's:
    ``converged``, ``flags`` (sorted) and ``trusted`` (shellbuckle.validity).  The RG and combined
    results also carry q_star_over_q_el, l_star_over_l_el, l_star_over_R0 and boundary.  Inputs are
    checked against shellbuckle.params.RANGES (InputError names the field and the allowed range).
    """
    res, rec, accuracy = _compute(criterion, tbar, gamma, nu, ln_time_ratio, accuracy, barrier_model, model,
                                  model_params, options)
    rec = _validated(rec, criterion, accuracy)
    if res is None:
        from types import SimpleNamespace

        return SimpleNamespace(**rec)
    for k in ("converged", "flags", "trusted"):  # also on frozen results: the record's validity, nothing else
        object.__setattr__(res, k, rec[k])
    return res


def flow(tbar: float, gamma: float, p_ratio: float, accuracy: Accuracy | None = None, stop_at_buckling: bool = True,
         model: str | None = None, params: dict | None = None):
    """The renormalized flow kappa_R/kappa, Y_R/Y, p_R/p_c(0), D_R R0^2/Y over x = q/q_el (Eq. BetaFunctionsR).

    A :class:`shellbuckle.rg.flow.Trajectory` (arrays x, k, y, P, d and a summary),
    from the cutoff Lambda down to q = pi/R0, or to where D_R reaches the buckling
    threshold (stop_at_buckling).  ``model``/``params``: a built-in model or generated folder and its
    parameters (default: the paper's); the trajectory's ``model`` then names both.
    Plot it with :func:`shellbuckle.plots.flow_figure`.
    """
    from shellbuckle import models
    from shellbuckle import params as ranges
    from shellbuckle.rg.flow import renormalized_flow

    tbar, gamma, p_ratio = ranges.check("tbar", tbar), ranges.check("gamma", gamma), ranges.check("p_ratio", p_ratio)
    kernels, keys = models.bind(model, params)
    tr = renormalized_flow(tbar, gamma, p_ratio, accuracy or Accuracy(), stop_at_buckling=stop_at_buckling,
                           kernels=kernels)
    tr.model = keys
    return tr


@dataclass(frozen=True)
class Barrier:
    """Single-dimple energy barrier F_B at p = p_ratio p_c (p_c(0) for the paper's shell, the model's classical p_c
    for another: the unit of `shellbuckle barrier --model`).

    F_B_over_YR0sq: F_B/(Y R0^2); F_B_over_kT: F_B/(kB T) (None without tbar), with
    kB T/(Y R0^2) = Tbar gamma^(-3/2); error_estimate: absolute error of F_B/(Y R0^2)
    (the Richardson estimate of the simulation; None for the fits, whose error is
    that of the fit, docs/notes/barrier-models.md); detail: the simulation's BarrierResult;
    converged, flags, trusted: the validity of the answer (shellbuckle.validity.barrier).
    """

    model: str
    p_ratio: float
    gamma: float
    nu: float
    F_B_over_YR0sq: float | None
    F_B_over_kT: float | None = None
    error_estimate: float | None = None
    detail: object = field(default=None, repr=False, compare=False)
    converged: bool = True
    flags: tuple = ()
    trusted: bool = True


def barrier(p_ratio: float, gamma: float, nu: float = 1.0 / 3.0, model: str = "num", tbar: float | None = None,
            exponent: float | None = None, shell_model: str | None = None, model_params: dict | None = None) -> Barrier:
    """F_B of one dimple at p/p_c(0) = p_ratio: a fit (num | app | pogorelov, Eqs. eq:FBarrnum, eq:fapp,
    FbarrTh) or the project's axisymmetric simulation (simulate, 0.1-15 s; docs/notes/axisym-barrier.md).

    p_ratio > 0 (at p = 0 there is no barrier to cross: F_B is infinite) and tbar > 0 if given
    (F_B/kT); a value that is not finite (F_B/kT beyond 1.8e308 at a tiny tbar) is None with the
    flag ``nonfinite``; a fit used outside its nu or p range carries ``outside_validity``.

    ``shell_model``, ``model_params``: the shell's model (a built-in name or a generated folder; default the
    paper's) and its parameters; p_ratio is then p/p_c(model), the model's classical p_c.  model="pogorelov":
    the model's own Pogorelov barrier (shellbuckle.barrier.model_pogorelov; its ridge energy the paper's),
    ``model`` of the result "pogorelov(<name>; paper ridge)", F_B None with ``no_answer`` where the model has no
    barrier (the dimple never lowers the enthalpy); model="simulate": the model's axisymmetric shell
    ("simulate(<name>)").  The fits are the paper's shell's: with another model they are refused."""
    import math

    from shellbuckle import errors, params, validity

    if model not in BARRIER_MODELS:
        raise errors.InputError(f"model = {model!r}: must be one of {', '.join(BARRIER_MODELS)}")
    nu = params.check("nu", nu)
    if tbar is not None:
        tbar = params.check("tbar", tbar)
        if tbar == 0.0:
            raise errors.InputError("tbar = 0.0: F_B/kT is infinite at T = 0; give tbar > 0, or leave it out for "
                                    "F_B/(Y R0^2) alone")
    detail = err = None
    rec: dict = {"flags": set()}
    mb = _model_barrier(model, shell_model, model_params)
    if isinstance(mb, tuple):  # the model's axisymmetric shell (p_ratio in units of the model's p_c)
        p_ratio = params.check("barrier_p_ratio", p_ratio, "p_ratio")
        gamma = params.check("barrier_gamma", gamma, "gamma")
        from shellbuckle.barrier import axisym

        detail = axisym.barrier(gamma, nu, p_ratio, model=mb[1], model_params=mb[2])
        fy, err = detail.F_B_over_YR2, detail.error_estimate
        rec["flags"] |= set(getattr(detail, "flags", None) or ())
        rec["converged"] = bool(getattr(detail, "converged", True))
        model = f"simulate({mb[1]})"
    elif mb is not None:
        from shellbuckle.barrier.fits import POG_MAX_P_RATIO
        from shellbuckle.barrier.model_pogorelov import barrier as model_barrier

        p_ratio = params.check("fit_p_ratio", p_ratio, "p_ratio")
        gamma = params.check("gamma", gamma)
        x = p_ratio * mb.classical_pc_ratio  # p/p_c(0): the model barrier's unit
        fy = model_barrier(mb, x, gamma, nu)
        fy = fy if math.isfinite(fy) else None
        if not p_ratio < POG_MAX_P_RATIO:
            rec["flags"].add("outside_validity")  # Pogorelov's dimple holds for p < 0.8 p_c (the model's)
        if gamma < GAMMA_PAPER_MIN:
            rec["flags"].add("outside_validity")
        model = mb.component
    elif model == "simulate":
        p_ratio = params.check("barrier_p_ratio", p_ratio, "p_ratio")
        gamma = params.check("barrier_gamma", gamma, "gamma")
        from shellbuckle.barrier import axisym

        detail = axisym.barrier(gamma, nu, p_ratio)
        fy, err = detail.F_B_over_YR2, detail.error_estimate
        rec["flags"] |= set(getattr(detail, "flags", None) or ())
        rec["converged"] = bool(getattr(detail, "converged", True))
        if getattr(detail, "resolved", None) is False:
            rec["resolved"] = False
    else:
        from shellbuckle.barrier.fits import FIT_NU_MAX, FIT_NU_MIN, POG_MAX_P_RATIO
        from shellbuckle.barrier.fits import barrier as fit_barrier

        p_ratio = params.check("fit_p_ratio", p_ratio, "p_ratio")
        gamma = params.check("gamma", gamma)
        fy = float(fit_barrier(p_ratio, gamma, nu, model, exponent=exponent))
        if model != "pogorelov" and not FIT_NU_MIN <= nu <= FIT_NU_MAX:
            rec["flags"].add("outside_validity")  # the fits were simulated for 0.05 <= nu <= 0.5
        if model == "pogorelov" and not p_ratio < POG_MAX_P_RATIO:
            rec["flags"].add("outside_validity")  # Pogorelov's dimple holds for p/p_c < 0.8 (Eq. PogSection)
        if gamma < GAMMA_PAPER_MIN:
            rec["flags"].add("outside_validity")  # the fits come from shells with gamma >= 1e3
    fkT = None
    if tbar is not None and fy is not None:
        from generated import classical as _cl

        fkT = fy * _cl.YR2_over_kT(gamma, tbar)
        if not math.isfinite(fkT):
            rec["flags"].add("nonfinite")
            fkT = None
    rec.update(F_B_over_YR0sq=fy, error_estimate=err)
    rec = validity.barrier(rec, "F_B_over_YR0sq")
    return Barrier(model, float(p_ratio), float(gamma), float(nu), rec["F_B_over_YR0sq"], fkT,
                   rec["error_estimate"], detail, rec["converged"], tuple(rec["flags"]), rec["trusted"])


def _model_barrier(model: str, shell_model, model_params):
    """The shell model's own Pogorelov barrier for model="pogorelov" (None for the paper's shell)."""
    from shellbuckle import errors

    if shell_model is None and not model_params:
        return None
    from shellbuckle.models import load

    m = load(shell_model)
    m.resolve(model_params)
    if m.name == PAPER_MODEL and not model_params:
        return None
    if model == "simulate":
        return ("simulate", m.name, m.resolve(model_params), m.classical_pc_ratio(model_params))
    if model != "pogorelov":
        raise errors.InputError(f"model = {model!r} with shell_model = {m.name!r}: the barrier fits are the paper's "
                                "shell's; model = 'pogorelov' (the model's own Pogorelov barrier) or 'simulate' (its "
                                "axisymmetric shell) follow the model")
    from shellbuckle.barrier.model_pogorelov import bind

    return bind(shell_model, model_params)
