"""Tier 3: the paper's claims about the renormalized buckling pressure (Sec. II.C-D).

Each test states the claim, computes it, and asserts what the project finds,
agreement or documented disagreement (docs/notes/reproduction.md has the numbers).
"""

import math

import pytest

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, boundary_x

ACC = Accuracy(rtol=1e-9, atol=1e-11, p_tol=1e-9)
THR = Accuracy(rtol=1e-9, atol=1e-11, p_tol=1e-9, dr_method="threshold")  # the root at threshold 1e-3


def pc(tbar, crit="dr", gamma=1e8, acc=ACC, **kw):
    r = critical_pressure(tbar, gamma, crit, acc, **kw)
    assert r.converged, r.note
    return r


def test_universal_in_tbar_for_large_gamma():
    """'p_c(T)/p_c(0) only depends on Tbar for gamma >> 10^3' (Fig. pcs)."""
    for t in (0.1, 1.0, 10.0):
        vals = [pc(t, gamma=g).pc_ratio for g in (1e6, 1e8, 1e12)]
        assert max(vals) - min(vals) < 1e-7, (t, vals)


def test_non_universal_when_lstar_reaches_R0():
    """'Only for large Tbar do results become non-universal' (Fig. non-universal):
    at gamma = 1e4, l* reaches R0 near Tbar ~ 50 and p_c departs from the large-gamma curve."""
    lo, hi = pc(1e3, gamma=1e4), pc(1e3, gamma=1e10)
    assert lo.boundary and not hi.boundary
    assert lo.pc_ratio - hi.pc_ratio > 0.05
    assert abs(pc(1.0, gamma=1e4).pc_ratio - pc(1.0, gamma=1e10).pc_ratio) < 1e-6


def test_lstar_tends_to_lel_at_low_temperature():
    r = pc(1e-4)
    assert r.l_star_over_l_el == pytest.approx(1.0, abs=0.02)


def test_lstar_jumps_to_about_1p4_lel():
    """'Near Tbar = 0.011 l* jumps from slightly below l_el to about 1.4 l_el.'

    At the threshold 1e-3 (the paper's number); in the threshold -> 0 limit (the default)
    the jump sits at 0.01033 (tests/test_stiff.py, docs/notes/numerics/)."""
    before, after = pc(0.0105, acc=THR), pc(0.0115, acc=THR)
    assert 0.95 < before.l_star_over_l_el < 1.0
    assert 1.35 < after.l_star_over_l_el < 1.55
    # locate the jump by bisection in Tbar
    a, b = 0.0105, 0.0115
    for _ in range(8):
        m = 0.5 * (a + b)
        if pc(m, acc=THR).l_star_over_l_el < 1.2:
            a = m
        else:
            b = m
    assert 0.0106 < a < 0.0111  # paper: "Tbar = 0.011"; see docs/notes/reproduction.md


def test_s_shape_near_0p0123():
    """'Near Tbar = 0.0123 p_c(T)/p_c(0) drops from 0.950 to 0.949'; the set of buckling
    pressures is not an interval in the S-shaped range (Fig. pTJump(a))."""
    before = pc(0.01225)
    inside = pc(0.0123)
    after = pc(0.01235)
    assert before.pc_ratio == pytest.approx(0.950, abs=6e-4)
    assert inside.non_interval and inside.windows
    assert 0.9475 < inside.pc_ratio < 0.9490 and 0.9475 < after.pc_ratio < 0.9490
    gap_lo, gap_hi = inside.windows[0]
    assert inside.pc_ratio < gap_lo < gap_hi  # buckles, stops buckling, buckles again


def test_kappa_line_relative_to_dr():
    """Paper: the kappa_R = 0 line lies below the D_R line except for Tbar below ~1e-4.
    Project: below it wherever kappa_R reaches 0 before D_R does; for Tbar <= 1e-2
    D_R reaches 0 first on every flow, so there is no kappa_R = 0 pressure at all."""
    for t in (0.1, 1.0, 100.0):
        k, d = pc(t, "kappa"), pc(t, "dr")
        assert k.pc_ratio < d.pc_ratio
    low = critical_pressure(1e-3, 1e8, "kappa", ACC)
    assert low.pc_ratio is None and "D_R reaches 0 first" in low.note


def test_criteria_agree_below_one_and_kn_smaller_above():
    for t in (1e-3, 1e-2, 0.1, 1.0):
        assert abs(pc(t, "dr").pc_ratio - pc(t, "kn").pc_ratio) < 0.02
    for t in (10.0, 100.0, 1e3):
        d, k = pc(t, "dr").pc_ratio, pc(t, "kn").pc_ratio
        assert k < d - 0.02


