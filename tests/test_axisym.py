"""Axisymmetric shell: kernels against SymPy, discretisation, p_c, barrier (issue 7)."""

import argparse
import json
import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from derive import axisym as D
from generated import axisym_shell as K
from shellbuckle.barrier import axisym as A

# ---------------------------------------------------------------- tier 1: symbolic


def test_curvatures_exact_on_a_circle():
    """Nodes on a circle of radius R, symmetric about b: K_phi = 1/R exactly,
    K_s = 1/R up to the chord/arc ratio (second order in the spacing)."""
    R, th, d = sp.symbols("R theta delta", positive=True)
    pts = {D.ra: R * sp.sin(th - d), D.za: R * sp.cos(th - d), D.rb: R * sp.sin(th), D.zb: R * sp.cos(th),
           D.rc: R * sp.sin(th + d), D.zc: R * sp.cos(th + d)}
    Ks, Kphi, _ = D.curvatures()
    kphi = Kphi.subs(pts)
    Q = sp.Rational
    for t, dd, rr in [(Q(3, 10), Q(1, 20), Q(2)), (Q(6, 5), Q(1, 10), Q(7, 10))]:
        val = kphi.subs({th: t, d: dd, R: rr}).evalf(40)
        assert abs(val - 1 / rr) < 1e-30
        ks = Ks.subs(pts).subs({th: t, d: dd, R: rr}).evalf(40)
        # turning angle = delta exactly, l_dual = 2 R sin(delta/2)
        assert abs(ks - (dd / (2 * rr * sp.sin(dd / 2))).evalf(40)) < 1e-30


def test_stretching_is_the_hookean_form():
    """cancel(derived - transcribed) == 0 for the stretching density (eq:Fdim, nonlinear strains)."""
    es, ephi = sp.symbols("e_s e_phi")
    E = D.stretch_energy().subs(D.p, 0)
    lam_s = sp.sqrt((D.rb - D.ra) ** 2 + (D.zb - D.za) ** 2) / D.L0
    lam_phi = (D.ra + D.rb) / (2 * D.rm0)
    # transcribed: Y/(2(1-nu^2)) (e_s^2 + 2 nu e_s e_phi + e_phi^2) dA0, Y = 1
    w = (es**2 + 2 * D.nu * es * ephi + ephi**2) / (2 * (1 - D.nu**2))
    ref = (w * 2 * sp.pi * D.rm0 * D.L0).subs({es: lam_s - 1, ephi: lam_phi - 1})
    assert sp.cancel(sp.expand(E - ref)) == 0


# ---------------------------------------------------------------- tier 2: kernels vs SymPy/mpmath


def _compare(expr, vars_, params, kern, samples):
    grads = [sp.diff(expr, v) for v in vars_]
    outs = [expr] + grads + [sp.diff(grads[i], vars_[j]) for i in range(len(vars_)) for j in range(i, len(vars_))]
    f = sp.lambdify(list(vars_) + list(params), outs, "mpmath")
    mpmath.mp.dps = 30
    for vals in samples:
        got = kern(*vals)
        ref = [float(v) for v in f(*[mpmath.mpf(v) for v in vals])]
        scale = max(abs(v) for v in ref)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * scale)


def test_bending_kernel_against_sympy():
    rng = np.random.default_rng(1)
    samples = []
    for _ in range(3):
        t = rng.uniform(0.3, 2.5)
        d = 0.05
        x = [math.sin(t - d), math.cos(t - d), math.sin(t), math.cos(t), math.sin(t + d), math.cos(t + d)]
        x = list(np.array(x) + 0.003 * rng.standard_normal(6))
        samples.append(x + [2.01, 1e-3])
    _compare(D.bend_energy(), (D.ra, D.za, D.rb, D.zb, D.rc, D.zc), (D.c0, D.inv_gamma), K.bend_egh, samples)


def test_stretch_and_pole_kernels_against_sympy():
    rng = np.random.default_rng(2)
    samples = [list(np.array([0.4, 0.9, 0.45, 0.88]) + 0.01 * rng.standard_normal(4)) + [0.05, 0.42, 0.03, 0.3, 0.01]
               for _ in range(3)]
    _compare(D.stretch_energy(), (D.ra, D.za, D.rb, D.zb), (D.L0, D.rm0, D.dV0, D.nu, D.p), K.stretch_egh, samples)
    samples = [[0.0, 1.0 + 0.001 * k, 0.05, 0.9987] + [2.0, 1e-4] for k in range(3)]
    _compare(D.north_pole_energy(), (D.rb, D.zb, D.rc, D.zc), (D.c0, D.inv_gamma), K.npole_egh, samples)
    samples = [[0.05, -0.9987, 0.0, -1.0 - 0.001 * k] + [2.0, 1e-4] for k in range(3)]
    _compare(D.south_pole_energy(), (D.rc, D.zc, D.rb, D.zb), (D.c0, D.inv_gamma), K.spole_egh, samples)


def test_assembled_gradient_and_hessian_by_finite_differences():
    sh = A.Shell(1e3, 0.3, 0.05, A.uniform_nodes(40))
    rng = np.random.default_rng(3)
    x = sh.x_ref + 1e-3 * rng.standard_normal(sh.x_ref.size)
    x[0] = x[-2] = 0.0
    _, g, ab = sh.egh(x)
    h = 1e-6
    for i in (1, 2, 5, 40, x.size - 3, x.size - 1):
        e = np.zeros(x.size)
        e[i] = h
        assert abs((sh.energy(x + e) - sh.energy(x - e)) / (2 * h) - g[i]) < 1e-6 * (1 + abs(g[i]))
        col = (sh.egh(x + e)[1] - sh.egh(x - e)[1]) / (2 * h)
        for j in range(max(0, i - 5), min(x.size, i + 6)):
            hij = ab[5 + min(i, j) - max(i, j), max(i, j)]
            assert abs(col[j] - hij) < 1e-5 * (1 + np.abs(col).max())


