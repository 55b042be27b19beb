"""Barrier models: symbolic derivation (tier 1), kernels vs SymPy/mpmath (tier 2), physics (tier 3)."""

from __future__ import annotations

import math
import random
import re
import warnings
import zlib

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from scipy.optimize import brentq, minimize_scalar

import generated.barrier as gb
from derive import barrier as db
from shellbuckle.barrier import fits as sb

CPOG = gb.c_pog_paper()
V0 = 4 * math.pi / 3


@pytest.fixture(scope="module")
def deriv():
    return db.derivation()


# ---------------------------------------------------------------- tier 1: exact symbolic
def test_printed_forms_follow_from_the_model(deriv):
    c = deriv.checks
    for name in (
        "Usph_small_matches_print",
        "psph_matches_print",
        "path_linear_in_eps",
        "leading_order_independent_of_A",
        "correction_is_KA2sigma2",
        "f0_is_maximum",
        "a_nu_matches_print",
        "dimple_scaling_gamma^-1_x^-4",
        "saddle_at_ub_eq_u_i",
        "saddle_indentation_eq_barrier",
        "Vcu_matches_print",
        "DeltaVpre_matches_print",
        "maxwell_4/3_leading_order",
        "over_kT_gamma_free_at_3/2",
        "pogorelov_over_kT_gamma_free",
        "bcT1_matches_print",
    ):
        assert c[name] is True, name


def test_generation_refuses_a_barrier_derivation_whose_identity_fails(deriv, monkeypatch):
    """The pipeline checks REQUIRED_CHECKS itself: one failed identity, and barrier.py is not produced."""
    from derive.model import ModelError

    db.verify(deriv)  # the real derivation passes
    for name in db.REQUIRED_CHECKS:
        broken = db.Derivation(results=deriv.results, checks={**deriv.checks, name: False})
        monkeypatch.setattr(db, "derivation", lambda broken=broken: broken)
        with pytest.raises(ModelError, match=re.escape(name)):
            db.generated_module()


def test_a_nu_exact_and_independent_of_A(deriv):
    nu, cp = db.nu, db.c_pog
    transcribed = sp.Integer(27) ** 2 / (sp.pi**3 * 2**20) * cp**4 / (1 - nu**2)
    assert sp.cancel(deriv.results["pogorelov_a"].expr - transcribed) == 0
    assert sp.diff(deriv.results["barrier_pogorelov"].expr, db.A) == 0
    # the A-dependent correction vanishes only for A = 0 (the path through the saddle)
    corr = deriv.results["path_correction"].expr
    assert corr.subs(db.A, 0) == 0 and corr.subs({db.A: 1, db.nu: 0, db.x: 1, db.gamma: 1, db.c_pog: 1}) > 0
    assert round(float(transcribed.subs({cp: db.C_POG_PAPER, nu: 0})), 2) == float(db.A_NU_PRINTED)


def test_vcu_prefactor(deriv):
    pref = deriv.checks["Vcu_prefactor_value"]
    assert f"{pref:.2f}" == f"{float(db.VCU_PREFACTOR_PRINTED):.2f}"
    assert abs(pref - 5.0527118727) < 1e-9  # 5 (27 c/(128 pi))^(4/5), c = 15.09
    assert deriv.checks["Vcu_indentation_fraction"] == sp.Rational(1, 5)


def test_pcu_and_maxwell(deriv):
    assert deriv.checks["pcu_gamma_exponent"] == sp.Rational(-1, 4)
    x_cu = deriv.results["unbuckling_pressure_ratio"].expr
    ref = 9 * db.c_pog / (64 * sp.pi) * (1 - db.nu**2) ** sp.Rational(-1, 4) * db.gamma ** sp.Rational(-1, 4)
    assert db.same_monomial(x_cu, ref)
    assert deriv.checks["maxwell_first_correction"].subs({db.nu: 0.3, db.gamma: 100, db.c_pog: CPOG}) > 0


# ---------------------------------------------------------------- tier 2: kernels vs source
RANGES = {
    "p_ratio": (0.03, 1.3),
    "gamma": (10.0, 1e7),
    "nu": (-0.9, 0.9),
    "c_pog": (5.0, 20.0),
    "u": (1e-4, 0.9),
    "u_b": (0.0, 1.0),
    "tbar": (1e-2, 1e4),
    "ln_time_ratio": (0.1, 50.0),
    "f_nu_value": (0.5, 2.0),
    "f_p_value": (1e-3, 1e3),
    "alpha": (1.4, 1.6),
}
LOG_ARGS = {"gamma", "tbar", "f_p_value", "u"}


