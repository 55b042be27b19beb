"""Critical pressures from the renormalized flow (Sec. II.C-D of the paper).

Criteria, each the smallest bare pressure that triggers it:

* ``dr``    D_R(q*) = 0 for some pi/R0 <= q* <= Lambda (the paper's criterion,
            Eq. eq:bc0).  By default (``accuracy.dr_method = "limit"``) the limit
            threshold -> 0 of the smallest p at which r = D_R/m reaches
            ``accuracy.dr_threshold``: in the blow-up regime the threshold root is
            that limit already; in the touching regime it is refined by
            shellbuckle/rg/limit.py (stiff flows, fit of the turned-away minima),
            with an error estimate (docs/notes/numerics/);
* ``kn``    p_R(q*) = 4 sqrt(kappa_R Y_R)/R0^2 (Kosmrlj and Nelson);
* ``kappa`` kappa_R(q) = 0 (the green line of Fig. pcs), before D_R reaches 0.

Each margin is a continuous function of the bare pressure that is positive while
the criterion is not met; the smallest root is found by a scan (which also looks
into dips of the margin, so that a thin buckling window is not missed), then
Brent's method.  Sets of buckling pressures that are not an interval (the
S-shape near Tbar = 0.0123) are reported.

This module is the dispatch: critical_pressure runs the steps kept in the modules by job
(rg/margin.py the margins and their cache, rg/scan.py the bracket, first cell, Brent and the fine window
scans, rg/kn.py KN's Newton on the sensitivities, rg/certify.py the certifying scan and the windows above
the root, rg/dr.py the threshold -> 0 limit, rg/zero.py Tbar = 0, rg/record.py the record).
"""

from __future__ import annotations

import math
import time
from types import ModuleType

import numpy as np

from shellbuckle.params import RG_CRITERIA as CRITERIA
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.certify import certify_below, window_ceiling, windows_above
from shellbuckle.rg.dr import apply_dr_limit, stiff_twin
from shellbuckle.rg.flow import Accuracy
from shellbuckle.rg.kn import newton_root
from shellbuckle.rg.margin import BracketError, Margin, MarginCache, margin  # noqa: F401  (public names of rg.criteria)
from shellbuckle.rg.record import CriticalPressure, PcDraft, accuracy_dict
from shellbuckle.rg.roots import NoSignChange
from shellbuckle.rg.scan import (
    brent_between,
    expand_bracket,
    first_cell,
    jumps_at,
    kappa_bracket,
    merge_intervals,
    window_check,
)
from shellbuckle.rg.zero import zero_temperature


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
    fine.accuracy = accuracy_dict(accuracy)
    fine.method = "extrapolate"
    fine.pc_threshold = coarse.pc_ratio
    fine.pc_error_estimate = None  # no estimate: ~2e-4 against the stiff reference (docs/notes/numerics/)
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

    newton (kn, every model with a stiff module): use the margin's slope from the forward sensitivities:
    a scan of every second grid point with a cubic Hermite dip test, and safeguarded
    Newton for the root (docs/notes/numerics/); False: value-only scan and Brent.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
    _flow.check_inputs(tbar, gamma)
    if tbar == 0.0:
        return zero_temperature(gamma, criterion, accuracy, kernels)
    t0 = time.perf_counter()
    try:
        return _critical_pressure(tbar, gamma, criterion, accuracy, kernels, bracket, hint, check_interval,
                                  dr_result, newton)
    except NoSignChange as exc:  # the scan lost its bracket: a numerical failure, flagged (a bracket the
        # caller passed that encloses no sign change stays a BracketError)
        return CriticalPressure(
            tbar, gamma, criterion, None, None, None, None, None, seconds=time.perf_counter() - t0,
            converged=False, note=f"root finding failed: {exc}", flags=["no_bracket"],
            accuracy=accuracy_dict(accuracy),
        )


def _paper_stiff():
    from generated import rg_stiff

    return rg_stiff


