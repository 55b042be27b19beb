"""Saddles at gamma 1e4 / 1e5 (issue 13, docs/notes/shapes/ "Saddles at gamma 1e4/1e5"): mesh series per point.

Appends one JSON line per (gamma, p/p_c, method, mesh, n, grading) to OUT (skips lines already there, so a
killed run resumes).  method 'saddle': shellbuckle.shell3d.records.saddle_barrier (index-1 saddle from the
axisymmetric start); 'mesh': study.constrained_barrier (the pole-distance constrained estimate).

    nice -n 10 python research/shell3d_saddle_scale.py OUT GAMMA P_RATIO[,P_RATIO...] METHOD N[,N...] [GRADING]
        [--trust]   (the flag may stand anywhere)

--trust: the trust-region saddle search (saddle.newton_stationary(trust=True)); records carry "trust": true
and "trust_version" (none: version 1) and are keyed apart from the plain ones and from other versions.
MAXIT=K in the environment sets the iteration limit (default 60);
TRACE=PATH appends the search's per-iteration trace there (research/shell3d_saddle_diagnose.py's format).
"""

import json
import os
import sys
import time
from pathlib import Path

from shellbuckle.barrier.axisym import barrier as axisym_barrier
from shellbuckle.shell3d.records import constrained_barrier, saddle_barrier
from shellbuckle.shell3d.saddle import TRUST_VERSION

sys.path.insert(0, str(Path(__file__).parent))
from shell3d_saddle_diagnose import JsonlTrace


def done(out: Path) -> set:
    keys = set()
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            keys.add((r["gamma"], r["p_ratio"], r["method"], r["mesh"], r["frequency"], r.get("grading", 0.0),
                      r.get("trust_version", 1) if r.get("trust") else 0))
    return keys


def main(argv):
    trust = "--trust" in argv
    argv = [a for a in argv if a != "--trust"]
    maxit = int(os.environ.get("MAXIT", "60"))
    out = Path(argv[0])
    gamma = float(argv[1])
    prs = [float(a) for a in argv[2].split(",")]
    method = argv[3]
    ns = [int(a) for a in argv[4].split(",")]
    grading = float(argv[5]) if len(argv) > 5 else 0.0
    have = done(out)
    for pr in prs:
        ax = None
        for n in ns:
            if (gamma, pr, method, "ico", n, grading, TRUST_VERSION if trust else 0) in have:
                continue
            ax = ax or axisym_barrier(gamma, 0.3, pr)
            t0 = time.perf_counter()
            try:
                if method == "saddle":
                    head = {"gamma": gamma, "p_ratio": pr, "frequency": n, "trust": trust}
                    tr = JsonlTrace(os.environ["TRACE"], head) if "TRACE" in os.environ else None
                    r = saddle_barrier(gamma, 0.3, pr, "ico", n, axisym=ax, grading=grading, trust=trust, maxit=maxit,
                                       trace=tr)
                else:
                    r = constrained_barrier(gamma, 0.3, pr, "ico", n)
                    r["F_B_axisym"] = ax.F_B_over_YR2
                    r["ratio_to_axisym"] = r["F_B_over_YR2"] / ax.F_B_over_YR2
                    r["grading"] = 0.0
            except RuntimeError as exc:  # recorded, never dropped
                r = {"gamma": gamma, "nu": 0.3, "p_ratio": pr, "method": method, "mesh": "ico", "frequency": n,
                     "grading": grading, "failed": str(exc), "seconds": time.perf_counter() - t0}
            r["F_B_axisym_error"] = ax.error_estimate
            with out.open("a") as f:
                f.write(json.dumps(r) + "\n")
            print(json.dumps({k: r.get(k) for k in ("gamma", "p_ratio", "method", "frequency", "n_vertices",
                                                     "ratio_to_axisym", "n_negative", "seconds")}), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