def _draw(rng, name, point):
    lo, hi = RANGES[name]
    if name == "u_b":  # the pre-compression below the total deficit
        return rng.uniform(0.0, point["u"])
    return math.exp(rng.uniform(math.log(lo), math.log(hi))) if name in LOG_ARGS else rng.uniform(lo, hi)


def _abs_terms(e):
    """The expression with every sum replaced by the sum of absolute values: the scale of rounding."""
    return e.replace(lambda q: q.is_Add, lambda q: sp.Add(*[sp.Abs(a) for a in q.args]))


@pytest.mark.parametrize("spec", db.kernel_specs(), ids=lambda s: s.name)
def test_kernel_matches_sympy_at_30_digits(spec):
    kern = getattr(gb, spec.name)
    rng = random.Random(zlib.crc32(spec.name.encode()))
    order = sorted(spec.args, key=lambda a: a.name != "u")  # u before u_b
    with mp.workdps(30):
        funcs = [sp.lambdify(spec.args, e, modules="mpmath") for _, e in spec.outputs]
        scales = [sp.lambdify(spec.args, _abs_terms(e), modules="mpmath") for _, e in spec.outputs]
        for _ in range(25 if spec.args else 1):
            point = {}
            for a in order:
                point[a.name] = _draw(rng, a.name, point)
            args = [point[a.name] for a in spec.args]
            got = kern(*args)
            got = got if isinstance(got, tuple) else (got,)
            for g, f, s in zip(got, funcs, scales):
                exact = f(*[mp.mpf(v) for v in args])
                scale = s(*[mp.mpf(v) for v in args])
                assert abs(g - exact) <= 1e-12 * abs(exact) + 1e-15 * abs(scale), (spec.name, point, g, exact)


# ---------------------------------------------------------------- tier 3: physics
def _path_barrier(x, gamma, nu, A):
    """max over w of the enthalpy along (u_i, u_i) + w(-A, 1), numerically from the kernels."""
    ui = gb.sphere_volume_deficit(x, gamma, nu)
    F0 = gb.enthalpy(x, ui, ui, gamma, nu, CPOG)

    def F(w):
        return gb.enthalpy(x, ui - A * w, ui + w, gamma, nu, CPOG) - F0

    wmax = gb.barrier_dimple_volume(x, gamma, nu, CPOG) / (1 + A)
    res = minimize_scalar(
        lambda w: -F(w),
        bounds=(1e-3 * wmax, min(10 * wmax, ui / max(A, 1e-9))),
        method="bounded",
        options={"xatol": 1e-14 * wmax},
    )
    return -res.fun


@pytest.mark.parametrize("x,nu", [(0.3, 0.3), (0.6, 0.0), (0.5, 0.45)])
def test_barrier_equals_path_maximum(x, nu):
    gamma = 1e6
    fb = gb.barrier_pogorelov(x, gamma, nu, CPOG)
    assert abs(_path_barrier(x, gamma, nu, 0.0) / fb - 1) < 1e-8  # exact along A = 0
    for A in (0.5, 2.0):
        rel = _path_barrier(x, gamma, nu, A) / fb - 1
        assert 0 < rel < 0.05  # higher, by O(gamma^-1/2)
    assert abs(fb - gb.pogorelov_a(nu, CPOG) * gamma**-1.5 * x**-3) < 1e-12 * fb


def test_unbuckling_volume_is_where_a_second_minimum_appears():
    gamma, nu = 1e4, 0.3
    u_cu = gb.unbuckling_volume(gamma, nu, CPOG)

    def n_interior_minima(u):
        ub = np.linspace(0, u, 200001)[1:-1]
        U = gb.sphere_energy_small(ub, nu) + gb.pogorelov_energy(u - ub, gamma, nu, CPOG)
        return int(np.sum((U[1:-1] < U[:-2]) & (U[1:-1] < U[2:])))

    assert n_interior_minima(1.02 * u_cu) == 1
    assert n_interior_minima(0.98 * u_cu) == 0


