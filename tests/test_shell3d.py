"""Triangulated shell (derive/shell3d.py -> generated/shell3d.py, shellbuckle/shell3d/)."""

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from derive import shell3d as d3
from generated import shell3d as k3
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.mesh import cubesphere, icosphere, sphere_mesh

RNG = np.random.default_rng(13)


def _triangle():
    """A random, non-degenerate triangle near the unit sphere and random rest parameters."""
    P = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) + 0.1 * RNG.standard_normal((3, 3))
    return P.ravel()


def _mp(expr, subs):
    """expr at the point ``subs``, evaluated with mpmath at 30 digits."""
    syms = sorted(expr.free_symbols, key=str)
    with mpmath.workdps(30):
        return float(sp.lambdify(syms, expr, "mpmath")(*[mpmath.mpf(float(subs[x])) for x in syms]))


# --- tier 2: kernels against the SymPy source, evaluated at 30 digits ---------------------------

def test_triangle_energy_kernel_matches_sympy():
    """Energy against the SymPy expression at 30 digits; gradient and a Hessian entry against
    mpmath's 30-digit numerical derivatives of that expression."""
    x = _triangle()
    par = dict(zip((d3.a00, d3.a01, d3.a11, d3.A0, d3.V0, d3.nu, d3.p), (2.1, -0.7, 1.9, 0.43, 0.11, 0.3, 0.02)))
    E = d3.stretch_energy()
    f = sp.lambdify(list(d3.X) + list(par), E, "mpmath")
    got = k3.tri_egh(*x, *par.values())
    with mpmath.workdps(30):
        pt = [mpmath.mpf(float(v)) for v in list(x) + list(par.values())]
        assert got[0] == pytest.approx(float(f(*pt)), rel=1e-13)
        for i in (0, 4, 8):
            order = [0] * len(pt)
            order[i] = 1
            assert got[1 + i] == pytest.approx(float(mpmath.diff(f, pt, tuple(order))), rel=1e-12, abs=1e-15)
        order = [0] * len(pt)
        order[2] = order[7] = 1
        k = sum(9 - a for a in range(2)) + (7 - 2)  # entry (2, 7) of the upper-triangle layout
        assert got[10 + k] == pytest.approx(float(mpmath.diff(f, pt, tuple(order))), rel=1e-11, abs=1e-14)


def test_curvature_contributions_and_vertex_energy_match_sympy():
    x = _triangle()
    subs = dict(zip(d3.X, x))
    qs = d3.curvature_contributions()
    got = k3.tri_curv(*x)
    for k in (0, 3, 6, 11, 13):
        assert got[k] == pytest.approx(_mp(qs[k], subs), rel=1e-12, abs=1e-14)
    jac = k3.tri_curv_jac(*x)
    assert jac[15 + 9 * 6 + 4] == pytest.approx(_mp(sp.diff(qs[6], d3.X[4]), subs), rel=1e-11, abs=1e-14)
    q = [0.3, -0.2, 1.1, 0.1, 0.05, 0.6, 0.4]
    vs = {**dict(zip(d3.Q, q)), d3.c0: 2.01, d3.inv_gamma: 1e-3}
    out = k3.vertex_egh(*q, 2.01, 1e-3)
    Eb = d3.vertex_bend_energy()
    assert out[0] == pytest.approx(_mp(Eb, vs), rel=1e-13)
    assert out[1 + 6] == pytest.approx(_mp(sp.diff(Eb, d3.Q[6]), vs), rel=1e-12)


# --- derivatives of the assembled enthalpy ----------------------------------------------------

@pytest.fixture(scope="module")
def small():
    m = icosphere(4)
    se = ShellEnergy(m, gamma=300.0, nu=0.3, p=0.05)
    x = se.x0 * (1 + 0.02 * RNG.standard_normal(se.n_vertices)).repeat(3)
    return se, x


