"""Test-only energies for the thermal sampler; never for production (the shell is generated/shell3d.py).

Used by tests/test_simulate.py and research/simulation_checks.py.

* ``harmonic_oscillators``: H = sum_i k_i x_i^2 / 2 -- BAOAB samples its configurations
  exactly (any stable dt), so equipartition <k_i x_i^2> = kT is a sharp check of the
  integrator and of the random numbers.
* ``spring_shell``: a Hookean spring network on a triangulated sphere plus p V
  (V the enclosed volume), a nonlinear closed surface with 6 rigid zero modes, to
  check equipartition per Hessian eigenmode and reproducibility on a mesh.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def harmonic_force(x, grad, pressure, params):
    k = params[0]
    H = 0.0
    for i in range(x.size):
        grad[i] = k[i] * x[i]
        H += 0.5 * k[i] * x[i] * x[i]
    return H


def harmonic_oscillators(stiffness):
    """(force, params) of independent oscillators with the given stiffnesses."""
    return harmonic_force, (np.asarray(stiffness, dtype=np.float64),)


@numba.njit(cache=True)
def spring_shell_force(x, grad, pressure, params):
    edges, rest, k, tris = params
    for i in range(x.size):
        grad[i] = 0.0
    H = 0.0
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        dx = x[3 * a] - x[3 * b]
        dy = x[3 * a + 1] - x[3 * b + 1]
        dz = x[3 * a + 2] - x[3 * b + 2]
        d = np.sqrt(dx * dx + dy * dy + dz * dz)
        s = d - rest[e]
        H += 0.5 * k * s * s
        f = k * s / d
        grad[3 * a] += f * dx
        grad[3 * a + 1] += f * dy
        grad[3 * a + 2] += f * dz
        grad[3 * b] -= f * dx
        grad[3 * b + 1] -= f * dy
        grad[3 * b + 2] -= f * dz
    V = 0.0
    for t in range(tris.shape[0]):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        ax, ay, az = x[3 * a], x[3 * a + 1], x[3 * a + 2]
        bx, by, bz = x[3 * b], x[3 * b + 1], x[3 * b + 2]
        cx, cy, cz = x[3 * c], x[3 * c + 1], x[3 * c + 2]
        V += (ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)) / 6.0
        w = pressure / 6.0
        grad[3 * a] += w * (by * cz - bz * cy)
        grad[3 * a + 1] += w * (bz * cx - bx * cz)
        grad[3 * a + 2] += w * (bx * cy - by * cx)
        grad[3 * b] += w * (cy * az - cz * ay)
        grad[3 * b + 1] += w * (cz * ax - cx * az)
        grad[3 * b + 2] += w * (cx * ay - cy * ax)
        grad[3 * c] += w * (ay * bz - az * by)
        grad[3 * c + 1] += w * (az * bx - ax * bz)
        grad[3 * c + 2] += w * (ax * by - ay * bx)
    return H + pressure * V


def spring_shell(frequency: int = 2, k: float = 1.0, radius: float = 1.0):
    """(force, params, x0, triangles) of a spring network at rest on the icosphere of this frequency."""
    from shellbuckle.shell3d.mesh import icosphere

    m = icosphere(frequency)
    verts, tris = radius * m.vertices, m.triangles
    edges = m.edges().astype(np.int64)
    rest = np.linalg.norm(verts[edges[:, 0]] - verts[edges[:, 1]], axis=1)
    return spring_shell_force, (edges, rest, float(k), tris), verts.ravel().copy(), tris
