"""`shellbuckle accuracy`: what accuracy costs in time (work-precision).

For each criterion, p_c(T)/p_c(0) at fixed Tbar is computed over a range of
integrator tolerances rtol (atol = rtol/100, root tolerance 1e-13 so that it does
not dominate), against a reference at rtol = 1e-13 whose own convergence is shown
(its difference to rtol = 1e-12).  Reported: error, wall time (best of 3) and
right-hand-side evaluations.  A second table shows the D_R threshold study
(docs/numerics.md): p_c of the D_R criterion as the threshold goes to zero; a third
the work-precision of the D_R criterion in the touching regime (Tbar = 1e-3): the
threshold root, the old extrapolation and the threshold-free limit (the default) at
several settings, against a tight limit computation and the Radau reference.
"""

from __future__ import annotations

import time

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
REF_RTOL = 1e-13


def _acc(rtol, **kw):
    # the table measures the error of loose tolerances too (1e-4, 1e-5): beyond what a p_c honours
    return Accuracy.beyond_honoured(rtol=rtol, atol=rtol * 1e-2, p_tol=1e-13, **kw)


def _timed(tbar, gamma, crit, acc, repeat=3):
    best, res = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        res = critical_pressure(tbar, gamma, crit, acc, check_interval=False)
        best = min(best, time.perf_counter() - t)
    return res, best


def work_precision(tbar=1.0, gamma=1e8, criteria=("dr", "kn", "kappa"), rtols=RTOLS, repeat=3, progress=None):
    """progress: a shellbuckle.progress.Progress, advanced by one per (criterion, rtol) and per reference."""
    rows = []
    for crit in criteria:
        ref, _ = _timed(tbar, gamma, crit, _acc(REF_RTOL), 1)
        ref2, _ = _timed(tbar, gamma, crit, _acc(1e-12), 1)
        _advance(progress, 2)
        ref_err = abs(ref.pc_ratio - ref2.pc_ratio) if ref.pc_ratio is not None else None
        for rt in rtols:
            res, t = _timed(tbar, gamma, crit, _acc(rt), repeat)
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


def threshold_study(tbars=(1e-3, 1e-2, 1.0), gamma=1e8, thresholds=(1e-2, 1e-3, 1e-4), progress=None):
    rows = []
    for t in tbars:
        for thr in thresholds:
            acc = Accuracy(dr_threshold=thr, p_tol=1e-11)
            res, sec = _timed(t, gamma, "dr", acc, 1)
            _advance(progress)
            rows.append({"tbar": t, "dr_threshold": thr, "pc_ratio": res.pc_ratio, "seconds": sec,
                         "nfev": res.nfev, "converged": res.converged})
    return rows


# Radau reference (tools/touching_limit.py, docs/numerics.md; tests/data/stiff_reference.json)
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


def touching_work_precision(tbar=1e-3, gamma=1e8, repeat=3):
    """Work-precision of the D_R critical pressure in the touching regime.

    Reference: the default limit method at stiff rtol 1e-13, floor 1e-6 (and, as a
    check, the Radau reference of tools/touching_limit.py where known)."""
    ref, _ = _timed(tbar, gamma, "dr", Accuracy(stiff_rtol=1e-13, dr_limit_floor=1e-6, dr_limit_tol=1e-7), 1)
    rows = []
    for name, kw in TOUCHING_SETTINGS:
        res, t = _timed(tbar, gamma, "dr", Accuracy(**kw), repeat)
        rows.append({"tbar": tbar, "setting": name, "pc_ratio": res.pc_ratio, "error": abs(res.pc_ratio - ref.pc_ratio),
                     "error_estimate": res.pc_error_estimate, "converged": res.converged, "seconds": t,
                     "nfev": res.nfev, "flows": res.flows, "reference": ref.pc_ratio,
                     "reference_estimate": ref.pc_error_estimate, "radau": RADAU_LIMIT.get(tbar)})
    return rows


