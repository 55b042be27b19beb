"""The production shell for the sampler: generated/shell3d.py kernels (i13's ShellEnergy), nothing retyped.

Units are those of shellbuckle.shell3d.energy: lengths R0, energies Y R0^2, pressure Y/R0
(p > 0 compressive), kappa = 1/gamma.  Hence (Eq. eq:barT, eq:pcb)

    kB T = Tbar gamma^(-3/2),   p_c(0) = 4 gamma^(-1/2),

and the enthalpy is E_stretch + E_bend + p (V - V0) with the rest mesh stress-free
(spontaneous curvature = discrete rest 2H of each vertex).  A model (``model=``, ``model_params=``;
shellbuckle.models) adds its closed-surface energy (its folder's shell3d_surface.py) to the force and the Hessian;
model None runs the paper's force, as it was.
"""

from __future__ import annotations

import numba
import numpy as np

from generated import shell3d as _k
from shellbuckle.simulate import forces as _forces
from shellbuckle.simulate.run import ShellSystem

shell_force = _forces.exact_force  # the force protocol of langevin.py on generated/shell3d.energy_gradient


_MODEL_FORCES: dict = {}  # model module name -> its force (one compilation per model and process)


def model_force(surface):
    """The force protocol of langevin.py on the paper's enthalpy plus the model's surface energy (``surface`` its
    shell3d_surface module); params = (tris, tpar, c0, nu, inv_gamma, couplings array).  For a density in RADIAL
    (the module's last argument c_r_ref) the reference radius follows the sampler's pressure: R_p from the
    stretching energy (uniform_radius_estimate; the exact discrete minimiser of ShellEnergy differs by O(1/gamma))."""
    f = _MODEL_FORCES.get(surface.__name__)
    if f is None:
        from shellbuckle.shell3d.energy import uniform_radius_estimate

        surf = surface.surface_energy_gradient_c
        follows = bool(surface.PINS_TRANSLATION)

        @numba.njit(cache=False)
        def force(x, grad, pressure, params):
            tris, tpar, c0, nu, inv_gamma, c = params
            if follows:  # the reference radius c_r_ref follows the pressure (written in place: no allocation)
                c[c.size - 1] = uniform_radius_estimate(nu, pressure)
            e, g = _k.energy_gradient(x, tris, tpar, c0, nu, pressure, inv_gamma)
            es, gs = surf(x, tris, tpar, c)
            for i in range(x.size):
                grad[i] = g[i] + gs[i]
            return e + es

        f = _MODEL_FORCES[surface.__name__] = force
    return f


def shell_system(gamma: float, nu: float = 1.0 / 3.0, mesh: str = "ico", n_vertices: int = 642, model=None,
                 model_params=None, kernel: str = "exact", self_avoid: float = 0.0) -> ShellSystem:
    """The triangulated shell of about n_vertices vertices (mesh 'ico' or 'cube') at Foeppl-von Karman gamma; with
    ``model``: its surface energy in the force and the Hessian, its classical p_c ratio (pc_ratio) and, for a model
    that fixes the centre (a substrate), 3 rigid zero modes instead of 6; info names the model and its parameters.
    kernel (exact, fast, parallel, simd) and self_avoid (the excluded volume's strength in units of kappa, 0: off):
    shellbuckle.simulate.forces; both serve the paper's shell (a model with a surface energy runs exact, without
    self-avoidance)."""
    from shellbuckle.shell3d.energy import ShellEnergy
    from shellbuckle.shell3d.mesh import sphere_mesh

    m = sphere_mesh(mesh, n_vertices)
    se = ShellEnergy(m, gamma=gamma, nu=nu, p=0.0, model=model, model_params=model_params)
    params = (se.tris, se.tpar, se.c0, se.nu, se.inv_gamma)
    force, extra, info = shell_force, {}, {}
    if kernel != "exact" or self_avoid != 0.0:
        if model is not None and se.surface is not None:
            from shellbuckle import errors

            raise errors.InputError(f"kernel = {kernel!r}, self_avoid = {self_avoid!r}: model {se.model_name!r} adds a "
                                    "surface energy, which runs with kernel 'exact' and no self-avoidance")
        force, params, info = _forces.force_params(kernel, params, se.x0, se.tris, float(self_avoid), 1.0 / gamma)
    if model is not None:
        from shellbuckle.models import load

        extra = {"pc_ratio": load(se.model_name).classical_pc_ratio(se.model_resolved),
                 "n_rigid": 3 if se.pins_translation else 6}
        info = {"model": se.model_name, "model_params": se.model_resolved, "pc_model_over_pc0": extra["pc_ratio"]}
        if se.surface is not None:
            force = model_force(se.surface)
            params = params + (np.array(se.couplings, dtype=np.float64),)
            info["model_kernels"] = se.surface.__name__
            info["model_input_hash"] = se.surface.INPUT_HASH
    tag = ("" if kernel == "exact" else f"-{kernel}") + ("-avoid" if self_avoid else "")
    return ShellSystem(
        name=f"shell3d-{m.kind}-n{m.frequency}{tag}", force=force, params=params, x_ref=se.x0.copy(), tris=se.tris,
        kappa=1.0 / gamma, Y=1.0, nu=nu, R0=1.0,
        hessian_of=lambda x, p: se.with_pressure(p).hessian(x),
        info={"mesh": m.kind, "frequency": m.frequency, "n_vertices": m.n_vertices, "gamma": gamma, "nu": nu,
              "kernels": "generated/shell3d.py", "input_hash": _k.INPUT_HASH, **info},
        **extra,
    )
