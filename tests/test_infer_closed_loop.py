"""Closed loop of `sb.infer.spectrum` on the project's own sampler (issue 24): spectra simulated at known kappa, Y
(tests/data/infer/sim_g*_t*.csv, research/infer_spectra.py: 642-vertex icosphere, 3 seeds x 40000 steps, p = 0)
fitted back under both theories, and the red-blood-cell worked example (research/infer_rbc.py).

The sampler's mesh is far from the continuum kernel at high l (its harmonic spectrum over the continuum one,
the file's ``response`` column, reaches 1.6-1.8 at l = 14); the fits use that transfer function, and the mesh
window l <= lmax (mesh_lmax: every mode up to it within MESH_TOL of 1; l <= 7 at gamma = 1e3, l <= 9 at 1e4) is
where the mesh's error is small.  The measured numbers are in docs/infer.md.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import shellbuckle as sb
from shellbuckle.infer import fit as F
from shellbuckle.infer import spectrum_fit as SF

HERE = os.path.join(os.path.dirname(__file__), "data", "infer")
POINTS = [(1e3, 1.0), (1e3, 10.0), (1e4, 1.0), (1e4, 10.0)]
MESH_TOL = 0.15


def _path(gamma, tbar):
    return os.path.join(HERE, f"sim_g{gamma:g}_t{tbar:g}.csv")


def _pulls(r, gamma):
    """(estimate - truth)/error for kappa (truth 1/gamma) and Y (truth 1)."""
    return (r.estimates["kappa"] - 1 / gamma) / r.errors["kappa"], (r.estimates["Y"] - 1.0) / r.errors["Y"]


def mesh_lmax(gamma, tbar) -> int:
    d = SF.read(_path(gamma, tbar))
    bad = np.abs(d.response - 1) >= MESH_TOL
    return int(d.ell[np.argmax(bad)] - 1) if bad.any() else int(d.ell.max())


def test_mesh_window():
    assert [mesh_lmax(g, t) for g, t in POINTS] == [7, 7, 9, 9]  # docs/infer.md quotes these windows


@pytest.mark.parametrize("gamma, tbar", POINTS)
def test_renormalized_fit_recovers_Y_in_the_mesh_window_and_the_bare_fit_is_biased(gamma, tbar):
    lmax = mesh_lmax(gamma, tbar)
    ren = sb.infer.spectrum(_path(gamma, tbar), theory="renormalized", lmax=lmax)
    bare = sb.infer.spectrum(_path(gamma, tbar), theory="bare", lmax=lmax)
    _, pull_Y = _pulls(ren, gamma)
    assert abs(pull_Y) < 2.0
    _, bare_pull_Y = _pulls(bare, gamma)
    assert bare.estimates["Y"] < 1.0 and abs(bare.estimates["Y"] - 1) > abs(ren.estimates["Y"] - 1)
    if tbar == 10.0:  # the thermal softening of Y the bare theory reads as a smaller modulus
        assert bare.estimates["Y"] < 0.85 and bare_pull_Y < -10


@pytest.mark.parametrize("gamma", [1e3, 1e4])
def test_renormalized_kappa_is_recovered_at_tbar_1_and_biased_low_at_tbar_10(gamma):
    """kappa: the sampler shows less stiffening than one loop (docs/notes/simulation/results.md), so the
    renormalized fit puts kappa low at Tbar = 10, by more than its error."""
    cold = sb.infer.spectrum(_path(gamma, 1.0), theory="renormalized", lmax=mesh_lmax(gamma, 1.0))
    hot = sb.infer.spectrum(_path(gamma, 10.0), theory="renormalized", lmax=mesh_lmax(gamma, 10.0))
    assert abs(_pulls(cold, gamma)[0]) < 2.0
    assert _pulls(hot, gamma)[0] < -5 and hot.estimates["kappa"] * gamma < 0.92


def test_whole_spectrum_at_tbar_10_is_fitted_by_neither_theory():
    """Over l = 3..14 the sampler's spectrum at Tbar = 10 is described by neither theory: both are flagged."""
    for gamma in (1e3, 1e4):
        for theory in ("bare", "renormalized"):
            r = sb.infer.spectrum(_path(gamma, 10.0), theory=theory)
            assert r.flags[:1] == ["no_fit"] and r.pvalue < F.P_THRESHOLD


def test_without_the_mesh_transfer_function_no_fit():
    d = SF.read(_path(1e3, 1.0))
    d.response = None
    r = sb.infer.spectrum(d, theory="bare")
    assert "no_fit" in r.flags and r.estimates["kappa"] * 1e3 < 0.7  # the mesh's soft high-l modes


def test_red_blood_cell_worked_example():
    """Synthetic flicker spectrum of the scene red_blood_cell_flicker (renormalized theory at the truth, 2 %
    errors, in nm^2): the renormalized fit recovers the scene's moduli; the bare fit passes its chi^2 test but
    is biased by many of its errors."""
    path = os.path.join(HERE, "rbc_flicker.csv")
    scene = sb.Scene.from_toml(os.path.join(os.path.dirname(sb.__file__), "scenes", "data",
                                            "red_blood_cell_flicker.toml"))
    ren = sb.infer.spectrum(path, theory="renormalized")
    bare = sb.infer.spectrum(path, theory="bare")
    for k, truth in (("kappa", scene.shell.kappa), ("Y", scene.shell.Y)):
        assert abs(ren.estimates[k] - truth) < 3 * ren.errors[k]
        assert abs(bare.estimates[k] - truth) > 5 * bare.errors[k]
    assert ren.units == {"kappa": "J", "Y": "N/m"} and bare.pvalue > F.P_THRESHOLD
