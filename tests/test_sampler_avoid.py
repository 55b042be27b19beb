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


# ----------------------------------------------------------------------------- the Verlet list


def _brute(x, ptr, idx, r):
    """The non-excluded pairs (i < j) closer than r, by the O(N^2) loop of all pairs."""
    p = x.reshape(-1, 3)
    d2 = np.sum((p[:, None, :] - p[None, :, :]) ** 2, axis=2)
    out = set()
    for i, j in zip(*np.nonzero(np.triu(d2 < r * r, 1))):
        if j not in idx[ptr[i]:ptr[i + 1]]:
            out.add((int(i), int(j)))
    return out


def _brute_eg(x, pairs, rc, eps):
    """Energy and gradient of the pairs by pair_eg, one pair at a time."""
    g = np.zeros_like(x)
    e = 0.0
    for i, j in sorted(pairs):
        o = _s.pair_eg(*(x[3 * i:3 * i + 3] - x[3 * j:3 * j + 3]), rc * rc, eps)
        e += o[0]
        g[3 * i:3 * i + 3] += o[1:4]
        g[3 * j:3 * j + 3] -= o[1:4]
    return e, g


def _listed(nb_ptr, nb_idx):
    return {(i, int(nb_idx[s])) for i in range(nb_ptr.size - 1) for s in range(nb_ptr[i], nb_ptr[i + 1])}


def _close(a, b, rel=1e-13):
    return abs(a - b) <= rel * abs(b)


def test_verlet_list_equals_cell_list_and_brute_force(sy):
    """A crushed, noisy shell (many pairs inside r_c): the first call builds the list, which holds exactly the
    pairs within r_c + skin; moves below skin/2 keep it (no rebuild) and it still holds every pair inside r_c;
    two vertices moved towards each other by more than skin/2 come inside r_c from outside the list, which forces
    a rebuild; restoring x (a rejected GHMC proposal) is checked like any move.  At each state energy, gradient and
    the count equal the cell list's and the O(N^2) loop's (to summation order)."""
    ptr, idx = forces.neighbours(sy.tris, sy.n_vertices)
    rc, eps = 0.25, 1.0
    skin = 0.3 * rc
    nv = sy.n_vertices
    vref, nb_ptr, nb_idx, counts = np.full(3 * nv, np.inf), np.zeros(nv + 1, np.int64), np.zeros(32 * nv, np.int64), \
        np.zeros(3, np.int64)
    rng = np.random.default_rng(4)
    x0 = (sy.x_ref.reshape(-1, 3) * np.array([1.0, 1.0, 0.15])).ravel() + 0.02 * rng.standard_normal(sy.x_ref.size)

    def check(x, builds):
        g_v, g_c = rng.standard_normal(x.size), np.zeros(x.size)
        g_v0 = g_v.copy()
        e_v, n_v = _s.excluded_volume_verlet(x, g_v, ptr, idx, rc, eps, skin, vref, nb_ptr, nb_idx, counts)
        e_c, n_c = _s.excluded_volume(x, g_c, ptr, idx, rc, eps)
        inside = _brute(x, ptr, idx, rc)
        e_b, g_b = _brute_eg(x, inside, rc, eps)
        assert counts[_s.VERLET_BUILDS] == builds and counts[_s.VERLET_OVERFLOWS] == 0
        assert n_v == n_c == len(inside) > 50
        assert _close(e_v, e_c) and _close(e_v, e_b)
        scale = np.abs(g_c).max()
        assert np.abs((g_v - g_v0) - g_c).max() <= 1e-13 * scale and np.abs(g_b - g_c).max() <= 1e-13 * scale
        assert inside <= _listed(nb_ptr, nb_idx)
        return n_v

    check(x0, 1)
    assert _listed(nb_ptr, nb_idx) == _brute(x0, ptr, idx, rc + skin)
    d = rng.standard_normal((nv, 3))
    x1 = x0 + (0.49 * skin * d / np.linalg.norm(d, axis=1)[:, None]).ravel()  # every vertex moved 0.49 skin
    check(x1, 1)
    p = x1.reshape(-1, 3)
    dist = np.linalg.norm(p[:, None] - p[None], axis=2)
    listed = _listed(nb_ptr, nb_idx)
    far = [(i, j) for i, j in zip(*np.nonzero((dist > rc + 0.05 * skin) & (dist < rc + 0.9 * skin))) if i < j
           and (i, j) not in listed and j not in idx[ptr[i]:ptr[i + 1]]]
    assert far  # a pair now near r_c that the list does not hold
    i, j = far[0]
    u = (p[j] - p[i]) / dist[i, j]
    x2 = x1.copy()
    x2[3 * i:3 * i + 3] += 0.5 * (dist[i, j] - 0.9 * rc) * u  # inside r_c: rebuilt
    x2[3 * j:3 * j + 3] -= 0.5 * (dist[i, j] - 0.9 * rc) * u
    n2 = check(x2, 2)
    assert (min(i, j), max(i, j)) in _listed(nb_ptr, nb_idx) and n2 >= 1
    check(x0, 3)  # restored: every vertex 0.49 skin from the last build's reference, i and j further: rebuilt
    check(x0 + 1e-3 * skin, 3)
    for x, y in ((x1, x0), (x2, 0.5 * (x1 + x2))):  # a function of x alone: a list built at y (valid at x) gives
        fresh = (np.full(3 * nv, np.inf), np.zeros(nv + 1, np.int64), np.zeros(32 * nv, np.int64),  # a fresh one's
                 np.zeros(3, np.int64))
        g_old, g_new = np.zeros(x.size), np.zeros(x.size)
        _s.verlet_build(y, ptr, idx, rc + skin, vref, nb_ptr, nb_idx)
        assert not _s.verlet_stale(x, vref, skin)
        out_old = _s.excluded_volume_verlet(x, g_old, ptr, idx, rc, eps, skin, vref, nb_ptr, nb_idx, counts)
        out_new = _s.excluded_volume_verlet(x, g_new, ptr, idx, rc, eps, skin, *fresh)
        assert out_old == out_new and np.array_equal(g_old, g_new) and fresh[3][_s.VERLET_BUILDS] == 1


