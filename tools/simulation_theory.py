"""The theory's p_c(T)/p_c(0) beside the simulation grid (docs/simulation.md): D_R, KN, activation, combined.

    python tools/simulation_theory.py > docs/data/sim_theory.json

gamma = 1e3 and 1e4, Tbar = 1, 10, 100, 1000, nu = 1/3, ln(t_exp/tau) = 1 (the project's
default) and 5 (about the simulation's ramps: t_exp ~ 1/rate ~ 1e3-5e3, tau ~ 10).
"""

import json
import sys

from shellbuckle.api import pc_record

out = []
for gamma in (1e3, 1e4):
    for tbar in (1.0, 10.0, 100.0, 1000.0):
        row = {"gamma": gamma, "tbar": tbar}
        for crit in ("dr", "kn"):
            r = pc_record(crit, tbar, gamma)
            row[crit] = r["pc_ratio"]
            row[f"{crit}_boundary"] = r["boundary"]
        for L in (1.0, 5.0):
            row[f"activation_L{L:g}"] = pc_record("activation", tbar, gamma, ln_time_ratio=L)["pc_ratio"]
            for mode in ("bare", "renormalized"):
                r = pc_record("combined-dr", tbar, gamma, ln_time_ratio=L, tbar_mode=mode)
                row[f"combined_dr_{mode}_L{L:g}"] = r["pc_ratio"]
        out.append(row)
        print(row, file=sys.stderr)
json.dump(out, sys.stdout, indent=1)
