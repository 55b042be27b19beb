"""Frames of a simulation (or any shape of the triangulated shell) as VTK/VTU/PLY files through meshio (ParaView).

meshio is an optional extra (`pip install shellbuckle[export]`); a missing meshio is an InputError naming the
flag that asked for it.  Each frame carries the point data ``radius`` (|x - centroid|, units R0) and
``mean_curvature`` (the discrete 2H of generated/shell3d.py, units 1/R0).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shellbuckle import errors

FORMATS = {".vtk": "vtk", ".vtu": "vtu", ".ply": "ply"}


def check_pattern(pattern: str, flag: str = "--export") -> str:
    """The pattern if its suffix is a supported format and meshio imports, else an InputError."""
    suffix = Path(pattern.replace("{step}", "0")).suffix.lower()
    if suffix not in FORMATS:
        raise errors.InputError(f"{flag} {pattern!r}: the file must end in one of {', '.join(FORMATS)} "
                                "(VTK legacy, VTK XML, PLY)")
    try:
        import meshio  # noqa: F401
    except ImportError:
        raise errors.InputError(f"{flag} needs meshio: `pip install shellbuckle[export]` (or `pip install meshio`)") \
            from None
    return pattern


def write_frame(path, x, tris, point_data: dict | None = None) -> Path:
    """Write one configuration x (flat 3N or N x 3, units R0) with triangles tris to path (format by suffix)."""
    import meshio

    from generated import shell3d as _k

    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise errors.InputError(f"{path}: the file must end in one of {', '.join(FORMATS)}")
    p = np.asarray(x, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(tris, dtype=np.int64)
    data = {"radius": np.linalg.norm(p - p.mean(axis=0), axis=1),
            "mean_curvature": _k.mean_curvature(np.ascontiguousarray(p.ravel()), t)}
    data.update(point_data or {})
    kw = {"binary": False} if fmt == "ply" else {}
    meshio.write(path, meshio.Mesh(p, [("triangle", t)], point_data=data), file_format=fmt, **kw)
    return path


class FrameWriter:
    """A run.sample ``on_sample`` callback: every ``every``-th sample written to pattern.format(step=...)."""

    def __init__(self, pattern: str, tris, every: int = 1):
        if every < 1:
            raise errors.InputError(f"--export-every = {every}: must be >= 1 (samples between frames)")
        self.pattern, self.tris, self.every = check_pattern(pattern), tris, int(every)
        self.count = 0
        self.written: list[str] = []

    def __call__(self, state) -> None:
        if self.count % self.every == 0:
            self.write(state)
        self.count += 1

    def write(self, state) -> None:
        path = self.pattern.format(step=state.step) if "{step}" in self.pattern else self.pattern
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.written.append(str(write_frame(path, state.x, self.tris)))
