"""The generated stiff integrator (Rodas4, exact Jacobian) and the threshold-free D_R default."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from generated import rg_flow, rg_stiff
from shellbuckle.rg import flow
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

REF = json.loads((Path(__file__).parent / "data" / "stiff_reference.json").read_text())
GAMMA = REF["gamma"]


@pytest.mark.parametrize("tbar", [1e-3, 1e-2])
def test_default_dr_is_the_threshold_free_limit(tbar):
    ref = REF["dr_limit"][repr(tbar) if tbar != 1e-3 else "0.001"]
    res = critical_pressure(tbar, GAMMA, "dr")
    assert res.method.startswith("limit: rodas4")
    assert res.converged and res.pc_error_estimate < Accuracy().dr_limit_tol
    # measured 1.0e-6 and 2.6e-6 from the Radau reference (whose own uncertainty is 7e-6 / 1.5e-5)
    assert abs(res.pc_ratio - ref["p0"]) < 1e-5
    # the threshold root stays available and is 3e-3 / 4.6e-3 lower
    assert res.pc_ratio - res.pc_threshold > 2.5e-3
    thr = critical_pressure(tbar, GAMMA, "dr", Accuracy(dr_method="threshold"))
    assert thr.pc_ratio == res.pc_threshold and thr.method == "threshold"


def test_converged_only_when_the_estimate_meets_the_tolerance():
    res = critical_pressure(1e-3, GAMMA, "dr", Accuracy(dr_limit_tol=1e-9))
    assert res.pc_error_estimate >= 1e-9 and not res.converged


@pytest.mark.parametrize("tbar", [0.05, 1.0])
def test_blow_up_regime_unchanged(tbar):
    new = critical_pressure(tbar, GAMMA, "dr")
    old = critical_pressure(tbar, GAMMA, "dr", Accuracy(dr_method="threshold"))
    assert new.method == "limit: threshold-independent (blow-up)"
    assert abs(new.pc_ratio - old.pc_ratio) <= 1e-9
    assert abs(new.pc_ratio - REF["blow_up_threshold_root"][repr(tbar) if tbar != 1.0 else "1"]) < 1e-7


def test_stiff_integrator_against_dop853_on_a_non_stiff_flow():
    acc = Accuracy(rtol=1e-12, atol=1e-14)
    a, _ = flow.run(1.0, GAMMA, 0.5, acc)
    b, _ = flow.run(1.0, GAMMA, 0.5, acc, kernels=rg_stiff)
    assert a.status == b.status == "end"
    for key in ("min_r", "k_end", "P_end", "y_end", "min_h"):
        va, vb = getattr(a, key), getattr(b, key)
        assert abs(va - vb) <= 1e-9 * max(1.0, abs(va)), key
    assert abs(math.log(a.x_min_r / b.x_min_r)) < 1e-7


def _mp_rhs():
    import mpmath
    import sympy as sp

    from derive.jacobian import jacobian_specs
    from derive.model import paper_model

    specs = {s.name: s for s in jacobian_specs(paper_model())}
    reg = specs["regularized_rhs"]
    return mpmath, sp.lambdify(reg.args, [e for _, e in reg.outputs], "mpmath")


def test_generated_jacobian_against_mpmath_differentiation():
    """J from generated/rg_stiff.py against central differences of the SymPy right-hand
    side in 40-digit mpmath arithmetic (step 1e-15: truncation ~1e-30, rounding ~1e-25)."""
    mpmath, F = _mp_rhs()
    mpmath.mp.dps = 40
    tbar = 1e-3
    # points on a touching-regime trajectory (near the stall) and off it
    _, traj = flow.run(tbar, GAMMA, 0.975, Accuracy(rtol=1e-11, atol=1e-13), kernels=rg_stiff, record=20000)
    rows = traj[np.linspace(0, len(traj) - 1, 4).astype(int), 1:]
    rng = np.random.default_rng(3)
    pts = list(rows) + [np.array([rng.uniform(-3, 2), rng.uniform(0.3, 2), rng.uniform(0.2, 1.2), rng.uniform(0.3, 1.5)])
                        for _ in range(2)]
    h = mpmath.mpf("1e-15")
    worst = 0.0
    for v in pts:
        J = np.array(rg_stiff.regularized_jac(*v, tbar)).reshape(4, 4)
        scale = max(1.0, np.max(np.abs(J)))
        for j in range(4):
            w = [mpmath.mpf(float(c)) for c in v]
            wp, wm = list(w), list(w)
            wp[j] += h
            wm[j] -= h
            fp, fm = F(*wp, mpmath.mpf(tbar)), F(*wm, mpmath.mpf(tbar))
            col = np.array([float((a - b) / (2 * h)) for a, b in zip(fp, fm)])
            worst = max(worst, np.max(np.abs(J[:, j] - col)) / scale)
    # measured 1.1e-9: the double-precision evaluation next to D_R = 0 (hard-cases.md, item 4)
    assert worst < 1e-8


def test_sensitivities_against_finite_differences_of_the_flow():
    """dS/dtau = J S (generated variational_rhs), S(0) = e_P, against central differences
    of the flow in the bare pressure, at fixed arc length on a non-stiff stretch."""
    from scipy.integrate import solve_ivp

    tbar, p, s0, tau_end = 1.0, 0.5, -math.log(flow.cutoff_x(1.0)), 3.0

    def aug(t, z):
        X, S = z[:4], z[4:]
        return np.concatenate([rg_stiff.regularized_rhs(*X, tbar), rg_stiff.variational_rhs(*X, tbar, *S)])

    def state(pp):
        z0 = np.array([s0, 1.0, pp, 1.0, 0.0, 0.0, 1.0, 0.0])
        return solve_ivp(aug, (0, tau_end), z0, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]

    z = state(p)
    dp = 1e-5
    fd = (state(p + dp)[:4] - state(p - dp)[:4]) / (2 * dp)
    assert np.max(np.abs(z[4:] - fd)) < 1e-7 * max(1.0, np.max(np.abs(fd)))
    assert np.max(np.abs(z[4:])) > 1e-3  # not trivially zero


def test_stiff_module_is_generated_from_the_same_rhs():
    x = (-0.3, 0.9, 0.7, 0.95, 1e-2)
    assert rg_stiff.regularized_rhs(*x) == rg_flow.regularized_rhs(*x)


def test_lstar_jump_moves_below_0p0105_in_the_limit():
    """In the threshold -> 0 limit a blow-up at l* ~ 1.33 l_el precedes the tangency
    from Tbar = 0.01034 on (at threshold 1e-3 the jump is at 0.010963); p_c drops there."""
    lo = critical_pressure(0.0103, GAMMA, "dr")
    hi = critical_pressure(0.0104, GAMMA, "dr")
    assert lo.converged and hi.converged
    assert 0.95 < lo.l_star_over_l_el < 1.0 and lo.method.endswith("turned-away minima")
    assert 1.25 < hi.l_star_over_l_el < 1.55 and "blow-up" in hi.method
    # the blow-up branch lies below the tangency branch: a drop of p_c (measured 1.0e-3)
    assert lo.pc_ratio - hi.pc_ratio > 5e-4


def test_kn_in_the_touching_regime_fires_with_the_d_r_limit():
    """At Tbar <~ 5e-3 KN fired through the D_R threshold (D_R ~ 0 forces p_R >= p_c,R);
    its threshold -> 0 limit is the D_R limit (h ~ 0.97 r > 0 on the turned-away flows)."""
    kn = critical_pressure(1e-3, GAMMA, "kn")
    dr = critical_pressure(1e-3, GAMMA, "dr")
    assert kn.method.startswith("limit") and kn.converged
    assert abs(kn.pc_ratio - dr.pc_ratio) < 1e-5  # measured 8e-8
    assert abs(kn.pc_ratio - REF["dr_limit"]["0.001"]["p0"]) < 1e-5
    old = critical_pressure(1e-3, GAMMA, "kn", Accuracy(dr_method="threshold"))
    assert old.pc_ratio == kn.pc_threshold and kn.pc_ratio - old.pc_ratio > 2.5e-3
    # where KN fires by h <= 0 (Tbar = 1) nothing changes
    a = critical_pressure(1.0, GAMMA, "kn")
    b = critical_pressure(1.0, GAMMA, "kn", Accuracy(dr_method="threshold"))
    assert a.method == "root" and abs(a.pc_ratio - b.pc_ratio) <= 1e-9


def test_local_brentq_is_scipys_algorithm():
    """shellbuckle/rg/roots.py (no scipy.optimize import at start-up) takes scipy's iterates."""
    from scipy.optimize import brentq as scipy_brentq

    from shellbuckle.rg.roots import brentq

    cases = [(lambda x: x**3 - 2 * x - 5, 2.0, 3.0), (lambda x: math.cos(x) - x, 0.0, 1.0),
             (lambda x: math.tanh(50 * (x - 0.3)) + 0.2, 0.0, 1.0), (lambda x: (x - 0.7) ** 5, 0.0, 1.5),
             (lambda x: -0.05 if x > 0.725 else 0.725 - x, 0.5, 0.9)]
    for fn, a, b in cases:
        for xtol in (1e-8, 1e-12):
            assert brentq(fn, a, b, xtol=xtol) == scipy_brentq(fn, a, b, xtol=xtol)


