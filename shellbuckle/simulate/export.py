"""Frames of a simulation (or any shape of the triangulated shell) as VTK/VTU/PLY files through meshio (ParaView).

meshio is an optional extra (`pip install shellbuckle[export]`); a missing meshio is an InputError naming the
flag that asked for it.  Each frame carries the point data ``radius`` (|x - centroid|, units R0) and
``mean_curvature`` (the discrete 2H of generated/shell3d.py, units 1/R0).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shellbuckle import errors

FORMATS = {".vtk": "vtk", ".vtu": "vtu", ".ply": "ply"}  # the frames' formats (a subset of shell3d.export's)


def check_pattern(pattern: str, flag: str = "--export") -> str:
    """The pattern if its suffix is a supported format and meshio imports (shell3d.export.check_path), else an
    InputError."""
    from shellbuckle.shell3d.export import check_path

    suffix = Path(pattern.replace("{step}", "0")).suffix.lower()
    if suffix not in FORMATS:
        raise errors.InputError(f"{flag} {pattern!r}: the file must end in one of {', '.join(FORMATS)} "
                                "(VTK legacy, VTK XML, PLY)")
    check_path(pattern.replace("{step}", "0"), flag)
    return pattern


def write_frame(path, x, tris, point_data: dict | None = None) -> Path:
    """Write one configuration x (flat 3N or N x 3, units R0) with triangles tris to path (format by suffix)."""
    from generated import shell3d as _k
    from shellbuckle.shell3d.export import write_surface

    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise errors.InputError(f"{path}: the file must end in one of {', '.join(FORMATS)}")
    p = np.asarray(x, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(tris, dtype=np.int64)
    data = {"radius": np.linalg.norm(p - p.mean(axis=0), axis=1),
            "mean_curvature": _k.mean_curvature(np.ascontiguousarray(p.ravel()), t)}
    data.update(point_data or {})
    write_surface(path, p, t, data)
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
