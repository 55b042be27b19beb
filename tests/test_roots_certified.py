"""Certified smallest roots for every model and criterion (issue 20, items 2-4).

* the generated modules of every model define every name they call (rg_stiff.py of a kernel of
  degree > 2 in q^2 called ``double_zero_u`` without defining it), and each model's stiff module runs;
* a lost bracket is a numerical failure (exit 3, flagged), never bad input;
* Tbar = 0 is the classical double zero of the model's kernel exactly; T -> 0 tends to it;
* the smallest root and the windows above it against a brute-force dense scan of the margin, for
  hypothesis-generated parameters inside each model family (tension, substrate, kappa6);
* the tension shift identity p_c(tension) = p_c,paper + tension for dr, kn and kappa.

The differential tests run at a coarse tolerance (the margins' values, not the last digits, are under
test) in the blow-up regime Tbar >= 0.3 where flows are cheap.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shellbuckle import models
from shellbuckle.rg import criteria as C
from shellbuckle.rg import flow
from shellbuckle.rg import scan as S
from shellbuckle.rg import zero as Z
from shellbuckle.rg.flow import Accuracy

ROOT = Path(__file__).resolve().parent.parent
GAMMA = 1e8
COARSE = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-7)
BRUTE_SPACING = 0.005  # the brute-force scan of the margin over p


# ------------------------------------------------------------------ 1. generated modules


def _generated_files():
    return (sorted((ROOT / "generated").glob("*.py")) + sorted((ROOT / "generated" / "models").glob("*/*.py"))
            + sorted((ROOT / "tests" / "data" / "models").glob("*/*.py")))


@pytest.mark.parametrize("path", _generated_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_generated_modules_define_every_name_they_call(path):
    from derive.codegen import undefined_names

    assert undefined_names(path.read_text()) == []


def test_render_refuses_a_module_calling_an_undefined_kernel():
    """What derive (and derive --check, which renders the same way) does with the old kappa6 bug."""
    import sympy as sp

    from derive.codegen import GeneratedModule, KernelSpec, render
    from derive.rg import DoubleZeroU

    x = sp.Symbol("x", positive=True)
    spec = KernelSpec("margin", (x,), (("m", x + DoubleZeroU(x, x)),), "calls a kernel it does not define")
    mod = GeneratedModule("broken.py", "tests", "kernels.py.jinja", [spec], {"module_doc": "x", "jit": False})
    with pytest.raises(RuntimeError, match="undefined names double_zero_u"):
        render(mod)
    ok = GeneratedModule("fine.py", "tests", "kernels.py.jinja",
                         [KernelSpec("margin", (x,), (("m", x + 1),), "fine")], {"module_doc": "x", "jit": False})
    assert "def margin(x)" in render(ok)


@pytest.mark.parametrize("name", models.builtin_names())
def test_stiff_module_of_every_model_runs_and_agrees_with_dop853(name):
    """Each built-in model's rg_stiff.py (Rodas4, exact Jacobian) compiles, runs a flow, and its
    margins agree with the same flow by rg_flow.py's DOP853 (kappa6 raised TypingError before)."""
    m = models.load(name)
    kern = m.kernels()
    stiff = kern.stiff() if name != "paper" else None
    if name == "paper":
        from generated import rg_stiff as stiff
    assert stiff is not None, f"{name}: no rg_stiff.py"
    acc = Accuracy(rtol=1e-10, atol=1e-12)
    a, _ = flow.run(0.5, GAMMA, 0.3, acc, kernels=kern)
    b, _ = flow.run(0.5, GAMMA, 0.3, acc, kernels=stiff)
    assert a.status == b.status == "end"
    for key in ("min_r", "min_h", "min_k", "k_end", "P_end", "y_end"):
        va, vb = getattr(a, key), getattr(b, key)
        assert math.isfinite(vb) and abs(va - vb) <= 1e-6 * max(1.0, abs(va)), (key, va, vb)


# ------------------------------------------------------------------ 2. a lost bracket


def test_lost_bracket_is_a_numerical_failure_not_bad_input():
    from shellbuckle.errors import EXIT_NUMERICAL, classify
    from shellbuckle.rg.roots import NoSignChange, brentq

    with pytest.raises(NoSignChange) as exc:
        brentq(lambda p: 1.0 + p, 0.0, 1.0)
    assert not isinstance(exc.value, ValueError)  # (ValueError is classified as bad input)
    assert classify(exc.value)[0] == EXIT_NUMERICAL


