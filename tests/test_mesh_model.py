"""A model's surface energy on the triangulated shell and in the sampler (issue 22): brute force, finite
differences, the paper's path bit for bit, refusal by name, the T -> 0 thresholds on the mesh."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shellbuckle.errors import InputError
from shellbuckle.models import load, shell3d_surface
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d.energy import ShellEnergy
from shellbuckle.shell3d.mesh import icosphere

GAMMA = 1e3
TENSION = ("tension", {"tension": 0.5})
SUBSTRATE = ("substrate", {"K": 1.0})


def _perturbed(m, seed=1):
    rng = np.random.default_rng(seed)
    return m.x() * 1.02 + 0.01 * rng.standard_normal(m.x().size) + 0.003  # stretched, rough and shifted


def _area_volume(m, x):
    X, T = x.reshape(-1, 3), m.triangles
    area = 0.5 * np.linalg.norm(np.cross(X[T[:, 1]] - X[T[:, 0]], X[T[:, 2]] - X[T[:, 0]]), axis=1)
    vol = np.einsum("ij,ij->i", X[T[:, 0]], np.cross(X[T[:, 1]], X[T[:, 2]])) / 6.0
    return area, vol


def test_tension_energy_is_sigma_times_area_change_minus_twice_volume_change():
    """Brute force: sigma [(A - A0) - 2 (V - V0)/R0] from numpy areas and volumes, sigma/Y = 2 tau/sqrt(gamma)."""
    m = icosphere(4)
    se = ShellEnergy(m, GAMMA, 0.3, 0.0, *TENSION)
    x = _perturbed(m)
    area, vol = _area_volume(m, x)
    A0, V0 = _area_volume(m, m.x())
    sigma = 2 * 0.5 / math.sqrt(GAMMA)
    want = sigma * ((area.sum() - A0.sum()) - 2 * (vol.sum() - V0.sum()))
    assert abs(area.sum() - A0.sum()) > 1e-2 and abs(vol.sum() - V0.sum()) > 1e-2
    assert se.parts(x)["model"] == pytest.approx(want, rel=1e-11)
    assert se.couplings == pytest.approx((sigma,), rel=1e-15)


def test_substrate_energy_is_half_k_sum_rho_squared_area():
    """Brute force: (K/2) sum_t rho_t^2 area_t, rho_t the mean of the corners' |x| - 1; zero on the rest mesh."""
    m = icosphere(4)
    se = ShellEnergy(m, GAMMA, 0.3, 0.0, *SUBSTRATE)
    x = _perturbed(m)
    area, _ = _area_volume(m, x)
    rho = np.linalg.norm(x.reshape(-1, 3), axis=1)[m.triangles].mean(axis=1) - 1.0
    want = 0.5 * 1.0 * float((rho**2 * area).sum())
    assert want > 1e-4
    assert se.parts(x)["model"] == pytest.approx(want, rel=1e-12)
    assert se.parts(se.x0)["model"] < 1e-30 and se.pins_translation


@pytest.mark.parametrize("model,params", [TENSION, SUBSTRATE])
def test_model_gradient_and_hessian_match_finite_differences(model, params):
    """The model's part of the gradient (every component) and of the Hessian (H v, three directions) against
    central differences of the energy and of the gradient."""
    m = icosphere(3)
    paper = ShellEnergy(m, GAMMA, 0.3, 0.05)
    se = ShellEnergy(m, GAMMA, 0.3, 0.05, model, params)
    x = _perturbed(m, seed=2)

    def surf(y):
        return se.energy(y) - paper.energy(y)

    gs = se.gradient(x) - paper.gradient(x)
    h = 1e-6
    fd = np.array([(surf(x + h * e) - surf(x - h * e)) / (2 * h) for e in np.eye(x.size)])
    assert np.max(np.abs(gs)) > 1e-3
    assert np.max(np.abs(gs - fd)) < 1e-7 * np.max(np.abs(gs))
    Hs = se.hessian(x) - paper.hessian(x)
    rng = np.random.default_rng(3)
    for _ in range(3):
        v = rng.standard_normal(x.size)
        want = (se.gradient(x + h * v) - paper.gradient(x + h * v) - se.gradient(x - h * v)
                + paper.gradient(x - h * v)) / (2 * h)
        assert np.max(np.abs(Hs @ v - want)) < 1e-6 * np.max(np.abs(want))
    assert se.hessian(x).nnz == paper.hessian(x).nnz  # the pattern is unchanged
    e, g = se.energy_gradient(x)
    assert e == pytest.approx(se.energy(x), rel=1e-13) and np.array_equal(g, se.gradient(x))


def test_paper_model_takes_the_paper_path_bit_for_bit():
    m = icosphere(3)
    plain, named = ShellEnergy(m, GAMMA, 0.3, 0.1), ShellEnergy(m, GAMMA, 0.3, 0.1, model="paper")
    assert named.surface is None and named.model_name == "paper"
    x = _perturbed(m)
    assert plain.energy(x) == named.energy(x)
    assert np.array_equal(plain.gradient(x), named.gradient(x))
    assert np.array_equal(plain.hessian_data(x), named.hessian_data(x))
    c = load("paper").contract
    assert c.SHELL3D_SURFACE_MODULE == "" and "shell3d_surface.py" not in c.FILES
    t = load("tension").contract
    assert t.SHELL3D_SURFACE_MODULE == "shell3d_surface" and "shell3d_surface.py" in t.FILES
    assert "surface_hessian_add" in t.KERNELS["shell3d_surface"]


