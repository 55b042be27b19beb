"""Hostile inputs at the API (issue 20, item 8): accuracy settings the method cannot honour, typed
accuracy fields, flags that an early return dropped, fit ranges never checked, the paper's barrier
fits under another model, and results of the Python API without their validity."""

from __future__ import annotations

import dataclasses
import math
import warnings

import pytest
from hypothesis import given
from hypothesis import strategies as st

import shellbuckle as sb
from shellbuckle import errors, params, validity
from shellbuckle.api import pc_record
from shellbuckle.barrier.fits import FIT_NU_MAX, FIT_NU_MIN
from shellbuckle.errors import InputError
from shellbuckle.rg.flow import Accuracy

LOOSE = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
FIELDS = {f.name: f for f in dataclasses.fields(Accuracy)}


# ----------------------------------------------------------------------------- 1. accuracy: ranges and types


@pytest.mark.parametrize("field, value", [("atol", 1.0), ("rtol", 0.1), ("atol", 1e-4), ("rtol", 1e-4),
                                          ("cutoff_factor", 2.0), ("cutoff_factor", 10.0)])
def test_accuracy_the_method_cannot_honour_is_refused_naming_field_and_range(field, value):
    """pc --tbar 1 --atol 1 gave 0.771129 and --rtol 0.1 0.762457, both trusted (the answer is 0.736858)."""
    with pytest.raises(InputError) as exc:
        Accuracy(**{field: value})
    msg = str(exc.value)
    assert f"accuracy.{field}" in msg and params.RANGES[field].text() in msg


def test_the_loosest_allowed_tolerances_keep_pc_within_2e_7():
    """The ends of the table's rtol/atol ranges are honoured: p_c within 2e-7 of the default's
    (measured: 1.5e-7 kn, 4.8e-8 dr at rtol 1e-6; 6e-9 at atol 1e-8; Tbar = 1)."""
    ref = sb.critical_pressure(1.0, 1e8, "dr").pc_ratio
    for kw in ({"rtol": params.RANGES["rtol"].hi}, {"atol": params.RANGES["atol"].hi}):
        r = sb.critical_pressure(1.0, 1e8, "dr", Accuracy(**kw))
        assert r.trusted and abs(r.pc_ratio - ref) < 2e-7


def test_the_smallest_allowed_cutoff_keeps_pc_within_1p5e_4_of_the_infinite_cutoff():
    """p_c(Lambda) - p_c(Lambda -> oo) falls as cutoff_factor^-2 (measured: -1.3e-4 at 30, -1.15e-5 at 100,
    Tbar = 10); factor 10, allowed before, gave -1.2e-3."""
    pc = {f: sb.critical_pressure(10.0, 1e8, "dr", Accuracy(cutoff_factor=f)).pc_ratio
          for f in (params.RANGES["cutoff_factor"].lo, 100.0, 1e4)}
    lo = params.RANGES["cutoff_factor"].lo
    assert abs(pc[lo] - pc[1e4]) < 1.5e-4
    assert 0.7 * (100.0 / lo) ** 2 < (pc[lo] - pc[1e4]) / (pc[100.0] - pc[1e4]) < 1.3 * (100.0 / lo) ** 2


@pytest.mark.parametrize("kw, words", [
    ({"rtol": "1e-8"}, ["accuracy.rtol", "'1e-8'", "not str"]),
    ({"dr_extrapolate": "false"}, ["accuracy.dr_extrapolate", "'false'", "true or false"]),
    ({"dr_extrapolate": 1}, ["accuracy.dr_extrapolate", "true or false"]),
    ({"scan_points": 16.5}, ["accuracy.scan_points", "16.5", "whole number"]),
    ({"scan_points": True}, ["accuracy.scan_points", "True"]),
    ({"max_steps": 10**400}, ["accuracy.max_steps", "...", "allowed range"]),
    ({"rtol": None}, ["accuracy.rtol", "None"]),
    ({"dr_method": "Limit"}, ["accuracy.dr_method", "limit, threshold, extrapolate"]),
    ({"scan_rtol": 0.5}, ["accuracy.scan_rtol", "[0, 0.1]"]),
])
def test_accuracy_fields_are_typed_field_by_field(kw, words):
    with pytest.raises(InputError) as exc:
        Accuracy(**kw)
    for w in words:
        assert w in str(exc.value)
    assert len(str(exc.value)) < 200  # a value is shown shortened, never whole


def test_accuracy_coerces_only_exactly():
    a = Accuracy(scan_points=16.0, window_points=64.0, rtol=1e-8, max_steps=10**5)
    assert type(a.scan_points) is int and a.scan_points == 16  # 16.0 -> 16 is exact
    assert type(a.rtol) is float and type(a.max_steps) is int
    assert a == Accuracy(rtol=1e-8, max_steps=100_000) and hash(a) == hash(Accuracy(rtol=1e-8, max_steps=100_000))
    assert Accuracy(dr_extrapolate=True).dr_extrapolate is True


