"""Tables for docs/shapes.md from docs/data/shell3d_paths_{curves,mep}.jsonl (tools/shell3d_paths.py).

Envelope test (Fig. Shapes): every fixed-z point is compared with the z-free curve at the same Delta R^2,
interpolated by cubic Hermite in (Delta R^2, F, dF/dDelta R^2 = -lambda) between its accepted forward
points; gap = F_fixed-z - F_free, in units of the z-free maximum."""

import json
import sys
from collections import defaultdict

import numpy as np
from scipy.interpolate import CubicHermiteSpline


def load(path):
    return [json.loads(line) for line in open(path)]


def main(path="docs/data/shell3d_paths_curves.jsonl"):
    runs = defaultdict(list)
    for r in load(path):
        runs[(r["p_ratio"], r["mesh"], r["n_vertices"])].append(r)
    for key, rows in runs.items():
        free = sorted((r for r in rows if r["curve"] == "z_free" and r["direction"] == "forward"
                       and r["converged"] and r["second_order"]), key=lambda r: r["dR2"])
        tops = [r for r in rows if r["curve"] == "z_free_max"]
        ref = next(r for r in rows if r["curve"] == "reference")
        print(f"\n## p/p_c = {key[0]}, {key[1]}, {key[2]} vertices; F_B(axisym) = {ref['F_B_axisym']:.4e}")
        for d in ("forward", "reverse"):
            pts = [r for r in rows if r["curve"] == "z_free" and r["direction"] == d]
            ok = [r for r in pts if r["converged"] and r["second_order"]]
            if ok:
                m = max(ok, key=lambda r: r["F"])
                print(f"{d}: {len(ok)}/{len(pts)} accepted; sampled max F = {m['F']:.5e} at dR2 = {m['dR2']:.3e};"
                      f" dimples {[r['n_dimples'] for r in pts]}")
        for t in tops:
            print(f"Brent max ({t['branch']}): F = {t['F']:.5e} at dR2 = {t['dR2']:.4e}, "
                  f"converged {t['converged']}, second order {t['second_order']}")
        if len(free) < 2:
            continue
        x = np.array([r["dR2"] for r in free])
        spl = CubicHermiteSpline(x, [r["F"] for r in free], [-r["multiplier"] for r in free])
        Fmax = max(r["F"] for r in free)
        for ring in (False, True):
            for f in sorted({r["f_zeta"] for r in rows if r["curve"] in ("z_only", "both")
                             and r.get("south_ring", False) == ring}):
                pts = [r for r in rows if r["curve"] in ("z_only", "both") and r["f_zeta"] == f
                       and r.get("south_ring", False) == ring and r["converged"] and r["second_order"]]
                pts = [r for r in pts if x[0] <= r["dR2"] <= x[-1]]
                if not pts:
                    continue
                gaps = [(r["F"] - float(spl(r["dR2"]))) / Fmax for r in pts]
                i = int(np.argmin(gaps))
                print(f"fixed z (ring {ring}) f = {f}: zeta = {pts[0]['zeta']:.4f}, min gap {gaps[i]:+.4f} at "
                      f"dR2 = {pts[i]['dR2']:.3e}; dimples {[r['n_dimples'] for r in pts]}")


if __name__ == "__main__":
    main(*sys.argv[1:])
