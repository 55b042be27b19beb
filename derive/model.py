"""The model as data: kernel, vertices, field rescaling, momentum-shell prescription.

The shipped model is the shallow-shell effective enthalpy of Baumgarten and
Kierfeld, PRE 97, 052801 (2018), Eqs. (eq:F0) and (eq:Fint):

    F0/A   = sum_q (1/2) D(q) f(q) f(-q),  D(q) = kappa q^4 - p R0 q^2/2 + Y/R0^2
    Fint/A = sum (Y/8)[q1 P^T(q) q2][q3 P^T(q) q4] f1 f2 f3 f4      (q = q1+q2)
           + sum (Y/2R0)[q2 P^T(q1) q3] f1 f2 f3                     (q1+q2+q3 = 0)

with P^T(q) = 1 - q q^T/q^2 and the q != 0 restriction on the projector argument.
A user changes the model by building another :class:`ShellModel` (for example with
``substrate`` stiffness, or with ``freeze_internal_projector``) and regenerating.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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
    """A term of the enthalpy for the rescaling analysis: coupling, q-degree, f-degree."""

    coupling: sp.Expr  # e.g. Y/R0 for the cubic vertex
    q_degree: int
    f_degree: int


@dataclass(frozen=True)
class ShellModel:
    """Everything the one-loop derivation needs to know about the model."""

    name: str
    kernel: Callable[[sp.Expr], sp.Expr]  # D as a function of |q|^2
    cubic: Callable[..., Ser] | None  # V3(q1, q2, q3) -> Ser (freeze flag as kw)
    quartic: Callable[..., Ser] | None  # V4(q1, q2, q3, q4) -> Ser
    # Terms of D(q) that carry a running parameter, by q-degree: q^4 -> kappa, ...
    kernel_terms: tuple[tuple[int, sp.Expr], ...]
    vertex_terms: tuple[Term, ...]
    routing: str = "symmetric"  # internal lines carry k +- q/2, shell at |k| = Lambda
    freeze_internal_projector: bool = False
    substrate: sp.Expr = sp.S.Zero  # K = k_sub R0^2 / Y, a dimensionless number

    def with_(self, **kw) -> "ShellModel":
        return replace(self, **kw)


def _paper_kernel(q2, K=sp.S.Zero):
    D = kappa * q2**2 - p * R0 * q2 / 2 + Y / R0**2
    return D + k_sub if K else D


def paper_model(substrate=0, freeze_internal_projector: bool = False) -> ShellModel:
    """The shallow-shell model of the paper (Eqs. eq:F0, eq:Fint).

    ``substrate``: a substrate (Winkler) stiffness k_sub added to D(q), a constant that
    fluctuations do not renormalize; in the generated kernels k_sub = K Y/R0^2 with the
    number K = ``substrate`` (a model change; 0 for the paper).
    ``freeze_internal_projector``: replace P^T(k +- q/2) on internal lines by P^T(k).
    """
    K = sp.nsimplify(substrate)

    def V3(q1, q2, q3, freeze=False):
        return bracket(q2, q1, q3, freeze) * (Y / (2 * R0))

    def V4(q1, q2, q3, q4, freeze=False):
        Q = (q1[0] + q2[0], q1[1] + q2[1])
        return bracket(q1, Q, q2, freeze) * bracket(q3, Q, q4, freeze) * (Y / 8)

    return ShellModel(
        name="paper" + (f"+substrate(K={K})" if K else "") + ("+frozenP" if freeze_internal_projector else ""),
        kernel=lambda q2: _paper_kernel(q2, K),
        cubic=V3,
        quartic=V4,
        kernel_terms=((4, kappa), (2, -p * R0 / 2), (0, Y / R0**2)),
        vertex_terms=(Term(Y / R0, 2, 3), Term(Y, 4, 4)),
        freeze_internal_projector=freeze_internal_projector,
        substrate=K,
    )
