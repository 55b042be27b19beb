"""One entry point for a critical pressure under any criterion, as a JSON-ready record.

``pc_record(criterion, tbar, gamma, ...)`` is what `shellbuckle pc` prints and what
sweeps call per grid point.  Keys always present: tbar, gamma, criterion,
pc_ratio (p_c(T)/p_c(0)), q_star_over_q_el, l_star_over_l_el, l_star_over_R0,
boundary, and the validity: converged, flags, trusted (shellbuckle.validity.pc); further keys depend on the criterion (flows, nfev, seconds, note, ...).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shellbuckle.rg.flow import Accuracy

RG_CRITERIA = ("dr", "kn", "kappa")
ACTIVATION_CRITERIA = ("activation", "combined-dr", "combined-kn")
SIMULATION_CRITERIA = ("simulation",)  # shellbuckle.simulate.scene.thermal_pc (minutes per point)
ALL_CRITERIA = RG_CRITERIA + ACTIVATION_CRITERIA + SIMULATION_CRITERIA


def _contract_keys():
    from dataclasses import fields

    from shellbuckle.rg.contract import PcContract

    return tuple(f.name for f in fields(PcContract))


CONTRACT_KEYS = _contract_keys()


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
    Inputs are checked against shellbuckle.errors.RANGES (InputError names the field);
    the record carries its validity: converged, flags, trusted (validity.pc)."""
    from shellbuckle import errors, validity

    accuracy = accuracy or Accuracy()
    tbar, gamma = errors.check("tbar", tbar), errors.check("gamma", gamma)
    nu, ln_time_ratio = errors.check("nu", nu), errors.check("ln_time_ratio", ln_time_ratio)
    kernels, model_keys = None, {}
    if model is not None or model_params:
        from shellbuckle.models import load

        m = load(model)
        kernels = m.kernels(model_params)
        values = m.resolve(model_params)
        model_keys = {"model": m.name, "model_params": values, "classical_pc_ratio": m.classical_pc_ratio(values)}
    if criterion in RG_CRITERIA:
        from shellbuckle.rg.criteria import critical_pressure

        rec = critical_pressure(tbar, gamma, criterion, accuracy, kernels=kernels).as_dict()
    elif criterion == "activation":
        from shellbuckle.barrier.activation import activation_pc_record

        rec = activation_pc_record(tbar, gamma, nu, ln_time_ratio, barrier_model, **options)
        if model_keys:
            rec["note"] = "; ".join(n for n in (rec.get("note", ""), "activation uses the paper's barrier fits "
                                                "(bare shell, Eqs. bcT1-bcT2): the model does not enter") if n)
    elif criterion in ("combined-dr", "combined-kn"):
        from shellbuckle.barrier.combined import combined_pc_record

        rec = combined_pc_record(
            tbar, gamma, criterion.split("-")[1], nu=nu, ln_time_ratio=ln_time_ratio,
            accuracy=accuracy, barrier_model=barrier_model, kernels=kernels, **options,
        )
    elif criterion == "simulation":
        from shellbuckle.simulate.scene import thermal_pc_record

        rec = thermal_pc_record(tbar, gamma, nu)
    else:
        raise errors.InputError(f"criterion = {criterion!r}: must be one of {', '.join(ALL_CRITERIA)}")
    rec.update(model_keys)  # only with a model: the paper's records (and sweep rows) stay as they were
    if model_keys and model_keys["model"] != "paper" and criterion in ACTIVATION_CRITERIA:
        rec["flags"] = sorted(set(rec.get("flags") or ()) | {"paper_component"})  # the barrier fits are the paper's
    rec = validity.pc(rec, accuracy.cutoff_factor)  # converged, flags, trusted
    missing = [k for k in CONTRACT_KEYS if k not in rec]
    if missing:
        raise RuntimeError(f"record for {criterion} lacks the contract keys {missing}")
    return rec


# ----------------------------------------------------------------------------- the first functions a user calls
# (re-exported lazily as shellbuckle.critical_pressure, .flow, .barrier; docs/api.md)


