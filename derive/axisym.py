"""Discrete energy of an axisymmetric, geometrically nonlinear spherical shell.

Model (Baumgarten & Kierfeld PRE 97, 052801, Eq. (eq:Fdim)), energies in units
of Y R0^2 and lengths in units of R0, so only gamma = Y R0^2/kappa, nu and the
pressure p (in units of Y/R0) appear:

* Hookean stretching per *reference* area, in the stretches of the nonlinear
  axisymmetric shell (Knoche & Kierfeld): e_s = lambda_s - 1, e_phi = lambda_phi - 1,
      w_S = (e_s^2 + 2 nu e_s e_phi + e_phi^2) / (2 (1 - nu^2));
* Helfrich bending per *actual* area, the form (eq:Fdim) uses (nu_b = 1),
      w_B = (1/(2 gamma)) (K_s + K_phi - 2 H0)^2,
  with 2 H0 the (discrete) mean curvature sum of the undeformed sphere, 2 H0 = 2/R0;
* pressure work -p Delta V with p > 0 compressive.

Discretisation of the meridian (the curve (r, z) from the north pole s0 = 0 to the
south pole s0 = pi) by nodes (r_i, z_i):

* *stretching element* = segment (i, i+1): lambda_s = chord / reference chord L0,
  lambda_phi = midpoint radius / reference midpoint radius rm0; weight = reference
  frustum area 2 pi rm0 L0; the segment also carries its frustum volume
  pi/3 (z_i - z_{i+1}) (r_i^2 + r_i r_{i+1} + r_{i+1}^2) for the pressure work;
* *bending element* = node b with neighbours a, c: K_s = -theta / l_dual with theta
  the turning angle between the segments (atan2 of cross and dot product, no branch
  cut), l_dual the mean of the two segment lengths; K_phi = n_r / r_b with n the
  normal of the chord a-c; weight = area of the dual cell (two half frusta);
* *pole elements*: at r = 0, regularity gives K_phi = K_s; the curvature follows from
  the mirror node (-r_1, z_1), the dual cell is the half segment at the pole.

Every element's energy, gradient and Hessian (upper triangle, row-major) in the
element's own node variables is a :class:`KernelSpec`; the assembly over elements
and the banded Hessian layout live in the template (derive/templates/axisym_shell.py.jinja).
"""

from __future__ import annotations

import sympy as sp

from .codegen import GeneratedModule, KernelSpec

# node variables
ra, za, rb, zb, rc, zc = sp.symbols("ra za rb zb rc zc", real=True)
# parameters
L0, rm0, dV0 = sp.symbols("L0 rm0 dV0", positive=True)  # reference chord, midpoint radius, frustum volume
nu, p, inv_gamma, c0 = sp.symbols("nu p inv_gamma c0", real=True)


def _turning_angle(t1r, t1z, t2r, t2z):
    return sp.atan2(t1r * t2z - t1z * t2r, t1r * t2r + t1z * t2z)


def stretch_energy() -> sp.Expr:
    """Segment a-b: Hookean stretching (reference area) + pressure work relative to the reference."""
    lam_s = sp.sqrt((rb - ra) ** 2 + (zb - za) ** 2) / L0
    lam_phi = (ra + rb) / (2 * rm0)
    es, ephi = lam_s - 1, lam_phi - 1
    area0 = 2 * sp.pi * rm0 * L0
    w = (es**2 + 2 * nu * es * ephi + ephi**2) / (2 * (1 - nu**2))
    vol = sp.pi / 3 * (za - zb) * (ra**2 + ra * rb + rb**2)
    return area0 * w + p * (vol - dV0)


def curvatures():
    """(K_s, K_phi, dual area) at interior node b with neighbours a, c."""
    t1r, t1z, t2r, t2z = rb - ra, zb - za, rc - rb, zc - zb
    l1 = sp.sqrt(t1r**2 + t1z**2)
    l2 = sp.sqrt(t2r**2 + t2z**2)
    theta = _turning_angle(t1r, t1z, t2r, t2z)
    Ks = -theta / ((l1 + l2) / 2)
    chord = sp.sqrt((rc - ra) ** 2 + (zc - za) ** 2)
    Kphi = -(zc - za) / chord / rb
    area = sp.pi * ((ra + rb) / 2 + rb) * l1 / 2 + sp.pi * (rb + (rb + rc) / 2) * l2 / 2
    return Ks, Kphi, area


def pole_curvatures():
    """(K_s = K_phi, dual area) at the north pole node b = (0, zb) with neighbour c = (rc, zc)."""
    t1r, t1z, t2r, t2z = rc, zb - zc, rc, zc - zb  # mirror node (-rc, zc)
    l = sp.sqrt(rc**2 + (zc - zb) ** 2)
    theta = _turning_angle(t1r, t1z, t2r, t2z)
    Ks = -theta / l
    area = sp.pi * (rc / 2) * l / 2
    return Ks, area


