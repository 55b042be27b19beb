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

from dataclasses import dataclass, replace
from functools import lru_cache

import sympy as sp

from . import loops
from .model import Q_EL, Lam, ModelError, R0, ShellModel, Y, kT, kappa, p, zeta_f

D = loops.D0  # the kernel on the shell, kept as a symbol in the evaluation forms

# unrescaled, renormalized quantities
kR, YR, pR, q, DR = sp.symbols("kappa_R Y_R p_R q D_R", real=True)
b = sp.Symbol("b", positive=True)  # scale factor e^s
# dimensionless
k, y, P, x, d, Tbar = sp.symbols("k y P x d Tbar", real=True)
s = sp.Symbol("s", real=True)


def renormalized_symbol(c) -> sp.Symbol:
    return {"kappa": kR, "p": pR, "Y": YR}.get(c.name) or sp.Symbol(f"{c.name}_R", real=True)


def state_symbol(c) -> sp.Symbol:
    return {"k": k, "P": P, "y": y}.get(c.state) or sp.Symbol(c.state, real=True)


def parameter_symbols(model: ShellModel) -> tuple:
    return tuple(pp.symbol for pp in model.parameters)


@dataclass(frozen=True)
class Flow:
    """Rescaled beta functions (functions of the couplings, R0, Lambda, D, kT, zeta_f)."""

    betas: dict  # coupling name -> beta function (running couplings; fixed: rescaling only)
    loops: dict  # coupling name -> the fluctuation part (no rescaling term)
    exponents: dict  # parameter -> exponent of b in the rescaling
    zeta: sp.Expr  # the consistent value of zeta_f
    beta_R: sp.Expr
    discarded: dict  # q^n coefficients of delta D with no running coupling (truncated)

    def __getattr__(self, name):
        for prefix, table in (("beta_", "betas"), ("loop_", "loops")):
            if name.startswith(prefix) and name[len(prefix):] in object.__getattribute__(self, table):
                return object.__getattribute__(self, table)[name[len(prefix):]]
        raise AttributeError(name)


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
    """Exponents of b for every coupling from its term (C' = C b^(2 - n + m zeta_f)); the consistent zeta_f."""
    model.validate()
    out = {}
    for c in model.couplings:
        out[("2pt", c.symbol)] = _param_exponent(c.term, 2 - c.degree + 2 * zeta_f, c.symbol)
    vc = model.coupling(model.vertex_coupling).symbol
    for t in model.vertex_terms:
        out[(f"{t.f_degree}pt", vc)] = _param_exponent(t.coupling, 2 - t.q_degree + t.f_degree * zeta_f, vc)
    eqs = [sp.Eq(out[("2pt", vc)], out[(f"{t.f_degree}pt", vc)]) for t in model.vertex_terms]
    sol = sp.solve(eqs, zeta_f, dict=True)
    if len(sol) != 1:
        raise ModelError(model.name, "one field dimension zeta_f rescales the 2-, 3- and 4-point terms alike",
                         f"no unique zeta_f from {eqs}")
    out["zeta_f"] = sol[0][zeta_f]
    return out


@lru_cache(maxsize=None)
def vertex_consistency(model: ShellModel) -> dict:
    """delta Y / Y per ds from the 2-, 3- and 4-point functions (must agree)."""
    se = loops.self_energy(model)
    c = model.coupling(model.vertex_coupling)
    two = sp.expand(se.total[c.degree] / sp.diff(c.term, c.symbol) / c.symbol)
    return {
        "2pt": two,
        "3pt": loops.cubic_vertex_correction(model),
        "4pt": loops.quartic_vertex_correction(model),
    }


def check_vertex_consistency(model: ShellModel) -> dict:
    """Raise ModelError unless delta Y/Y is the same from the 2-, 3- and 4-point functions."""
    v = vertex_consistency(model)
    for n in ("3pt", "4pt"):
        if sp.expand(sp.together(v["2pt"] - v[n])) != 0:
            raise ModelError(model.name, f"equal delta {model.vertex_coupling} from the 2- and {n[0]}-point functions",
                             f"delta {model.vertex_coupling}/{model.vertex_coupling} per ds = {v['2pt']} (2-point) "
                             f"vs {v[n]} ({n[0]}-point)")
    return v


