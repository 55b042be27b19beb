"""A model's Pogorelov barrier: each coupling's surface energy on the Pogorelov shape, added to Sec. III.A's enthalpy.

The shape (Sec. III.A): the sphere uniformly compressed by a radial displacement -delta (DeltaV_b =
4 pi R0^2 delta to the order used) with a mirror-inverted cap of depth d (DeltaV_d = pi R0 d^2/2).  Mirror
inversion is an isometry, so the area strain is the compressed sphere's everywhere, a = (1 - delta/R0)^2 - 1;
inside the (shallow) cap r - R0 = -delta - s with s = 2 h(r) running over [0, d] (h = (a_c^2 - r^2)/(2 R0), so
2 pi r dr = pi R0 ds), and v = rho + rho^2/R0 + rho^3/(3 R0^2) (the cone volume of a radial graph, rho = r - R0).
The primitive RADIAL is measured from the compressed sphere (derive/surface.py): -s inside the cap, 0 outside.
A coupling's density w(a, v, RADIAL) integrates to

    E = 4 pi R0^2 W(-delta) + pi R0 int_0^d [W(-delta - s) - W(-delta)] ds,      W(rho) = w(a, v(rho), rho + delta).

Orders (those of the paper's derivation): with gamma_R = Y_R R0^2/kappa_R, eps = gamma_R^(-1/2), delta ~ d ~ eps R0
and each coupling's value in its own units (sigma = 2 tau sqrt(kappa Y)/R0 ~ eps Y, k_sub = K Y/R0^2 ~ Y), the
paper keeps the sphere's energy to eps^2 (U_sph to second order in DeltaV_b) and everything that involves the
dimple to eps^3 (the barrier's order, Y R0^2 gamma^(-3/2)).  E is truncated the same way: its pure compression
part E(delta, 0) to eps^2, its dimple part E(delta, d) - E(delta, 0) to eps^3; a coupling whose dimple part has a
lower order is refused (Pogorelov's scaling fails), one with a compression part linear in delta too (a prestress).
Dropped at these orders: the tension's -4 pi sigma delta^2 (relative sigma/Y ~ gamma^(-1/2) to U_sph, like U_sph's
own third order; it would not enter F_B anyway, the tension's enthalpy being separable in DeltaV_b, DeltaV_d), the
(1 + a) factor of the substrate and the cap's curvature corrections (relative delta/R0, d/R0).

The ridge energy U_Pog is the paper's (Eq. UPog): a coupling's effect inside the ridge is neglected, and the
runtime flags the model's barrier so.  The energies are in units of the renormalized Y_R R0^2 with kappa_R, Y_R
(k_R = kappa_R/kappa, y_R = Y_R/Y; 1 for the bare barrier) while a fixed coupling keeps its bare value: its value
in kappa, Y is taken at kappa = kappa_R/k_R, Y = Y_R/y_R.  The barrier to leading order is the maximum over the
scaled indentation sigma = (DeltaV_d/V0) gamma_R of h(sigma) = gamma_R^(3/2) [U_Pog + E_dimple - p DeltaV_d] on the
metastable sphere's DeltaV_b (its saddle's DeltaV_b differs by O(eps^2), the barrier by a relative O(eps)), with
F_B = gamma_R^(-3/2) max h.  Where h differs from the paper's by a term linear in sigma the model shifts the
pressure, h(sigma; x) = h_paper(sigma; x - x_shift), and F_B = a(nu) (x - x_shift)^(-3) gamma^(-3/2) in closed form
(a fixed tension: x_shift = tau/sqrt(k_R y_R)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .codegen import GeneratedModule, KernelSpec
from .model import R0, ModelError, ShellModel, Y, kappa
from .pogorelov import (
    V0,
    _pos_powsimp,
    c_pog,
    gamma,
    in_nu,
    nu,
    p_of_ratio,
    pogorelov_energy,
    sigma,
    sphere_energy_small,
    t_ind,
    u,
    ub,
    x,
)
from .surface import AREA_STRAIN, RADIAL, SHELL, VOLUME, refusal

FILENAME = "pogorelov.py"
eps = sp.Symbol("eps_R", positive=True)  # gamma_R^(-1/2)
delta, depth, s_cap = sp.symbols("delta depth s_cap", positive=True)  # compression, dimple depth, 2h (units R0)
k_R, y_R = sp.symbols("k_R y_R", positive=True)  # kappa_R/kappa, Y_R/Y
_dh, _dd, _ds = sp.symbols("dhat ddhat dshat", positive=True)  # delta/eps, d/eps, s/eps
PURE_ORDER, DIMPLE_ORDER = 2, 3  # eps orders kept (see the module doc)
SLOPE = 16 * sp.pi / 3  # h = ... - SLOPE x sigma: the paper's pressure term p DeltaV_d gamma^(3/2)


def param_symbol(pp) -> sp.Symbol:
    """The kernel argument of a model parameter (param_<name>: derive/contract.py binds it)."""
    return sp.Symbol(f"param_{pp.name}", real=True)


@dataclass
class ModelBarrier:
    """The derived pieces of a model's Pogorelov barrier (see the module doc), or the reason it is refused."""

    model: str
    refusal: str | None = None
    pure: sp.Expr = sp.S.Zero  # E(delta, 0)/(Y_R R0^2) to eps^2, delta, eps = gamma^(-1/2)
    dimple: sp.Expr = sp.S.Zero  # E(delta, d) - E(delta, 0) to eps^3
    u_i: sp.Expr | None = None  # DeltaV_b/V0 of the metastable sphere at x = p/p_c(0)
    h: sp.Expr | None = None  # the scaled dimple enthalpy h(sigma; x)
    x_shift: sp.Expr | None = None  # the pressure shift where h(sigma; x) = h_paper(sigma; x - x_shift)
    checks: dict = field(default_factory=dict)


