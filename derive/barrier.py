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

from dataclasses import dataclass, field, replace
from functools import cache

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
    return Derivation(R, chk)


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
                    lambda t: br[i](t) - br[i + 1](t), (bm - mp.mpf("0.01"), bm + mp.mpf("0.01")), solver="anderson"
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
            effect = abs(mp.diff(lambda e: g(x0, e), 0)) * half_ulp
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


# ---------------------------------------------------------------------------
# kernels
def kernel_specs() -> list[KernelSpec]:
    D = derivation().results
    fa = fit_analysis()
    pog = (x, gamma, nu, c_pog)
    const = lambda *vals: tuple((f"v{i}", sp.Float(v, 30)) for i, v in enumerate(vals))
    b = fnum_single()
    specs = [
        KernelSpec(
            "pogorelov_energy",
            (u, gamma, nu, c_pog),
            (("U_pog", pogorelov_energy(u * V0)),),
            "U_Pog/(Y R0^2) of an indentation DeltaV = u V0.",
            "UPog",
        ),
        KernelSpec(
            "sphere_energy",
            (u, nu),
            (("U_sph", sphere_energy_exact(u * V0)),),
            "U_sph/(Y R0^2), uniform compression to V0 (1 - u), exact form.",
            "eq:Usph",
        ),
        KernelSpec(
            "sphere_energy_small",
            (u, nu),
            (("U_sph", sphere_energy_small(u * V0)),),
            "U_sph/(Y R0^2) to second order in u = DeltaV/V0.",
            "eq:Usph",
        ),
        KernelSpec(
            "sphere_volume_deficit",
            (x, gamma, nu),
            (("u_i", D["sphere_volume_deficit"].expr),),
            "DeltaV/V0 of the compressed sphere at p/p_c.",
            "psph",
        ),
        KernelSpec(
            "enthalpy",
            (x, ub, u, gamma, nu, c_pog),
            (("F", enthalpy(p_of_ratio(x), ub * V0, u * V0)),),
            "F(p, DeltaV_b, DeltaV)/(Y R0^2) with u_b = DeltaV_b/V0, u = DeltaV/V0.",
            "min",
        ),
        KernelSpec("pogorelov_a", (nu, c_pog), (("a", D["pogorelov_a"].expr),), "a(nu) of Eq. (FbarrTh).", "FbarrTh"),
        KernelSpec(
            "barrier_pogorelov",
            pog,
            (("F_B", D["barrier_pogorelov"].expr),),
            "F_B/(Y R0^2) = a(nu) gamma^(-3/2) (p/p_c)^(-3), single dimple.\nValid for gamma^(-1/4) << p/p_c < 0.8.",
            "FbarrTh",
        ),
        KernelSpec(
            "barrier_dimple_volume",
            pog,
            (("dV", D["barrier_dimple_volume"].expr),),
            "(DeltaV - DeltaV_b)/V0 at the barrier (transition state).",
            "FbarrTh",
        ),
        KernelSpec(
            "unbuckling_volume",
            (gamma, nu, c_pog),
            (("u_cu", D["unbuckling_volume"].expr),),
            "DeltaV_cu/V0, critical unbuckling volume deficit.",
            "Vcu",
        ),
        KernelSpec(
            "precompression",
            (u, gamma, nu, c_pog),
            (("u_b", D["precompression"].expr),),
            "Optimal pre-compression DeltaV_b/V0 in the buckled state (DeltaV_b << DeltaV).",
            "DeltaVpre",
        ),
        KernelSpec(
            "unbuckling_pressure_ratio",
            (gamma, nu, c_pog),
            (("x_cu", D["unbuckling_pressure_ratio"].expr),),
            "p_cu/p_c = (dU_Pog/dDeltaV)(V0, V0)/p_c.",
            "PogSection",
        ),
        KernelSpec(
            "maxwell_pressure_ratio",
            (gamma, nu, c_pog),
            (("x_c1", D["maxwell_pressure_ratio"].expr),),
            "p_c1/p_c = 4 p_cu/(3 p_c), leading order in gamma^(-3/4).",
            "PogSection",
        ),
        KernelSpec(
            "pc_ratio_pogorelov",
            (tbar, ln_time_ratio, nu, c_pog),
            (("x_T", D["pc_ratio_pogorelov"].expr),),
            "p_c(T)/p_c from F_B,Pog = kT ln(t/tau).",
            "eq:bcT1",
        ),
        KernelSpec(
            "barrier_scaling",
            (f_nu_value, f_p_value, gamma, alpha),
            (("F_B", D["barrier_scaling"].expr),),
            "F_B/(Y R0^2) = f_nu gamma^(-alpha) f_p.",
            "eq:Fbarrscaling",
        ),
        KernelSpec(
            "barrier_over_kT",
            (f_nu_value, f_p_value, gamma, tbar, alpha),
            (("F_B_over_kT", D["barrier_over_kT"].expr),),
            "F_B/kT = f_nu f_p gamma^(3/2 - alpha)/Tbar.",
            "eq:bcT2",
        ),
        KernelSpec(
            "activation_target",
            (tbar, ln_time_ratio, f_nu_value, gamma, alpha),
            (("f_p_target", D["activation_target"].expr),),
            "Right side of f_p(p_c(T)/p_c) = ln(t/tau) Tbar gamma^(alpha-3/2)/f_nu.",
            "eq:bcT2",
        ),
        KernelSpec(
            "f_p_num",
            (x,),
            (("f_p", fnum_literal()),),
            "Single-dimple f_p,num (half the printed cases), literal breakpoints,\n0 for p/p_c >= x0 (zero of f1).",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_continuous",
            (x,),
            (("f_p", fnum_continuous()),),
            "Single-dimple f_p,num with breakpoints at the branch crossings (continuous).",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_branches",
            (x,),
            tuple((n, e) for n, e in zip(FNUM_BRANCH_NAMES, b)),
            "The four single-dimple branches f4/2, f3/2, f2/2, f1/2 (increasing x).",
            "eq:fnum",
        ),
        KernelSpec("f_nu", (nu,), (("f_nu", F_NU_FIT),), "f_nu(nu), fitted for nu <= 0.5.", "eq:fnu"),
        KernelSpec("f_p_app", (x,), (("f_p", fapp()),), "f_p,app(p/p_c), 0 for p/p_c >= 1.", "eq:fapp"),
        KernelSpec("f_p_pogorelov", (x,), (("f_p", x**-3),), "Pogorelov scaling function (f_nu = a(nu)).", "FbarrTh"),
        KernelSpec("c_pog_paper", (), (("c_pog", C_POG_PAPER),), "c_Pog of Eq. (UPog).", "UPog"),
        KernelSpec("alpha_fit", (), (("alpha", ALPHA_FIT),), "Fitted gamma exponent of the barrier.", "eq:alpha"),
        KernelSpec(
            "f_p_num_breakpoints",
            (),
            const(*FNUM_BREAKS, fa["x0"]),
            "Printed breakpoints 0.198, 0.418, 0.910 and the zero x0 of f1.",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_continuous_breakpoints",
            (),
            const(*fa["crossings"], fa["x0"]),
            "Branch crossings near the printed breakpoints and x0.",
            "eq:fnum",
        ),
        KernelSpec(
            "validity_bounds",
            (),
            const(POGOROLEV_MAX_P_RATIO, FIT_NU_MIN, FIT_NU_MAX),
            "Pogorelov p/p_c < 0.8; fits simulated for 0.05 <= nu <= 0.5.",
            "PogSection",
        ),
    ]
    return [replace(s, outputs=tuple((n, _printable_powers(in_nu(e))) for n, e in s.outputs)) for s in specs]