@lru_cache(maxsize=None)
def flow(model: ShellModel) -> Flow:
    """The rescaled one-loop flow of Eq. (BetaFunctions), derived."""
    se = loops.self_energy(model)
    tot = se.total
    odd = [n for n in range(1, len(tot), 2) if sp.expand(tot[n]) != 0]
    if odd:
        raise ModelError(model.name, "odd powers of q vanish after the angular integral", f"q^{odd} survive")
    ex = rescaling(model)
    check_vertex_consistency(model)
    betas, loops_, exps = {}, {}, {}
    for c in model.couplings:
        e = ex[("2pt", c.symbol)]
        exps[c.name] = e
        if c.runs:
            # delta(coupling term) = c_n  ->  delta(coupling) = c_n / (d term / d coupling)
            loops_[c.name] = sp.expand(tot[c.degree] / sp.diff(c.term, c.symbol))
            betas[c.name] = e * c.symbol + loops_[c.name]
        else:
            betas[c.name] = e * c.symbol
    exps["R0"] = sp.Integer(-1)
    running_degrees = {c.degree for c in model.running}
    discarded = {n: tot[n] for n in range(0, len(tot), 2) if n not in running_degrees and sp.expand(tot[n]) != 0}
    return Flow(betas=betas, loops=loops_, exponents=exps, zeta=ex["zeta_f"], beta_R=-R0, discarded=discarded)


def kernel_on_shell(model: ShellModel) -> sp.Expr:
    return model.kernel(Lam**2)


@dataclass(frozen=True)
class UnrescaledFlow:
    """-q d/dq of the running couplings (Eq. BetaFunctionsR), functions of D_R."""

    flows: dict  # coupling name -> -q d/dq of its renormalized value
    D_R: sp.Expr  # D_R(q) in terms of the renormalized couplings, fixed ones and q

    def __getattr__(self, name):
        fl = object.__getattribute__(self, "flows")
        if name in fl:
            return fl[name]
        raise AttributeError(name)


@lru_cache(maxsize=None)
def unrescaled(model: ShellModel) -> UnrescaledFlow:
    """Undo the rescaling: C_R = C' b^-e_C for running C (fixed: C' = C b^e_C), Lambda = q b.

    d/ds of X_R = b^-e (beta_X - e X'), and -q d/dq = d/ds at fixed bare cutoff.
    The kernel on the shell, D', becomes b^m D_R; b must cancel (checked).
    """
    fl = flow(model)
    z = fl.zeta
    e = {name: sp.expand(v.subs(zeta_f, z)) for name, v in fl.exponents.items()}
    sub = {R0: R0 * b ** e["R0"], Lam: q * b}
    for c in model.couplings:
        sub[c.symbol] = (renormalized_symbol(c) if c.runs else c.symbol) * b ** e[c.name]
    DRexpr = model.kernel(q**2).subs({c.symbol: renormalized_symbol(c) for c in model.running})
    Dprime = sp.expand(kernel_on_shell(model).subs(sub, simultaneous=True))
    ratio = sp.simplify(Dprime / DRexpr)  # b^m, a monomial in b
    if ratio.free_symbols - {b}:
        raise ModelError(model.name, "the shell kernel rescales as a whole (D' = b^m D_R)",
                         f"D' / D_R = {ratio} is not a power of b")
    out = {}
    for c in model.running:
        expr = fl.loops[c.name].subs(sub, simultaneous=True).subs(D, ratio * DR) * b ** (-e[c.name])
        expr = sp.expand(sp.powsimp(sp.expand(expr), force=True))
        if expr.has(b):
            raise ModelError(model.name, "the scale factor b cancels in the unrescaled flow",
                             f"the {c.name} flow keeps b: {expr}")
        out[c.name] = expr
    return UnrescaledFlow(out, DRexpr)


@dataclass(frozen=True)
class DimensionlessFlow:
    """d/ds of the state with s = -ln(q/q_el); functions of the state, x = q/q_el, d, Tbar, parameters."""

    flows: dict  # state name -> d/ds
    d: sp.Expr  # D_R / (Y/R0^2) in terms of the state, x and the parameters
    subs: dict

    def __getattr__(self, name):
        fl = object.__getattribute__(self, "flows")
        if name in fl:
            return fl[name]
        raise AttributeError(name)


