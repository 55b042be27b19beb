"""Forward sensitivities S = d(s, k, P, y)/dp of a recorded flow, and from them the
derivative of a margin in the bare pressure (docs/notes/numerics/, "Newton on the
sensitivities").

dS/dtau = J S, S(0) = e_P (p enters only through P(Lambda)), with the exact
generated Jacobian J of generated/rg_stiff.py (the same SymPy right-hand side as
generated/rg_flow.py).  The flow itself is the DOP853 trajectory at its accepted
steps; between steps the state is the cubic Hermite interpolant of (y, F), and the
linear equation for S is integrated with classical RK4 on sub-steps of |J| h <= 0.5.
That is a few-digit derivative (the Hermite state is O(h^4)), which is what a
safeguarded Newton step needs; it is checked against central differences of the
margin in tests/test_stiff.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from generated import rg_stiff as _G

JH_MAX = 0.5  # |J| h per RK4 sub-step


@numba.njit(cache=True)
def _jnorm(Jm):
    m = 0.0
    for i in range(4):
        r = 0.0
        for j in range(4):
            r += abs(Jm[i, j])
        m = max(m, r)
    return m


@numba.njit(cache=True)
def _matvec(A, v, out):
    for i in range(4):
        out[i] = 0.0
        for j in range(4):
            out[i] += A[i, j] * v[j]


@numba.njit(cache=True)
def sensitivities(traj, tbar, jh_max):
    """S at each recorded step of traj ((n, 5): tau, s, k, P, y), RK4 on sub-steps with
    |J| h <= jh_max; returns S (n, 4) and F (n, 4)."""
    n = traj.shape[0]
    S = np.zeros((n, 4))
    S[0, 2] = 1.0
    F = np.empty((n, 4))
    yv = np.empty(4)
    for r in range(n):
        for i in range(4):
            yv[i] = traj[r, i + 1]
        _G._rhs(yv, tbar, F[r])
    J0 = np.empty((4, 4))
    J1 = np.empty((4, 4))
    Jh = np.empty((4, 4))
    ya = np.empty(4)
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    cur = np.empty(4)
    tmp = np.empty(4)
    if n > 1:
        _G.jacobian(traj[0, 1:], tbar, J1)  # J at the start (J1 is J0 of the next sub-step)
    for r in range(1, n):
        h = traj[r, 0] - traj[r - 1, 0]
        y0 = traj[r - 1, 1:]
        y1 = traj[r, 1:]
        # (J1 = J(y0): the last sub-step of the previous step ended at the Hermite state at
        # t = 1, which is y0 exactly)
        nsub = max(1, math.ceil(h * _jnorm(J1) / jh_max))
        for i in range(4):
            cur[i] = S[r - 1, i]
        for m in range(nsub):
            ta = m / nsub
            tb = (m + 1) / nsub
            tm = 0.5 * (ta + tb)
            hs = h / nsub
            J0[:, :] = J1
            _G._hermite(y0, F[r - 1], y1, F[r], h, tm, ya)
            _G.jacobian(ya, tbar, Jh)
            _G._hermite(y0, F[r - 1], y1, F[r], h, tb, ya)
            _G.jacobian(ya, tbar, J1)
            _matvec(J0, cur, k1)
            for i in range(4):
                tmp[i] = cur[i] + 0.5 * hs * k1[i]
            _matvec(Jh, tmp, k2)
            for i in range(4):
                tmp[i] = cur[i] + 0.5 * hs * k2[i]
            _matvec(Jh, tmp, k3)
            for i in range(4):
                tmp[i] = cur[i] + hs * k3[i]
            _matvec(J1, tmp, k4)
            for i in range(4):
                cur[i] += hs / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
        for i in range(4):
            S[r, i] = cur[i]
    return S, F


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


@numba.njit(cache=True)
def _end_slope(traj, tbar, which, jh_max):
    S, F = sensitivities(traj, tbar, jh_max)
    n = traj.shape[0] - 1
    t = np.empty(4)
    for i in range(4):
        t[i] = S[n, i] - F[n, i] * (S[n, 0] / F[n, 0])
    return _G.margin_slopes(traj[n, 1], traj[n, 2], traj[n, 3], traj[n, 4], t[0], t[1], t[2], t[3])[which]


def end_slope(traj: np.ndarray, tbar: float, which: int, jh_max: float = JH_MAX) -> float:
    """d(margin at the end point s = s_end)/dp of margin ``which`` (0 r, 1 h, 2 k):
    grad margin . (S - F S_s/F_s), the end being at fixed s, not at fixed arc length."""
    return float(_end_slope(traj, float(tbar), int(which), float(jh_max)))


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
