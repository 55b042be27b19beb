"""p_c,SE(nu) of the Surface Evolver peer's refined-cube mesh (paper Fig. p_cSEapp, Appendix B.A).

For every nu: a coarse scan of p/p_c from START in steps of 0.02 until the mean vertex distance from
the centroid drops below 0.9 R0 (the paper's criterion; the scan stops there), then a fine scan in
steps of 0.005 from the last stable coarse point.  p_c,SE is bracketed by the last stable and the
first buckled fine point; the record gives both (the bracket is the accuracy).  One jsonl line per
(gamma, refinements, nu), appended as it finishes.

    nice -n 10 python research/evolver_pcse_nu.py --gamma 1e4 --refinements 3 --nu 0.05 0.1 0.15 0.2 0.3 0.4 0.5
"""

import argparse
import json
import math

from shellbuckle.barrier.evolver import evolver_critical_pressure


def bracket(gamma, nu, refinements, start, timeout):
    c = evolver_critical_pressure(gamma, nu, refinements, start, start + 0.6, 0.02, timeout=timeout)
    lo, hi = c["last_stable"], c["p_c_SE_over_p_c"]
    if not math.isfinite(hi) or not math.isfinite(lo):
        return {"coarse": c, "p_lo": lo, "p_hi": hi, "seconds": c["seconds"]}
    f = evolver_critical_pressure(gamma, nu, refinements, lo + 0.005, hi + 1e-9, 0.005, timeout=timeout)
    stable = [r[0] for r in f["scan"] if r[3] >= 0.9]
    lo2 = max(stable, default=lo)
    hi2 = f["p_c_SE_over_p_c"] if math.isfinite(f["p_c_SE_over_p_c"]) else hi
    return {"coarse": c["scan"], "fine": f["scan"], "p_lo": lo2, "p_hi": hi2, "seconds": c["seconds"] + f["seconds"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gamma", type=float, default=1e4)
    ap.add_argument("--refinements", type=int, default=3)
    ap.add_argument("--nu", type=float, nargs="+", default=[0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5])
    ap.add_argument("--start", type=float, default=0.80)
    ap.add_argument("--timeout", type=float, default=1200)
    ap.add_argument("--out", default="docs/data/evolver_pcse_nu.jsonl")
    a = ap.parse_args()
    for nu in a.nu:
        r = bracket(a.gamma, nu, a.refinements, a.start, a.timeout)
        rec = {"gamma": a.gamma, "nu": nu, "refinements": a.refinements, "n_vertices": 3 * 4 ** (a.refinements + 1) + 2,
                   "p_c_SE_lo": r["p_lo"], "p_c_SE_hi": r["p_hi"], "p_c_SE": 0.5 * (r["p_lo"] + r["p_hi"]),
                   "error": 0.5 * (r["p_hi"] - r["p_lo"]), "seconds": r["seconds"], "coarse": r.get("coarse"),
                   "fine": r.get("fine")}
        with open(a.out, "a") as fh:
            fh.write(json.dumps(rec) + "\n")
        print(f"nu={nu}: p_c,SE/p_c in [{r['p_lo']}, {r['p_hi']}]  ({r['seconds']:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