def classical(model: ShellModel | None = None) -> dict:
    """Classical quantities (Eqs. eq:pcb, eq:FvK, eq:lel, eq:barT, eq:Vcb, l_th).

    p_c and q_el are derived from the kernel: the smallest p at which D(q) has a
    double zero, and the q where it happens.  Without a model: the paper's kernel
    (the reference scales of the dimensionless variables).  With a model: its kernel
    with the fixed couplings at their values (a closed form while D is quadratic in
    q^2; see double_zero for higher degrees).
    """
    q2 = sp.Symbol("q2", positive=True)
    if model is None:
        Dk = sp.expand(_paper_like_kernel(q2))
    else:
        Dk = sp.expand(model.kernel(q2).subs({c.symbol: c.value for c in model.fixed}, simultaneous=True))
    # double zero: D = 0 and dD/dq2 = 0
    sol = sp.solve([Dk, sp.diff(Dk, q2)], [p, q2], dict=True)
    ones = {v: 1 for v in Dk.free_symbols | {y}}
    sol = [s_ for s_ in sol if s_[q2].is_positive is not False and sp.N(s_[p].subs(ones)) > 0]
    if not sol:
        raise ModelError(getattr(model, "name", "paper"), "the kernel has a double zero at some p > 0, q > 0",
                         f"no solution for D = {Dk}")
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


def dimensionless_substitution(model: ShellModel) -> dict:
    """kappa_R = kappa k, Y_R = Y y, p_R = p_c(0) P, q = q_el x, kT = Tbar kappa/sqrt(gamma); fixed: values."""
    cl = classical()
    pc, qel = cl["p_c"], cl["q_el"]
    sub = {q: qel * x, kT: Tbar * kappa / sp.sqrt(Y * R0**2 / kappa)}
    for c in model.running:
        sub[renormalized_symbol(c)] = (pc if c.pressure else c.symbol) * state_symbol(c)
    for c in model.fixed:
        sub[c.symbol] = c.value  # fixed, in units of the bare kappa, Y, R0
    return sub


@lru_cache(maxsize=None)
def dimensionless(model: ShellModel) -> DimensionlessFlow:
    """The unrescaled flow in k, P, y, x and Tbar (and the model's parameters); nothing else may survive."""
    un = unrescaled(model)
    cl = classical()
    pc = cl["p_c"]
    Dscale = Y / R0**2
    sub = dimensionless_substitution(model)
    allowed = {c_ for c_ in map(state_symbol, model.running)} | {x, d, Tbar} | set(parameter_symbols(model))
    dexpr = sp.expand(sp.powsimp(sp.expand(un.D_R.subs(sub, simultaneous=True) / Dscale), force=True))
    out = {}
    for c in model.running:
        scale = pc if c.pressure else c.symbol
        e = un.flows[c.name].subs(sub, simultaneous=True).subs(DR, Dscale * d) / scale
        e = sp.expand(sp.powsimp(sp.expand(e), force=True))
        leftover = e.free_symbols - allowed
        if leftover:
            raise ModelError(model.name, "only Tbar (and the model's parameters) survive in the dimensionless flow",
                             f"d{c.state}/ds still depends on {sorted(map(str, leftover))}")
        out[c.state] = e
    if dexpr.free_symbols - (allowed - {d, Tbar}):
        raise ModelError(model.name, "d = D_R/(Y/R0^2) depends on the state, x and the parameters only",
                         f"d depends on {dexpr.free_symbols}")
    return DimensionlessFlow(out, dexpr, sub)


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
    """m = sqrt(1 + sum of squares of the terms of d, one per power of x).

    The terms are those whose difference is D_R (in units of Y/R0^2), so r = d/m in
    (-1, 1) measures how close D_R is to zero relative to the size of its terms; the
    floor 1 (the bare stiffness term Y/R0^2) makes r -> 0 also when all moduli
    collapse together (kappa_R, p_R, Y_R -> 0 at a finite scale, seen above p_c)."""
    # one term per power of x: a fixed coupling joins the running one it adds to (the
    # tension's 2 tension x^2 joins -2 P x^2), so r depends on D_R's coefficients only
    terms = [c * x**n for (n,), c in sp.Poly(sp.expand(dl.d), x).terms()]
    return sp.sqrt(1 + sum(t**2 for t in terms))


U_DZ = sp.Symbol("u_dz", positive=True)  # x^2 at the double zero (Newton form only)


