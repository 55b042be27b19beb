"""The paper's printed formulas, for comparison with derive/ (tests only).

The forms derive/equations.py also compares (the I's, the beta functions, the unrescaled
flows, the rescaling exponents) are transcribed once, in derive/printed.py, and re-exported
here; the forms below only the tests use (Eq. eq:D, the corrected Eq. beta_kappaR, the
diagram integrands) are transcribed here.  Each is labelled with its equation in
../shared/seeds/000_de8ecdc75d26d6e0.txt.  Nothing in derive/ or shellbuckle/ imports this file.
"""

import sympy as sp

from derive.loops import D0 as D  # noqa: F401
from derive.model import R0, Lam, Y, kappa, kT, p
from derive.printed import (  # noqa: F401 - re-exported for tests/test_derivation.py
    RESCALING,
    I_kappa1_corrected,
    I_kappa1_printed,
    I_kappa2,
    I_p,
    YR_flow,
    _unrescaled_subs,
    beta_kappa_loop,
    beta_p_loop,
    beta_Y_loop,
    kappaR_flow_printed,
    pR_flow,
)
from derive.rg import DR, YR, q

R = R0
pi = sp.pi


def D_shell():  # Eq. (eq:D)
    return kappa * Lam**4 - p * R * Lam**2 / 2 + Y / R**2


def kappaR_flow_corrected():  # Eq. (beta_kappaR) with Y_R^2 in the second term (erratum 2)
    return 3 * kT * YR * q**2 / (16 * pi * DR) - 3 * kT * YR**2 * q**2 / (8 * pi * R**2 * DR**2) * (
        sp.Rational(11, 12) + _unrescaled_subs(I_kappa1_corrected()) / DR**2 + _unrescaled_subs(I_kappa2()) / DR**4
    )


# Eq. (diagconc) and Eq. (diagcond-g): the printed one-loop integrands, as functions
# building delta D(q) from momenta (used with the same truncated-series machinery).
def diagconc_integrand(G, bracket, k, q, kpq2, kmq2):
    # A Y G(k+q/2) [q P^T(k-q/2) (k+q/2)]^2, with A G = kT/D
    return G(kpq2) * bracket(q, kmq2, kpq2) * bracket(q, kmq2, kpq2) * Y


def diagcondg_integrand(G, bracket, k, q, kpq2, kmq2):
    # -(Y^2 A^2/(kT R0^2)) G(k+q/2) G(k-q/2) [ ... ]
    b1 = bracket(q, kpq2, kmq2)
    b2 = bracket(q, kmq2, kpq2)
    b3 = bracket(kmq2, q, kpq2)
    inner = b1 * b1 - b2 * b1 + b2 * b3 * 2 + b3 * b3 * sp.Rational(1, 2)
    return G(kpq2) * G(kmq2) * inner * (-(Y**2) / (kT * R**2))