@pytest.mark.parametrize("tbar,p", [(1.0, 0.6), (1.0, 0.72), (10.0, 0.3), (0.1, 0.85)])
def test_kn_margin_slope_against_finite_differences(tbar, p):
    """The slope Newton uses (forward sensitivities on the recorded flow, grad h . (S - F S_s/F_s)
    at the end point) against a central difference of the KN margin itself."""
    from shellbuckle.rg.criteria import margin

    m = margin("kn", p, tbar, GAMMA, slopes=True)
    assert m.slope is not None
    dp = 1e-5
    fd = (margin("kn", p + dp, tbar, GAMMA).value - margin("kn", p - dp, tbar, GAMMA).value) / (2 * dp)
    # measured 1e-7..1.3e-4 relative (the Hermite state between DOP853 steps); FD error ~1e-5
    assert abs(m.slope - fd) < 1e-3 * abs(fd)
    assert m.value == margin("kn", p, tbar, GAMMA).value  # recording does not change the flow


@pytest.mark.parametrize("tbar", [0.1, 1.0, 10.0])
def test_kn_newton_path_agrees_with_brent_path_in_fewer_flows(tbar):
    acc = Accuracy(p_tol=1e-8)
    brent = critical_pressure(tbar, GAMMA, "kn", acc, newton=False)
    newton = critical_pressure(tbar, GAMMA, "kn", acc)
    assert brent.method == newton.method == "root"
    assert abs(newton.pc_ratio - brent.pc_ratio) < acc.p_tol
    assert newton.q_star_over_q_el == brent.q_star_over_q_el and newton.windows == brent.windows
    assert newton.flows < brent.flows  # measured 29 -> 21 at Tbar = 1


