"""The Pogorelov barrier derived symbolically (Sec. III.A): symbols, printed numbers, energies, derivation().

Units: energies in Y R0^2, lengths in R0 (so V0 = 4 pi/3), pressures as P = p R0/Y or
x = p/p_c with p_c = 4 sqrt(Y kappa)/R0^2, i.e. P = 4 x gamma^(-1/2), gamma = Y R0^2/kappa.
Volumes as fractions u = DeltaV/V0, ub = DeltaV_b/V0.  The steps 1-3 of derive/barrier.py's
docstring; the paper's fits are derive/barrier_fits.py, the kernels derive/barrier.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import sympy as sp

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
# 1 - nu and 1 + nu as positive symbols (-1 < nu < 1), so that fractional powers of
# 1 - nu^2 = om op split safely; substituted back by :func:`in_nu`.
om, op = sp.symbols("one_minus_nu one_plus_nu", positive=True)
ONE_MINUS_NU = om


def in_nu(e):
    """Replace the positive stand-ins 1 - nu, 1 + nu by nu."""
    return e.subs({om: 1 - nu, op: 1 + nu})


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



# ---------------------------------------------------------------------------
# 1. energies (units Y R0^2), Eqs. (UPog), (eq:Usph), (psph), (min)
def pogorelov_energy(dV, V0_=V0, c=c_pog):
    """U_Pog(DeltaV, V0)/(Y R0^2), Eq. (UPog)."""
    return c * (om * op) ** sp.Rational(-1, 4) * gamma ** sp.Rational(-3, 4) * (dV / V0_) ** sp.Rational(3, 4)


def sphere_energy_exact(dV):
    """U_sph(DeltaV)/(Y R0^2), uniform compression, Eq. (eq:Usph) first line."""
    return 4 * sp.pi / ONE_MINUS_NU * ((1 - dV / V0) ** sp.Rational(1, 3) - 1) ** 2


def sphere_energy_small(dV):
    """Second-order Taylor polynomial of the exact U_sph in DeltaV/V0 (Eq. eq:Usph second line)."""
    z = sp.Symbol("z")
    exact = sphere_energy_exact(z * V0)
    taylor = sum(sp.diff(exact, z, k).subs(z, 0) / sp.factorial(k) * z**k for k in range(3))
    return sp.expand(taylor.subs(z, dV / V0))


def pressure_of_volume(u_):
    """p R0/Y = dU_sph/dDeltaV of the small-DeltaV form at DeltaV = u V0, Eq. (psph)."""
    return sp.diff(sphere_energy_small(u * V0), u).subs(u, u_) / V0


def enthalpy(P_, dVb, dV):
    """F(p, DeltaV_b, DeltaV)/(Y R0^2), Eq. (min), with U_Pog(DeltaV - DeltaV_b, V0)."""
    return sphere_energy_small(dVb) + pogorelov_energy(dV - dVb) - P_ * dV


def p_of_ratio(x_):
    """P = p R0/Y from x = p/p_c, p_c = 4 sqrt(Y kappa)/R0^2 = 4 (Y/R0) gamma^(-1/2)."""
    return 4 * x_ * gamma ** sp.Rational(-1, 2)


def _factor_bases(e):
    """Factor the sums under non-integer powers, so that positive factors can be pulled out."""
    return e.replace(
        lambda q: q.is_Pow and q.base.is_Add and not q.exp.is_Integer, lambda q: sp.factor(q.base) ** q.exp
    )


def _pos_powsimp(e):
    e = _factor_bases(e)
    return sp.powsimp(sp.powdenest(sp.expand_power_base(e, force=True), force=True), force=True)


def solve_positive(eq, var, root: int = 4):
    """The positive solutions of eq = 0 in var, via var = s^root (fractional powers become integer ones)."""
    s = sp.Symbol("s_aux", positive=True)
    e = sp.expand(_pos_powsimp(eq.subs(var, s**root)))
    return [_pos_powsimp(r**root) for r in sp.solve(e, s)]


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


@cache
def derivation() -> Derivation:
    """All symbolic results of Sec. III.A (no simplify(); cancel/expand/solve only).

    Expressions in ``results`` are in nu (the stand-ins 1 -+ nu substituted back);
    ``checks`` holds each verified statement (bool) or measured number.
    """
    R, chk = {}, {}
    nu2, K, u_i = _sphere(R, chk)
    a_nu, barrier = _path_barrier(R, chk, K, u_i)
    _volume_control(R, chk, nu2)
    _pressures(R, chk, u_i)
    _activation(R, chk, nu2, a_nu, barrier)
    return Derivation(R, chk)


def _sphere(R: dict, chk: dict):
    """1. The compressed sphere: U_sph to second order and u_i(P) (Eq. psph); (1 - nu^2, K, u_i)."""
    nu2 = om * op  # 1 - nu^2
    K = 4 * sp.pi / (9 * om)  # U_sph ~ K u^2
    chk["Usph_small_matches_print"] = sp.cancel(sphere_energy_small(u * V0) - K * u**2) == 0
    # Eq. (psph): p = dU_sph/dDeltaV  ->  u_i(P)
    p_sph = pressure_of_volume(u)
    chk["psph_matches_print"] = sp.cancel(p_sph - sp.Rational(2, 3) / om * u) == 0
    (u_i,) = sp.solve(p_sph - P, u)
    R["sphere_volume_deficit"] = Result(
        "sphere_volume_deficit", in_nu(u_i.subs(P, p_of_ratio(x))), "psph", "DeltaV << V0 (p R0/Y << 1)"
    )
    return nu2, K, u_i


def _path_barrier(R: dict, chk: dict, K, u_i):
    """2. The barrier along the path (ub, u) = (u_i, u_i) + w (-A, 1) and the saddle of F; (a(nu), F_B)."""
    # --- 2. barrier along the path (ub, u) = (u_i, u_i) + w(-A, 1)
    F = enthalpy(P, ub * V0, u * V0)
    F_path = sp.expand(F.subs({ub: u_i - A * w, u: u_i + w}, simultaneous=True) - F.subs({ub: u_i, u: u_i}))
    scaled = (F_path * gamma ** sp.Rational(3, 2)).subs({w: sigma / ((1 + A) * gamma), P: p_of_ratio(x)})
    F_scaled = sp.expand(sp.cancel(_pos_powsimp(sp.expand(_pos_powsimp(scaled)).subs(gamma, eps**-2))))
    f0 = F_scaled.subs(eps, 0)
    f1 = sp.cancel(sp.diff(F_scaled, eps))
    chk["path_linear_in_eps"] = sp.diff(F_scaled, eps, 2) == 0
    chk["leading_order_independent_of_A"] = sp.cancel(sp.diff(f0, A)) == 0
    chk["correction_is_KA2sigma2"] = sp.cancel(f1 - K * A**2 * sigma**2 / (1 + A) ** 2) == 0
    (sig_star,) = solve_positive(sp.diff(f0, sigma), sigma)
    chk["f0_is_maximum"] = bool(_pos_powsimp(sp.diff(f0, sigma, 2).subs(sigma, sig_star)).is_negative)
    fb_scaled = sp.cancel(_pos_powsimp(sp.expand(f0.subs(sigma, sig_star))))
    # a(nu) as printed below Eq. (FbarrTh)
    a_print = sp.Rational(27**2, 2**20) / sp.pi**3 * c_pog**4 / (1 - nu**2)
    a_nu = sp.cancel(fb_scaled * x**3)
    chk["a_nu_matches_print"] = sp.cancel(in_nu(a_nu) - a_print) == 0
    chk["a_nu_value"] = float(a_print.subs({c_pog: C_POG_PAPER, nu: 0}))
    chk["a_nu_value_matches_1.16"] = round(chk["a_nu_value"], 2) == float(A_NU_PRINTED)
    barrier = a_nu * x**-3 * gamma ** sp.Rational(-3, 2)
    R["pogorelov_a"] = Result("pogorelov_a", in_nu(a_nu), "FbarrTh", "gamma >> 1")
    R["barrier_pogorelov"] = Result(
        "barrier_pogorelov", in_nu(barrier), "FbarrTh", "gamma^(-1/4) << p/p_c < 0.8 (p >> p_cu, small dimples)"
    )
    dimple = _pos_powsimp(sig_star / gamma)  # (u - ub) at the barrier
    R["barrier_dimple_volume"] = Result("barrier_dimple_volume", in_nu(dimple), "FbarrTh", "result << 1")
    chk["dimple_scaling_gamma^-1_x^-4"] = sp.cancel(dimple * gamma * x**4).free_symbols <= {c_pog, om, op}
    # saddle point of F(ub, u): with t = u - ub, dF/du = 0 fixes t; dF/dub = 0 then gives ub = u_i,
    # so the A = 0 path (ub fixed) passes the saddle, and along it the A^2 w^2 term is absent.
    F_t = F.subs(u, ub + t_ind)
    (t_saddle,) = solve_positive(sp.diff(F, u).subs(u, ub + t_ind), t_ind)
    dF_dub = sp.diff(F_t, ub) - sp.diff(F_t, t_ind)  # d/dub at fixed u
    ub_saddle = sp.solve(sp.expand(_pos_powsimp(dF_dub.subs(t_ind, t_saddle))), ub)
    chk["saddle_at_ub_eq_u_i"] = len(ub_saddle) == 1 and sp.cancel(ub_saddle[0] - u_i) == 0
    chk["saddle_indentation_eq_barrier"] = sp.cancel(t_saddle.subs(P, p_of_ratio(x)) - dimple) == 0
    R["path_correction"] = Result(
        "path_correction",
        sp.factor(in_nu(sp.cancel(f1.subs(sigma, sig_star) / gamma**2))),
        "FbarrTh",
        "first-order A-dependent correction (in Y R0^2) for a straight path with A > 0",
    )
    return a_nu, barrier


def _volume_control(R: dict, chk: dict, nu2) -> None:
    """3a. Volume control: DeltaV_cu (Eq. Vcu) and the pre-compression DeltaV_b (Eq. DeltaVpre)."""
    # --- 3a. volume control: U(ub, u) at fixed u; stationarity in ub, written with t = u - ub
    U_vc = sphere_energy_small(ub * V0) + pogorelov_energy((u - ub) * V0)
    stat = _pos_powsimp(sp.diff(U_vc, ub).subs(u, ub + t_ind))  # 2 K ub - (3/4) C t^(-1/4)
    (ub_of_t,) = sp.solve(sp.expand(stat), ub)
    u_of_t = t_ind + ub_of_t  # total deficit on the stationary branch; its minimum is DeltaV_cu
    (t_cu,) = solve_positive(sp.diff(u_of_t, t_ind), t_ind)
    u_cu = sp.cancel(_pos_powsimp(sp.expand(u_of_t.subs(t_ind, t_cu))))
    vcu_shape = om ** sp.Rational(4, 5) / nu2 ** sp.Rational(1, 5) * gamma ** sp.Rational(-3, 5)
    vcu_print = 5 / sp.Integer(4) ** sp.Rational(4, 5) * (27 * c_pog / (32 * sp.pi)) ** sp.Rational(4, 5) * vcu_shape
    chk["Vcu_matches_print"] = same_monomial(u_cu, vcu_print)
    chk["Vcu_indentation_fraction"] = sp.cancel(_pos_powsimp(t_cu / u_cu))  # t_cu = u_cu/5
    prefactor = _pos_powsimp(u_cu / vcu_shape)
    chk["Vcu_prefactor_symbolic"] = prefactor
    chk["Vcu_prefactor_value"] = float(prefactor.subs(c_pog, C_POG_PAPER))
    R["unbuckling_volume"] = Result("unbuckling_volume", in_nu(u_cu), "Vcu", "gamma >> 1", {"prefactor": prefactor})
    # Eq. (DeltaVpre): ub for ub << u, i.e. t -> u in ub_of_t
    ub_pre = ub_of_t.subs(t_ind, u)
    pre_print = (
        27
        * c_pog
        / (32 * sp.pi)
        * om
        / nu2 ** sp.Rational(1, 4)
        * gamma ** sp.Rational(-3, 4)
        * u ** sp.Rational(-1, 4)
    )
    chk["DeltaVpre_matches_print"] = same_monomial(ub_pre, pre_print)
    R["precompression"] = Result(
        "precompression", in_nu(ub_pre), "DeltaVpre", "DeltaV > DeltaV_cu and DeltaV_b << DeltaV"
    )


def _pressures(R: dict, chk: dict, u_i) -> None:
    """3b. The unbuckling pressure p_cu and the Maxwell pressure p_c1."""
    # --- 3b. pressures
    P_cu = sp.diff(pogorelov_energy(u * V0), u).subs(u, 1) / V0  # dU_Pog/dDeltaV at DeltaV = V0
    x_cu = _pos_powsimp(sp.expand(P_cu / p_of_ratio(1)))
    R["unbuckling_pressure_ratio"] = Result(
        "unbuckling_pressure_ratio", in_nu(x_cu), "PogSection", "p_cu/p_c ~ gamma^(-1/4)"
    )
    chk["pcu_gamma_exponent"] = sp.cancel(sp.diff(sp.expand_log(sp.log(x_cu), force=True), gamma) * gamma)
    # Maxwell: maximally buckled state (u = 1, ub = 0) vs compressed sphere u_i(P)
    F_buckled = enthalpy(P, 0, V0)
    F_sphere = enthalpy(P, u_i * V0, u_i * V0)
    delta = sp.Symbol("delta", positive=True)  # gamma^(-3/4)
    pos = []
    for r in sp.solve(sp.expand(F_buckled - F_sphere), P):
        ratio = _pos_powsimp(sp.expand(_pos_powsimp(r / P_cu)).subs(gamma, delta ** sp.Rational(-4, 3)))
        lead = sp.limit(ratio, delta, 0)
        if lead.is_positive:
            pos.append((lead, ratio))
    chk["maxwell_leading_ratio"] = pos[0][0] if len(pos) == 1 else None
    chk["maxwell_4/3_leading_order"] = len(pos) == 1 and pos[0][0] == sp.Rational(4, 3)
    chk["maxwell_first_correction"] = (
        in_nu(sp.factor(sp.expand(sp.series(pos[0][1], delta, 0, 2).removeO() - sp.Rational(4, 3)))).subs(
            delta, gamma ** sp.Rational(-3, 4)
        )
        if pos
        else None
    )
    R["maxwell_pressure_ratio"] = Result(
        "maxwell_pressure_ratio",
        in_nu(sp.Rational(4, 3) * x_cu),
        "PogSection",
        "leading order in gamma^(-3/4) (sphere compression energy neglected)",
        {"exact_over_pcu": in_nu(pos[0][1]).subs(delta, gamma ** sp.Rational(-3, 4)) if pos else None},
    )


def _activation(R: dict, chk: dict, nu2, a_nu, barrier) -> None:
    """3c. Thermal activation: F_B/kT, the target of f_p, p_c(T) of Eq. (bcT1) and a tilde."""
    # --- 3c. thermal activation: F_B/kT with Y R0^2 = gamma kappa, kT = Tbar kappa/sqrt(gamma)
    to_kT = (Y * R0**2 / kT).subs({Y: gamma * kappa / R0**2}).subs(kT, tbar * kappa / sp.sqrt(gamma))
    scaling = f_nu_value * gamma**-alpha * f_p_value  # Eq. (eq:Fbarrscaling)
    over_kT = _pos_powsimp(sp.expand(scaling * to_kT))
    R["barrier_scaling"] = Result("barrier_scaling", scaling, "eq:Fbarrscaling", "fits: nu <= 0.5")
    R["barrier_over_kT"] = Result("barrier_over_kT", over_kT, "eq:bcT2", "")
    chk["over_kT_gamma_free_at_3/2"] = gamma not in over_kT.subs(alpha, sp.Rational(3, 2)).free_symbols
    (target,) = sp.solve(over_kT - ln_time_ratio, f_p_value)
    R["activation_target"] = Result("activation_target", target, "eq:bcT2", "f_p(p_c(T)/p_c) = target")
    pog_over_kT = _pos_powsimp(sp.expand(barrier * to_kT))
    chk["pogorelov_over_kT_gamma_free"] = gamma not in pog_over_kT.free_symbols
    (x_T,) = solve_positive(pog_over_kT - ln_time_ratio, x, 1)
    chk["bcT1_matches_print"] = same_monomial(
        x_T.subs(ln_time_ratio, 1), a_nu ** sp.Rational(1, 3) * tbar ** sp.Rational(-1, 3), 3
    )
    R["pc_ratio_pogorelov"] = Result(
        "pc_ratio_pogorelov",
        in_nu(x_T),
        "eq:bcT1",
        "0.8 > p_c(T)/p_c >> gamma^(-1/4), i.e. a/0.8^3 < Tbar << a gamma^(3/4)",
        {"tbar_min": in_nu(a_nu) / POGOROLEV_MAX_P_RATIO**3},
    )
    # a tilde of Eq. (FbarrTh): Y R0^2 gamma^(-3/2) in units E h^4/R0 for kappa = E h^3/(12(1-nu^2)), Y = E h
    E, h = sp.symbols("E h", positive=True)
    unit = (Y * R0**2 * (Y * R0**2 / kappa) ** sp.Rational(-3, 2)).subs({kappa: E * h**3 / (12 * nu2), Y: E * h})
    R["a_tilde"] = Result(
        "a_tilde", in_nu(_pos_powsimp(a_nu * unit / (E * h**4 / R0))), "FbarrTh", "isotropic thin shell"
    )