@given(st.sampled_from(sorted(f for f in FIELDS if type(FIELDS[f].default) in (int, float))),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**400, 10**400),
                 st.text(max_size=8), st.booleans(), st.none()))
def test_accuracy_stores_a_number_of_its_type_inside_the_table_or_refuses(name, value):
    try:
        a = Accuracy(**{name: value})
    except InputError as exc:
        assert f"accuracy.{name}" in str(exc)
        return
    v = getattr(a, name)
    r = params.RANGES[name]
    assert type(v) is type(FIELDS[name].default) and r.contains(v) and v == value


# ----------------------------------------------------------------------------- 2. flags that were dropped or never set


def test_combined_keeps_the_activation_flags_when_activation_does_not_lower_pc():
    """pc --tbar 1e-6 --criterion combined-dr --barrier-model pogorelov was trusted: the Pogorelov
    p_c (109 p_c(0)) is outside its validity (p/p_c < 0.8), and the early return dropped the flag."""
    rec = pc_record("combined-dr", 1e-6, 1e8, accuracy=LOOSE, barrier_model="pogorelov")
    act = pc_record("activation", 1e-6, 1e8, barrier_model="pogorelov")
    assert "outside_validity" in act["flags"]
    assert rec["activation_pc_ratio"] is None  # the early return
    assert "outside_validity" in rec["flags"] and not rec["trusted"]


@pytest.mark.parametrize("nu", [-0.9, 0.0, 0.04, 0.6])
def test_activation_outside_the_fits_nu_range_is_outside_validity(nu):
    """The num/app fits were simulated for 0.05 <= nu <= 0.5 (pc --criterion activation --nu -0.9 was trusted)."""
    for model in ("num", "app"):
        rec = pc_record("activation", 1.0, 1e8, nu=nu, barrier_model=model)
        assert "outside_validity" in rec["flags"] and not rec["trusted"]


@pytest.mark.parametrize("nu", [FIT_NU_MIN, 1 / 3, FIT_NU_MAX])
def test_activation_inside_the_fits_nu_range_is_trusted(nu):
    assert pc_record("activation", 1.0, 1e8, nu=nu)["trusted"]


def test_activation_in_a_jump_of_the_literal_fit_is_an_informative_flag():
    """A target inside the downward jump at 0.418 raised RuntimeError "undocumented validity flags
    ['in_jump']" (pc --criterion activation --tbar 41.1957)."""
    import generated.barrier as gb

    b = gb.f_p_num_breakpoints()[1]
    left, right = gb.f_p_num_branches(b)[1:3]
    tbar = 0.5 * (left + right) * gb.f_nu(1 / 3)  # ln_time_ratio = 1
    rec = pc_record("activation", tbar, 1e8)
    assert rec["pc_ratio"] == b and "in_jump" in rec["flags"] and rec["trusted"]
    assert validity.FLAGS["in_jump"].exit_code is None


@pytest.mark.parametrize("criterion", ["activation", "kn"])
def test_gamma_below_the_papers_1e3_is_outside_validity(criterion):
    """pc --tbar 1e6 --gamma 97.41 gave 51.2, trusted: only scenes flagged gamma < 1e3."""
    low = pc_record(criterion, 1.0, 500.0, accuracy=LOOSE)
    assert "outside_validity" in low["flags"] and not low["trusted"] and "1e3" in low["note"]
    assert "outside_validity" not in pc_record(criterion, 1.0, 1e3, accuracy=LOOSE)["flags"]


def test_combined_kn_at_tbar_0_is_an_answer():
    """pc --tbar 0 --criterion combined-kn exited 2 with "x_end = 100.00000000000004 outside ...": KN's
    q* sat at the cutoff at Tbar = 0.  Now Tbar = 0 is answered in closed form (q* = q_el, the bare state):
    the combined answer is the activation p_c at T = 0, the zero x0 of the fit, trusted."""
    rec = pc_record("combined-kn", 0.0, 1e8, accuracy=LOOSE)
    x0 = pc_record("activation", 0.0, 1e8)["pc_ratio"]
    assert rec["pc_ratio"] == pytest.approx(x0, abs=1e-7)
    assert rec["trusted"] and validity.exit_code_of(rec["flags"]) == errors.EXIT_OK


def test_combined_kn_at_the_cutoff_is_flagged():
    """q* at the cutoff (Tbar = 1e4, gamma = 1e3): the state there is the bare one; flagged cutoff like kn's."""
    rec = pc_record("combined-kn", 1e4, 1e3, accuracy=LOOSE)
    assert "cutoff" in rec["flags"] and not rec["trusted"]
    assert validity.exit_code_of(rec["flags"]) == errors.EXIT_OUTSIDE_VALIDITY


