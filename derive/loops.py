"""One-loop diagrams by Wick contraction of the model's vertices.

Conventions (paper, Appendix A): F_int/A = sum over ordered leg momenta of a
vertex times fields; <f(a) f(b)>_0 = G(a) delta_{a+b,0}, G = kT/(A D); the
cumulant expansion F' = F0 + <F_int> - <F_int^2>_c/(2 kT) + ...

Two-point function.  Writing F' contains sum_q f(q) f(-q) X(q), the kernel is
renormalized by  delta D(q) = X(q) + X(-q)  with

* first order (diagram c): every contraction of two legs of the quartic vertex,
  the internal line carrying k + q/2;
* second order (diagrams d-g): two cubic vertices, one external leg each, two
  internal lines carrying k - q/2 and k + q/2.

Momentum shell (the paper's prescription): |k| = Lambda, thickness Lambda ds,
so int d^2k/(2 pi)^2 g(k) = (Lambda^2 ds / 2 pi) <g>_theta.

Every contraction is enumerated by the code; nothing is transcribed.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .model import Excluded, Lam, ShellModel, kT
from .series import Ser

c_, s_ = sp.symbols("c s", real=True)  # cos and sin of the angle between k and q
D0 = sp.Symbol("D", positive=True)  # the kernel on the shell, D(Lambda)
u1, u2 = sp.symbols("u1 u2", real=True)  # an external slow momentum (vertex functions)

ORDER = 4  # expansion order in q of the paper's model (a model's own: model.order)


def routing_momenta(model: ShellModel):
    """(line of diagram c, the two lines leaving a vertex with external momentum q).

    As (alpha, beta) for alpha k + beta q.  Symmetric: k + q/2; k - q/2 and -k - q/2.
    Asymmetric: k; k and -k - q.  The momentum shell |k| = Lambda is not invariant
    under k -> k + q/2, so the two give different q^2, q^4 coefficients.
    """
    if model.routing == "symmetric":
        return (1, sp.Rational(1, 2)), (1, -sp.Rational(1, 2)), (-1, -sp.Rational(1, 2))
    if model.routing == "asymmetric":
        return (1, 0), (1, 0), (-1, -1)
    raise ValueError(f"routing = {model.routing!r}: must be 'symmetric' or 'asymmetric'")


def _vec(alpha, beta, order=ORDER, ext=None):
    """Momentum alpha*k + beta*q (+ ext, a constant slow vector) as a Ser 2-vector."""
    x = [alpha * Lam * c_, beta]
    y = [alpha * Lam * s_]
    if ext is not None:
        x[0] = x[0] + ext[0]
        y[0] = y[0] + ext[1]
    return (Ser.from_coeffs(x, order), Ser.from_coeffs(y, order))


def propagator(model: ShellModel, mom, order=ORDER) -> Ser:
    """D(mom)^-1 as a series; the shell value D(Lambda) is kept as the symbol D."""
    v2 = mom[0] * mom[0] + mom[1] * mom[1]
    v2 = Ser(tuple(sp.expand(a.subs(s_**2, 1 - c_**2)) for a in v2.c), order)
    Dser = v2.compose(model.kernel, Lam**2, f0_symbol=D0)
    return Dser.inverse()


def angular_mean(expr) -> sp.Expr:
    """<expr>_theta for a polynomial in c = cos(theta), s = sin(theta)."""
    expr = sp.expand(expr)
    if expr == 0:
        return sp.S.Zero
    poly = sp.Poly(expr, c_, s_)
    out = sp.S.Zero
    for (m, n), coeff in poly.terms():
        if m % 2 or n % 2:
            continue
        # <c^m s^n> = (m-1)!! (n-1)!! / (m+n)!!
        out += coeff * sp.factorial2(m - 1) * sp.factorial2(n - 1) / sp.factorial2(m + n)
    return sp.expand(out)


def shell(series: Ser) -> list[sp.Expr]:
    """Coefficients of q^n of int_shell d^2k/(2pi)^2 (.), per unit ds."""
    return [sp.expand(Lam**2 / (2 * sp.pi) * angular_mean(a)) for a in series.c]


@dataclass(frozen=True)
class Contraction:
    """One Wick contraction: which legs are external and how the internal legs pair."""

    diagram: str
    external: tuple
    pairing: tuple
    excluded: bool


def _first_order_terms(model: ShellModel, order=ORDER):
    """<V4> with two legs contracted: X(q) contributions (diagram c)."""
    terms, record = [], []
    legs = range(4)
    for i, j in itertools.combinations(legs, 2):
        m, n = [leg for leg in legs if leg not in (i, j)]
        mom = [None] * 4
        line = routing_momenta(model)[0]  # the line carries k + q/2 (symmetric)
        mom[i] = line
        mom[j] = (-line[0], -line[1])
        mom[m] = (0, 1)
        mom[n] = (0, -1)
        vecs = [_vec(a, b, order) for a, b in mom]
        try:
            v = model.quartic(*vecs, freeze=model.freeze_internal_projector)
        except Excluded:
            record.append(Contraction("c", (m, n), ((i, j),), True))
            continue
        record.append(Contraction("c", (m, n), ((i, j),), False))
        terms.append(v * propagator(model, vecs[i], order) * kT)
    return terms, record


def _second_order_terms(model: ShellModel, order=ORDER):
    """-(1/2kT) <V3 V3>_c with one external leg per vertex (diagrams d-g)."""
    terms, record = [], []
    _, kplus, kminus = routing_momenta(model)  # -q/2 + k, -q/2 - k (symmetric)
    for a in range(3):
        for b in range(3):
            ia = [leg for leg in range(3) if leg != a]
            ib = [leg for leg in range(3) if leg != b]
            for perm in itertools.permutations(ib):
                momA = [None] * 3
                momB = [None] * 3
                momA[a] = (0, 1)
                momB[b] = (0, -1)
                momA[ia[0]], momA[ia[1]] = kplus, kminus
                momB[perm[0]] = (-kplus[0], -kplus[1])
                momB[perm[1]] = (-kminus[0], -kminus[1])
                vA = [_vec(x, y, order) for x, y in momA]
                vB = [_vec(x, y, order) for x, y in momB]
                pairing = ((ia[0], perm[0]), (ia[1], perm[1]))
                try:
                    va = model.cubic(*vA, freeze=model.freeze_internal_projector)
                    vb = model.cubic(*vB, freeze=model.freeze_internal_projector)
                except Excluded:
                    record.append(Contraction("d-g", (a, b), pairing, True))
                    continue
                record.append(Contraction("d-g", (a, b), pairing, False))
                GG = propagator(model, vA[ia[0]], order) * propagator(model, vA[ia[1]], order)
                terms.append(va * vb * GG * (-kT / 2))
    return terms, record


def _sum(terms, order=ORDER) -> Ser:
    out = Ser.const(0, order)
    for t in terms:
        out = out + t
    return out


@dataclass(frozen=True)
class SelfEnergy:
    """delta D(q) per unit ds = sum_n coeffs[n] q^n, by diagram class."""

    c: tuple  # diagram (c)
    dg: tuple  # diagrams (d)-(g)
    contractions: tuple

    @property
    def total(self) -> tuple:
        return tuple(sp.expand(a + b) for a, b in zip(self.c, self.dg))


@lru_cache(maxsize=None)
def self_energy(model: ShellModel, order: int | None = None) -> SelfEnergy:
    """One-loop two-point function: coefficients of q^0..q^order of delta D(q)/ds.

    The order defaults to the kernel's degree in q (model.order)."""
    order = model.order if order is None else order
    t1, r1 = _first_order_terms(model, order)
    t2, r2 = _second_order_terms(model, order)
    X1, X2 = _sum(t1, order), _sum(t2, order)
    d1 = X1 + X1.flip()
    d2 = X2 + X2.flip()
    return SelfEnergy(tuple(shell(d1)), tuple(shell(d2)), tuple(r1 + r2))


