#!/usr/bin/env python
"""The threshold -> 0 limit of the D_R critical pressure in the touching regime.

Research script (not part of the package or of the tests); results are in
docs/notes/numerics/, section "The threshold -> 0 limit in the touching regime (stiff
reference)".

The flow (s, k, P, y) parametrized by arc length tau (generated.rg_flow.regularized_rhs,
autonomous, finite at D_R = 0) is integrated with scipy's implicit Radau IIA (order 5,
rtol = 1e-12, atol = 1e-14: 1e-10 is NOT enough below delta ~ 1e-5) with an exact Jacobian: the kernel_specs expressions of regularized_rhs are
differentiated with SymPy, lambdified (math, cse=True) and compiled with numba.
Stepped by hand: r = D_R/m = delta (terminal) and s = s_end are located on the dense
output, local minima of r (dr/dtau from - to +) refined there; a step cap marks flows
captured by the slow manifold into D_R = 0 = dD_R/dq.  Then min r(p) is scanned just
below the limit at rtol 1e-12 and 1e-13 and fitted by C (p0 - p)^a.

p_c(delta) = the smallest bare p_ratio whose flow reaches r <= delta, by bisection.

    python research/touching_limit.py                 # everything (~2.5 min)
    python research/touching_limit.py --quick         # Tbar = 1e-3 only
    python research/touching_limit.py --json out.json

Results (JSON) go to /tmp/touching_limit.json by default.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numba
import numpy as np
import sympy as sp
from scipy.integrate import BDF, LSODA, Radau
from scipy.optimize import brentq, minimize_scalar

from generated import rg_flow as G
from shellbuckle.rg.flow import boundary_x, cutoff_x

GAMMA = 1e8
BRACKETS = {1e-3: (0.95, 1.0), 1e-2: (0.94, 1.0)}
# pressures just below the limit, where the flow still turns away (min r > 0, resolved)
SCANS = {1e-3: [0.9755, 0.97555, 0.9756, 0.97562, 0.97565], 1e-2: [0.9612, 0.9615, 0.9618, 0.962, 0.9622]}


# ------------------------------------------------------------------ kernels
def build_kernels():
    """Compiled regularized RHS and its exact 4x4 Jacobian (row-major tuple of 16)."""
    from derive.model import paper_model
    from derive.rg import kernel_specs

    specs = {s.name: s for s in kernel_specs(paper_model())}
    reg = specs["regularized_rhs"]
    args = reg.args  # (s, k, P, y, Tbar)
    F = [e for _, e in reg.outputs]
    J = [sp.diff(f, v) for f in F for v in args[:4]]
    fun = numba.njit(sp.lambdify(args, tuple(F), "math", cse=True))
    jac = numba.njit(sp.lambdify(args, tuple(J), "math", cse=True))
    return fun, jac


FUN = JAC = None


def kernels():
    global FUN, JAC
    if FUN is None:
        FUN, JAC = build_kernels()
    return FUN, JAC


def check_kernels(tbar=1e-3, n=50, seed=1):
    """Max relative deviation from the generated kernel, and Jacobian vs central FD."""
    fun, jac = kernels()
    rng = np.random.default_rng(seed)
    dev, jdev = 0.0, 0.0
    for _ in range(n):
        v = np.array([rng.uniform(-4, 3), rng.uniform(0.2, 2), rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5)])
        a = np.array(fun(*v, tbar))
        b = np.array(G.regularized_rhs(*v, tbar))
        dev = max(dev, np.max(np.abs(a - b)) / max(1e-300, np.max(np.abs(b))))
        Jn = np.array(jac(*v, tbar)).reshape(4, 4)
        Jf = np.zeros((4, 4))
        for j in range(4):
            e = np.zeros(4)
            e[j] = 1e-6 * max(1.0, abs(v[j]))
            Jf[:, j] = (np.array(fun(*(v + e), tbar)) - np.array(fun(*(v - e), tbar))) / (2 * e[j])
        jdev = max(jdev, np.max(np.abs(Jn - Jf)) / max(1e-300, np.max(np.abs(Jn))))
    return dev, jdev


# ------------------------------------------------------------------ one flow
METHODS = {"Radau": Radau, "BDF": BDF, "LSODA": LSODA}


def flow(tbar, p, delta, method="Radau", rtol=1e-12, atol=1e-14, max_steps=20_000, record=0, tau_max=1e3):
    """One flow from x_max = cutoff down to pi gamma^-1/4, or until r = D_R/m <= delta.

    Stepped by hand (scipy's OdeSolver classes) so that the work can be capped.  After
    each step: r <= delta is located on the dense output (terminal), interior minima of
    r (dr/dtau from - to +) are refined on it, s >= s_end ends the flow.
    status: "hit" (r reached delta), "end" (reached pi/R0 with r > delta), "max_steps"
    (the cap; with the last state, see classify()), "failed".
    """
    fun, jac = kernels()
    s0 = -math.log(cutoff_x(tbar))
    s_end = -math.log(boundary_x(GAMMA))

    def f(t, u):
        return np.array(fun(u[0], u[1], u[2], u[3], tbar))

    def J(t, u):
        return np.array(jac(u[0], u[1], u[2], u[3], tbar)).reshape(4, 4)

    def r_of(u):
        return G.margins(u[0], u[1], u[2], u[3])[0]

    def slope(u):
        g = fun(u[0], u[1], u[2], u[3], tbar)
        return G.margin_slopes(u[0], u[1], u[2], u[3], g[0], g[1], g[2], g[3])[0]

    t0 = time.perf_counter()
    sv = METHODS[method](f, 0.0, np.array([s0, 1.0, p, 1.0]), tau_max, rtol=rtol, atol=atol, jac=J)
    u = sv.y.copy()
    min_r, s_min, tau_min = r_of(u), u[0], 0.0
    sl_old = slope(u)
    status, steps = "max_steps", 0
    traj = []
    while steps < max_steps:
        sv.step()
        if sv.status == "failed":
            status = "failed"
            break
        steps += 1
        u = sv.y
        rn, sln = r_of(u), slope(u)
        if record and (steps % record == 0 or rn < 1e-2):
            traj.append((sv.t, *u, rn))
        if rn <= delta:
            dn = sv.dense_output()
            tc = brentq(lambda t: r_of(dn(t)) - delta, sv.t_old, sv.t, xtol=1e-15, rtol=1e-15)  # noqa: B023 - called at once, inside the loop
            min_r, s_min, tau_min, status = delta, dn(tc)[0], tc, "hit"
            break
        if u[0] >= s_end or (sl_old < 0.0 < sln):
            dn = sv.dense_output()
            hi = sv.t
            if u[0] >= s_end:
                hi = brentq(lambda t: dn(t)[0] - s_end, sv.t_old, sv.t, xtol=1e-15)  # noqa: B023 - called at once, inside the loop
            if sl_old < 0.0:
                res = minimize_scalar(lambda t: r_of(dn(t)), bounds=(sv.t_old, hi), method="bounded",  # noqa: B023 - called at once, inside the loop
                                      options={"xatol": 1e-14})
                if res.fun < min_r:
                    min_r, s_min, tau_min = float(res.fun), dn(res.x)[0], float(res.x)
                if res.fun <= delta:
                    min_r, status = delta, "hit"
                    break
        if rn < min_r:
            min_r, s_min, tau_min = rn, u[0], sv.t
        if u[0] >= s_end:
            status = "end"
            break
        sl_old = sln
    s, k, P, y = u
    x = math.exp(-s)
    out = dict(p=p, delta=delta, method=method, status=status, hit=status == "hit", min_r=float(min_r),
               s_min=float(s_min), x_min=math.exp(-s_min), tau_min=float(tau_min), steps=steps,
               nfev=int(sv.nfev), njev=int(sv.njev), nlu=int(sv.nlu), seconds=time.perf_counter() - t0,
               last=dict(tau=float(sv.t), s=s, k=k, P=P, y=y, r=float(r_of(u)), u=k * x * x - P, c=y - P * x * x,
                         h=float(sv.step_size or 0.0)))
    if record:
        out["traj"] = np.array(traj)
    return out


# ------------------------------------------------------------------ bisection
def pc_bisect(tbar, delta, lo, hi, tol=1e-9, maxit=40, **kw):
    """Smallest p with min r <= delta, assuming lo does not and hi does."""
    work = dict(flows=0, capped=0, steps=0, nfev=0, njev=0, nlu=0, seconds=0.0)
    flows = []

    def ev(p):
        r = flow(tbar, p, delta, **kw)
        # a flow that exhausts the cap is sliding down the attracting slow manifold into
        # D_R = 0 = dD_R/dq (r decreasing, s frozen; see docs/notes/numerics/): counted as
        # buckling, and counted in work["capped"]
        r["hit"] = r["status"] in ("hit", "max_steps")
        work["capped"] += r["status"] == "max_steps"
        for key in ("steps", "nfev", "njev", "nlu", "seconds"):
            work[key] += r[key]
        work["flows"] += 1
        flows.append(r)
        return r

    rl, rh = ev(lo), ev(hi)
    if rl["hit"] and rh["hit"] and hi - lo < 1e-6:
        # the lower end (just below p_c of the previous, larger delta) already reaches
        # this delta: min r jumps there, p_c(delta) = p_c(previous delta) within 2 tol
        return lo, hi - lo, work, flows
    if rl["hit"] or not rh["hit"]:
        raise RuntimeError(f"bad bracket [{lo}, {hi}] at delta = {delta}: hit = {rl['hit']}, {rh['hit']}")
    it = 0
    while hi - lo > tol and it < maxit:
        mid = 0.5 * (lo + hi)
        if ev(mid)["hit"]:
            hi = mid
        else:
            lo = mid
        it += 1
    return 0.5 * (lo + hi), hi - lo, work, flows


def explicit_pc(tbar, delta):
    from shellbuckle.rg.criteria import critical_pressure
    from shellbuckle.rg.flow import Accuracy

    r = critical_pressure(tbar, GAMMA, "dr", Accuracy(dr_threshold=delta, p_tol=1e-11), check_interval=False)
    return r.pc_ratio, r.nfev, r.converged


# ------------------------------------------------------------------ fit
def fit_limit(deltas, pcs):
    """p_c(delta) = p0 - C delta^a (least squares on the smallest-delta points).

    Returns p0, a, C from the fit to all points and the spread of p0 over fits that
    drop the largest delta(s) (a crude error estimate), and the Richardson-type
    estimate from the last three points (geometric increments).
    """
    from scipy.optimize import curve_fit

    ld = np.log10(np.asarray(deltas, float))
    pc = np.asarray(pcs, float)

    def model(l, p0, a, lc):
        return p0 - np.exp(lc) * 10.0 ** (a * l)

    fits = []
    for start in range(0, max(1, len(ld) - 3)):
        try:
            popt, _ = curve_fit(model, ld[start:], pc[start:], p0=(pc[-1] + 1e-3, 0.5, 0.0), maxfev=20000)
            fits.append((start, *popt))
        except Exception:  # noqa: BLE001
            pass
    # geometric increments of the last three points (equal log spacing): Aitken
    a0, a1, a2 = pc[-3:]
    d1, d2 = a1 - a0, a2 - a1
    aitken = a2 + d2 * d2 / (d1 - d2) if d1 != d2 else float("nan")
    return fits, aitken, d2 / d1


# ------------------------------------------------------------------ main
def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default="/tmp/touching_limit.json")
    ap.add_argument("--tbars", type=float, nargs="*", default=None)
    ap.add_argument("--deltas", type=float, nargs="*", default=None)
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args()
    tbars = a.tbars or ([1e-3] if a.quick else [1e-3, 1e-2])
    deltas = a.deltas or ([1e-3, 1e-4, 1e-5, 1e-6] if a.quick else [1e-3, 1e-4, 1e-5, 1e-6])

    t0 = time.perf_counter()
    kernels()
    dev, jdev = check_kernels()
    print(f"kernels built in {time.perf_counter() - t0:.1f} s; |lambdified - generated| = {dev:.1e} (rel), "
          f"|J - central FD| = {jdev:.1e} (rel)")
    results = {"kernel_check": [dev, jdev], "tbar": {}}
    for tbar in tbars:
        print(f"\n=== Tbar = {tbar:g}, gamma = {GAMMA:g} ===")
        rows = []
        # hi: a flow that crosses D_R = 0 transversally (hit for every delta)
        lo, hi = BRACKETS.get(tbar, (0.90, 1.0))
        for delta in deltas:
            pc, width, work, flows = pc_bisect(tbar, delta, lo, hi)
            nf = work["flows"]
            row = dict(delta=delta, pc=pc, width=width, **{k: v for k, v in work.items()},
                       steps_per_flow=work["steps"] / nf, nfev_per_flow=work["nfev"] / nf,
                       njev_per_flow=work["njev"] / nf, nlu_per_flow=work["nlu"] / nf,
                       x_star=[f["x_min"] for f in flows if f["hit"]][-1])
            if delta >= 1e-4:
                pe, nfe, conv = explicit_pc(tbar, delta)
                row.update(explicit=pe, explicit_nfev=nfe, explicit_converged=conv)
            rows.append(row)
            extra = f"  explicit {row['explicit']:.10f} (diff {pc - row['explicit']:+.1e})" if "explicit" in row else ""
            print(f"delta {delta:7.0e}  p_c {pc:.10f} +- {width:.0e}  x* {row['x_star']:.4f}  "
                  f"per flow: {row['steps_per_flow']:.0f} steps, {row['nfev_per_flow']:.0f} f, "
                  f"{row['njev_per_flow']:.0f} J, {row['nlu_per_flow']:.0f} LU, "
                  f"{work['seconds'] / nf:.2f} s, {work['capped']} capped{extra}", flush=True)
            lo = pc - 2 * width  # p_c(delta) grows as delta shrinks
        scan = SCANS.get(tbar, [])
        pts = []
        for p in scan:
            for rt in (1e-12, 1e-13):
                fl = flow(tbar, p, 1e-12, rtol=rt, atol=rt * 1e-2)
                print(f"  scan p {p:.6f} rtol {rt:.0e}: {fl['status']:9s} min r {fl['min_r']:.4e} at x {fl['x_min']:.6f}, "
                      f"{fl['steps']} steps, {fl['nfev']} f, {fl['njev']} J", flush=True)
                if rt == 1e-13 and fl["status"] == "end":
                    pts.append((p, fl["min_r"]))
        if len(pts) >= 3:
            from scipy.optimize import curve_fit

            pp, rr = np.array(pts).T
            popt, pcov = curve_fit(lambda q, p0, aa, lc: np.exp(lc) * np.abs(p0 - q) ** aa, pp, rr,
                                   p0=(pp[-1] + 1e-4, 2.0, math.log(100.0)), maxfev=20000)
            print(f"  min r = C (p0 - p)^a: p0 = {popt[0]:.7f} +- {math.sqrt(pcov[0, 0]):.1e}, a = {popt[1]:.3f}, "
                  f"C = {math.exp(popt[2]):.3g}", flush=True)
        fits, aitken, ratio = fit_limit([r["delta"] for r in rows], [r["pc"] for r in rows])
        print("fits p_c = p0 - C delta^a (from the i-th delta on):")
        for st, p0, aa, lc in fits:
            print(f"  from delta = {deltas[st]:.0e}: p0 = {p0:.8f}, a = {aa:.4f}, C = {math.exp(lc):.4g}")
        print(f"Aitken (last three): {aitken:.8f}; increment ratio per decade {ratio:.4f}")
        results["tbar"][str(tbar)] = dict(rows=rows, fits=fits, aitken=aitken, ratio=ratio)
        with open(a.json, "w") as fh:
            json.dump(results, fh, indent=1, default=float)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s; results in {a.json}")


if __name__ == "__main__":
    main()