def print_touching(rows, log=print):
    r0 = rows[0]
    radau = r0["radau"]
    log(f"D_R critical pressure in the touching regime, Tbar = {r0['tbar']:g}: reference {r0['reference']:.8f} "
        f"(limit, stiff rtol 1e-13, floor 1e-6, estimate {r0['reference_estimate']:.1e})"
        + (f"; Radau reference {radau[0]} +- {radau[1]:.0e}" if radau else ""))
    log(f"{'setting':<30s} {'p_c/p_c(0)':>12s} {'|error|':>9s} {'estimate':>9s} {'time':>9s} {'RHS evals':>10s}")
    for r in rows:
        est = "-" if r["error_estimate"] is None else f"{r['error_estimate']:.1e}"
        log(f"{r['setting']:<30s} {r['pc_ratio']:12.8f} {r['error']:9.1e} {est:>9s} {r['seconds'] * 1e3:7.1f}ms "
            f"{r['nfev']:10d}" + ("" if r["converged"] else "  (not converged)"))


def print_tables(wp, th, log=print):
    log("Work-precision of p_c(T)/p_c(0) at Tbar = %g, gamma = %g (reference rtol = 1e-13)" % (wp[0]["tbar"], wp[0]["gamma"]))
    log(f"{'criterion':<9s} {'rtol':>7s} {'p_c/p_c(0)':>16s} {'|error|':>9s} {'time':>9s} {'RHS evals':>10s}")
    for r in wp:
        err = "-" if r["error"] is None else f"{r['error']:.1e}"
        pc = "-" if r["pc_ratio"] is None else f"{r['pc_ratio']:.12f}"
        log(f"{r['criterion']:<9s} {r['rtol']:7.0e} {pc:>16s} {err:>9s} {r['seconds'] * 1e3:7.2f}ms {r['nfev']:10d}")
    seen = set()
    for r in wp:
        if r["criterion"] not in seen:
            seen.add(r["criterion"])
            ref_err = "-" if r["reference_error"] is None else f"{r['reference_error']:.1e}"
            log(f"  reference {r['criterion']}: {r['reference']}, |p(1e-13) - p(1e-12)| = {ref_err}")
    log("")
    log("D_R criterion against its threshold r = D_R/m (p_c is the limit threshold -> 0)")
    log(f"{'Tbar':>8s} {'threshold':>9s} {'p_c/p_c(0)':>14s} {'time':>9s} {'RHS evals':>10s}")
    for r in th:
        pc = "-" if r["pc_ratio"] is None else f"{r['pc_ratio']:14.10f}"
        log(f"{r['tbar']:8.0e} {r['dr_threshold']:9.0e} {pc:>14s} {r['seconds'] * 1e3:7.1f}ms {r['nfev']:10d}"
            + ("" if r["converged"] else "  (some flows hit max_steps)"))


def plot(wp, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    for crit in sorted({r["criterion"] for r in wp}):
        rs = [r for r in wp if r["criterion"] == crit and r["error"]]
        a.loglog([r["seconds"] for r in rs], [max(r["error"], 1e-16) for r in rs], "o-", label=crit)
        b.loglog([r["nfev"] for r in rs], [max(r["error"], 1e-16) for r in rs], "o-", label=crit)
    a.set(xlabel="wall time per p_c [s]", ylabel="|p_c error| / p_c(0)", title="work-precision (time)")
    b.set(xlabel="RHS evaluations per p_c", title="work-precision (evaluations)")
    a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def cmd_accuracy(a) -> int:
    from shellbuckle.progress import Progress

    with Progress(3 * (2 + len(RTOLS)) + 9, label="settings", enabled=not a.no_progress) as bar:
        bar.set_label("work-precision")
        wp = work_precision(a.tbar, a.gamma, progress=bar)
        bar.set_label("D_R threshold study")
        th = threshold_study(progress=bar)
    print_tables(wp, th)
    print("")
    print_touching(touching_work_precision())
    if a.plot:
        try:
            plot(wp, a.plot)
            print(f"wrote {a.plot}")
        except ImportError:
            print("matplotlib not installed: pip install 'shellbuckle[plot]'")
    return 0


def add_cli(sub):
    p = sub.add_parser("accuracy", help="work-precision table: error against time and RHS evaluations")
    from shellbuckle.cli import options

    options.add_argument(p, "--tbar", default=1.0, help="Tbar = kB T sqrt(gamma)/kappa")
    options.add_argument(p, "--gamma", default=1e8, help="Foeppl-von Karman number")
    p.add_argument("--plot", help="write a work-precision PNG here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=cmd_accuracy)
