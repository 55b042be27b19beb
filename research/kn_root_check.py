"""KN (and D_R, kappa) critical pressures of this checkout against another checkout's
(docs/notes/numerics/, "One compiled-call budget for a KN p_c").

    PYTHONPATH=<main checkout> python research/kn_root_check.py --dump main.json
    python research/kn_root_check.py --against main.json   # this checkout: the table

Default accuracy (p_tol 1e-10, with the interval check) and the bench setting
(p_tol 1e-8, no interval check); Tbar = 1e-3, 1e-2, 1, 100, 1000 at gamma = 1e8 and 1e4.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

TBARS = (1e-3, 0.01, 0.0123, 1.0, 100.0, 1000.0)
GAMMAS = (1e8, 1e4)
SETTINGS = {"default": (Accuracy(), True), "bench": (Accuracy(p_tol=1e-8), False)}


def compute(criteria):
    out = {}
    for c in criteria:
        for name, (acc, ci) in SETTINGS.items():
            for g in GAMMAS:
                for t in TBARS:
                    critical_pressure(t, g, c, acc, check_interval=ci)  # warm
                    t0 = time.perf_counter()
                    r = critical_pressure(t, g, c, acc, check_interval=ci)
                    dt = time.perf_counter() - t0
                    out[f"{c},{name},{t:g},{g:g}"] = {
                        "pc": r.pc_ratio, "q": r.q_star_over_q_el, "flows": r.flows, "loose": r.loose_flows,
                        "windows": r.windows, "method": r.method, "err": r.pc_error_estimate, "ms": dt * 1e3}
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump")
    ap.add_argument("--against")
    ap.add_argument("--criteria", default="kn")
    a = ap.parse_args()
    crit = a.criteria.split(",")
    new = compute(crit)
    if a.dump:
        Path(a.dump).write_text(json.dumps(new, indent=1))
        return
    ref = json.loads(Path(a.against).read_text())
    print("| criterion | setting | Tbar | γ | p_c (reference) | new − ref (relative) | q* rel. diff | windows same "
          "| flows ref → new | ms ref → new |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for k, n in new.items():
        r = ref.get(k)
        if r is None:
            continue
        c, s, t, g = k.split(",")
        if r["pc"] is None or n["pc"] is None:
            print(f"| {c} | {s} | {t} | {g} | {r['pc']} | {n['pc']} | | | | |")
            continue
        d = (n["pc"] - r["pc"]) / abs(r["pc"])
        if r["method"].startswith("root"):
            worst = max(worst, abs(d))
        dq = abs(n["q"] / r["q"] - 1.0) if math.isfinite(r["q"]) else math.nan
        same = [list(w) for w in n["windows"]] == [list(w) for w in r["windows"]]
        print(f"| {c} | {s} | {t} | {g} | {r['pc']:.12f} ({r['method'][:24]}) | {d:.1e} | {dq:.1e} | {same} "
              f"| {r['flows']} → {n['flows']} | {r['ms']:.2f} → {n['ms']:.2f} |")
    print(f"worst relative difference of the roots (method 'root'): {worst:.1e}")


if __name__ == "__main__":
    main()