def _scaled_value(model: ShellModel, c) -> sp.Expr:
    """A fixed coupling's value in units Y_R = R0 = 1, kappa_R = eps^2 (bare kappa = eps^2/k_R, Y = 1/y_R)."""
    if c.runs or c.value is None:
        raise ModelError(model.name, f"the Pogorelov barrier takes the surface energy of {c.name} at a fixed value",
                         f"coupling {c.name!r} runs (or has no value): a running coupling's barrier is not derived")
    val = sp.sympify(c.value).subs({kappa: eps**2 / k_R, Y: 1 / y_R, R0: 1}, simultaneous=True)
    return val.subs({pp.symbol: param_symbol(pp) for pp in model.parameters}, simultaneous=True)


def _orders(expr, model, what, lowest, keep) -> sp.Expr:
    """expr truncated to eps^keep; ModelError if a term of order below ``lowest`` (other than eps^0 when
    lowest > 0, a constant energy) is present."""
    e = sp.expand(expr)
    try:
        poly = sp.Poly(e, eps)
    except sp.PolynomialError:
        e = sp.expand(sp.series(e, eps, 0, keep + 1).removeO())
        poly = sp.Poly(e, eps)
    out = sp.S.Zero
    for (n,), coef in poly.terms():
        coef = sp.expand(coef)
        if n < lowest and n != 0 and coef != 0:
            raise ModelError(model, f"the {what} energy on the Pogorelov shape is of order eps^{lowest} or higher",
                             f"its eps^{n} term {coef} (eps = gamma^(-1/2)): the Pogorelov scaling of Sec. III.A fails")
        if lowest <= n <= keep:
            out += coef * eps**n
    return out


