"""Forward sensitivities S = d(s, k, P, y)/dp of a recorded flow, and from them the
derivative of a margin in the bare pressure (docs/notes/numerics/, "Newton on the
sensitivities").

dS/dtau = J S, S(0) = e_P (p enters only through P(Lambda)), with the exact
generated Jacobian J of generated/rg_stiff.py (the same SymPy right-hand side as
generated/rg_flow.py).  The kernels are generated into every model's rg_stiff.py
(derive/templates/rg_stiff.py.jinja: forward_sensitivities, end_slope); this module picks the model's.
The flow itself is the DOP853 trajectory at its accepted
steps; between steps the state is the cubic Hermite interpolant of (y, F), and the
linear equation for S is integrated with classical RK4 on sub-steps of |J| h <= 0.5.
That is a few-digit derivative (the Hermite state is O(h^4)), which is what a
safeguarded Newton step needs; it is checked against central differences of the
margin in tests/test_stiff.py.
"""

from __future__ import annotations

import numba
import numpy as np

from generated import rg_stiff as _G

JH_MAX = 0.5  # |J| h per RK4 sub-step


@numba.njit(cache=True)
def hermite_dips_below_zero(va, wda, vb, wdb, npts):
    """Does the cubic Hermite of values va, vb and scaled slopes wda = w da, wdb = w db
    fall to <= 0 at one of the npts - 2 interior points of linspace(0, 1, npts)?
    (the same floating-point expression as the vectorized test it replaces)."""
    for i in range(1, npts - 1):
        t = i / (npts - 1)
        h00 = (1 + 2 * t) * (1 - t) ** 2
        h10 = t * (1 - t) ** 2
        h01 = t * t * (3 - 2 * t)
        h11 = t * t * (t - 1)
        if h00 * va + h10 * wda + h01 * vb + h11 * wdb <= 0.0:
            return True
    return False


def end_slope(traj: np.ndarray, tbar: float, which: int, jh_max: float = JH_MAX, stiff=None) -> float:
    """d(margin at the end point s = s_end)/dp of margin ``which`` (0 r, 1 h, 2 k):
    grad margin . (S - F S_s/F_s), the end being at fixed s, not at fixed arc length.

    ``stiff``: the model's stiff kernels (shellbuckle.models.BoundKernels.stiff(), parameters bound);
    None: the paper's generated/rg_stiff.py.  The kernel (end_slope, forward_sensitivities) is printed
    into every model's rg_stiff.py from derive/templates/rg_stiff.py.jinja."""
    g = _G if stiff is None else stiff
    return float(g.end_slope(traj, float(tbar), int(which), float(jh_max)))


def sensitivities(traj: np.ndarray, tbar: float, jh_max: float = JH_MAX, stiff=None):
    """(S, F) at each recorded step of traj ((n, 5): tau, s, k, P, y): the generated forward_sensitivities."""
    g = _G if stiff is None else stiff
    return g.forward_sensitivities(traj, float(tbar), float(jh_max))


@numba.njit(cache=True)
def hermite_root(va, da, vb, db, w):
    """Smallest t in (0, 1) where the cubic Hermite of values va > 0 >= vb and slopes da, db
    (per unit p) over an interval of width w vanishes: the first of 16 cells where it is
    <= 0, then 30 bisections; -1 if it stays > 0 on those 16 points (not expected)."""
    c0 = va
    c1 = w * da
    c2 = 3.0 * (vb - va) - w * (2.0 * da + db)
    c3 = 2.0 * (va - vb) + w * (da + db)
    a = 0.0
    b = -1.0
    for i in range(1, 17):
        t = i / 16.0
        if c0 + t * (c1 + t * (c2 + t * c3)) <= 0.0:
            b = t
            break
        a = t
    if b < 0.0:
        return -1.0
    for _ in range(30):
        mid = 0.5 * (a + b)
        if c0 + mid * (c1 + mid * (c2 + mid * c3)) > 0.0:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)
