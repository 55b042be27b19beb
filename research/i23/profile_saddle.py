"""Profile one saddle search at gamma 1e5, p/p_c 0.6 (issue 23): per-iteration trace and cProfile top."""
import cProfile
import json
import pstats
import sys
import time

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc

n = int(sys.argv[1]) if len(sys.argv) > 1 else 33
grading = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
t0 = time.perf_counter()
ax = axb(1e5, 0.3, 0.6)
print("axisym", ax.F_B_over_YR2, time.perf_counter() - t0, flush=True)
tr = []
pr = cProfile.Profile()
pr.enable()
r = rc.saddle_barrier(1e5, 0.3, 0.6, "ico", n, axisym=ax, maxit=80, trace=tr, grading=grading)
pr.disable()
for t in tr:
    print(json.dumps({k: (round(v, 4) if isinstance(v, float) and k == "seconds" else v) for k, v in t.items()}))
print({k: r[k] for k in ("n_vertices", "F_B_over_YR2", "ratio_to_axisym", "newton_iterations", "n_negative",
                         "is_saddle", "seconds", "edges_per_elastic_length", "dimple_polar_angle")})
pstats.Stats(pr).sort_stats("cumulative").print_stats(30)