def integrand_c(model: ShellModel, order: int = ORDER) -> Ser:
    """X(q) of diagram (c) before the shell integral (for comparison with Eq. diagconc)."""
    return _sum(_first_order_terms(model, order)[0], order)


def integrand_dg(model: ShellModel, order: int = ORDER) -> Ser:
    """X(q) of diagrams (d)-(g) before the shell integral (Eq. diagcond-g)."""
    return _sum(_second_order_terms(model, order)[0], order)


# ----------------------------------------------------------------------------------
# Vertex corrections in the channels of Eqs. (diagconh) and (diagconi): the
# external legs of a quartic vertex sit in one bracket, the external leg of the
# cubic vertex is its undifferentiated leg.  These are the channels that keep the
# vertex form; the code enumerates every contraction inside them.
# ----------------------------------------------------------------------------------


def _vertex_ratio(total, bare):
    ratio = sp.cancel(sp.expand(total) / sp.expand(bare))
    num, den = sp.fraction(ratio)
    if den.has(c_, s_):
        raise ValueError("vertex correction not of the bare vertex form")
    return sp.expand(Lam**2 / (2 * sp.pi) * angular_mean(num) / den)


@lru_cache(maxsize=None)
def cubic_vertex_correction(model: ShellModel) -> sp.Expr:
    """delta(Y/2R0)/(Y/2R0) per unit ds from -(1/2kT) * 2 <V3 V4>_c, at q -> 0.

    Channel of Eq. (diagconh): the cubic vertex's undifferentiated leg (momentum q)
    is external, the quartic vertex's external legs (u, -q-u) form one bracket.
    """
    order = 1  # q enters the projector through its direction only
    _, kplus, kminus = routing_momenta(model)
    total = sp.S.Zero
    for ext_bracket in ((0, 1), (2, 3)):
        internal = [leg for leg in range(4) if leg not in ext_bracket]
        for perm in itertools.permutations(internal):
            vA = [_vec(0, 1, order), _vec(*kplus, order), _vec(*kminus, order)]
            vB = [None] * 4
            vB[ext_bracket[0]] = _vec(0, 0, order, ext=(u1, u2))
            vB[ext_bracket[1]] = _vec(0, -1, order, ext=(-u1, -u2))
            vB[perm[0]] = _vec(-kplus[0], -kplus[1], order)
            vB[perm[1]] = _vec(-kminus[0], -kminus[1], order)
            va = model.cubic(*vA, freeze=model.freeze_internal_projector)
            vb = model.quartic(*vB, freeze=model.freeze_internal_projector)
            GG = propagator(model, vA[1], order) * propagator(model, vA[2], order)
            total += (va * vb * GG * (-kT / 2) * 2).c[0]
    bare = model.cubic(_vec(0, 1, order), _vec(0, 0, order, ext=(u1, u2)), _vec(0, -1, order, ext=(-u1, -u2))).c[0]
    return _vertex_ratio(total, bare)


