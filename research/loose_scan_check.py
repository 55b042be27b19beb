"""KN p_c with loose sign flows (accuracy.scan_rtol, the default) against the same code
with every flow at rtol, or against another checkout's values (docs/notes/numerics/,
"Loose sign flows").

    python research/loose_scan_check.py --dump main.json     # with PYTHONPATH=<main checkout>
    python research/loose_scan_check.py --against main.json  # this checkout: the table
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

TBARS = (1e-3, 0.01, 0.0123, 0.1, 1.0, 10.0, 100.0, 1000.0)
GAMMAS = (1e8, 1e4)


def compute(acc):
    out = {}
    for g in GAMMAS:
        for t in TBARS:
            r = critical_pressure(t, g, "kn", acc)
            out[f"{t:g},{g:g}"] = {"pc": r.pc_ratio, "q": r.q_star_over_q_el, "flows": r.flows,
                                   "windows": r.windows, "method": r.method, "err": r.pc_error_estimate}
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump")
    ap.add_argument("--against")
    a = ap.parse_args()
    if a.dump:
        Path(a.dump).write_text(json.dumps(compute(Accuracy()), indent=1))
        return
    ref = json.loads(Path(a.against).read_text()) if a.against else compute(Accuracy(scan_rtol=0.0))
    new = compute(Accuracy())
    absurd = compute(Accuracy(scan_rtol=0.05))  # every loose margin within its bound: all fall back
    print("| Tbar | γ | p_c (reference) | loose − ref | q*/q_el rel. diff | flows ref → loose | scan_rtol 0.05: − ref |")
    print("|---|---|---|---|---|---|---|")
    worst = 0.0
    for k, r in ref.items():
        n, b = new[k], absurd[k]
        t, g = k.split(",")
        if r["pc"] is None:
            print(f"| {t} | {g} | none | {n['pc']} | | | |")
            continue
        d, db = n["pc"] - r["pc"], b["pc"] - r["pc"]
        tol = r["err"] if r["err"] is not None else 1e-10
        worst = max(worst, abs(d) / tol)
        dq = abs(n["q"] / r["q"] - 1.0) if math.isfinite(r["q"]) else math.nan
        print(f"| {t} | {g} | {r['pc']:.12f} ({r['method']}) | {d:.1e} | {dq:.1e} | {r['flows']} → {n['flows']} "
              f"| {db:.1e} |")
    print(f"worst |loose - ref| / (p_tol or error estimate): {worst:.2f}")


if __name__ == "__main__":
    main()
