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
SIMULATION_CRITERIA = ("simulation",)  # shellbuckle.simulate.scene.thermal_pc (minutes per point)
ALL_CRITERIA = RG_CRITERIA + ACTIVATION_CRITERIA + SIMULATION_CRITERIA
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
    **options,
) -> dict:
    """Critical pressure record for one (criterion, Tbar, gamma) point.

    Inputs are checked against shellbuckle.errors.RANGES (InputError names the field);
    the record carries its validity: converged, flags, trusted (errors.validity)."""
    from shellbuckle import errors

    accuracy = accuracy or Accuracy()
    tbar, gamma = errors.check("tbar", tbar), errors.check("gamma", gamma)
    nu, ln_time_ratio = errors.check("nu", nu), errors.check("ln_time_ratio", ln_time_ratio)
    if criterion in RG_CRITERIA:
        from shellbuckle.rg.criteria import critical_pressure

        rec = critical_pressure(tbar, gamma, criterion, accuracy).as_dict()
    elif criterion == "activation":
        from shellbuckle.barrier.activation import activation_pc_record

        rec = activation_pc_record(tbar, gamma, nu, ln_time_ratio, barrier_model)
    elif criterion in ("combined-dr", "combined-kn"):
        from shellbuckle.barrier.combined import combined_pc_record

        rec = combined_pc_record(
            tbar, gamma, criterion.split("-")[1], nu=nu, ln_time_ratio=ln_time_ratio,
            accuracy=accuracy, barrier_model=barrier_model, **options,
        )
    elif criterion == "simulation":
        from shellbuckle.simulate.scene import thermal_pc_record

        rec = thermal_pc_record(tbar, gamma, nu)
    else:
        raise errors.InputError(f"criterion = {criterion!r}: must be one of {', '.join(ALL_CRITERIA)}")
    missing = [k for k in CONTRACT_KEYS if k not in rec]
    if missing:
        raise RuntimeError(f"record for {criterion} lacks the contract keys {missing}")
    return errors.validity(rec, accuracy.cutoff_factor)
