"""One entry point for a critical pressure under any criterion, as a JSON-ready record.

``pc_record(criterion, tbar, gamma, ...)`` is what `shellbuckle pc` prints and what
sweeps call per grid point.  Keys always present: tbar, gamma, criterion,
pc_ratio (p_c(T)/p_c(0)), q_star_over_q_el, l_star_over_l_el, l_star_over_R0,
boundary, and the validity: converged, flags, trusted (shellbuckle.errors.validity); further keys depend on the criterion (flows, nfev, seconds, note, ...).
"""

from __future__ import annotations

from shellbuckle.rg.flow import Accuracy

RG_CRITERIA = ("dr", "kn", "kappa")
ACTIVATION_CRITERIA = ("activation", "combined-dr", "combined-kn")
ALL_CRITERIA = RG_CRITERIA + ACTIVATION_CRITERIA
def _contract_keys():
    from dataclasses import fields

    from shellbuckle.rg.criteria import PcContract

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
    the record carries its validity: converged, flags, trusted (errors.validity)."""
    from shellbuckle import errors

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

        rec = activation_pc_record(tbar, gamma, nu, ln_time_ratio, barrier_model)
        if model_keys:
            rec["note"] = "; ".join(n for n in (rec.get("note", ""), "activation uses the paper's barrier fits "
                                                "(bare shell, Eqs. bcT1-bcT2): the model does not enter") if n)
    elif criterion in ("combined-dr", "combined-kn"):
        from shellbuckle.barrier.combined import combined_pc_record

        rec = combined_pc_record(
            tbar, gamma, criterion.split("-")[1], nu=nu, ln_time_ratio=ln_time_ratio,
            accuracy=accuracy, barrier_model=barrier_model, kernels=kernels, **options,
        )
    else:
        raise errors.InputError(f"criterion = {criterion!r}: must be one of {', '.join(ALL_CRITERIA)}")
    rec.update(model_keys)  # only with a model: the paper's records (and sweep rows) stay as they were
    missing = [k for k in CONTRACT_KEYS if k not in rec]
    if missing:
        raise RuntimeError(f"record for {criterion} lacks the contract keys {missing}")
    return errors.validity(rec, accuracy.cutoff_factor)
