"""Mesh convergence of the 3D single-dimple barrier against the axisymmetric solver (docs/notes/shapes/).

For each mesh (ico/cube, frequency n) at gamma, nu, p/p_c: the compressed sphere, then two
stationary points started from the axisymmetric barrier shape wrapped about the pole vertex:
  sym    -- Newton on grad E = 0 without moving the dimple (dimple at the pole vertex);
  saddle -- eigenvector-following (shellbuckle.shell3d.saddle.newton_stationary), index checked.
Prints one JSON line per mesh.  Usage: python research/shell3d_study.py GAMMA P_RATIO KIND N [N ...]
"""

import json
import sys

from shellbuckle.shell3d.records import saddle_barrier

if __name__ == "__main__":
    gamma, pr, kind = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
    for n in [int(a) for a in sys.argv[4:]]:
        print(json.dumps(saddle_barrier(gamma, 0.3, pr, kind, n)), flush=True)
