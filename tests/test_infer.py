"""`sb.infer` (issue 24): the spectrum model against its pieces, fits recovering known moduli, uncertainties
against brute force, and bad input refused by name.

The sampler closed loop (tests/data/infer/sim_*.csv, research/infer_spectra.py) is in test_infer_closed_loop.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import shellbuckle as sb
from generated import classical as cl
from shellbuckle.errors import InputError
from shellbuckle.infer import fit as F
from shellbuckle.infer import spectrum_fit as SF
from shellbuckle.infer.spectrum_model import SpectrumModel, q_of_ell
from shellbuckle.simulate import spectrum as sp

# the sampler's units: R0 = 1, Y = 1, kappa = 1/gamma, kT = Tbar gamma^-3/2
GAMMA, TBAR = 1e3, 10.0
KAPPA, Y, KT = 1.0 / GAMMA, 1.0, TBAR * GAMMA**-1.5
ELL = np.arange(3, 15, dtype=float)


def _synthetic(theory, rel_err=0.01, seed=3, theta=None, **kw):
    m = SpectrumModel(KT, 1.0, theory=theory, **kw)
    u2 = m.u2(ELL, theta or {"kappa": KAPPA, "Y": Y})
    err = rel_err * u2
    obs = u2 + err * np.random.default_rng(seed).standard_normal(u2.size)
    return SF.SpectrumData(ELL.copy(), obs, err, KT, 1.0, 0.0, 1.0 / 3.0, False, "synthetic", [])


def test_bare_model_is_the_sphere_kernel_and_renormalized_tends_to_it_as_T_to_0():
    m = SpectrumModel(KT, 1.0, theory="bare")
    D = sp.sphere_kernel(ELL, KAPPA, Y, 1.0 / 3.0, 0.0, 1.0)
    assert np.array_equal(m.u2(ELL, {"kappa": KAPPA, "Y": Y}), KT / D)
    cold = SpectrumModel(KT * 1e-7, 1.0, theory="renormalized")
    rel = cold.u2(ELL, {"kappa": KAPPA, "Y": Y}) / (KT * 1e-7 / D) - 1
    assert np.abs(rel).max() < 1e-5  # one loop: the correction is O(Tbar)
    hot = SpectrumModel(KT, 1.0, theory="renormalized").u2(ELL, {"kappa": KAPPA, "Y": Y}) / (KT / D) - 1
    assert np.abs(hot).max() > 1e-2  # and at Tbar = 10 it is not small


def test_renormalized_moduli_are_the_flow_at_each_mode():
    """kappa_R(q_l) etc. against the recorded trajectory of sb.flow interpolated in s (compare.rg_spectrum)."""
    from shellbuckle.simulate import compare

    m = SpectrumModel(KT, 1.0, theory="renormalized")
    kR, YR, pR = m.moduli(ELL, KAPPA, Y)
    ref = compare.rg_spectrum(TBAR, GAMMA, 0.0, ELL)
    ok = np.isfinite(ref["kappa_R"])
    assert ok.sum() >= 10
    assert np.allclose(kR[ok] / KAPPA, ref["kappa_R"][ok], rtol=2e-3)  # interpolation between recorded steps
    assert np.allclose(YR[ok] / Y, ref["Y_R"][ok], rtol=2e-3)


def test_tension_is_the_tension_models_flow():
    """sigma through the effective pressure p - 2 sigma/R0 against the tension model's own kernels."""
    sigma = 0.3 * 2 * math.sqrt(KAPPA * Y)  # tension parameter tau = sigma R0/(2 sqrt(kappa Y)) = 0.3
    m = SpectrumModel(KT, 1.0, theory="renormalized")
    kR, YR, pR = m.moduli(ELL, KAPPA, Y, sigma)
    tr = sb.flow(TBAR, GAMMA, 0.0, model="tension", params={"tension": 0.3}, stop_at_buckling=False)
    x = q_of_ell(ELL, 1.0) / cl.qel_R0(GAMMA)
    s, order = -np.log(tr.x), np.argsort(-np.log(tr.x))
    k_ref = np.interp(-np.log(x), s[order], tr.k[order])
    P_ref = np.interp(-np.log(x), s[order], tr.P[order])
    assert np.allclose(kR / KAPPA, k_ref, rtol=2e-3)
    pc0 = cl.classical_pc(KAPPA, Y, 1.0)
    assert np.allclose(pR / pc0, P_ref - 0.3, atol=2e-3)  # p_R,eff = p_R - 2 sigma/R0