def test_lost_bracket_inside_critical_pressure_is_flagged(monkeypatch):
    """If the scan loses its bracket the answer is null, flagged no_bracket (exit 3), not an exception."""
    from shellbuckle import validity
    from shellbuckle.rg.roots import NoSignChange

    def lose(*a, **k):
        raise NoSignChange("f(a) = -1 and f(b) = -2 have the same sign (no bracket)")

    monkeypatch.setattr(S, "brentq", lose)  # the root's Brent (rg/scan.py)
    res = C.critical_pressure(1.0, GAMMA, "dr", COARSE, newton=False)
    rec = validity.pc(res.as_dict())
    assert rec["pc_ratio"] is None and "no_bracket" in rec["flags"] and not rec["trusted"]
    assert validity.exit_code_of(rec["flags"]) == 3


# ------------------------------------------------------------------ 3. T = 0 and T -> 0


@pytest.mark.parametrize("criterion", ["dr", "kn"])
def test_zero_temperature_paper_is_exactly_one(criterion):
    res = C.critical_pressure(0.0, GAMMA, criterion)
    assert res.pc_ratio == 1.0 and res.pc_error_estimate == 0.0 and not res.flags
    assert res.q_star_over_q_el == pytest.approx(1.0, rel=1e-6)
    kap = C.critical_pressure(0.0, GAMMA, "kappa")
    assert kap.pc_ratio is None and not kap.converged


# model (a built-in name, or a folder under tests/data/models), its parameter, the values to draw.
# q8 (D += kappa_8 q^8, degree 4 in q^2) was generated once by
# `python -m derive --model tests/data/models/q8.py --out tests/data/models/q8`.
Q8 = str(ROOT / "tests" / "data" / "models" / "q8")
_FAMILIES = {
    "tension": ("tension", "tension", st.floats(-0.8, 5.0)),
    "substrate": ("substrate", "K", st.floats(0.0, 5.0)),
    "kappa6": ("kappa6", "kappa6", st.floats(0.0, 2.0)),
    "q8": (Q8, "kappa8", st.floats(0.0, 2.0)),
}


@pytest.mark.parametrize("name", sorted(_FAMILIES))
def test_zero_temperature_is_the_classical_double_zero_of_the_kernel(name):
    """Tbar = 0: the model's classical double zero exactly, for dr and kn, and it is the minimum of
    p*(q) = A(q)/(2 q^2) of the compiled kernel (kappa6 gave 1.060156 against 1.045798)."""
    model, param, values = _FAMILIES[name]
    m = models.load(model)

    @settings(max_examples=6)
    @given(values)
    def check(v):
        k = m.kernels({param: v})
        classical = m.classical_pc_ratio({param: v})
        for crit in ("dr", "kn"):
            res = C.critical_pressure(0.0, GAMMA, crit, kernels=k)
            assert res.pc_ratio == classical and not res.flags, (crit, res.pc_ratio, classical, res.note)
        x, p_min, _ = Z.x_double_zero(k, GAMMA, 100.0)
        assert p_min == pytest.approx(classical, rel=1e-12)
        assert float(k.reduced_kernel(1.0, classical, 1.0, x)) == pytest.approx(0.0, abs=1e-9)

    check()


@pytest.mark.parametrize("name,param,value", [("kappa6", "kappa6", 0.5),
                                              ("substrate", "K", 0.5)])
def test_small_temperature_tends_to_the_classical_double_zero(name, param, value):
    """p_c(T) < p_c(0) and p_c(0) - p_c(T) ~ 0.11 Tbar^(1/5) (docs/notes/reproduction.md): at Tbar = 1e-10
    within 0.25 Tbar^(1/5) = 2.5e-3 below the classical value, through the scan and the threshold root
    (the D_R threshold 1e-3 alone puts the root ~1.3e-3 lower: the kn margin, not the threshold)."""
    m = models.load(name)
    k = None if param is None else m.kernels({param: value})
    classical = 1.0 if param is None else m.classical_pc_ratio({param: value})
    tbar = 1e-10
    res = C.critical_pressure(tbar, GAMMA, "dr", Accuracy(dr_method="threshold", dr_threshold=1e-6), kernels=k,
                              check_interval=False)
    assert res.pc_ratio is not None and "root_uncertified" not in res.flags
    assert classical - 0.25 * tbar**0.2 < res.pc_ratio <= classical


# ------------------------------------------------------------------ 4. smallest root against brute force


