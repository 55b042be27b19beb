"""The combined criterion, Eq. (bcT3): activation over a barrier with renormalized parameters."""

import pytest

from shellbuckle.api import CONTRACT_KEYS, pc_record
from shellbuckle.barrier.activation import activation_pc
from shellbuckle.barrier.combined import combined_pc
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

ACC = Accuracy(rtol=1e-9, atol=1e-11, p_tol=1e-9)


@pytest.mark.parametrize("crit", ["dr", "kn"])
def test_activation_lowers_the_renormalized_pc(crit):
    for t in (1.0, 10.0, 100.0):
        rg = critical_pressure(t, 1e8, crit, ACC, check_interval=False)
        c = combined_pc(t, 1e8, crit, accuracy=ACC, rg_result=rg)
        assert c.pc_ratio < rg.pc_ratio - 0.01
        # at p_c the renormalized ratio equals the activation-only ratio for the bare Tbar
        assert c.x_R_at_pc == pytest.approx(activation_pc(t, 1 / 3).pc_ratio, abs=1e-6)


def test_combined_below_both_mechanisms_alone():
    """Sec. III.C: the combined p_c lies below renormalization only and activation only."""
    for t in (1.0, 10.0, 1000.0):
        c = combined_pc(t, 1e8, "dr", accuracy=ACC).pc_ratio
        assert c < critical_pressure(t, 1e8, "dr", ACC).pc_ratio
        assert c < activation_pc(t, 1 / 3).pc_ratio


def test_readings_differ_and_are_ordered():
    t = 100.0
    rg = critical_pressure(t, 1e8, "dr", ACC, check_interval=False)
    bare = combined_pc(t, 1e8, "dr", accuracy=ACC, rg_result=rg).pc_ratio
    two = combined_pc(t, 1e8, "dr", accuracy=ACC, rg_result=rg, dimples=2).pc_ratio
    ren = combined_pc(t, 1e8, "dr", accuracy=ACC, rg_result=rg, tbar_mode="renormalized").pc_ratio
    steep = combined_pc(t, 1e8, "dr", accuracy=ACC, rg_result=rg, exponent=1.52).pc_ratio
    assert bare < two  # a two-dimple barrier is twice as high: harder to cross
    assert bare < ren  # kappa_R grows, Y_R falls: Tbar_R < Tbar at q*
    assert steep < bare  # gamma^-1.52 < gamma^-1.5 at gamma = 1e8: lower barrier


def test_low_temperature_limit_approaches_renormalization_only():
    t = 1e-3
    rg = critical_pressure(t, 1e8, "dr", ACC).pc_ratio
    c = combined_pc(t, 1e8, "dr", accuracy=ACC).pc_ratio
    assert rg - 0.05 < c <= rg


@pytest.mark.parametrize("crit", ["activation", "combined-dr", "combined-kn"])
def test_record_contract(crit):
    rec = pc_record(crit, 10.0, 1e8, nu=0.3, accuracy=ACC)
    assert all(k in rec for k in CONTRACT_KEYS)
    assert rec["criterion"] == crit and rec["pc_ratio"] is not None


def test_bad_readings_are_rejected():
    with pytest.raises(ValueError, match="tbar_mode"):
        combined_pc(1.0, 1e8, "dr", tbar_mode="hot")
    with pytest.raises(ValueError, match="criterion"):
        combined_pc(1.0, 1e8, "kappa")


def test_combined_dr_error_estimate_covers_the_q_star_drift():
    """Issue 20: the blow-up q* of D_R is set by the root's bracket (x ~ dp^0.02), so combined-dr moves with
    p_tol; its pc_error_estimate (the change over two decades of p_tol) must cover the move to a bracket
    100x tighter, and the record says why (q_star_bracket_dependent, informative)."""
    from shellbuckle.api import pc_record
    from shellbuckle.rg.flow import Accuracy

    rec = pc_record("combined-dr", 10.0, 1e8, accuracy=Accuracy(p_tol=1e-8))
    tight = pc_record("combined-dr", 10.0, 1e8, accuracy=Accuracy(p_tol=1e-10))
    assert "q_star_bracket_dependent" in rec["flags"] and rec["trusted"]
    assert rec["pc_error_estimate"] > 1e-4  # far above p_tol: the estimate is not the root tolerance
    assert abs(rec["pc_ratio"] - tight["pc_ratio"]) <= rec["pc_error_estimate"]
    # in the touching regime q* is well defined: no flag, and the estimate is the root tolerance's order
    low = pc_record("combined-dr", 0.01, 1e8, accuracy=Accuracy(p_tol=1e-8))
    assert "q_star_bracket_dependent" not in low["flags"] and low["pc_error_estimate"] < 1e-6


def test_combined_delta_command_prints_the_rows_it_is_given(capsys, monkeypatch):
    """`shellbuckle combined-delta` (cli/combined.py) prints barrier.combined.delta_table's rows; the library
    function prints nothing."""
    from shellbuckle import cli
    from shellbuckle.barrier import combined

    row = {"tbar": 10.0, "q_star_from": "kn", "tbar_mode": "bare", "dimples": 2, "exponent": 1.5, "pc_rg_dr": 0.8123,
           "pc_rg_kn": 0.8, "pc_activation": 0.7, "pc_combined": None, "delta_vs_dr": None, "delta_vs_same": 0.0312,
           "paper_delta": 0.11}
    monkeypatch.setattr(combined, "delta_table", lambda: [row])
    assert cli.main(["combined-delta"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ["Tbar", "q*", "from"] and len(out) == 2
    assert out[1].split() == ["10", "kn", "bare", "2", "1.50", "0.8123", "0.7000", "-", "-", "3.1%", "11%"]
