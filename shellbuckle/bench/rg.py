"""The renormalization bench (`shellbuckle bench rg`): the compiled flow against lambdify + solve_ivp.

The baseline is built from the same SymPy expressions (derive.rg.kernel_specs) with
sympy.lambdify and integrated with scipy's solve_ivp(DOP853) in s = -ln(q/q_el);
both run in the same process, one after the other, and their ratio is a column of the rows
(absolute times drift on shared machines, ratios much less).  run_bench returns the rows;
shellbuckle/cli/bench.py prints them.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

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


def _scipy_radau_flow(tbar, gamma, p_ratio, rtol):
    """Baseline for one stiff flow: scipy's Radau IIA (Python step loop) with the same
    generated right-hand side and exact Jacobian (generated/rg_stiff.py)."""
    from scipy.integrate import solve_ivp

    from generated import rg_stiff as G

    s0, s1 = -math.log(cutoff_x(tbar)), -math.log(boundary_x(gamma))
    Jm = np.empty((4, 4))

    def f(t, u):
        return np.array(G.regularized_rhs(u[0], u[1], u[2], u[3], tbar))

    def jac(t, u):
        G.jacobian(u, tbar, Jm)
        return Jm.copy()

    def end(t, u):
        return u[0] - s1

    end.terminal = True
    return solve_ivp(f, (0.0, 1e3), [s0, 1.0, p_ratio, 1.0], method="Radau", jac=jac, rtol=rtol,
                     atol=rtol * 1e-2, events=end)


def _startup(args, repeat=3):
    import subprocess
    import sys

    subprocess.run([sys.executable, *args], capture_output=True)  # warm the caches
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, *args], capture_output=True, check=True)
        best = min(best, time.perf_counter() - t)
    return best


def run_bench(curve_points=200, processes=2, startup=True, progress=False) -> list[dict]:
    """The cases as rows: case, ours_s, baseline_s, ratio = baseline/ours, target (a time: ours <= target;
    or a ratio: ratio >= target), target_kind, met, notes."""
    from shellbuckle import params
    from shellbuckle.progress import Progress
    from shellbuckle.rg import flow

    curve_points = params.check("points", curve_points)
    processes = params.check("processes", processes)
    flow.run(1.0, 1e8, 0.5, Accuracy(rtol=1e-10, atol=1e-12))  # load compiled kernels
    rhs = baseline_rhs()
    rows = []
    bar = Progress(6 + 2 * bool(startup), label="cases", enabled=progress)  # advanced by row()

    def row(name, ours, base, target, kind, note):
        bar.update()
        ratio = base / ours if ours > 0 else math.inf
        # target None: a variant shown for comparison (what a design choice buys), no target of its own
        met = None if target is None else bool(ours <= target if kind == "time" else ratio >= target)
        rows.append({"case": name, "ours_s": ours, "baseline_s": base, "ratio": ratio, "target": target,
                     "target_kind": kind, "met": met, "notes": note})

    t_base_kn = _cases_flow_and_kn(row, rhs)
    _cases_touching(row)
    _case_curve(row, curve_points, processes, t_base_kn)
    if startup:
        _cases_startup(row)
    bar.close()
    return rows


def _cases_flow_and_kn(row, rhs) -> float:
    """One flow, and the KN p_c to 1e-8 with its variants (Tbar = 1, gamma = 1e8); returns the baseline's KN p_c
    time (the unit of the curve's extrapolated baseline)."""
    from scipy.optimize import brentq

    from shellbuckle.rg import flow
    from shellbuckle.rg.criteria import critical_pressure

    acc = Accuracy(rtol=1e-10, atol=1e-12)
    tbar, gamma, p = 1.0, 1e8, 0.5
    t_ours, (summ, _) = _time(lambda: flow.run(tbar, gamma, p, acc), 50)
    t_base, sol = _time(lambda: baseline_flow(rhs, tbar, gamma, p, acc.rtol, acc.atol), 3)
    end_diff = abs(summ.k_end - sol.y[0, -1])
    row("one flow, rtol 1e-10 (Tbar=1, p=0.5 p_c)", t_ours, t_base, 100e-6, "time",
        f"nfev {summ.nfev} vs {sol.nfev}; |k_end diff| {end_diff:.1e}")

    acc8 = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-8)
    t_ours, res = _time(lambda: critical_pressure(tbar, gamma, "kn", acc8, check_interval=False), 20)
    lo, hi = res.pc_ratio - 0.02, res.pc_ratio + 0.02
    calls = {"n": 0}

    def fb(pp):
        calls["n"] += 1
        return baseline_kn_margin(rhs, tbar, gamma, pp, acc.rtol, acc.atol)[0]

    # best of 3, as ours is a best of 20: one ~60 ms run on a shared machine is often slowed
    # by a factor 2 (the ratio then looks better than it is)
    t_base_kn, root = _time(lambda: brentq(fb, lo, hi, xtol=1e-8), 3)
    calls["n"] //= 3
    row("p_c to 1e-8, KN criterion (Tbar=1)", t_ours, t_base_kn, 100.0, "ratio",
        f"{res.flows} flows per p_c ({res.loose_flows} of them sign-only at scan_rtol {acc8.scan_rtol:g}, "
        f"{res.loose_fallbacks} re-run; with bracket search) vs {calls['n']} (bracket given); "
        f"|diff| {abs(root - res.pc_ratio):.1e}")
    acc_t = replace(acc8, scan_rtol=0.0)
    t_tight, res_t = _time(lambda: critical_pressure(tbar, gamma, "kn", acc_t, check_interval=False), 20)
    row("p_c to 1e-8, KN, every flow at rtol (scan_rtol = 0)", t_tight, t_base_kn, None, "ratio",
        f"{res_t.flows} flows per p_c; |diff| {abs(res_t.pc_ratio - res.pc_ratio):.1e}")
    t_brent, res_b = _time(lambda: critical_pressure(tbar, gamma, "kn", acc8, check_interval=False, newton=False), 20)
    row("p_c to 1e-8, KN, value-only scan + Brent (no sensitivities)", t_brent, t_base_kn, None, "ratio",
        f"{res_b.flows} flows per p_c vs {res.flows} with the sensitivity slopes; "
        f"|diff| {abs(res_b.pc_ratio - res.pc_ratio):.1e}")
    return t_base_kn


