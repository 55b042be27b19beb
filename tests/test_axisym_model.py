"""A model's surface energy in the axisymmetric shell (derive/axisym.py surface_specs, meridian.Shell(model=)):
brute force against a direct evaluation, finite differences, the paper's path untouched, T -> 0 thresholds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shellbuckle.barrier import axisym as A
from shellbuckle.barrier import meridian as M
from shellbuckle.errors import InputError
from shellbuckle.models import axisym_surface, load

GAMMA = 1e3


def _perturbed(sh: M.Shell, amp=0.02, seed=1) -> np.ndarray:
    """A smooth, non-symmetric perturbation of the reference meridian (poles on the axis)."""
    rng = np.random.default_rng(seed)
    s = sh.s0
    x = sh.x_ref.copy()
    c = rng.standard_normal(4)
    dr = amp * (c[0] * np.sin(2 * s) + c[1] * np.sin(3 * s)) * np.sin(s)
    dz = amp * (c[2] * np.cos(s) + c[3] * np.cos(4 * s))
    x[0::2] += dr
    x[1::2] += dz
    x[0] = x[-2] = 0.0
    return x


def _pappus(x):
    """Area and volume of the surface of revolution of the meridian polygon, by Pappus: A = 2 pi sum L r_mid,
    V = 2 pi (shoelace area) (centroid radius) of the polygon closed along the axis (independent of the kernels)."""
    r, z = x[0::2], x[1::2]
    L = np.hypot(np.diff(r), np.diff(z))
    area = 2 * math.pi * np.sum(L * 0.5 * (r[1:] + r[:-1]))
    rr, zz = np.append(r, r[0]), np.append(z, z[0])  # closed along the axis (r = 0 at both ends)
    cross = rr[:-1] * zz[1:] - rr[1:] * zz[:-1]
    a2 = 0.5 * np.sum(cross)
    rc = np.sum((rr[:-1] + rr[1:]) * cross) / (6 * a2)
    return area, abs(2 * math.pi * a2 * rc)


def _dense(ab):
    n, u = ab.shape[1], ab.shape[0] - 1
    H = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - u), j + 1):
            H[i, j] = H[j, i] = ab[u + i - j, j]
    return H


def test_tension_surface_energy_is_sigma_times_area_minus_twice_volume_change():
    """sum of the elements = sigma [(A - A0) - 2 (V - V0)/R0], sigma/Y = 2 tau/sqrt(gamma), by Pappus."""
    sh = M.Shell(GAMMA, 0.3, 0.0, M.uniform_nodes(64), "tension", {"tension": 0.5})
    x = _perturbed(sh)
    got = sh.surface.surface_energy(x, *sh.surface_args)
    (a, v), (a0, v0) = _pappus(x), _pappus(sh.x_ref)
    sigma = 2 * 0.5 / math.sqrt(GAMMA)
    want = sigma * ((a - a0) - 2 * (v - v0))
    assert abs(a - a0) > 1e-3 and abs(v - v0) > 1e-3  # the perturbation changes both
    assert got == pytest.approx(want, rel=1e-11, abs=1e-15)


def test_substrate_surface_energy_is_the_midpoint_rule_of_half_k_rho_squared():
    """sum of the elements = (K/2) sum_e (|m_e| - |m0_e|)^2 (frustum area), m_e the chord midpoint."""
    sh = M.Shell(GAMMA, 0.3, 0.0, M.uniform_nodes(64), "substrate", {"K": 1.7})
    x = _perturbed(sh)
    r, z = x[0::2], x[1::2]
    rho = np.hypot(0.5 * (r[1:] + r[:-1]), 0.5 * (z[1:] + z[:-1])) - sh.d0
    area = math.pi * (r[1:] + r[:-1]) * np.hypot(np.diff(r), np.diff(z))
    want = 1.7 / 2 * np.sum(rho**2 * area)
    assert want > 1e-6
    assert sh.surface.surface_energy(x, *sh.surface_args) == pytest.approx(want, rel=1e-12)
    assert sh.surface.surface_energy(sh.x_ref, *sh.surface_args) < 1e-30  # the reference is unloaded


@pytest.mark.parametrize("model, params", [("tension", {"tension": 0.5}), ("substrate", {"K": 1.0})])
def test_model_shell_gradient_and_hessian_match_finite_differences(model, params):
    sh = M.Shell(GAMMA, 0.3, 0.02, M.uniform_nodes(24), model, params)
    x = _perturbed(sh, amp=0.01, seed=3)
    E, g, ab = sh.egh(x)
    assert E == sh.energy(x)
    h = 1e-6
    I = np.eye(x.size)
    g_fd = np.array([(sh.energy(x + h * e) - sh.energy(x - h * e)) / (2 * h) for e in I])
    assert np.max(np.abs(g - g_fd)) < 1e-7 * max(1.0, np.max(np.abs(g)))
    H_fd = np.array([(sh.egh(x + h * e)[1] - sh.egh(x - h * e)[1]) / (2 * h) for e in I])
    H = _dense(ab)
    assert np.max(np.abs(H - H_fd)) < 1e-6 * np.max(np.abs(H))
    # the surface part alone is non-trivial (it is what the model adds)
    _, gs, abs_ = sh.surface.surface_energy_gradient_hessian(x, *sh.surface_args)
    assert np.max(np.abs(gs)) > 1e-4 * np.max(np.abs(g))


def test_paper_model_takes_the_paper_path_bit_for_bit():
    plain = M.Shell(GAMMA, 0.3, 0.05, M.uniform_nodes(40))
    named = M.Shell(GAMMA, 0.3, 0.05, M.uniform_nodes(40), "paper", {})
    assert named.surface is None and named.model_name == "paper"
    x = _perturbed(plain)
    assert plain.energy(x) == named.energy(x)
    for a, b in zip(plain.egh(x), named.egh(x)):
        assert np.array_equal(a, b)
    c = load("paper").contract
    assert c.AXISYM_SURFACE_MODULE == "" and c.SURFACE_REFUSAL == "" and "axisym_surface.py" not in c.FILES
    assert "axisym_surface.py" in load("tension").contract.FILES


def test_a_model_without_a_surface_energy_is_refused_by_the_coupling_name():
    c = load("kappa6").contract
    assert "kappa_6" in c.SURFACE_REFUSAL and "axisym_surface.py" not in c.FILES
    with pytest.raises(InputError, match="kappa_6"):
        axisym_surface("kappa6")
    with pytest.raises(InputError, match="kappa_6"):
        A.barrier(1e4, 0.3, 0.7, refine=False, model="kappa6")


def _pc(n, model=None, params=None):
    return M.numerical_critical_pressure(1e4, 0.3, n_elements=n, rtol=1e-6, model=model, model_params=params)


def test_tension_threshold_is_one_plus_tau_times_the_papers():
    """T -> 0: the axisymmetric p_c with tau = 0.5 is 1.5 times the paper's (same gamma = 1e4 and mesh); the
    error against 1.5 falls with the mesh (measured 2.1e-3 at 400 elements, 7e-4 at 800)."""
    err = []
    for n in (400, 800):
        t = _pc(n, "tension", {"tension": 0.5})
        assert t["model"] == "tension" and t["model_params"] == {"tension": 0.5} and t["p_c_model_over_p_c"] == 1.5
        err.append(abs(t["p_c_num"] / _pc(n)["p_c_num"] / 1.5 - 1))
    assert err[1] < err[0] and err[1] < 1.5e-3


def test_substrate_threshold_is_sqrt_one_plus_k_times_the_papers():
    """T -> 0: with K = 1 the axisymmetric p_c is sqrt(1 + K) times the paper's on the same mesh: the substrate is
    measured from the compressed sphere (derive/surface.py RADIAL), so it carries none of the uniform load.  The
    error is a finite-gamma one, not the mesh's (800 elements: 2.4e-2, 5.2e-3, 2.3e-3 at gamma 1e3, 1e4, 1e5;
    at gamma = 1e4 6.6e-3, 5.2e-3, 4.6e-3 at 400, 800, 1600 elements): it falls like gamma^(-1/2)."""
    err = []
    for gamma in (1e4, 1e5):
        s = M.numerical_critical_pressure(gamma, 0.3, n_elements=800, rtol=1e-6, model="substrate",
                                          model_params={"K": 1.0})
        p0 = M.numerical_critical_pressure(gamma, 0.3, n_elements=800, rtol=1e-6)["p_c_num"]
        err.append(abs(s["p_c_num"] / p0 / math.sqrt(2) - 1))
    assert err[1] < 0.6 * err[0] and err[1] < 5e-3


def test_barrier_record_names_the_model_and_tension_acts_as_a_pressure_shift():
    """The Pogorelov argument: a dimple is an isometric inversion (no area change), so sigma [(A - A0) - 2(V - V0)]
    costs 2 sigma/R0 times the inverted volume, a pressure shift p -> p - 2 sigma/R0 = p - tau p_c(0): the tension
    barrier at p/p_c(model) = 0.7 lies much closer to the paper's at p/p_c(0) = 1.05 - 0.5 than to the paper's at
    the same p/p_c = 0.7 (measured: 1.503e-5, 1.431e-5, 4.855e-6 at gamma 1e4)."""
    t = A.barrier(1e4, 0.3, 0.7, refine=False, model="tension", model_params={"tension": 0.5})
    rec = t.to_json()
    assert rec["model"] == "tension" and rec["model_params"] == {"tension": 0.5} and rec["p_c_model_over_p_c"] == 1.5
    same = A.barrier(1e4, 0.3, 0.7, refine=False)
    shifted = A.barrier(1e4, 0.3, 0.55, refine=False)
    assert "model" not in same.to_json()
    assert abs(t.F_B_over_YR2 - shifted.F_B_over_YR2) < 0.1 * abs(t.F_B_over_YR2 - same.F_B_over_YR2)


def test_barrier_command_takes_the_model_and_refuses_one_without_a_surface_energy(capsys):
    import json

    from shellbuckle.cli import main

    argv = ["barrier", "--gamma", "1e4", "--p-ratio", "0.7", "--nodes", "450"]
    assert main(argv + ["--json", "--model", "tension", "--set", "tension=0.5"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["model"] == "tension" and rec["model_params"] == {"tension": 0.5} and rec["trusted"] is True
    assert main(argv + ["--model", "kappa6"]) == 2
    assert "kappa_6" in capsys.readouterr().err
    assert main(argv + ["--model", "kappa6", "--method", "saddle"]) == 2  # the 3D methods take a model (issue 22,
    assert "kappa_6" in capsys.readouterr().err  # tests/test_mesh_model.py); one without a surface energy: refused