def _critical_pressure(
    tbar: float,
    gamma: float,
    criterion: str,
    accuracy: Accuracy,
    kernels: ModuleType | None,
    bracket: tuple[float, float] | None,
    hint: float | None,
    check_interval: bool,
    dr_result: "CriticalPressure | None",
    newton: bool,
) -> CriticalPressure:
    """critical_pressure for Tbar > 0 (inputs checked), step by step: bracket, first cell of the coarse
    scan, certificate below it, root, fine window scans, q*, windows above, D_R threshold -> 0 limit."""
    if criterion == "dr" and (accuracy.dr_extrapolate or accuracy.dr_method == "extrapolate"):
        return _extrapolated_dr(tbar, gamma, accuracy, kernels, bracket, hint, check_interval)
    t0 = time.perf_counter()
    # the stiff twin of the kernels: generated/rg_stiff.py for the paper's, the model's own
    # rg_stiff.py (parameters bound) for a model's; it also holds the Newton sensitivities
    # (end_slope, printed into every model's rg_stiff.py; shellbuckle/rg/sensitivity.py)
    stiff = stiff_twin(kernels)
    use_newton = newton and criterion == "kn" and stiff[1] and hasattr(stiff[0] or _paper_stiff(), "end_slope")
    f = MarginCache(criterion, tbar, gamma, accuracy, kernels, slopes=use_newton, loose=criterion == "kn")
    try:
        p_lo, p_hi = _bracket_for(f, criterion, tbar, gamma, accuracy, kernels, bracket, hint, check_interval,
                                  dr_result)
    except BracketError as exc:
        return CriticalPressure(
            tbar, gamma, criterion, None, None, None, None, None, flows=f.flows, nfev=f.nfev,
            seconds=time.perf_counter() - t0, converged=False, note=str(exc), accuracy=accuracy_dict(accuracy),
        )
    if not (f.sval(p_lo) > 0.0 >= f.sval(p_hi)):
        raise BracketError(f"bracket [{p_lo}, {p_hi}] does not enclose a sign change of the {criterion} margin")
    grid, vals, lo, hi, note = first_cell(f, p_lo, p_hi, accuracy, 2 if use_newton else 1)
    notes, flags = [note], set()
    # certify that no buckled pressure lies below the root's cell (from p = 0, or the bracket's
    # lower end if that is negative): the bracket and the coarse scan only sampled [p_lo, p_hi]
    cert = certify_below(f, min(0.0, float(grid[0])), float(lo))
    if cert.uncertified:
        flags.add("root_uncertified")
        notes.append("smallest root not certified: " + "; ".join(cert.uncertified[:3]))
    if cert.cell is not None:
        lo, hi = cert.cell
        notes.append(f"buckling below the first scan's root found by the certifying scan (p = {hi:.6f} buckles)")
    root = newton_root(f, lo, hi, accuracy.p_tol) if use_newton and cert.cell is None else None
    if root is None:  # the ends' signs are known (loose flows will do there), the iterates at rtol
        root = brent_between(f, lo, hi, accuracy.p_tol)
    gaps = []
    jumped = jumps_at(f, root, accuracy)
    if accuracy.window_points > 0 and jumped:
        root, gaps, wnote = window_check(f, root, accuracy)
        notes.append(wnote)
    m_at, x_star = _margin_at_root(f, criterion, root, lo, hi, accuracy.p_tol)
    windows = list(gaps)
    if check_interval:  # scan above the root to the ceiling: does buckling stop again (non-interval set)?
        fine_end = root + (accuracy.window_width if accuracy.window_points > 0 and jumped else 0.0)
        known = [(p, v) for p, v in zip(grid, vals) if np.isfinite(v)] + cert.samples
        windows = merge_intervals(gaps + windows_above(f, fine_end, window_ceiling(kernels, root), known, 1e-6),
                                  10 * accuracy.p_tol)
    if criterion == "kappa" and m_at.note == "dr_first":
        notes.append("D_R reaches 0 before kappa_R does")
    draft = PcDraft(pc=float(root), err=accuracy.p_tol, method="root", x_star=x_star, converged=not f.failed,
                    notes=notes)
    apply_dr_limit(draft, f, criterion, root, m_at.note, jumped, stiff)
    draft.note(f"{len(f.failed)} flows hit max_steps" if f.failed else "")
    return draft.record(f, windows, flags, time.perf_counter() - t0)


def _bracket_for(f: MarginCache, criterion, tbar, gamma, accuracy, kernels, bracket, hint, check_interval,
                 dr_result) -> tuple[float, float]:
    """The bracket [p_lo, p_hi] of the root: the caller's, below the D_R root (kappa), or expanded from a guess."""
    if bracket is not None:
        return bracket
    if criterion == "kappa":
        if dr_result is None:
            thr = accuracy.replace(dr_method="threshold", dr_extrapolate=False)
            dr_result = critical_pressure(tbar, gamma, "dr", thr, kernels, check_interval=False)
            f.flows, f.nfev = f.flows + dr_result.flows, f.nfev + dr_result.nfev  # part of this answer's cost
        return kappa_bracket(f, accuracy, dr_result)
    return expand_bracket(f, hint, probe=not check_interval)


def _margin_at_root(f: MarginCache, criterion: str, root: float, lo: float, hi: float, p_tol: float):
    """(the margin at the root, q*/q_el).  q* from a full-tolerance flow of the root iterations within p_tol above the
    root if there is one, else one just above it; where that flow has no q* (or it fired through the D_R
    threshold, or the criterion is dr), the flow just below the root gives it (touching; also a seed of
    the touching limit, so it is run for dr and dr_stop even when q* is known)."""

    def near(side):
        a, b = (root, root + p_tol) if side > 0 else (root - p_tol, root)
        for p, m in f.cache.items():
            if a <= p <= b and (m.value <= 0.0 if side > 0 else m.value > 0.0):
                return m
        return f(min(hi, root + p_tol) if side > 0 else max(lo, root - p_tol))

    m_at = near(+1)
    x_star = m_at.x_star
    if criterion == "dr" or m_at.note == "dr_stop" or not math.isfinite(x_star):
        m_below = near(-1)
        if not math.isfinite(x_star):
            x_star = m_below.x_star
    return m_at, x_star