class DoubleZeroU(sp.Function):
    """x*^2 where D_R has its double zero, by Newton's method (printed as a call of the
    generated kernel ``double_zero_u``; used when D is more than quadratic in q^2)."""

    kernel_name = "double_zero_u"


class NewtonStep(sp.Function):
    """One Newton step u -> u - g(u)/g'(u) (printed as a call of ``double_zero_newton_step``)."""

    kernel_name = "double_zero_newton_step"


NEWTON_STEPS = 12


def _u_coefficients(model: ShellModel, dl: DimensionlessFlow):
    """d = sum_j a_j u^j - 2 P u with u = x^2; returns [a_0, a_1, ...] (P removed)."""
    u = sp.Symbol("u_coef", positive=True)
    A = sp.expand(dl.d.subs(x, sp.sqrt(u)) + 2 * P * u)
    if A.has(P):
        raise ModelError(model.name, "the pressure enters D only as -p R0 q^2/2", f"D_R + 2 P x^2 = {A}")
    poly = sp.Poly(A, u)
    return [poly.coeff_monomial(u**j) for j in range(poly.degree() + 1)]


def double_zero_newton(model: ShellModel, dl: DimensionlessFlow, steps: int = NEWTON_STEPS):
    """(u* as a Newton iteration, P*(u) = A(u)/(2u), [a_j]) for a kernel of degree > 2 in u = x^2.

    P* = min_u A(u)/(2u) with A = d + 2 P u; the minimum solves g(u) = u A' - A =
    sum_j (j-1) a_j u^j = 0.  With a_0 > 0 and a_j >= 0 for j >= 2, g is convex and
    increasing on u > 0 and each u_j = (a_0/((j-1) a_j))^(1/j) lies right of the root,
    so Newton's method from min_j u_j decreases monotonically to it.
    """
    a = _u_coefficients(model, dl)
    tiny = sp.Float(1e-300)
    u0 = None
    for j in range(2, len(a)):
        if a[j] == 0:
            continue
        uj = (a[0] / ((j - 1) * sp.Max(a[j], tiny))) ** sp.Rational(1, j)
        u0 = uj if u0 is None else sp.Min(u0, uj)
    g = lambda u: sum(((j - 1) * a[j] * u**j for j in range(len(a))), sp.S.Zero)
    dg = lambda u: sum((j * (j - 1) * a[j] * u ** (j - 1) for j in range(2, len(a))), sp.S.Zero)
    step = U_DZ - g(U_DZ) / dg(U_DZ)  # a kernel of its own: nested, the iteration would grow 6^steps
    u = u0
    for _ in range(steps):
        u = NewtonStep(u, *step_args(model))
    Pstar = sum((a[j] * U_DZ**j for j in range(len(a))), sp.S.Zero) / (2 * U_DZ)
    return u, Pstar, a, step


def step_args(model):
    return (k, y) + parameter_symbols(model)


def check_newton(model: ShellModel, a, step, u, rtol: float = 1e-10) -> None:
    """The generated Newton iteration reaches the root of g (numpy.roots) at sample points:
    k in {1e-3 ... 10}, y in {1e-2 ... 10}, each parameter at its bounds and default."""
    import itertools
    import math

    import numpy as np

    args = step_args(model)
    f_step = sp.lambdify((U_DZ,) + args, step, "math")
    first = u
    while isinstance(first, NewtonStep):
        first = first.args[0]
    f_u0 = sp.lambdify(args, first, [{"Max": max, "Min": min}, "math"])
    f_a = sp.lambdify(args, a, "math")
    grids = [[1e-3, 0.1, 1.0, 10.0], [1e-2, 1.0, 10.0]]
    grids += [sorted({max(pp.lo, 0.0), pp.default, pp.hi}) for pp in model.parameters]
    for pt in itertools.product(*grids):
        coeffs = [(j - 1) * c for j, c in enumerate(f_a(*pt))]
        roots = [float(r.real) for r in np.roots(coeffs[::-1]) if abs(r.imag) < 1e-9 * abs(r) and r.real > 0]
        if len(roots) != 1:
            raise ModelError(model.name, "one positive double zero of D_R", f"at (k, y, params) = {pt}: {roots}")
        v = f_u0(*pt)
        for _ in range(NEWTON_STEPS):
            v = f_step(v, *pt)
        if not (math.isfinite(v) and abs(v - roots[0]) <= rtol * roots[0]):
            raise ModelError(model.name, f"Newton's method for the double zero converges in {NEWTON_STEPS} steps",
                             f"at (k, y, params) = {pt}: {v!r} vs the root {roots[0]!r}")


