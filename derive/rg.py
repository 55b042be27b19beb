"""Beta functions, rescaling, the unrescaled flow and its dimensionless form.

From the one-loop self energy (loops.py) of a model (model.py):

1. rescaling exponents x = b x', q = q'/b, f = b^zeta_f f', R0' = R0/b: a term of
   the enthalpy with coupling C, q-degree n and f-degree m scales as
   C' = C b^(2 - n + m zeta_f) (the 2 from the area A = b^2 A');
2. zeta_f from the consistency of the 2-, 3- and 4-point renormalizations of Y;
3. the rescaled flow, Eq. (BetaFunctions);
4. the renormalized, unrescaled flow, Eq. (BetaFunctionsR), by the substitution
   kappa' = kappa_R b^(e_kappa), ..., Lambda = q b, and a check that b drops out;
5. the dimensionless flow in k = kappa_R/kappa, y = Y_R/Y, P = p_R/p_c,
   x = q/q_el, with Tbar = kT sqrt(gamma)/kappa, and a check that nothing else
   survives.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from . import loops
from .model import Lam, R0, ShellModel, Y, k_sub, kT, kappa, p, zeta_f

D = loops.D0  # the kernel on the shell, kept as a symbol in the evaluation forms

# unrescaled, renormalized quantities
kR, YR, pR, q, DR = sp.symbols("kappa_R Y_R p_R q D_R", real=True)
b = sp.Symbol("b", positive=True)  # scale factor e^s
# dimensionless
k, y, P, x, d, Tbar = sp.symbols("k y P x d Tbar", real=True)
s = sp.Symbol("s", real=True)


@dataclass(frozen=True)
class Flow:
    """Rescaled beta functions (functions of kappa, p, Y, R0, Lambda, D, kT, zeta_f)."""

    beta_kappa: sp.Expr
    beta_p: sp.Expr
    beta_Y: sp.Expr
    beta_R: sp.Expr
    loop_kappa: sp.Expr  # the fluctuation parts (no rescaling term)
    loop_p: sp.Expr
    loop_Y: sp.Expr
    exponents: dict  # parameter -> exponent of b in the rescaling
    zeta: sp.Expr  # the consistent value of zeta_f


def _monomial_R_power(expr) -> sp.Expr:
    return sp.Poly(sp.powsimp(expr * R0**8), R0).degree() - 8 if expr.has(R0) else 0


def _param_exponent(coupling, e_coupling, param):
    """Exponent e_P with coupling(P b^e_P, R0/b) = coupling * b^e_coupling."""
    e = sp.Symbol("e_P")
    scaled = coupling.subs({param: param * b**e, R0: R0 / b}, simultaneous=True)
    ratio = sp.powsimp(sp.expand_power_base(sp.simplify(scaled / coupling), force=True), force=True)
    sol = sp.solve(sp.Eq(sp.expand_log(sp.log(ratio), force=True) / sp.log(b), e_coupling), e)
    return sp.expand(sol[0])


@lru_cache(maxsize=None)
def rescaling(model: ShellModel) -> dict:
    """Exponents of b for kappa, p, Y from each term; and the consistent zeta_f."""
    out = {}
    params = {4: kappa, 2: p, 0: Y}
    for n, C in model.kernel_terms:
        out[("2pt", params[n])] = _param_exponent(C, 2 - n + 2 * zeta_f, params[n])
    for t in model.vertex_terms:
        out[(f"{t.f_degree}pt", Y)] = _param_exponent(t.coupling, 2 - t.q_degree + t.f_degree * zeta_f, Y)
    eqs = [sp.Eq(out[("2pt", Y)], out[(f"{t.f_degree}pt", Y)]) for t in model.vertex_terms]
    sol = sp.solve(eqs, zeta_f, dict=True)
    if len(sol) != 1:
        raise ValueError(f"no unique zeta_f from {eqs}")
    out["zeta_f"] = sol[0][zeta_f]
    return out


@lru_cache(maxsize=None)
def vertex_consistency(model: ShellModel) -> dict:
    """delta Y / Y per ds from the 2-, 3- and 4-point functions (must agree)."""
    se = loops.self_energy(model)
    two = sp.expand(R0**2 * se.total[0] / Y)
    return {
        "2pt": two,
        "3pt": loops.cubic_vertex_correction(model),
        "4pt": loops.quartic_vertex_correction(model),
    }


@lru_cache(maxsize=None)
def flow(model: ShellModel) -> Flow:
    """The rescaled one-loop flow of Eq. (BetaFunctions), derived."""
    se = loops.self_energy(model)
    c0, c2, c4 = se.total[0], se.total[2], se.total[4]
    if sp.expand(se.total[1]) != 0 or sp.expand(se.total[3]) != 0:
        raise ValueError("odd powers of q survive the angular integral")
    terms = dict(model.kernel_terms)
    # delta(coupling) = c_n  ->  delta(param) = c_n / (d coupling / d param)
    loop_kappa = sp.expand(c4 / sp.diff(terms[4], kappa))
    loop_p = sp.expand(c2 / sp.diff(terms[2], p))
    loop_Y = sp.expand(c0 / sp.diff(terms[0], Y))
    ex = rescaling(model)
    e_k, e_p, e_Y = ex[("2pt", kappa)], ex[("2pt", p)], ex[("2pt", Y)]
    return Flow(
        beta_kappa=e_k * kappa + loop_kappa,
        beta_p=e_p * p + loop_p,
        beta_Y=e_Y * Y + loop_Y,
        beta_R=-R0,
        loop_kappa=loop_kappa,
        loop_p=loop_p,
        loop_Y=loop_Y,
        exponents={"kappa": e_k, "p": e_p, "Y": e_Y, "R0": sp.Integer(-1)},
        zeta=ex["zeta_f"],
    )


def kernel_on_shell(model: ShellModel) -> sp.Expr:
    return model.kernel(Lam**2)


@dataclass(frozen=True)
class UnrescaledFlow:
    """-q d/dq of kappa_R, p_R, Y_R (Eq. BetaFunctionsR), functions of D_R."""

    kappa: sp.Expr
    p: sp.Expr
    Y: sp.Expr
    D_R: sp.Expr  # D_R(q) in terms of kappa_R, p_R, Y_R, q


@lru_cache(maxsize=None)
def unrescaled(model: ShellModel) -> UnrescaledFlow:
    """Undo the rescaling: kappa_R = kappa' b^-e_kappa, ..., with Lambda = q b.

    d/ds of X_R = b^-e (beta_X - e X'), and -q d/dq = d/ds at fixed bare cutoff.
    The kernel on the shell, D', becomes b^m D_R; b must cancel (checked).
    """
    fl = flow(model)
    z = fl.zeta
    e = {name: sp.expand(v.subs(zeta_f, z)) for name, v in fl.exponents.items()}
    sub = {
        kappa: kR * b ** e["kappa"],
        p: pR * b ** e["p"],
        Y: YR * b ** e["Y"],
        R0: R0 * b ** e["R0"],
        Lam: q * b,
        k_sub: k_sub * b ** (2 + 2 * z),  # a q^0, f^2 coupling: b^(2 - 0 + 2 zeta_f)
    }
    DRexpr = model.kernel(q**2).subs({kappa: kR, p: pR, Y: YR})
    Dprime = sp.expand(kernel_on_shell(model).subs(sub, simultaneous=True))
    ratio = sp.simplify(Dprime / DRexpr)  # b^m, a monomial in b
    if ratio.free_symbols - {b}:
        raise ValueError(f"D' / D_R = {ratio} is not a power of b")
    out = {}
    for name, loop in (("kappa", fl.loop_kappa), ("p", fl.loop_p), ("Y", fl.loop_Y)):
        expr = loop.subs(sub, simultaneous=True).subs(D, ratio * DR) * b ** (-e[name])
        expr = sp.expand(sp.powsimp(sp.expand(expr), force=True))
        if expr.has(b):
            raise ValueError(f"the scale factor does not cancel in the {name} flow: {expr}")
        out[name] = expr
    return UnrescaledFlow(out["kappa"], out["p"], out["Y"], DRexpr)


@dataclass(frozen=True)
class DimensionlessFlow:
    """d/ds of k, P, y with s = -ln(q/q_el); functions of k, P, y, x = q/q_el, d, Tbar."""

    k: sp.Expr
    P: sp.Expr
    y: sp.Expr
    d: sp.Expr  # D_R / (Y/R0^2) in terms of k, P, y, x
    subs: dict


def classical(model: ShellModel | None = None, K=sp.S.Zero) -> dict:
    """Classical quantities (Eqs. eq:pcb, eq:FvK, eq:lel, eq:barT, eq:Vcb, l_th).

    p_c and q_el are derived from the kernel: the smallest p at which D(q) has a
    double zero, and the q where it happens.
    """
    q2 = sp.Symbol("q2", positive=True)
    Dk = sp.expand(_paper_like_kernel(q2) if model is None else model.kernel(q2).subs(k_sub, K * Y / R0**2))
    # double zero: D = 0 and dD/dq2 = 0
    sol = sp.solve([Dk, sp.diff(Dk, q2)], [p, q2], dict=True)
    ones = {v: 1 for v in Dk.free_symbols | {y}}
    sol = [s_ for s_ in sol if s_[q2].is_positive is not False and sp.N(s_[p].subs(ones)) > 0]
    pc = sp.simplify(sol[0][p])
    qel = sp.sqrt(sp.simplify(sol[0][q2]))
    gamma = Y * R0**2 / kappa
    nu = sp.Symbol("nu", real=True)
    return {
        "p_c": pc,
        "q_el": qel,
        "l_el": sp.pi / qel,
        "gamma": gamma,
        "Tbar": kT * sp.sqrt(gamma) / kappa,
        "l_th": sp.sqrt(16 * sp.pi**3 * kappa**2 / (3 * kT * Y)),
        "DeltaV_c_over_V0": 1 - (sp.Rational(1, 2) + sp.sqrt(sp.Rational(1, 4) + 2 * (1 - nu) / sp.sqrt(gamma))) ** -3,
        "nu": nu,
    }


def _paper_like_kernel(q2):
    return kappa * q2**2 - p * R0 * q2 / 2 + Y / R0**2


@lru_cache(maxsize=None)
def dimensionless(model: ShellModel) -> DimensionlessFlow:
    """Substitute kappa_R = kappa k, Y_R = Y y, p_R = p_c P, q = q_el x, kT = Tbar kappa/sqrt(gamma)."""
    un = unrescaled(model)
    cl = classical()
    pc, qel = cl["p_c"], cl["q_el"]
    Dscale = Y / R0**2
    sub = {
        kR: kappa * k,
        YR: Y * y,
        pR: pc * P,
        q: qel * x,
        kT: Tbar * kappa / sp.sqrt(Y * R0**2 / kappa),
        k_sub: model.substrate * Y / R0**2,  # fixed, in units of the bare Y/R0^2
    }
    dexpr = sp.expand(sp.powsimp(sp.expand(un.D_R.subs(sub, simultaneous=True) / Dscale), force=True))
    out = {}
    for name, expr, scale in (("k", un.kappa, kappa), ("P", un.p, pc), ("y", un.Y, Y)):
        e = expr.subs(sub, simultaneous=True).subs(DR, Dscale * d) / scale
        e = sp.expand(sp.powsimp(sp.expand(e), force=True))
        leftover = e.free_symbols - {k, P, y, x, d, Tbar}
        if leftover:
            raise ValueError(f"dimensionless {name} flow still depends on {leftover}")
        out[name] = e
    if dexpr.free_symbols - {k, P, y, x}:
        raise ValueError(f"d depends on {dexpr.free_symbols}")
    return DimensionlessFlow(out["k"], out["P"], out["y"], dexpr, sub)


def horner_factored(poly_expr, var) -> sp.Expr:
    """Horner scheme in ``var`` with each coefficient factored.

    The coefficients contain powers of (k x^2 - P), which vanishes at the minimum of
    D_R over q; expanded, a_6 = -3 Tbar x^10 y^2 (k x^2 - P)^4 / 32 pi loses ~9 digits
    there (docs/hard-cases.md, item 4); factored, the error stays ~1e-11.
    """
    coeffs = sp.Poly(sp.expand(poly_expr), var).all_coeffs()
    acc = sp.S.Zero
    for c in coeffs:
        acc = acc * var + sp.factor(c)
    return acc


def collect_in_d(expr) -> sp.Expr:
    """Evaluation form sum_j a_j / d^j: Horner in 1/d over factored a_j."""
    inv = sp.Symbol("invd")
    return horner_factored(sp.expand(expr).subs(d, 1 / inv), inv).subs(inv, 1 / d)


# ----------------------------------------------------------------------------------
# Kernel specs for generated/rg_flow.py
# ----------------------------------------------------------------------------------

eps = sp.Symbol("eps", positive=True)


def regularization_scale(dl: DimensionlessFlow) -> sp.Expr:
    """m = sqrt(1 + sum of squares of the additive terms of d).

    The terms are those whose difference is D_R (in units of Y/R0^2), so r = d/m in
    (-1, 1) measures how close D_R is to zero relative to the size of its terms; the
    floor 1 (the bare stiffness term Y/R0^2) makes r -> 0 also when all moduli
    collapse together (kappa_R, p_R, Y_R -> 0 at a finite scale, seen above p_c)."""
    terms = sp.Add.make_args(sp.expand(dl.d))
    return sp.sqrt(1 + sum(t**2 for t in terms))


def kn_threshold(model: ShellModel) -> sp.Expr:
    """p_c,R / p_c = 4 sqrt(kappa_R Y_R)/R0^2 / p_c in dimensionless variables."""
    pc0 = classical()["p_c"]
    # double zero of the model's D(q) with running kappa_R, Y_R and fixed constants
    pcR = classical(model, K=model.substrate / y)["p_c"] if model.substrate else classical(model)["p_c"]
    e = pcR.subs({kappa: kappa * k, Y: Y * y}, simultaneous=True) / pc0
    return sp.powsimp(sp.simplify(e), force=True)


def kernel_specs(model: ShellModel):
    from .codegen import KernelSpec

    dl = dimensionless(model)
    xs = sp.exp(-s)
    m = regularization_scale(dl)
    Fk, FP, Fy = (collect_in_d(e) for e in (dl.k, dl.P, dl.y))
    # Regularized flow in the Sundman time tau: ds/dtau = w, w = d^6/(d^6 + (eps m)^6).
    # d^6 F is a polynomial in d, so the regularized right-hand side is finite at D_R = 0.
    # Regularized flow in arc length tau of the curve (s, k, P, y):
    # ds/dtau = 1/N, dX/dtau = F_X/N, N = sqrt(1 + |F|^2).  With r = d/m and
    # G_X = r^6 F_X (a polynomial in d over m^6) this is G_X / sqrt(r^12 + |G|^2):
    # finite at D_R = 0, which the curve crosses at finite k (see docs/numerics.md).
    reg = []
    for e in (dl.k, dl.P, dl.y):
        poly = sp.expand(e * d**6)
        if any(sp.fraction(sp.together(t))[1].has(d) for t in sp.Add.make_args(poly)):
            raise ValueError("the flow is more singular than D_R^-6")
        reg.append(horner_factored(poly, d) / m**6)
    r6 = (d / m) ** 6
    den = sp.sqrt(r6**2 + reg[0] ** 2 + reg[1] ** 2 + reg[2] ** 2)
    dsub = {d: dl.d}
    kn = kn_threshold(model)
    # the guard k > 0 must survive CSE: inside the branch use max(k, tiny) so that a
    # hoisted sqrt(k y) is never evaluated at k < 0 (NaN in numba, ValueError in Python)
    kn_safe = kn.subs(k, sp.Max(k, sp.Float(1e-300)))
    h_margin = sp.Piecewise((kn_safe, k > 0), (0, True)) - P
    r_margin = dl.d / m
    dd_ds = (
        sp.diff(dl.d, k) * dl.k + sp.diff(dl.d, P) * dl.P + sp.diff(dl.d, y) * dl.y - x * sp.diff(dl.d, x)
    ).subs(dsub)

    def X(e):
        return e.subs(x, xs)

    state = (s, k, P, y)
    dstate = sp.symbols("ds dk dP dy", real=True)
    margins = (X(r_margin), h_margin, k)
    slopes = [sum(sp.diff(mg, v) * dv for v, dv in zip(state, dstate)) for mg in margins]
    specs = [
        KernelSpec(
            "reduced_kernel",
            (k, P, y, x),
            (("d", dl.d),),
            "d = D_R / (Y/R0^2) = k x^4 - 2 P x^2 + y (Eq. eq:DRq, dimensionless).",
            "eq:DRq",
        ),
        KernelSpec(
            "flow_rhs",
            (k, P, y, x, Tbar),
            (("dk_ds", Fk.subs(dsub)), ("dP_ds", FP.subs(dsub)), ("dy_ds", Fy.subs(dsub))),
            "Dimensionless unrescaled flow (Eq. BetaFunctionsR): d/ds of k = kappa_R/kappa,\n"
            "P = p_R/p_c, y = Y_R/Y at x = q/q_el, s = -ln x; depends on Tbar only.",
            "BetaFunctionsR",
        ),
        KernelSpec(
            "regularized_rhs",
            (s, k, P, y, Tbar),
            (
                ("ds_dtau", X((r6 / den).subs(dsub))),
                ("dk_dtau", X((reg[0] / den).subs(dsub))),
                ("dP_dtau", X((reg[1] / den).subs(dsub))),
                ("dy_dtau", X((reg[2] / den).subs(dsub))),
            ),
            "The flow parametrized by the arc length tau of the curve (s, k, P, y):\n"
            "same trajectories as flow_rhs, finite at D_R = 0, which the curve crosses.",
            "BetaFunctionsR",
        ),
        KernelSpec(
            "margins",
            state,
            (("r", margins[0]), ("h", margins[1]), ("kk", margins[2]), ("mag", X(sp.sqrt(m**2 - 1)))),
            "Buckling margins: r = d/m (D_R criterion), h = sqrt(k y) - P (Kosmrlj-Nelson),\n"
            "k (kappa_R = 0).  Each is positive while its criterion is not met.  mag is the\n"
            "size of the terms of d (m without its floor), which shrinks when the moduli collapse.",
            "eq:bc0",
        ),
        KernelSpec(
            "margin_slopes",
            state + tuple(dstate),
            (("dr", slopes[0]), ("dh", slopes[1]), ("dkk", slopes[2])),
            "Rates of change of the margins along a tangent (ds, dk, dP, dy).",
            "eq:bc0",
        ),
        KernelSpec(
            "dd_ds",
            (k, P, y, x, Tbar),
            (("dd_ds", dd_ds),),
            "d/ds of d = D_R/(Y/R0^2) along the flow; q dD_R/dq = -(Y/R0^2) dd/ds (Eq. eq:bc0).",
            "eq:bc0",
        ),
    ]
    return specs


# ----------------------------------------------------------------------------------
# Classical and conversion formulas for the Python side: generated/classical.py
# ----------------------------------------------------------------------------------

E_mod, h_th, nu_p, gam = sp.symbols("E h nu gamma", positive=True)


def classical_specs():
    """Scalars the solvers and scenes use, derived here and nowhere else.

    Thin isotropic shell (Sec. I): kappa = E h^3/(12(1 - nu^2)), Y = E h.
    """
    from .codegen import KernelSpec

    cl = classical()
    kap_mat = E_mod * h_th**3 / (12 * (1 - nu_p**2))
    Y_mat = E_mod * h_th
    to_gamma = {Y: gam * kappa / R0**2}  # express in gamma where a ratio depends on it only
    kT_of_T = {kT: Tbar * kappa**sp.Rational(3, 2) / (sp.sqrt(Y) * R0)}
    thermal_x = sp.simplify((cl["l_el"] / cl["l_th"]).subs(kT_of_T))
    boundary_x = sp.simplify((sp.pi / (R0 * cl["q_el"])).subs(to_gamma))
    qel_R0 = sp.simplify((R0 * cl["q_el"]).subs(to_gamma))
    tbar_R = sp.simplify(cl["Tbar"].subs({kappa: kappa * k, Y: Y * y}, simultaneous=True) / cl["Tbar"])
    energy_unit = sp.simplify((Y * R0**2 / kT).subs(kT_of_T).subs(to_gamma))
    ratio_kn = P / kn_threshold(__import__("derive.model", fromlist=["paper_model"]).paper_model())
    for name, e in (("thermal_x", thermal_x), ("boundary_x", boundary_x), ("qel_R0", qel_R0),
                    ("energy_unit", energy_unit)):
        if e.free_symbols - {Tbar, gam}:
            raise ValueError(f"{name} = {e} depends on more than Tbar or gamma")
    specs = [
        ("kappa_from_material", (E_mod, h_th, nu_p), kap_mat, "Bending rigidity of a thin isotropic shell [J].", "eq:pcb"),
        ("Y_from_material", (E_mod, h_th), Y_mat, "2D Young modulus E h [N/m].", "eq:pcb"),
        ("foppl_von_karman", (Y, R0, kappa), cl["gamma"], "gamma = Y R0^2/kappa.", "eq:FvK"),
        ("tbar_of", (kT, Y, R0, kappa), cl["Tbar"], "Tbar = kB T sqrt(gamma)/kappa.", "eq:barT"),
        ("classical_pc", (kappa, Y, R0), cl["p_c"], "p_c(0) = 4 sqrt(kappa Y)/R0^2 [Pa].", "eq:pcb"),
        ("elastic_length", (kappa, Y, R0), cl["l_el"], "l_el = pi (kappa R0^2/Y)^(1/4) [m].", "eq:lel"),
        ("thermal_length", (kappa, kT, Y), cl["l_th"], "l_th = sqrt(16 pi^3 kappa^2/(3 kT Y)) [m].", "Sec. II.B"),
        ("thermal_x", (Tbar,), thermal_x, "q_th/q_el = l_el/l_th as a function of Tbar.", "eq:barT"),
        ("boundary_x", (gam,), boundary_x, "(pi/R0)/q_el = l_el/R0 as a function of gamma.", "eq:lel"),
        ("qel_R0", (gam,), qel_R0, "q_el R0 = gamma^(1/4).", "eq:lel"),
        ("YR2_over_kT", (gam, Tbar), energy_unit, "Y R0^2/kT (the energy unit of Eq. eq:Fdim over kT).", "eq:Fdim"),
        ("tbar_ratio_renormalized", (k, y), tbar_R, "Tbar_R/Tbar with kappa -> kappa_R, Y -> Y_R.", "bcT3"),
        ("kn_ratio", (k, P, y), ratio_kn, "p_R/p_c,R = P/sqrt(k y) (Kosmrlj-Nelson ratio).", "bcT3"),
    ]
    return [KernelSpec(n, a, ((n, e),), d, eq, cse=False) for n, a, e, d, eq in specs]
