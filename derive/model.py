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

from .errors import InputError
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


class ModelError(InputError):
    """A model declaration or an identity of its derivation fails (the model is not written).

    An InputError (exit 2 from ``python -m derive``) when the model is the user's; the
    command line turns it into an internal error for a built-in model (a bug in derive/)."""

    def __init__(self, model: str, identity: str, detail: str):
        self.model, self.identity, self.detail = model, identity, detail
        super().__init__(f"model {model!r} refused: identity '{identity}' fails: {detail}")


class ModelFileError(InputError):
    """A model file that does not exist, does not parse, raises, or defines no ShellModel."""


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
    model's parameters, or a number).  ``surface``: how it enters the energy of the closed
    shell ("shell" for the paper's kappa, Y, p; a density in derive/surface.py's primitives;
    None: the closed-surface solvers refuse the model by this coupling's name).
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
    surface: sp.Expr | str | None = None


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
        """Declaration checks, each naming the field, its value and what is allowed: the types of the
        fields, the routing, the parameters (finite, default inside the range), even degrees, one running
        coupling per degree, the dimension of every term and of every fixed value, the symbols a fixed
        value may use (kappa, Y, R0 and the declared parameters), the state layout."""
        _validate(self)


_ROUTINGS = {"symmetric": "internal lines k +- q/2, the paper's", "asymmetric": "internal lines k and k + q"}
_RESERVED = ("k", "P", "y", "x", "s", "d", "Tbar", "u_dz", "math", "q", "kappa", "Y", "R0", "p")


def _close(word, options) -> str:
    """' (did you mean 'x'?)' for the closest of ``options`` to ``word``, else ''."""
    import difflib

    options = [str(o) for o in options]
    low = {o.lower(): o for o in options}
    hit = difflib.get_close_matches(str(word).lower(), list(low), n=1, cutoff=0.6)
    return f" (did you mean {low[hit[0]]!r}?)" if hit else ""


def _is_number(v) -> bool:
    import math

    if isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _factor_text(de: int, dl: int) -> str:
    """An example factor of dimension (E, L) = (de, dl) in kappa [E] and R0 [L]."""
    parts = ([f"kappa**{de}" if de != 1 else "kappa"] if de else []) + ([f"R0**{dl}" if dl != 1 else "R0"] if dl else [])
    return "*".join(parts) or "1"


def _validate(m: "ShellModel") -> None:
    """Refuse (ModelError: the identity and the field) a model derive cannot derive: its fields, its
    parameters, then its couplings (degrees, dimensions, fixed values)."""
    name = m.name if isinstance(m.name, str) else repr(m.name)

    def refuse(identity, detail):
        raise ModelError(name, identity, detail)

    _validate_fields(m, refuse)
    _validate_parameters(m, refuse)
    _validate_couplings(m, refuse)


def _validate_fields(m: "ShellModel", refuse) -> None:
    """Name, routing, vertices, vertex terms and the couplings' own fields."""
    if not isinstance(m.name, str) or not m.name.strip():
        refuse("the model has a name", f"name = {m.name!r}: must be a non-empty string")
    if not isinstance(m.routing, str) or m.routing not in _ROUTINGS:
        refuse("routing", f"routing = {m.routing!r}: must be "
               + " or ".join(f"{r!r} ({w})" for r, w in _ROUTINGS.items()) + _close(m.routing, _ROUTINGS))
    if not isinstance(m.freeze_internal_projector, bool):
        refuse("freeze_internal_projector", f"freeze_internal_projector = {m.freeze_internal_projector!r}: "
               "must be True or False")
    for field_, what in (("cubic", "V3(q1, q2, q3, freeze=False)"), ("quartic", "V4(q1, q2, q3, q4, freeze=False)")):
        if not callable(getattr(m, field_)):
            refuse("the vertices are callables", f"{field_} = {getattr(m, field_)!r}: must be a function "
                   f"{what} returning a truncated series (e.g. derive.model.paper_vertices())")
    vt = m.vertex_terms
    if (not isinstance(vt, tuple) or not vt or not all(isinstance(t, Term) for t in vt)
            or not all(isinstance(n, int) and not isinstance(n, bool) for t in vt for n in (t.q_degree, t.f_degree))):
        refuse("vertex_terms lists the rescaling data of the vertices",
               f"vertex_terms = {vt!r}: must be a non-empty tuple (not a list: the model is hashed) of "
               "derive.model.Term (coupling, q-degree, "
               "f-degree) for the 3- and 4-point vertices, e.g. derive.model.PAPER_VERTEX_TERMS")
    cs = m.couplings
    if not isinstance(cs, tuple) or not cs or not all(isinstance(c, Coupling) for c in cs):
        refuse("couplings", f"couplings = {cs!r}: must be a non-empty tuple (not a list: the model is hashed) of "
               "derive.model.Coupling "
               "(e.g. derive.model.paper_couplings() + (...,))")
    cnames = [c.name for c in cs]
    if m.vertex_coupling not in cnames:
        refuse("vertex_coupling names a declared coupling",
               f"vertex_coupling = {m.vertex_coupling!r}: declared couplings are {', '.join(map(repr, cnames))}"
               + _close(m.vertex_coupling, cnames))
    for c in cs:
        if not isinstance(c.name, str) or not c.name.isidentifier():
            refuse("coupling names are identifiers", f"coupling name {c.name!r}")
        if not isinstance(c.symbol, sp.Symbol):
            refuse("each coupling has a SymPy symbol", f"coupling {c.name!r}: symbol = {c.symbol!r}")
        if isinstance(c.degree, bool) or not isinstance(c.degree, int):
            refuse("kernel is a polynomial in q^2", f"coupling {c.name!r}: degree = {c.degree!r} must be an integer")
        if (not isinstance(c.dimension, tuple) or len(c.dimension) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) for v in c.dimension)):
            refuse("each coupling has a dimension", f"coupling {c.name!r}: dimension = {c.dimension!r} must be "
                   "(energy exponent, length exponent), two integers, e.g. (1, -2) for a tension")
        if not isinstance(c.runs, bool):
            refuse("each coupling runs or is fixed", f"coupling {c.name!r}: runs = {c.runs!r} must be True or False")
    if len(set(cnames)) != len(cnames):
        refuse("coupling names are unique", f"{sorted(n for n in set(cnames) if cnames.count(n) > 1)} declared twice")


