"""Beta functions, rescaling, the unrescaled flow and its dimensionless form (derive/rg.py prints them).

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
from .model import R0, Lam, ModelError, ShellModel, Y, kappa, kT, p, zeta_f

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


def state_unit(c, pc):
    """The unit of a running coupling's state: p_c(0) for the pressure, the declared unit of an extra coupling,
    else its bare value (k = kappa_R/kappa, y = Y_R/Y)."""
    if c.pressure:
        return pc
    return c.unit if c.unit is not None else c.symbol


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
        sub[renormalized_symbol(c)] = state_unit(c, pc) * state_symbol(c)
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
        scale = state_unit(c, pc)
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