def newton_specs(model: ShellModel, dl: DimensionlessFlow):
    from .codegen import KernelSpec

    u, _, a, step = double_zero_newton(model, dl)
    args = step_args(model)
    check_newton(model, a, step, u)
    return [
        KernelSpec("double_zero_newton_step", (U_DZ,) + args, (("u", step),),
                   "One Newton step for the double zero of D_R in u = x^2.", "eq:pcb"),
        KernelSpec("double_zero_u", args, (("u", u),),
                   f"x*^2 at the double zero of D_R (Newton's method, {NEWTON_STEPS} steps from an upper bound).",
                   "eq:pcb"),
    ]


def kn_threshold(model: ShellModel) -> sp.Expr:
    """p_c,R / p_c(0): the pressure at which D_R has a double zero, in dimensionless variables.

    Running couplings at their renormalized values (kappa_R = kappa k, Y_R = Y y),
    fixed ones at their values (Kosmrlj-Nelson: 4 sqrt(kappa_R Y_R)/R0^2 for the paper).
    For kernels of degree > 2 in q^2 the result contains u_dz (see double_zero_newton).
    """
    if model.degree > 4:
        return double_zero_newton(model, dimensionless(model))[1]
    pc0 = classical()["p_c"]
    symbolic = tuple(c if c.runs else replace(c, value=c.symbol) for c in model.couplings)
    pcR = classical(model.with_(couplings=symbolic))["p_c"]
    sub = {kappa: kappa * k, Y: Y * y}
    sub.update({c.symbol: c.value for c in model.fixed})
    e = pcR.subs(sub, simultaneous=True) / pc0
    return sp.powsimp(sp.simplify(e), force=True)


def classical_pc_ratio(model: ShellModel) -> sp.Expr:
    """p_c/p_c(0) of the model at T = 0 (the double zero of its bare kernel), parameters free."""
    kn = kn_threshold(model)
    if model.degree > 4:
        return kn.subs({k: 1, y: 1}).xreplace({U_DZ: DoubleZeroU(1, 1, *parameter_symbols(model))})
    return sp.simplify(kn.subs({k: 1, y: 1}))


def kernel_specs(model: ShellModel):
    from .codegen import KernelSpec

    dl = dimensionless(model)
    params = parameter_symbols(model)
    xs = sp.exp(-s)
    m = regularization_scale(dl)
    Fk, FP, Fy = (collect_in_d(e) for e in (dl.k, dl.P, dl.y))
    # Regularized flow in arc length tau of the curve (s, k, P, y):
    # ds/dtau = 1/N, dX/dtau = F_X/N, N = sqrt(1 + |F|^2).  With r = d/m and
    # G_X = r^6 F_X (a polynomial in d over m^6) this is G_X / sqrt(r^12 + |G|^2):
    # finite at D_R = 0, which the curve crosses at finite k (see docs/numerics.md).
    reg = []
    for e in (dl.k, dl.P, dl.y):
        poly = sp.expand(e * d**6)
        if any(sp.fraction(sp.together(t))[1].has(d) for t in sp.Add.make_args(poly)):
            raise ModelError(model.name, "the flow is at most D_R^-6 singular (the regularized form is finite)",
                             "a term more singular than D_R^-6")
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
    # u_dz is stationary (envelope theorem): the slope of h holds it fixed
    slopes = [sum(sp.diff(mg, v) * dv for v, dv in zip(state, dstate)) for mg in margins]
    extra = []
    if model.degree > 4:
        uf = DoubleZeroU(sp.Max(k, sp.Float(1e-300)), y, *params)
        margins = tuple(mg.xreplace({U_DZ: uf}) for mg in margins)
        slopes = [sl.xreplace({U_DZ: uf}) for sl in slopes]
        extra.extend(newton_specs(model, dl))
    specs = [
        KernelSpec(
            "reduced_kernel",
            (k, P, y, x) + params,
            (("d", dl.d),),
            "d = D_R / (Y/R0^2) = k x^4 - 2 P x^2 + y (Eq. eq:DRq, dimensionless).",
            "eq:DRq",
        ),
        KernelSpec(
            "flow_rhs",
            (k, P, y, x, Tbar) + params,
            (("dk_ds", Fk.subs(dsub)), ("dP_ds", FP.subs(dsub)), ("dy_ds", Fy.subs(dsub))),
            "Dimensionless unrescaled flow (Eq. BetaFunctionsR): d/ds of k = kappa_R/kappa,\n"
            "P = p_R/p_c, y = Y_R/Y at x = q/q_el, s = -ln x; depends on Tbar only.",
            "BetaFunctionsR",
        ),
        KernelSpec(
            "regularized_rhs",
            (s, k, P, y, Tbar) + params,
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
            state + params,
            (("r", margins[0]), ("h", margins[1]), ("kk", margins[2]), ("mag", X(sp.sqrt(m**2 - 1)))),
            "Buckling margins: r = d/m (D_R criterion), h = sqrt(k y) - P (Kosmrlj-Nelson),\n"
            "k (kappa_R = 0).  Each is positive while its criterion is not met.  mag is the\n"
            "size of the terms of d (m without its floor), which shrinks when the moduli collapse.",
            "eq:bc0",
        ),
        KernelSpec(
            "margin_slopes",
            state + tuple(dstate) + params,
            (("dr", slopes[0]), ("dh", slopes[1]), ("dkk", slopes[2])),
            "Rates of change of the margins along a tangent (ds, dk, dP, dy).",
            "eq:bc0",
        ),
        KernelSpec(
            "dd_ds",
            (k, P, y, x, Tbar) + params,
            (("dd_ds", dd_ds),),
            "d/ds of d = D_R/(Y/R0^2) along the flow; q dD_R/dq = -(Y/R0^2) dd/ds (Eq. eq:bc0).",
            "eq:bc0",
        ),
    ]
    return _code_parameters(model, extra + specs)


