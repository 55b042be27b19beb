"""Meshes graded towards one pole: a > 0 finer at the south pole, a < 0 finer at the north pole.

The axisymmetric barrier shape (shellbuckle.barrier.axisym, the start of every saddle search) has
its dimple at the *fixed* pole: pushing N towards S indents both poles and the S side snaps
(the branch switch); saddle.axisym_start now puts the dimple at N on every machine (dimple_at_north), so a < 0,
fine at N, is the grading of the saddle searches.
``graded(mesh, a)`` keeps the topology of a uniform sphere mesh (already oriented, a vertex at
+z, its antipode at -z) and moves every vertex along its meridian, polar angle theta -> g(theta) with

    g(theta) = theta + a sin(theta),   -1 < a < 1,

so g(0) = 0, g(pi) = pi, g is monotone, and the mesh spacing is multiplied by g'(theta) = 1 + a cos(theta):
(1 - a) at the south pole, 1 at the equator, (1 + a) at the north pole (a > 0: S finer; a < 0: N finer).  Near both
poles g is a uniform scaling of the local polar coordinates, so the triangles there stay as
isotropic as those of the uniform mesh; in between they are stretched by at most
g'(theta) sin(theta) / sin(g(theta)) (1.14 at a = 0.5).  The antipodal pair N/S of the gauge
(shellbuckle.shell3d.minimize.gauge_of) stays on the z axis.  The rest state of ShellEnergy is the
graded mesh itself, so it is stress-free as every other mesh; grading changes only the resolution.
"""

from __future__ import annotations

import numpy as np

from .mesh import Mesh


def polar_map(theta: np.ndarray, a: float) -> np.ndarray:
    return theta + a * np.sin(theta)


def graded(mesh: Mesh, a: float) -> Mesh:
    """The oriented ``mesh`` with its vertices moved to polar angle theta + a sin(theta) (-1 < a < 1)."""
    if not -1.0 < a < 1.0:
        raise ValueError(f"grading a = {a} must lie in (-1, 1)")
    v = mesh.vertices
    if abs(v[:, 2].max() - 1.0) > 1e-9:
        raise ValueError("mesh must be oriented with a vertex at the north pole (minimize.oriented)")
    theta = np.arccos(np.clip(v[:, 2], -1.0, 1.0))
    phi = np.arctan2(v[:, 1], v[:, 0])
    t = polar_map(theta, a)
    out = np.column_stack([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), np.cos(t)])
    pole = np.abs(v[:, 2]) > 1 - 1e-12  # exactly on the axis
    out[pole] = v[pole]
    m = Mesh(out, mesh.triangles, mesh.kind, mesh.frequency)
    m.grading = float(a)
    e = mesh.edges()
    m.uniform_edge = float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())  # the ungraded mean edge
    return m


def pole_spacing_factor(a: float) -> float:
    """Mesh spacing at the fine pole relative to the uniform mesh: g'(pi) = 1 - a (a >= 0), g'(0) = 1 + a (a < 0)."""
    return 1.0 - abs(a)
