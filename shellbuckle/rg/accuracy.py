"""What accuracy costs in time (work-precision): the rows of `shellbuckle accuracy` (printed by cli/accuracy.py).

For each criterion, p_c(T)/p_c(0) at fixed Tbar is computed over a range of
integrator tolerances rtol (atol = rtol/100, root tolerance 1e-13 so that it does
not dominate), against a reference at rtol = 1e-13 whose own convergence is shown
(its difference to rtol = 1e-12).  Reported: error, wall time (best of 3) and
right-hand-side evaluations.  A second table shows the D_R threshold study
(docs/notes/numerics/): p_c of the D_R criterion as the threshold goes to zero; a third
the work-precision of the D_R criterion in the touching regime (Tbar = 1e-3): the
threshold root, the old extrapolation and the threshold-free limit (the default) at
several settings, against a tight limit computation and the Radau reference.
"""

from __future__ import annotations

import time

from shellbuckle import params
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
REF_RTOL = 1e-13


def _acc(rtol, **kw):
    # the table measures the error of loose tolerances too (1e-4, 1e-5): beyond what a p_c honours
    return Accuracy.beyond_honoured(rtol=rtol, atol=rtol * 1e-2, p_tol=1e-13, **kw)


def _timed(tbar, gamma, crit, acc, repeat=3, kernels=None):
    best, res = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        res = critical_pressure(tbar, gamma, crit, acc, check_interval=False, kernels=kernels)
        best = min(best, time.perf_counter() - t)
    return res, best


def work_precision(tbar=1.0, gamma=1e8, criteria=params.RG_CRITERIA, rtols=RTOLS, repeat=3, progress=None,
                   kernels=None):
    """progress: a shellbuckle.progress.Progress, advanced by one per (criterion, rtol) and per reference;
    kernels: a model's (shellbuckle.models.bind; default the paper's)."""
    rows = []
    for crit in criteria:
        ref, _ = _timed(tbar, gamma, crit, _acc(REF_RTOL), 1, kernels)
        ref2, _ = _timed(tbar, gamma, crit, _acc(1e-12), 1, kernels)
        _advance(progress, 2)
        ref_err = abs(ref.pc_ratio - ref2.pc_ratio) if ref.pc_ratio is not None else None
        for rt in rtols:
            res, t = _timed(tbar, gamma, crit, _acc(rt), repeat, kernels)
            _advance(progress)
            err = abs(res.pc_ratio - ref.pc_ratio) if res.pc_ratio is not None and ref.pc_ratio is not None else None
            rows.append({
                "criterion": crit, "tbar": tbar, "gamma": gamma, "rtol": rt, "pc_ratio": res.pc_ratio,
                "error": err, "seconds": t, "nfev": res.nfev, "flows": res.flows,
                "reference": ref.pc_ratio, "reference_error": ref_err,
            })
    return rows


def _advance(progress, n=1):
    if progress is not None:
        progress.update(n)


def threshold_study(tbars=(1e-3, 1e-2, 1.0), gamma=1e8, thresholds=(1e-2, 1e-3, 1e-4), progress=None, kernels=None):
    rows = []
    for t in tbars:
        for thr in thresholds:
            acc = Accuracy(dr_threshold=thr, p_tol=1e-11)
            res, sec = _timed(t, gamma, "dr", acc, 1, kernels)
            _advance(progress)
            rows.append({"tbar": t, "dr_threshold": thr, "pc_ratio": res.pc_ratio, "seconds": sec,
                         "nfev": res.nfev, "converged": res.converged})
    return rows


# Radau reference (research/touching_limit.py, docs/notes/numerics/; tests/data/stiff_reference.json)
RADAU_LIMIT = {1e-3: (0.975726, 7e-6), 1e-2: (0.962107, 1.5e-5)}
TOUCHING_SETTINGS = (
    ("threshold 1e-3 (old default)", dict(dr_method="threshold")),
    ("threshold 1e-4", dict(dr_method="threshold", dr_threshold=1e-4)),
    ("extrapolate 1e-3/1e-4", dict(dr_method="extrapolate")),
    ("limit, floor 1e-4", dict(dr_limit_floor=1e-4, dr_limit_tol=1e-3)),
    ("limit, floor 3e-5", dict(dr_limit_floor=3e-5, dr_limit_tol=1e-4)),
    ("limit, floor 1e-5", dict(dr_limit_floor=1e-5, dr_limit_tol=3e-5)),
    ("limit, stiff rtol 1e-10", dict(stiff_rtol=1e-10)),
    ("limit (default)", dict()),
    ("limit, stiff rtol 1e-12", dict(stiff_rtol=1e-12)),
)


def touching_work_precision(tbar=1e-3, gamma=1e8, repeat=3, kernels=None):
    """Work-precision of the D_R critical pressure in the touching regime.

    Reference: the default limit method at stiff rtol 1e-13, floor 1e-6 (and, as a
    check, the Radau reference of research/touching_limit.py where known: the paper's model only)."""
    ref, _ = _timed(tbar, gamma, "dr", Accuracy(stiff_rtol=1e-13, dr_limit_floor=1e-6, dr_limit_tol=1e-7), 1, kernels)
    rows = []
    for name, kw in TOUCHING_SETTINGS:
        res, t = _timed(tbar, gamma, "dr", Accuracy(**kw), repeat, kernels)
        rows.append({"tbar": tbar, "setting": name, "pc_ratio": res.pc_ratio, "error": abs(res.pc_ratio - ref.pc_ratio),
                     "error_estimate": res.pc_error_estimate, "converged": res.converged, "seconds": t,
                     "nfev": res.nfev, "flows": res.flows, "reference": ref.pc_ratio,
                     "reference_estimate": ref.pc_error_estimate,
                     "radau": RADAU_LIMIT.get(tbar) if kernels is None else None})
    return rows
