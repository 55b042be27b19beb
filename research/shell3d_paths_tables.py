"""Tables for docs/notes/shapes/ from docs/data/shell3d_paths_{curves,mep}.jsonl (research/shell3d_paths.py).

Envelope test (Fig. Shapes): every fixed-z point is compared with the z-free curve at the same Delta R^2,
interpolated by cubic Hermite in (Delta R^2, F, dF/dDelta R^2 = -lambda) between its accepted forward
points; gap = F_fixed-z - F_free, in units of the z-free maximum.

    python research/shell3d_paths_tables.py [CURVES.jsonl] [--png OUT.png] [--saddles SADDLES.jsonl]

--png draws Fig. Shapes from the file (matplotlib, the plot extra): one panel per (p/p_c, mesh, V), F against
Delta R^2 for the z-free curve (forward solid, reverse dashed; accepted states only), the fixed-z curves
(colour = zeta), their z-only minima (the paper's green dots), the Brent maxima, the axisymmetric barrier and,
from --saddles (records of shellbuckle.shell3d.records.saddle_barrier), the index-1 saddle on the same mesh."""

import itertools
import json
import sys
from collections import defaultdict

import numpy as np
from scipy.interpolate import CubicHermiteSpline


def load(path):
    return [json.loads(line) for line in open(path)]


def hermite_maximum(pts):
    """Maximum of the cubic Hermite (Delta R^2, F, dF/dDelta R^2 = -lambda) between the first two neighbouring
    accepted states (ascending Delta R^2) whose multipliers change sign from - to +; None if there are none.
    Returns (F_max, Delta R^2 at it, and both bracketing states' Delta R^2, F, lambda).  Used where Brent's
    method on the multiplier is too costly (gamma = 1e5: every evaluation lets the dimple slide over the mesh)."""
    ok = sorted((r for r in pts if r["converged"] and r["second_order"]), key=lambda r: r["dR2"])
    for a, b in itertools.pairwise(ok):
        if a["multiplier"] < 0 < b["multiplier"]:
            spl = CubicHermiteSpline([a["dR2"], b["dR2"]], [a["F"], b["F"]], [-a["multiplier"], -b["multiplier"]])
            t = np.linspace(a["dR2"], b["dR2"], 2001)
            i = int(np.argmax(spl(t)))
            return (float(spl(t[i])), float(t[i]), a["dR2"], a["F"], a["multiplier"], b["dR2"], b["F"],
                    b["multiplier"])
    return None


def figure(runs, out, saddles=()):
    """Fig. Shapes from the curve records (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted(runs)
    fig, axes = plt.subplots(1, len(keys), figsize=(5.2 * len(keys), 4.2), squeeze=False)
    for axp, key in zip(axes[0], keys, strict=True):
        rows = runs[key]
        ok = [r for r in rows if r.get("converged") and r.get("second_order")]
        ref = next(r for r in rows if r["curve"] == "reference")
        for d, ls in (("forward", "-"), ("reverse", "--")):
            pts = sorted((r for r in ok if r["curve"] == "z_free" and r["direction"] == d), key=lambda r: r["dR2"])
            if pts:
                axp.plot([r["dR2"] for r in pts], [r["F"] for r in pts], "k" + ls, marker="o", ms=3,
                         label=f"z free, {d}")
        fz = sorted({r["f_zeta"] for r in rows if r["curve"] in ("z_only", "both")})
        cmap = plt.get_cmap("viridis")
        for i, f in enumerate(fz):
            for ring, ls in ((True, "-"), (False, ":")):
                pts = sorted((r for r in ok if r["curve"] in ("z_only", "both") and r["f_zeta"] == f
                              and r.get("south_ring", False) == ring), key=lambda r: r["dR2"])
                if pts:
                    c = cmap(i / max(len(fz) - 1, 1))
                    axp.plot([r["dR2"] for r in pts], [r["F"] for r in pts], color=c, ls=ls, marker=".",
                             label=f"fixed z, ζ = {f:g} ζ_B" + ("" if ring else ", S only"))
                    dot = [r for r in pts if r["curve"] == "z_only"]
                    axp.plot([r["dR2"] for r in dot], [r["F"] for r in dot], "o", color="tab:green", ms=5)
        for t in (r for r in rows if r["curve"] == "z_free_max"):
            axp.plot([t["dR2"]], [t["F"]], "r^" if t["converged"] and t["second_order"] else "rx", ms=7)
        axp.axhline(ref["F_B_axisym"], color="tab:blue", lw=0.8, ls=":", label="axisymmetric F_B")
        for sd_ in saddles:
            if (sd_["p_ratio"], sd_["mesh"], sd_["n_vertices"]) == key and sd_.get("is_saddle"):
                axp.axhline(sd_["F_B_over_YR2"], color="tab:red", lw=0.8, label="saddle, same mesh")
        axp.set(title=f"γ = {ref['gamma']:g}, p/p_c = {key[0]}, {key[1]} {key[2]} V", xlabel="ΔR² / R0²",
                ylabel="F / (Y R0²)")
        axp.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out, dpi=130)


def main(path="docs/data/shell3d_paths_curves.jsonl", *opts):
    png = opts[opts.index("--png") + 1] if "--png" in opts else None
    sad = opts[opts.index("--saddles") + 1] if "--saddles" in opts else None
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
        for d in ("forward", "reverse"):
            h = hermite_maximum([r for r in rows if r["curve"] == "z_free" and r["direction"] == d])
            if h is not None:
                print(f"interpolated max ({d}): F = {h[0]:.5e} at dR2 = {h[1]:.4e}, between accepted states at "
                      f"dR2 = {h[2]:.4e} (F {h[3]:.5e}, lambda {h[4]:+.3e}) and {h[5]:.4e} (F {h[6]:.5e}, "
                      f"lambda {h[7]:+.3e})")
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
    if png:
        figure(runs, png, load(sad) if sad else ())
        print(f"wrote {png}")


if __name__ == "__main__":
    main(*sys.argv[1:])
