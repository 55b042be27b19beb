"""Export of 3D shell states (minima, saddles) to VTK / PLY / any meshio format, for ParaView and friends.

``write_state(path, mesh, x, ...)`` writes the triangulated surface at positions x (flat 3V, units R0) with
point data: the inward depth below the sphere fitted to the undeformed part (saddle.radial_depth), the
displacement from the rest sphere, and any extra arrays given; the format follows the suffix (meshio's
registry: .vtk, .vtu, .ply, .obj, .stl, ...).  meshio is an optional dependency (``pip install
'shellbuckle[export]'``); without it ``write_state`` raises ImportError naming the extra.
"""

from __future__ import annotations

import numpy as np

from .mesh import Mesh

EXTRA = "pip install 'shellbuckle[export]'  (meshio)"


def _meshio():
    try:
        import meshio
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(f"exporting shapes needs meshio: {EXTRA}") from e
    return meshio


def state_mesh(mesh: Mesh, x: np.ndarray, point_data: dict | None = None):
    """The meshio.Mesh of the surface at x (V x 3 points, the mesh's triangles) with the depth and the
    displacement from the rest sphere as point data, plus ``point_data`` (name -> array of V or V x k)."""
    from .saddle import fit_sphere

    meshio = _meshio()
    X = np.asarray(x, float).reshape(-1, 3)
    if X.shape[0] != mesh.n_vertices:
        raise ValueError(f"state has {X.shape[0]} vertices, the mesh {mesh.n_vertices}")
    c, R = fit_sphere(X)
    data = {"depth": R - np.linalg.norm(X - c, axis=1), "displacement": X - mesh.vertices}
    for k, v in (point_data or {}).items():
        v = np.asarray(v, float)
        if v.shape[0] != mesh.n_vertices:
            raise ValueError(f"point data {k!r} has {v.shape[0]} rows, the mesh {mesh.n_vertices} vertices")
        data[k] = v
    return meshio.Mesh(X, [("triangle", np.asarray(mesh.triangles, np.int64))], point_data=data)


def write_state(path: str, mesh: Mesh, x: np.ndarray, point_data: dict | None = None,
                file_format: str | None = None) -> str:
    """Write the state x on ``mesh`` to ``path`` (format from the suffix unless ``file_format``); returns path.
    PLY keeps scalar point data only (the displacement is written as three scalars there)."""
    return write_mesh(path, state_mesh(mesh, x, point_data), file_format)


def write_surface(path, points: np.ndarray, triangles: np.ndarray, point_data: dict, file_format=None) -> str:
    """Any triangulated surface (points V x 3, triangles T x 3) with point data to ``path`` (the writer of
    write_state and of the simulation's frames, shellbuckle.simulate.export)."""
    m = _meshio().Mesh(np.asarray(points, float).reshape(-1, 3), [("triangle", np.asarray(triangles, np.int64))],
                       point_data=dict(point_data))
    return write_mesh(path, m, file_format)


def write_mesh(path, m, file_format=None) -> str:
    """meshio's write of ``m``; PLY keeps scalar point data only (a V x k array becomes k scalars)."""
    fmt = file_format
    if fmt is None and str(path).lower().endswith(".ply") or fmt == "ply":
        m.point_data = _scalars(m.point_data)
    m.write(path, file_format=fmt)
    return str(path)


def _scalars(data: dict) -> dict:
    out = {}
    for k, v in data.items():
        if v.ndim == 1:
            out[k] = v
        else:
            for j in range(v.shape[1]):
                out[f"{k}_{'xyz'[j] if v.shape[1] == 3 else j}"] = np.ascontiguousarray(v[:, j])
    return out


def read_points(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(points V x 3, triangles T x 3) of a file written by write_state (the round trip of the tests)."""
    m = _meshio().read(path)
    return np.asarray(m.points, float), np.asarray(m.get_cells_type("triangle"), np.int64)


def check_path(path: str, name: str = "path") -> None:
    """InputError unless meshio loads and knows the format of ``path``'s suffix (checked before a long run)."""
    import os

    from shellbuckle.errors import InputError

    try:
        meshio = _meshio()
    except ImportError as e:
        raise InputError(f"{name} = {path!r}: {e}") from None
    ext = os.path.splitext(str(path))[1].lower()
    known = sorted(meshio.extension_to_filetypes)
    if ext not in meshio.extension_to_filetypes:
        raise InputError(f"{name} = {path!r}: the suffix {ext or '(none)'} is not a mesh format meshio writes; "
                         f"allowed: {', '.join(known)}")