@lru_cache(maxsize=None)
def quartic_vertex_correction(model: ShellModel) -> sp.Expr:
    """delta(Y/8)/(Y/8) per unit ds from -(1/2kT) <V4 V4>_c, at q -> 0.

    Channel of Eq. (diagconi): each quartic vertex has its two external legs in one
    bracket ((u, q-u) and (v, -q-v)); the other brackets form the loop.
    """
    order = 1
    _, kplus, kminus = routing_momenta(model)
    v1, v2 = sp.symbols("v1 v2", real=True)
    total = sp.S.Zero
    for extA in ((0, 1), (2, 3)):
        intA = [leg for leg in range(4) if leg not in extA]
        for extB in ((0, 1), (2, 3)):
            intB = [leg for leg in range(4) if leg not in extB]
            for perm in itertools.permutations(intB):
                vA = [None] * 4
                vB = [None] * 4
                vA[extA[0]] = _vec(0, 0, order, ext=(u1, u2))
                vA[extA[1]] = _vec(0, 1, order, ext=(-u1, -u2))
                vA[intA[0]] = _vec(*kplus, order)
                vA[intA[1]] = _vec(*kminus, order)
                vB[extB[0]] = _vec(0, 0, order, ext=(v1, v2))
                vB[extB[1]] = _vec(0, -1, order, ext=(-v1, -v2))
                vB[perm[0]] = _vec(-kplus[0], -kplus[1], order)
                vB[perm[1]] = _vec(-kminus[0], -kminus[1], order)
                va = model.quartic(*vA, freeze=model.freeze_internal_projector)
                vb = model.quartic(*vB, freeze=model.freeze_internal_projector)
                GG = propagator(model, vA[intA[0]], order) * propagator(model, vA[intA[1]], order)
                total += (va * vb * GG * (-kT / 2)).c[0]
    bare = model.quartic(
        _vec(0, 0, order, ext=(u1, u2)),
        _vec(0, 1, order, ext=(-u1, -u2)),
        _vec(0, 0, order, ext=(v1, v2)),
        _vec(0, -1, order, ext=(-v1, -v2)),
    ).c[0]
    return _vertex_ratio(total, bare)
