"""Energy barrier against dimple formation and its thermal activation (Sec. III.A-C, App. B.C).

Units: energies in Y R0^2, lengths in R0 (so V0 = 4 pi/3), pressures as P = p R0/Y or
x = p/p_c with p_c = 4 sqrt(Y kappa)/R0^2, i.e. P = 4 x gamma^(-1/2), gamma = Y R0^2/kappa.
Volumes as fractions u = DeltaV/V0, ub = DeltaV_b/V0.

1. Pogorelov energy U_Pog (Eq. UPog, c_Pog a symbol with default 15.09), the uniform
   compression energy U_sph exact and to second order (Eq. eq:Usph, the second order by
   Taylor expansion of the exact form), p = dU_sph/dDeltaV (Eq. psph) and the enthalpy
   F(p, DeltaV_b, DeltaV) of Eq. (min) with U_Pog(DeltaV - DeltaV_b, V0).
2. The barrier along (ub, u) = (u_i, u_i) + w (-A, 1) from the metastable sphere u_i:
   in scaling variables w = sigma/((1+A) gamma), F = gamma^(-3/2) f the path enthalpy
   is f0(sigma) + gamma^(-1/2) f1(sigma, A); f0 does not contain A, its maximum is
   a(nu) x^-3 (Eq. FbarrTh) at (u-ub) ~ gamma^-1 x^-4.  f1 = K A^2 sigma^2/(1+A)^2 >= 0
   vanishes for A = 0, the path through the saddle point of F (shown below), so
   a(nu) x^-3 is exact at the saddle and A-independent only to leading order.
3. DeltaV_cu (Eq. Vcu), DeltaV_b (Eq. DeltaVpre), p_cu, the Maxwell pressure p_c1 and
   p_c(T) of Eq. (bcT1).
4. The paper's fits, transcribed once here: f_p,num (Eq. eq:fnum; the printed cases are
   2 f_p,num, the two-dimple barrier), f_nu (Eq. eq:fnu), alpha (Eq. eq:alpha),
   f_p,app (Eq. eq:fapp); their jumps, crossings and zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import mpmath as mp
import sympy as sp

from .codegen import GeneratedModule, KernelSpec

# ---------------------------------------------------------------------------
# symbols
x = sp.Symbol("p_ratio", positive=True)  # p/p_c
gamma = sp.Symbol("gamma", positive=True)  # Foeppl-von Karman number Y R0^2/kappa
nu = sp.Symbol("nu", real=True)  # Poisson ratio, -1 < nu < 1
c_pog = sp.Symbol("c_pog", positive=True)  # Pogorelov constant of Eq. (UPog)
u, ub, t_ind = sp.symbols("u u_b t_ind", positive=True)  # DeltaV/V0, DeltaV_b/V0, (u - ub)
P = sp.Symbol("P", positive=True)  # p R0 / Y
A = sp.Symbol("A", positive=True)  # path direction (-A, 1) in the (ub, u) plane
w = sp.Symbol("w", positive=True)  # path parameter v/V0
sigma = sp.Symbol("sigma", positive=True)  # scaled indentation (1+A) w gamma
eps = sp.Symbol("epsilon", positive=True)  # gamma^(-1/2)
tbar = sp.Symbol("tbar", positive=True)  # kT sqrt(gamma)/kappa
ln_time_ratio = sp.Symbol("ln_time_ratio", positive=True)  # ln(t_exp/tau)
alpha = sp.Symbol("alpha", positive=True)  # gamma exponent of the barrier scaling
f_nu_value, f_p_value = sp.symbols("f_nu_value f_p_value", positive=True)
kappa, Y, R0, kT = sp.symbols("kappa Y R0 kT", positive=True)

V0 = sp.Rational(4, 3) * sp.pi  # in units R0^3
ONE_MINUS_NU = 1 - nu

# ---------------------------------------------------------------------------
# printed numbers, each transcribed once (with its equation label)
C_POG_PAPER = sp.Float("15.09", 30)  # Eq. (UPog): c_Pog ~ 15.09
A_NU_PRINTED = sp.Float("1.16", 30)  # Eq. (FbarrTh): a(nu) ~ 1.16/(1 - nu^2)
VCU_PREFACTOR_PRINTED = sp.Float("5.05", 30)  # Eq. (Vcu)
ALPHA_FIT = sp.Float("1.52", 30)  # Eq. (eq:alpha)
POGOROLEV_MAX_P_RATIO = sp.Float("0.8", 30)  # Sec. III.A: "in practice p < 0.8 p_c"
FIT_NU_MAX = sp.Float("0.5", 30)  # Sec. III.B: fits are for nu <= 0.5
FIT_NU_MIN = sp.Float("0.05", 30)  # App. B.B: simulations used nu = 0.05 ... 0.5
SMALL_P_EXPONENT_PRINTED = sp.Float("2.8", 30)  # Sec. III.B: f_p ~ x^-2.8 for small x
APP_TOLERANCE_PRINTED = sp.Float("0.2", 30)  # App. B.C: f_p,app within 20% of Eq. (eq:FBarrnum)
TBAR_NEAR_ONE_PRINTED = sp.Float("1.44", 30)  # Sec. III.C: p_c(T)/p_c ~ 1 - (Tbar/1.44)^(1/2)


def _F(s: str) -> sp.Float:
    return sp.Float(s, 30)


# Eq. (eq:fnum): the printed branches are 2 f_p,num (two dimples)
FNUM_BREAKS = (_F("0.198"), _F("0.418"), _F("0.910"))
FNUM_TWO_DIMPLE = (
    # f4: x < 0.198
    _F("20.05584") + _F("4.911410") * x ** (-_F("2.815042")),
    # f3: 0.198 < x < 0.418
    -_F("9.090486") + _F("12.55716") * x ** (-_F("2.272675")),
    # f2: 0.418 < x < 0.910
    -_F("74.00287") - _F("691.7514") * sp.exp(-_F("1.026248") * x) + _F("0.01542655") / x**6
    + _F("0.005939230") / x**5 - _F("0.5782996") / x**4 + _F("12.10501") / x**3 - _F("83.49014") / x**2
    + _F("389.3926") / x + _F("6.859172") * x - _F("0.7489285") * x**2 - _F("1.683589") * x**3,
    # f1: x > 0.910
    -_F("8490.551") - _F("12199.07") * sp.exp(-_F("0.07155726") * x) + _F("4504.429") / x**6
    - _F("10596.10") / x**5 - _F("619.6270") / x**4 + _F("9590.704") / x**3 + _F("7692.978") / x**2
    - _F("2309.406") / x + _F("1804.463") * x + _F("18542.43") * x**2 - _F("8762.693") * x**3,
)
FNUM_BRANCH_NAMES = ("f4", "f3", "f2", "f1")  # in increasing x, as the paper numbers them
# Eq. (eq:fnu)
F_NU_FIT = _F("0.9754744") + _F("0.08569536") * nu
# Eq. (eq:fapp) (= Eq. eq:FBarrapp)
F_P_APP_RAW = _F("1.44") * (1 - x) ** 2 * (x**-3 + _F("34.1") / x)


# ---------------------------------------------------------------------------
# 1. energies (units Y R0^2), Eqs. (UPog), (eq:Usph), (psph), (min)
def pogorelov_energy(dV, V0_=V0, c=c_pog):
    """U_Pog(DeltaV, V0)/(Y R0^2), Eq. (UPog)."""
    return c * (1 - nu**2) ** sp.Rational(-1, 4) * gamma ** sp.Rational(-3, 4) * (dV / V0_) ** sp.Rational(3, 4)


def sphere_energy_exact(dV):
    """U_sph(DeltaV)/(Y R0^2), uniform compression, Eq. (eq:Usph) first line."""
    return 4 * sp.pi / ONE_MINUS_NU * ((1 - dV / V0) ** sp.Rational(1, 3) - 1) ** 2


def sphere_energy_small(dV):
    """Second-order Taylor polynomial of the exact U_sph in DeltaV/V0 (Eq. eq:Usph second line)."""
    z = sp.Symbol("z")
    exact = sphere_energy_exact(z * V0)
    taylor = sum(sp.diff(exact, z, k).subs(z, 0) / sp.factorial(k) * z**k for k in range(3))
    return sp.expand(taylor.subs(z, dV / V0))


def pressure_of_volume(dV):
    """p R0/Y = dU_sph/dDeltaV of the small-DeltaV form, Eq. (psph)."""
    return sp.diff(sphere_energy_small(dV), dV)


def enthalpy(P_, dVb, dV):
    """F(p, DeltaV_b, DeltaV)/(Y R0^2), Eq. (min), with U_Pog(DeltaV - DeltaV_b, V0)."""
    return sphere_energy_small(dVb) + pogorelov_energy(dV - dVb) - P_ * dV


def p_of_ratio(x_):
    """P = p R0/Y from x = p/p_c, p_c = 4 sqrt(Y kappa)/R0^2 = 4 (Y/R0) gamma^(-1/2)."""
    return 4 * x_ * gamma ** sp.Rational(-1, 2)


def _pos_powsimp(e):
    return sp.powsimp(sp.powdenest(sp.expand_power_base(e, force=True), force=True), force=True)


def same_monomial(a, b, power: int = 20) -> bool:
    """True if a/b == 1 for monomials in positive symbols (rational exponents with denominators dividing power)."""
    ratio = _pos_powsimp((a / b) ** power)
    return sp.cancel(sp.expand(ratio) - 1) == 0


@dataclass(frozen=True)
class Result:
    """A derived expression with the paper equation and the range where it holds."""

    name: str
    expr: sp.Expr
    equation: str
    validity: str
    data: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Derivation:
    results: dict
    checks: dict  # name -> bool or number, each a statement verified here


@lru_cache(maxsize=None)
def derivation() -> Derivation:
    """All symbolic results of Sec. III.A (no simplify(); cancel/expand/solve only)."""
    R, chk = {}, {}
    K = 4 * sp.pi / (9 * ONE_MINUS_NU)  # U_sph ~ K u^2
    chk["Usph_small_matches_print"] = sp.cancel(sphere_energy_small(u * V0) - K * u**2) == 0
    # Eq. (psph): p = dU_sph/dDeltaV  ->  u_i(P)
    p_sph = pressure_of_volume(u * V0)
    chk["psph_matches_print"] = sp.cancel(p_sph - sp.Rational(2, 3) / ONE_MINUS_NU * u) == 0
    (u_i,) = sp.solve(sp.Eq(p_sph, P), u)
    R["sphere_volume_deficit"] = Result(
        "sphere_volume_deficit", u_i.subs(P, p_of_ratio(x)), "psph", "DeltaV << V0 (P << 1)"
    )

    # --- 2. barrier along the path (ub, u) = (u_i, u_i) + w(-A, 1)
    F = enthalpy(P, ub * V0, u * V0)
    F_path = sp.expand(F.subs({ub: u_i - A * w, u: u_i + w}, simultaneous=True) - F.subs({ub: u_i, u: u_i}))
    F_scaled = sp.expand(
        _pos_powsimp(
            (F_path * gamma ** sp.Rational(3, 2)).subs({w: sigma / ((1 + A) * gamma), P: p_of_ratio(x)})
        ).subs(gamma, eps**-2)
    )
    F_scaled = _pos_powsimp(F_scaled)
    f0 = F_scaled.subs(eps, 0)
    f1 = sp.cancel(sp.diff(F_scaled, eps))
    chk["path_linear_in_eps"] = sp.diff(F_scaled, eps, 2) == 0
    chk["leading_order_independent_of_A"] = sp.cancel(sp.diff(f0, A)) == 0
    chk["correction_is_KA2sigma2"] = sp.cancel(f1 - K * A**2 * sigma**2 / (1 + A) ** 2) == 0
    (sig_star,) = sp.solve(sp.diff(f0, sigma), sigma)
    chk["f0_is_maximum"] = bool(sp.cancel(sp.diff(f0, sigma, 2).subs(sigma, sig_star)).is_negative)
    fb_scaled = _pos_powsimp(sp.expand(f0.subs(sigma, sig_star)))
    a_nu = sp.Rational(27**2, 2**20) / sp.pi**3 * c_pog**4 / (1 - nu**2)  # as printed below Eq. (FbarrTh)
    chk["a_nu_matches_print"] = sp.cancel(sp.expand(fb_scaled * x**3 - a_nu)) == 0
    a_num = float(a_nu.subs({c_pog: C_POG_PAPER, nu: 0}))
    chk["a_nu_value"] = a_num
    chk["a_nu_value_matches_1.16"] = round(a_num, 2) == float(A_NU_PRINTED)
    barrier = fb_scaled * gamma ** sp.Rational(-3, 2)
    R["pogorelov_a"] = Result("pogorelov_a", a_nu, "FbarrTh", "gamma >> 1")
    R["barrier_pogorelov"] = Result(
        "barrier_pogorelov", barrier, "FbarrTh", "gamma^(-1/4) << p/p_c < 0.8 (p >> p_cu, small dimples)"
    )
    dimple = _pos_powsimp(sig_star / gamma)  # (u - ub) at the barrier
    R["barrier_dimple_volume"] = Result("barrier_dimple_volume", dimple, "FbarrTh", "result << 1")
    chk["dimple_scaling_gamma^-1_x^-4"] = sp.cancel(_pos_powsimp(dimple * gamma * x**4)).free_symbols <= {c_pog, nu}
    # saddle point of F(ub, u): stationary in both variables -> ub = u_i exactly, so the A = 0 path
    # (ub fixed) passes the saddle; along it the quadratic term A^2 w^2 is absent.
    dF_dub = sp.diff(F.subs(u, ub + t_ind), ub)  # at fixed indentation t = u - ub ... plus:
    dF_du = sp.diff(F, u).subs(u, ub + t_ind)
    (t_saddle,) = sp.solve(dF_du, t_ind)
    ub_saddle = sp.solve(sp.expand(dF_dub.subs(t_ind, t_saddle)), ub)
    chk["saddle_at_ub_eq_u_i"] = len(ub_saddle) == 1 and sp.cancel(ub_saddle[0] - u_i) == 0
    chk["saddle_indentation_eq_barrier"] = sp.cancel(t_saddle.subs(P, p_of_ratio(x)) - dimple) == 0 or same_monomial(
        t_saddle.subs(P, p_of_ratio(x)), dimple
    )
    R["path_correction"] = Result(
        "path_correction",
        f1.subs(sigma, sig_star) / gamma**2,
        "FbarrTh",
        "first-order A-dependent correction (in Y R0^2) for a straight path with A > 0",
    )

    # --- 3a. volume control: U(ub, u) at fixed u; stationarity in ub with t = u - ub
    U_vc = sphere_energy_small(ub * V0) + pogorelov_energy(t_ind * V0)
    stat = sp.diff(U_vc, ub)  # 2 K ub - (3/4) C t^(-1/4)
    (ub_of_t,) = sp.solve(stat, ub)
    u_of_t = t_ind + ub_of_t  # total deficit on the stationary branch
    (t_cu,) = sp.solve(sp.diff(u_of_t, t_ind), t_ind)
    u_cu = _pos_powsimp(sp.expand(u_of_t.subs(t_ind, t_cu)))
    vcu_print = (
        5 / sp.Integer(4) ** sp.Rational(4, 5) * (27 * c_pog / (32 * sp.pi)) ** sp.Rational(4, 5)
        * ONE_MINUS_NU ** sp.Rational(4, 5) / (1 - nu**2) ** sp.Rational(1, 5) * gamma ** sp.Rational(-3, 5)
    )
    chk["Vcu_matches_print"] = same_monomial(u_cu, vcu_print)
    chk["Vcu_indentation_fraction"] = sp.cancel(_pos_powsimp(t_cu / u_cu))  # t_cu = u_cu/5
    prefactor = _pos_powsimp(u_cu / (ONE_MINUS_NU ** sp.Rational(4, 5) / (1 - nu**2) ** sp.Rational(1, 5)
                                     * gamma ** sp.Rational(-3, 5)))
    chk["Vcu_prefactor_symbolic"] = prefactor
    chk["Vcu_prefactor_value"] = float(prefactor.subs(c_pog, C_POG_PAPER))
    R["unbuckling_volume"] = Result("unbuckling_volume", u_cu, "Vcu", "gamma >> 1", {"prefactor": prefactor})
    # Eq. (DeltaVpre): ub for ub << u, i.e. t -> u in ub_of_t
    ub_pre = ub_of_t.subs(t_ind, u)
    pre_print = (
        27 * c_pog / (32 * sp.pi) * ONE_MINUS_NU / (1 - nu**2) ** sp.Rational(1, 4)
        * gamma ** sp.Rational(-3, 4) * u ** sp.Rational(-1, 4)
    )
    chk["DeltaVpre_matches_print"] = same_monomial(ub_pre, pre_print)
    R["precompression"] = Result("precompression", ub_pre, "DeltaVpre", "DeltaV > DeltaV_cu and DeltaV_b << DeltaV")
    R["precompression_exact_relation"] = Result(
        "precompression_exact_relation", ub_of_t, "DeltaVpre", "stationarity in ub at indentation t = u - ub"
    )

    # --- 3b. pressures
    P_cu = sp.diff(pogorelov_energy(u * V0), u).subs(u, 1) / V0  # dU_Pog/dDeltaV at DeltaV = V0
    x_cu = _pos_powsimp(sp.expand(P_cu / p_of_ratio(1)))
    R["unbuckling_pressure_ratio"] = Result(
        "unbuckling_pressure_ratio", x_cu, "PogSection", "p_cu/p_c ~ gamma^(-1/4)"
    )
    chk["pcu_gamma_exponent"] = sp.cancel(sp.diff(sp.expand_log(sp.log(x_cu), force=True), gamma) * gamma)
    # Maxwell: maximally buckled state (u = 1, ub = 0) vs compressed sphere u_i(P)
    F_buckled = enthalpy(P, 0, V0)
    F_sphere = enthalpy(P, u_i * V0, u_i * V0)
    roots = [r for r in sp.solve(sp.Eq(F_buckled, F_sphere), P)]
    delta = sp.Symbol("delta", positive=True)  # gamma^(-3/4)
    ratios = []
    for r in roots:
        ratio = _pos_powsimp(r / P_cu).subs(gamma, delta ** sp.Rational(-4, 3))
        ratio = _pos_powsimp(ratio)
        lead = sp.limit(ratio, delta, 0)
        ratios.append((lead, ratio))
    pos = [(lead, ratio) for lead, ratio in ratios if lead.is_positive]
    chk["maxwell_leading_ratio"] = pos[0][0] if len(pos) == 1 else None
    chk["maxwell_4/3_leading_order"] = len(pos) == 1 and pos[0][0] == sp.Rational(4, 3)
    first = sp.series(pos[0][1], delta, 0, 2).removeO() if pos else sp.nan
    chk["maxwell_first_correction"] = sp.factor(sp.expand(first - sp.Rational(4, 3)))
    R["maxwell_pressure_ratio"] = Result(
        "maxwell_pressure_ratio", sp.Rational(4, 3) * x_cu, "PogSection",
        "leading order in gamma^(-3/4); exact root of F_buckled = F_sphere in data['exact']",
        {"exact_over_pcu": pos[0][1] if pos else None},
    )

    # --- 3c. thermal activation: F_B/kT with Y R0^2 = gamma kappa, kT = Tbar kappa/sqrt(gamma)
    to_kT = (Y * R0**2 / kT).subs({Y: gamma * kappa / R0**2}).subs(kT, tbar * kappa / sp.sqrt(gamma))
    scaling = f_nu_value * gamma**-alpha * f_p_value  # Eq. (eq:Fbarrscaling)
    over_kT = _pos_powsimp(sp.expand(scaling * to_kT))
    R["barrier_scaling"] = Result("barrier_scaling", scaling, "eq:Fbarrscaling", "fits: nu <= 0.5")
    R["barrier_over_kT"] = Result("barrier_over_kT", over_kT, "eq:bcT2", "")
    chk["over_kT_gamma_free_at_3/2"] = gamma not in over_kT.subs(alpha, sp.Rational(3, 2)).free_symbols
    (target,) = sp.solve(sp.Eq(over_kT, ln_time_ratio), f_p_value)
    R["activation_target"] = Result("activation_target", target, "eq:bcT2", "f_p(p_c(T)/p_c) = target")
    pog_over_kT = _pos_powsimp(sp.expand(barrier * to_kT))
    chk["pogorelov_over_kT_gamma_free"] = gamma not in pog_over_kT.free_symbols
    (x_T,) = sp.solve(sp.Eq(pog_over_kT, ln_time_ratio), x)
    chk["bcT1_matches_print"] = same_monomial(x_T.subs(ln_time_ratio, 1), a_nu ** sp.Rational(1, 3) * tbar ** sp.Rational(-1, 3), 3)
    R["pc_ratio_pogorelov"] = Result(
        "pc_ratio_pogorelov", x_T, "eq:bcT1", "0.8 > p_c(T)/p_c >> gamma^(-1/4), i.e. a/0.8^3 < Tbar << a gamma^(3/4)",
        {"tbar_min": a_nu / POGOROLEV_MAX_P_RATIO**3},
    )
    # ~a tilde of Eq. (FbarrTh): Y R0^2 gamma^-3/2 = atilde/a * E h^4/R0 for kappa = E h^3/(12(1-nu^2)), Y = E h
    E, h = sp.symbols("E h", positive=True)
    unit = (Y * R0**2 * (Y * R0**2 / kappa) ** sp.Rational(-3, 2)).subs(
        {kappa: E * h**3 / (12 * (1 - nu**2)), Y: E * h}
    )
    R["a_tilde"] = Result("a_tilde", _pos_powsimp(a_nu * unit / (E * h**4 / R0)), "FbarrTh", "isotropic thin shell")
    return Derivation(R, chk)


# ---------------------------------------------------------------------------
# 4. the fits: single-dimple f_p,num, its jumps, continuous variant, zero
def fnum_single() -> tuple[sp.Expr, ...]:
    """Single-dimple branches f4/2, f3/2, f2/2, f1/2 in increasing x (half the printed cases)."""
    return tuple(b / 2 for b in FNUM_TWO_DIMPLE)


def _mp(expr):
    return sp.lambdify(x, expr, modules="mpmath")


@lru_cache(maxsize=None)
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
            jumps.append({"at": bm, "left": left, "right": right, "jump": right - left, "relative": (right - left) / left})
            crossings.append(mp.findroot(lambda t: br[i](t) - br[i + 1](t), (bm - mp.mpf("0.01"), bm + mp.mpf("0.01")),
                                         solver="anderson"))
        x0 = mp.findroot(br[3], (mp.mpf("0.99"), mp.mpf("1.0")), solver="anderson")
        slope = mp.diff(br[3], x0)
        # coefficient rounding: each Float in f1 perturbed by half a unit in its last printed digit
        f1 = FNUM_TWO_DIMPLE[3]
        spread = mp.mpf(0)
        for fl in sorted(f1.atoms(sp.Float), key=lambda q: float(abs(q))):
            s = _float_text(fl)
            decimals = len(s.split(".")[1]) if "." in s else 0
            half_ulp = mp.mpf(5) * mp.mpf(10) ** (-(decimals + 1))
            d = sp.Symbol("d")
            g = sp.lambdify((x, d), f1.subs(fl, fl + d) / 2, modules="mpmath")
            spread += abs(mp.diff(lambda e: g(x0, e), 0)) * half_ulp
        # near the zero f_p,num ~ |slope| (x0 - x): small-Tbar limit x ~ x0 - Tbar/(f_nu |slope|)
        x1 = mp.mpf(1)
        return {
            "jumps": jumps,
            "crossings": crossings,
            "x0": x0,
            "slope_at_x0": slope,
            "x0_uncertainty": spread / abs(slope),
            "second_derivative_at_x0": mp.diff(br[3], x0, 2),
            "value_at_1": br[3](x1),
        }


def _float_text(fl: sp.Float) -> str:
    """The printed decimal of a transcribed Float (as in the paper)."""
    for src in _PRINTED_TEXT:
        if sp.Float(src, 30) == fl or sp.Float(src, 30) == -fl:
            return src.lstrip("-")
    raise KeyError(fl)


_PRINTED_TEXT = (
    "8490.551", "12199.07", "0.07155726", "4504.429", "10596.10", "619.6270", "9590.704", "7692.978",
    "2309.406", "1804.463", "18542.43", "8762.693",
)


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


# ---------------------------------------------------------------------------
# kernels
def kernel_specs() -> list[KernelSpec]:
    D = derivation().results
    fa = fit_analysis()
    pog = (x, gamma, nu, c_pog)
    const = lambda *vals: tuple((f"v{i}", sp.Float(v, 30)) for i, v in enumerate(vals))  # noqa: E731
    b = fnum_single()
    return [
        KernelSpec("pogorelov_energy", (u, gamma, nu, c_pog), (("U_pog", pogorelov_energy(u * V0)),),
                   "U_Pog/(Y R0^2) of an indentation DeltaV = u V0.", "UPog"),
        KernelSpec("sphere_energy", (u, nu), (("U_sph", sphere_energy_exact(u * V0)),),
                   "U_sph/(Y R0^2), uniform compression to V0 (1 - u), exact form.", "eq:Usph"),
        KernelSpec("sphere_energy_small", (u, nu), (("U_sph", sphere_energy_small(u * V0)),),
                   "U_sph/(Y R0^2) to second order in u = DeltaV/V0.", "eq:Usph"),
        KernelSpec("sphere_volume_deficit", (x, gamma, nu), (("u_i", D["sphere_volume_deficit"].expr),),
                   "DeltaV/V0 of the compressed sphere at p/p_c.", "psph"),
        KernelSpec("enthalpy", (x, ub, u, gamma, nu, c_pog),
                   (("F", enthalpy(p_of_ratio(x), ub * V0, u * V0)),),
                   "F(p, DeltaV_b, DeltaV)/(Y R0^2) with u_b = DeltaV_b/V0, u = DeltaV/V0.", "min"),
        KernelSpec("pogorelov_a", (nu, c_pog), (("a", D["pogorelov_a"].expr),), "a(nu) of Eq. (FbarrTh).", "FbarrTh"),
        KernelSpec("barrier_pogorelov", pog, (("F_B", D["barrier_pogorelov"].expr),),
                   "F_B/(Y R0^2) = a(nu) gamma^(-3/2) (p/p_c)^(-3), single dimple.\n"
                   "Valid for gamma^(-1/4) << p/p_c < 0.8.", "FbarrTh"),
        KernelSpec("barrier_dimple_volume", pog, (("dV", D["barrier_dimple_volume"].expr),),
                   "(DeltaV - DeltaV_b)/V0 at the barrier (transition state).", "FbarrTh"),
        KernelSpec("unbuckling_volume", (gamma, nu, c_pog), (("u_cu", D["unbuckling_volume"].expr),),
                   "DeltaV_cu/V0, critical unbuckling volume deficit.", "Vcu"),
        KernelSpec("precompression", (u, gamma, nu, c_pog), (("u_b", D["precompression"].expr),),
                   "Optimal pre-compression DeltaV_b/V0 in the buckled state (DeltaV_b << DeltaV).", "DeltaVpre"),
        KernelSpec("unbuckling_pressure_ratio", (gamma, nu, c_pog), (("x_cu", D["unbuckling_pressure_ratio"].expr),),
                   "p_cu/p_c = (dU_Pog/dDeltaV)(V0, V0)/p_c.", "PogSection"),
        KernelSpec("maxwell_pressure_ratio", (gamma, nu, c_pog), (("x_c1", D["maxwell_pressure_ratio"].expr),),
                   "p_c1/p_c = 4 p_cu/(3 p_c), leading order in gamma^(-3/4).", "PogSection"),
        KernelSpec("pc_ratio_pogorelov", (tbar, ln_time_ratio, nu, c_pog), (("x_T", D["pc_ratio_pogorelov"].expr),),
                   "p_c(T)/p_c from F_B,Pog = kT ln(t/tau).", "eq:bcT1"),
        KernelSpec("barrier_scaling", (f_nu_value, f_p_value, gamma, alpha), (("F_B", D["barrier_scaling"].expr),),
                   "F_B/(Y R0^2) = f_nu gamma^(-alpha) f_p.", "eq:Fbarrscaling"),
        KernelSpec("barrier_over_kT", (f_nu_value, f_p_value, gamma, tbar, alpha),
                   (("F_B_over_kT", D["barrier_over_kT"].expr),),
                   "F_B/kT = f_nu f_p gamma^(3/2 - alpha)/Tbar.", "eq:bcT2"),
        KernelSpec("activation_target", (tbar, ln_time_ratio, f_nu_value, gamma, alpha),
                   (("f_p_target", D["activation_target"].expr),),
                   "Right side of f_p(p_c(T)/p_c) = ln(t/tau) Tbar gamma^(alpha-3/2)/f_nu.", "eq:bcT2"),
        KernelSpec("f_p_num", (x,), (("f_p", fnum_literal()),),
                   "Single-dimple f_p,num (half the printed cases), literal breakpoints,\n"
                   "0 for p/p_c >= x0 (zero of f1).", "eq:fnum"),
        KernelSpec("f_p_num_continuous", (x,), (("f_p", fnum_continuous()),),
                   "Single-dimple f_p,num with breakpoints at the branch crossings (continuous).", "eq:fnum"),
        KernelSpec("f_p_num_branches", (x,), tuple((n, e) for n, e in zip(FNUM_BRANCH_NAMES, b)),
                   "The four single-dimple branches f4/2, f3/2, f2/2, f1/2 (increasing x).", "eq:fnum"),
        KernelSpec("f_nu", (nu,), (("f_nu", F_NU_FIT),), "f_nu(nu), fitted for nu <= 0.5.", "eq:fnu"),
        KernelSpec("f_p_app", (x,), (("f_p", fapp()),), "f_p,app(p/p_c), 0 for p/p_c >= 1.", "eq:fapp"),
        KernelSpec("f_p_pogorelov", (x,), (("f_p", x**-3),), "Pogorelov scaling function (f_nu = a(nu)).", "FbarrTh"),
        KernelSpec("c_pog_paper", (), (("c_pog", C_POG_PAPER),), "c_Pog of Eq. (UPog).", "UPog"),
        KernelSpec("alpha_fit", (), (("alpha", ALPHA_FIT),), "Fitted gamma exponent of the barrier.", "eq:alpha"),
        KernelSpec("f_p_num_breakpoints", (), const(*FNUM_BREAKS, fa["x0"]),
                   "Printed breakpoints 0.198, 0.418, 0.910 and the zero x0 of f1.", "eq:fnum"),
        KernelSpec("f_p_num_continuous_breakpoints", (), const(*fa["crossings"], fa["x0"]),
                   "Branch crossings near the printed breakpoints and x0.", "eq:fnum"),
        KernelSpec("validity_bounds", (), const(POGOROLEV_MAX_P_RATIO, FIT_NU_MIN, FIT_NU_MAX),
                   "Pogorelov p/p_c < 0.8; fits simulated for 0.05 <= nu <= 0.5.", "PogSection"),
    ]


def generated_module() -> GeneratedModule:
    return GeneratedModule(
        filename="barrier.py",
        derivation="derive.barrier.kernel_specs",
        template="kernels.py.jinja",
        specs=kernel_specs(),
        context={
            "module_doc": "Energy barrier of a dimple and thermal activation, Baumgarten & Kierfeld "
            "PRE 97, 052801 (2018), Sec. III.A-C and App. B.C.  Energies in Y R0^2, pressures as p/p_c."
        },
    )
