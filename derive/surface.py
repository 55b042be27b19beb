"""How a coupling enters the energy of the finite, closed shell; the second-order check against its kernel term.

A coupling's ``surface`` (derive/model.py, :class:`Coupling`) is one of

* ``"shell"``: it is a modulus or the pressure of the paper's shell energy (kappa, Y, p: Eq. eq:Fdim,
  the axisymmetric and triangulated shells of derive/axisym.py and derive/shell3d.py already hold it);
* an energy density per unit *reference* area of the sphere, a SymPy expression in the coupling's symbol,
  the model's parameters and the three local primitives below;
* ``None``: the coupling has no surface energy in these primitives (a curvature-gradient kappa_6 q^6, say);
  the solvers of the closed surface (axisymmetric barrier, triangulated shell, simulation, the model's
  Pogorelov barrier) refuse the model by this coupling's name, the RG solvers run it.

The primitives, at a point of the reference sphere of radius R0 (for a normal displacement f, r = R0 + f):

    AREA_STRAIN   a   = dA/dA0 - 1      = 2 f/R0 + f^2/R0^2 + |grad f|^2/2 + O(f^3)
    VOLUME        v   = (dV - dV0)/dA0  = f + f^2/R0 + O(f^3)        (the cone to the centre)
    RADIAL        rho = r - R_p         = f  (about the sphere compressed by the pressure, of radius R_p)

RADIAL is measured from the *prebuckled* state, the uniformly compressed sphere of the paper's shell at the same
pressure (R_p = R0 at p = 0), as a foundation's reaction is in the classical buckling of shells on elastic
foundations: the substrate resists the buckling modes, not the uniform compression, and the classical p_c is
sqrt(1 + K) p_c(0), the kernel's.  (A foundation anchored at R0 instead, (k/2) int (r - R0)^2 dA, also carries part
of the uniform load, k delta: the membrane then sees p/(1 + K(1 - nu)/2) at first order and the applied p_c is that
factor higher; the axisymmetric shell measures 1.884/1.416 = 1.330 at K = 1, nu = 0.3, gamma = 1e4 against the
first-order 1.35, docs/reference/models.md.  Its RG kernel would need that prestress, and nu: not built in.)

so that (examples, derive/models/):

    fixed tension sigma [(A - A0) - 2 (V - V0)/R0]  ->  sigma (a - 2 v/R0)   (D += sigma q^2)
    Winkler substrate (k/2) int (r - R0)^2 dA      ->  (k/2) rho^2 (1 + a)   (D += k)

The literal surface energy sigma A (``sigma a``) exerts a Laplace pressure 2 sigma/R0 (a term linear in f)
whose prestress cancels its sigma q^2: :func:`second_order` reports the linear term and
:func:`check_coupling` refuses a density with one, naming it.

:func:`second_order` expands a density about the sphere for a local Fourier mode f = eps cos(q x) (the
shallow limit: the patch is flat on the scale 1/q, q R0 >> 1) and returns the mode's kernel contribution
D_s(q) = 4 <w>_2 / eps^2 (the energy of a mode is (1/2) D <f^2> = D eps^2/4 per area) and the linear
(prestress) coefficient.  :func:`check_coupling` asks that D_s(q) equal the declared ``term * q^degree`` up
to terms of lower degree in q (which vanish in the shallow limit relative to it).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .model import DIMENSIONS, R0, ModelError, dimension_of

AREA_STRAIN = sp.Symbol("a_s", real=True)  # dA/dA0 - 1
VOLUME = sp.Symbol("v_s", real=True)  # (dV - dV0)/dA0, a length
RADIAL = sp.Symbol("rho_s", real=True)  # r - R0, a length
PRIMITIVES = (AREA_STRAIN, VOLUME, RADIAL)
SHELL = "shell"  # the coupling is in the paper's shell energy (kappa, Y, p)

_eps, _q, _x = sp.symbols("eps_s q_s x_s", positive=True)


@dataclass(frozen=True)
class Expansion:
    """The second-order expansion of a surface density about the sphere."""

    linear: sp.Expr  # coefficient of f (uniform f): a pressure the density exerts (prestress) if nonzero
    kernel: sp.Expr  # D_s(q): the mode's contribution to the kernel D(q)


def second_order(w: sp.Expr) -> Expansion:
    """Expand the density ``w`` (in the primitives) to second order in f about the sphere (see module doc)."""
    f = sp.Symbol("f_s", real=True)
    g2 = sp.Symbol("g2_s", nonnegative=True)  # |grad f|^2
    sub = {AREA_STRAIN: 2 * f / R0 + f**2 / R0**2 + g2 / 2, VOLUME: f + f**2 / R0, RADIAL: f}
    ws = sp.expand(w.subs(sub, simultaneous=True))
    lin = sp.expand(sp.diff(ws, f).subs({f: 0, g2: 0}))
    # second order: the f^2 and |grad f|^2 terms, for f = eps cos(q x): <f^2> = eps^2/2, <|grad f|^2> = eps^2 q^2/2
    quad = sp.diff(ws, f, 2).subs({f: 0, g2: 0}) / 2 * _eps**2 / 2 + sp.diff(ws, g2).subs({f: 0, g2: 0}) * _eps**2 * _q**2 / 2
    return Expansion(lin, sp.expand(4 * quad / _eps**2))


def check_coupling(model_name: str, c) -> str | None:
    """None if coupling ``c``'s surface density reproduces its kernel term at second order; raise ModelError
    (the identity and the detail) if it is declared and does not; the reason if it has none (refused by name)."""
    if c.surface == SHELL:
        return None
    if c.surface is None:
        return (f"coupling {c.name!r} declares no surface energy (surface=None): the closed-surface solvers "
                "(axisymmetric and triangulated shells, simulation, the model's Pogorelov barrier) cannot use it")
    w = sp.sympify(c.surface)
    stray = w.free_symbols - set(PRIMITIVES) - {c.symbol, R0}
    if stray:
        raise ModelError(model_name, f"the surface energy of {c.name} uses its symbol, R0 and the primitives",
                         f"surface = {w}: unknown symbols {', '.join(sorted(map(str, stray)))} "
                         f"(primitives {', '.join(map(str, PRIMITIVES))}, derive/surface.py)")
    dims = {**DIMENSIONS, c.symbol: c.dimension, AREA_STRAIN: (0, 0), VOLUME: (0, 1), RADIAL: (0, 1)}
    got = dimension_of(w, dims)
    if got != (1, -2):
        raise ModelError(model_name, f"the surface energy of {c.name} is an energy per area",
                         f"surface = {w} has (E, L) = {got}, need (1, -2)")
    e = second_order(w)
    if sp.simplify(e.linear) != 0:
        raise ModelError(model_name, f"the surface energy of {c.name} exerts no pressure on the sphere",
                         f"surface = {w}: its term linear in f is ({e.linear}) f, a prestress that shifts the "
                         "kernel (a literal sigma*a exerts 2 sigma/R0; use sigma*(a - 2*v/R0) for a fixed tension)")
    declared = sp.expand(c.term * _q**c.degree)
    rest = sp.expand(e.kernel - declared)
    lead_decl = sp.Poly(declared, _q).degree() if declared != 0 else -1
    lead_rest = sp.Poly(rest, _q).degree() if rest != 0 else -1
    if rest != 0 and lead_rest >= lead_decl:
        raise ModelError(model_name, f"the surface energy of {c.name} reproduces its kernel term at second order",
                         f"surface = {w} gives D_s(q) = {e.kernel}, declared {declared} (q = {_q}); the difference "
                         f"{rest} does not vanish in the shallow limit q R0 >> 1")
    return None


def surface_report(model) -> dict:
    """{coupling name: None (usable) or the reason it is refused} for every coupling; ModelError if one is wrong."""
    return {c.name: check_coupling(model.name, c) for c in model.couplings}


def refusal(model) -> str | None:
    """The first reason the model's closed-surface energy cannot be written (None: every coupling has one)."""
    reasons = [r for r in surface_report(model).values() if r]
    return reasons[0] if reasons else None
