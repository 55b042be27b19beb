"""One saddle search (gamma 1e5, p/p_c 0.6) with a given solver on ico n graded by a (issue 23): the record and the
per-iteration trace, to see where a search collapses."""
import json
import sys

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc

n, a, solver = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
trust = len(sys.argv) > 4 and sys.argv[4] == "trust"
ax = axb(1e5, 0.3, 0.6)
tr = []
r = rc.saddle_barrier(1e5, 0.3, 0.6, "ico", n, axisym=ax, grading=a, maxit=80, trace=tr, solver=solver, trust=trust)
for t in tr[:12]:
    print(json.dumps({k: t[k] for k in ("it", "gnorm", "lam1", "lam2", "step_edges", "n_dimples", "seconds")}))
print(json.dumps({k: r[k] for k in ("frequency", "grading", "n_vertices", "F_B_over_YR2", "ratio_to_axisym",
                                    "newton_iterations", "n_negative", "is_saddle", "seconds", "trust")}))