def test_unbuckling_and_maxwell_pressure():
    nu = 0.3
    for gamma in (1e4, 1e8, 1e12):
        h = 1e-6
        dU = (gb.pogorelov_energy(1 + h, gamma, nu, CPOG) - gb.pogorelov_energy(1 - h, gamma, nu, CPOG)) / (2 * h)
        x_cu = dU / V0 / (4 * gamma**-0.5)
        assert abs(x_cu / gb.unbuckling_pressure_ratio(gamma, nu, CPOG) - 1) < 1e-8

        def dF(x):  # buckled (u = 1, ub = 0) minus compressed sphere
            ui = gb.sphere_volume_deficit(x, gamma, nu)  # noqa: B023 - called at once, inside the loop
            return gb.enthalpy(x, 0.0, 1.0, gamma, nu, CPOG) - gb.enthalpy(x, ui, ui, gamma, nu, CPOG)  # noqa: B023 - called at once, inside the loop

        x_c1 = brentq(dF, 0.5 * x_cu, 3 * x_cu, xtol=1e-16)
        ratio = x_c1 / x_cu
        assert 4 / 3 < ratio < 4 / 3 * (1 + 2 * CPOG / math.pi * gamma**-0.75)
    assert abs(x_c1 / gb.maxwell_pressure_ratio(gamma, nu, CPOG) - 1) < 1e-6


def test_literal_fit_jumps_and_zero():
    fa = db.fit_analysis()
    b1, b2, b3, x0 = gb.f_p_num_breakpoints()
    sizes = [float(j["jump"]) for j in fa["jumps"]]
    for b, size in zip((b1, b2, b3), sizes):
        left, right = gb.f_p_num(b), gb.f_p_num(math.nextafter(b, 2.0))
        assert abs((right - left) - size) < 1e-9 * abs(left)
    assert sizes[0] > 0 > sizes[1] and sizes[2] < 0  # up at 0.198, down at 0.418 and 0.910
    assert max(abs(float(j["relative"])) for j in fa["jumps"]) < 0.0021
    assert 0.99 < x0 < 1.0 and abs(gb.f_p_num_branches(x0)[3]) < 1e-12
    assert gb.f_p_num(x0) == 0.0 and gb.f_p_num(1.0) == 0.0 and gb.f_p_num_branches(1.0)[3] < 0
    # x0 < 1 is within the rounding of the printed 7-digit coefficients
    assert float(fa["x0_uncertainty"]) > 1 - x0


def test_continuous_variant_is_continuous_and_close():
    for c in gb.f_p_num_continuous_breakpoints()[:3]:
        lo, hi = gb.f_p_num_continuous(c), gb.f_p_num_continuous(math.nextafter(c, 2.0))
        assert abs(hi - lo) < 1e-10 * lo
    xs = np.linspace(0.05, 0.99, 2001)
    rel = [abs(gb.f_p_num_continuous(v) / gb.f_p_num(v) - 1) for v in xs]
    assert max(rel) < 0.003


def test_each_branch_is_decreasing_on_its_interval():
    edges = (0.01,) + gb.f_p_num_breakpoints()
    for i in range(4):
        xs = np.linspace(edges[i], edges[i + 1], 3001)
        vals = np.array([gb.f_p_num_branches(v)[i] for v in xs])
        assert np.all(np.diff(vals) < 0), i


def test_app_within_20_percent_of_num_scaling_function_only():
    xs = np.linspace(0.05, 0.95, 4001)
    ratio = np.array([gb.f_p_app(v) / gb.f_p_num(v) for v in xs])
    dev = np.max(np.abs(ratio - 1))
    assert dev <= float(db.APP_TOLERANCE_PRINTED)  # the claim holds for f_p,app vs f_p,num: 17.4 %
    assert 0.17 < dev < 0.18
    # against the full Eq. (eq:FBarrnum) with f_nu gamma^-1.52 (gamma = 1e4, nu = 0.3 as in the figure) it fails
    full = np.array([sb.barrier(v, 1e4, 0.3) for v in xs])
    app = np.array([sb.barrier(v, 1e4, 0.3, model="app") for v in xs])
    assert np.max(np.abs(app / full - 1)) > 0.35