def coupling_energy(model: ShellModel, c) -> tuple[sp.Expr, sp.Expr]:
    """(pure, dimple) energy of coupling c on the shape, truncated (see the module doc), in delta, depth, eps."""
    w = sp.sympify(c.surface).subs(R0, 1)
    val = _scaled_value(model, c)
    a_c = (1 - delta) ** 2 - 1

    def W(rho):
        v = rho + rho**2 + rho**3 / 3
        # RADIAL is measured from the uniformly compressed (prebuckled) sphere: rho + delta (derive/surface.py)
        return w.subs({AREA_STRAIN: a_c, VOLUME: v, RADIAL: rho + delta, c.symbol: val}, simultaneous=True)

    scaled = {delta: eps * _dh}
    pure = _orders(4 * sp.pi * W(-delta).subs(scaled), model.name, f"compression ({c.name})", PURE_ORDER, PURE_ORDER)
    # dimple: pi int_0^d [W(-delta - s) - W(-delta)] ds = pi eps int_0^dhat [...](s = eps shat) dshat
    integrand = _orders((W(-delta - s_cap) - W(-delta)).subs({**scaled, s_cap: eps * _ds}), model.name,
                        f"dimple ({c.name})", DIMPLE_ORDER - 1, DIMPLE_ORDER - 1)
    dimple = sp.expand(sp.pi * eps * sp.integrate(integrand, (_ds, 0, _dd)))
    back = {_dh: delta / eps, _dd: depth / eps}
    return sp.expand(pure.subs(back)), sp.expand(dimple.subs(back))


def model_barrier(model: ShellModel) -> ModelBarrier:
    """The model's Pogorelov barrier, derived (or refused: ModelBarrier.refusal names the coupling)."""
    reason = refusal(model)
    if reason:
        return ModelBarrier(model.name, refusal=reason)
    pure = dimple = sp.S.Zero
    for c in model.couplings:
        if c.surface not in (SHELL, None):
            e_p, e_d = coupling_energy(model, c)
            pure, dimple = pure + e_p, dimple + e_d
    chk = {}
    to_paper = {delta: ub / 3, depth: sp.sqrt(sp.Rational(8, 3) * t_ind), eps: gamma ** sp.Rational(-1, 2)}
    pure_u, dimple_u = sp.expand(pure.subs(to_paper)), sp.expand(dimple.subs(to_paper))
    P = p_of_ratio(x)
    F_sph = sphere_energy_small(ub * V0) + pure_u - P * ub * V0
    chk["sphere_quadratic"] = sp.Poly(sp.expand(F_sph), ub).degree() == 2
    (u_i,) = sp.solve(sp.diff(F_sph, ub), ub)
    chk["sphere_stiffness"] = sp.diff(F_sph, ub, 2)  # > 0 for a stable sphere (its sign: the parameters')
    H = pogorelov_energy(t_ind * V0) - P * t_ind * V0 + dimple_u.subs(ub, u_i)
    h = sp.expand(_pos_powsimp(sp.expand(H.subs(t_ind, sigma / gamma) * gamma ** sp.Rational(3, 2))))
    h = sp.Add(*(sp.cancel(term) for term in sp.Add.make_args(h)))
    chk["h_gamma_free"] = gamma not in h.free_symbols
    h_paper = sp.expand(_pos_powsimp(sp.expand((pogorelov_energy(t_ind * V0) - P * t_ind * V0)
                                               .subs(t_ind, sigma / gamma) * gamma ** sp.Rational(3, 2))))
    extra = sp.expand(h - h_paper)
    x_shift = None
    if sp.diff(extra, sigma, 2) == 0 and extra.subs(sigma, 0) == 0:
        x_shift = sp.cancel(extra / sigma / SLOPE)
        chk["shift_free_of_x_sigma"] = not ({x, sigma} & x_shift.free_symbols)
        chk["shift_identity"] = sp.expand(h - h_paper.subs(x, x - x_shift)) == 0
    R = ModelBarrier(model.name, None, pure, dimple, in_nu(u_i), in_nu(h), x_shift, chk)
    _verify(model.name, R)
    return R


