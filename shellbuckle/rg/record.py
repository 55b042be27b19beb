"""The critical-pressure record (CriticalPressure: the JSON contract of `shellbuckle pc`) and its accuracy dict."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from shellbuckle.rg.contract import PcContract
from shellbuckle.rg.flow import Accuracy

_ASDICT: dict = {}


def _accuracy_dict(acc: Accuracy) -> dict:
    """asdict(acc), computed once per (frozen, hashable) Accuracy; a fresh copy each call."""
    d = _ASDICT.get(acc)
    if d is None:
        if len(_ASDICT) > 64:
            _ASDICT.clear()
        d = _ASDICT[acc] = asdict(acc)
    return dict(d)



@dataclass
class CriticalPressure(PcContract):
    """Result of a critical-pressure computation (the JSON contract of `shellbuckle pc`).

    pc_ratio: p_c(T)/p_c(0), p_c(0) = 4 sqrt(kappa Y)/R0^2.
    q_star_over_q_el: q*/q_el where the criterion fires at p_c; l* = pi/q*.
    boundary: q* sits at pi/R0 (l* = R0).
    non_interval: buckling pressures above p_c do not form an interval; windows
      lists intervals (p_lo, p_hi) of bare pressures without buckling above p_c: from
      the fine scan below the first root (to p_tol), then from the coarse scan above
      it (to the scan's grid spacing).
    pc_error_estimate: estimated absolute error of pc_ratio (the root tolerance, or
      for the touching-regime D_R limit the change of the fitted limit between the
      last two fits).
    method: how pc_ratio was obtained ("root" for kn/kappa; for dr "threshold",
      "limit: threshold-independent (blow-up)", "limit: rodas4 fit of turned-away
      minima" or "extrapolate").
    pc_threshold: (dr) the root at accuracy.dr_threshold.
    stiff_flows: flows (of ``flows``) integrated with the stiff integrator (Rodas4).
    loose_flows: flows (of ``flows``) run at accuracy.scan_rtol for the margin's sign;
    loose_fallbacks: of those, how many were within their error bound and re-run at rtol.
    """

    non_interval: bool = False
    windows: list = field(default_factory=list)
    pc_error_estimate: float | None = None
    method: str = ""
    pc_threshold: float | None = None
    flows: int = 0
    stiff_flows: int = 0
    loose_flows: int = 0
    loose_fallbacks: int = 0
    nfev: int = 0
    seconds: float = 0.0
    converged: bool = True
    note: str = ""
    accuracy: dict = field(default_factory=dict)
    flags: list = field(default_factory=list)  # validity flags this computation knows (shellbuckle.validity)

    def as_dict(self):
        return asdict(self)