def _check_against_brute(criterion, tbar, kernels):
    """The root is the smallest buckled pressure: on a dense grid from p = 0 (every flow at COARSE, no
    loose flows, no refinement: the reference) the margin is > 0 below it, and <= 0 just above it."""
    res = C.critical_pressure(tbar, GAMMA, criterion, COARSE, kernels=kernels)
    if res.pc_ratio is None:  # (kappa: D_R first at these parameters)
        assert criterion == "kappa", res.note
        return
    assert "root_uncertified" not in res.flags, res.note
    for p in np.arange(0.0, res.pc_ratio - 1e-6, BRUTE_SPACING):
        m = C.margin(criterion, float(p), tbar, GAMMA, COARSE, kernels)
        assert m.value > 0.0, (criterion, tbar, float(p), m.value, res.pc_ratio, res.note)
    above = C.margin(criterion, res.pc_ratio + 1e-6, tbar, GAMMA, COARSE, kernels)
    assert above.value <= 0.0, (criterion, tbar, res.pc_ratio, above.value)


@pytest.mark.parametrize("name", sorted(_FAMILIES))
@pytest.mark.parametrize("criterion", ["dr", "kn", "kappa"])
def test_smallest_root_against_a_dense_scan(name, criterion):
    model, param, values = _FAMILIES[name]
    m = models.load(model)

    @settings(max_examples=4)
    @given(values, st.floats(0.3, 5.0))
    def check(v, tbar):
        _check_against_brute(criterion, tbar, m.kernels({param: v}))

    check()


@pytest.mark.parametrize("criterion", ["dr", "kn", "kappa"])
def test_smallest_root_against_a_dense_scan_asymmetric_routing(criterion):
    """The other routing (paper-asymmetric), where the KN margin dips into a window below the root
    the coarse scan finds (Tbar = 1)."""
    k = models.load("paper-asymmetric").kernels()

    @settings(max_examples=4)
    @given(st.floats(0.3, 5.0))
    def check(tbar):
        _check_against_brute(criterion, tbar, k)

    check()


def test_paper_asymmetric_smallest_root_and_windows():
    """The buckled set at Tbar = 1 (kn) is [0.72157, 0.7622] u [0.8186, ...): the smallest root is
    0.7215716, not 0.818577 (the KN-through-D_R root above the window, formerly exit 3); at Tbar = 2
    there are two gaps above the root (non_interval was false)."""
    from shellbuckle import validity

    k = models.load("paper-asymmetric").kernels()
    one = validity.pc(C.critical_pressure(1.0, GAMMA, "kn", COARSE, kernels=k).as_dict())
    assert one["pc_ratio"] == pytest.approx(0.7215716, abs=2e-7) and one["trusted"]
    assert one["non_interval"] and len(one["windows"]) == 1
    (a, b), = one["windows"]
    assert a == pytest.approx(0.76222, abs=1e-4) and b == pytest.approx(0.81858, abs=1e-4)
    # the window is real: a flow inside it does not buckle, flows on either side do
    for p, buckled in ((0.74, True), (0.79, False), (0.83, True)):
        assert (C.margin("kn", p, 1.0, GAMMA, COARSE, k).value <= 0.0) == buckled, p
    two = validity.pc(C.critical_pressure(2.0, GAMMA, "kn", COARSE, kernels=k).as_dict())
    assert two["pc_ratio"] == pytest.approx(0.6374054, abs=2e-7)
    assert two["non_interval"] and "non_interval" in two["flags"] and len(two["windows"]) == 2
    for a, b in two["windows"]:
        assert C.margin("kn", 0.5 * (a + b), 2.0, GAMMA, COARSE, k).value > 0.0


# ------------------------------------------------------------------ 5. the tension shift identity


@settings(max_examples=3)
@given(st.floats(-0.5, 3.0))
def test_tension_shift_identity_for_every_criterion(t):
    """D = kappa q^4 + (sigma - p R0/2) q^2 + Y/R0^2: p_c(tension) = p_c,paper + tension, for every
    criterion (the whole solver: bracket, certified scan, Brent) at Tbar = 1 (blow-up regime)."""
    k = models.load("tension").kernels({"tension": t})
    for crit in ("dr", "kn", "kappa"):
        ten = C.critical_pressure(1.0, GAMMA, crit, COARSE, kernels=k, check_interval=False)
        ref = C.critical_pressure(1.0, GAMMA, crit, COARSE, check_interval=False)
        assert ten.pc_ratio - ref.pc_ratio == pytest.approx(t, abs=1e-6), crit
