"""The theory's p_c(T)/p_c(0) beside the simulation grid (docs/notes/simulation/): D_R, KN, activation, combined.

    python research/simulation_theory.py > docs/data/sim_theory.json          (gamma 1e3, 1e4; Tbar 1 ... 1000)
    python research/simulation_theory.py --add 1e5 docs/data/sim_theory.json  (rows for another gamma, in place)

nu = 1/3, ln(t_exp/tau) = 1 (the project's default) and 5 (about the simulation's ramps:
t_exp ~ 1/rate ~ 1e3-5e3, tau ~ 10).
"""

import json
import sys

from shellbuckle.api import pc_record


def rows(gammas, tbars=(1.0, 10.0, 100.0, 1000.0)):
    out = []
    for gamma in gammas:
        for tbar in tbars:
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
    return out


if len(sys.argv) == 4 and sys.argv[1] == "--add":
    path, gamma = sys.argv[3], float(sys.argv[2])
    with open(path) as fh:
        have = [r for r in json.load(fh) if r["gamma"] != gamma]
    with open(path, "w") as fh:
        json.dump(have + rows([gamma], (100.0, 1000.0)), fh, indent=1)
else:
    json.dump(rows([1e3, 1e4]), sys.stdout, indent=1)
