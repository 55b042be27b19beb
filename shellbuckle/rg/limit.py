"""The threshold-free D_R critical pressure in the touching regime (Tbar <~ 0.011).

There the flow is drawn towards the codimension-2 point D_R = 0 = dD_R/dq, and the
smallest r = D_R/m along a flow vanishes quadratically below the limit p0
(docs/notes/numerics/): min r(p) = (p0 - p)^2 g(p) with g smooth and positive.  So
sqrt(min r) is a smooth function with a simple zero at p0.  Flows below p0 turn away
(min r > 0, resolved); flows above p0 are captured on the attracting branch (no
integrator resolves them to r = 0).  p0 is found from turned-away flows only:

1. start from the turned-away flows of the threshold computation (explicit, r >= the
   threshold), extrapolate sqrt(min r) linearly to 0;
2. step towards the estimate, each time leaving a fraction of the estimated distance,
   integrating with the generated stiff integrator (Rodas4 with the exact Jacobian,
   generated/rg_stiff.py) at a tight tolerance, down to min r = ``floor`` (below
   ~1e-6 even rtol = 1e-12 does not resolve the turning away);
3. after each flow, fit sqrt(min r) by a quadratic through the last three points
   (a = 2 with an analytic correction) and take its zero next to the points.

The error estimate is the change of that zero between the last two triples; flows
that do not turn away (crossed D_R = 0 or captured, i.e. not resolved) are not used
and make the next step shorter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shellbuckle.rg import flow as _flow

_STIFF = None


def stiff_kernels():
    global _STIFF
    if _STIFF is None:
        from generated import rg_stiff

        _STIFF = rg_stiff
    return _STIFF


@dataclass
class LimitResult:
    p0: float | None
    error: float
    x_star: float
    points: list = field(default_factory=list)  # (p, min r) used, in order
    rejected: list = field(default_factory=list)  # pressures whose flow did not turn away
    flows: int = 0
    nfev: int = 0
    njac: int = 0
    estimates: list = field(default_factory=list)
    note: str = ""
    blow_up: bool = False
    min_h: float = math.inf  # smallest KN margin sqrt(k y) - P on the fitted (turned-away) flows


def _zero_linear(pts):
    (p1, r1), (p2, r2) = pts[-2], pts[-1]
    g1, g2 = math.sqrt(r1), math.sqrt(r2)
    if g1 <= g2:
        return None
    return p2 + g2 * (p2 - p1) / (g1 - g2)


def _zero_quadratic(pts):
    """Zero of the quadratic through (p, sqrt(min r)) of the last three points that
    lies just above them (the one continuing the decrease)."""
    p = np.array([a for a, _ in pts[-3:]])
    g = np.sqrt([b for _, b in pts[-3:]])
    pm = p[-1]
    c = np.polyfit(p - pm, g, 2)
    roots = np.roots(c)
    roots = [z.real + pm for z in roots if abs(z.imag) < 1e-14 and z.real > 0.0]
    lin = _zero_linear(pts)
    if not roots:
        return lin
    ref = lin if lin is not None else pm
    return min(roots, key=lambda z: abs(z - ref))


def reached(summ: _flow.FlowSummary) -> bool:
    """The flow reached D_R ~ 0 (r below the stop level, or a finite-scale collapse)."""
    return summ.status in ("stopped", "singular")


def turned_away(summ: _flow.FlowSummary) -> bool:
    """The flow went past its minimum of r > 0 and reached pi/R0: resolved, below p0."""
    return summ.status == "end" and summ.min_r > 0.0


def touching_limit(
    tbar: float,
    gamma: float,
    seeds,
    accuracy: _flow.Accuracy,
    kernels=None,
    max_flows: int = 12,
    spread: float = 5e-4,
) -> LimitResult:
    """p0 = lim_{threshold -> 0} p_c(threshold) from turned-away flows.

    seeds: [(p, min r)] of resolved turned-away flows (e.g. from the threshold
    computation), at least two, below p0.  Steps 1-3 of the module docstring: a start
    from the seeds, then flows towards the estimate (_Walk), each fitted if it turned away.
    """
    out = LimitResult(None, math.inf, math.nan)
    pts = sorted((float(p), float(r)) for p, r in seeds if r > 0.0)
    if len(pts) < 2:
        out.note = "fewer than two turned-away flows to start from"
        return out
    # the closest seed and one at least spread below it (a stable first slope)
    far = [q for q in pts if q[0] <= pts[-1][0] - spread]
    pts = ([far[-1]] if far else [pts[-2]]) + [pts[-1]]
    est = _zero_linear(pts)
    if est is None:
        out.note = "min r does not decrease towards the threshold root"
        return out
    w = _Walk(tbar, gamma, accuracy, kernels, out, pts, est)
    while out.flows < max_flows:
        p_new = w.next_pressure()
        if p_new is None:
            break
        summ = w.flow(p_new)
        fitted = w.fit(p_new, summ)
        if fitted is not None:
            if fitted:
                break
            continue
        if w.reject(p_new, summ):
            return out
    out.p0 = w.est if out.estimates else None
    out.x_star = w.last_x
    return out


class _Walk:
    """touching_limit's walk towards p0: the fitted points, the estimate, the step fraction, the flows."""

    def __init__(self, tbar, gamma, accuracy, kernels, out: LimitResult, pts: list, est: float):
        from dataclasses import replace

        self.tbar, self.gamma, self.out, self.pts, self.est = tbar, gamma, out, pts, est
        self.g = kernels or stiff_kernels()
        self.acc = replace(accuracy, rtol=accuracy.stiff_rtol, atol=accuracy.stiff_rtol * 1e-2, max_steps=50_000)
        self.floor = accuracy.dr_limit_floor
        self.tol = accuracy.dr_limit_tol
        self.frac = 0.5
        self.p_fail = math.inf
        self.last_x = math.nan
        self.bisected = False
        self.refined = 0
        self.stop_r = 0.01 * self.floor  # below this a flow is not resolved: D_R reaches ~0 (crossed or captured)
        self.tight = replace(self.acc, rtol=self.acc.rtol * 1e-2, atol=self.acc.atol * 1e-2, max_steps=200_000)

    def run(self, p, verify=False):
        """verify: at 1/100 of the tolerance (a crossing of D_R = 0 next to the tangency
        can be an artefact of the tolerance, docs/notes/numerics/)."""
        summ, _ = _flow.run(self.tbar, self.gamma, p, self.tight if verify else self.acc, stop_r=self.stop_r,
                            kernels=self.g)
        self.out.flows += 1
        self.out.nfev += summ.nfev
        return summ

    def next_pressure(self) -> float | None:
        """The next pressure towards the estimate (None: no closer step is useful)."""
        pts, est, out = self.pts, self.est, self.out
        p_last, r_last = pts[-1]
        d = min(est, self.p_fail) - p_last
        if d <= 0.0:
            return None
        # predicted sqrt(min r) is linear in the distance to est
        slope = math.sqrt(r_last) / max(est - p_last, 1e-300)
        p_floor = est - math.sqrt(self.floor) / slope  # where min r is predicted to reach floor
        p_new = min(p_last + (1.0 - self.frac) * d, p_floor)
        if p_new <= p_last + 0.2 * d:
            # cannot get closer without going below the resolved floor: if not converged
            # yet, refine between the last two points (a closer triple for the fit)
            if self.refined >= 2 or len(pts) < 3 or out.error < self.tol:
                return None
            self.refined += 1
            p_new = 0.5 * (pts[-2][0] + pts[-1][0])
        return p_new

    def flow(self, p_new):
        summ = self.run(p_new)
        if reached(summ) and not self.bisected:
            # is the crossing real?  Past a near-touch a flow that should turn away can be
            # thrown onto the blow-up route by the integration error (at stiff rtol 1e-10
            # even with min r ~ 1e-5): verified at 1/100 of the tolerance
            check = self.run(p_new, verify=True)
            if turned_away(check):
                summ = check
        return summ

    def fit(self, p_new, summ) -> bool | None:
        """Fit a turned-away flow: None if it is not usable, True if the walk stops (converged, or the fit
        has no zero above the points), False to go on."""
        pts, out = self.pts, self.out
        p_last, r_last = pts[-1]
        if not (turned_away(summ) and summ.min_r >= 0.5 * self.floor and (summ.min_r < r_last or p_new < p_last)):
            return None
        pts.append((p_new, summ.min_r))
        pts.sort()
        out.points.append((p_new, summ.min_r))
        out.min_h = min(out.min_h, summ.min_h)
        self.last_x = summ.x_min_r
        new = _zero_quadratic(pts) if len(pts) >= 3 else _zero_linear(pts)
        if new is None:
            out.note = "fit of sqrt(min r) has no zero above the points"
            return True
        out.estimates.append(new)
        self.est = new
        if len(out.estimates) >= 2 and len(pts) >= 4:
            out.error = abs(out.estimates[-1] - out.estimates[-2])
            if out.error < self.tol:
                return True
        return False

    def reject(self, p_new, summ) -> bool:
        """A flow that did not turn away: the next step is shorter; one that reached D_R ~ 0 starts a
        bisection (True: it found a blow-up below the tangency, out is the answer)."""
        self.out.rejected.append(p_new)
        self.p_fail = p_new
        self.frac = min(0.75, 1.5 * self.frac)
        if reached(summ) and not self.bisected:
            # D_R reaches ~0 below the estimated tangency: a blow-up below it (the margin
            # jumps) or a step past p0; bisect
            self.bisected = True
            hi = _bisect_reached(self.run, self.pts, p_new, summ, self.out, self.floor, self.tol)
            if self.out.blow_up:
                return True
            self.p_fail = hi
            self.est = min(self.est, hi)
        return False


