"""Issue 23: the direct solver of the saddle search, meshes graded towards the dimple, the default mesh, export."""

from __future__ import annotations

import numpy as np
import pytest

from shellbuckle.barrier.axisym import barrier as axisym_barrier
from shellbuckle.shell3d import records as rc
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d.energy import ShellEnergy
from shellbuckle.shell3d.grading import graded, pole_spacing_factor
from shellbuckle.shell3d.linalg import lowest_eigenpairs, pardiso_available
from shellbuckle.shell3d.mesh import icosphere
from shellbuckle.shell3d.minimize import oriented

needs_pardiso = pytest.mark.skipif(not pardiso_available(), reason="the direct solver needs PARDISO (pypardiso)")


def _start(gamma, p, n, grading=0.0):
    ax = axisym_barrier(gamma, 0.3, p)
    se, ga, sph = rc._setup(gamma, 0.3, p, "ico", n, grading=grading)
    x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    return ax, se, ga, sph, x0


@needs_pardiso
def test_woodbury_complement_step_is_the_dense_projected_solve():
    """The direct step solves P (H - s I) P d = -P g (+ alpha on v1) exactly: against a dense solve of the same
    system, at an indefinite H (the axisymmetric start), for an eigenvector v1 and for a unit vector that is not one
    (the rank-2 update is exact for any v1), at shift 0 and at a negative shift."""
    _, se, ga, _, x = _start(100.0, 0.6, 4)
    free = np.setdiff1d(np.arange(x.size), ga.fixed(False))
    S = se.reduced(free).at(x)
    H = S.matrix()
    vals, vecs, _ = lowest_eigenpairs(H, 2, system=S)
    assert vals[0] < 0
    g = se.gradient(x)[free]
    Hd = H.toarray()
    m = Hd.shape[0]
    rng = np.random.default_rng(3)
    w = vecs[:, 0] + 0.1 * rng.standard_normal(m) / np.sqrt(m)
    for v1 in (vecs[:, 0], w / np.linalg.norm(w)):
        for shift in (0.0, 1.5 * vals[1] if vals[1] < 0 else -0.3 * abs(vals[0])):
            alpha = abs(vals[0]) + abs(vals[1])
            d = sd._woodbury_step(S.ldl(-shift), H, v1, shift, alpha, g)
            P = np.eye(m) - np.outer(v1, v1)
            A = P @ (Hd - shift * np.eye(m)) @ P + alpha * np.outer(v1, v1)
            ref = np.linalg.solve(A, -(P @ g))
            assert np.abs(d - ref).max() <= 1e-9 * np.abs(ref).max()


@needs_pardiso
def test_direct_and_cg_searches_reach_the_same_index_1_saddle():
    """Both solvers from one start: the same saddle (F_B to 1e-9 relative), both index 1 by the dense check."""
    _, se, ga, sph, x0 = _start(100.0, 0.6, 6)
    out = {s: sd.newton_stationary(se, x0, ga, maxit=40, solver=s) for s in sd.SOLVERS}
    F = {s: r.energy - sph.energy for s, r in out.items()}
    assert all(r.is_saddle for r in out.values())
    assert F["direct"] == pytest.approx(F["cg"], rel=1e-9)
    assert np.abs(out["direct"].x - out["cg"].x).max() < 1e-6
    with pytest.raises(ValueError, match="solver = 'lu'"):
        sd.newton_stationary(se, x0, ga, maxit=1, solver="lu")


def test_grading_towards_north_refines_the_north_pole():
    """a < 0: the edges at N shrink by 1 + a (at S they grow by 1 - a), the rest state stays stress-free."""
    m = oriented(icosphere(8))
    for a in (-0.5, 0.5):
        g = graded(m, a)
        v = g.vertices
        e = g.edges()
        length = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
        n_pole = np.any(v[e][:, :, 2] > 1 - 1e-12, axis=1)
        s_pole = np.any(v[e][:, :, 2] < -1 + 1e-12, axis=1)
        e0 = m.edges()
        l0 = np.linalg.norm(m.vertices[e0[:, 0]] - m.vertices[e0[:, 1]], axis=1)
        ratio_n = length[n_pole].mean() / l0[n_pole].mean()
        ratio_s = length[s_pole].mean() / l0[s_pole].mean()
        assert ratio_n == pytest.approx(1 + a, rel=0.02) and ratio_s == pytest.approx(1 - a, rel=0.02)
        assert pole_spacing_factor(a) == pytest.approx(1 - abs(a))
        se = ShellEnergy(g, 1e4, 0.3, 0.0)
        e0_, g0 = se.energy_gradient(se.x0)
        assert abs(e0_) < 1e-20 and np.abs(g0).max() < 1e-13
    with pytest.raises(ValueError, match="grading a = -1"):
        graded(m, -1.0)


