"""Heavier studies of the axisymmetric barrier (run by hand; output copied into docs/notes/axisym-barrier.md).

    PYTHONPATH=. python research/axisym_study.py [pc|convergence|table|beta|cost|nu|all]
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from generated import barrier as _gb
from shellbuckle.barrier import axisym as A
from shellbuckle.barrier.fits import barrier as _fit_barrier

NU = 0.3
GAMMAS = (1e3, 1e4, 1e5, 1e6)
XS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)


def paper_single_dimple_fit(x: float, nu: float, gamma: float) -> float:
    """Half the paper's printed two-dimple fit, Eq. (eq:FBarrnum)-(eq:fnu):
    F_B/(Y R0^2) = f_nu(nu) gamma^-1.52 f_p,num(x) (generated/barrier.py, literal fit)."""
    return float(_fit_barrier(x, gamma, nu, "num", exponent=1.52))


def paper_app(x, gamma):
    """Eq. (eq:fapp): gamma^-3/2 f_p,app(x) (generated/barrier.py)."""
    return float(_fit_barrier(x, gamma, 0.0, "app"))


def study_pc():
    print("## p_c: lowest Hessian eigenvalue of the compressed sphere crosses 0 (nu = 0.3)")
    print("| gamma | n | p_c,num/p_c (n) | (2n) | Richardson |")
    print("|---|---|---|---|---|")
    out = {}
    for g in GAMMAS:
        n = max(400, A.default_elements(g))
        a = A.numerical_critical_pressure(g, NU, n)["p_c_num_over_p_c"]
        b = A.numerical_critical_pressure(g, NU, 2 * n)["p_c_num_over_p_c"]
        rich = b + (b - a) / 3
        out[g] = rich
        print(f"| {g:.0e} | {n} | {a:.5f} | {b:.5f} | {rich:.5f} |", flush=True)
    return out


def study_convergence():
    print("## mesh convergence of F_B at p/p_c = 0.5, nu = 0.3 (F_B gamma^1.5)")
    print("| gamma | n | 2n | 4n | F(n) | F(2n) | F(4n) | rel. change n->2n | 2n->4n | observed order | time 4n [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for g in GAMMAS:
        n = A.default_elements(g)
        p = 0.5 * A.critical_pressure(g)
        vals, tt = [], 0
        for m in (n, 2 * n, 4 * n):
            t = time.perf_counter()
            r = A.sweep_barrier(A.Shell(g, NU, p, A.uniform_nodes(m)), zeta_step=A.pogorelov_zeta_estimate(g, 0.5) / 25)
            tt = time.perf_counter() - t
            vals.append(r.F_B * g**1.5)
        o = math.log2(abs(vals[0] - vals[1]) / abs(vals[1] - vals[2]))
        print(f"| {g:.0e} | {n} | {2*n} | {4*n} | {vals[0]:.5f} | {vals[1]:.5f} | {vals[2]:.5f} | "
              f"{(vals[1]-vals[0])/vals[1]:.2e} | {(vals[2]-vals[1])/vals[2]:.2e} | {o:.2f} | {tt:.1f} |", flush=True)


def study_table():
    print("## F_B gamma^1.5 for nu = 0.3 (axisym, Richardson value +- estimate) vs paper fit (half of eq:FBarrnum)")
    print("| gamma | p/p_c | zeta_B/R0 | F_B gamma^1.5 | +- | paper fit gamma^1.5 | ratio ours/paper | fapp gamma^1.5 | s |")
    print("|---|---|---|---|---|---|---|---|---|")
    res = {}
    for g in GAMMAS:
        for x in XS:
            try:
                r = A.barrier(g, NU, x)
            except Exception as e:  # noqa: BLE001  (report and go on)
                print(f"| {g:.0e} | {x} | failed: {type(e).__name__}: {str(e)[:60]} |", flush=True)
                continue
            F = r.F_B_richardson
            pf = paper_single_dimple_fit(x, NU, g)
            res[(g, x)] = F
            print(f"| {g:.0e} | {x} | {r.zeta_B_over_R0:.4e} | {F*g**1.5:.4f} | {r.error_estimate*g**1.5:.1e} | "
                  f"{pf*g**1.5:.4f} | {F/pf:.3f} | {paper_app(x, g)*g**1.5:.3f} | {r.seconds:.1f} |", flush=True)
    print()
    print("## gamma exponent alpha: F_B ~ gamma^-alpha at fixed p/p_c (least squares over the gammas)")
    print("| p/p_c | alpha (1e3..1e6) | alpha (1e4..1e6) | prefactor C (F_B = C gamma^-alpha, 1e4..1e6) |")
    print("|---|---|---|---|")
    for x in XS:
        gs = [g for g in GAMMAS if (g, x) in res]
        if len(gs) < 3:
            continue
        a1 = -np.polyfit(np.log(gs), np.log([res[(g, x)] for g in gs]), 1)[0]
        g2 = [g for g in gs if g >= 1e4]
        c = np.polyfit(np.log(g2), np.log([res[(g, x)] for g in g2]), 1)
        print(f"| {x} | {a1:.4f} | {-c[0]:.4f} | {math.exp(c[1]):.3f} |")
    print()
    print("## small-pressure exponent: d ln F_B / d ln(p/p_c) between neighbouring p/p_c")
    for g in GAMMAS:
        xs = [x for x in XS if (g, x) in res]
        sl = [math.log(res[(g, b)] / res[(g, a)]) / math.log(b / a) for a, b in zip(xs[:-1], xs[1:])]
        print(f"gamma={g:.0e}: " + ", ".join(f"[{a},{b}]: {s:.3f}" for a, b, s in zip(xs[:-1], xs[1:], sl)))
    return res


def study_beta(gammas=(1e4, 1e5, 1e6)):
    print("## near-p_c exponent beta: F_B ~ (1 - p/p_c,num)^beta")
    for g in gammas:
        n = max(400, A.default_elements(g))
        pcn = A.numerical_critical_pressure(g, NU, 2 * n)["p_c_num_over_p_c"]
        eps = np.array([0.2, 0.1, 0.05, 0.03, 0.02, 0.01])
        F = []
        for e in eps:
            x = pcn * (1 - e)
            r = A.barrier(g, NU, x, n_nodes=n)
            F.append(r.F_B_richardson)
        F = np.array(F)
        loc = np.log(F[1:] / F[:-1]) / np.log(eps[1:] / eps[:-1])
        fit = np.polyfit(np.log(eps[2:]), np.log(F[2:]), 1)[0]
        print(f"gamma={g:.0e} p_c,num/p_c={pcn:.5f} (mesh 2n={2*n})")
        print("  eps=1-p/p_c,num : " + " ".join(f"{e:g}" for e in eps))
        print("  F_B gamma^1.5   : " + " ".join(f"{v*g**1.5:.5g}" for v in F))
        print("  local slopes    : " + " ".join(f"{v:.3f}" for v in loc))
        print(f"  fit over eps <= 0.05: beta = {fit:.3f}", flush=True)


def study_cost(g=1e5, x=0.5):
    print(f"## work-precision at gamma={g:.0e}, p/p_c={x}, nu=0.3 (single sweep; reference: Richardson 4000/8000)")
    p = x * A.critical_pressure(g)
    ref = {}
    for m in (4000, 8000):
        ref[m] = A.sweep_barrier(A.Shell(g, NU, p, A.uniform_nodes(m)), zeta_step=A.pogorelov_zeta_estimate(g, x) / 25).F_B
    Fref = ref[8000] + (ref[8000] - ref[4000]) / 3
    print("| elements | time [s] | Newton its | F_B gamma^1.5 | rel. error | rel. error of Richardson(n/2, n) |")
    print("|---|---|---|---|---|---|")
    prev = None
    for m in (250, 500, 1000, 2000, 4000):
        t = time.perf_counter()
        r = A.sweep_barrier(A.Shell(g, NU, p, A.uniform_nodes(m)), zeta_step=A.pogorelov_zeta_estimate(g, x) / 25)
        dt = time.perf_counter() - t
        rich = "" if prev is None else f"{abs(r.F_B + (r.F_B - prev) / 3 - Fref) / Fref:.1e}"
        print(f"| {m} | {dt:.2f} | {r.newton_iterations} | {r.F_B*g**1.5:.5f} | {abs(r.F_B-Fref)/Fref:.1e} | {rich} |",
              flush=True)
        prev = r.F_B


NUS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
NU_XS = (0.3, 0.5, 0.7)


def pc_num_richardson(g: float, nu: float, rtol: float = 1e-6) -> tuple[float, float]:
    """p_c,num/p_c from meshes n and 2n (n = max(400, default)), Richardson value and |b - a|/3."""
    n = max(400, A.default_elements(g))
    a = A.numerical_critical_pressure(g, nu, n, rtol=rtol)["p_c_num_over_p_c"]
    b = A.numerical_critical_pressure(g, nu, 2 * n, rtol=rtol)["p_c_num_over_p_c"]
    return b + (b - a) / 3, abs(b - a) / 3


def f_nu_ratio(F_B: float, g: float, x: float, alpha: float) -> float:
    """Eq. (ratio): F_B gamma^alpha / (Y R0^2 f_p,num(x)), single dimple (generated f_p_num = half the
    printed two-dimple fit, the project's convention, docs/notes/barrier-models.md)."""
    return F_B * g**alpha / _gb.f_p_num(x)


def fit_line(nus, vals, errs):
    """Weighted least squares vals = a + b nu (weights 1/err^2); returns a, b, sigma_a, sigma_b, chi2/dof."""
    nus, vals, errs = map(np.asarray, (nus, vals, errs))
    w = 1.0 / errs**2
    M = np.vstack([np.ones_like(nus), nus]).T
    cov = np.linalg.inv(M.T @ (M * w[:, None]))
    a, b = cov @ (M.T @ (w * vals))
    chi2 = float(np.sum(w * (vals - a - b * nus) ** 2)) / max(len(nus) - 2, 1)
    return float(a), float(b), float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1])), chi2