def test_jacobian_columns_against_exact_and_finite_differences():
    """kappa, Y columns (central differences) against the bare kernel's exact derivative; the sigma column
    (generated sensitivities) against central differences of the renormalized model."""
    th = {"kappa": KAPPA, "Y": Y, "sigma": 0.01}
    bare = SpectrumModel(KT, 1.0, theory="bare")
    J = bare.jacobian(ELL, th, ["kappa", "Y", "sigma"])
    u2 = bare.u2(ELL, th)
    Dk, DY, Dp = bare.partials(ELL)
    D = KT / u2
    assert np.allclose(J[:, 0], -u2 * KAPPA * Dk / D, rtol=1e-8)
    assert np.allclose(J[:, 1], -u2 * Y * DY / D, rtol=1e-8)
    assert np.allclose(J[:, 2], -u2 / D * (-2.0 * Dp), rtol=1e-10)
    ren = SpectrumModel(KT, 1.0, theory="renormalized")
    col = ren.du2_dsigma(ELL, th)
    h = 1e-5
    fd = (ren.u2(ELL, {**th, "sigma": th["sigma"] + h}) - ren.u2(ELL, {**th, "sigma": th["sigma"] - h})) / (2 * h)
    assert np.allclose(col, fd, rtol=2e-3)  # the sensitivities are few-digit (RK4 on the Hermite state)
    bare_col = bare.du2_dsigma(ELL, th)
    assert np.abs(col / bare_col - 1).max() > 1e-2  # the flow's response to sigma is not the bare one


@pytest.mark.parametrize("theory", ["bare", "renormalized"])
def test_fit_recovers_synthetic_moduli_within_errors(theory):
    r = sb.infer.spectrum(_synthetic(theory), theory=theory)
    for k, truth in (("kappa", KAPPA), ("Y", Y)):
        assert abs(r.estimates[k] - truth) < 3 * r.errors[k]
    assert r.pvalue > F.P_THRESHOLD and r.flags == []
    assert np.allclose(r.predict(q_of_ell(ELL, 1.0)), r.fitted, rtol=1e-9)  # no response column: the same


def test_bare_fit_of_renormalized_data_is_biased_and_flagged_by_its_own_chi2():
    d = _synthetic("renormalized", rel_err=0.003)
    bare = sb.infer.spectrum(d, theory="bare")
    ren = sb.infer.spectrum(d, theory="renormalized")
    assert abs(ren.estimates["Y"] - Y) < 3 * ren.errors["Y"]
    assert abs(bare.estimates["Y"] - Y) > 5 * bare.errors["Y"] or bare.flags == ["no_fit"]


def test_covariance_against_brute_force_chi2_profile():
    """Delta chi^2 = 1 along each parameter (others re-minimised) at the Jacobian's standard error: the
    bare model is linear in the moduli only through D, so this checks the Gaussian approximation too."""
    from scipy.optimize import minimize_scalar

    d = _synthetic("bare", rel_err=0.02, seed=5)
    r = sb.infer.spectrum(d, theory="bare")
    m = SpectrumModel(KT, 1.0, theory="bare")

    def chi2(th):
        return float(np.sum(((m.u2(d.ell, th) - d.u2) / d.err) ** 2))

    for name, other in (("kappa", "Y"), ("Y", "kappa")):
        for sgn in (+1, -1):
            fixed = r.estimates[name] + sgn * r.errors[name]
            best = minimize_scalar(lambda lo, n=name, o=other, f=fixed: chi2({n: f, o: math.exp(lo)}),
                                   bracket=(math.log(r.estimates[other]) - 0.01, math.log(r.estimates[other]) + 0.01))
            assert abs(best.fun - r.chi2 - 1.0) < 0.05


def test_emcee_posterior_is_seeded_and_agrees_with_laplace():
    pytest.importorskip("emcee")
    d = _synthetic("bare", seed=7)
    a = sb.infer.spectrum(d, theory="bare", posterior="emcee", seed=11, emcee_steps=400)
    b = sb.infer.spectrum(d, theory="bare", posterior="emcee", seed=11, emcee_steps=400)
    assert a.posterior == b.posterior
    for k in ("kappa", "Y"):
        med, lo, hi = (a.posterior[k][x] for x in ("median", "lo", "hi"))
        assert abs(med - a.estimates[k]) < 0.3 * a.errors[k]
        assert 0.7 < (hi - lo) / (2 * a.errors[k]) < 1.3


