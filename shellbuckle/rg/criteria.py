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
from types import ModuleType

import numpy as np

from shellbuckle.params import RG_CRITERIA as CRITERIA
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.certify import _ceiling, _certify_below, _windows_above
from shellbuckle.rg.dr import _stiff_twin
from shellbuckle.rg.flow import Accuracy
from shellbuckle.rg.margin import BracketError, Margin, _Counter, margin  # noqa: F401  (public names of rg.criteria)
from shellbuckle.rg.record import CriticalPressure, _accuracy_dict
from shellbuckle.rg.roots import NoSignChange, brentq  # scipy's algorithm without importing scipy.optimize (~1 s)
from shellbuckle.rg.scan import _bracket, _jumps_at, _merge, _rtsafe, _scan, _window_check
from shellbuckle.rg.zero import _zero_temperature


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