def test_gradient_and_hessian_against_finite_differences(small):
    se, x = small
    e, g = se.energy_gradient(x)
    assert e == pytest.approx(se.energy(x), rel=1e-13)
    d = RNG.standard_normal(x.size)

    def cd(h):
        return (se.energy(x + h * d) - se.energy(x - h * d)) / (2 * h)

    fd = (4 * cd(1e-5) - cd(2e-5)) / 3  # Richardson: truncation O(h^4)
    assert g @ d == pytest.approx(fd, rel=1e-8)
    h = 1e-6
    H = se.hessian(x)
    fdg = (se.gradient(x + h * d) - se.gradient(x - h * d)) / (2 * h)
    assert np.abs(H @ d - fdg).max() < 1e-7 * np.abs(fdg).max()
    assert abs(H - H.T).max() < 1e-12 * abs(H).max()


def test_rest_sphere_is_stress_free_and_rigid_modes_cost_nothing():
    se = ShellEnergy(cubesphere(5), gamma=1e4, nu=0.3, p=0.0)
    assert se.energy(se.x0) == pytest.approx(0.0, abs=1e-25)
    assert np.abs(se.gradient(se.x0)).max() < 1e-14
    R = mn.rotation_to_pole(np.array([0.3, -0.5, 0.8]))
    x = (se.x0.reshape(-1, 3) @ R.T + [0.1, 0.2, -0.3]).ravel()
    assert se.energy(x) == pytest.approx(0.0, abs=1e-22)


# --- physics limits -------------------------------------------------------------------------

@pytest.mark.parametrize("nu", [0.0, 0.3, 0.5])
def test_uniform_dilation_stretching_is_exact(nu):
    se = ShellEnergy(icosphere(3), gamma=1e3, nu=nu)
    eps = 0.01
    parts = se.parts(se.x0 * (1 + eps))
    # principal stretches 1 + eps: w = (2 + 2 nu) eps^2 / (2 (1 - nu^2)) = eps^2/(1 - nu)
    assert parts["stretch"] == pytest.approx(eps**2 / (1 - nu) * se.tpar[:, 3].sum(), rel=1e-10)


def test_uniform_dilation_bending_exact_and_continuum_limit():
    """E_B(R) = (1/2 gamma)(1 - R)^2 sum_v c0_v^2 A_v, -> 8 pi (1 - R)^2/gamma as h -> 0."""
    R = 0.9
    errs = []
    for n in (4, 8, 16):
        se = ShellEnergy(icosphere(n), gamma=1.0, nu=0.3)
        A = k3.vertex_sums(se.x0, se.tris)[:, 6]
        eb = se.parts(R * se.x0)["bend"]
        assert eb == pytest.approx(0.5 * (1 - R) ** 2 * (se.c0**2 * A).sum(), rel=1e-12)
        errs.append(abs(eb / (8 * math.pi * (1 - R) ** 2) - 1))
    assert errs[-1] < 2e-3
    assert math.log2(errs[1] / errs[2]) > 1.8


@pytest.mark.parametrize("builder", [icosphere, cubesphere])
def test_bending_converges_to_helfrich_for_a_spherical_harmonic(builder):
    """r = 1 + eps xy (an l = 2 mode): E_B -> (kappa/2) eps^2 (l(l+1) - 2)^2 int (xy)^2 = 32 pi eps^2/15 kappa."""
    eps = 1e-4
    exact = 0.5 * 16 * 4 * math.pi / 15
    errs = []
    for n in (4, 8, 16):
        se = ShellEnergy(builder(n), gamma=1.0, nu=0.3)
        v = se.mesh.vertices
        x = (v * (1 + eps * v[:, 0] * v[:, 1])[:, None]).ravel()
        errs.append(se.parts(x)["bend"] / eps**2 / exact - 1)
    orders = [math.log2(abs(errs[i] / errs[i + 1])) for i in range(2)]
    assert abs(errs[-1]) < 1e-2
    assert min(orders) > 1.8


