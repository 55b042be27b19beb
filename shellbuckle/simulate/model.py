"""The production shell for the sampler: generated/shell3d.py kernels (i13's ShellEnergy), nothing retyped.

Units are those of shellbuckle.shell3d.energy: lengths R0, energies Y R0^2, pressure Y/R0
(p > 0 compressive), kappa = 1/gamma.  Hence (Eq. eq:barT, eq:pcb)

    kB T = Tbar gamma^(-3/2),   p_c(0) = 4 gamma^(-1/2),

and the enthalpy is E_stretch + E_bend + p (V - V0) with the rest mesh stress-free
(spontaneous curvature = discrete rest 2H of each vertex).
"""

from __future__ import annotations

import numba

from generated import shell3d as _k
from shellbuckle.simulate.run import ShellSystem


@numba.njit(cache=False)
def shell_force(x, grad, pressure, params):
    """Force protocol of langevin.py on generated/shell3d.energy_gradient.

    Not cached on purpose: a cached caller would not notice a regenerated kernel.
    """
    tris, tpar, c0, nu, inv_gamma = params
    e, g = _k.energy_gradient(x, tris, tpar, c0, nu, pressure, inv_gamma)
    for i in range(x.size):
        grad[i] = g[i]
    return e


def shell_system(gamma: float, nu: float = 1.0 / 3.0, mesh: str = "ico", n_vertices: int = 642) -> ShellSystem:
    """The triangulated shell of about n_vertices vertices (mesh 'ico' or 'cube') at Foeppl-von Karman gamma."""
    from shellbuckle.shell3d.energy import ShellEnergy
    from shellbuckle.shell3d.mesh import sphere_mesh

    m = sphere_mesh(mesh, n_vertices)
    se = ShellEnergy(m, gamma=gamma, nu=nu, p=0.0)
    params = (se.tris, se.tpar, se.c0, se.nu, se.inv_gamma)
    return ShellSystem(
        name=f"shell3d-{m.kind}-n{m.frequency}", force=shell_force, params=params, x_ref=se.x0.copy(), tris=se.tris,
        kappa=1.0 / gamma, Y=1.0, nu=nu, R0=1.0,
        hessian_of=lambda x, p: se.with_pressure(p).hessian(x),
        info={"mesh": m.kind, "frequency": m.frequency, "n_vertices": m.n_vertices, "gamma": gamma, "nu": nu,
              "kernels": "generated/shell3d.py", "input_hash": _k.INPUT_HASH},
    )
