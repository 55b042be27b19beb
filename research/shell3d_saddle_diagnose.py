"""Per-iteration trace of the saddle search (issue 13, docs/notes/shapes/ "gamma = 1e5"): why it fails near p_c.

Runs saddle.newton_stationary from the axisymmetric start on ico n = N at (GAMMA, P_RATIO) and appends one
JSON line per iteration to OUT (energy - E(compressed sphere), max |g|, lambda_1, lambda_2, step length in
edges, dimple count), then one line with the final record.  Extra keyword options of newton_stationary
are passed as KEY=VALUE (floats or ints), e.g. trust=1.

    nice -n 10 python research/shell3d_saddle_diagnose.py OUT GAMMA P_RATIO N [MAXIT] [KEY=VALUE ...]
"""

import json
import sys

import numpy as np

from shellbuckle.barrier.axisym import barrier as axisym_barrier
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d.records import _setup


class JsonlTrace(list):
    """A trace list that also appends every entry to a jsonl file (a killed run loses nothing)."""

    def __init__(self, path, head, offset=None):
        super().__init__()
        self.path, self.head, self.offset = path, head, offset

    def append(self, item):
        item = {**self.head, **item}
        if self.offset is not None:
            item["F"] = item["energy"] - self.offset
        super().append(item)
        with open(self.path, "a") as f:
            f.write(json.dumps(item) + "\n")
        print(json.dumps(item), flush=True)


def main(argv):
    out, gamma, pr, n = argv[0], float(argv[1]), float(argv[2]), int(argv[3])
    maxit = int(argv[4]) if len(argv) > 4 and "=" not in argv[4] else 60
    opts = {k: (int(v) if v.lstrip("-").isdigit() else float(v))
            for k, v in (a.split("=") for a in argv[4:] if "=" in a)}
    ax = axisym_barrier(gamma, 0.3, pr)
    se, ga, sph = _setup(gamma, 0.3, pr, "ico", n)
    x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    head = {"gamma": gamma, "p_ratio": pr, "frequency": n, **opts}
    tr = JsonlTrace(out, head, sph.energy)
    r = sd.newton_stationary(se, x0, ga, maxit=maxit, trace=tr, **opts)
    rec = {**head, "final": True, "F_B_over_YR2": r.energy - sph.energy, "ratio_to_axisym":
           (r.energy - sph.energy) / ax.F_B_over_YR2, "converged": r.converged, "n_negative": r.n_negative,
           "eigenvalues": r.eigenvalues, "iterations": r.iterations, "seconds": r.seconds,
           "n_dimples": sd.count_dimples(se, r.x)}
    with open(out, "a") as f:
        f.write(json.dumps(rec) + "\n")
    print(json.dumps(rec), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