def test_hermite_dip_test_flags_a_hidden_minimum():
    from shellbuckle.rg.kn import hermite_dips
    from shellbuckle.rg.margin import Margin

    def m(v, d):
        return Margin(v, 1.0, None, _slope=d)

    assert not hermite_dips(0.0, 1.0, m(1.0, -1.0), m(0.1, -0.5))  # monotone, stays positive
    assert hermite_dips(0.0, 1.0, m(1.0, -1.0), m(0.5, 0.5))  # slope changes sign: a minimum inside
    assert hermite_dips(0.0, 1.0, m(0.05, -1.0), m(0.05, -3.0))  # cubic falls below 0 in between
    assert hermite_dips(0.0, 1.0, m(1.0, None), m(0.5, -1.0))  # no slope: sample the midpoint


def test_substrate_stiff_jacobian_against_finite_differences_of_its_rhs():
    """A model's own generated/models/<slug>/rg_stiff.py (parameters trailing): its exact J
    against central differences of that model's rg_flow right-hand side (pure-Python
    kernels, nothing compiled), at one point and two substrate stiffnesses."""
    from shellbuckle.models import load

    m = load("substrate")
    stiff, rg = m.stiff_module(), m.rg_module()
    assert stiff.MODEL_NAME == "substrate" and stiff.PARAMETERS == ("K",)
    v, tbar = np.array([-0.4, 0.8, 0.6, 1.1]), 3e-2
    for K in (0.5, 4.0):
        J = np.array(stiff.regularized_jac.py_func(*v, tbar, K)).reshape(4, 4)
        assert stiff.regularized_rhs.py_func(*v, tbar, K) == rg.regularized_rhs.py_func(*v, tbar, K)
        fd = np.empty((4, 4))
        for j in range(4):
            h = 1e-6 * max(1.0, abs(v[j]))
            vp, vm = v.copy(), v.copy()
            vp[j] += h
            vm[j] -= h
            fd[:, j] = (np.array(rg.regularized_rhs.py_func(*vp, tbar, K))
                        - np.array(rg.regularized_rhs.py_func(*vm, tbar, K))) / (2 * h)
        scale = max(1.0, np.max(np.abs(J)))
        assert np.max(np.abs(J - fd)) < 1e-7 * scale
        # K enters J (the model's parameter is bound, not the paper's J)
        assert np.max(np.abs(J - np.array(rg_stiff.regularized_jac.py_func(*v, tbar)).reshape(4, 4))) > 1e-6