# ---------------------------------------------------------------- tier 3: physics


def test_reference_sphere_is_stress_and_moment_free():
    sh = A.Shell(1e5, 0.3, 0.0, A.uniform_nodes(100))
    E, g, _ = sh.egh(sh.x_ref)
    assert abs(E) < 1e-25 and np.abs(g).max() < 1e-12


def test_compressed_sphere_radius():
    """Uniform compression: R - 1 = -p R^2 (1 - nu)/2 from the stretching energy (bending ~ 1/gamma)."""
    gamma, nu = 1e5, 0.3
    p = 0.5 * A.critical_pressure(gamma)
    sh = A.Shell(gamma, nu, p, A.uniform_nodes(400))
    x, _, _ = A.compressed_sphere(sh)
    R = 0.5 * (x[1] - x[-1])
    R_th = A.sphere_radius_estimate(nu, p)
    # bending shifts R by O(1/gamma) relative to the stretching-only estimate, discretisation by O(h^2)
    assert abs(R - R_th) < 1e-3 * (1 - R_th) + 2.0 / gamma


def test_sphere_loses_stability_at_classical_pc():
    """Lowest Hessian eigenvalue of the compressed sphere crosses 0 within 1 % of p_c = 4 gamma^-1/2."""
    r = A.numerical_critical_pressure(1e5, 0.3, n_elements=800, rtol=1e-5)
    assert abs(r["p_c_num_over_p_c"] - 1) < 0.01


@pytest.fixture(scope="module")
def barrier_1e4():
    return A.barrier(1e4, 0.3, 0.5, n_nodes=400)


def test_barrier_mesh_convergence(barrier_1e4):
    r = barrier_1e4
    assert abs(r.F_B_over_YR2 - r.F_B_coarse) < 0.01 * r.F_B_over_YR2
    # second order (what the Richardson error estimate assumes): observed order from a third mesh
    r4 = A.sweep_barrier(A.Shell(1e4, 0.3, 0.5 * A.critical_pressure(1e4), A.uniform_nodes(1600)), zeta_step=0.003)
    order = math.log2(abs(r.F_B_coarse - r.F_B_over_YR2) / abs(r.F_B_over_YR2 - r4.F_B))
    assert 1.7 < order < 2.3
    assert abs(r4.F_B - r.F_B_over_YR2) < 1.5 * r.error_estimate
    # the barrier is a force-free state: F is maximal there
    F = np.array(r.F)
    assert r.F_B_over_YR2 >= F.max() - 1e-15


def test_barrier_magnitude_and_pogorelov_scale(barrier_1e4):
    """F_B gamma^1.5 at p/p_c = 0.5 is O(20) as in Fig. gamma-E (paper's fit: ~ 20-25)."""
    v = barrier_1e4.F_B_over_YR2 * 1e4**1.5
    assert 15 < v < 30
    assert 0.03 < barrier_1e4.zeta_B_over_R0 < 0.08


def test_barrier_vanishes_towards_pc():
    f = [A.barrier(1e4, 0.3, x, n_nodes=200, refine=False).F_B_over_YR2 for x in (0.9, 0.98)]
    assert f[1] < 0.2 * f[0]


def test_cli_json(capsys):
    from shellbuckle.cli import barrier as barrier_cli

    ap = argparse.ArgumentParser()
    barrier_cli.add_cli(ap.add_subparsers(dest="cmd"))
    a = ap.parse_args(["barrier", "--gamma", "1e3", "--nu", "0.3", "--p-ratio", "0.7", "--nodes", "100", "--json"])
    assert a.func(a) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("F_B_over_YR2", "zeta_B_over_R0", "gamma", "nu", "p_ratio", "error_estimate"):
        assert k in d
    assert d["F_B_over_YR2"] > 0


def test_invalid_arguments_name_the_field():
    with pytest.raises(ValueError, match="p_ratio"):
        A.barrier(1e4, 0.3, 2.0)
    with pytest.raises(ValueError, match="nu"):
        A.Shell(1e4, 0.7, 0.0, A.uniform_nodes(10))


def test_barrier_nu_dependence_is_weak_and_not_pogorelov():
    """At fixed classical p/p_c = 0.5 (gamma = 1e4) the barrier falls slightly with nu: measured
    F_B(0.5)/F_B(0.05) - 1 = -0.049 (Richardson values 19.327/20.321, docs/notes/axisym-barrier.md "nu dependence";
    coarse mesh error ~0.2 %).  Pogorelov's a(nu) ~ 1/(1 - nu^2) would give +0.333, a nu-blind solver 0.
    Bound: -0.10 < r < -0.02 (the measured value with a margin of 0.03 above and 0.05 below)."""
    from generated import barrier as gb

    F = [A.barrier(1e4, nu, 0.5, refine=False).F_B_over_YR2 for nu in (0.05, 0.5)]
    r = F[1] / F[0] - 1
    pog = gb.pogorelov_a(0.5, gb.c_pog_paper()) / gb.pogorelov_a(0.05, gb.c_pog_paper()) - 1
    assert pog > 0.3
    assert -0.10 < r < -0.02, r