def _bisect_reached(run, pts, p_hi, s_hi, out, floor, tol):
    """Smallest p whose flow reaches D_R ~ 0, between a turned-away flow and one that
    reaches it, by bisection on that classification (to tol/2).  Turned-away flows met on
    the way are added to pts.  A flow that reaches D_R ~ 0 counts only if it does so
    again at 1/100 of the tolerance.  Below floor the upper flows were past the
    tangency p0: return the current upper end for the fit to go on.
    Otherwise a blow-up precedes the tangency: out.p0, out.error, out.blow_up are set."""
    lo, r_lo = pts[-1]
    hi = p_hi
    while hi - lo > 0.5 * tol and out.flows < 60:
        mid = 0.5 * (lo + hi)
        summ = run(mid)
        if reached(summ):  # verified, as above
            summ = run(mid, verify=True)
        if turned_away(summ):
            lo, r_lo = mid, summ.min_r
            if r_lo < pts[-1][1]:
                pts.append((mid, r_lo))
            if r_lo < floor:
                return hi  # touching: the upper flows were past the tangency p0
        elif reached(summ):
            hi, s_hi = mid, summ
        else:
            out.note = f"flow at p = {mid:.8f} neither turned away nor reached D_R = 0 ({summ.status})"
            return hi
    out.p0 = 0.5 * (lo + hi)
    out.error = 0.5 * (hi - lo)
    out.x_star = s_hi.x_min_r
    out.blow_up = True
    out.note = f"blow-up below the tangency: min r = {r_lo:.1e} just below it"
    return hi
