"""The model as data: declared couplings, vertices, rescaling, momentum-shell prescription.

The shipped model is the shallow-shell effective enthalpy of Baumgarten and
Kierfeld, PRE 97, 052801 (2018), Eqs. (eq:F0) and (eq:Fint):

    F0/A   = sum_q (1/2) D(q) f(q) f(-q),  D(q) = kappa q^4 - p R0 q^2/2 + Y/R0^2
    Fint/A = sum (Y/8)[q1 P^T(q) q2][q3 P^T(q) q4] f1 f2 f3 f4      (q = q1+q2)
           + sum (Y/2R0)[q2 P^T(q1) q3] f1 f2 f3                     (q1+q2+q3 = 0)

with P^T(q) = 1 - q q^T/q^2 and the q != 0 restriction on the projector argument.

A model declares its couplings (:class:`Coupling`): each contributes ``term * q^degree``
to the kernel D(q), has a dimension, and either runs (a state variable of the flow) or
stays fixed (a constant, set by a dimensionless :class:`Parameter`).  The kernel is the
sum of the terms: any polynomial in q^2.  The vertices are callables.  derive/rg.py
derives everything else from this declaration; derive/models/ holds the built-in ones.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Callable

import sympy as sp

from .series import Ser

# Physical symbols (all positive except the pressure, which may be tensile).
kappa, Y, R0, kT, Lam = sp.symbols("kappa Y R0 kT Lambda", positive=True)
p = sp.Symbol("p", real=True)
zeta_f = sp.Symbol("zeta_f", real=True)
k_sub = sp.Symbol("k_sub", nonnegative=True)  # substrate (Winkler) stiffness, a model change

# Dimensions: (energy, length) exponents of each symbol.
DIMENSIONS = {
    kappa: (1, 0),
    Y: (1, -2),
    R0: (0, 1),
    kT: (1, 0),
    Lam: (0, -1),
    p: (1, -3),
    k_sub: (1, -4),
}

# Reference scales of the dimensionless variables (the paper's: Eqs. eq:pcb, eq:lel).
GAMMA = Y * R0**2 / kappa
Q_EL = (Y / (kappa * R0**2)) ** sp.Rational(1, 4)
P_C0 = 4 * sp.sqrt(kappa * Y) / R0**2


class ModelError(ValueError):
    """A model declaration or an identity of its derivation fails (the model is not written)."""

    def __init__(self, model: str, identity: str, detail: str):
        self.model, self.identity, self.detail = model, identity, detail
        super().__init__(f"model {model!r}: identity '{identity}' fails: {detail}")


# cos and sin of the angle between the loop momentum and q (see loops.py)
_C, _S = sp.symbols("c s", real=True)
_C2, _S2 = _C**2, _S**2


class Excluded(Exception):
    """A contraction that puts a vanishing momentum into a projector (q != 0 rule)."""


Vec = tuple  # a 2-vector of Ser


def dot(a: Vec, b: Vec) -> Ser:
    return a[0] * b[0] + a[1] * b[1]


def bracket(a: Vec, v: Vec, b: Vec, freeze: bool = False) -> Ser:
    """[a_i P^T_ij(v) b_j] = a.b - (a.v)(v.b)/(v.v) as a truncated series.

    A projector argument proportional to eps^m (an external momentum) is divided
    by eps^m first: P^T depends only on the direction.  An identically vanishing
    argument is excluded (the q != 0 restriction of Eq. eq:Fint).  With ``freeze``
    an internal projector argument k + beta q is replaced by its q = 0 form k.
    """
    m = min(v[0].valuation(), v[1].valuation())
    if m > v[0].order:
        raise Excluded
    w = (v[0].shift_down(m), v[1].shift_down(m))
    if freeze and m == 0:
        w = tuple(Ser.const(x.c[0], x.order) for x in w)
    ww = dot(w, w)
    ww = Ser(tuple(sp.expand(sp.expand(a).subs(_S2, 1 - _C2)) for a in ww.c), ww.order)
    return dot(a, b) - dot(a, w) * dot(w, b) * ww.inverse()


@dataclass(frozen=True)
class Term:
    """A vertex term for the rescaling analysis: coupling, q-degree, f-degree."""

    coupling: sp.Expr  # e.g. Y/R0 for the cubic vertex
    q_degree: int
    f_degree: int


@dataclass(frozen=True)
class Parameter:
    """A dimensionless number that sets a fixed coupling (a knob of the model)."""

    name: str
    default: float
    lo: float
    hi: float
    doc: str = ""

    @property
    def symbol(self) -> sp.Symbol:
        return sp.Symbol(self.name, real=True)


@dataclass(frozen=True)
class Coupling:
    """One coupling of the kernel: D(q) contains ``term * q**degree``.

    ``runs``: renormalized by the fluctuations (its dimensionless form ``state`` is a
    variable of the flow, in units of its bare value, or of the classical p_c(0) for
    the pressure) or fixed (``value`` gives it in terms of kappa, Y, R0 and the
    model's parameters, or a number).
    """

    name: str
    symbol: sp.Symbol
    degree: int
    term: sp.Expr
    dimension: tuple[int, int]
    runs: bool
    state: str = ""
    value: sp.Expr | None = None
    pressure: bool = False
    doc: str = ""


@dataclass(frozen=True)
class ShellModel:
    """Everything the one-loop derivation needs to know about the model."""

    name: str
    couplings: tuple[Coupling, ...]
    cubic: Callable[..., Ser] | None  # V3(q1, q2, q3) -> Ser (freeze flag as kw)
    quartic: Callable[..., Ser] | None  # V4(q1, q2, q3, q4) -> Ser
    vertex_terms: tuple[Term, ...]
    routing: str = "symmetric"  # "symmetric": lines k +- q/2; "asymmetric": lines k, k+q
    freeze_internal_projector: bool = False
    parameters: tuple[Parameter, ...] = ()
    vertex_coupling: str = "Y"  # the coupling the 3- and 4-point vertices renormalize
    doc: str = ""

    def with_(self, **kw) -> "ShellModel":
        return replace(self, **kw)

    # --- views of the declaration -------------------------------------------------
    def kernel(self, q2):
        """D as a function of |q|^2: the sum of the declared terms."""
        return sum((c.term * q2 ** (c.degree // 2) for c in self.couplings), sp.S.Zero)

    @property
    def degree(self) -> int:
        return max(c.degree for c in self.couplings)

    @property
    def order(self) -> int:
        """Order of the small-q expansion: the highest power of q that a running coupling absorbs.

        The q^n coefficient of a truncated series needs only inputs up to q^n, and the
        kernel enters the propagators through its exact Taylor expansion about Lambda^2,
        so a fixed coupling of higher degree (kappa_6 q^6) is kept exactly at this order;
        a running one raises the order with it."""
        return max(c.degree for c in self.couplings if c.runs)

    @property
    def running(self) -> tuple[Coupling, ...]:
        return tuple(c for c in self.couplings if c.runs)

    @property
    def fixed(self) -> tuple[Coupling, ...]:
        return tuple(c for c in self.couplings if not c.runs)

    def coupling(self, name: str) -> Coupling:
        for c in self.couplings:
            if c.name == name:
                return c
        raise ModelError(self.name, "declared couplings", f"no coupling named {name!r}")

    @property
    def pressure(self) -> Coupling:
        return next(c for c in self.couplings if c.pressure)

    def validate(self) -> None:
        """Declaration checks: even degrees, one running coupling per degree, dimensions."""
        seen = {}
        for c in self.couplings:
            if c.degree % 2 or c.degree < 0:
                raise ModelError(self.name, "kernel is a polynomial in q^2", f"{c.name} has q-degree {c.degree}")
            if c.runs:
                if c.degree in seen:
                    raise ModelError(self.name, "one running coupling per power of q",
                                     f"{seen[c.degree]} and {c.name} both run at q^{c.degree}")
                seen[c.degree] = c.name
                if not c.state:
                    raise ModelError(self.name, "running couplings name a state variable", c.name)
            elif c.value is None:
                raise ModelError(self.name, "fixed couplings give a value", c.name)
            dims = dict(DIMENSIONS)
            dims[c.symbol] = c.dimension
            got = dimension_of(c.term, dims)
            if got != (1, c.degree - 4):
                raise ModelError(self.name, "dimension of each kernel term is [D] q^-degree",
                                 f"{c.name}: term {c.term} has (E, L) = {got}, need {(1, c.degree - 4)}")
        if [c.state for c in self.running] != ["k", "P", "y"]:
            raise ModelError(self.name, "state layout (k, P, y)",
                             f"running couplings {[c.name for c in self.running]}: the compiled integrator "
                             "takes kappa, p, Y as its running state (a running extra coupling is not supported)")
        if sum(c.pressure for c in self.couplings) != 1:
            raise ModelError(self.name, "one pressure coupling", "mark exactly one coupling pressure=True")
        if self.routing not in ("symmetric", "asymmetric"):
            raise ModelError(self.name, "routing", f"routing = {self.routing!r}: 'symmetric' or 'asymmetric'")
        names = {pp.name for pp in self.parameters}
        reserved = {"k", "P", "y", "x", "s", "d", "Tbar", "u_dz", "math", "q", "kappa", "Y", "R0", "p"}
        for n in names:
            if not n.isidentifier() or n in reserved:
                raise ModelError(self.name, "parameter names are identifiers not used by the flow",
                                 f"{n!r} (reserved: {', '.join(sorted(reserved))})")
        used = set().union(*[{str(s) for s in sp.sympify(c.value).free_symbols} for c in self.fixed]) if self.fixed else set()
        if used - names - {"kappa", "Y", "R0"}:
            raise ModelError(self.name, "fixed values use declared parameters", f"unknown {used - names}")


def dimension_of(expr, dims=DIMENSIONS):
    """(energy, length) exponents of a monomial-like expression, or None if not homogeneous."""
    E, L = sp.symbols("E_dim L_dim", positive=True)
    scale = {s: s * E**a * L**b for s, (a, b) in dims.items()}
    ratio = sp.powsimp(sp.expand_power_base(sp.cancel(sp.sympify(expr).subs(scale, simultaneous=True) / expr),
                                            force=True), force=True)
    if ratio.free_symbols - {E, L}:
        return None
    ea = sp.simplify(sp.diff(sp.log(ratio), E) * E)
    la = sp.simplify(sp.diff(sp.log(ratio), L) * L)
    if not (ea.is_number and la.is_number):
        return None
    return (int(ea), int(la))


# ----------------------------------------------------------------------------------
# The paper's couplings and vertices (the building blocks of the built-in models)
# ----------------------------------------------------------------------------------


def paper_couplings() -> tuple[Coupling, ...]:
    return (
        Coupling("kappa", kappa, 4, kappa, (1, 0), True, state="k", doc="bending rigidity"),
        Coupling("p", p, 2, -p * R0 / 2, (1, -3), True, state="P", pressure=True, doc="pressure"),
        Coupling("Y", Y, 0, Y / R0**2, (1, -2), True, state="y", doc="2D Young modulus"),
    )


@lru_cache(maxsize=None)
def paper_vertices(cubic_factor=1):
    """V3 = (Y/2R0)[q2 P^T(q1) q3], V4 = (Y/8)[q1 P^T(q) q2][q3 P^T(q) q4] (Eq. eq:Fint).

    Cached: the same callables for the same factor, so that equal models hash equal and
    the derivation's caches (keyed on the model) are shared between calls."""

    def V3(q1, q2, q3, freeze=False):
        return bracket(q2, q1, q3, freeze) * (cubic_factor * Y / (2 * R0))

    def V4(q1, q2, q3, q4, freeze=False):
        Q = (q1[0] + q2[0], q1[1] + q2[1])
        return bracket(q1, Q, q2, freeze) * bracket(q3, Q, q4, freeze) * (Y / 8)

    return V3, V4


PAPER_VERTEX_TERMS = (Term(Y / R0, 2, 3), Term(Y, 4, 4))


def paper_model(substrate=0, freeze_internal_projector: bool = False, routing: str = "symmetric") -> ShellModel:
    """The shallow-shell model of the paper (Eqs. eq:F0, eq:Fint).

    ``substrate``: a substrate (Winkler) stiffness k_sub = K Y/R0^2 added to D(q), a
    constant that fluctuations do not renormalize (K = ``substrate``, a number baked
    into the kernels; the built-in model ``substrate`` makes K a parameter).
    ``freeze_internal_projector``: replace P^T(k +- q/2) on internal lines by P^T(k).
    ``routing``: "symmetric" (internal lines k +- q/2) or "asymmetric" (k and k + q).
    """
    K = sp.nsimplify(substrate)
    couplings = paper_couplings()
    if K:
        couplings += (Coupling("k_sub", k_sub, 0, k_sub, (1, -4), False, value=K * Y / R0**2,
                               doc="substrate stiffness"),)
    V3, V4 = paper_vertices()
    name = "paper" + (f"+substrate(K={K})" if K else "") + ("+frozenP" if freeze_internal_projector else "")
    name += "+asymmetric" if routing == "asymmetric" else ""
    return ShellModel(
        name=name,
        couplings=couplings,
        cubic=V3,
        quartic=V4,
        vertex_terms=PAPER_VERTEX_TERMS,
        routing=routing,
        freeze_internal_projector=freeze_internal_projector,
    )