def _printable_powers(e):
    """b**(sum) -> exp(sum log b): codegen's NumbaPrinter does not parenthesize a compound
    exponent (gamma**(alpha - 3/2) came out as gamma**alpha - 1.5).  Bases here are positive."""
    return e.replace(
        lambda q: q.is_Pow and q.exp.is_Add and not q.exp.is_number, lambda q: sp.exp(q.exp * sp.log(q.base))
    )


# Statements of derivation() that the generated barrier kernels rely on. They are checked
# while generating (ModelError names the failed one, and barrier.py is not written). The
# "*_matches_print" checks compare with the paper's printed forms instead (misprints are
# possible there, docs/errata.md): the tests assert them, generation does not depend on them.
REQUIRED_CHECKS = (
    "path_linear_in_eps",
    "leading_order_independent_of_A",
    "correction_is_KA2sigma2",
    "f0_is_maximum",
    "dimple_scaling_gamma^-1_x^-4",
    "saddle_at_ub_eq_u_i",
    "saddle_indentation_eq_barrier",
    "over_kT_gamma_free_at_3/2",
    "pogorelov_over_kT_gamma_free",
)


def verify(deriv: Derivation | None = None) -> None:
    """Raise ModelError if an identity the barrier kernels rely on does not hold."""
    from .model import ModelError

    checks = (deriv or derivation()).checks
    for name in REQUIRED_CHECKS:
        if checks.get(name) is not True:
            raise ModelError("pogorelov-barrier", name, f"derive.barrier.derivation() gives {checks.get(name)!r}")


def generated_module() -> GeneratedModule:
    verify()
    return GeneratedModule(
        filename="barrier.py",
        derivation="derive.barrier.kernel_specs",
        template="kernels.py.jinja",
        specs=kernel_specs(),
        context={
            "module_doc": "Energy barrier of a dimple and thermal activation, Baumgarten & Kierfeld "
            "PRE 97, 052801 (2018), Sec. III.A-C and App. B.C.  Energies in Y R0^2, pressures as p/p_c.",
            "jit": False,  # scalar formulas called from Python only: no numba at import (start-up)
        },
    )
