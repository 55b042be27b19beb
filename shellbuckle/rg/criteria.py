"""Critical pressures from the renormalized flow (Sec. II.C-D of the paper).

Criteria, each the smallest bare pressure that triggers it:

* ``dr``    D_R(q*) = 0 for some pi/R0 <= q* <= Lambda (the paper's criterion,
            Eq. eq:bc0).  By default (``accuracy.dr_method = "limit"``) the limit
            threshold -> 0 of the smallest p at which r = D_R/m reaches
            ``accuracy.dr_threshold``: in the blow-up regime the threshold root is
            that limit already; in the touching regime it is refined by
            shellbuckle/rg/limit.py (stiff flows, fit of the turned-away minima),
            with an error estimate (docs/numerics.md);
* ``kn``    p_R(q*) = 4 sqrt(kappa_R Y_R)/R0^2 (Kosmrlj and Nelson);
* ``kappa`` kappa_R(q) = 0 (the green line of Fig. pcs), before D_R reaches 0.

Each margin is a continuous function of the bare pressure that is positive while
the criterion is not met; the smallest root is found by a scan (which also looks
into dips of the margin, so that a thin buckling window is not missed), then
Brent's method.  Sets of buckling pressures that are not an interval (the
S-shape near Tbar = 0.0123) are reported.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from types import ModuleType

import numpy as np

from shellbuckle.rg import flow as _flow
from shellbuckle.rg.contract import PcContract
from shellbuckle.rg.flow import Accuracy
from shellbuckle.rg.roots import NoSignChange, brentq  # scipy's algorithm without importing scipy.optimize (~1 s)

from shellbuckle.params import RG_CRITERIA as CRITERIA
_KN_STOP = 0.05  # stop a flow once its margin is this far past the criterion


class BracketError(RuntimeError):
    """No sign change of the margin could be found (the bracket was lost)."""


@dataclass
class Margin:
    value: float
    x_star: float
    summary: _flow.FlowSummary
    note: str = ""
    _slope: float | None = None
    traj: np.ndarray | None = field(default=None, repr=False)  # the recorded flow, for the slope
    tbar: float = 0.0

    @property
    def slope(self) -> float | None:
        """d value/dp from the forward sensitivities, where smooth (computed when first asked)."""
        if self._slope is None and self.traj is not None:
            from shellbuckle.rg.sensitivity import end_slope

            self._slope, self.traj = end_slope(self.traj, self.tbar, 1), None
        return self._slope


def margin(
    criterion: str,
    p_ratio: float,
    tbar: float,
    gamma: float,
    accuracy: Accuracy = Accuracy(),
    kernels: ModuleType | None = None,
    slopes: bool = False,
) -> Margin:
    """Signed distance from the criterion along the flow for bare p = p_ratio p_c(0).

    slopes (kn, paper kernels): also its derivative in p from the forward sensitivities
    (shellbuckle/rg/sensitivity.py) where the margin is smooth, i.e. h = sqrt(k y) - P at
    the end point q = pi/R0 of a flow that reached it (Margin.slope, else None).
    """
    thr = accuracy.dr_threshold
    if criterion == "kn" and slopes:
        summ, traj = _flow.run(tbar, gamma, p_ratio, accuracy, stop_h=-_KN_STOP, stop_r=0.5 * thr,
                               record=_SLOPE_RECORD, kernels=kernels, buffer=_record_buffer())
        if (summ.status == "end" and summ.min_r > thr and summ.min_h > -_KN_STOP and len(traj) < _SLOPE_RECORD
                and abs(math.log(summ.x_min_h / summ.x_boundary)) < 1e-6):
            return Margin(summ.min_h, summ.x_min_h, summ, traj=traj.copy(), tbar=tbar)
        return _kn_margin(summ, thr)  # recording does not change the flow
    if criterion == "dr":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_r=0.5 * thr, kernels=kernels)
        if summ.status == "singular":  # D_R -> 0 at a finite scale: the criterion is met there
            return Margin(-0.5 * thr, summ.x_end, summ, note="singular")
        return Margin(max(summ.min_r, 0.5 * thr) - thr, summ.x_min_r, summ)
    if criterion == "kn":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_h=-_KN_STOP, stop_r=0.5 * thr, kernels=kernels)
        return _kn_margin(summ, thr)
    if criterion == "kappa":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_k=-_KN_STOP, stop_r=0.5 * thr, kernels=kernels)
        if summ.min_k > 0.0 and (summ.min_r <= thr or summ.status == "singular"):
            # D_R reached ~0 before kappa_R did: kappa_R = 0 is never reached on this flow
            return Margin(summ.min_k, summ.x_min_k, summ, note="dr_first")
        return Margin(max(summ.min_k, -_KN_STOP), summ.x_min_k, summ)
    raise ValueError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")


_BUFFER: list = []


def _record_buffer() -> np.ndarray:
    """One reused recording buffer (the slope path copies what it keeps)."""
    if not _BUFFER:
        _BUFFER.append(np.empty((_SLOPE_RECORD, 5)))
    return _BUFFER[0]


_ASDICT: dict = {}
_LOOSE_ACC: dict = {}


def _accuracy_dict(acc: Accuracy) -> dict:
    """asdict(acc), computed once per (frozen, hashable) Accuracy; a fresh copy each call."""
    d = _ASDICT.get(acc)
    if d is None:
        if len(_ASDICT) > 64:
            _ASDICT.clear()
        d = _ASDICT[acc] = asdict(acc)
    return dict(d)


def _kn_margin(summ: _flow.FlowSummary, thr: float) -> Margin:
    if summ.status == "singular":
        return Margin(min(summ.min_h, 0.0) - 0.5 * thr, summ.x_end, summ, note="singular")
    if summ.min_r <= thr:
        # D_R ~ 0 implies p_R >= p_c,R (h > 0 forces D_R >= 2 q^2 h > 0): triggered
        return Margin(min(summ.min_h, 0.0) - (thr - summ.min_r), summ.x_min_h, summ, note="dr_stop")
    return Margin(max(summ.min_h, -_KN_STOP), summ.x_min_h, summ)


_R_TRUST = 10.0  # a loose margin is trusted only if min D_R/m > _R_TRUST * dr_threshold on its flow
_PROBE_STEPS = 40  # a probe (a candidate lower bracket end, skipped if not trusted): trusted loose
# flows took <= 39 steps (accepted + rejected; 677 flows, 36 (Tbar, gamma), docs/numerics.md)
_LOOSE_STEPS = 64  # loose sign flows that are trusted take <= 48 steps (docs/numerics.md); longer ones
# (singular, D_R-threshold stops) are not trusted anyway
_SLOPE_RECORD = 4096  # steps recorded for the sensitivities (a longer flow gets no slope)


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


class _Counter:
    """Margins by pressure, cached.  f(p) / f.value(p): at accuracy.rtol.  f.sign(p): a
    margin whose sign (or distance from ``about``) can be trusted: from a loose flow
    (accuracy.scan_rtol) where it is farther than scan_safety * scan_rtol from ``about``,
    else the full-tolerance one (docs/numerics.md, "Loose sign flows")."""

    def __init__(self, criterion, tbar, gamma, accuracy, kernels, slopes=False, loose=False):
        self.args = (criterion, tbar, gamma, accuracy, kernels)
        self.slopes = slopes
        self.flows = 0
        self.nfev = 0
        self.failed: list[float] = []  # pressures whose flow hit max_steps or failed
        self.cache: dict[float, Margin] = {}
        self.loose_cache: dict[float, Margin] = {}
        self.loose_flows = 0  # flows run at scan_rtol
        self.fallbacks = 0  # loose margins within their error bound, re-run at rtol
        self.loose_acc = None
        self.loose_default = loose  # loose flows for every sign (kn); else only for the certifying scan
        self.cert_cache: dict[float, Margin] = {}  # the certifying scan's loose flows (kept apart: the
        # touching limit picks its seed among loose_cache)
        if accuracy.scan_rtol > accuracy.rtol:
            r = accuracy.scan_rtol
            self.loose_acc = _LOOSE_ACC.get(accuracy)
            if self.loose_acc is None:  # (validated once per Accuracy)
                if len(_LOOSE_ACC) > 64:
                    _LOOSE_ACC.clear()
                la = Accuracy.beyond_honoured(accuracy, rtol=r, atol=max(accuracy.atol, r * 1e-2),  # sign-only
                                              max_steps=min(accuracy.max_steps, _LOOSE_STEPS))
                self.loose_acc = _LOOSE_ACC[accuracy] = (
                    la, Accuracy.beyond_honoured(la, max_steps=min(la.max_steps, _PROBE_STEPS)))
            self.loose_acc, self.probe_acc = self.loose_acc
            self.bound = accuracy.scan_safety * r

    def _run(self, p: float, acc: Accuracy) -> Margin:
        c, t, g, _, k = self.args
        m = margin(c, p, t, g, acc, k, slopes=self.slopes)
        self.flows += 1
        self.nfev += m.summary.nfev
        return m

    def __call__(self, p: float) -> Margin:
        p = float(p)
        if p not in self.cache:
            m = self._run(p, self.args[3])
            if m.summary.status in ("max_steps", "failed"):
                self.failed.append(p)
            self.cache[p] = m
        return self.cache[p]

    def value(self, p: float) -> float:
        return self(p).value

    def sign(self, p: float, about: float = 0.0, probe: bool = False, cert: bool = False) -> Margin | None:
        """probe: None instead of the full-tolerance flow where the loose one is not
        trusted (e.g. a slow collapse just above p_c that does not end within
        _LOOSE_STEPS steps).  cert: for the certifying scan (loose flows for every criterion,
        cached apart)."""
        p = float(p)
        if self.loose_acc is None or p in self.cache or not (self.loose_default or cert):
            return self(p)
        cache = self.cert_cache if cert and not self.loose_default else self.loose_cache
        m = cache.get(p)
        if m is None:
            m = cache[p] = self._run(p, self.probe_acc if probe else self.loose_acc)
            self.loose_flows += 1
        # near D_R ~ 0 (threshold stop, singular flow, a deep dip of D_R/m) a loose flow's
        # error is not bounded by its tolerance (it can step across the dip): not trusted
        clean = m.note == "" and m.summary.min_r > _R_TRUST * self.args[3].dr_threshold
        if m.summary.status in ("max_steps", "failed") or not clean or abs(abs(m.value) - about) <= self.bound:
            if probe:
                return None
            self.fallbacks += 1
            return self(p)
        return m

    def sval(self, p: float) -> float:
        return self.sign(p).value


def _linear_response_guess(f: _Counter) -> float | None:
    """First guess from one flow at p = 0: the renormalized threshold sqrt(k_R y_R)
    minus the fluctuation-generated pressure, both read at the end of that flow.

    Only a starting point for the bracket (flows moderately above p_c collapse
    slowly and are the expensive ones; this avoids sampling them).
    """
    m = f.sign(0.0)  # a starting point only: the loose flow will do
    sm = m.summary
    if sm.status != "end":
        return None
    return math.sqrt(max(sm.k_end, 0.0) * sm.y_end) - sm.P_end


def _bracket(f: _Counter, hint: float | None = None, width: float = 0.05, max_expand: int = 40,
             probe: bool = False):
    """[p_lo, p_hi] with margin(p_lo) > 0 >= margin(p_hi), expanding from a guess.

    Without a hint the guess is p_c(0) = 1 (fluctuations only lower p_c); a hint
    (e.g. the neighbour on a curve) starts a narrower search there.  probe: a lower
    candidate whose loose sign is not trusted is skipped instead of re-run at rtol
    (a slow collapse just above p_c costs ~1 ms at rtol); without the interval check
    only, which would sample the wider bracket's grid above the root.
    """
    if hint is None:
        hint = _linear_response_guess(f)
    p_hi = 1.0 if hint is None else hint + width
    n = 0
    while f.sval(p_hi) > 0.0:
        p_hi = p_hi + width * 2**n
        n += 1
        if n > max_expand:
            raise BracketError(f"no buckling up to p/p_c(0) = {p_hi:g}")
    p_lo = p_hi - width if hint is None else hint - width
    n = 0
    while (m := f.sign(p_lo, probe=probe)) is None or m.value <= 0.0:
        if m is not None:  # (None: the loose sign is not trusted, skipped: only a lower end is sought)
            p_hi = p_lo  # a closer upper bound for free
        p_lo = p_lo - width * 2**n
        n += 1
        if n > max_expand:
            raise BracketError(f"buckling down to p/p_c(0) = {p_lo:g}")
    return p_lo, p_hi


_T_POINTS = 33  # the cubic Hermite test looks at the interior points of linspace(0, 1, 33)


def _hermite_dips(a: float, b: float, ma: Margin, mb: Margin) -> bool:
    """Could the margin have a local minimum, or fall to <= 0, between a and b?

    From the values and slopes at both ends: a minimum inside shows as slope < 0 at a
    and > 0 at b; otherwise the cubic Hermite interpolant is checked for a value <= 0.
    Without both slopes: True (the point between them must be sampled).
    """
    da, db = ma.slope, mb.slope
    if da is None or db is None:
        return True
    if da < 0.0 < db:
        return True
    from shellbuckle.rg.sensitivity import hermite_dips_below_zero  # (imported with the slopes)

    return bool(hermite_dips_below_zero(ma.value, (b - a) * da, mb.value, (b - a) * db, _T_POINTS))


def _hermite_root(va: float, da: float, vb: float, db: float, w: float) -> float | None:
    """Smallest t in (0, 1) where the cubic Hermite of values va > 0 >= vb and slopes da, db
    over an interval of width w vanishes (None if not found: not expected)."""
    from shellbuckle.rg.sensitivity import hermite_root  # (imported with the slopes)

    t = hermite_root(va, da, vb, db, w)
    return None if t < 0.0 else float(t)


def _scan(f: _Counter, grid, stride: int):
    """Values on the grid upwards to the first margin <= 0 (index ``first``).

    stride 2 (slopes available): every second grid point; the one between two
    evaluated points is sampled too where _hermite_dips says the margin may dip
    between them, and always in the cell of the first non-positive value (so the
    root's cell is the grid cell of the stride-1 scan).  Unsampled points stay NaN.
    """
    vals = np.full(grid.size, np.nan)
    last = grid.size - 1
    vals[0] = f.sval(grid[0])
    i = 0
    while i < last:
        j = min(i + stride, last)
        vals[j] = f.sval(grid[j])
        if j - i == 2 and (vals[j] <= 0.0 or _hermite_dips(grid[i], grid[j], f.sign(grid[i]), f.sign(grid[j]))):
            vals[i + 1] = f.sval(grid[i + 1])
            if vals[i + 1] <= 0.0:
                return vals, i + 1
        if vals[j] <= 0.0:
            return vals, j
        i = j
    return vals, last


def _rtsafe(f: _Counter, lo: float, hi: float, xtol: float, maxiter: int = 100) -> float | None:
    """Root in [lo, hi] (margin > 0 at lo, <= 0 at hi) by Newton on the sensitivity slopes
    inside the maintained bracket, bisecting where a Newton step leaves the bracket or
    does not halve the step before last (Numerical Recipes' rtsafe).  None without a
    slope at either end (then Brent).  The ends may be loose-flow margins (their sign is
    trusted); the first step from one is only a better start, convergence is judged on
    full-tolerance margins."""
    m_lo, m_hi = f.sign(lo), f.sign(hi)
    ends = [(abs(m.value), x, m) for x, m in ((lo, m_lo), (hi, m_hi)) if m.slope]
    if not ends:
        return None
    _, x, m = min(ends)
    tight = f.cache.get(x) is m
    dx_old = dx = hi - lo
    t = _hermite_root(m_lo.value, m_lo.slope, m_hi.value, m_hi.slope, hi - lo) if len(ends) == 2 else None
    if t is not None and lo < lo + t * (hi - lo) < hi:
        # first iterate: the root of the cubic Hermite of both ends (values and slopes), a
        # loose flow where its sign is trusted (its Newton step is then only a better start)
        x = lo + t * (hi - lo)
        m = f.sign(x)
        tight = f.cache.get(x) is m
        if m.value > 0.0:
            lo = x
        else:
            hi = x
        dx_old = dx = hi - lo
    for _ in range(maxiter):
        xn = x - m.value / m.slope if m.slope else math.nan
        if not (lo < xn < hi) or abs(2.0 * m.value) > abs(dx_old * m.slope):
            xn = 0.5 * (lo + hi)
        dx_old, dx = dx, abs(xn - x)
        x = xn
        if (tight and dx < 0.5 * xtol) or hi - lo < xtol:
            return float(x)
        m, tight = f(x), True
        if m.value > 0.0:
            lo = x
        else:
            hi = x
    return float(x)


def _brent_between(f: _Counter, a: float, b: float, xtol: float) -> float:
    """Brent between two pressures whose signs came from f.sval (loose where trusted): the ends keep
    those signs, the iterates run at rtol (a full-tolerance margin at an end can differ in sign from
    the trusted loose one by its error near D_R ~ 0; kappa6 = 1 at Tbar = 1e-8 lost its bracket so)."""
    ends = {float(a), float(b)}
    return float(brentq(lambda p: f.sval(p) if p in ends else f.value(p), a, b, xtol=xtol,
                        rtol=4 * np.finfo(float).eps, maxiter=200))


def _gaps(f: _Counter, grid, acc: Accuracy):
    """Non-buckling intervals (edges to p_tol) between consecutive grid points."""
    out, start = [], None
    vals = [f.sval(p) for p in grid]  # cached; the actual sign also at the roots
    for i in range(1, len(grid)):
        a, b, va, vb = grid[i - 1], grid[i], vals[i - 1], vals[i]
        if va <= 0.0 < vb:
            start = _brent_between(f, a, b, acc.p_tol)
        elif va > 0.0 >= vb and start is not None:
            out.append((float(start), _brent_between(f, a, b, acc.p_tol)))
            start = None
    if start is not None:
        out.append((float(start), float(grid[-1])))
    return out


def _jumps_at(f: _Counter, root: float, acc: Accuracy) -> bool:
    """Is the margin discontinuous at the root (a blow-up starts there)?

    Hidden buckling windows are looked for only then: under a continuous margin a
    window is a dip of the margin, which the coarse scan already refines.
    """
    d = 100 * acc.p_tol

    def side(p_d: float, above: bool) -> float:
        # a full-tolerance root iterate between the root and p_d on that side, with a
        # slope (a smooth margin there; KN with Newton), stands in for the flow at p_d where its tangent
        # puts the margin at p_d clearly below the jump level: that side is continuous
        for p, m in f.cache.items():
            if (root <= p <= p_d and m.value <= 0.0) if above else (p_d <= p < root and m.value > 0.0):
                sl = m._slope  # only if already computed (a slope costs more than a loose flow)
                if sl is not None and abs(m.value + sl * (p_d - p)) < 0.1 * _JUMP:
                    return m.value + sl * (p_d - p)
        return f.sign(p_d, about=_JUMP).value

    lo, hi = side(root - d, False), side(root + d, True)
    return max(abs(lo), abs(hi)) > _JUMP


_JUMP = 1e-3  # |margin| 100 p_tol from the root above which the margin jumps there


def _window_check(f: _Counter, root: float, acc: Accuracy):
    """Fine scans around a root: a thin buckling window below it (the S-shape), and
    non-buckling gaps just above it.

    Returns (smallest root, [(gap_lo, gap_hi)] gaps without buckling above it, note).
    """
    grid = np.linspace(root - acc.window_width, root, acc.window_points, endpoint=False)
    vals = [f.sval(p) for p in grid]
    neg = [i for i, v in enumerate(vals) if v <= 0.0]
    note = ""
    if neg:
        i = neg[0]
        if i == 0:
            lo = root - 2 * acc.window_width
            if f.sval(lo) <= 0.0:
                return root, [], f"buckling also at p = {lo:.6f} below the scan: result may not be the smallest root"
        else:
            lo = grid[i - 1]
        root_new = _brent_between(f, lo, grid[i], acc.p_tol)
        gaps = _gaps(f, [root_new] + list(grid[i:]) + [root], acc)
        root, note = root_new, "buckling window below the first root found by the fine scan"
    else:
        gaps = []
    above = np.linspace(root, root + acc.window_width, acc.window_points // 2 + 1)
    gaps += _gaps(f, list(above), acc)
    return root, _merge(gaps, 10 * acc.p_tol), note


def _merge(intervals, tol):
    """Intervals closer than tol joined; what is then narrower than tol dropped (not resolved: two
    Brent edges at one pressure, where a loose and a full-tolerance margin differ in sign)."""
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + tol:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return [(a, b) for a, b in out if b - a > tol]


def _kappa_bracket(f: _Counter, tbar, gamma, accuracy, kernels, dr=None) -> tuple[float, float]:
    """kappa_R = 0 must happen before D_R = 0: search below the D_R critical pressure."""
    if dr is None:
        thr = accuracy.replace(dr_method="threshold", dr_extrapolate=False)
        dr = critical_pressure(tbar, gamma, "dr", thr, kernels, check_interval=False)
        f.flows, f.nfev = f.flows + dr.flows, f.nfev + dr.nfev  # part of this answer's cost
    p_dr = dr.pc_threshold if dr.pc_threshold is not None else dr.pc_ratio
    if p_dr is None:
        raise BracketError("no D_R critical pressure to bound the kappa_R = 0 search")
    for n in range(12):
        p_hi = p_dr + accuracy.p_tol * 4**n
        if f.sval(p_hi) <= 0.0:
            break
    else:
        raise BracketError(
            f"kappa_R stays positive on every flow up to the D_R critical pressure {p_dr:.10f}: "
            "D_R reaches 0 first"
        )
    n = 0
    p_lo = p_hi - 0.05
    while f.sval(p_lo) <= 0.0:
        n += 1
        p_lo = p_hi - 0.05 * 2**n
        if n > 40:
            raise BracketError(f"kappa_R <= 0 down to p/p_c(0) = {p_lo:g}")
    return p_lo, p_hi


def _extrapolated_dr(tbar, gamma, accuracy, kernels, bracket, hint, check_interval):
    """p_c(t -> 0) from t = dr_threshold and t/10, with p_c(t) = p_c - A t^(1/2)."""
    base = accuracy.replace(dr_extrapolate=False, dr_method="threshold")
    coarse = critical_pressure(tbar, gamma, "dr", base, kernels, bracket, hint, check_interval)
    if coarse.pc_ratio is None:
        return coarse
    fine_acc = base.replace(dr_threshold=accuracy.dr_threshold / 10)
    fine = critical_pressure(tbar, gamma, "dr", fine_acc, kernels, None, coarse.pc_ratio, check_interval)
    if fine.pc_ratio is None:
        return coarse
    shift = max(fine.pc_ratio - coarse.pc_ratio, 0.0) / (math.sqrt(10.0) - 1.0)
    fine.pc_ratio = fine.pc_ratio + shift
    fine.flows += coarse.flows
    fine.nfev += coarse.nfev
    fine.seconds += coarse.seconds
    fine.converged = fine.converged and coarse.converged
    fine.note = "; ".join(n for n in (
        fine.note,
        f"extrapolated from thresholds {accuracy.dr_threshold:g} ({coarse.pc_ratio:.10f}) and "
        f"{fine_acc.dr_threshold:g} ({fine.pc_ratio - shift:.10f}); shift {shift:.2e}",
    ) if n)
    fine.accuracy = _accuracy_dict(accuracy)
    fine.method = "extrapolate"
    fine.pc_threshold = coarse.pc_ratio
    fine.pc_error_estimate = None  # no estimate: ~2e-4 against the stiff reference (docs/numerics.md)
    return fine


# ----------------------------------------------------------------------------------
# The smallest root, certified; the windows above it; the T = 0 answer (docs/numerics.md,
# "Certified smallest root")
# ----------------------------------------------------------------------------------

CERT_SPACING = 0.02  # first grid of the certifying scan, in p_c(0) (refined where the margin could dip)
CERT_POINTS = 50  # at most this many cells in the first grid (wider cells over a long range)
CERT_MIN_WIDTH = 1e-6  # cells are not refined below this: a window narrower than it can be missed
CERT_SAFETY = 2.0  # the margin's Lipschitz constant is taken as this times the largest secant slope seen
CERT_MAX_FLOWS = 600  # a scan that needs more flows does not certify (root_uncertified)
WINDOW_SPACING = 0.0025  # grid of the scan above the root for windows, to the ceiling (see _ceiling): a
# window narrower than it can be missed (paper-asymmetric, Tbar = 2: gaps of 0.0039 and 0.0130)
WINDOW_POINTS = 100  # at most this many points (a coarser grid over a long range)


@dataclass
class Certificate:
    """What the certifying scan of [p0, p1) found: a buckled cell below p1, or none."""

    cell: tuple | None = None  # (lo, hi): margin > 0 at lo, <= 0 at hi, every cell below certified
    uncertified: list = field(default_factory=list)  # reasons
    flows: int = 0
    samples: list = field(default_factory=list)  # (p, margin) in increasing p


def _certify_below(f: "_Counter", p0: float, p1: float) -> Certificate:
    """Certify that the margin stays > 0 on [p0, p1], or find the first cell where it does not.

    Upwards from p0 on a grid of CERT_SPACING; a cell with both margins > 0 is accepted if
    (m_a + m_b)/2 > L w/2, L = CERT_SAFETY x the largest secant slope of the accepted cells so far
    and this one (a margin with Lipschitz constant L cannot reach 0 inside), else halved, down to
    CERT_MIN_WIDTH.  A cell still not accepted at that width is uncertified unless it ends at p1 (the
    approach to the root already found there).  Non-finite margins and flows that failed or hit
    max_steps make the scan uncertified."""
    out = Certificate()
    flows0 = f.flows
    if not p1 > p0:
        return out
    n = max(1, min(CERT_POINTS, int(math.ceil((p1 - p0) / CERT_SPACING))))
    todo = [float(p) for p in np.linspace(p0, p1, n + 1)[1:]][::-1]  # a stack: next point last

    def val(p):
        m = f.sign(p, cert=True)
        if m.summary.status in ("max_steps", "failed") or not math.isfinite(m.value):
            out.uncertified.append(f"flow at p = {p:.8g} {m.summary.status} (margin {m.value!r})")
        return m.value

    a, va = float(p0), val(p0)
    out.samples.append((a, va))
    if not va > 0.0:
        out.uncertified.append(f"the margin at the scan's lower end p = {a:.6g} is {va:.3g} (buckled): "
                               "the smallest root may lie below it")
        return out
    L = 0.0
    while todo:
        if f.flows - flows0 > CERT_MAX_FLOWS:
            out.uncertified.append(f"more than {CERT_MAX_FLOWS} flows to certify [{p0:.6g}, {p1:.6g}]")
            break
        b = todo.pop()
        vb = val(b)
        if not vb > 0.0:
            out.cell = (a, b)
            out.samples.append((b, vb))
            break
        w = b - a
        slope = abs(vb - va) / w
        if 0.5 * (va + vb) <= 0.5 * CERT_SAFETY * max(L, slope) * w:
            if w > 2 * CERT_MIN_WIDTH:
                todo.extend((b, 0.5 * (a + b)))
                continue
            if b < p1:
                out.uncertified.append(f"the margin could dip to 0 in [{a:.10f}, {b:.10f}] (values {va:.2e}, "
                                       f"{vb:.2e}, Lipschitz estimate {CERT_SAFETY * max(L, slope):.2e})")
        L = max(L, slope)
        a, va = b, vb
        out.samples.append((b, vb))
    out.flows = f.flows - flows0
    return out


def _classical(kernels) -> float | None:
    """p_c/p_c(0) at T = 0 of the kernels' model (the double zero of its bare kernel; 1 for the paper);
    None for a bare module of another model (its parameters are not known here)."""
    model = getattr(kernels, "model", None)
    if kernels is None or (model is None and getattr(kernels, "MODEL_NAME", "paper") == "paper"):
        return 1.0
    if model is None:
        return None
    return float(model.classical_pc_ratio(dict(zip(model.parameters, kernels.params))))


def _ceiling(kernels, root: float) -> float:
    """Upper end of the scan for windows above the root: the classical p_c (beyond it KN fires at the
    cutoff already, at the start of every flow: buckled), at least WINDOW_SPACING above the root."""
    classical = _classical(kernels)
    if classical is None:
        classical = _x_double_zero(kernels, 1e8, 100.0)[1]  # (the bare kernel's double zero: gamma-free)
    return max(classical, root) + WINDOW_SPACING


def _windows_above(f: "_Counter", start: float, stop: float, known, xtol: float) -> list:
    """Non-buckling intervals in (start, stop] from a grid of WINDOW_SPACING (with the margins already
    known there), their ends refined by Brent to xtol; a window still open at stop ends at stop.  For
    kappa the scan ends at the first flow on which D_R reaches 0 before kappa_R does."""
    n = max(1, min(WINDOW_POINTS, int(math.ceil((stop - start) / WINDOW_SPACING))))
    pts = {float(p) for p in np.linspace(start, stop, n + 1)[1:]}
    pts |= {float(p) for p, v in known if start < p <= stop and math.isfinite(v)}
    pts = sorted(pts)
    vals = []
    for p in pts:
        m = f.sign(p, cert=True)
        if m.note == "dr_first":  # (kappa) D_R reaches 0 first from here on: the criterion is moot above
            pts = pts[:len(vals)]
            break
        vals.append(m.value)
    out, lo = [], None

    def edge(a, b):
        return float(brentq(lambda p: f.sign(p, cert=True).value if p in (a, b) else f.value(p), a, b,
                            xtol=xtol, maxiter=200))

    for i in range(1, len(pts)):
        a, b, va, vb = pts[i - 1], pts[i], vals[i - 1], vals[i]
        if va <= 0.0 < vb:
            lo = edge(a, b)
        elif va > 0.0 >= vb and lo is not None:
            out.append((lo, edge(a, b)))
            lo = None
    if lo is not None:
        out.append((lo, float(pts[-1])))
    return out


def _x_double_zero(kernels, gamma: float, cutoff_factor: float) -> tuple[float, float, float]:
    """(x, p_min, x_boundary): min over pi/R0 <= q <= Lambda of A(x)/(2 x^2), A = D_R + 2 P x^2 of the
    bare kernel (k = y = 1): at T = 0 the D_R criterion fires first there.  A dense grid in ln x, then
    golden section around its best point."""
    g = kernels or _flow.default_kernels()
    xb, xm = _flow.boundary_x(gamma), _flow.cutoff_x(0.0, cutoff_factor)

    def pstar(ls):
        x = math.exp(ls)
        return float(g.reduced_kernel(1.0, 0.0, 1.0, x)) / (2.0 * x * x)

    grid = np.linspace(math.log(xb), math.log(xm), 4001)
    vals = [pstar(v) for v in grid]
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    gr = 0.6180339887498949
    c, d = b - gr * (b - a), a + gr * (b - a)
    fc, fd = pstar(c), pstar(d)
    for _ in range(80):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - gr * (b - a)
            fc = pstar(c)
        else:
            a, c, fc = c, d, fd
            d = a + gr * (b - a)
            fd = pstar(d)
    ls, pm = (c, fc) if fc < fd else (d, fd)
    for end in (grid[0], grid[-1]):
        if pstar(end) <= pm:
            ls, pm = end, pstar(end)
    return math.exp(ls), pm, xb


def _zero_temperature(gamma: float, criterion: str, accuracy: Accuracy, kernels) -> "CriticalPressure":
    """Tbar = 0: nothing renormalizes (k = y = 1, P = p along the flow), D_R is the bare kernel and
    every criterion is closed-form.  dr and kn: the classical double zero of the model's kernel
    (model.classical_pc_ratio; 1 for the paper), exactly, if it lies inside pi/R0 <= q* <= Lambda (else
    for dr the minimum of p*(q) over that range, at its end); kappa: kappa_R = kappa > 0, never met."""
    t0 = time.perf_counter()
    x, p_min, xb = _x_double_zero(kernels, gamma, accuracy.cutoff_factor)
    classical = _classical(kernels)
    if classical is None:  # a bare module of another model: the compiled kernel's own minimum
        classical = p_min
    inside = abs(math.log(x / xb)) > 1e-6 and abs(math.log(x / _flow.cutoff_x(0.0, accuracy.cutoff_factor))) > 1e-6
    note = "Tbar = 0: no fluctuations, the bare kernel: "
    flags = []
    if criterion == "kappa":
        pc, err, x_star = None, None, math.nan
        note += "kappa_R = kappa > 0 on every flow, the criterion is never met"
    elif criterion == "kn" or inside:
        pc, err, x_star = classical, 0.0, x
        note += "the classical double zero of the kernel"
        if abs(p_min - classical) > 1e-9 * max(1.0, abs(classical)) and inside:
            flags.append("root_uncertified")  # the formula and the kernel disagree: a derivation bug
            note += f" (the kernel's minimum {p_min!r} differs from the classical formula {classical!r})"
    else:
        pc, err, x_star = p_min, 4 * np.finfo(float).eps * abs(p_min), x
        note += "the double zero lies outside pi/R0 <= q <= Lambda: the smallest p*(q) on that range"
    return CriticalPressure(
        tbar=0.0, gamma=float(gamma), criterion=criterion, pc_ratio=pc,
        q_star_over_q_el=float(x_star), l_star_over_l_el=float(1.0 / x_star),
        l_star_over_R0=float(xb / x_star), boundary=bool(abs(math.log(x_star / xb)) < 1e-6) if pc is not None else None,
        pc_error_estimate=err, method="classical (Tbar = 0)", seconds=time.perf_counter() - t0,
        converged=pc is not None, note=note, flags=flags, accuracy=_accuracy_dict(accuracy),
    )


def _stiff_twin(kernels):
    """(stiff kernels for touching_limit, available?): None means the paper's generated/rg_stiff.py."""
    if kernels is None:
        return None, True
    twin = getattr(kernels, "stiff", None)
    if callable(twin):  # a model's BoundKernels (shellbuckle.models)
        got = twin()
        return got, got is not None
    # a bare module: only the paper's rg_flow has a known twin
    return None, getattr(kernels, "MODEL_NAME", "") == "paper"


def critical_pressure(
    tbar: float,
    gamma: float,
    criterion: str = "dr",
    accuracy: Accuracy = Accuracy(),
    kernels: ModuleType | None = None,
    bracket: tuple[float, float] | None = None,
    hint: float | None = None,
    check_interval: bool = True,
    dr_result: "CriticalPressure | None" = None,
    newton: bool = True,
) -> CriticalPressure:
    """Smallest bare pressure p_c(T)/p_c(0) that triggers ``criterion``.

    Eq. (eq:bc0) and Sec. II.C of the paper; q*, l* = pi/q*, and whether q* sits
    on the boundary pi/R0 are returned with it.

    newton (kn, paper kernels): use the margin's slope from the forward sensitivities:
    a scan of every second grid point with a cubic Hermite dip test, and safeguarded
    Newton for the root (docs/numerics.md); False: value-only scan and Brent.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
    _flow.check_inputs(tbar, gamma)
    if tbar == 0.0:
        return _zero_temperature(gamma, criterion, accuracy, kernels)
    t0 = time.perf_counter()
    try:
        return _critical_pressure(tbar, gamma, criterion, accuracy, kernels, bracket, hint, check_interval,
                                  dr_result, newton)
    except NoSignChange as exc:  # the scan lost its bracket: a numerical failure, flagged (a bracket the
        # caller passed that encloses no sign change stays a BracketError)
        return CriticalPressure(
            tbar, gamma, criterion, None, None, None, None, None, seconds=time.perf_counter() - t0,
            converged=False, note=f"root finding failed: {exc}", flags=["no_bracket"],
            accuracy=_accuracy_dict(accuracy),
        )


def _critical_pressure(
    tbar: float,
    gamma: float,
    criterion: str = "dr",
    accuracy: Accuracy = Accuracy(),
    kernels: ModuleType | None = None,
    bracket: tuple[float, float] | None = None,
    hint: float | None = None,
    check_interval: bool = True,
    dr_result: "CriticalPressure | None" = None,
    newton: bool = True,
) -> CriticalPressure:
    if criterion not in CRITERIA:
        raise ValueError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
    _flow.check_inputs(tbar, gamma)
    if criterion == "dr" and (accuracy.dr_extrapolate or accuracy.dr_method == "extrapolate"):
        return _extrapolated_dr(tbar, gamma, accuracy, kernels, bracket, hint, check_interval)
    t0 = time.perf_counter()
    # the stiff twin of the kernels: generated/rg_stiff.py for the paper's, the model's own
    # rg_stiff.py (parameters bound) for a model's; the Newton sensitivities
    # (shellbuckle/rg/sensitivity.py) are compiled against the paper's only
    stiff_kernels, stiff_ok = _stiff_twin(kernels)
    use_newton = newton and criterion == "kn" and (kernels is None or getattr(kernels, "MODEL_NAME", "") == "paper")
    f = _Counter(criterion, tbar, gamma, accuracy, kernels, slopes=use_newton, loose=criterion == "kn")
    note = ""
    try:
        if bracket is not None:
            p_lo, p_hi = bracket
        elif criterion == "kappa":
            p_lo, p_hi = _kappa_bracket(f, tbar, gamma, accuracy, kernels, dr_result)
        else:
            p_lo, p_hi = _bracket(f, hint, probe=not check_interval)
    except BracketError as exc:
        return CriticalPressure(
            tbar, gamma, criterion, None, None, None, None, None, flows=f.flows, nfev=f.nfev,
            seconds=time.perf_counter() - t0, converged=False, note=str(exc), accuracy=_accuracy_dict(accuracy),
        )
    if not (f.sval(p_lo) > 0.0 >= f.sval(p_hi)):
        raise BracketError(f"bracket [{p_lo}, {p_hi}] does not enclose a sign change of the {criterion} margin")
    grid = np.linspace(p_lo, p_hi, accuracy.scan_points)
    stride = 2 if use_newton else 1
    vals, first = _scan(f, grid, stride)  # upwards: flows far above p_c are the expensive ones
    lo, hi = grid[first - 1], grid[first]
    # a dip of the margin between scan points may hide a thin buckling window
    seen = [i for i in range(first + 1) if np.isfinite(vals[i])]
    for a, j, b in zip(seen, seen[1:], seen[2:]):
        if vals[j] <= vals[a] and vals[j] <= vals[b]:
            from scipy.optimize import minimize_scalar  # rare path: imported only here

            res = minimize_scalar(
                f.value, bounds=(grid[a], grid[b]), method="bounded",
                options={"xatol": 10 * accuracy.p_tol, "maxiter": 60},
            )
            if res.fun <= 0.0:
                lo, hi = grid[a], float(res.x)
                note = "window found inside a dip of the margin"
                break
    # certify that no buckled pressure lies below the root's cell (from p = 0, or the bracket's
    # lower end if that is negative): the bracket and the coarse scan only sampled [p_lo, p_hi]
    cert = _certify_below(f, min(0.0, float(grid[0])), float(lo))
    flags = set()
    if cert.uncertified:
        flags.add("root_uncertified")
        note = "; ".join(n for n in (note, "smallest root not certified: " + "; ".join(cert.uncertified[:3])) if n)
    if cert.cell is not None:
        lo, hi = cert.cell
        note = "; ".join(n for n in (note, f"buckling below the first scan's root found by the certifying scan "
                                     f"(p = {hi:.6f} buckles)") if n)
    root = _rtsafe(f, lo, hi, accuracy.p_tol) if use_newton and cert.cell is None else None
    if root is None:  # the ends' signs are known (loose flows will do there), the iterates at rtol
        ends = {float(lo), float(hi)}
        root = brentq(lambda p: f.sval(p) if p in ends else f.value(p), lo, hi, xtol=accuracy.p_tol,
                      rtol=4 * np.finfo(float).eps, maxiter=200)
    gaps = []
    jumped = _jumps_at(f, root, accuracy)
    if accuracy.window_points > 0 and jumped:
        root, gaps, wnote = _window_check(f, root, accuracy)
        note = "; ".join(n for n in (note, wnote) if n)
    # q* from the flow at the root (a full-tolerance flow of the root iterations within
    # p_tol above it if there is one), else just below it (touching)
    def near(side):
        a, b = (root, root + accuracy.p_tol) if side > 0 else (root - accuracy.p_tol, root)
        for p, m in f.cache.items():
            if a <= p <= b and (m.value <= 0.0 if side > 0 else m.value > 0.0):
                return m
        return f(min(hi, root + accuracy.p_tol) if side > 0 else max(lo, root - accuracy.p_tol))

    m_at = near(+1)
    x_star = m_at.x_star
    if criterion == "dr" or m_at.note == "dr_stop" or not math.isfinite(x_star):
        m_below = near(-1)  # (also a seed of the touching limit)
        if not math.isfinite(x_star):
            x_star = m_below.x_star
    xb = _flow.boundary_x(gamma)
    boundary = abs(math.log(x_star / xb)) < 1e-6
    # scan above the root to the ceiling: does buckling stop again (non-interval set)?
    windows = list(gaps)
    if check_interval:
        fine_end = root + (accuracy.window_width if accuracy.window_points > 0 and jumped else 0.0)
        known = [(p, v) for p, v in zip(grid, vals) if np.isfinite(v)] + cert.samples
        windows = _merge(gaps + _windows_above(f, fine_end, _ceiling(kernels, root), known, 1e-6),
                         10 * accuracy.p_tol)
    if criterion == "kappa" and m_at.note == "dr_first":
        note = (note + "; " if note else "") + "D_R reaches 0 before kappa_R does"
    converged = not f.failed
    method, err, pc_thr, pc, flows, nfev = "root", accuracy.p_tol, None, float(root), f.flows, f.nfev
    stiff = 0
    # at Tbar = 0 nothing renormalizes: min r is linear in 1 - p, not quadratic (no tangency
    # of a fluctuating flow), and the limit fit does not apply; the threshold root stays
    touching = tbar > 0.0 and accuracy.dr_method == "limit"
    if criterion == "kn" and touching and stiff_ok and m_at.note == "dr_stop":
        # KN fired through the D_R threshold (D_R ~ 0 forces p_R >= p_c,R): in the touching
        # regime its threshold -> 0 limit is the D_R limit, if h = sqrt(k y) - P stays > 0
        # on the turned-away flows below it (h ~ 0.97 r there)
        from shellbuckle.rg.limit import touching_limit

        # the fit starts from the closest full-tolerance flow below the root and one at
        # least 5e-4 below it: re-run the closest such loose-flow pressure at rtol
        far = [p for p in f.loose_cache if p <= root - 5e-4 and p not in f.cache]
        if far:
            f(max(far))
            flows, nfev = f.flows, f.nfev
        seeds = [(p, m.summary.min_r) for p, m in f.cache.items()
                 if p < root and m.summary.status == "end" and m.summary.min_r > 0.0]
        lim = touching_limit(tbar, gamma, seeds, accuracy, kernels=stiff_kernels)
        flows, nfev, stiff = flows + lim.flows, nfev + lim.nfev, lim.flows
        pc_thr = float(root)
        if lim.p0 is not None and not lim.blow_up and lim.min_h > 0.0:
            pc, err, method = float(lim.p0), float(lim.error), "limit: with D_R -> 0 (touching), rodas4 fit"
            converged = converged and err < accuracy.dr_limit_tol
            if math.isfinite(lim.x_star):
                x_star = lim.x_star
                boundary = abs(math.log(x_star / xb)) < 1e-6
            note = "; ".join(n for n in (note, f"touching regime: KN fires with D_R -> 0; limit from {lim.flows} "
                                         f"stiff flows (min h {lim.min_h:.1e}), threshold root {root:.10f}") if n)
        elif lim.blow_up:  # D_R blows up first: the threshold root is threshold-independent
            note = "; ".join(n for n in (note, "KN fires with the D_R blow-up") if n)
        else:
            method, err, converged = "threshold", None, False
            note = "; ".join(n for n in (note, "KN fired through the D_R threshold and its limit was not found "
                                         f"({lim.note or 'h <= 0 on the stiff flows'})") if n)
    elif criterion == "kn" and touching and m_at.note == "dr_stop":
        note = "; ".join(n for n in (note, "KN fired through the D_R threshold; its threshold -> 0 limit is not "
                                     "available for this model (no stiff kernels generated)") if n)
    if criterion == "dr":
        pc_thr, method = float(root), "threshold"
        if accuracy.dr_method == "limit" and jumped:
            method = "limit: threshold-independent (blow-up)"
        elif touching and not stiff_ok:
            note = "; ".join(n for n in (note, "threshold -> 0 limit not available for this model (no stiff "
                                         "kernels generated): D_R threshold value") if n)
        elif touching:
            from shellbuckle.rg.limit import touching_limit

            seeds = [(p, m.summary.min_r) for p, m in f.cache.items()
                     if p < root and m.summary.status == "end" and m.summary.min_r > 0.0]
            lim = touching_limit(tbar, gamma, seeds, accuracy, kernels=stiff_kernels)
            flows, nfev, stiff = flows + lim.flows, nfev + lim.nfev, lim.flows
            if lim.p0 is None:
                converged = False
                err = None
                note = "; ".join(n for n in (note, f"threshold -> 0 limit failed: {lim.note}") if n)
            else:
                pc, err = float(lim.p0), float(lim.error)
                method = ("limit: rodas4 bisection, blow-up below the tangency" if lim.blow_up
                          else "limit: rodas4 fit of turned-away minima")
                converged = converged and err < accuracy.dr_limit_tol
                if math.isfinite(lim.x_star):
                    x_star = lim.x_star
                    boundary = abs(math.log(x_star / xb)) < 1e-6
                note = "; ".join(n for n in (
                    note, f"touching regime: limit from {lim.flows} stiff flows "
                    f"(min r {lim.points[-1][1] if lim.points else math.nan:.1e} closest fitted), "
                    f"threshold root {root:.10f}"
                    + (f", {len(lim.rejected)} unresolved flows skipped" if lim.rejected else ""),
                    lim.note) if n)
    return CriticalPressure(
        tbar=float(tbar),
        gamma=float(gamma),
        criterion=criterion,
        pc_ratio=pc,
        q_star_over_q_el=float(x_star),
        l_star_over_l_el=float(1.0 / x_star),
        l_star_over_R0=float(xb / x_star),
        boundary=bool(boundary),
        non_interval=bool(windows),
        windows=[(float(a), float(b)) for a, b in windows],
        pc_error_estimate=err,
        method=method,
        pc_threshold=pc_thr,
        flows=flows,
        stiff_flows=stiff,
        loose_flows=f.loose_flows,
        loose_fallbacks=f.fallbacks,
        nfev=nfev,
        seconds=time.perf_counter() - t0,
        converged=converged,
        note="; ".join(n for n in (note, f"{len(f.failed)} flows hit max_steps" if f.failed else "") if n),
        accuracy=_accuracy_dict(accuracy),
        flags=sorted(flags),
    )
