"""`shellbuckle bench`: speed of the compiled flow against a lambdify + solve_ivp baseline.

The baseline is built from the same SymPy expressions (derive.rg.kernel_specs) with
sympy.lambdify and integrated with scipy's solve_ivp(DOP853) in s = -ln(q/q_el);
both run in the same process, one after the other, and the ratio is printed
(absolute times drift on shared machines, ratios much less).
"""

from __future__ import annotations

import math
import time

import numpy as np

from shellbuckle.rg.flow import Accuracy, boundary_x, cutoff_x


def baseline_rhs():
    """lambdify of the generated flow's SymPy source (no hand-typed expression)."""
    import sympy as sp

    from derive import rg
    from derive.model import paper_model

    spec = {s.name: s for s in rg.kernel_specs(paper_model())}["flow_rhs"]
    f = sp.lambdify(spec.args, [e for _, e in spec.outputs], modules="math", cse=True)

    def rhs(s, yv, tbar):
        x = math.exp(-s)
        return f(yv[0], yv[1], yv[2], x, tbar)

    return rhs


def baseline_flow(rhs, tbar, gamma, p_ratio, rtol, atol):
    from scipy.integrate import solve_ivp

    s0, s1 = -math.log(cutoff_x(tbar)), -math.log(boundary_x(gamma))
    sol = solve_ivp(rhs, (s0, s1), [1.0, p_ratio, 1.0], method="DOP853", rtol=rtol, atol=atol, args=(tbar,))
    return sol


def baseline_kn_margin(rhs, tbar, gamma, p_ratio, rtol, atol):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sol = baseline_flow(rhs, tbar, gamma, p_ratio, rtol, atol)
        except (ZeroDivisionError, OverflowError, ValueError):
            return -1.0, 0
    k, P, y = sol.y
    h = np.sqrt(np.clip(k, 0, None) * y) - P
    if sol.status != 0:  # the flow broke down before q = pi/R0: singular, counted as triggered
        return min(float(np.min(h)), -1e-3), sol.nfev
    return float(np.min(h)), sol.nfev


def _time(fn, repeat):
    best = math.inf
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def run_bench(log=print, curve_points=200, processes=2):
    from scipy.optimize import brentq

    from shellbuckle import errors
    from shellbuckle.figures import pc_curve
    from shellbuckle.rg import flow
    from shellbuckle.rg.criteria import critical_pressure

    curve_points = errors.check("points", curve_points)
    processes = errors.check("processes", processes)

    acc = Accuracy(rtol=1e-10, atol=1e-12)
    tbar, gamma, p = 1.0, 1e8, 0.5
    flow.run(tbar, gamma, p, acc)  # load compiled kernels
    rhs = baseline_rhs()
    rows = []

    t_ours, (summ, _) = _time(lambda: flow.run(tbar, gamma, p, acc), 50)
    t_base, sol = _time(lambda: baseline_flow(rhs, tbar, gamma, p, acc.rtol, acc.atol), 3)
    end_diff = abs(summ.k_end - sol.y[0, -1])
    rows.append(("one flow, rtol 1e-10 (Tbar=1, p=0.5 p_c)", t_ours, t_base, f"nfev {summ.nfev} vs {sol.nfev}; "
                 f"|k_end diff| {end_diff:.1e}", 100e-6))

    acc8 = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-8)
    t_ours, res = _time(lambda: critical_pressure(tbar, gamma, "kn", acc8, check_interval=False), 5)
    lo, hi = res.pc_ratio - 0.02, res.pc_ratio + 0.02
    calls = {"n": 0}

    def fb(pp):
        calls["n"] += 1
        return baseline_kn_margin(rhs, tbar, gamma, pp, acc.rtol, acc.atol)[0]

    t0 = time.perf_counter()
    root = brentq(fb, lo, hi, xtol=1e-8)
    t_base = time.perf_counter() - t0
    rows.append(("p_c to 1e-8, KN criterion (Tbar=1)", t_ours, t_base,
                 f"{res.flows} flows (with bracket search) vs {calls['n']} (bracket given); "
                 f"|diff| {abs(root - res.pc_ratio):.1e}", 10e-3))

    tb = np.logspace(-4, 4, curve_points)
    pc_curve(tb[:4], 1e8, ("dr", "kn", "kappa"), acc8, processes)  # warm the workers' caches
    t0 = time.perf_counter()
    curve = pc_curve(tb, 1e8, ("dr", "kn", "kappa"), acc8, processes)
    t_curve = time.perf_counter() - t0
    # baseline: per-p_c cost of the baseline (measured above, KN, bracket given) times the number of p_c
    t_base_curve = t_base * len(curve) / max(processes, 1)
    ok = sum(r["pc_ratio"] is not None for r in curve)
    rows.append((f"Fig. pcs: {curve_points} Tbar x 3 criteria, {processes} processes", t_curve, t_base_curve,
                 f"{ok}/{len(curve)} p_c found; baseline extrapolated from its measured KN p_c", 5.0))
    log(f"{'case':<48s} {'ours':>11s} {'baseline':>11s} {'speed-up':>9s} {'target':>9s}  notes")
    for name, a, b, note, target in rows:
        flag = "ok" if a <= target else "MISSED"
        log(f"{name:<48s} {_fmt(a):>11s} {_fmt(b):>11s} {b / a:9.0f}x {_fmt(target):>7s} {flag:>2s}  {note}")
    return rows


def _fmt(t):
    if t < 1e-3:
        return f"{t * 1e6:.1f} us"
    if t < 1:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


def add_cli(sub):
    p = sub.add_parser("bench", help="speed against the lambdify + solve_ivp baseline (ratios)")
    from shellbuckle import errors

    errors.add_argument(p, "--points", default=200, help="Tbar values of the Fig. pcs curve")
    errors.add_argument(p, "--processes", default=2, help="worker processes")
    p.set_defaults(func=lambda a: (run_bench(curve_points=a.points, processes=a.processes), 0)[1])


if __name__ == "__main__":
    run_bench()