def test_degenerate_direction_of_buckling_at_T0():
    """At T = 0 only sqrt(kappa Y) enters p_c: the Fisher matrix has the direction ln kappa - ln Y unidentified."""
    R0 = np.array([1.0, 1.5, 2.0, 3.0])
    pc = np.array([cl.classical_pc(1e-3, 1.0, r) for r in R0])
    d = {"R0": R0, "kT": np.zeros(4), "p_c": pc, "err": 0.01 * pc, "si": False, "source": "T=0", "nu": 1 / 3,
         "ln_time_ratio": 1.0}
    r = sb.infer.buckling(d, start={"kappa": 2e-3, "Y": 0.7})
    assert "degenerate" in r.flags
    v = r.directions[0]["vector"]
    assert r.directions[0]["unidentified"] and abs(abs(v["kappa"]) - abs(v["Y"])) < 1e-6 and v["kappa"] * v["Y"] < 0
    assert math.isclose(math.sqrt(r.estimates["kappa"] * r.estimates["Y"]), math.sqrt(1e-3), rel_tol=1e-6)


def test_buckling_closed_loop_solver_pressures_with_noise():
    """p_c from the solver (dr) at known kappa, Y for four radii, 1 % seeded noise, fitted back."""
    from shellbuckle.infer import buckling_fit as B

    kappa, Ymod, kT = 1e-3, 1.0, 2.0 * 1e-3**1.5  # Tbar = 2 R0 (R0 = 1..4), gamma = 1e3 R0^2
    R0 = np.array([1.0, 1.6, 2.5, 4.0])
    kTs = np.full(R0.size, kT)
    truth = B.BucklingModel("dr", 1 / 3, 1.0).p_c(R0, kTs, {"kappa": kappa, "Y": Ymod})
    err = 0.01 * truth
    obs = truth + err * np.random.default_rng(2).standard_normal(R0.size)
    d = {"R0": R0, "kT": kTs, "p_c": obs, "err": err, "si": False, "source": "synthetic", "nu": 1 / 3,
         "ln_time_ratio": 1.0}
    r = sb.infer.buckling(d, criterion="dr", start={"kappa": 2 * kappa, "Y": 0.6 * Ymod})
    assert r.pvalue > F.P_THRESHOLD and "no_fit" not in r.flags
    for k, t in (("kappa", kappa), ("Y", Ymod)):
        assert abs(r.estimates[k] - t) < 3 * r.errors[k]
    assert r.errors["Y"] / Ymod < 0.5  # the thermal reduction identifies kappa/Y here


