"""Critical pressure from thermal activation (Eqs. bcT1, bcT2): roots, jumps, limits."""

from __future__ import annotations

import json
import math

import pytest

import generated.barrier as gb
from shellbuckle.barrier import fits as sb
from shellbuckle.barrier.activation import activation_pc, activation_pc_record, solve_piecewise_decreasing

NU = 0.3


@pytest.mark.parametrize("model", ["num", "app", "pogorelov"])
@pytest.mark.parametrize("tbar", [0.05, 1.0, 10.0, 300.0])
@pytest.mark.parametrize("L", [1.0, 5.0])
def test_root_satisfies_criterion(model, tbar, L):
    r = activation_pc(tbar, NU, L, model)
    assert "in_jump" not in r.flags
    assert sb.barrier_over_kT(r.pc_ratio, tbar, NU, model=model) == pytest.approx(L, rel=1e-9)
    # smallest such pressure: slightly below, the barrier is higher than kT ln(t/tau)
    assert sb.barrier_over_kT(r.pc_ratio * (1 - 1e-6), tbar, NU, model=model) > L


def test_exponent_152_needs_gamma_and_shifts_root():
    r15 = activation_pc(10.0, NU)
    r152 = activation_pc(10.0, NU, gamma=1e6, exponent=1.52)
    assert r152.pc_ratio < r15.pc_ratio  # gamma^-0.02 lowers the barrier
    assert sb.barrier_over_kT(r152.pc_ratio, 10.0, NU, exponent=1.52, gamma=1e6) == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ValueError, match="gamma = None"):
        activation_pc(10.0, NU, exponent=1.52)


def test_zero_temperature_limits():
    x0 = gb.f_p_num_breakpoints()[3]
    assert activation_pc(0.0, NU).pc_ratio == pytest.approx(x0, abs=1e-12)  # not 1: the literal fit's zero
    assert activation_pc(0.0, NU, model="app").pc_ratio == 1.0
    assert math.isinf(activation_pc(0.0, NU, model="pogorelov").pc_ratio)


def test_small_tbar_crossover():
    """Paper: p_c(T)/p_c ~ 1 - (Tbar/1.44)^(1/2).  The app fit gives 1 - (Tbar/50.5)^(1/2) (1.44 * 35.1);
    the num fit has a simple zero at x0, so p_c(T)/p_c ~ x0 - Tbar/(f_nu |f_p'(x0)|) (linear)."""
    slope = abs(float(__import__("derive.barrier", fromlist=["fit_analysis"]).fit_analysis()["slope_at_x0"]))
    x0 = gb.f_p_num_breakpoints()[3]
    for tbar in (1e-6, 1e-5):
        app = activation_pc(tbar, NU, model="app").pc_ratio
        assert (1 - app) ** 2 * 1.44 * 35.1 / tbar == pytest.approx(1.0, rel=1e-2)
        paper = 1 - (tbar / 1.44) ** 0.5
        assert abs((1 - paper) / (1 - app) - 35.1**0.5) < 0.1
        num = activation_pc(tbar, NU).pc_ratio
        assert (x0 - num) * gb.f_nu(NU) * slope / tbar == pytest.approx(1.0, rel=1e-3)


def test_large_tbar_pogorelov_ratios():
    ratios = {}
    for tbar in (10.0, 100.0, 1000.0, 1e4):
        pog = activation_pc(tbar, NU, model="pogorelov").pc_ratio
        assert pog == pytest.approx((gb.pogorelov_a(NU, gb.c_pog_paper()) / tbar) ** (1 / 3), rel=1e-13)
        ratios[tbar] = (activation_pc(tbar, NU).pc_ratio / pog, activation_pc(tbar, NU, model="app").pc_ratio / pog)
    # num and app lie 24-32 % above Pogorelov at Tbar = 10-100 and approach it (within 5 %) at Tbar = 1e4
    assert all(1.2 < r < 1.35 for t in (10.0, 100.0) for r in ratios[t])
    assert all(1.0 < r < 1.05 for r in ratios[1e4])


def test_pogorelov_validity_flags():
    assert "outside_validity" in activation_pc(1.0, NU, model="pogorelov").flags  # p_c(T)/p_c = 1.09 > 0.8
    assert activation_pc(100.0, NU, model="pogorelov", gamma=1e8).flags == ()
    r = activation_pc(1e4, NU, model="pogorelov", gamma=1e3)  # 0.050 < p_cu/p_c = 0.12
    assert "below_unbuckling_pressure" in r.flags


def test_jumps_of_the_literal_fit():
    b1, b2, b3, _ = gb.f_p_num_breakpoints()
    for b in (b2, b3):  # downward jumps: the target in the gap -> the breakpoint, flagged
        left, right = gb.f_p_num(b), gb.f_p_num(math.nextafter(b, 2))
        tbar = 0.5 * (left + right) * gb.f_nu(NU)
        r = activation_pc(tbar, NU)
        assert r.pc_ratio == b and "in_jump" in r.flags
        assert "in_jump" not in activation_pc(tbar, NU, fit="continuous").flags
    left, right = gb.f_p_num(b1), gb.f_p_num(math.nextafter(b1, 2))  # upward jump at 0.198
    r = activation_pc(0.5 * (left + right) * gb.f_nu(NU), NU)
    assert r.pc_ratio < b1 and "jump_ambiguous" in r.flags


def test_piecewise_solver_on_a_known_function():
    pieces = [(0.0, 1.0, lambda t: 1 / t), (1.0, 2.0, lambda t: 0.5 * (2 - t))]
    assert solve_piecewise_decreasing(pieces, 2.0)[0] == pytest.approx(0.5)
    assert solve_piecewise_decreasing(pieces, 0.7) == (1.0, ["in_jump"])
    assert solve_piecewise_decreasing(pieces, 0.25)[0] == pytest.approx(1.5)


def test_record_for_cli():
    from shellbuckle.api import CONTRACT_KEYS

    rec = activation_pc_record(10.0, 1e5, NU, 1.0, "num")
    assert len(CONTRACT_KEYS) == 8
    for k in CONTRACT_KEYS:
        assert k in rec
    assert rec["criterion"] == "activation" and rec["q_star_over_q_el"] is None
    assert rec["pc_ratio"] == activation_pc(10.0, NU).pc_ratio
    json.dumps(rec)


@pytest.mark.parametrize(
    "kw,match",
    [
        (dict(tbar=-1.0), "tbar = -1.0"),
        (dict(ln_time_ratio=-2.0), "ln_time_ratio"),
        (dict(nu=1.5), "nu = 1.5"),
        (dict(model="kn"), "model"),
    ],
)
def test_errors(kw, match):
    args = dict(tbar=1.0, nu=NU)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        activation_pc(**args)