def _validate_parameters(m: "ShellModel", refuse) -> None:
    """Parameters: dimensionless knobs with a default inside their own range."""
    ps = m.parameters
    if not isinstance(ps, tuple) or not all(isinstance(pp, Parameter) for pp in ps):
        refuse("parameters", f"parameters = {ps!r}: must be a tuple (not a list: the model is hashed) of "
               "derive.model.Parameter")
    pnames = [pp.name for pp in ps]
    for pp in ps:
        if not isinstance(pp.name, str) or not pp.name.isidentifier() or pp.name in _RESERVED:
            refuse("parameter names are identifiers not used by the flow",
                   f"{pp.name!r} (reserved: {', '.join(sorted(_RESERVED))})")
        for f_ in ("default", "lo", "hi"):
            if not _is_number(getattr(pp, f_)):
                refuse("parameter values are finite numbers", f"parameter {pp.name!r}: {f_} = {getattr(pp, f_)!r}")
        if not float(pp.lo) <= float(pp.hi):
            refuse("parameter ranges are lo <= hi", f"parameter {pp.name!r}: range [{pp.lo!r}, {pp.hi!r}]")
        if not float(pp.lo) <= float(pp.default) <= float(pp.hi):
            refuse("a parameter's default lies inside its range",
                   f"parameter {pp.name!r}: default = {pp.default!r} is outside its range [{pp.lo!r}, {pp.hi!r}]")
    if len(set(pnames)) != len(pnames):
        refuse("parameter names are unique", f"{sorted(n for n in set(pnames) if pnames.count(n) > 1)} declared twice")


def _validate_couplings(m: "ShellModel", refuse) -> None:
    """Couplings: degrees, running ones, dimensions of terms and of fixed values; every parameter used."""
    cs, ps = m.couplings, m.parameters
    pnames = [pp.name for pp in ps]
    seen = {}
    base = {str(s): s for s in (kappa, Y, R0)}
    psyms = {pp.name: pp.symbol for pp in ps}
    allowed = {**base, **psyms}
    used_params = set()
    for c in cs:
        if c.degree % 2 or c.degree < 0:
            refuse("kernel is a polynomial in q^2", f"{c.name} has q-degree {c.degree}")
        if c.runs:
            if c.degree in seen:
                refuse("one running coupling per power of q", f"{seen[c.degree]} and {c.name} both run at q^{c.degree}")
            seen[c.degree] = c.name
            if not c.state:
                refuse("running couplings name a state variable", c.name)
        elif c.value is None:
            refuse("fixed couplings give a value", c.name)
        dims = dict(DIMENSIONS)
        dims[c.symbol] = c.dimension
        got = dimension_of(c.term, dims)
        if got != (1, c.degree - 4):
            refuse("dimension of each kernel term is [D] q^-degree",
                   f"{c.name}: term {c.term} has (E, L) = {got}, need {(1, c.degree - 4)}")
        if c.runs:
            continue
        used_params |= _validate_fixed_value(c, allowed, psyms, refuse)
    unused = [n for n in pnames if n not in used_params]
    if unused:
        refuse("every parameter sets a fixed coupling",
               f"parameter(s) {', '.join(map(repr, unused))} declared but used by no fixed coupling's value "
               "(a knob that changes nothing)")
    if [c.state for c in m.running] != ["k", "P", "y"]:
        refuse("state layout (k, P, y)",
               f"running couplings {[c.name for c in m.running]}: the compiled integrator "
               "takes kappa, p, Y as its running state (a running extra coupling is not supported)")
    if sum(bool(c.pressure) for c in cs) != 1:
        refuse("one pressure coupling", "mark exactly one coupling pressure=True")


