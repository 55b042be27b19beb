"""One saddle search per solver at gamma 1e5, p/p_c 0.6 (issue 23), the same start, in one run: time, F_B, index."""
import json
import sys
import time

import numpy as np

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc
from shellbuckle.shell3d import saddle as sd

n = int(sys.argv[1]) if len(sys.argv) > 1 else 33
solvers = sys.argv[2].split(",") if len(sys.argv) > 2 else ["direct", "cg"]
gamma, p = float(sys.argv[3]) if len(sys.argv) > 3 else 1e5, float(sys.argv[4]) if len(sys.argv) > 4 else 0.6
ax = axb(gamma, 0.3, p)
t0 = time.perf_counter()
se, ga, sph = rc._setup(gamma, 0.3, p, "ico", n)
print("setup (sphere)", time.perf_counter() - t0, flush=True)
x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
for s in solvers:
    tr = []
    r = sd.newton_stationary(se, x0, ga, maxit=80, solver=s, trace=tr)
    F = r.energy - sph.energy
    print(json.dumps({"solver": s, "n": n, "V": se.n_vertices, "F_B": F, "ratio": F / ax.F_B_over_YR2,
                      "its": r.iterations, "n_negative": r.n_negative, "eig": r.eigenvalues, "seconds": r.seconds,
                      "converged": r.converged, "per_it": [round(t["seconds"], 2) for t in tr]}), flush=True)
