"""Where D_R touches zero: the regularization scale m, the double zero by Newton's method, the KN threshold.

The pieces of the compiled flow (derive/rg.py kernel_specs) that are about the zero of
D_R rather than the flow itself: r = d/m, the double zero x*^2 of D_R for kernels of
degree > 2 in q^2 (Newton's method, printed as kernels of their own), the Kosmrlj-Nelson
threshold p_c,R/p_c(0) and the classical p_c/p_c(0).
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from .beta import DimensionlessFlow, P, classical, dimensionless, k, parameter_symbols, x, y
from .model import ModelError, ShellModel, Y, kappa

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
