"""Issue 13 at scale: the fixed-pattern Hessian and its reduced Cholesky, graded meshes, the resolution
check of the saddle, the scene effect activation = ["saddle"], hard cases (docs/notes/hard-cases.md section 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sps

from generated import shell3d as k3
from shellbuckle import scenes as sc
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import records as shell3d_records
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.grading import graded
from shellbuckle.shell3d.mesh import cubesphere, icosphere


def dense_negative_count(H: np.ndarray) -> int:
    """The number of negative eigenvalues of the dense symmetric H by Sylvester's law of inertia: the Bunch-Kaufman
    LDL^T of LAPACK (independent of the sparse Cholesky and ARPACK of the search; 4x faster than eigvalsh), D
    block-diagonal with 1x1 and 2x2 blocks, i.e. symmetric tridiagonal."""
    from scipy.linalg import eigvalsh_tridiagonal, ldl

    _, D, _ = ldl(H)
    return int((eigvalsh_tridiagonal(np.diag(D).copy(), np.diag(D, 1).copy()) < 0).sum())


def _random_state(se, seed=0, amp=2e-3):
    rng = np.random.default_rng(seed)
    return se.x0 * 0.99 + amp * rng.standard_normal(se.x0.size)


@pytest.mark.parametrize("mesh", [icosphere(4), cubesphere(3)], ids=["ico4", "cube3"])
def test_fixed_pattern_hessian_equals_the_coo_assembly(mesh):
    se = ShellEnergy(mesh, 1e3, 0.3, 0.05)
    x = _random_state(se)
    H = se.hessian(x)
    r, c, v = k3.hessian_coo(x, *se._args(), mesh.vt_ptr, mesh.vt_tri, mesh.vt_corner)
    H0 = sps.csr_matrix((v, (r, c)), shape=H.shape)
    assert H.has_sorted_indices
    assert abs(H - H0).max() <= 1e-14 * abs(H0).max()
    assert abs(H - H.T).max() <= 1e-14 * abs(H0).max()
    # a second state reuses the pattern and still agrees
    x2 = _random_state(se, seed=1)
    r, c, v = k3.hessian_coo(x2, *se._args(), mesh.vt_ptr, mesh.vt_tri, mesh.vt_corner)
    assert abs(se.hessian(x2) - sps.csr_matrix((v, (r, c)), shape=H.shape)).max() <= 1e-14 * abs(H0).max()


def test_reduced_hessian_matches_slicing_factorizes_and_flags():
    m = mn.oriented(icosphere(4))
    se = ShellEnergy(m, 1e3, 0.3, 0.5 * critical_pressure(1e3))
    ga = mn.gauge_of(m)
    free = np.setdiff1d(np.arange(se.x0.size), ga.fixed(True))
    x = _random_state(se, amp=1e-4)
    S = se.reduced(free).at(x)
    Href = se.hessian(x)[free][:, free]
    assert abs(S.matrix() - Href).max() == 0.0
    assert np.array_equal(S.diagonal(), Href.diagonal())
    lam = np.linalg.eigvalsh(Href.toarray())
    F = S.cholesky()
    assert (F is not None) == (lam[0] > 0)
    b = np.linspace(-1, 1, free.size)
    shift = 1e-3 * abs(lam).max()
    G = S.cholesky(shift - lam[0])  # H + (shift - lam_min) I is positive definite
    assert G is not None
    A = Href + (shift - lam[0]) * sps.identity(free.size)
    assert np.abs(A @ G.solve(b) - b).max() < 1e-8 * np.abs(b).max()
    assert S.cholesky(-lam[-1] - 1.0) is None  # negative definite: flagged, never a factor
    with pytest.raises(RuntimeError, match="stale"):
        G.solve(b)  # the symbolic analysis was refactorized since
    assert se.reduced(free).rh is S.rh  # one analysis per (mesh, free set), shared by with_pressure copies
    assert se.with_pressure(0.0).reduced(free).rh is S.rh


def test_graded_mesh_is_finer_at_the_south_pole_and_stress_free():
    m = mn.oriented(icosphere(8))
    g = graded(m, 0.5)
    assert np.array_equal(g.triangles, m.triangles)
    ga = mn.gauge_of(g)
    assert np.allclose(g.vertices[ga.south], [0, 0, -1]) and np.allclose(g.vertices[ga.north], [0, 0, 1])
    assert np.allclose(np.linalg.norm(g.vertices, axis=1), 1.0)
    e = g.edges()
    length = np.linalg.norm(g.vertices[e[:, 0]] - g.vertices[e[:, 1]], axis=1)
    zmid = 0.5 * (g.vertices[e[:, 0], 2] + g.vertices[e[:, 1], 2])
    south, north = length[zmid < -0.97].mean(), length[zmid > 0.97].mean()
    assert south / north == pytest.approx(0.5 / 1.5, rel=0.1)  # spacing factors 1 - a and 1 + a
    se = ShellEnergy(g, 1e4, 0.3, 0.0)
    e0, g0 = se.energy_gradient(se.x0)
    assert abs(e0) < 1e-20 and np.abs(g0).max() < 1e-13
    with pytest.raises(ValueError, match="grading a = 1"):
        graded(m, 1.0)


def test_under_resolved_saddle_is_marked_and_refused_by_the_scene():
    """gamma = 1e5 on 162 vertices (0.19 edges per elastic length): the search converges to an index-1
    stationary point whose F_B is 19x the axisymmetric barrier; the record says resolved = False."""
    assert shell3d_records.min_resolved_vertices(1e4) == 3612
    se = ShellEnergy(icosphere(4), 1e5)
    assert shell3d_records.edges_per_elastic_length(se) == pytest.approx(1e5**-0.25 / se.edge_length())
    assert shell3d_records.edges_per_elastic_length(se) < shell3d_records.MIN_EDGES_PER_ELASTIC_LENGTH
    with pytest.raises(sc.SceneError, match="saddle_vertices = 162 is under-resolved.*saddle_vertices >= 10892"):
        sc.Scene.from_dict({"shell": {"gamma": 1e5}, "conditions": {"tbar": 1.0, "p_ratio": 0.5},
                            "effects": {"activation": ["saddle"], "saddle_vertices": 162}, "outputs": ["barrier"]})


def _saddle_scene(outputs, **effects):
    return sc.Scene.from_dict({"shell": {"gamma": 100.0}, "conditions": {"tbar": 1.0, "p_ratio": 0.6},
                               "effects": {"activation": ["saddle"], "saddle_vertices": 362, **effects},
                               "outputs": outputs})


def test_scene_effect_saddle_barrier_is_the_3d_saddle_with_its_cost(monkeypatch):
    s = _saddle_scene(["barrier", "kramers_time"])
    assert sc.Effects().saddle_vertices is None and sc.Effects().saddle_mesh == "ico"  # None: the resolved count
    assert s.saddle_vertices == shell3d_records.min_resolved_vertices(100.0) == 362
    records, original = [], shell3d_records.saddle_barrier

    def recorded(*args, **kw):
        records.append((args, original(*args, **kw)))
        return records[-1][1]

    monkeypatch.setattr(shell3d_records, "saddle_barrier", recorded)
    res = s.run()
    (b,) = res.barriers
    args, ref = records[0]  # the `barrier --method saddle` record: the answer's mesh first, then coarser ones
    assert args == (100.0, s.shell.nu, 0.6, "ico", 6)
    assert ref["is_saddle"] and ref["resolved"] and ref["n_vertices"] == 362
    assert b.F_B_over_YR0sq == pytest.approx(ref["F_B_over_YR2"], rel=1e-9)
    assert b.F_B_over_kT == pytest.approx(ref["F_B_over_YR2"] * 100.0**1.5 / 1.0, rel=1e-12)
    assert "362 vertices" in b.note and "dimple" in b.note
    assert res.cost.saddle_barriers == len(records) and res.cost.saddle_seconds > 0
    assert f"{len(records)} saddle searches" in sc.format_table(res)
    with pytest.raises(sc.SceneError, match=r"effects.saddle_vertices = 30 outside the allowed range"):
        _saddle_scene(["barrier"], saddle_vertices=30)
    with pytest.raises(sc.SceneError, match=r"effects.saddle_mesh = 'hex'"):
        _saddle_scene(["barrier"], saddle_mesh="hex")


def test_scene_effect_saddle_pc_solves_the_activation_condition(monkeypatch):
    """The p_c path with a stand-in barrier (the real one costs ~10 saddle searches): the root satisfies
    F_B(p_c)/kT = ln(t_exp/tau), and every evaluation is counted as a saddle search."""
    calls = []

    def fake(scene, x, cost):
        cost.saddle_barriers += 1
        calls.append(x)
        return {"F_B_over_YR2": 0.02 * (1.0 - x) ** 1.5}

    monkeypatch.setattr(sc.records, "_saddle_barrier_over_YR0sq", fake)
    res = _saddle_scene(["pc"]).run()
    (e,) = res.critical_pressures
    assert e.criterion == "activation-saddle"
    assert 0.02 * (1 - e.pc_ratio) ** 1.5 * 100.0**1.5 == pytest.approx(1.0, abs=2e-3)
    assert res.cost.saddle_barriers == len(calls) >= 3


def _axisym_saddle_case(g, pr, n):
    """(axisymmetric barrier, energy, gauge, compressed sphere, wrapped axisymmetric start) on ico n."""
    from shellbuckle.barrier.axisym import barrier
    from shellbuckle.shell3d import saddle as sd

    ax = barrier(g, 0.3, pr)
    m = mn.oriented(icosphere(n))
    se = ShellEnergy(m, g, 0.3, pr * critical_pressure(g))
    ga = mn.gauge_of(m)
    x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    return ax, se, ga, mn.compressed_sphere(se, ga), x0


def test_hard_case_saddle_near_the_critical_pressure_passes_an_independent_index_check():
    """p/p_c = 0.97 at gamma = 300 on 362 vertices: the dimple is shallow and its unstable eigenvalue small;
    the accepted saddle has exactly one negative eigenvalue in a dense decomposition and no gradient.
    (From the coarse axisymmetric start, n_nodes=100 and refine=False, the same search runs into the collapsed
    shell: not converged, 4 negative eigenvalues; so does the trust region, whose steps are at the cap there;
    docs/notes/hard-cases.md section 9.)  From this start the trust region finds the same saddle."""
    from shellbuckle.shell3d import saddle as sd

    g, pr = 300.0, 0.97
    ax, se, ga, sph, x0 = _axisym_saddle_case(g, pr, 6)
    r = sd.newton_stationary(se, x0, ga, maxit=30)
    free = np.setdiff1d(np.arange(r.x.size), ga.fixed(False))
    lam = np.linalg.eigvalsh(se.hessian(r.x)[free][:, free].toarray())
    assert r.is_saddle == (r.converged and (lam < 0).sum() == 1)
    assert r.is_saddle and r.gnorm < 1e-10 / g
    assert lam[0] == pytest.approx(r.eigenvalues[0], rel=1e-6)
    assert 0 < r.energy - sph.energy < ax.F_B_over_YR2
    assert math.isfinite(r.energy)
    t = sd.newton_stationary(se, x0, ga, maxit=30, trust=True)
    assert t.is_saddle and abs(t.energy - r.energy) < 1e-10 * (r.energy - sph.energy)  # the trust region: same saddle


def test_bench_old_and_new_paths_take_the_same_steps_to_the_same_minimum():
    from shellbuckle.bench import shell3d as bench

    r = bench.constrained_case(mn.oriented(icosphere(4)), gamma=1e3, p_ratio=0.5, zeta=0.02)
    assert r["converged"] and r["second_order"]
    assert r["old_iterations"] >= r["newton_iterations"]  # chord steps save Newton iterations
    assert r["energy_difference"] <= 1e-11 * r["F_zeta"]  # rounding of the total enthalpy (~1e-3), not of F
    assert r["F_zeta"] > 0


def test_saddle_by_pressure_continuation_starts_from_the_given_state():
    """saddle_barrier(start=x): the saddle of a nearby pressure as the start (research/shell3d_saddle_continuation.py).
    The continued saddle is an index-1 saddle whose F_B lies below the lower pressure's (the barrier falls
    with p), it says how it was started, and a start of the wrong size is refused."""
    from shellbuckle.shell3d.records import saddle_barrier

    a = saddle_barrier(300.0, 0.3, 0.6, "ico", 6, keep_state=True)
    b = saddle_barrier(300.0, 0.3, 0.7, "ico", 6, start=a["x"])
    assert a["is_saddle"] and b["is_saddle"] and b["n_negative"] == 1
    assert a["start"] == "axisymmetric" and b["start"] == "continuation" and "x" not in b
    assert 0 < b["F_B_over_YR2"] < a["F_B_over_YR2"]
    with pytest.raises(ValueError, match="coordinates"):
        saddle_barrier(300.0, 0.3, 0.7, "ico", 6, start=a["x"][:-3])


def test_saddle_searches_near_p_c_are_accepted_only_at_a_dense_checked_index_1_saddle():
    """gamma = 1e4, p/p_c = 0.95 on 1002 vertices (0.83 edges per elastic length: a test of the search, not of
    the barrier).  Where the plain and the trust-region searches go from the axisymmetric start is chaotic and
    machine-dependent (issue 20 item 7): the test that stood here asserted that the plain search jumps at the cap
    near the saddle and the trust region converges.  On an AMD EPYC the wrapped start already has three negative
    eigenvalues (-7.09e-4, -6.46e-4, -1.8e-5), the trust region never switches on (lambda_2 < -0.01 |lambda_1|)
    and both searches end with 4 negative eigenvalues from each of the 60 symmetry-equivalent pole vertices
    (plain: final F from -1.8e-6 to +4.1e-8, largest step 0.03-0.08 edges; docs/notes/hard-cases.md).  What holds on any
    machine: a result is accepted (is_saddle) exactly when it converged and an independent dense decomposition
    finds one negative eigenvalue, and an accepted one has F_B > 0.  What differed between the machines was the
    start: which pole of the axisymmetric barrier shape snaps is decided by rounding (BLAS kernels differ), and
    from the start with the dimple at S the search collapses (both searches, all 60 pole choices), from the one
    with the dimple at N the trust region converges.  The start now has its dimple at N everywhere
    (saddle.dimple_at_north), and from it the trust region ends at an index-1 saddle.  (That it ends within the
    stated error of the axisymmetric barrier is tested on a resolved sequence: tests/test_shell3d_contract.py.)"""
    from shellbuckle.shell3d import saddle as sd

    g, pr = 1e4, 0.95
    ax, se, ga, sph, x0 = _axisym_saddle_case(g, pr, 10)
    free = np.setdiff1d(np.arange(x0.size), ga.fixed(False))
    results = {}
    for trust, maxit in ((False, 15), (True, 25)):
        r = sd.newton_stationary(se, x0, ga, maxit=maxit, trust=trust)
        neg = dense_negative_count(se.hessian(r.x)[free][:, free].toarray())
        assert not r.converged or r.gnorm < 1e-10 / g
        assert r.is_saddle == (r.converged and neg == 1)
        assert r.n_negative == min(neg, len(r.eigenvalues))  # the sparse index is the dense one
        if r.is_saddle:
            assert r.energy - sph.energy > 0
        results[trust] = r
    # with the start's dimple at N on every machine (saddle.dimple_at_north) the trust region reaches the saddle:
    # an index-1 saddle below the axisymmetric barrier (7 shallow dimples here: the mesh is too coarse)
    r = results[True]
    assert r.is_saddle and 0 < r.energy - sph.energy < ax.F_B_over_YR2