def _code_parameters(model: ShellModel, specs):
    """Parameters appear as param_<name> in the compiled module (no clash with the integrator's locals)."""
    from .codegen import KernelSpec

    rename = {pp.symbol: sp.Symbol("param_" + pp.name, real=True) for pp in model.parameters}
    if not rename:
        return specs
    return [KernelSpec(sp_.name, tuple(rename.get(a, a) for a in sp_.args),
                       tuple((n, e.xreplace(rename)) for n, e in sp_.outputs), sp_.doc, sp_.equation, sp_.cse)
            for sp_ in specs]


def model_info_specs(model: ShellModel):
    """Plain-Python formulas of a model for the solver side (generated/models/<slug>/model.py)."""
    from .codegen import KernelSpec

    params = parameter_symbols(model)
    dl = dimensionless(model)
    kn = kn_threshold(model)
    tiny = sp.Float(1e-300)
    specs = []
    if model.degree > 4:
        specs.extend(newton_specs(model, dl))
        uf = DoubleZeroU(sp.Max(k, tiny), y, *params)
        kn_safe = kn.subs(k, sp.Max(k, tiny)).xreplace({U_DZ: uf})
        x_star = sp.sqrt(DoubleZeroU(1, 1, *params))
        pc_cl = kn.subs({k: 1, y: 1}).xreplace({U_DZ: DoubleZeroU(1, 1, *params)})
    else:
        kn_safe = kn.subs(k, sp.Max(k, tiny))
        x_star = sp.simplify(classical(model)["q_el"] / Q_EL)
        pc_cl = classical_pc_ratio(model)
    kn_guarded = sp.Piecewise((kn_safe, k > 0), (0, True))
    specs += [
        KernelSpec("classical_pc_ratio", params, (("pc_ratio", pc_cl),),
                   "p_c/p_c(0) at T = 0: the smallest p at which the bare D(q) has a double zero.", "eq:pcb",
                   cse=False),
        KernelSpec("classical_q_ratio", params, (("q_ratio", x_star),),
                   "q/q_el at the classical double zero (q_el = (Y/(kappa R0^2))^(1/4)).", "eq:lel", cse=False),
        KernelSpec("kn_pressure", (k, y) + params, (("P_kn", kn_guarded),),
                   "p_c,R/p_c(0): double zero of D_R with kappa_R = kappa k, Y_R = Y y (Kosmrlj-Nelson type).",
                   "bcT3"),
        KernelSpec("kn_ratio", (k, P, y) + params, (("ratio", P / kn_guarded),),
                   "p_R/p_c,R (the argument of f_p in the combined criterion, Eq. bcT3).", "bcT3"),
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
