"""KN's Newton on the sensitivities: the cubic Hermite dip test of the coarse scan, and rtsafe for the root.

With the margin's slope dh/dp from the forward sensitivities (shellbuckle/rg/sensitivity.py, the model's rg_stiff.py):
docs/notes/numerics/, "KN p_c in 0.6 ms".
"""

from __future__ import annotations

import math

from shellbuckle.rg.margin import Margin, MarginCache

_T_POINTS = 33  # the cubic Hermite test looks at the interior points of linspace(0, 1, 33)


def hermite_dips(a: float, b: float, ma: Margin, mb: Margin) -> bool:
    """Could the margin have a local minimum, or fall to <= 0, between a and b?

    From the values and slopes at both ends: a minimum inside shows as slope < 0 at a
    and > 0 at b; otherwise the cubic Hermite interpolant is checked for a value <= 0.
    Without both slopes: True (the point between them must be sampled).
    """
    da, db = ma.slope, mb.slope
    if da is None or db is None:
        return True
    if da < 0.0 < db:
        return True
    from shellbuckle.rg.sensitivity import hermite_dips_below_zero  # (imported with the slopes)

    return bool(hermite_dips_below_zero(ma.value, (b - a) * da, mb.value, (b - a) * db, _T_POINTS))


def _hermite_root(va: float, da: float, vb: float, db: float, w: float) -> float | None:
    """Smallest t in (0, 1) where the cubic Hermite of values va > 0 >= vb and slopes da, db
    over an interval of width w vanishes (None if not found: not expected)."""
    from shellbuckle.rg.sensitivity import hermite_root  # (imported with the slopes)

    t = hermite_root(va, da, vb, db, w)
    return None if t < 0.0 else float(t)


def newton_root(f: MarginCache, lo: float, hi: float, xtol: float, maxiter: int = 100) -> float | None:
    """Root in [lo, hi] (margin > 0 at lo, <= 0 at hi) by Newton on the sensitivity slopes
    inside the maintained bracket, bisecting where a Newton step leaves the bracket or
    does not halve the step before last (Numerical Recipes' rtsafe).  None without a
    slope at either end (then Brent).  The ends may be loose-flow margins (their sign is
    trusted); the first step from one is only a better start, convergence is judged on
    full-tolerance margins."""
    m_lo, m_hi = f.sign(lo), f.sign(hi)
    ends = [(abs(m.value), x, m) for x, m in ((lo, m_lo), (hi, m_hi)) if m.slope]
    if not ends:
        return None
    _, x, m = min(ends)
    tight = f.cache.get(x) is m
    dx_old = dx = hi - lo
    t = _hermite_root(m_lo.value, m_lo.slope, m_hi.value, m_hi.slope, hi - lo) if len(ends) == 2 else None
    if t is not None and lo < lo + t * (hi - lo) < hi:
        # first iterate: the root of the cubic Hermite of both ends (values and slopes), a
        # loose flow where its sign is trusted (its Newton step is then only a better start)
        x = lo + t * (hi - lo)
        m = f.sign(x)
        tight = f.cache.get(x) is m
        if m.value > 0.0:
            lo = x
        else:
            hi = x
        dx_old = dx = hi - lo
    for _ in range(maxiter):
        xn = x - m.value / m.slope if m.slope else math.nan
        if not (lo < xn < hi) or abs(2.0 * m.value) > abs(dx_old * m.slope):
            xn = 0.5 * (lo + hi)
        dx_old, dx = dx, abs(xn - x)
        x = xn
        if (tight and dx < 0.5 * xtol) or hi - lo < xtol:
            return float(x)
        m, tight = f(x), True
        if m.value > 0.0:
            lo = x
        else:
            hi = x
    return float(x)
