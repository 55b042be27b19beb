"""Do the landed self-avoidance outcomes survive the Verlet list? (issue 23, session 9)  Two documented cases rerun
with the excluded volume on the cell lists (the landed path: must reproduce the landed record bit for bit) and on
the Verlet list (the new default: the same force to rounding, so a trajectory that differs at rounding level and
then chaotically; the verdicts, validity and acceptance must stay within their noise):

* BAOAB, gamma 1e4, Tbar 1000, V 642, dt 0.05, self-avoidance 100 kappa, 16 000 steps, seed 0 (research/
  self_avoid_runs.json: valid for 16 000 steps, intact);
* GHMC, gamma 1e3, Tbar 100, V 162, dt 0.2, self-avoidance 10 max(kappa, kT), p = 0, 48 000 steps, seed 0,
  the Integrity guard (research/self_avoid_ghmc.json: acceptance 0.8468, verdicts 1118/2/80 of the second half's
  1200 samples, V/V0 0.740).

    PYTHONPATH=$PWD python research/verlet_rerun_s9.py > research/verlet_rerun_s9.json
"""

from __future__ import annotations

import json
import math

import numpy as np

from shellbuckle.simulate import forces
from shellbuckle.simulate.checks import Integrity
from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import sample
from shellbuckle.simulate.shape import ShapeCheck


def baoab(neighbour):
    sy = forces.with_neighbour(shell_system(1e4, n_vertices=642, kernel="fast", self_avoid=100.0), neighbour)
    it = Integrator(dt=0.05, kT=sy.kT_of_tbar(1000.0), friction=0.2)
    tr = sample(sy, it, 16000, 20, seed=0, integrity=Integrity(sy))
    return {"case": "baoab gamma 1e4 Tbar 1000 V 642 dt 0.05", "neighbour": neighbour,
            "steps": int(tr.final_state.step), "stopped": tr.stopped, "min_area_ratio": tr.meta["min_area_ratio"],
            "min_fold_cos": tr.meta["min_fold_cos"], "final": ShapeCheck(sy).classify(tr.final_state.x)["verdict"],
            "verlet": forces.verlet_counts(sy.params)}


def ghmc(neighbour):
    eps = 10.0 * max(1.0, 100.0 / math.sqrt(1e3))
    sy = forces.with_neighbour(shell_system(1e3, n_vertices=162, kernel="fast", self_avoid=eps), neighbour)
    it = Integrator(dt=0.2, kT=sy.kT_of_tbar(100.0), friction=0.2, scheme="ghmc")
    xs = []
    tr = sample(sy, it, 48000, 20, seed=0, pressure=0.0, integrity=Integrity(sy),
                on_sample=lambda st: xs.append(st.x.copy()))
    sc = ShapeCheck(sy)
    shapes = [sc.classify(x)["verdict"] for x in xs[len(xs) // 2:]]
    return {"case": "ghmc gamma 1e3 Tbar 100 V 162 dt 0.2 p 0", "neighbour": neighbour,
            "steps": int(tr.final_state.step), "stopped": tr.stopped, **tr.meta["acceptance"],
            "verdicts_second_half": {v: shapes.count(v) for v in ("intact", "buckled", "crumpled")},
            "volume_ratio_second_half": float(np.mean(tr.volume[tr.volume.size // 2:]) / sc.v_rest),
            "verlet": forces.verlet_counts(sy.params)}


def main():
    landed_b = next(r for r in json.load(open("research/self_avoid_runs.json"))
                    if (r["gamma"], r["tbar"], r["n_vertices"], r["dt"], r["self_avoid_eps_over_kappa"])
                    == (1e4, 1000.0, 642, 0.05, 100.0))
    landed_g = next(r for r in json.load(open("research/self_avoid_ghmc.json"))
                    if (r["gamma"], r["tbar"], r["n_vertices"], r["p_over_pc0"], r["guard"])
                    == (1e3, 100.0, 162, 0.0, "integrity"))
    rows = []
    for run, landed, keys in ((baoab, landed_b, ("steps", "stopped", "min_area_ratio", "min_fold_cos")),
                              (ghmc, landed_g, ("steps", "accepted", "acceptance", "verdicts_second_half",
                                                "volume_ratio_second_half"))):
        for neighbour in ("cells", "verlet"):
            row = run(neighbour)
            row["equals_landed"] = {k: row[k] == landed[k] for k in keys}
            row["landed"] = {k: landed[k] for k in keys}
            rows.append(row)
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
