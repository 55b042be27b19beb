"""Constraints and paths of the triangulated shell (issue 13): the Delta R^2 variance constraint,
its constrained Newton with the tangent-space second-order check, the string method with a climbing
image refined to the saddle, and the constrained barriers as upper bounds of the saddle."""

import numpy as np
import pytest

from shellbuckle.shell3d import constraints as cs
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import neb, shapes
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.mesh import icosphere


def _tangent_eigenvalues(W: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Eigenvalues of W restricted to {d: a.d = 0} (dense, independent of the Haynsworth count)."""
    Q, _ = np.linalg.qr(np.column_stack([a, np.eye(a.size)[:, : a.size - 1]]))
    Z = Q[:, 1:]
    return np.linalg.eigvalsh(Z.T @ W @ Z)


def _lagrangian_hessian(se, x, free, lam):
    Ch = cs.variance_hessian(x)
    return se.hessian(x)[free][:, free].toarray() + lam * Ch.dense()[np.ix_(free, free)]


@pytest.fixture(scope="module")
def case():
    """gamma = 100, p/p_c = 0.6 on a 162-vertex mesh (as the saddle test of test_shell3d.py): the sphere,
    the wrapped axisymmetric barrier shape and the Delta R^2-constrained branch through the barrier."""
    from shellbuckle.barrier.axisym import barrier

    g, pr = 100.0, 0.6
    ax = barrier(g, 0.3, pr, n_nodes=100, refine=False)
    m = mn.oriented(icosphere(4))
    se = ShellEnergy(m, g, 0.3, pr * critical_pressure(g))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    # the dimple at S, the pole the constraint tests were written with (the start's pole used to be decided by
    # rounding: saddle.dimple_at_north)
    xa = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier), dimple="south")
    vB = cs.variance(xa)
    pts = shapes.variance_curve(se, ga, sph, vB * np.array([0.25, 0.5, 0.75, 1.0, 1.25]),
                                x_start=sph.x + 0.25 * (xa - sph.x))
    return se, ga, sph, xa, pts


def test_variance_derivatives_match_finite_differences():
    m = icosphere(2)
    x = m.x() + 0.02 * np.random.default_rng(3).standard_normal(3 * m.n_vertices)
    h = 1e-6
    E = np.eye(x.size)
    fd = np.array([(cs.variance(x + h * e) - cs.variance(x - h * e)) / (2 * h) for e in E])
    g = cs.variance_gradient(x)
    assert np.abs(fd - g).max() < 1e-8 * np.abs(g).max()
    fdH = np.array([(cs.variance_gradient(x + h * e) - cs.variance_gradient(x - h * e)) / (2 * h) for e in E])
    Hd = cs.variance_hessian(x).dense()
    assert np.abs(fdH - Hd).max() < 1e-7 * np.abs(Hd).max()
    v = np.random.default_rng(4).standard_normal(x.size)
    assert np.allclose(cs.variance_hessian(x).matvec(v), Hd @ v, rtol=1e-12, atol=1e-14)
    # Delta R^2 is invariant under rigid motions and vanishes on the rest sphere (all |x_i| = 1)
    assert cs.variance(m.x()) < 1e-25
    assert cs.variance((x.reshape(-1, 3) + [0.3, -0.1, 2.0]).ravel()) == pytest.approx(cs.variance(x), rel=1e-12)


@pytest.mark.parametrize("lam", [0.0, 2.0, -0.3])
def test_tangent_inertia_count_matches_dense(case, lam):
    se, ga, sph, xa, _ = case
    x = sph.x + 0.7 * (xa - sph.x)
    free = np.setdiff1d(np.arange(x.size), ga.fixed(False))
    Ch = cs.variance_hessian(x)
    K = se.hessian(x)[free][:, free] + lam * Ch.D[free][:, free]
    a = cs.variance_gradient(x)[free]
    count = cs.tangent_negative_count(K, cs._SparseSolve(K), Ch.U[free], lam * Ch.S, a)
    dense = int((_tangent_eigenvalues(_lagrangian_hessian(se, x, free, lam), a) < 0).sum())
    assert count == dense


needs_pardiso = pytest.mark.skipif(not cs.pardiso_available(), reason="pypardiso (MKL PARDISO) not installed")


@needs_pardiso
@pytest.mark.parametrize("lam", [0.0, -0.3, -3.0])
def test_pardiso_ldl_inertia_and_solve_match_dense(case, lam):
    """The LDL^T of K = H + lambda D on the reduced Hessian's pattern: K's values, its inertia (Sylvester)
    and its solve against dense linear algebra, for three indefinite K."""
    se, ga, sph, xa, _ = case
    x = sph.x + 0.7 * (xa - sph.x)
    free = np.setdiff1d(np.arange(x.size), ga.fixed(False))
    Ch = cs.variance_hessian(x)
    Kd = (se.hessian(x)[free][:, free] + lam * Ch.D[free][:, free]).toarray()
    ks = cs._KSystem(se, free, "pardiso").at(x, lam, Ch)
    assert np.abs(ks.matrix().toarray() - Kd).max() <= 1e-14 * np.abs(Kd).max()
    F = ks.factor()
    ev = np.linalg.eigvalsh(Kd)
    assert F.n_negative == int((ev < 0).sum()) and F.n_positive == int((ev > 0).sum())
    assert F.n_negative >= 1  # 0.7 of the way to the barrier shape K is indefinite: the case SuperLU served
    b = np.random.default_rng(5).standard_normal((free.size, 3))
    X = F.solve(b, refine=0)
    assert F.backward_error(b, X) < 1e-14  # backward stable without refinement (refinement is the exception)
    assert np.abs(X - np.linalg.solve(Kd, b)).max() <= 1e-9 * np.abs(np.linalg.solve(Kd, b)).max()
    F2 = ks.factor(mu=1.0)  # a new factorization makes the old one stale: never a silently wrong solve
    with pytest.raises(RuntimeError, match="stale"):
        F.solve(b)
    assert F2.n_negative == int((ev + 1.0 < 0).sum())


@needs_pardiso
def test_tangent_lowest_eigenpair_matches_dense(case):
    """The lowest tangent eigenpair (used to leave a constrained saddle) against a dense projection."""
    se, ga, sph, xa, _ = case
    x = sph.x + 0.7 * (xa - sph.x)
    free = np.setdiff1d(np.arange(x.size), ga.fixed(False))
    lam = -0.3
    Ch = cs.variance_hessian(x)
    a = cs.variance_gradient(x)[free]
    ev = _tangent_eigenvalues(_lagrangian_hessian(se, x, free, lam), a)
    assert ev[0] < 0
    ks = cs._KSystem(se, free, "pardiso").at(x, lam, Ch)
    lmin, e = cs.tangent_lowest(ks, Ch.U[free], lam * Ch.S, a, ev[0] - 0.5 * (ev[1] - ev[0]), tol=1e-12)
    assert lmin == pytest.approx(ev[0], rel=1e-8)
    W = _lagrangian_hessian(se, x, free, lam)
    P = np.eye(free.size) - np.outer(a, a) / (a @ a)
    assert abs(a @ e) < 1e-12 * np.abs(a).max() * np.abs(e).sum()
    assert np.abs(P @ W @ e - lmin * e).max() < 1e-6 * abs(lmin) * np.abs(e).max()


@needs_pardiso
def test_backends_give_the_same_constrained_minima(case):
    """PARDISO's LDL^T (default) and the earlier CHOLMOD/SuperLU path: the same states to rounding."""
    se, ga, sph, xa, pts = case
    for p in pts[2:4]:
        a = cs.constrained_newton(se, pts[1].x, ga.fixed(False), p.dR2, backend="pardiso")
        b = cs.constrained_newton(se, pts[1].x, ga.fixed(False), p.dR2, backend="superlu")
        assert a.converged and a.second_order and b.converged and b.second_order
        assert np.abs(a.x - b.x).max() < 1e-10 and a.energy == pytest.approx(b.energy, rel=1e-12)
    with pytest.raises(ValueError, match="backend = 'lu'"):
        cs.constrained_newton(se, pts[1].x, ga.fixed(False), pts[2].dR2, backend="lu")


def test_variance_constrained_minimum_holds_constraint_and_is_a_tangent_minimum(case):
    se, ga, sph, _, pts = case
    free = np.setdiff1d(np.arange(sph.x.size), ga.fixed(False))
    for p in pts:
        assert p.converged and p.second_order
        assert abs(cs.variance(p.x) - p.dR2) <= 1e-10 * p.dR2
        g, a = se.gradient(p.x)[free], cs.variance_gradient(p.x)[free]
        assert np.abs(g + p.multiplier * a).max() < 1e-10  # KKT: grad E + lambda grad C = 0
        ev = _tangent_eigenvalues(_lagrangian_hessian(se, p.x, free, p.multiplier), a)
        assert ev[0] > 0  # independent dense second-order check
    targets = [p.dR2 for p in pts]
    assert targets == sorted(targets)
    # the branch rises, then falls: lambda = -dF/dDelta R^2 changes sign once
    lam = [p.multiplier for p in pts]
    assert lam[0] < 0 < lam[-1]


def test_both_constraints_hold_and_failure_is_flagged(case):
    se, ga, sph, xa, pts = case
    zN0 = sph.x[3 * ga.north + 2]
    xz = mn.constrained_minimum(se, ga, sph.x + 0.5 * (xa - sph.x), zN0 - 0.4).x
    v0 = cs.variance(xz)
    r = cs.constrained_newton(se, xz, ga.fixed(True), 1.1 * v0)
    assert r.converged and r.second_order and r.n_negative_tangent == 0
    assert r.x[3 * ga.north + 2] == zN0 - 0.4
    assert abs(cs.variance(r.x) - 1.1 * v0) <= 1e-10 * v0
    free = np.setdiff1d(np.arange(r.x.size), ga.fixed(True))
    ev = _tangent_eigenvalues(_lagrangian_hessian(se, r.x, free, r.multiplier), cs.variance_gradient(r.x)[free])
    assert ev[0] > 0
    # the z-only minimum is the minimum of the both-constrained curve: moving Delta R^2 away costs energy
    z_only = se.energy(xz)
    assert r.energy > z_only
    # far behind the barrier on this coarse mesh there is no nearby constrained minimum: flagged, not accepted
    bad = cs.constrained_newton(se, pts[-1].x, ga.fixed(False), 2.0 * pts[-1].dR2, maxit=3)
    assert not (bad.converged and bad.second_order)


def test_string_climbing_image_refines_to_the_saddle_and_constrained_maxima_are_upper_bounds(case):
    se, ga, sph, xa, pts = case
    ref = sd.newton_stationary(se, xa, ga, maxit=40)  # the existing saddle search from the axisymmetric start
    assert ref.is_saddle
    F_saddle = ref.energy - sph.energy
    path = neb.path_through([sph.x] + [p.x for p in pts])
    s = neb.string_method(se, path[0], path[-1], ga, path0=path)
    assert abs(s.barrier - F_saddle) < 0.01 * F_saddle
    r = neb.refine_climbing_image(se, s, ga)
    assert r.is_saddle and r.n_negative == 1
    assert r.energy - sph.energy == pytest.approx(F_saddle, rel=1e-9)
    free = np.setdiff1d(np.arange(r.x.size), ga.fixed(False))
    assert (np.linalg.eigvalsh(se.hessian(r.x)[free][:, free].toarray()) < 0).sum() == 1
    # the maximum of the Delta R^2-constrained curve bounds the saddle from above
    top = shapes.curve_maximum(se, ga, sph, pts)
    assert top is not None and top.converged and top.second_order
    assert abs(top.multiplier) < 1e-6 * max(abs(p.multiplier) for p in pts)
    assert top.F >= F_saddle * (1 - 1e-9)


def test_shapes_command_with_both_constraints(tmp_path):
    """`shapes --constraint both`: the z-only minimum (the green dot of Fig. Shapes) is the lowest point
    of its fixed-z curve, and every row holds both constraints as a minimum on the tangent space."""
    import csv

    from shellbuckle.cli import main

    out = tmp_path / "both.csv"
    assert main(["shapes", "--gamma", "100", "--p-ratio", "0.6", "--vertices", "162", "--steps", "2",
                 "--constraint", "both", "--zeta", "0.4", "--csv", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["direction"] for r in rows] == ["z_only", "down", "up"]
    assert all(r["second_order"] == "1" and float(r["zeta_over_R0"]) == 0.4 for r in rows)
    F = {r["direction"]: float(r["F_over_YR2"]) for r in rows}
    assert F["z_only"] < F["down"] and F["z_only"] < F["up"]
    lam = {r["direction"]: float(r["multiplier"]) for r in rows}
    assert lam["down"] > 0 > lam["up"]  # lambda = -dF/dDelta R^2 on either side of the minimum


def test_escape_from_a_constrained_saddle_is_flagged_and_lower():
    """From the rest sphere the constraint is first met along grad Delta R^2, a pattern set by the
    mesh; Newton converges there to a constrained stationary point that fails the second-order check.
    The escape descends to a minimum far below it and records the saddle it left."""
    g, pr = 100.0, 0.6
    m = mn.oriented(icosphere(4))
    se = ShellEnergy(m, g, 0.3, pr * critical_pressure(g))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    stuck = cs.constrained_newton(se, sph.x, ga.fixed(False), 4e-4, escapes=0)
    assert stuck.converged and not stuck.second_order
    r = cs.constrained_newton(se, sph.x, ga.fixed(False), 4e-4)
    assert r.converged and r.second_order and r.escaped_from[0] == pytest.approx(stuck.energy, rel=1e-9)
    assert r.energy < stuck.energy - 0.5 * (stuck.energy - sph.energy)