def bend_energy() -> sp.Expr:
    Ks, Kphi, area = curvatures()
    return inv_gamma / 2 * (Ks + Kphi - c0) ** 2 * area


def north_pole_energy() -> sp.Expr:
    Ks, area = pole_curvatures()
    return inv_gamma / 2 * (2 * Ks - c0) ** 2 * area


def south_pole_energy() -> sp.Expr:
    """South pole: the north-pole element mirrored z -> -z (node order c, b)."""
    return north_pole_energy().subs({zb: -zb, zc: -zc}, simultaneous=True)


def _egh_outputs(E, vars_):
    n = len(vars_)
    grads = [sp.diff(E, v) for v in vars_]
    outs = [("E", E)] + [(f"g{i}", grads[i]) for i in range(n)]
    for i in range(n):
        for j in range(i, n):
            outs.append((f"h{i}{j}", sp.diff(grads[i], vars_[j])))
    return tuple(outs)


def kernel_specs() -> list[KernelSpec]:
    st, be = stretch_energy(), bend_energy()
    npole, spole = north_pole_energy(), south_pole_energy()
    Ks, Kphi, _ = curvatures()
    Ksp, _ = pole_curvatures()
    seg = (ra, za, rb, zb)
    tri = (ra, za, rb, zb, rc, zc)
    npv = (rb, zb, rc, zc)  # north pole: (r0, z0, r1, z1); r0 = 0 is not used
    spv = (rc, zc, rb, zb)  # south pole: (r_{N-1}, z_{N-1}, r_N, z_N)
    sargs = seg + (L0, rm0, dV0, nu, p)
    bargs = tri + (c0, inv_gamma)
    return [
        KernelSpec("stretch_e", sargs, (("E", st),), "Stretching + pressure energy of segment (a, b).", "eq:Fdim"),
        KernelSpec("stretch_egh", sargs, _egh_outputs(st, seg),
                   "Segment energy, gradient (4) and upper-triangle Hessian (10) in (ra, za, rb, zb).", "eq:Fdim"),
        KernelSpec("bend_e", bargs, (("E", be),), "Helfrich bending energy of the dual cell of node b.", "eq:Fdim"),
        KernelSpec("bend_egh", bargs, _egh_outputs(be, tri),
                   "Bending energy, gradient (6), upper Hessian (21) in (ra, za, rb, zb, rc, zc).", "eq:Fdim"),
        KernelSpec("npole_e", npv + (c0, inv_gamma), (("E", npole),),
                   "Bending energy of the north-pole cell; args (r0, z0, r1, z1), r0 = 0 unused.", "eq:Fdim"),
        KernelSpec("npole_egh", npv + (c0, inv_gamma), _egh_outputs(npole, npv),
                   "North-pole bending energy, gradient (4), upper Hessian (10) in (r0, z0, r1, z1).", "eq:Fdim"),
        KernelSpec("spole_e", spv + (c0, inv_gamma), (("E", spole),),
                   "Bending energy of the south-pole cell; args (r_{N-1}, z_{N-1}, r_N, z_N).", "eq:Fdim"),
        KernelSpec("spole_egh", spv + (c0, inv_gamma), _egh_outputs(spole, spv),
                   "South-pole bending energy, gradient (4), upper Hessian (10).", "eq:Fdim"),
        KernelSpec("node_curvatures", tri, (("Ks", Ks), ("Kphi", Kphi)),
                   "Meridional and circumferential curvature at node b.", "eq:Fdim"),
        KernelSpec("pole_curvature", (rb, zb, rc, zc), (("Ks", Ksp),),
                   "Curvature K_s = K_phi at the north pole (rb = 0 unused).", "eq:Fdim"),
    ]


def generated_module() -> GeneratedModule:
    return GeneratedModule(
        filename="axisym_shell.py",
        derivation="derive.axisym.kernel_specs",
        template="axisym_shell.py.jinja",
        specs=kernel_specs(),
        context={},
    )


# ---------------------------------------------------------------------------------
# A model's closed-surface energy on the meridian (derive/surface.py), per segment
# ---------------------------------------------------------------------------------

d0 = sp.Symbol("d0", positive=True)  # reference distance of the segment's chord midpoint from the centre
gamma_s = sp.Symbol("gamma", positive=True)
SURFACE_BANDWIDTH = 3  # a segment element couples the 4 variables of two neighbouring nodes


def surface_couplings(model):
    """The couplings beyond the paper's shell (surface != "shell"); ModelError if a density is wrong
    (derive/surface.py: check_coupling), and the refusal reason (or None) of the closed-surface solvers."""
    from .surface import SHELL, refusal

    reason = refusal(model)
    extra = [c for c in model.couplings if c.surface != SHELL]
    if reason is None:
        running = [c.name for c in extra if c.runs]
        if running:
            reason = (f"coupling {running[0]!r} runs: the closed-surface solvers take a fixed value (its bare value "
                      "is not a model parameter)")
    return extra, reason