def test_small_p_exponent():
    exponent = -float(db.FNUM_TERMS[0][1][1][1])
    assert abs(exponent - float(db.SMALL_P_EXPONENT_PRINTED)) < 0.02
    for v in (0.01, 0.05, 0.1):
        slope = math.log(gb.f_p_num(v * 1.001) / gb.f_p_num(v / 1.001)) / math.log(1.001**2)
        assert abs(-slope - float(db.SMALL_P_EXPONENT_PRINTED)) < 0.02


def test_app_near_one_coefficient_is_not_1_44():
    lim = sp.limit(db.F_P_APP_RAW / (1 - db.x) ** 2, db.x, 1)
    assert abs(float(lim) - 1.44 * 35.1) < 1e-9
    assert float(lim) / float(db.TBAR_NEAR_ONE_PRINTED) > 30


# ---------------------------------------------------------------- shellbuckle.barrier.fits API
def test_models_and_exponents():
    x, gamma, nu = 0.4, 1e5, 0.3
    assert sb.barrier(x, gamma, nu) == pytest.approx(gb.f_nu(nu) * gamma**-1.52 * gb.f_p_num(x), rel=1e-13)
    assert sb.barrier(x, gamma, nu, dimples=2) == pytest.approx(2 * sb.barrier(x, gamma, nu), rel=1e-15)
    assert sb.barrier(x, gamma, nu, exponent=1.5) / sb.barrier(x, gamma, nu) == pytest.approx(gamma**0.02)
    kT15 = sb.barrier_over_kT(x, 10.0, nu)
    kT152 = sb.barrier_over_kT(x, 10.0, nu, exponent=1.52, gamma=gamma)
    assert kT152 / kT15 == pytest.approx(gamma**-0.02, rel=1e-12)
    # F_B/kT = (F_B/Y R0^2) gamma^(3/2)/Tbar
    assert kT152 == pytest.approx(sb.barrier(x, gamma, nu) * gamma**1.5 / 10.0, rel=1e-12)
    assert sb.kramers_time_ratio(x, 10.0, nu) == pytest.approx(math.exp(kT15))
    assert sb.barrier(0.0, gamma, nu) == math.inf
    assert sb.barrier(1.2, gamma, nu, model="app") == 0.0
    arr = sb.barrier(np.array([0.2, 0.5]), gamma, nu, model="pogorelov")
    assert arr.shape == (2,) and arr[0] / arr[1] == pytest.approx(2.5**3)


@pytest.mark.parametrize(
    "kw,match",
    [
        (dict(nu=1.0), "nu = 1.0"),
        (dict(nu=-1.2), "-1 < nu < 1"),
        (dict(p_ratio=-0.1), "p_ratio = -0.1"),
        (dict(gamma=0.0), "gamma = 0.0"),
        (dict(model="x"), "model = 'x'"),
        (dict(exponent=1.6), "exponent"),
        (dict(model="app", exponent=1.52), "exponent"),
        (dict(dimples=0), "dimples"),
    ],
)
def test_errors_name_field_value_range(kw, match):
    args = dict(p_ratio=0.5, gamma=1e4, nu=0.3)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        sb.barrier(**args)


def test_warning_outside_fit_range():
    with pytest.warns(UserWarning, match="nu <= 0.5"):
        sb.barrier(0.5, 1e4, 0.6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb.barrier(0.5, 1e4, 0.6, model="pogorelov")
    with pytest.raises(ValueError, match="gamma = None"):
        sb.barrier_over_kT(0.5, 1.0, 0.3, exponent=1.52)


def test_evolver_command_renders_a_datafile_without_the_evolver(tmp_path, capsys):
    """`python -m shellbuckle.cli.evolver --write DIR` (the command moved out of barrier/evolver.py) writes
    shell.fe and run.cmd and prints the mesh's metadata as JSON."""
    import json

    pytest.importorskip("jinja2")
    from shellbuckle.cli import evolver as cli_evolver

    assert cli_evolver.main(["--gamma", "1e3", "--refinements", "2", "--write", str(tmp_path)]) == 0
    meta = json.loads(capsys.readouterr().out)
    assert meta["n_vertices"] == 194  # cube, 2 refinements: 3 * 4^3 + 2
    assert (tmp_path / "run.cmd").read_text() == "run_barrier()\nquit\n"
    assert "PRESSURE" in (tmp_path / "shell.fe").read_text()