def test_negative_pc_at_high_temperature():
    for crit in ("dr", "kn"):
        assert pc(1e4, crit).pc_ratio < 0.0


def test_kn_fires_at_the_boundary():
    """Kosmrlj-Nelson's ratio p_R/p_c,R is largest at the largest scale for Tbar >~ 0.05."""
    r = pc(1.0, "kn")
    assert r.boundary and r.l_star_over_R0 == pytest.approx(1.0)


def test_cutoff_independence():
    """a << l_el, l_th: Lambda/q_el = 100 max(1, q_th/q_el) vs 300x."""
    for t in (1e-2, 1.0, 1e3):
        a = pc(t).pc_ratio
        b = pc(t, acc=Accuracy(rtol=1e-9, atol=1e-11, p_tol=1e-9, cutoff_factor=300.0)).pc_ratio
        assert abs(a - b) < 5e-5 * max(1.0, abs(a)), (t, a, b)


def test_low_temperature_approach_is_non_analytic():
    """1 - p_c ~ C Tbar^(1/5) as Tbar -> 0 (a consequence of the D_R^-6 singularity)."""
    t1, t2 = 1e-8, 1e-6
    d1, d2 = 1 - pc(t1, "kn").pc_ratio, 1 - pc(t2, "kn").pc_ratio
    slope = math.log(d2 / d1) / math.log(t2 / t1)
    assert 0.15 < slope < 0.25, slope


def test_boundary_flag_matches_lstar():
    r = pc(1e3, gamma=1e4)
    assert r.boundary and r.q_star_over_q_el == pytest.approx(boundary_x(1e4))


# Stiff (Radau, exact Jacobian, rtol 1e-12) reference for the threshold -> 0 limit of the
# D_R criterion, computed by research/touching_limit.py (2.5 min; docs/notes/numerics/, last section).
STIFF_LIMIT = {1e-3: (0.975726, 7e-6), 1e-2: (0.962107, 1.5e-5)}


@pytest.mark.parametrize("tbar", sorted(STIFF_LIMIT))
def test_threshold_extrapolation_against_the_stiff_reference(tbar):
    ref, ref_err = STIFF_LIMIT[tbar]
    plain = critical_pressure(tbar, 1e8, "dr", Accuracy(dr_method="threshold")).pc_ratio
    extra = critical_pressure(tbar, 1e8, "dr", Accuracy(dr_extrapolate=True))
    assert extra.converged and "extrapolated" in extra.note
    assert ref - plain > 2.5e-3  # the default threshold 1e-3 is low by 3.1e-3 / 4.6e-3
    assert abs(extra.pc_ratio - ref) < 3e-4 + ref_err  # measured 2.1e-4 / 2.6e-4
    assert abs(extra.pc_ratio - ref) < 0.1 * (ref - plain)


def test_accuracy_command_prints_the_rows_of_rg_accuracy(capsys, monkeypatch):
    """`shellbuckle accuracy` (cli/accuracy.py) formats the rows rg/accuracy.py returns (here given)."""
    from shellbuckle import cli
    from shellbuckle.cli import accuracy as cli_accuracy

    wp = [{"tbar": 1.0, "gamma": 1e8, "criterion": "kn", "rtol": 1e-6, "pc_ratio": 0.5, "error": 2e-7,
           "seconds": 0.001, "nfev": 123, "reference": 0.5, "reference_error": None}]
    th = [{"tbar": 1e-3, "dr_threshold": 1e-3, "pc_ratio": None, "seconds": 0.002, "nfev": 7, "converged": False}]
    touch = [{"tbar": 1e-3, "reference": 0.9, "reference_estimate": 1e-9, "radau": None, "setting": "limit",
              "pc_ratio": 0.9, "error": 0.0, "error_estimate": None, "seconds": 0.003, "nfev": 9, "converged": True}]
    monkeypatch.setattr(cli_accuracy, "work_precision", lambda tbar, gamma, progress=None, kernels=None: wp)
    monkeypatch.setattr(cli_accuracy, "threshold_study", lambda progress=None, kernels=None: th)
    monkeypatch.setattr(cli_accuracy, "touching_work_precision", lambda kernels=None: touch)
    assert cli.main(["accuracy", "--no-progress"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.startswith("kn ")]
    assert rows == [["kn", "1e-06", "0.500000000000", "2.0e-07", "1.00ms", "123"]]
    assert "  reference kn: 0.5, |p(1e-13) - p(1e-12)| = -" in out
    assert "(some flows hit max_steps)" in out and "limit" in out
