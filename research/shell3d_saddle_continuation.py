"""Saddles near p_c by pressure continuation (issue 13, docs/notes/shapes/ "Saddles at gamma 1e4 and 1e5").

At gamma = 1e5, p/p_c = 0.85 and 0.95 the eigenvector-following search started from the axisymmetric
barrier shape runs into the collapsed shell (flagged: not converged, 4 negative eigenvalues).  Here the
search at each pressure of a ladder starts from the saddle of the previous pressure on the same mesh;
the first rung starts from the axisymmetric shape.  One JSON line per rung is appended to OUT (records
of shellbuckle.shell3d.records.saddle_barrier with "start": "continuation").

    nice -n 10 python research/shell3d_saddle_continuation.py OUT GAMMA N P1,P2,...
"""

import json
import sys

from shellbuckle.barrier.axisym import barrier as axisym_barrier
from shellbuckle.shell3d.records import saddle_barrier


def main(argv):
    out, gamma, n = argv[0], float(argv[1]), int(argv[2])
    ladder = [float(a) for a in argv[3].split(",")]
    x = None
    for pr in ladder:
        ax = axisym_barrier(gamma, 0.3, pr)
        r = saddle_barrier(gamma, 0.3, pr, "ico", n, axisym=ax, start=x, keep_state=True, maxit=80)
        state = r.pop("x")
        r["F_B_axisym_error"] = ax.error_estimate
        with open(out, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(json.dumps({k: r.get(k) for k in ("p_ratio", "n_vertices", "ratio_to_axisym", "n_negative",
                                                 "n_dimples", "converged", "start", "seconds")}), flush=True)
        if not r["is_saddle"]:
            print(f"rung p/p_c = {pr} is not an index-1 saddle; the ladder stops", flush=True)
            return 1
        x = state
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
