"""Self-avoidance terms against brute force and finite differences, the shape classifier, frame export (issue 23)."""

from __future__ import annotations

import numpy as np
import pytest

from generated import shell3d_sampler as _s
from shellbuckle.simulate import forces
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.shape import ShapeCheck


@pytest.fixture(scope="module")
def sy():
    return shell_system(1e3, n_vertices=162, self_avoid=1.0)


def _brute_pairs(x, ptr, idx, rc):
    p = x.reshape(-1, 3)
    n = 0
    for i in range(p.shape[0]):
        excl = set(idx[ptr[i]:ptr[i + 1]])
        for j in range(i + 1, p.shape[0]):
            if j not in excl and np.sum((p[i] - p[j]) ** 2) < rc * rc:
                n += 1
    return n


def test_cell_list_finds_every_pair_inside_rc(sy):
    """On a crushed, noisy shell (many pairs inside r_c) the cell list counts what the O(N^2) loop counts."""
    ptr, idx = forces.neighbours(sy.tris, sy.n_vertices)
    rng = np.random.default_rng(1)
    x = (sy.x_ref.reshape(-1, 3) * np.array([1.0, 1.0, 0.15])).ravel() + 0.02 * rng.standard_normal(sy.x_ref.size)
    rc = 0.25
    n_cell = _s.excluded_volume(x, np.zeros_like(x), ptr, idx, rc, 1.0)[1]
    assert n_cell == _brute_pairs(x, ptr, idx, rc) > 50


def _fd_check(f, x, h=1e-6):
    g = np.zeros_like(x)
    e0 = f(x, g)
    rng = np.random.default_rng(2)
    d = rng.standard_normal(x.size)
    fd = (f(x + h * d, np.zeros_like(x)) - f(x - h * d, np.zeros_like(x))) / (2 * h)
    return e0, float(g @ d), fd


def test_self_avoid_terms_are_zero_at_rest_and_their_gradients_are_right(sy):
    """Rest shape: no pair inside r_c, no fold past 120 degrees, no area below 0.3: the enthalpy is the paper's.
    Deformed into all three terms: the gradient matches central differences of the energy."""
    plain = shell_system(1e3, n_vertices=162)
    g1, g2 = np.zeros_like(sy.x_ref), np.zeros_like(sy.x_ref)
    assert sy.force(sy.x_ref, g1, 0.0, sy.params) == plain.force(sy.x_ref, g2, 0.0, plain.params)
    assert np.array_equal(g1, g2)
    ptr, idx, rc, eps, hinges, cmin, amin = sy.params[-7:]
    p = sy.x_ref.reshape(-1, 3).copy()
    t0 = sy.tris[0]
    p[t0[2]] = 0.5 * (p[t0[0]] + p[t0[1]]) + 0.15 * (p[t0[2]] - 0.5 * (p[t0[0]] + p[t0[1]]))  # a small, folded triangle
    p[100] = p[5] + 0.5 * rc * (p[100] - p[5]) / np.linalg.norm(p[100] - p[5])  # far vertices in contact
    x = p.ravel()
    assert _s.excluded_volume(x, np.zeros_like(x), ptr, idx, rc, eps)[1] >= 1
    assert _s.area_barrier(x, np.zeros_like(x), sy.tris, sy.params[1], amin, eps)[1] >= 1
    for term in (lambda y, g: _s.excluded_volume(y, g, ptr, idx, rc, eps)[0],
                 lambda y, g: _s.area_barrier(y, g, sy.tris, sy.params[1], amin, eps)[0],
                 lambda y, g: sy.force(y, g, 0.01, sy.params)):
        e0, an, fd = _fd_check(term, x)
        assert e0 > 0 and abs(an - fd) <= 1e-6 * max(abs(an), 1e-12)
    q = sy.x_ref.reshape(-1, 3).copy()
    u, v, wa, wb = hinges[0]
    mid = 0.5 * (q[u] + q[v])
    q[wb] = mid + 0.6 * (q[wa] - mid) + 0.3 * np.linalg.norm(q[wa] - mid) * mid / np.linalg.norm(mid)  # ~150 deg
    y = q.ravel()
    assert _s.fold_barrier(y, np.zeros_like(y), hinges, cmin, eps)[1] >= 1
    e0, an, fd = _fd_check(lambda z, g: _s.fold_barrier(z, g, hinges, cmin, eps)[0], y)
    assert e0 > 0 and abs(an - fd) <= 1e-6 * abs(an)


def test_shape_tells_buckled_from_crumpled():
    """Rest: intact; a mirror-buckled cap: buckled with one dimple; two caps: two; a far vertex moved onto another:
    crumpled (self-contact); a triangle collapsed: crumpled (Integrity); a uniformly shrunk shell: intact."""
    s = shell_system(1e4, n_vertices=642)
    sc = ShapeCheck(s)
    p = s.x_ref.reshape(-1, 3)
    assert sc.classify(s.x_ref)["verdict"] == "intact"
    one = p.copy()
    m = one[:, 2] > 0.6
    one[m, 2] = 1.2 - one[m, 2]
    r1 = sc.classify(one.ravel())
    assert (r1["verdict"], r1["dimples"], r1["self_contacts"]) == ("buckled", 1, 0) and r1["volume_ratio"] < 0.95
    two = one.copy()
    m = two[:, 2] < -0.6
    two[m, 2] = -1.2 - two[m, 2]
    assert (sc.classify(two.ravel())["verdict"], sc.classify(two.ravel())["dimples"]) == ("buckled", 2)
    touch = p.copy()
    far = int(np.argmin(p @ p[0]))  # the antipode of vertex 0
    touch[far] = touch[0] * 0.999
    r = sc.classify(touch.ravel())
    assert r["verdict"] == "crumpled" and r["self_contacts"] >= 1
    flat = p.copy()
    a, b, c = s.tris[10]
    flat[c] = 0.5 * (flat[a] + flat[b])
    assert sc.classify(flat.ravel())["reason"].startswith("crumpled: a triangle")
    assert sc.classify((0.9 * p).ravel())["verdict"] == "intact"


def test_export_round_trip(tmp_path):
    """A frame written to VTU and PLY reads back (meshio) with the same points and triangles."""
    meshio = pytest.importorskip("meshio")
    from shellbuckle.errors import InputError
    from shellbuckle.simulate.export import FrameWriter, write_frame

    s = shell_system(1e4, n_vertices=42)
    x = s.x_ref * 1.01
    for suffix in (".vtu", ".ply", ".vtk"):
        path = write_frame(tmp_path / f"f{suffix}", x, s.tris)
        m = meshio.read(path)
        assert np.allclose(m.points, x.reshape(-1, 3)) and np.array_equal(m.cells_dict["triangle"], s.tris)
    fw = FrameWriter(str(tmp_path / "run" / "s_{step}.vtu"), s.tris, every=2)

    class St:
        def __init__(self, step):
            self.step, self.x = step, x

    for k in range(5):
        fw(St(10 * k))
    assert [p.rsplit("_", 1)[1] for p in fw.written] == ["0.vtu", "20.vtu", "40.vtu"]
    with pytest.raises(InputError, match=".vtk, .vtu, .ply"):
        FrameWriter(str(tmp_path / "x.obj"), s.tris)
