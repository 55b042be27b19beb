"""gamma 1e3, p/p_c 0.6 (issue 23): graded towards N (a = -0.5) on ico n against uniform n and 2n, the test's case."""
import json
import sys

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc

g = float(sys.argv[1]) if len(sys.argv) > 1 else 1e3
n = int(sys.argv[2]) if len(sys.argv) > 2 else 10
a = float(sys.argv[3]) if len(sys.argv) > 3 else -0.5
ax = axb(g, 0.3, 0.6)
for f, gr in ((n, a), (n, 0.0), (2 * n, 0.0)):
    r = rc.saddle_barrier(g, 0.3, 0.6, "ico", f, axisym=ax, grading=gr, maxit=60)
    print(json.dumps({k: r[k] for k in ("frequency", "grading", "n_vertices", "F_B_over_YR2", "ratio_to_axisym",
                                        "newton_iterations", "n_negative", "is_saddle", "seconds",
                                        "edges_per_elastic_length", "dimple_polar_angle")}), flush=True)
