"""The paper's barrier fits, transcribed once (Eqs. eq:fnum, eq:fnu, eq:fapp): f_p,num, its jumps, crossings and zero.

Step 4 of derive/barrier.py's docstring; the symbols are derive/pogorelov.py's.
"""

from __future__ import annotations

from functools import cache

import mpmath as mp
import sympy as sp

from .pogorelov import nu, x


def _F(s: str) -> sp.Float:
    return sp.Float(s, 30)


# Eq. (eq:fnum): the printed branches are 2 f_p,num (two dimples).  Each term is
# (coefficient, basis) with basis an integer power of x, ("exp", k) for exp(k x) or
# ("pow", k) for x^k, all numbers as printed (the text is kept for the rounding analysis).
FNUM_BREAKS = (_F("0.198"), _F("0.418"), _F("0.910"))
FNUM_TERMS = (
    # f4: x < 0.198
    (("20.05584", 0), ("4.911410", ("pow", "-2.815042"))),
    # f3: 0.198 < x < 0.418
    (("-9.090486", 0), ("12.55716", ("pow", "-2.272675"))),
    # f2: 0.418 < x < 0.910
    (
        ("-74.00287", 0),
        ("-691.7514", ("exp", "-1.026248")),
        ("0.01542655", -6),
        ("0.005939230", -5),
        ("-0.5782996", -4),
        ("12.10501", -3),
        ("-83.49014", -2),
        ("389.3926", -1),
        ("6.859172", 1),
        ("-0.7489285", 2),
        ("-1.683589", 3),
    ),
    # f1: x > 0.910
    (
        ("-8490.551", 0),
        ("-12199.07", ("exp", "-0.07155726")),
        ("4504.429", -6),
        ("-10596.10", -5),
        ("-619.6270", -4),
        ("9590.704", -3),
        ("7692.978", -2),
        ("-2309.406", -1),
        ("1804.463", 1),
        ("18542.43", 2),
        ("-8762.693", 3),
    ),
)


def _basis(b, shift=None):
    """x^b, exp(k x) or x^k; ``shift`` maps a printed text to a perturbed value."""
    val = (lambda s: _F(s) + shift.get(s, 0)) if shift else _F
    if isinstance(b, int):
        return x**b
    kind, k = b
    return sp.exp(val(k) * x) if kind == "exp" else x ** val(k)


def _branch(terms, shift=None):
    val = (lambda s: _F(s) + shift.get(s, 0)) if shift else _F
    return sp.Add(*[val(c) * _basis(b, shift) for c, b in terms])


def _printed_numbers(terms):
    for c, b in terms:
        yield c
        if not isinstance(b, int):
            yield b[1]


FNUM_TWO_DIMPLE = tuple(_branch(t) for t in FNUM_TERMS)
FNUM_BRANCH_NAMES = ("f4", "f3", "f2", "f1")  # in increasing x, as the paper numbers them
# Eq. (eq:fnu)
F_NU_FIT = _F("0.9754744") + _F("0.08569536") * nu
# Eq. (eq:fapp) (= Eq. eq:FBarrapp)
F_P_APP_RAW = _F("1.44") * (1 - x) ** 2 * (x**-3 + _F("34.1") / x)


# ---------------------------------------------------------------------------
# 4. the fits: single-dimple f_p,num, its jumps, continuous variant, zero
def fnum_single() -> tuple[sp.Expr, ...]:
    """Single-dimple branches f4/2, f3/2, f2/2, f1/2 in increasing x (half the printed cases)."""
    return tuple(b / 2 for b in FNUM_TWO_DIMPLE)


def _mp(expr):
    return sp.lambdify(x, expr, modules="mpmath")


@cache
def fit_analysis(dps: int = 30) -> dict:
    """Jumps of the literal f_p,num, crossings of adjacent branches, the zero x0 of f1.

    Everything is for the single-dimple f_p,num (half the printed 2 f_p,num).
    x0 uncertainty: first-order effect on x0 of half a unit in the last printed digit of
    each f1 coefficient.
    """
    with mp.workdps(dps):
        br = [_mp(b) for b in fnum_single()]
        jumps, crossings = [], []
        for i, b in enumerate(FNUM_BREAKS):
            bm = mp.mpf(str(b))
            left, right = br[i](bm), br[i + 1](bm)
            jumps.append(
                {"at": bm, "left": left, "right": right, "jump": right - left, "relative": (right - left) / left}
            )
            crossings.append(
                mp.findroot(
                    lambda t: br[i](t) - br[i + 1](t), (bm - mp.mpf("0.01"), bm + mp.mpf("0.01")), solver="anderson"  # noqa: B023 - called at once, inside the loop
                )
            )
        x0 = mp.findroot(br[3], (mp.mpf("0.99"), mp.mpf("1.0")), solver="anderson")
        slope = mp.diff(br[3], x0)
        # coefficient rounding: each printed number of f1 perturbed by half a unit in its last digit
        d = sp.Symbol("d")
        spread, var = mp.mpf(0), mp.mpf(0)
        for s in _printed_numbers(FNUM_TERMS[3]):
            half_ulp = mp.mpf(5) * mp.mpf(10) ** (-(len(s.split(".")[1]) + 1))
            g = sp.lambdify((x, d), _branch(FNUM_TERMS[3], {s: d}) / 2, modules="mpmath")
            effect = abs(mp.diff(lambda e: g(x0, e), 0)) * half_ulp  # noqa: B023 - called at once, inside the loop
            spread += effect
            var += effect**2 / 3  # rounding error uniform in +-half_ulp
        # near the zero f_p,num ~ |slope| (x0 - x): small-Tbar limit x ~ x0 - Tbar/(f_nu |slope|)
        x1 = mp.mpf(1)
        return {
            "jumps": jumps,
            "crossings": crossings,
            "x0": x0,
            "slope_at_x0": slope,
            "x0_uncertainty": spread / abs(slope),  # worst case (all roundings add up)
            "x0_uncertainty_rms": mp.sqrt(var) / abs(slope),  # independent uniform roundings
            "second_derivative_at_x0": mp.diff(br[3], x0, 2),
            "value_at_1": br[3](x1),
        }


def _fnum_piecewise(breaks, x0):
    b = fnum_single()
    return sp.Piecewise(
        (sp.Integer(0), x >= x0),
        (b[3], x > breaks[2]),
        (b[2], x > breaks[1]),
        (b[1], x > breaks[0]),
        (b[0], True),
    )


def fnum_literal() -> sp.Piecewise:
    """Single-dimple f_p,num as printed (halved), zero from its zero x0 < 1 on.

    At a printed breakpoint b the lower-x branch is used (the paper leaves x = b open).
    """
    fa = fit_analysis()
    return _fnum_piecewise(FNUM_BREAKS, sp.Float(fa["x0"], 30))


def fnum_continuous() -> sp.Piecewise:
    """Continuous variant: same branches, breakpoints moved to where adjacent branches cross."""
    fa = fit_analysis()
    return _fnum_piecewise(tuple(sp.Float(c, 30) for c in fa["crossings"]), sp.Float(fa["x0"], 30))


def fapp() -> sp.Piecewise:
    """f_p,app of Eq. (eq:fapp), zero for x >= 1 (no barrier above p_c; the printed form grows again)."""
    return sp.Piecewise((sp.Integer(0), x >= 1), (F_P_APP_RAW, True))
