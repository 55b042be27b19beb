"""Sphere triangulations: icosahedral geodesic (12 fivefold disclinations) and refined cube (6 fourfold).

Both are a base polyhedron of triangles, each subdivided into n^2 triangles on its plane
(class-I geodesic subdivision with frequency n) and projected radially onto the unit sphere:

* ``icosphere(n)``: the icosahedron, V = 10 n^2 + 2 vertices, 12 vertices of valence 5;
* ``cubesphere(n)``: the cube with each face cut into 4 triangles at its centre (the
  tetrakis hexahedron, as Surface Evolver's refined cube), V = 12 n^2 + 2; the 6 face
  centres have valence 4 (fourfold disclinations), the 8 cube corners valence 6.

Triangles are oriented outward (counter-clockwise seen from outside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Mesh:
    """Vertices (V x 3, on the unit sphere), outward triangles (T x 3, int64), the kind and frequency."""

    vertices: np.ndarray
    triangles: np.ndarray
    kind: str
    frequency: int
    vt_ptr: np.ndarray = field(init=False, repr=False)
    vt_tri: np.ndarray = field(init=False, repr=False)
    vt_corner: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.vertices = np.ascontiguousarray(self.vertices, float)
        self.triangles = np.ascontiguousarray(self.triangles, np.int64)
        nv = self.n_vertices
        flat = self.triangles.ravel()
        order = np.argsort(flat, kind="stable")
        self.vt_tri = (order // 3).astype(np.int64)
        self.vt_corner = (order % 3).astype(np.int64)
        counts = np.bincount(flat, minlength=nv)
        self.vt_ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    @property
    def n_vertices(self) -> int:
        return self.vertices.shape[0]

    @property
    def valence(self) -> np.ndarray:
        return np.diff(self.vt_ptr)

    def x(self) -> np.ndarray:
        """Flat coordinates (3V) of the rest (unit) sphere."""
        return self.vertices.ravel().copy()

    def edges(self) -> np.ndarray:
        """Unique undirected edges (E x 2)."""
        t = self.triangles
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        e.sort(axis=1)
        return np.unique(e, axis=0)

    def disclinations(self) -> np.ndarray:
        """Indices of the vertices whose valence is not 6."""
        return np.flatnonzero(self.valence != 6)


def _icosahedron():
    t = (1 + math.sqrt(5)) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
         [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    return v, np.array(f)


def _tetrakis_cube():
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    verts = list(c)
    faces = []
    for axis in range(3):
        for s in (-1, 1):
            centre = np.zeros(3)
            centre[axis] = s
            ci = len(verts)
            verts.append(centre)
            corners = [i for i in range(8) if c[i, axis] == s]
            # order the 4 corners around the centre
            a, b = [(axis + 1) % 3, (axis + 2) % 3]
            ang = [math.atan2(c[i, b], c[i, a]) for i in corners]
            corners = [corners[k] for k in np.argsort(ang)]
            for k in range(4):
                faces.append([ci, corners[k], corners[(k + 1) % 4]])
    return np.array(verts), np.array(faces)


def _subdivide(base_v, base_f, n: int, kind: str) -> Mesh:
    if not (isinstance(n, (int, np.integer)) and 1 <= n <= 200):
        raise ValueError(f"frequency n = {n} must be an integer in [1, 200]")
    pts, tris = [], []
    index: dict = {}

    def vid(p):
        q = p / np.linalg.norm(p)
        key = tuple(np.round(q, 9))
        if key not in index:
            index[key] = len(pts)
            pts.append(q)
        return index[key]

    for f in base_f:
        A, B, C = base_v[f[0]], base_v[f[1]], base_v[f[2]]
        grid = {}
        for i in range(n + 1):
            for j in range(n + 1 - i):
                grid[i, j] = vid(A + (B - A) * i / n + (C - A) * j / n)
        for i in range(n):
            for j in range(n - i):
                tris.append([grid[i, j], grid[i + 1, j], grid[i, j + 1]])
                if i + j < n - 1:
                    tris.append([grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]])
    v = np.array(pts)
    t = np.array(tris, np.int64)
    # orient outward
    nrm = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    flip = np.einsum("ij,ij->i", nrm, v[t].mean(axis=1)) < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return Mesh(v, t, kind, int(n))


def icosphere(n: int) -> Mesh:
    """Icosahedral geodesic sphere of frequency n: V = 10 n^2 + 2, 12 fivefold disclinations."""
    return _subdivide(*_icosahedron(), n, "icosahedral")


def cubesphere(n: int) -> Mesh:
    """Refined cube sphere of frequency n: V = 12 n^2 + 2, 6 fourfold disclinations (face centres)."""
    return _subdivide(*_tetrakis_cube(), n, "cube")


MESHES = {"ico": icosphere, "icosahedral": icosphere, "cube": cubesphere}


def frequency_for(kind: str, n_vertices: int) -> int:
    """The frequency whose vertex count is closest to ``n_vertices``."""
    per = {"ico": 10, "icosahedral": 10, "cube": 12}
    if kind not in per:
        raise ValueError(f"mesh = {kind!r} must be one of {sorted(per)}")
    return max(1, round(math.sqrt(max(n_vertices - 2, 1) / per[kind])))


def sphere_mesh(kind: str, n_vertices: int) -> Mesh:
    """Mesh of ``kind`` ('ico' or 'cube') with about ``n_vertices`` vertices."""
    if kind not in MESHES:
        raise ValueError(f"mesh = {kind!r} must be one of {sorted(MESHES)}")
    return MESHES[kind](frequency_for(kind, n_vertices))