def study_nu(gammas=(1e4, 1e5)):
    """f_nu(nu) of Eq. (ratio) from the axisymmetric barrier (Fig. nu-iso), in two normalisations:
    (a) the paper's: p/p_c,num (the solver's own critical pressure, as the paper uses p_c,SE) and
        gamma^1.52;  (b) p/p_c (classical) and gamma^(3/2).
    For each nu, f_nu = mean over p/p_c in NU_XS, uncertainty = the spread (std) over p/p_c;
    fit f_nu = a + b nu by least squares weighted with that spread."""
    alpha = _gb.alpha_fit()
    a0 = _gb.pogorelov_a(0.3, _gb.c_pog_paper())
    res = {}
    for g in gammas:
        print(f"## f_nu, gamma = {g:.0e} (F_B: Richardson value; err: Richardson estimate of the 2n value)")
        print("| nu | p_c,num/p_c | x | F_B gamma^1.5 (p/p_c = x) | err | f_nu (b) | "
              "F_B gamma^1.5 (p/p_c,num = x) | err | f_nu (a) | s |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for nu in NUS:
            pcn, pce = pc_num_richardson(g, nu)
            fa, fb = [], []
            for x in NU_XS:
                t = time.perf_counter()
                rb = A.barrier(g, nu, x)
                ra = A.barrier(g, nu, x * pcn)
                fb.append(f_nu_ratio(rb.F_B_richardson, g, x, 1.5))
                fa.append(f_nu_ratio(ra.F_B_richardson, g, x, alpha))
                res[(g, nu, x)] = (rb.F_B_richardson, rb.error_estimate, ra.F_B_richardson, ra.error_estimate, pcn)
                print(f"| {nu} | {pcn:.5f}({pce:.0e}) | {x} | {rb.F_B_richardson*g**1.5:.4f} | "
                      f"{rb.error_estimate*g**1.5:.1e} | {fb[-1]:.4f} | {ra.F_B_richardson*g**1.5:.4f} | "
                      f"{ra.error_estimate*g**1.5:.1e} | {fa[-1]:.4f} | {time.perf_counter()-t:.1f} |", flush=True)
            res[(g, nu)] = (np.mean(fa), np.std(fa, ddof=1), np.mean(fb), np.std(fb, ddof=1))
        print()
        print(f"### gamma = {g:.0e}: f_nu averaged over p/p_c in {NU_XS} (+- std over p/p_c)")
        print("| nu | f_nu (a) | +- | f_nu (b) | +- | paper 0.975+0.0857 nu | "
              "(a)/(a at 0.3) | (b)/(b at 0.3) | paper/(paper at 0.3) | Pogorelov a(nu)/a(0.3) |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        ra3, rb3 = res[(g, 0.3)][0], res[(g, 0.3)][2]
        for nu in NUS:
            ma, sa, mb, sb = res[(g, nu)]
            print(f"| {nu} | {ma:.4f} | {sa:.4f} | {mb:.4f} | {sb:.4f} | {_gb.f_nu(nu):.4f} | {ma/ra3:.4f} | "
                  f"{mb/rb3:.4f} | {_gb.f_nu(nu)/_gb.f_nu(0.3):.4f} | "
                  f"{_gb.pogorelov_a(nu, _gb.c_pog_paper())/a0:.4f} |")
        for lab, k in (("(a) p/p_c,num, gamma^1.52", 0), ("(b) p/p_c, gamma^1.5", 2)):
            vals = [res[(g, nu)][k] for nu in NUS]
            errs = [res[(g, nu)][k + 1] for nu in NUS]
            a, b, sa, sb, chi2 = fit_line(NUS, vals, errs)
            res[(g, lab)] = (a, b, sa, sb)
            print(f"fit {lab}: f_nu = {a:.4f}(+-{sa:.4f}) + {b:.4f}(+-{sb:.4f}) nu, chi2/dof = {chi2:.3g}; "
                  f"b/a = {b/a:.4f} (paper 0.9754744 + 0.08569536 nu, b/a = {0.08569536/0.9754744:.4f})")
        # per-x slopes: the nu-dependence at each fixed x (no spread over x mixed in)
        for lab, k in (("(a)", 2), ("(b)", 0)):
            sl = []
            for x in NU_XS:
                F = [res[(g, nu, x)][k] for nu in NUS]
                c = np.polyfit(NUS, np.array(F) / np.mean(F), 1)
                sl.append(c[0])
            print(f"d ln F_B/d nu at fixed x {lab}: " + ", ".join(f"x={x}: {s:+.4f}" for x, s in zip(NU_XS, sl)))
        print(flush=True)
    return res


def main(argv=None):
    argv = argv or sys.argv[1:] or ["all"]
    what = argv[0]
    if what in ("pc", "all"):
        study_pc()
    if what in ("convergence", "all"):
        study_convergence()
    if what in ("cost", "all"):
        study_cost()
    if what in ("table", "all"):
        study_table()
    if what in ("beta", "all"):
        study_beta()
    if what in ("nu", "all"):
        study_nu(tuple(float(a) for a in argv[1:]) or (1e4, 1e5))


if __name__ == "__main__":
    main()
