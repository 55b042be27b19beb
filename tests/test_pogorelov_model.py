"""A model's Pogorelov barrier (derive/pogorelov_model.py, shellbuckle/barrier/model_pogorelov.py): checks (issue 22).

Against the paper's closed form (tension shift, the K -> 0 and tau -> 0 limits), against brute force (quadrature of
the declared surface density on the exact Pogorelov shape; the 2D saddle of the generated enthalpy; the substrate's
barrier onset from the cubic's discriminant), monotonicity, the activation p_c and the kappa6 refusal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from derive.models import BUILTIN
from derive.pogorelov_model import model_barrier
from derive.surface import AREA_STRAIN, RADIAL, VOLUME
from generated import barrier as gb
from shellbuckle import api
from shellbuckle.barrier import model_pogorelov as mp
from shellbuckle.errors import InputError

NU = 1.0 / 3.0
C = gb.c_pog_paper()
A_NU = gb.pogorelov_a(NU, C)


def test_tension_shift_identity_derived_and_numerical():
    R = model_barrier(BUILTIN["tension"]())
    assert R.checks["shift_identity"] is True
    tau, kR, yR = sp.Symbol("param_tension", real=True), sp.Symbol("k_R", positive=True), sp.Symbol("y_R", positive=True)
    assert sp.simplify(R.x_shift - tau / sp.sqrt(kR * yR)) == 0
    for tension in (0.5, 2.0):
        mb = mp.bind("tension", {"tension": tension})
        for x in (tension + 0.2, tension + 0.5, tension + 0.9):
            paper = gb.barrier_pogorelov(x - tension, 1e5, NU, C)  # F_B,paper(x - tau)
            closed = mp.barrier(mb, x, 1e5, NU)
            numeric = mp._h_max_numeric(mb, x, NU, 1.0, 1.0) * 1e5**-1.5  # the generic path, no closed form
            assert closed == pytest.approx(paper, rel=1e-13)
            assert numeric == pytest.approx(paper, rel=1e-12)
        assert math.isinf(mp.barrier(mb, tension * 0.99, 1e5, NU))  # p below the tension's 2 sigma/R0: no barrier


def _shape_integral(w, delta, theta_c):
    """int w(a, v, rho) dA0 over the exact shape: sphere compressed to 1 - delta, the cap theta < theta_c mirrored in
    its base plane (material points keep their polar angle); a, v, rho from the geometry (units R0 = 1)."""
    R = 1.0 - delta
    zb = R * math.cos(theta_c)

    def density(th, cap):
        r, rp = R * math.sin(th), R * math.cos(th)
        z, zp = (2 * zb - R * math.cos(th), R * math.sin(th)) if cap else (R * math.cos(th), -R * math.sin(th))
        a = r * math.hypot(rp, zp) / math.sin(th) - 1.0
        v = r * (z * rp - r * zp) / (3.0 * math.sin(th)) - 1.0 / 3.0  # the cone to the centre, per reference area
        rho = math.hypot(r, z) - R  # RADIAL: from the uniformly compressed sphere (derive/surface.py)
        return w(a, v, rho) * 2 * math.pi * math.sin(th)

    opts = dict(epsabs=0.0, epsrel=1e-13, limit=200)
    cap = quad(lambda t: density(t, True), 0.0, theta_c, **opts)[0]
    rest = quad(lambda t: density(t, False), theta_c, math.pi, **opts)[0]
    plain = quad(lambda t: density(t, False), 0.0, theta_c, **opts)[0]
    return rest + plain, cap - plain  # (compression, dimple)


@pytest.mark.parametrize("name,params", [("substrate", {"K": 1.0}), ("tension", {"tension": 0.5})])
def test_surface_energy_against_quadrature(name, params):
    """The truncated energy of the generated kernel against the quadrature of the declared density on the exact
    shape: relative error of first order in eps = delta/R0 ~ d/R0 (the orders dropped)."""
    model = BUILTIN[name]()
    c = next(c for c in model.couplings if c.surface not in ("shell", None))
    mb = mp.bind(name, params)
    errs = []
    for eps in (1e-2, 1e-3):
        gamma = eps**-2
        val = float(c.value.subs({sp.Symbol(k, real=True): v for k, v in params.items()})
                    .subs({sp.Symbol("kappa", positive=True): 1 / gamma, sp.Symbol("Y", positive=True): 1,
                           sp.Symbol("R0", positive=True): 1}))
        wf = sp.lambdify((AREA_STRAIN, VOLUME, RADIAL), c.surface.subs({c.symbol: val, sp.Symbol("R0", positive=True): 1}))
        delta, depth = 0.7 * eps, 1.3 * eps
        theta_c = math.acos(1.0 - depth / (2 * (1.0 - delta)))
        comp_q, dimple_q = _shape_integral(wf, delta, theta_c)
        comp, dimple = mb.module.surface_energy(delta, depth, gamma, 1.0, 1.0, *mb.params)
        errs.append(abs(dimple - dimple_q) / abs(dimple_q))
        if name == "substrate":  # measured from the compressed sphere: no compression energy at all
            assert comp == 0.0 and abs(comp_q) < 1e-20
        else:  # dropped: the tension's -4 pi sigma delta^2, relative sigma/Y to U_sph (the module doc)
            assert comp == 0.0 and comp_q == pytest.approx(-4 * math.pi * val * delta**2, rel=5 * eps)
    assert errs[1] < 1e-2 and errs[1] < 0.2 * errs[0]  # first-order convergence to the quadrature


def test_paper_limits_K_and_tau_to_zero():
    for name, params in (("substrate", {"K": 0.0}), ("tension", {"tension": 0.0})):
        mb = mp.bind(name, params)
        for x in (0.2, 0.5, 0.79):
            assert mp._h_max_numeric(mb, x, NU, 1.0, 1.0) == pytest.approx(A_NU / x**3, rel=1e-12)
    mb = mp.bind("substrate", {"K": 1e-9})
    for x in (0.2, 0.5):
        assert mp.h_max(mb, x, NU) == pytest.approx(A_NU / x**3, rel=1e-7)


def test_substrate_onset_from_the_cubic():
    """h = c s^3 - b s^4 + e s^6 (s = sigma^(1/4)): a maximum exists iff dh/ds's cubic has a positive root, i.e.
    b^(3/2) >= (9/8) c sqrt(9 e/2); the generated h and the scan must agree on where the barrier appears."""
    for K in (0.3, 1.0, 4.0):
        mb = mp.bind("substrate", {"K": K})
        c = C / ((1 - NU) * (1 + NU)) ** 0.25
        e = 8 * math.sqrt(6) * math.pi * K / 27
        x_on = (9 / 8 * c * math.sqrt(4.5 * e)) ** (2 / 3) / (16 * math.pi / 3)  # RADIAL: no load sharing
        assert math.isinf(mp.h_max(mb, x_on * (1 - 1e-9), NU))
        assert math.isfinite(mp.h_max(mb, x_on * (1 + 1e-9), NU))
        x, flags = mp.activation_x(mb, 1e3, NU)  # a large target: p_c at the onset
        assert x == pytest.approx(x_on, rel=1e-12) and flags == ["in_jump"]


def test_barrier_decreases_with_pressure():
    for name, params, xs in (("substrate", {"K": 0.1}, np.linspace(0.6, 2.0, 15)),
                             ("substrate", {"K": 1.0}, np.linspace(1.17, 2.5, 15)),
                             ("tension", {"tension": 0.5}, np.linspace(0.55, 1.5, 15))):
        mb = mp.bind(name, params)
        h = [mp.h_max(mb, x, NU) for x in xs]
        assert all(np.isfinite(h)) and all(np.diff(h) < 0.0)


def _saddle_barrier(mb, x, gamma):
    """F_B of the generated (truncated) F(DeltaV_b, DeltaV): max over the dimple volume of min over DeltaV_b (F is
    convex in DeltaV_b; the first local maximum: the substrate's d^3 wins at large sigma) minus the sphere."""
    F = lambda ub, u: mb.module.enthalpy(x, ub, u, gamma, NU, C, 1.0, 1.0, *mb.params)
    ui = mb.module.sphere_deficit(x, gamma, NU, 1.0, 1.0, *mb.params)
    inner = lambda t: minimize_scalar(lambda ub: F(ub, ub + t), bounds=(0.0, 2 * ui), method="bounded",
                                      options={"xatol": 1e-13 * ui}).fun
    sig = np.geomspace(1e-3, 1e3, 200)
    vals = [inner(s / gamma) for s in sig]
    best = math.log(next(sig[i] for i in range(1, len(sig) - 1) if vals[i - 1] < vals[i] >= vals[i + 1]))
    res = minimize_scalar(lambda ls: -inner(math.exp(ls) / gamma), bounds=(best - 0.05, best + 0.05),
                          method="bounded", options={"xatol": 1e-10})
    return -res.fun - F(ui, ui)


def test_saddle_of_the_generated_enthalpy_is_the_leading_order():
    """Brute force: the saddle of the generated enthalpy F(DeltaV_b, DeltaV) against gamma^(-3/2) h_max.  The
    substrate is measured from the compressed sphere, so its energy does not couple DeltaV_b to the dimple: the
    enthalpy separates, the saddle's DeltaV_b is the sphere's and the two agree to the scan's rounding (measured
    4e-12 and 1e-10 at gamma 1e6, 1e8; an R0-anchored substrate differed by O(gamma^-1/2), 1.1e-5 at 1e6)."""
    mb = mp.bind("substrate", {"K": 1.0})
    for gamma in (1e6, 1e8):
        lead = mp.barrier(mb, 1.4, gamma, NU)
        assert abs(_saddle_barrier(mb, 1.4, gamma) - lead) / lead < 1e-8


def test_activation_tension_is_the_shifted_paper_and_its_classical_limit():
    """p_c(tension) = tau + p_c,Pog(paper) (Eq. bcT1 shifted).  The Pogorelov barrier a (x - tau)^-3 never vanishes,
    so p_c reaches the model's classical 1 + tau only at Tbar = a(nu)/ln(t/tau) (F_B = a kT/Tbar at x - tau = 1)
    and passes it below: the Pogorelov form is flagged outside_validity from p = 0.8 (1 + tau) on."""
    tau = 0.5
    mb = mp.bind("tension", {"tension": tau})
    for tbar in (1.0, 10.0, 100.0):
        r = mp.activation_pc(mb, tbar, NU, 1.0, 1e5)
        assert r.pc_ratio == pytest.approx(tau + gb.pc_ratio_pogorelov(tbar, 1.0, NU, C), rel=1e-14)
        assert ("outside_validity" in r.flags) == (r.pc_ratio >= 0.8 * (1 + tau))
    assert mp.activation_pc(mb, A_NU, NU, 1.0, 1e5).pc_ratio == pytest.approx(1 + tau, rel=1e-14)
    assert mp.activation_pc(mb, A_NU / 8, NU, 1.0, 1e5).pc_ratio == pytest.approx(2 + tau, rel=1e-14)


def test_api_records_name_the_model_barrier_and_paper_stays():
    rec = api.pc_record("activation", 10.0, 1e5, barrier_model="pogorelov", model="tension",
                        model_params={"tension": 0.5})
    assert rec["barrier"] == "pogorelov(tension; paper ridge)" and "paper_component" not in rec["flags"]
    assert rec["pc_ratio"] == pytest.approx(0.5 + gb.pc_ratio_pogorelov(10.0, 1.0, NU, C), rel=1e-14)
    paper = api.pc_record("activation", 10.0, 1e5, barrier_model="pogorelov")
    assert paper["pc_ratio"] == gb.pc_ratio_pogorelov(10.0, 1.0, NU, C) and "barrier" not in paper
    fits = api.pc_record("activation", 10.0, 1e5, barrier_model="num", model="tension")
    assert "paper_component" in fits["flags"]  # the fits are the paper's shell's: flagged, as before
    # sb.barrier's p_ratio with a shell model is p/p_c(model): 0.5 of tension 0.5's 1.5 p_c(0) = 0.75 p_c(0)
    b = api.barrier(0.5, 1e5, model="pogorelov", shell_model="tension", model_params={"tension": 0.5})
    assert b.F_B_over_YR0sq == pytest.approx(gb.barrier_pogorelov(0.25, 1e5, NU, C), rel=1e-13)
    with pytest.raises(InputError, match="pogorelov"):
        api.barrier(0.5, 1e5, model="num", shell_model="tension")


def test_kappa6_refused_by_name():
    assert "kappa_6" in model_barrier(BUILTIN["kappa6"]()).refusal
    with pytest.raises(InputError, match="kappa_6"):
        mp.bind("kappa6")
    with pytest.raises(InputError, match="kappa_6"):
        api.pc_record("activation", 1.0, 1e5, barrier_model="pogorelov", model="kappa6")


def test_api_barrier_simulate_follows_the_shell_model():
    """sb.barrier(model="simulate", shell_model=...) is the model's axisymmetric shell at p/p_c(model)."""
    from shellbuckle.barrier import axisym

    b = api.barrier(0.7, 1e4, 0.3, model="simulate", shell_model="tension", model_params={"tension": 0.5})
    direct = axisym.barrier(1e4, 0.3, 0.7, model="tension", model_params={"tension": 0.5})
    assert b.model == "simulate(tension)" and b.F_B_over_YR0sq == direct.F_B_over_YR2 and b.trusted
    assert b.F_B_over_YR0sq > 2 * api.barrier(0.7, 1e4, 0.3, model="simulate").F_B_over_YR0sq
