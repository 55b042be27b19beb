"""The gamma = 1e5 simulation slices side by side: onset and 5 % drop per (Tbar, mesh, rate), the mesh extrapolation
of the onset, and the theory (issue 23; docs/notes/simulation/results.md, "p_c(T) at the paper's gamma = 1e5").

    PYTHONPATH=$PWD python research/sim_g1e5_meshes.py            # the table and the fits

Reads every docs/data/sim_g1e5_*slice.csv (the sweep engine's rows); the theory is computed here (shellbuckle.critical_pressure
at gamma = 1e5, nu = 1/3, ln(t_exp/tau) = 1; the rows of docs/data/sim_theory.json where it has them).  Values are over
the mesh's own p_c(0) (p_ratio_mesh, p_onset_ratio_mesh), mean +- standard error over the seeds.  The extrapolation
fits O_inf + C h^order (h the mean edge length) by weighted least squares for order 1 and 2, with the onset's
standard errors; the onset is rate-independent within its errors (results.md), so the rates of one mesh are combined
by inverse-variance weights of their means.
"""

from __future__ import annotations

import csv
import glob
import json
import math
from collections import defaultdict

import numpy as np


def rows():
    out = []
    for f in sorted(glob.glob("docs/data/sim_g1e5_*slice.csv")):
        for r in csv.DictReader(open(f)):
            if r["status"] == "ok":
                out.append(r)
    return out


def _chi2_sf(chi2, dof):
    from scipy.stats import chi2 as _c

    return float(_c.sf(chi2, dof))


def mean_se(v):
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def fit(h, y, s, order):
    """O_inf, its standard error, chi^2 of y = O_inf + C h^order (weights 1/s^2)."""
    A = np.column_stack([np.ones_like(h), h ** order]) / s[:, None]
    b = y / s
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    chi2 = float(((A @ coef - b) ** 2).sum())
    return float(coef[0]), float(math.sqrt(cov[0, 0])), chi2


KEYS = ("dr", "kn", "combined_dr_bare_L1", "combined_dr_renormalized_L1")


def theory_row(gamma, tbar):
    """p_c(T)/p_c(0) under D_R, KN and both readings of Eq. (bcT3) at ln(t_exp/tau) = 1."""
    from shellbuckle import critical_pressure

    row = {"dr": critical_pressure(tbar, gamma, "dr").pc_ratio, "kn": critical_pressure(tbar, gamma, "kn").pc_ratio}
    for mode in ("bare", "renormalized"):
        row[f"combined_dr_{mode}_L1"] = critical_pressure(tbar, gamma, "combined-dr", ln_time_ratio=1.0,
                                                          tbar_mode=mode).pc_ratio
    return row


def weighted(parts):
    """Inverse-variance combination of (mean, se) pairs."""
    w = np.array([1.0 / s**2 for _, s in parts])
    m = np.array([m for m, _ in parts])
    return float((w * m).sum() / w.sum()), float(1.0 / math.sqrt(w.sum()))


def main():
    stored = {(t["gamma"], t["tbar"]): t for t in json.load(open("docs/data/sim_theory.json"))}
    groups = defaultdict(list)
    for r in rows():
        groups[(float(r["tbar"]), int(r["n_vertices"]), float(r["rate"]))].append(r)
    print("Tbar      V  edges/l_el   rate  n   drop (5 %)        onset")
    pooled = defaultdict(list)
    for (tb, V, rate), g in sorted(groups.items()):
        d = mean_se([float(r["p_ratio_mesh"]) for r in g])
        o = mean_se([float(r["p_onset_ratio_mesh"]) for r in g])
        epl = float(g[0]["edges_per_l_el"])
        print(f"{tb:5g} {V:6d} {epl:10.2f} {rate:7.0e} {d[2]:2d}   {d[0]:.3f} +- {d[1]:.3f}   {o[0]:.3f} +- {o[1]:.3f}")
        pooled[tb].append((V, float(g[0]["mean_edge"]), o[:2], o[2]))
    print()
    for tb, meshes in sorted(pooled.items()):
        by_v = defaultdict(lambda: [None, [], 0])
        for V, h, ms, n in meshes:
            by_v[V][0] = h
            by_v[V][1].append(ms)
            by_v[V][2] += n
        th = theory_row(1e5, tb)
        if (1e5, tb) in stored:  # the stored row is the same computation
            assert all(abs(th[k] - stored[(1e5, tb)][k]) < 1e-6 for k in KEYS), (th, stored[(1e5, tb)])
        pred = ", ".join(f"{k} {th[k]:.3f}" for k in KEYS)
        print(f"Tbar = {tb:g}: theory {pred}")
        hs, ys, ss = [], [], []
        for V, (h, parts, n) in sorted(by_v.items()):
            m, se = weighted(parts)
            hs.append(h), ys.append(m), ss.append(se)
            print(f"  V = {V:6d}  h = {h:.4f} R0  onset (rates combined, {n:2d} ramps) {m:.4f} +- {se:.4f}")
        if len(hs) >= 2:
            m, se = weighted(list(zip(ys, ss)))
            d, sd = ys[-1] - ys[0], math.hypot(ss[-1], ss[0])
            print(f"  finest - coarsest: {d:+.4f} +- {sd:.4f} ({d / sd:+.1f} sigma); meshes pooled: {m:.4f} +- {se:.4f};"
                  " theory - pooled: " + "; ".join(f"{k} {(th[k] - m) / se:+.1f} sigma" for k in KEYS))
            h, y, s = map(np.asarray, (hs, ys, ss))
            if len(hs) >= 4:  # a plateau: the finest meshes alone, a constant (no trend left)
                m3, se3 = weighted(list(zip(ys[1:], ss[1:])))
                chi3 = float(sum(((yy - m3) / sv) ** 2 for yy, sv in zip(ys[1:], ss[1:])))
                print(f"  plateau (constant over the {len(hs) - 1} finest meshes): {m3:.4f} +- {se3:.4f} (chi2 {chi3:.2f}, "
                      f"{len(hs) - 2} dof, p = {_chi2_sf(chi3, len(hs) - 2):.2f}); theory - plateau: "
                      + "; ".join(f"{k} {(th[k] - m3) / se3:+.1f} sigma" for k in KEYS))
            for order in (1, 2):
                o, so, chi2 = fit(h, y, s, order)
                dof = len(hs) - 2
                sig = "; ".join(f"{k} {(th[k] - o) / so:+.1f} sigma" for k in KEYS)
                pv = f", p = {_chi2_sf(chi2, dof):.2f}" if dof else ""
                print(f"  order {order}: onset limit {o:.4f} +- {so:.4f} (chi2 {chi2:.2f}, {dof} dof{pv}); theory - limit: {sig}")


if __name__ == "__main__":
    main()
