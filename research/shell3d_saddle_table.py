"""Mesh convergence of the 3D saddle barrier (docs/notes/shapes/ "Saddles at gamma 1e4/1e5"), from the records
of research/shell3d_saddle_scale.py.

Per (gamma, p/p_c) with >= 2 uniform icosahedral meshes (frequency n, spacing ~ 1/n): the observed order
p_obs of F_B(n) without the reference (three finest meshes: (F2 - F1)/(F3 - F2) solved for p), the
Richardson limit with the order 2 of the bending discretisation from the two finest meshes, the same
with p_obs, and as error estimate of the limit the larger of |limit(p_obs) - limit(2)| and
|limit(2, two finest) - limit(2, next pair)|; with two meshes only, the spread of the limit over the
orders ORDER_RANGE = 1.9 ... 2.1 (observed 1.98-2.05 at the three-mesh points).  Ratios are to the axisymmetric barrier (its own error
F_B_axisym_error, Richardson in the meridian mesh).

    python research/shell3d_saddle_table.py docs/data/shell3d_saddle_g1e4.jsonl [...]
"""

import json
import sys
from pathlib import Path

from scipy.optimize import brentq

ORDER_RANGE = (1.9, 2.1)  # two-mesh points: the limit's spread over these orders is its error


def richardson(n1, F1, n2, F2, p):
    """Limit from meshes n1 < n2 with error ~ n^-p."""
    return F2 + (F2 - F1) / ((n2 / n1) ** p - 1.0)


def observed_order(ns, Fs):
    (n1, n2, n3), (F1, F2, F3) = ns, Fs

    def f(p):
        return (F2 - F1) / (F3 - F2) - (n1**-p - n2**-p) / (n2**-p - n3**-p)

    try:
        return brentq(f, 0.2, 8.0)
    except ValueError:
        return float("nan")


def table(rows):
    out = []
    keys = sorted({(r["gamma"], r["p_ratio"]) for r in rows if "failed" not in r})
    for g, pr in keys:
        rs = sorted((r for r in rows if (r["gamma"], r["p_ratio"]) == (g, pr) and "failed" not in r
                     and r.get("grading", 0.0) == 0.0 and r["method"] == "saddle" and r["is_saddle"]),
                    key=lambda r: r["frequency"])
        by_n = {}
        for r in rs:  # the same mesh found twice (e.g. plain and trust-region search): one row, if they agree
            if r["frequency"] in by_n:
                F0, F1 = by_n[r["frequency"]]["F_B_over_YR2"], r["F_B_over_YR2"]
                if abs(F1 - F0) > 1e-8 * abs(F0):
                    raise ValueError(f"two saddles at gamma={g}, p/p_c={pr}, n={r['frequency']}: F_B {F0} and {F1}")
            else:
                by_n[r["frequency"]] = r
        rs = list(by_n.values())
        if len(rs) < 2:
            continue
        ns = [r["frequency"] for r in rs]
        Fs = [r["F_B_over_YR2"] for r in rs]
        ax, axe = rs[0]["F_B_axisym"], rs[0]["F_B_axisym_error"]
        lim2 = richardson(ns[-2], Fs[-2], ns[-1], Fs[-1], 2.0)
        p_obs, err = float("nan"), float("nan")
        if len(rs) >= 3:
            p_obs = observed_order(ns[-3:], Fs[-3:])
            limp = richardson(ns[-2], Fs[-2], ns[-1], Fs[-1], p_obs)
            prev = richardson(ns[-3], Fs[-3], ns[-2], Fs[-2], 2.0)
            err = max(abs(limp - lim2), abs(lim2 - prev))
        else:  # two meshes: the spread of the limit over the orders observed elsewhere (1.98-2.05)
            err = max(abs(richardson(ns[-2], Fs[-2], ns[-1], Fs[-1], q) - lim2) for q in ORDER_RANGE)
        out.append({"gamma": g, "p_ratio": pr, "frequencies": ns, "n_vertices": [r["n_vertices"] for r in rs],
                    "ratios": [F / ax for F in Fs], "p_obs": p_obs, "limit": lim2, "limit_error": err,
                    "limit_ratio": lim2 / ax, "limit_ratio_error": err / ax, "F_B_axisym": ax,
                    "F_B_axisym_error": axe, "n_negative": [r["n_negative"] for r in rs],
                    "n_dimples": [r["n_dimples"] for r in rs]})
    return out


if __name__ == "__main__":
    rows = [json.loads(line) for path in sys.argv[1:] for line in Path(path).read_text().splitlines()]
    for t in table(rows):
        rat = ", ".join(f"{x:.4f}" for x in t["ratios"])
        print(f"gamma {t['gamma']:.0e} p/p_c {t['p_ratio']}: n {t['frequencies']} V {t['n_vertices']} ratios {rat}; "
              f"p_obs {t['p_obs']:.2f}; limit {t['limit']:.5e} +- {t['limit_error']:.1e} "
              f"(ratio {t['limit_ratio']:.4f} +- {t['limit_ratio_error']:.4f}); axisym {t['F_B_axisym']:.5e} "
              f"+- {t['F_B_axisym_error']:.1e}; negative eigenvalues {t['n_negative']}, dimples {t['n_dimples']}")