def _validate_fixed_value(c: "Coupling", allowed: dict, psyms: dict, refuse) -> set:
    """A fixed coupling's value: an expression in kappa, Y, R0 and the parameters, of the coupling's dimension;
    returns the parameters it uses."""
    used = set()
    try:
        value = sp.sympify(c.value)
    except (sp.SympifyError, TypeError, ValueError) as exc:
        refuse("fixed values are expressions", f"coupling {c.name!r}: value = {c.value!r} ({exc})")
    for s in sorted(value.free_symbols, key=str):
        n = str(s)
        if n not in allowed:
            refuse("fixed values use kappa, Y, R0 and the declared parameters",
                   f"coupling {c.name!r}: value {value} uses the unknown symbol {n!r}"
                   f"{_close(n, allowed)}; allowed: {', '.join(allowed)}"
                   + ("" if psyms else " (the model declares no parameters)"))
        if s != allowed[n]:
            want = (f"Parameter({n!r}, ...).symbol, i.e. sp.Symbol({n!r}, real=True)" if n in psyms
                    else f"derive.model.{n}")
            refuse("fixed values use kappa, Y, R0 and the declared parameters",
                   f"coupling {c.name!r}: the symbol {n!r} in value {value} has other assumptions "
                   f"({s.assumptions0}) than {want}: use that symbol")
        if n in psyms:
            used.add(n)
    if value != 0:
        vdim = dimension_of(value)
        if vdim is None:
            refuse("a fixed value has the dimension of its coupling",
                   f"coupling {c.name!r}: value {value} is not dimensionally homogeneous (parameters are "
                   f"dimensionless; kappa [E], Y [E L^-2], R0 [L]); need (E, L) = {c.dimension}")
        if vdim != c.dimension:
            de, dl = c.dimension[0] - vdim[0], c.dimension[1] - vdim[1]
            refuse("a fixed value has the dimension of its coupling",
                   f"coupling {c.name!r}: value {value} has dimension (E, L) = {vdim}, the coupling's declared "
                   f"dimension is {c.dimension} (parameters are dimensionless): a factor of dimension "
                   f"(E, L) = ({de}, {dl}) is missing, e.g. {_factor_text(de, dl)}")
    return used


def dimension_of(expr, dims=DIMENSIONS):
    """(energy, length) exponents of a monomial-like expression (symbols outside ``dims`` are
    dimensionless), or None if it is not homogeneous.  Integers where they are, else Rationals
    (sqrt(kappa) is (1/2, 0))."""
    E, L = sp.symbols("E_dim L_dim", positive=True)
    expr = sp.sympify(expr)
    scale = {s: s * E**a * L**b for s, (a, b) in dims.items()}
    ratio = sp.powsimp(sp.expand_power_base(sp.cancel(expr.subs(scale, simultaneous=True) / expr),
                                            force=True), force=True)
    if ratio.free_symbols - {E, L}:
        return None
    ea = sp.simplify(sp.diff(sp.log(ratio), E) * E)
    la = sp.simplify(sp.diff(sp.log(ratio), L) * L)
    if not (ea.is_number and la.is_number and ea.is_rational and la.is_rational):
        return None
    return tuple(int(v) if v.is_integer else sp.Rational(v) for v in (ea, la))


# ----------------------------------------------------------------------------------
# The paper's couplings and vertices (the building blocks of the built-in models)
# ----------------------------------------------------------------------------------


def paper_couplings() -> tuple[Coupling, ...]:
    return (
        Coupling("kappa", kappa, 4, kappa, (1, 0), True, state="k", doc="bending rigidity", surface="shell"),
        Coupling("p", p, 2, -p * R0 / 2, (1, -3), True, state="P", pressure=True, doc="pressure",
                 surface="shell"),
        Coupling("Y", Y, 0, Y / R0**2, (1, -2), True, state="y", doc="2D Young modulus", surface="shell"),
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