# ----------------------------------------------------------------------------- 3. the paper's fits under another model


@pytest.mark.parametrize("criterion", ["activation", "combined-dr"])
def test_activation_and_combined_of_another_model_are_paper_component(criterion):
    rec = pc_record(criterion, 1.0, 1e8, accuracy=LOOSE, model="tension", model_params={"tension": 2.0})
    assert "paper_component" in rec["flags"] and not rec["trusted"] and "paper_component" in rec["note"]
    paper = pc_record(criterion, 1.0, 1e8, accuracy=LOOSE, model="paper")
    assert "paper_component" not in paper["flags"]


def test_rg_criteria_of_another_model_are_not_paper_component():
    rec = pc_record("kn", 1.0, 1e8, accuracy=LOOSE, model="tension", model_params={"tension": 2.0})
    assert "paper_component" not in rec["flags"]


# ----------------------------------------------------------------------------- 4. the Python API


@pytest.mark.parametrize("criterion, kw", [("kn", {}), ("dr", {}), ("activation", {"nu": -0.9}),
                                           ("combined-dr", {"barrier_model": "pogorelov"})])
def test_api_results_carry_the_same_validity_as_pc_record(criterion, kw):
    tbar = 1e-6 if criterion == "combined-dr" else 1.0
    res = sb.critical_pressure(tbar, 1e8, criterion, LOOSE, **kw)
    rec = pc_record(criterion, tbar, 1e8, accuracy=LOOSE, **kw)
    assert (res.converged, list(res.flags), res.trusted) == (rec["converged"], rec["flags"], rec["trusted"])
    assert res.pc_ratio == rec["pc_ratio"]


def test_barrier_at_zero_pressure_is_refused_naming_p_ratio():
    with pytest.raises(InputError, match=r"p_ratio = 0\.0 is outside the allowed range \(0, 10\]"):
        sb.barrier(0.0, 1e8)


def test_barrier_over_kT_that_overflows_is_flagged_not_inf():
    b = sb.barrier(0.5, 1e8, tbar=1e-320)
    assert b.F_B_over_kT is None and "nonfinite" in b.flags and not b.trusted
    assert b.F_B_over_YR0sq == sb.barrier(0.5, 1e8).F_B_over_YR0sq
    with pytest.raises(InputError, match="tbar = 0.0"):
        sb.barrier(0.5, 1e8, tbar=0.0)


def test_barrier_results_carry_their_validity():
    ok = sb.barrier(0.5, 1e8, tbar=1.0)
    assert ok.trusted and ok.converged and ok.flags == () and math.isfinite(ok.F_B_over_kT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert "outside_validity" in sb.barrier(0.5, 1e8, nu=0.0).flags
    assert "outside_validity" in sb.barrier(0.9, 1e8, model="pogorelov").flags
    assert "outside_validity" in sb.barrier(0.5, 500.0).flags
    assert sb.barrier(0.5, 1e8, nu=FIT_NU_MAX).trusted


def test_a_study_accuracy_beyond_the_honoured_ranges_survives_internal_copies():
    """`shellbuckle accuracy` (rtol 1e-4) failed with "accuracy.rtol = 0.0001 is outside the allowed range": the
    kappa criterion copies its accuracy (dataclasses.replace) for the threshold D_R bracket, and the copy lost
    beyond_honoured.  Accuracy.replace keeps it; an ordinary Accuracy still refuses the loose value."""
    from shellbuckle.rg.criteria import critical_pressure
    from shellbuckle.rg.flow import Accuracy

    loose = Accuracy.beyond_honoured(rtol=1e-4, atol=1e-6, p_tol=1e-8)
    res = critical_pressure(1.0, 1e8, "kappa", loose)
    assert res.pc_ratio is not None and abs(res.pc_ratio - 0.73677) < 1e-3
    assert loose.replace(p_tol=1e-6).rtol == 1e-4
    with pytest.raises(errors.InputError, match="accuracy.rtol"):
        Accuracy().replace(rtol=1e-4)


def test_simulate_refuses_a_burn_in_that_drops_every_sample(tmp_path, capsys):
    """--burn-in counts samples: one that drops all of them gave an empty spectrum marked trusted before."""
    from shellbuckle.cli import main

    code = main(["simulate", "--tbar", "1", "--steps", "400", "--sample-every", "10", "--burn-in", "40",
                 "--out", str(tmp_path / "x.h5"), "--no-progress"])
    assert code == errors.EXIT_INPUT and "--burn-in = 40" in capsys.readouterr().err
    assert not (tmp_path / "x.h5").exists()