def test_a_model_without_a_surface_energy_is_refused_by_the_coupling_name():
    assert "shell3d_surface.py" not in load("kappa6").contract.FILES
    with pytest.raises(InputError, match="kappa_6"):
        shell3d_surface("kappa6")
    with pytest.raises(InputError, match="kappa_6"):
        ShellEnergy(icosphere(2), GAMMA, model="kappa6")


def test_sampler_force_adds_the_model_gradient_and_keeps_the_papers():
    from shellbuckle.simulate.model import shell_force, shell_system

    paper = shell_system(GAMMA, n_vertices=162)
    ten = shell_system(GAMMA, n_vertices=162, model="tension", model_params={"tension": 0.5})
    sub = shell_system(GAMMA, n_vertices=162, model="substrate", model_params={"K": 1.0})
    assert paper.force is shell_force and paper.pc_ratio == 1.0 and "model" not in paper.info
    assert ten.info["model"] == "tension" and ten.pc_ratio == 1.5 and ten.n_rigid == 6
    assert sub.pc_ratio == pytest.approx(math.sqrt(2), rel=1e-15) and sub.n_rigid == 3
    m = icosphere(4)
    x = _perturbed(m)
    for sy, model in ((paper, None), (ten, TENSION), (sub, SUBSTRATE)):
        se = ShellEnergy(m, GAMMA, 1.0 / 3.0, 0.02, *(model or (None, None)))
        if se.pins_translation:  # the sampler's R_p is the stretching estimate; ShellEnergy's the exact minimiser
            from shellbuckle.shell3d.energy import uniform_radius_estimate

            est = uniform_radius_estimate(1.0 / 3.0, 0.02)
            assert abs(se.R_p - est) < 1e-3 and se.R_p < 1.0  # O(1/gamma) apart
            se.couplings = se.couplings[:-1] + (est,)
        g = np.zeros_like(x)
        e = sy.force(x, g, 0.02, sy.params)
        e_ref, g_ref = se.energy_gradient(x)
        assert e == pytest.approx(e_ref, rel=1e-13) and np.max(np.abs(g - g_ref)) < 1e-13 * np.max(np.abs(g_ref))


def _thresholds(n=8):
    from shellbuckle.shell3d.threshold import mesh_critical_pressure

    m = mn.oriented(icosphere(n))
    return {k: mesh_critical_pressure(ShellEnergy(m, GAMMA, 0.3, 0.0, *v), tol=1e-3)
            for k, v in (("paper", (None, None)), ("tension", TENSION), ("substrate", SUBSTRATE))}


def test_mesh_thresholds_reach_the_models_classical_ratios():
    """T -> 0 on the mesh (ico 642 V, gamma 1e3): the compressed sphere's instability pressure with tau = 0.5 is
    1.5 times the paper's on the same mesh, and with K = 1 sqrt(2) times (the substrate is measured from the
    compressed sphere, derive/surface.py RADIAL, and carries none of the uniform load).  Measured errors (the
    mesh's discretisation error): tension +2.05 % at 642 V, +1.36 % at 1442 V; substrate -1.73 % at 642 V,
    +0.23 % at 1442 V."""
    r = _thresholds()
    p0 = r["paper"]["p_c_mesh"]
    t, s = r["tension"], r["substrate"]
    assert t["model"] == "tension" and t["model_params"] == {"tension": 0.5} and t["p_c_model_over_p_c"] == 1.5
    assert abs(t["p_c_mesh"] / p0 / 1.5 - 1) < 0.025
    assert abs(s["p_c_mesh"] / p0 / math.sqrt(2) - 1) < 0.025


def test_commands_take_the_model(tmp_path, capsys):
    from shellbuckle.cli import main

    assert main(["barrier", "--method", "saddle", "--gamma", "1e3", "--p-ratio", "0.7", "--model", "kappa6"]) == 2
    assert "kappa_6" in capsys.readouterr().err
    out = tmp_path / "c.csv"
    argv = ["shapes", "--gamma", "100", "--p-ratio", "0.7", "--vertices", "162", "--steps", "2", "--no-reverse",
            "--csv", str(out)]
    assert main(argv + ["--model", "tension", "--set", "tension=0.5"]) == 0
    assert "model tension" in capsys.readouterr().out
    rows_t = out.read_text().splitlines()
    assert main(argv) == 0
    rows_p = out.read_text().splitlines()
    assert len(rows_t) == len(rows_p) == 3 and rows_t[0] == rows_p[0]
    # the tension stiffens the shell: at the same indentation the enthalpy rises more (p/p_c(model) the same)
    assert float(rows_t[2].split(",")[2]) != float(rows_p[2].split(",")[2])
