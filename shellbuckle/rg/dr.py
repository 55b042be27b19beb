"""The D_R threshold -> 0 limit applied to a threshold root (dr, and kn where it fires through D_R ~ 0).

In the touching regime the root at accuracy.dr_threshold is refined by shellbuckle/rg/limit.py (stiff
flows, fit of the turned-away minima, seeded with the margin cache's flows below the root); in the
blow-up regime the threshold root is that limit already (docs/notes/numerics/).
"""

from __future__ import annotations

import math

from shellbuckle.rg.limit import LimitResult, touching_limit
from shellbuckle.rg.margin import MarginCache
from shellbuckle.rg.record import PcDraft


def stiff_twin(kernels):
    """(stiff kernels for touching_limit, available?): None means the paper's generated/rg_stiff.py."""
    if kernels is None:
        return None, True
    twin = getattr(kernels, "stiff", None)
    if callable(twin):  # a model's BoundKernels (shellbuckle.models)
        got = twin()
        return got, got is not None
    # a bare module: only the paper's rg_flow has a known twin
    return None, getattr(kernels, "MODEL_NAME", "") == "paper"


def apply_dr_limit(draft: PcDraft, f: MarginCache, criterion: str, root: float, note_at_root: str, jumped: bool,
                   stiff: tuple) -> None:
    """dr: the threshold root becomes pc_threshold, and pc the threshold -> 0 limit where the flows touch;
    kn that fired through the D_R threshold (note_at_root "dr_stop"): its limit is the D_R limit, taken if
    h = sqrt(k y) - P stays > 0 on the turned-away flows below it (h ~ 0.97 r there).  stiff: stiff_twin's
    answer; jumped: the margin jumps at the root (blow-up).  Nothing to do for kappa."""
    tbar, accuracy = f.tbar, f.accuracy
    stiff_kernels, stiff_ok = stiff
    # at Tbar = 0 nothing renormalizes: min r is linear in 1 - p, not quadratic (no tangency
    # of a fluctuating flow), and the limit fit does not apply; the threshold root stays
    touching = tbar > 0.0 and accuracy.dr_method == "limit"
    if criterion == "kn" and touching and note_at_root == "dr_stop":
        if not stiff_ok:
            draft.note("KN fired through the D_R threshold; its threshold -> 0 limit is not available for this "
                       "model (no stiff kernels generated)")
            return
        draft.pc_thr = float(root)
        _kn_limit(draft, _limit(draft, f, root, stiff_kernels, reseed=True), root, accuracy)
    elif criterion == "dr":
        draft.pc_thr, draft.method = float(root), "threshold"
        if accuracy.dr_method == "limit" and jumped:
            draft.method = "limit: threshold-independent (blow-up)"
        elif touching and not stiff_ok:
            draft.note("threshold -> 0 limit not available for this model (no stiff kernels generated): D_R "
                       "threshold value")
        elif touching:
            _dr_limit(draft, _limit(draft, f, root, stiff_kernels, reseed=False), root, accuracy)


def _limit(draft: PcDraft, f: MarginCache, root: float, stiff_kernels, reseed: bool) -> LimitResult:
    """touching_limit seeded with the full-tolerance flows below the root that ended with min r > 0.

    reseed (kn): the fit starts from the closest full-tolerance flow below the root and one at least 5e-4
    below it: the closest such loose-flow pressure is re-run at rtol first."""
    if reseed:
        far = [p for p in f.loose_cache if p <= root - 5e-4 and p not in f.cache]
        if far:
            f(max(far))
    seeds = [(p, m.summary.min_r) for p, m in f.cache.items()
             if p < root and m.summary.status == "end" and m.summary.min_r > 0.0]
    lim = touching_limit(f.tbar, f.gamma, seeds, f.accuracy, kernels=stiff_kernels)
    draft.stiff, draft.stiff_nfev = lim.flows, lim.nfev
    return lim


def _kn_limit(draft: PcDraft, lim: LimitResult, root: float, accuracy) -> None:
    if lim.p0 is not None and not lim.blow_up and lim.min_h > 0.0:
        draft.pc, draft.err = float(lim.p0), float(lim.error)
        draft.method = "limit: with D_R -> 0 (touching), rodas4 fit"
        draft.converged = draft.converged and draft.err < accuracy.dr_limit_tol
        if math.isfinite(lim.x_star):
            draft.x_star = lim.x_star
        draft.note(f"touching regime: KN fires with D_R -> 0; limit from {lim.flows} "
                   f"stiff flows (min h {lim.min_h:.1e}), threshold root {root:.10f}")
    elif lim.blow_up:  # D_R blows up first: the threshold root is threshold-independent
        draft.note("KN fires with the D_R blow-up")
    else:
        draft.method, draft.err, draft.converged = "threshold", None, False
        draft.note("KN fired through the D_R threshold and its limit was not found "
                   f"({lim.note or 'h <= 0 on the stiff flows'})")


def _dr_limit(draft: PcDraft, lim: LimitResult, root: float, accuracy) -> None:
    if lim.p0 is None:
        draft.converged, draft.err = False, None
        draft.note(f"threshold -> 0 limit failed: {lim.note}")
        return
    draft.pc, draft.err = float(lim.p0), float(lim.error)
    draft.method = ("limit: rodas4 bisection, blow-up below the tangency" if lim.blow_up
                    else "limit: rodas4 fit of turned-away minima")
    draft.converged = draft.converged and draft.err < accuracy.dr_limit_tol
    if math.isfinite(lim.x_star):
        draft.x_star = lim.x_star
    draft.note(f"touching regime: limit from {lim.flows} stiff flows "
               f"(min r {lim.points[-1][1] if lim.points else math.nan:.1e} closest fitted), "
               f"threshold root {root:.10f}"
               + (f", {len(lim.rejected)} unresolved flows skipped" if lim.rejected else ""),
               lim.note)
