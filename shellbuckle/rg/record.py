"""The critical-pressure record (CriticalPressure: the JSON contract of `shellbuckle pc`) and its accuracy dict."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from shellbuckle.rg import flow as _flow
from shellbuckle.rg.contract import PcContract
from shellbuckle.rg.flow import Accuracy

_ASDICT: dict = {}


def accuracy_dict(acc: Accuracy) -> dict:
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


@dataclass
class PcDraft:
    """What the steps of critical_pressure (Tbar > 0) fill in before the record is written."""

    pc: float | None
    err: float | None
    method: str
    x_star: float
    converged: bool
    notes: list = field(default_factory=list)  # joined by "; " in order (empty ones dropped)
    pc_thr: float | None = None
    stiff: int = 0  # flows of the touching limit (stiff integrator), not counted by the margin cache
    stiff_nfev: int = 0

    def note(self, *texts: str) -> None:
        self.notes.extend(texts)

    def record(self, f, windows, flags, seconds: float) -> CriticalPressure:
        """The record, with the flow counts of the margin cache ``f`` (shellbuckle/rg/margin.py) and the limit's."""
        xb = _flow.boundary_x(f.gamma)
        x_star = self.x_star
        return CriticalPressure(
            tbar=float(f.tbar),
            gamma=float(f.gamma),
            criterion=f.criterion,
            pc_ratio=self.pc,
            q_star_over_q_el=float(x_star),
            l_star_over_l_el=float(1.0 / x_star),
            l_star_over_R0=float(xb / x_star),
            boundary=bool(abs(math.log(x_star / xb)) < 1e-6),
            non_interval=bool(windows),
            windows=[(float(a), float(b)) for a, b in windows],
            pc_error_estimate=self.err,
            method=self.method,
            pc_threshold=self.pc_thr,
            flows=f.flows + self.stiff,
            stiff_flows=self.stiff,
            loose_flows=f.loose_flows,
            loose_fallbacks=f.fallbacks,
            nfev=f.nfev + self.stiff_nfev,
            seconds=seconds,
            converged=self.converged,
            note="; ".join(n for n in self.notes if n),
            accuracy=accuracy_dict(f.accuracy),
            flags=sorted(flags),
        )