def critical_pressure(tbar: float, gamma: float = 1e8, criterion: str = "dr", accuracy: Accuracy | None = None,
                      nu: float = 1.0 / 3.0, ln_time_ratio: float = 1.0, barrier_model: str = "num", **options):
    """p_c(T)/p_c(0) of a shell at Tbar = kB T sqrt(gamma)/kappa and gamma = Y R0^2/kappa under ``criterion``.

    criterion: "dr" (D_R(q*) = 0, Eq. eq:bc0), "kn" (Kosmrlj-Nelson), "kappa"
    (kappa_R = 0), "activation" (F_B/kT = ln(t_exp/tau), Eq. bcT2, barrier_model
    num | app | pogorelov), "combined-dr" / "combined-kn" (Eq. bcT3) or "simulation"
    (the thermal simulation of issue 14, minutes per point; docs/simulation.md).  Returns the
    result object of that criterion; every one has ``pc_ratio`` (p_c(T)/p_c(0),
    p_c(0) = 4 sqrt(kappa Y)/R0^2).  The RG and combined results also carry
    q_star_over_q_el, l_star_over_l_el, l_star_over_R0 and boundary.  Inputs are checked
    against shellbuckle.errors.RANGES (InputError names the field and the allowed range).
    """
    from shellbuckle import errors

    accuracy = accuracy or Accuracy()
    tbar, gamma = errors.check("tbar", tbar), errors.check("gamma", gamma)
    nu, ln_time_ratio = errors.check("nu", nu), errors.check("ln_time_ratio", ln_time_ratio)
    if criterion in RG_CRITERIA:
        from shellbuckle.rg.criteria import critical_pressure as _rg_pc

        return _rg_pc(tbar, gamma, criterion, accuracy, **options)
    if criterion == "activation":
        from shellbuckle.barrier.activation import activation_pc

        return activation_pc(tbar, nu, ln_time_ratio, barrier_model, gamma=gamma, **options)
    if criterion in ("combined-dr", "combined-kn"):
        from shellbuckle.barrier.combined import combined_pc

        return combined_pc(tbar, gamma, criterion.split("-")[1], nu, ln_time_ratio, accuracy, barrier_model, **options)
    if criterion in SIMULATION_CRITERIA:  # the thermal simulation (minutes): its record, with attribute access
        from types import SimpleNamespace

        return SimpleNamespace(**pc_record(criterion, tbar, gamma, nu=nu, ln_time_ratio=ln_time_ratio,
                                           accuracy=accuracy, barrier_model=barrier_model, **options))
    raise errors.InputError(f"criterion = {criterion!r}: must be one of {', '.join(ALL_CRITERIA)}")


def flow(tbar: float, gamma: float, p_ratio: float, accuracy: Accuracy | None = None, stop_at_buckling: bool = True):
    """The renormalized flow kappa_R/kappa, Y_R/Y, p_R/p_c(0), D_R R0^2/Y over x = q/q_el (Eq. BetaFunctionsR).

    A :class:`shellbuckle.rg.flow.Trajectory` (arrays x, k, y, P, d and a summary),
    from the cutoff Lambda down to q = pi/R0, or to where D_R reaches the buckling
    threshold (stop_at_buckling).  Plot it with :func:`shellbuckle.plots.flow_figure`.
    """
    from shellbuckle import errors
    from shellbuckle.rg.flow import renormalized_flow

    tbar, gamma, p_ratio = errors.check("tbar", tbar), errors.check("gamma", gamma), errors.check("p_ratio", p_ratio)
    return renormalized_flow(tbar, gamma, p_ratio, accuracy or Accuracy(), stop_at_buckling=stop_at_buckling)


BARRIER_MODELS = ("num", "app", "pogorelov", "simulate")


@dataclass(frozen=True)
class Barrier:
    """Single-dimple energy barrier F_B at p = p_ratio p_c(0).

    F_B_over_YR0sq: F_B/(Y R0^2); F_B_over_kT: F_B/(kB T) (None without tbar), with
    kB T/(Y R0^2) = Tbar gamma^(-3/2); error_estimate: absolute error of F_B/(Y R0^2)
    (the Richardson estimate of the simulation; None for the fits, whose error is
    that of the fit, docs/barrier-models.md); detail: the simulation's BarrierResult.
    """

    model: str
    p_ratio: float
    gamma: float
    nu: float
    F_B_over_YR0sq: float
    F_B_over_kT: float | None = None
    error_estimate: float | None = None
    detail: object = field(default=None, repr=False, compare=False)


def barrier(p_ratio: float, gamma: float, nu: float = 1.0 / 3.0, model: str = "num", tbar: float | None = None,
            exponent: float | None = None) -> Barrier:
    """F_B of one dimple at p/p_c(0) = p_ratio: a fit (num | app | pogorelov, Eqs. eq:FBarrnum, eq:fapp,
    FbarrTh) or the project's axisymmetric simulation (simulate, 0.1-15 s; docs/barrier.md)."""
    from shellbuckle import errors

    if model not in BARRIER_MODELS:
        raise errors.InputError(f"model = {model!r}: must be one of {', '.join(BARRIER_MODELS)}")
    nu = errors.check("nu", nu)
    if tbar is not None:
        tbar = errors.check("tbar", tbar)
    detail = err = None
    if model == "simulate":
        p_ratio = errors.check("barrier_p_ratio", p_ratio, "p_ratio")
        gamma = errors.check("barrier_gamma", gamma, "gamma")
        from shellbuckle.barrier import axisym

        detail = axisym.barrier(gamma, nu, p_ratio)
        fy, err = detail.F_B_over_YR2, detail.error_estimate
    else:
        from shellbuckle.barrier.fits import barrier as fit_barrier

        gamma = errors.check("gamma", gamma)
        fy = float(fit_barrier(p_ratio, gamma, nu, model, exponent=exponent))
    fkT = None
    if tbar is not None:
        from generated import classical as _cl

        fkT = fy * _cl.YR2_over_kT(gamma, tbar)
    return Barrier(model, float(p_ratio), float(gamma), float(nu), float(fy), fkT, err, detail)
