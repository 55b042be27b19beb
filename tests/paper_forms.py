"""The paper's printed formulas, transcribed once, for comparison with derive/.

Each is labelled with its equation in ../shared/seeds/000_de8ecdc75d26d6e0.txt.
``*_printed`` is the formula exactly as printed; ``*_corrected`` is the form the
derivation gives where the print has a misprint (see docs/errata.md).  Nothing in
derive/ or shellbuckle/ imports this file.
"""

import sympy as sp

from derive.loops import D0 as D
from derive.model import Lam, R0, Y, kT, kappa, p
from derive.rg import DR, YR, kR, pR, q

R = R0
pi = sp.pi


def I_kappa1_printed():  # Eq. (eq:Ikappa1)
    return sp.Rational(1, 12) * (
        3 * p * Y / R - p**2 * R**2 * Lam**4 - 16 * kappa * Y / R**2 * Lam**4 + 7 * kappa * p * R * Lam**6
        - 8 * kappa**2 * Lam**8
    )


def I_kappa1_corrected():  # Eq. (eq:Ikappa1) with the missing Lambda^2 in the first term
    return sp.Rational(1, 12) * (
        3 * p * Y * Lam**2 / R - p**2 * R**2 * Lam**4 - 16 * kappa * Y / R**2 * Lam**4
        + 7 * kappa * p * R * Lam**6 - 8 * kappa**2 * Lam**8
    )


def I_kappa2():  # Eq. (eq:Is), second line
    return sp.Rational(1, 768) * (
        -24 * Y**3 * kappa * Lam**4 / R**6
        + Y**2 / R**4 * (9 * p**2 * R**2 * Lam**4 - 76 * p * R * kappa * Lam**6 + 268 * kappa**2 * Lam**8)
        + Y / R**2
        * (-5 * p**3 * R**3 * Lam**6 + 52 * p**2 * R**2 * kappa * Lam**8 - 204 * p * R * kappa**2 * Lam**10
           + 160 * kappa**3 * Lam**12)
        + (p**4 * R**4 * Lam**8 - 12 * p**3 * R**3 * kappa * Lam**10 + 56 * p**2 * R**2 * kappa**2 * Lam**12
           - 96 * p * R * kappa**3 * Lam**14 + 60 * kappa**4 * Lam**16)
    )


def I_p():  # Eq. (eq:Is), third line
    return sp.Rational(1, 48) * (
        Y / R**2 * (3 * p * R * Lam**2 - 16 * kappa * Lam**4)
        + (-p**2 * R**2 * Lam**4 + 7 * p * R * kappa * Lam**6 - 8 * kappa**2 * Lam**8)
    )


def D_shell():  # Eq. (eq:D)
    return kappa * Lam**4 - p * R * Lam**2 / 2 + Y / R**2


def beta_kappa_loop(I1):  # Eq. (BetaFunctions), beta_kappa without the rescaling term
    return 3 * kT * Y * Lam**2 / (16 * pi * D) - 3 * kT * Y**2 * Lam**2 / (8 * pi * R**2 * D**2) * (
        sp.Rational(11, 12) + I1 / D**2 + I_kappa2() / D**4
    )


def beta_Y_loop():  # Eq. (BetaFunctions)
    return -3 * kT * Y**2 * Lam**6 / (32 * pi * D**2)


def beta_p_loop():  # Eq. (BetaFunctions)
    return 3 * kT * Y**2 * Lam**4 / (4 * pi * R**3 * D**2) * (1 + I_p() / D**2)


RESCALING = {"kappa": "2*(zeta_f - 1)", "p": "2*zeta_f + 1", "Y": "2*zeta_f", "R0": "-1"}  # Eq. (BetaFunctions)


def _unrescaled_subs(e):
    return e.subs({kappa: kR, Y: YR, p: pR, Lam: q, D: DR}, simultaneous=True)


def kappaR_flow_printed():  # Eq. (beta_kappaR) as printed: Y_R (not Y_R^2) in the second term
    return 3 * kT * YR * q**2 / (16 * pi * DR) - 3 * kT * YR * q**2 / (8 * pi * R**2 * DR**2) * (
        sp.Rational(11, 12) + _unrescaled_subs(I_kappa1_corrected()) / DR**2 + _unrescaled_subs(I_kappa2()) / DR**4
    )


def kappaR_flow_corrected():
    return 3 * kT * YR * q**2 / (16 * pi * DR) - 3 * kT * YR**2 * q**2 / (8 * pi * R**2 * DR**2) * (
        sp.Rational(11, 12) + _unrescaled_subs(I_kappa1_corrected()) / DR**2 + _unrescaled_subs(I_kappa2()) / DR**4
    )


def YR_flow():  # Eq. (BetaFunctionsR), second line
    return -3 * kT * YR**2 * q**6 / (32 * pi * DR**2)


def pR_flow():  # Eq. (BetaFunctionsR), third line (printed with p' on the left: read p_R)
    return 3 * kT * YR**2 * q**4 / (4 * pi * R**3 * DR**2) * (1 + _unrescaled_subs(I_p()) / DR**2)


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