def test_verlet_kernels_equal_cells_and_overflow_falls_back(sy):
    """The force kernels with the list (the default) equal those on the cell lists at every call of a GHMC-style
    sequence (proposal, rejection, restore); a list too short for its pairs runs that call on the cell list."""
    from shellbuckle.errors import InputError

    assert sy.info["self_avoid"]["neighbour"] == "verlet"
    rng = np.random.default_rng(5)
    x0 = sy.x_ref * 0.97 + 0.03 * rng.standard_normal(sy.x_ref.size)
    for kernel in ("fast", "simd"):
        v = shell_system(1e3, n_vertices=162, kernel=kernel, self_avoid=1.0)
        c = forces.with_neighbour(v, "cells")
        for x in (x0, x0 + 0.3 * rng.standard_normal(x0.size), x0, x0 + 1e-4):
            gv, gc = np.zeros_like(x), np.zeros_like(x)
            ev, ec = v.force(x, gv, 0.01, v.params), c.force(x, gc, 0.01, c.params)
            assert _close(ev, ec) and np.abs(gv - gc).max() <= 1e-13 * np.abs(gc).max()
        assert forces.verlet_counts(v.params)["builds"] == 3 and forces.verlet_counts(c.params)["calls"] == 0
    ptr, idx = forces.neighbours(sy.tris, sy.n_vertices)
    counts = np.zeros(3, np.int64)
    x = (sy.x_ref.reshape(-1, 3) * np.array([1.0, 1.0, 0.15])).ravel()
    g1, g2 = np.zeros_like(x), np.zeros_like(x)
    out = _s.excluded_volume_verlet(x, g1, ptr, idx, 0.25, 1.0, 0.05, np.full(x.size, np.inf),
                                    np.zeros(sy.n_vertices + 1, np.int64), np.zeros(4, np.int64), counts)
    assert out == _s.excluded_volume(x, g2, ptr, idx, 0.25, 1.0) and np.array_equal(g1, g2) and out[1] > 4
    assert list(counts) == [1, 1, 1]
    with pytest.raises(InputError, match="neighbour"):
        forces.with_neighbour(sy, "kdtree")