def _write(tmp_path, text, name="s.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


GOOD = "# kT = 3.1622776601683795e-05\n# R0 = 1\nl,u2,u2_err\n" + "".join(
    f"{int(l)},{float(u)!r},{0.01 * float(u)!r}\n" for l, u in zip(ELL, KT / 10 / sp.sphere_kernel(ELL, KAPPA, Y, 1 / 3,
                                                                                                     0.0)))


@pytest.mark.parametrize("text, match", [
    (GOOD.replace("u2_err", "sd"), "missing column 'u2_err' or 'err'"),
    (GOOD.replace("l,u2", "mode,u2"), "missing column 'l' or 'q'"),
    (GOOD.replace("\n3,", "\n3,-"), "column 'u2' row 1 .* must be > 0"),
    (GOOD.replace("# R0 = 1", "# R0 = 1 um"), "units that do not fit"),
    (GOOD.replace("# kT = 3.1622776601683795e-05", "# kT = 3e-5 m").replace("# R0 = 1", "# R0 = 1 m")
     .replace("u2,u2_err", "u2 [m^2],u2_err [m^2]"), "kT: unit 'm' has the dimension"),
    ("# kT = 1\n# R0 = 1\nl,u2,u2_err\n3,1,0.1\n4,1,0.1\n", "too few points: 2 for 2 parameters"),
    (GOOD.replace("\n3,", "\n3.5,"), "whole numbers"),
], ids=["no-error-column", "no-mode-column", "negative-variance", "mixed-units", "wrong-dimension", "too-few",
        "non-integer-l"])
def test_bad_spectrum_files_are_named_input_errors(tmp_path, text, match):
    with pytest.raises(InputError, match=match):
        sb.infer.spectrum(_write(tmp_path, text), theory="bare")


def test_renormalized_refuses_l2(tmp_path):
    with pytest.raises(InputError, match="no moduli at l = 2"):
        sb.infer.spectrum(_write(tmp_path, GOOD.replace("u2_err\n", "u2_err\n2,4e-5,4e-7\n")), theory="renormalized",
                          lmin=2)


def test_units_round_trip_physical_and_reduced(tmp_path):
    """The same spectrum in nm^2, um and J (pint) and in reduced units gives the same moduli, converted."""
    pytest.importorskip("pint")
    R0, kappa, Ymod, kT = 3.9e-6, 2e-19, 24e-6, 1.380649e-23 * 310
    u2 = kT / (R0**2 * sp.sphere_kernel(ELL, kappa, Ymod, 1 / 3, 0.0, R0))
    rows = "".join(f"{int(l)},{float(u) * 1e18!r},{0.01 * float(u) * 1e18!r}\n" for l, u in zip(ELL, u2))
    si = _write(tmp_path, f"# temperature = 310 K\n# R0 = 3.9 um\nl,u2 [nm^2],u2_err [nm^2]\n{rows}", "si.csv")
    r = sb.infer.spectrum(si, theory="bare")
    assert math.isclose(r.estimates["kappa"], kappa, rel_tol=1e-6) and math.isclose(r.estimates["Y"], Ymod,
                                                                                    rel_tol=1e-6)
    # reduced: lengths R0, energies kappa
    red = "".join(f"{int(l)},{float(u) / R0**2!r},{0.01 * float(u) / R0**2!r}\n" for l, u in zip(ELL, u2))
    r2 = sb.infer.spectrum(_write(tmp_path, f"# kT = {kT / kappa!r}\n# R0 = 1\nl,u2,u2_err\n{red}", "r.csv"),
                           theory="bare")
    assert math.isclose(r2.estimates["Y"] * kappa / R0**2, Ymod, rel_tol=1e-6)


def test_cli_exit_codes(tmp_path, capsys):
    from shellbuckle.cli import main

    good = _write(tmp_path, GOOD)
    assert main(["infer", "spectrum", good, "--theory", "bare", "--json"]) == 0
    bad = _write(tmp_path, GOOD.replace("u2_err", "sd"), "bad.csv")
    assert main(["infer", "spectrum", bad]) == 2
    assert "missing column" in capsys.readouterr().err
    # a spectrum no parameter set fits: the l = 3 mode three times too soft
    lines = GOOD.splitlines()
    l3 = lines[3].split(",")
    lines[3] = ",".join([l3[0], repr(3 * float(l3[1])), l3[2]])
    nofit = _write(tmp_path, "\n".join(lines) + "\n", "nofit.csv")
    assert main(["infer", "spectrum", nofit, "--theory", "bare"]) == 5
    assert "no_fit" in capsys.readouterr().err
    assert main(["infer", "spectrum", nofit, "--theory", "bare", "--best-effort"]) == 0


def test_tension_fit_recovers_sigma():
    """model="tension": kappa, Y and sigma from a renormalized spectrum with tension (sigma column: sensitivities)."""
    ell = np.arange(3, 21, dtype=float)
    kT, sigma = 5 * GAMMA**-1.5, 0.004
    u2 = SpectrumModel(kT, 1.0, theory="renormalized").u2(ell, {"kappa": KAPPA, "Y": Y, "sigma": sigma})
    err = 0.01 * u2
    d = SF.SpectrumData(ell, u2 + err * np.random.default_rng(0).standard_normal(ell.size), err, kT, 1.0, 0.0,
                        1 / 3, False, "tension", [])
    r = sb.infer.spectrum(d, model="tension")
    for k, t in (("kappa", KAPPA), ("Y", Y), ("sigma", sigma)):
        assert abs(r.estimates[k] - t) < 3 * r.errors[k]
    assert r.errors["sigma"] < 0.5 * sigma and r.flags == []


def test_buckling_model_takes_the_shell_model():
    """A shell model's p_c enters the buckling fit: with a fixed tension tau every RG criterion's p_c shifts by
    exactly tau p_c(0) (docs/notes/models.md), at T = 0 too (the model's classical p_c)."""
    from shellbuckle.infer.buckling_fit import BucklingModel

    kappa, Y = 1e-19, 1e-5
    R0 = np.array([2e-6, 5e-6])
    kT = np.array([4.1e-21, 0.0])
    th = {"kappa": kappa, "Y": Y}
    paper = BucklingModel("kn", 1 / 3, 1.0).p_c(R0, kT, th)
    tens = BucklingModel("kn", 1 / 3, 1.0, shell_model="tension", model_params={"tension": 0.5}).p_c(R0, kT, th)
    pc0 = np.array([cl.classical_pc(kappa, Y, r) for r in R0])
    np.testing.assert_allclose(tens - paper, 0.5 * pc0, rtol=1e-5)
    assert paper[1] == pytest.approx(pc0[1], rel=1e-15)
    with pytest.raises(InputError, match="tension"):
        BucklingModel("kn", 1 / 3, 1.0, shell_model="tension", model_params={"tension": 1e9})
