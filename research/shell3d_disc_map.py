"""Shallow multi-dimple states at small Delta R^2 and where they sit (docs/notes/shapes/, Fig. ShapesDisc).

z-free Delta R^2 continuation from the compressed sphere at gamma = 1e3, nu = 0.3, p/p_c = 0.85, at the
fractions 0.02, 0.05, 0.1, 0.25 of v_B (Delta R^2 of the wrapped axisymmetric barrier shape), as in
docs/data/shell3d_paths_curves.jsonl.  For every state: the dimple centres (deepest vertex of each
region pushed in by > 30 % of the deepest), their angle to the nearest disclination and their valence;
an R - R_fit map and 3D view of the 2nd and 3rd state in docs/data/shapes_disc_KIND.png.

    python research/shell3d_disc_map.py cube 11
"""

import json
import sys

import numpy as np
import scipy.sparse as sps

from shellbuckle.barrier.axisym import barrier
from shellbuckle.shell3d import constraints as cs
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d import shapes
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.mesh import MESHES


def centres(se, x, fraction=0.3):
    d = sd.radial_depth(se, x)
    mask = d > fraction * d.max()
    e = se.mesh.edges()
    keep = mask[e[:, 0]] & mask[e[:, 1]]
    n = se.n_vertices
    _, lab = sps.csgraph.connected_components(
        sps.coo_matrix((np.ones(keep.sum()), (e[keep, 0], e[keep, 1])), shape=(n, n)), directed=False)
    out = []
    for label in np.unique(lab[mask]):
        idx = np.flatnonzero(mask & (lab == label))
        out.append(int(idx[np.argmax(d[idx])]))
    return out, float(d.max())


def main(kind, n):
    g, pr = 1e3, 0.85
    m = mn.oriented(MESHES[kind](n))
    se = ShellEnergy(m, g, 0.3, pr * critical_pressure(g))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    ax = barrier(g, 0.3, pr)
    vB = cs.variance(sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier)))
    pts = shapes.variance_curve(se, ga, sph, vB * np.array([0.02, 0.05, 0.1, 0.25]))
    disc = m.vertices[m.disclinations()]
    for p in pts:
        c, depth = centres(se, p.x)
        ang = [round(float(np.degrees(np.arccos(np.clip((disc @ m.vertices[i]).max(), -1, 1)))), 1) for i in c]
        print(json.dumps({"mesh": kind, "n_vertices": m.n_vertices, "dR2": p.dR2, "F": p.F,
                          "accepted": bool(p.converged and p.second_order), "n_dimples": len(c),
                          "depth_max": depth, "deg_to_nearest_disclination": ang,
                          "valence": [int(m.valence[i]) for i in c]}), flush=True)
    shapes.depth_map_png(se, [pts[1].x, pts[2].x], [f"{kind} n={n} dR2={p.dR2:.2e}" for p in pts[1:3]],
                         f"docs/data/shapes_disc_{kind}.png")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