def _verify(name: str, R: ModelBarrier) -> None:
    for key in ("sphere_quadratic", "h_gamma_free", "shift_free_of_x_sigma", "shift_identity"):
        if R.checks.get(key, True) is not True:
            raise ModelError(name, f"Pogorelov barrier: {key}", f"derive/pogorelov_model.py gives {R.checks[key]!r}")


def kernel_specs(model: ShellModel, R: ModelBarrier) -> list[KernelSpec]:
    """The kernels of the model folder's pogorelov.py (none for a refused model)."""
    if R.refusal:
        return []
    ps = tuple(param_symbol(pp) for pp in model.parameters)
    ren = (k_R, y_R)
    sub = {eps: gamma ** sp.Rational(-1, 2)}
    h = R.h
    specs = [
        KernelSpec("sphere_deficit", (x, gamma, nu, *ren, *ps), (("u_i", R.u_i),),
                   "DeltaV_b/V0 of the metastable compressed sphere at p/p_c(0) (with the model's compression "
                   "energy).", "psph"),
        KernelSpec("dimple_enthalpy", (sigma, x, nu, c_pog, *ren, *ps),
                   (("h", h), ("dh_dsigma", sp.diff(h, sigma))),
                   "h(sigma) = gamma^(3/2) [U_Pog + E_dimple - p DeltaV_d]/(Y_R R0^2) on the metastable sphere,\n"
                   "sigma = gamma DeltaV_d/V0; F_B/(Y_R R0^2) = gamma^(-3/2) max h (leading order).", "FbarrTh"),
        KernelSpec("surface_energy", (delta, depth, gamma, *ren, *ps),
                   (("E_compression", R.pure.subs(sub)), ("E_dimple", R.dimple.subs(sub))),
                   "The couplings' energy/(Y_R R0^2) on the shape (compression delta, dimple depth d, units R0),\n"
                   "truncated: compression to gamma^-1, dimple to gamma^(-3/2).", "UPog"),
        KernelSpec("enthalpy", (x, ub, u, gamma, nu, c_pog, *ren, *ps),
                   (("F", _enthalpy(R)),),
                   "F(p, DeltaV_b, DeltaV)/(Y_R R0^2) of Eq. (min) plus the couplings' energy (truncated).", "min"),
    ]
    if R.x_shift is not None:
        specs.append(KernelSpec("pressure_shift", (*ren, *ps), (("x_shift", in_nu(R.x_shift)),),
                                "x_shift with h(sigma; x) = h_paper(sigma; x - x_shift): F_B = a (x - x_shift)^-3 "
                                "gamma^(-3/2).", "FbarrTh"))
    return specs


def _enthalpy(R: ModelBarrier) -> sp.Expr:
    from .pogorelov import enthalpy

    to_paper = {delta: ub / 3, depth: sp.sqrt(sp.Rational(8, 3) * (u - ub)), eps: gamma ** sp.Rational(-1, 2)}
    return in_nu(enthalpy(p_of_ratio(x), ub * V0, u * V0) + (R.pure + R.dimple).subs(to_paper))


def generated_module(model: ShellModel, folder: str = "") -> GeneratedModule:
    """<folder>/pogorelov.py of a model folder: the kernels, the refusal (None or the reason) and the shift flag."""
    R = model_barrier(model)
    pre = f"{folder}/" if folder else ""
    return GeneratedModule(
        filename=pre + FILENAME, derivation="derive.pogorelov_model.kernel_specs", template="pogorelov_model.py.jinja",
        specs=kernel_specs(model, R),
        context={"model_name": model.name, "refusal_literal": repr(R.refusal), "closed_form": R.x_shift is not None,
                 "parameters": [pp.name for pp in model.parameters], "jit": False})


__all__ = ["ModelBarrier", "coupling_energy", "generated_module", "model_barrier"]
