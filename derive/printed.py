"""The paper's printed formulas, transcribed once, that the derivation is compared with.

Baumgarten & Kierfeld, PRE 97, 052801 (2018); each function is labelled with its equation
(LaTeX labels of the seed file).  ``*_printed`` is a formula exactly as printed;
``*_corrected`` the form the derivation gives where the print has a misprint (docs/notes/errata.md).
derive/equations.py writes the comparison table of docs/equations/paper.md from these;
tests/paper_forms.py re-exports them next to the forms only the tests use.  Nothing in
derive/'s pipeline (the generated kernels) reads this file.
"""

import sympy as sp

from .loops import D0 as D
from .model import R0, Lam, Y, kappa, kT, p
from .rg import DR, YR, kR, pR, q

R = R0
pi = sp.pi
PRE_KAPPA = -3 * kT * Y**2 * Lam**2 / (8 * pi * R**2)  # prefactor of (11/12 + I_kappa1/D^2 + I_kappa2/D^4)/D^2
PRE_P = 3 * kT * Y**2 * Lam**4 / (4 * pi * R**3)  # prefactor of (1 + I_p/D^2)/D^2 in beta_p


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


BETA_KAPPA_D1 = 3 * kT * Y * Lam**2 / (16 * pi)  # Eq. (BetaFunctions): the 1/D term of beta_kappa
BETA_KAPPA_CONST = sp.Rational(11, 12)  # ... and the constant beside I_kappa1/D^2
BETA_P_CONST = sp.S.One  # Eq. (BetaFunctions): the constant beside I_p/D^2 in beta_p


def beta_kappa_loop(I1):  # Eq. (BetaFunctions), beta_kappa without the rescaling term
    return BETA_KAPPA_D1 / D + PRE_KAPPA / D**2 * (BETA_KAPPA_CONST + I1 / D**2 + I_kappa2() / D**4)


def beta_Y_loop():  # Eq. (BetaFunctions)
    return -3 * kT * Y**2 * Lam**6 / (32 * pi * D**2)


def beta_p_loop():  # Eq. (BetaFunctions)
    return PRE_P / D**2 * (BETA_P_CONST + I_p() / D**2)


RESCALING = {"kappa": "2*(zeta_f - 1)", "p": "2*zeta_f + 1", "Y": "2*zeta_f", "R0": "-1"}  # Eq. (BetaFunctions)


def _unrescaled_subs(e):
    return e.subs({kappa: kR, Y: YR, p: pR, Lam: q, D: DR}, simultaneous=True)


def kappaR_flow_printed():  # Eq. (beta_kappaR) as printed: Y_R (not Y_R^2) in the second term
    return 3 * kT * YR * q**2 / (16 * pi * DR) - 3 * kT * YR * q**2 / (8 * pi * R**2 * DR**2) * (
        sp.Rational(11, 12) + _unrescaled_subs(I_kappa1_corrected()) / DR**2 + _unrescaled_subs(I_kappa2()) / DR**4
    )


def YR_flow():  # Eq. (BetaFunctionsR), second line
    return -3 * kT * YR**2 * q**6 / (32 * pi * DR**2)


def pR_flow():  # Eq. (BetaFunctionsR), third line (printed with p' on the left: read p_R)
    return 3 * kT * YR**2 * q**4 / (4 * pi * R**3 * DR**2) * (1 + _unrescaled_subs(I_p()) / DR**2)