@pytest.mark.parametrize("tbar", [0.0123, 1.0, 100.0])
def test_loose_sign_flows_give_the_all_tight_root(tbar):
    """Bracket/scan/jump-test flows at scan_rtol (the default) against every flow at rtol
    (Tbar = 0.0123: next to the S-window, where the margin jumps at p_c)."""
    acc = Accuracy(p_tol=1e-8)
    tight = critical_pressure(tbar, GAMMA, "kn", Accuracy(p_tol=1e-8, scan_rtol=0.0))
    loose = critical_pressure(tbar, GAMMA, "kn", acc)
    assert tight.loose_flows == 0 and loose.loose_flows >= 8
    assert abs(loose.pc_ratio - tight.pc_ratio) < acc.p_tol
    assert loose.q_star_over_q_el == pytest.approx(tight.q_star_over_q_el, rel=1e-12)
    assert loose.windows == tight.windows and loose.boundary == tight.boundary
    # value-only scan + Brent takes the loose ends too
    brent = critical_pressure(tbar, GAMMA, "kn", acc, newton=False)
    assert brent.loose_flows > 0 and abs(brent.pc_ratio - tight.pc_ratio) < acc.p_tol


def test_loose_margin_within_its_error_bound_falls_back_to_full_tolerance():
    """scan_rtol = 0.05 (bound 100 x 0.05 = 5 > every |margin|): each loose margin is
    distrusted and re-run at rtol, so the answer is the all-tight one."""
    tight = critical_pressure(1.0, GAMMA, "kn", Accuracy(p_tol=1e-8, scan_rtol=0.0))
    absurd = critical_pressure(1.0, GAMMA, "kn", Accuracy(p_tol=1e-8, scan_rtol=0.05))
    assert absurd.loose_fallbacks == absurd.loose_flows > 0
    assert abs(absurd.pc_ratio - tight.pc_ratio) < 1e-8