def test_volume_is_exact_for_the_cube_and_independent_of_the_origin():
    """The cube-sphere vertices mapped back onto the cube surface tile it exactly: V = 8."""
    m = cubesphere(4)
    se = ShellEnergy(m, gamma=1e3)
    cube = (m.vertices / np.abs(m.vertices).max(axis=1)[:, None]).ravel()
    assert se.volume(cube) == pytest.approx(8.0, rel=1e-14)
    x = (se.x0.reshape(-1, 3) + [3.0, -1.0, 2.0]).ravel()
    assert se.volume(x) == pytest.approx(se.volume(se.x0), rel=1e-12)
    p = 0.01
    assert se.with_pressure(p).energy(x) - se.energy(x) == pytest.approx(p * (se.volume(x) - se.V0), rel=1e-10)


def test_meshes_have_the_right_disclinations():
    ico, cube = icosphere(5), cubesphere(5)
    assert ico.n_vertices == 252 and (ico.valence == 5).sum() == 12 and set(ico.valence) == {5, 6}
    assert cube.n_vertices == 302 and (cube.valence == 4).sum() == 6 and set(cube.valence) == {4, 6}
    assert sphere_mesh("cube", 10000).n_vertices == 12 * 29**2 + 2
    with pytest.raises(ValueError, match="mesh"):
        sphere_mesh("torus", 100)


# --- constrained minimisation ---------------------------------------------------------------

def test_indented_minimum_passes_second_order_check_and_failure_is_flagged():
    g = 1e3
    m = mn.oriented(icosphere(6))
    se = ShellEnergy(m, g, 0.3, 0.5 * critical_pressure(g))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    assert sph.converged and sph.second_order
    zN0 = sph.x[3 * ga.north + 2]
    r = mn.constrained_minimum(se, ga, sph.x, zN0 - 0.05)
    assert r.converged and r.second_order and r.energy > sph.energy
    bad = mn.newton_minimize(se, np.where(np.arange(sph.x.size) == 3 * ga.north + 2, zN0 - 0.05, sph.x),
                             ga.fixed(True), maxit=1)
    assert not bad.converged


# --- the saddle -----------------------------------------------------------------------------

def test_saddle_has_exactly_one_negative_eigenvalue_dense_check():
    """Eigenvector following from the axisymmetric barrier shape (coarse axisymmetric run) on a
    162-vertex mesh; the index is re-checked by a dense eigendecomposition of the reduced Hessian.
    Whether this coarse start reaches the saddle depends on the gauge: of the 30 symmetry-equivalent pole
    vertices (which one argmin picked depended on rounding, docs/notes/shapes/) 16 reach an index-1 saddle in 40
    iterations on an AMD EPYC.  So the poles are tried in index order until one does; every search, accepted
    or not, must agree with the dense check."""
    from shellbuckle.barrier.axisym import barrier
    from shellbuckle.shell3d import saddle as sd

    g, pr = 100.0, 0.6
    ax = barrier(g, 0.3, pr, n_nodes=100, refine=False)
    base = icosphere(4)
    d = base.vertices[base.disclinations()]
    dist = (base.vertices @ d.T).max(axis=1)
    poles = np.flatnonzero(dist <= dist.min() + 1e-9)
    assert poles[0] == mn.regular_pole_vertex(base)
    for pole in poles:
        m = mn.oriented(base, int(pole))
        se = ShellEnergy(m, g, 0.3, pr * critical_pressure(g))
        ga = mn.gauge_of(m)
        sph = mn.compressed_sphere(se, ga)
        x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
        r = sd.newton_stationary(se, x0, ga, maxit=40)
        free = np.setdiff1d(np.arange(r.x.size), ga.fixed(False))
        lam = np.linalg.eigvalsh(se.hessian(r.x)[free][:, free].toarray())
        assert r.is_saddle == (r.converged and (lam < 0).sum() == 1)
        if r.is_saddle:
            break
    assert r.converged and r.is_saddle
    assert (lam < 0).sum() == 1
    assert lam[0] == pytest.approx(r.eigenvalues[0], rel=1e-6)
    # every gradient component vanishes, the six gauge pins included (they carry no reaction)
    assert np.abs(se.gradient(r.x)).max() < 1e-12
    assert 0 < r.energy - sph.energy < ax.F_B_over_YR2 * 1.2
    assert sd.count_dimples(se, r.x) >= 1


