"""A model's closed-surface energy on the triangulated shell (derive/surface.py densities, per triangle).

For the couplings beyond the paper's shell (surface a density w(a, v, rho), derive/surface.py) the element of
triangle t = (x0, x1, x2) of the triangulated shell (derive/shell3d.py; energies Y R0^2, lengths R0) is

    E_t = A0_t w(a_t, v_t, rho_t),
    a_t   = area_t/A0_t - 1                               (area_t = |(x1 - x0) x (x2 - x0)|/2),
    v_t   = (x0 . (x1 x x2)/6 - V0_t)/A0_t                (the solver's own tetra volume: sum_t = V - V0 exactly),
    rho_t = (|x0| + |x1| + |x2|)/3 - R_p                  (the mean of the corners' r - R_p),

with A0_t, V0_t the rest area and rest tetra volume of the triangle (the solver's tpar[:, 3], tpar[:, 4]).
R_p (the trailing kernel argument c_r_ref, in units R0) is the radius of the uniformly compressed sphere at the
pressure (derive/surface.py: RADIAL is measured from the prebuckled state; R_p = 1 at p = 0).  rho_t is the corner
mean, not |centroid| - R_p: the rest vertices lie on the unit sphere, so rho_t = 0 exactly on the uniformly scaled
rest mesh (no per-triangle reference distance is needed and the prebuckled sphere is free of the density's
stress), and a uniform radial displacement f gives rho_t = f exactly (|centroid| would give f |c0_t| - (1 - |c0_t|),
with |c0_t| = 1 - O(h^2): a prestress and a stiffness off by O(h^2)).

So the built-in tension sigma (a - 2 v/R0) sums to sigma [(A - A0) - 2 (V - V0)/R0] on the mesh exactly, and the
substrate (k/2) rho^2 (1 + a) to (k/2) sum_t rho_t^2 area_t.  The coupling values enter as kernel arguments in
the solver's units (derive/axisym.py: dimensionless_value, shared with the meridian): sigma/Y = 2 tau/sqrt(gamma),
k_sub R0^2/Y = K.  A model with a coupling of surface=None is refused by name (derive/surface.py).
"""

from __future__ import annotations

import sympy as sp

from .codegen import GeneratedModule, KernelSpec
from .shell3d import A0, V0, X, _corners


def surface_element_energy(extra) -> tuple[sp.Expr, list[sp.Symbol]]:
    """Triangle (x0, x1, x2): A0 w(a_t, v_t, rho_t) summed over the couplings ``extra`` (module doc)."""
    from .model import R0
    from .surface import AREA_STRAIN, RADIAL, VOLUME

    P0, P1, P2 = _corners()
    cs = [sp.Symbol(f"c_{c.name}", real=True) for c in extra]
    n = (P1 - P0).cross(P2 - P0)
    a_t = sp.sqrt(n.dot(n)) / 2 / A0 - 1
    v_t = (P0.dot(P1.cross(P2)) / 6 - V0) / A0
    # RADIAL is measured from the uniformly compressed sphere of radius R_p (derive/surface.py): the kernels take
    # it as the trailing argument c_r_ref (R_p/R0; the runtime's, shellbuckle/shell3d/energy.py)
    r_ref = sp.Symbol("c_r_ref", positive=True)
    rho_t = sum((sp.sqrt(P.dot(P)) for P in (P0, P1, P2)), sp.S.Zero) / 3 - r_ref
    w = sum((sp.sympify(c.surface).subs({AREA_STRAIN: a_t, VOLUME: v_t, RADIAL: rho_t, R0: 1, c.symbol: s},
                                        simultaneous=True) for c, s in zip(extra, cs)), sp.S.Zero)
    if uses_radial(extra):
        cs.append(r_ref)
    return A0 * w, cs  # not expanded: a_t, v_t and rho_t are each small differences, computed once


def uses_radial(extra) -> bool:
    """Does a coupling's density depend on RADIAL (then the kernels take c_r_ref and the centre is fixed)?"""
    from .surface import RADIAL

    return any(RADIAL in sp.sympify(c.surface).free_symbols for c in extra)


def surface_specs(model, extra) -> list[KernelSpec]:
    """The model's triangle kernels (energy; energy and gradient; energy, gradient and upper Hessian) and its
    coupling values (the meridian's surface_couplings, the same expressions)."""
    from .axisym import _egh_outputs, dimensionless_value, gamma_s

    E, cs = surface_element_energy(extra)
    args = X + (A0, V0) + tuple(cs)
    psyms = tuple(sp.Symbol(f"param_{pp.name}", real=True) for pp in model.parameters)
    egh = _egh_outputs(E, X)
    return [
        KernelSpec("tri_surface_e", args, (("E", E),), "Model surface energy of triangle (x0, x1, x2), units Y R0^2.",
                   "derive/surface.py"),
        KernelSpec("tri_surface_eg", args, egh[:10], "Triangle surface energy and gradient (9) in the corners.",
                   "derive/surface.py"),
        KernelSpec("tri_surface_egh", args, egh,
                   "Triangle surface energy, gradient (9) and upper-triangle Hessian (45) in the corners.",
                   "derive/surface.py"),
        KernelSpec("surface_couplings", (gamma_s,) + psyms,
                   tuple((f"c_{c.name}", dimensionless_value(model, c)) for c in extra),
                   "The coupling arguments c_<name> of the kernels (units Y R0^2, R0) at gamma = Y R0^2/kappa.",
                   "derive/surface.py", cse=False),
    ]


def surface_module(model, filename: str) -> GeneratedModule | None:
    """The model's shell3d_surface module, or None when it has no coupling beyond the paper's shell (the paper's
    path is untouched) or the closed-surface solvers refuse it (derive/axisym.py: surface_couplings; the reason is
    the folder's SURFACE_REFUSAL)."""
    from .axisym import surface_couplings

    extra, reason = surface_couplings(model)
    if reason or not extra:
        return None
    pins = uses_radial(extra)
    names = [c.name for c in extra] + (["r_ref"] if pins else [])
    return GeneratedModule(
        filename=filename, derivation="derive.shell3d_surface.surface_specs", template="shell3d_surface.py.jinja",
        specs=surface_specs(model, extra),
        context={"model_name": model.name, "couplings": names,
                 "cargs": "".join(f", c_{n}" for n in names), "pins_translation": pins,
                 "densities": [(c.name, str(c.surface)) for c in extra]})