def test_default_mesh_is_the_smallest_graded_mesh_with_the_pole_resolution():
    """At gamma >= GRADED_FROM the default is graded with >= DEFAULT_POLE_EDGES at N, and one frequency less has
    fewer; below it the uniform resolved mesh as before (records that name their mesh are unchanged)."""
    for gamma in (1e5, 1e6):
        n, a = rc.default_mesh(gamma)
        assert a == rc.DEFAULT_GRADING < 0

        def edges(f, gamma=gamma, a=a):
            return rc.edges_per_elastic_length(ShellEnergy(graded(oriented(icosphere(f)), a), gamma))

        assert edges(n) >= rc.DEFAULT_POLE_EDGES > edges(n - 1)
    assert rc.default_mesh(1e5) == (24, -0.7)  # the mesh of the measured default (docs/notes/shapes/)
    for gamma, method in ((300.0, "saddle"), (1e4, "saddle"), (1e5, "mesh")):
        n, a = rc.default_mesh(gamma, method=method)
        assert a == 0.0 and 10 * n * n + 2 == rc.default_vertices(gamma)


@needs_pardiso
def test_graded_saddle_at_gamma_1e5_sits_at_the_fine_pole_and_converges_at_second_order_in_its_spacing():
    """gamma 1e5, p/p_c 0.6 on ico n = 9 and 12 graded towards N (a = DEFAULT_GRADING): index-1 saddles with one
    dimple at N (it does not slide to the coarse side), and the deficit against the axisymmetric barrier falls with
    the spacing at N at second order (observed order from the two meshes and the reference within 2 +- 0.3).  (The
    uniform meshes of these vertex counts collapse at this gamma: docs/notes/shapes/accuracy.md.)"""
    ax = axisym_barrier(1e5, 0.3, 0.6)
    a = rc.DEFAULT_GRADING
    r = {n: rc.saddle_barrier(1e5, 0.3, 0.6, "ico", n, axisym=ax, grading=a, maxit=40) for n in (9, 12)}
    for x in r.values():
        assert x["is_saddle"] and x["n_dimples"] == 1 and x["dimple_polar_angle"] < 0.05
        assert 0 < x["F_B_over_YR2"] < ax.F_B_over_YR2
    d = {n: 1 - x["ratio_to_axisym"] for n, x in r.items()}
    h = {n: 1 / x["edges_per_elastic_length"] for n, x in r.items()}
    order = np.log(d[9] / d[12]) / np.log(h[9] / h[12])
    assert abs(order - 2.0) < 0.3


def test_export_round_trip_vtk_and_ply(tmp_path):
    """A state written as VTK and PLY reads back with the same points and triangles; the depth is point data."""
    pytest.importorskip("meshio")
    from shellbuckle.shell3d import export

    m = oriented(icosphere(4))
    rng = np.random.default_rng(0)
    x = (m.vertices * (1 + 0.01 * rng.standard_normal((m.n_vertices, 1)))).ravel()
    for suffix in (".vtk", ".ply", ".vtu"):
        p = export.write_state(str(tmp_path / f"s{suffix}"), m, x)
        P, T = export.read_points(p)
        assert np.allclose(P, x.reshape(-1, 3), rtol=0, atol=1e-6 if suffix == ".ply" else 1e-14)
        assert np.array_equal(T, m.triangles)
    import meshio

    d = meshio.read(str(tmp_path / "s.vtk")).point_data
    assert set(d) >= {"depth", "displacement"}
    with pytest.raises(ValueError, match="vertices"):
        export.write_state(str(tmp_path / "bad.vtk"), m, x[:-3])


def test_export_path_errors_name_the_input():
    pytest.importorskip("meshio")
    from shellbuckle.errors import InputError
    from shellbuckle.shell3d.export import check_path

    with pytest.raises(InputError, match=r"--export = 'shape.xyz'.*allowed: .*\.vtk"):
        check_path("shape.xyz", "--export")


def test_export_from_the_commands(tmp_path, capsys):
    """`barrier --method saddle --export` writes the answer's saddle and `shapes --export` the forward state of largest
    F (and the last one); the files hold the mesh's vertices; an unknown suffix is refused before any run (exit 2)."""
    pytest.importorskip("meshio")
    from shellbuckle.cli import main
    from shellbuckle.shell3d.export import read_points

    p = tmp_path / "saddle.vtk"
    code = main(["barrier", "--gamma", "100", "--p-ratio", "0.6", "--method", "saddle", "--vertices", "362",
                 "--export", str(p)])
    assert code in (0, 5) and p.exists()
    P, T = read_points(str(p))
    assert P.shape == (362, 3) and T.shape == (720, 3)
    q = tmp_path / "shape.ply"
    assert main(["shapes", "--gamma", "100", "--p-ratio", "0.6", "--vertices", "162", "--steps", "3", "--no-reverse",
                 "--export", str(q)]) == 0
    assert q.exists() and (tmp_path / "shape_last.ply").exists()
    assert read_points(str(q))[0].shape == (162, 3)
    assert main(["barrier", "--gamma", "100", "--p-ratio", "0.6", "--method", "saddle", "--export", "x.xyz"]) == 2
    assert main(["barrier", "--gamma", "100", "--p-ratio", "0.6", "--export", "x.vtk"]) == 2  # axisym: no shape
    capsys.readouterr()