def test_shapes_command_writes_reversible_curve(tmp_path):
    """Below the instability the constrained branch is reversible: reverse rows equal forward rows."""
    import csv

    from shellbuckle.cli import main

    out = tmp_path / "curve.csv"
    assert main(["shapes", "--gamma", "100", "--p-ratio", "0.5", "--vertices", "162", "--steps", "3",
                 "--zeta-max", "0.15", "--csv", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    fwd = {float(r["zeta_over_R0"]): float(r["F_over_YR2"]) for r in rows if r["direction"] == "forward"}
    rev = {float(r["zeta_over_R0"]): float(r["F_over_YR2"]) for r in rows if r["direction"] == "reverse"}
    assert len(fwd) == 3 and all(r["second_order"] == "1" for r in rows)
    assert all(fwd[z] > 0 for z in fwd) and sorted(fwd.values()) == [fwd[z] for z in sorted(fwd)]
    for z, f in fwd.items():
        if z in rev:
            assert rev[z] == pytest.approx(f, rel=1e-9)


# --- hard cases (docs/notes/hard-cases.md, section "3D shell") -------------------------------------

def test_hard_case_sphere_above_the_mesh_critical_pressure_is_flagged():
    """Large gamma on a coarse mesh above p_c: the discrete sphere is unstable; the
    compressed sphere must come back flagged, not as a minimum.  Small p/p_c and p/p_c = 0.5
    on the same mesh are genuine minima (second-order check passed)."""
    m = mn.oriented(icosphere(6))
    ga = mn.gauge_of(m)
    g = 1e5
    flags = {}
    for pr in (0.05, 0.5, 1.2):
        r = mn.compressed_sphere(ShellEnergy(m, g, 0.3, pr * critical_pressure(g)), ga)
        flags[pr] = (r.converged, r.second_order)
    assert flags[0.05] == (True, True) and flags[0.5] == (True, True)
    assert flags[1.2] != (True, True)


def test_hard_case_flags_are_consistent_with_an_independent_check():
    """Deep indentation at small p/p_c on a coarse mesh: whatever Newton returns, its flags agree
    with an independent check (max-norm of the free gradient, dense eigenvalues)."""
    g = 300.0
    m = mn.oriented(icosphere(4))
    se = ShellEnergy(m, g, 0.3, 0.1 * critical_pressure(g))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    r = mn.constrained_minimum(se, ga, sph.x, sph.x[3 * ga.north + 2] - 0.4, maxit=40)
    free = np.setdiff1d(np.arange(r.x.size), ga.fixed(True))
    lam = np.linalg.eigvalsh(se.hessian(r.x)[free][:, free].toarray())
    assert r.second_order == bool(lam[0] > 0)
    assert r.converged == bool(np.abs(se.gradient(r.x)[free]).max() < 1e-10 / g)
    assert se.admissible(r.x)


def test_barrier_cli_saddle_json_keys(capsys):
    import json

    from shellbuckle.cli import main

    # 162 vertices at gamma = 100 are under-resolved (1.06 edges per elastic length): exit 5 unless --best-effort
    assert main(["barrier", "--gamma", "100", "--p-ratio", "0.6", "--method", "saddle", "--vertices", "162",
                 "--json", "--best-effort"]) == 0
    rec = json.loads(capsys.readouterr().out)
    for key in ("F_B_over_YR2", "zeta_B_over_R0", "error_estimate", "method", "mesh", "n_vertices", "n_dimples",
                "n_negative", "gamma", "nu", "p_ratio", "resolved", "edges_per_elastic_length", "observed_order",
                "sequence", "converged", "flags", "trusted"):
        assert key in rec
    assert rec["method"] == "saddle" and rec["n_vertices"] == 162 and rec["n_negative"] == 1
    assert rec["F_B_over_YR2"] > 0 and rec["resolved"] is False and "under_resolved" in rec["flags"]
    assert rec["trusted"] is False and (rec["error_estimate"] is None) == ("order_unconfirmed" in rec["flags"])
