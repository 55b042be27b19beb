"""Root bracketing without scipy.optimize (importing it costs ~1 s of start-up).

``brentq`` is a line-by-line port of scipy's C implementation
(scipy/optimize/Zeros/brentq.c): the same iterates, so the same root, for the same
function, bracket and tolerances (checked against scipy in tests/test_stiff.py).
"""

from __future__ import annotations

import math

_EPS = 2.220446049250313e-16


class NoSignChange(ArithmeticError):
    """f(a) and f(b) have the same sign: the bracket of a root was lost (a numerical failure of the
    caller's scan, not bad input: an ArithmeticError, exit 3)."""


def brentq(f, a: float, b: float, xtol: float = 2e-12, rtol: float = 4 * _EPS, maxiter: int = 100) -> float:
    """Root of f in [a, b] (f(a), f(b) of opposite sign), as scipy.optimize.brentq (which raises
    ValueError where this raises NoSignChange)."""
    if xtol <= 0:
        raise ValueError(f"xtol = {xtol!r}: must be > 0")
    if rtol < 4 * _EPS:
        raise ValueError(f"rtol = {rtol!r}: must be >= 4 eps = {4 * _EPS:g}")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise NoSignChange(f"brentq on [{xpre!r}, {xcur!r}]: f(a) = {fpre:g} and f(b) = {fcur:g} have the same "
                           "sign (no bracket)")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise RuntimeError(f"brentq: no convergence in maxiter = {maxiter} iterations (last x = {xcur!r})")
