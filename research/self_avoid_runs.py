"""Self-avoidance at high temperature (issue 23): does the shell stay valid at Tbar = 100 and 1000, gamma = 1e3, 1e4?

Each run: the paper's shell on the `simulate` default mesh (642 vertices) and a coarse one (162), p = 0, BAOAB
friction 0.2, dt 0.2 (the `simulate` default) and 0.05, fast kernel, seed 0, checks.Integrity after every 20
steps (a crumpled mesh stops the run); without self-avoidance, with it at eps = max(kappa, kT) (the
`--self-avoid` strength) and at 10 max(kappa, kT).  A run lasts 800 time units (4000 steps at dt 0.2).  Printed: the stop reason, the steps
reached, the smallest area ratio and fold cosine seen, and shape.classify of the last configuration.
Usage: PYTHONPATH=$PWD python research/self_avoid_runs.py [steps]  (writes research/self_avoid_runs.json)
"""

import json
import math
import sys
import time

from shellbuckle.simulate.checks import Integrity, mesh_strain, resolution
from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import sample
from shellbuckle.simulate.shape import ShapeCheck

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 4000  # at dt 0.2
rows = []
cases = [(g, tb, nv, dt, f) for g in (1e3, 1e4) for tb in (100.0, 1000.0) for nv in (642, 162)
         for dt in (0.2, 0.05) for f in (0.0, 1.0, 10.0)]
for gamma, tbar, nv, dt, factor in cases:
        eps = factor * max(1.0, tbar / math.sqrt(gamma))
        sy = shell_system(gamma, n_vertices=nv, kernel="fast", self_avoid=eps)
        it = Integrator(dt=dt, kT=sy.kT_of_tbar(tbar), friction=0.2)
        t = time.perf_counter()
        tr = sample(sy, it, int(round(steps * 0.2 / dt)), 20, seed=0, integrity=Integrity(sy))
        x = tr.final_state.x
        shape = ShapeCheck(sy).classify(x)
        row = {"gamma": gamma, "tbar": tbar, "n_vertices": nv, "dt": dt, "mesh_strain": mesh_strain(sy, it.kT),
               "edges_per_l_el": resolution(sy)["edges_per_l_el"],
               "self_avoid_eps_over_kappa": eps, "steps": int(tr.final_state.step),
               "stopped": tr.stopped, "min_area_ratio": tr.meta["min_area_ratio"],
               "min_fold_cos": tr.meta["min_fold_cos"], "final": shape, "seconds": time.perf_counter() - t}
        rows.append(row)
        print(json.dumps(row), flush=True)
json.dump(rows, open("research/self_avoid_runs.json", "w"), indent=1)