def _cases_touching(row, gamma=1e8) -> None:
    """Touching regime: one stiff flow, and the converged (threshold -> 0) D_R p_c."""
    from generated import rg_stiff
    from shellbuckle.rg import flow
    from shellbuckle.rg.criteria import critical_pressure

    tt, pt, rt = 1e-3, 0.9753, Accuracy().stiff_rtol
    acc_s = Accuracy(rtol=rt, atol=rt * 1e-2, max_steps=50_000)
    flow.run(tt, gamma, pt, acc_s, kernels=rg_stiff)
    t_ours, (ss, _) = _time(lambda: flow.run(tt, gamma, pt, acc_s, kernels=rg_stiff), 5)
    t_base, rad = _time(lambda: _scipy_radau_flow(tt, gamma, pt, rt), 1)
    row(f"one stiff flow (Tbar=1e-3, p={pt}, rtol {rt:g})", t_ours, t_base, 10e-3, "time",
        f"Rodas4 compiled, {ss.steps} steps, {ss.nfev} RHS vs scipy Radau (same generated RHS and "
        f"Jacobian) {rad.nfev} RHS, {rad.njev} Jacobians")
    critical_pressure(tt, gamma, "dr")
    t_ours, res = _time(lambda: critical_pressure(tt, gamma, "dr"), 3)
    t_thr, thr = _time(lambda: critical_pressure(tt, gamma, "dr", Accuracy(dr_method="threshold")), 3)
    row("D_R p_c, touching regime (Tbar=1e-3), default limit", t_ours, t_thr + t_base * res.stiff_flows, 50e-3,
        "time", f"p_c {res.pc_ratio:.7f} +- {res.pc_error_estimate:.1e} ({res.method}); {res.flows} flows, "
        f"{res.stiff_flows} stiff; baseline = the explicit threshold root ({fmt_seconds(t_thr)}) + {res.stiff_flows} "
        "scipy Radau flows")


def _case_curve(row, curve_points, processes, t_base_kn) -> None:
    """Fig. pcs: the curve over Tbar for three criteria; the baseline extrapolated from its KN p_c time."""
    from shellbuckle.figures import pc_curve

    acc8 = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-8)
    tb = np.logspace(-4, 4, curve_points)
    pc_curve(tb[:4], 1e8, ("dr", "kn", "kappa"), acc8, processes)  # warm the workers' caches
    t0 = time.perf_counter()
    curve = pc_curve(tb, 1e8, ("dr", "kn", "kappa"), acc8, processes)
    t_curve = time.perf_counter() - t0
    t_base_curve = t_base_kn * len(curve) / max(processes, 1)
    ok = sum(r["pc_ratio"] is not None for r in curve)
    conv = sum(bool(r.get("converged")) for r in curve if r["criterion"] == "dr")
    row(f"Fig. pcs: {curve_points} Tbar x 3 criteria, {processes} processes", t_curve, t_base_curve, 5.0, "time",
        f"{ok}/{len(curve)} p_c found, {conv}/{curve_points} D_R converged (threshold -> 0 limit); "
        "baseline extrapolated from its measured KN p_c")


def _cases_startup(row) -> None:
    """Whole-process start-up of `pc` (warm cache) against `python -c pass`."""
    floor = _startup(["-c", "pass"])
    for crit, target in (("activation", 1.0), ("kn", 1.5)):
        t = _startup(["-m", "shellbuckle", "pc", "--tbar", "1", "--criterion", crit])
        row(f"start-up: whole process `pc --criterion {crit}` (warm cache)", t, floor, target, "time",
            "baseline = `python -c pass` on this machine")


def fmt_seconds(t):
    """A duration for the bench's text: us, ms or s."""
    if t < 1e-3:
        return f"{t * 1e6:.1f} us"
    if t < 1:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"
