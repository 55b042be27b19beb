"""Saddle on a mesh graded towards N (a < 0) at gamma 1e5, p/p_c 0.6 (issue 23): record + per-iteration trace."""
import json
import sys

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc

n, a = int(sys.argv[1]), float(sys.argv[2])
maxit = int(sys.argv[3]) if len(sys.argv) > 3 else 40
ax = axb(1e5, 0.3, 0.6)
tr = []
r = rc.saddle_barrier(1e5, 0.3, 0.6, "ico", n, axisym=ax, grading=a, maxit=maxit, trace=tr)
for t in tr:
    print(json.dumps({k: t[k] for k in ("it", "gnorm", "lam1", "lam2", "step_edges", "n_dimples", "seconds")}))
print(json.dumps({k: r[k] for k in ("frequency", "grading", "n_vertices", "F_B_over_YR2", "ratio_to_axisym",
                                    "newton_iterations", "n_negative", "eigenvalues", "is_saddle", "seconds",
                                    "edges_per_elastic_length", "dimple_polar_angle", "n_dimples")}))