def dimensionless_value(model, c) -> sp.Expr:
    """A fixed coupling's value in the units of the axisymmetric solver (energy Y R0^2, length R0), in gamma and
    the model's parameters (param_<name>): kappa = Y R0^2/gamma.  sigma/Y = 2 tau/sqrt(gamma), k_sub R0^2/Y = K."""
    from .model import R0, ModelError, Y, kappa

    e, l = c.dimension
    params = {pp.symbol: sp.Symbol(f"param_{pp.name}", real=True) for pp in model.parameters}
    v = sp.sympify(c.value).subs(params).subs(kappa, Y * R0**2 / gamma_s) / ((Y * R0**2) ** e * R0**l)
    v = sp.simplify(sp.powsimp(sp.expand_power_base(v, force=True), force=True))
    if v.free_symbols & {Y, R0, kappa}:
        raise ModelError(model.name, f"the value of {c.name} is a number times its dimension",
                         f"{c.value} in units Y R0^2, R0 is {v}")
    return v


def surface_element_energy(model, extra) -> tuple[sp.Expr, list[sp.Symbol]]:
    """Segment a-b: A0_e w(a_e, v_e, rho_e) summed over ``extra`` (A0_e = 2 pi rm0 L0, the stretching element's
    reference frustum area).  a_e = frustum area/A0_e - 1; v_e = (frustum volume - dV0)/A0_e, the volume of the
    pressure work (its sum is V - V0 exactly); rho_e = |chord midpoint| - d0 (midpoint rule; d0 the reference
    midpoint's distance, so the reference polygon is exactly free of the density's stress, as c0 for bending)."""
    from .model import R0
    from .surface import AREA_STRAIN, RADIAL, VOLUME

    cs = [sp.Symbol(f"c_{c.name}", real=True) for c in extra]
    area0 = 2 * sp.pi * rm0 * L0
    chord = sp.sqrt((rb - ra) ** 2 + (zb - za) ** 2)
    a_e = sp.pi * (ra + rb) * chord / area0 - 1
    v_e = (sp.pi / 3 * (za - zb) * (ra**2 + ra * rb + rb**2) - dV0) / area0
    rho_e = sp.sqrt(((ra + rb) / 2) ** 2 + ((za + zb) / 2) ** 2) - d0
    w = sum((sp.sympify(c.surface).subs({AREA_STRAIN: a_e, VOLUME: v_e, RADIAL: rho_e, R0: 1, c.symbol: s},
                                        simultaneous=True) for c, s in zip(extra, cs)), sp.S.Zero)
    return area0 * w, cs  # not expanded: a_e, v_e and rho_e are each small differences, computed once


def surface_specs(model, extra) -> list[KernelSpec]:
    """The model's segment kernels (energy; energy, gradient, upper Hessian) and its coupling values."""
    E, cs = surface_element_energy(model, extra)
    seg = (ra, za, rb, zb)
    args = seg + (L0, rm0, dV0, d0) + tuple(cs)
    psyms = tuple(sp.Symbol(f"param_{pp.name}", real=True) for pp in model.parameters)
    return [
        KernelSpec("surface_e", args, (("E", E),), "Model surface energy of segment (a, b), units Y R0^2.",
                   "derive/surface.py"),
        KernelSpec("surface_egh", args, _egh_outputs(E, seg),
                   "Segment surface energy, gradient (4) and upper-triangle Hessian (10) in (ra, za, rb, zb).",
                   "derive/surface.py"),
        KernelSpec("surface_couplings", (gamma_s,) + psyms,
                   tuple((f"c_{c.name}", dimensionless_value(model, c)) for c in extra),
                   "The coupling arguments c_<name> of the kernels (units Y R0^2, R0) at gamma = Y R0^2/kappa.",
                   "derive/surface.py", cse=False),
    ]


def surface_module(model, filename: str) -> tuple[GeneratedModule | None, str]:
    """(the model's axisym_surface module or None, the refusal reason or ''): None with '' when the model has no
    coupling beyond the paper's shell (the paper's path is untouched), None with the reason when one is refused."""
    from .surface import RADIAL

    extra, reason = surface_couplings(model)
    if reason or not extra:
        return None, reason or ""
    pins = any(RADIAL in sp.sympify(c.surface).free_symbols for c in extra)
    return GeneratedModule(
        filename=filename, derivation="derive.axisym.surface_specs", template="axisym_surface.py.jinja",
        specs=surface_specs(model, extra),
        context={"model_name": model.name, "couplings": [c.name for c in extra],
                 "cargs": "".join(f", c_{c.name}" for c in extra), "pins_translation": pins,
                 "bandwidth": SURFACE_BANDWIDTH,
                 "densities": [(c.name, str(c.surface)) for c in extra]}), ""
