"""Normal-displacement spectrum <|f_lm|^2> of a triangulated sphere and its harmonic theories.

Normalisation.  f_i = |x_i - c| - R_ref is the radial displacement of vertex i
(c the area-weighted centroid), projected on real orthonormal spherical harmonics
on the unit sphere with vertex quadrature weights w_i (sum 4 pi):

    f_lm = sum_i w_i f_i Y_lm(Omega_i)    (Omega_i: the vertex's reference direction),

so that int dA f^2 = R0^2 sum_lm f_lm^2.  The harmonic enthalpy per mode is
(1/2) R0^2 D(l) f_lm^2, hence

    D(l) = kB T / (R0^2 <f_lm^2>),

the sphere version of Eq. (eq:DRq), D_R(q) = kB T/(A G(q)) with A = 4 pi R0^2 and
the flat Fourier amplitude f_q = f_lm / sqrt(4 pi).  The reference directions make
f_i a Lagrangian field: rigid rotations of the shell leave it unchanged.

Harmonic theories (docs/notes/simulation/ derives them):

* ``sphere_kernel``: linear thin-shell theory of the whole sphere, in-plane modes
  integrated out, prestress of the pressure included:
      D(l) = kappa (L-2)(L-2+b)/R0^4 - (p R0/2)(L-2)/R0^2 + (Y/R0^2)(L-2)/(L-1+nu),  L = l(l+1),
  b = 0 for a bending energy (kappa/2)(2H - 2/R0)^2 (Helfrich with the sphere's spontaneous
  curvature), b = 2 for (kappa/2)(2H)^2 (no spontaneous curvature);
* ``shallow_kernel``: the shallow-shell kernel of Eq. (eq:Gff),
      D(q) = kappa q^4 - p R0 q^2/2 + Y/R0^2 with q^2 = l(l+1)/R0^2;
* ``discrete_spectrum``: the exact harmonic theory of the triangulated model itself:
  <f_k^2> = kB T (C H^+ C^T)_kk with H the Hessian of the enthalpy at its minimum and C
  the linearised map x -> f_lm (rigid modes drop out of C).
"""

from __future__ import annotations

import numpy as np


def modes(l_max: int, l_min: int = 0):
    """(l, m) arrays of the real harmonics with l_min <= l <= l_max, m = -l..l."""
    ls, ms = [], []
    for l in range(l_min, l_max + 1):
        for m in range(-l, l + 1):
            ls.append(l)
            ms.append(m)
    return np.array(ls), np.array(ms)


def real_harmonics(l_max: int, directions: np.ndarray, l_min: int = 0) -> np.ndarray:
    """Y_lm(Omega_i) (modes x points) of the real orthonormal harmonics at unit vectors directions (N, 3)."""
    from scipy.special import sph_harm_y

    d = np.asarray(directions, float)
    d = d / np.linalg.norm(d, axis=1)[:, None]
    theta = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    phi = np.arctan2(d[:, 1], d[:, 0])
    ls, ms = modes(l_max, l_min)
    out = np.empty((ls.size, d.shape[0]))
    for k, (l, m) in enumerate(zip(ls, ms)):
        y = sph_harm_y(l, abs(m), theta, phi)
        if m == 0:
            out[k] = y.real
        elif m > 0:
            out[k] = np.sqrt(2.0) * (-1.0) ** abs(m) * y.real
        else:
            out[k] = np.sqrt(2.0) * (-1.0) ** abs(m) * y.imag
    return out


def vertex_weights(x_ref: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Barycentric vertex areas of the mesh projected on the unit sphere, scaled to sum 4 pi."""
    p = np.asarray(x_ref, float).reshape(-1, 3)
    p = p / np.linalg.norm(p, axis=1)[:, None]
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    w = np.zeros(p.shape[0])
    for j in range(3):
        np.add.at(w, tris[:, j], area / 3.0)
    return w * (4.0 * np.pi / w.sum())


class Projector:
    """x (flat 3N) -> f_lm for l_min <= l <= l_max on a mesh with reference positions x_ref."""

    def __init__(self, x_ref, tris, l_max: int, R_ref: float = 1.0, l_min: int = 0):
        self.x_ref = np.asarray(x_ref, float).reshape(-1, 3)
        self.w = vertex_weights(self.x_ref, tris)
        self.l, self.m = modes(l_max, l_min)
        self.l_max, self.l_min = int(l_max), int(l_min)
        self.R_ref = float(R_ref)
        self.B = real_harmonics(l_max, self.x_ref, l_min) * self.w[None, :]

    def radial(self, x):
        p = np.asarray(x, float).reshape(-1, 3)
        c = self.w @ p / self.w.sum()
        return np.linalg.norm(p - c, axis=1) - self.R_ref

    def __call__(self, x) -> np.ndarray:
        return self.B @ self.radial(x)

    def gram_error(self) -> float:
        """max |sum_i w_i Y_k Y_k' - delta_kk'|: how far the quadrature is from orthonormal at l <= l_max."""
        Y = self.B / self.w[None, :]
        return float(np.abs(self.B @ Y.T - np.eye(Y.shape[0])).max())

    def linear_map(self, x) -> np.ndarray:
        """C = d f_lm / d x at x (modes x 3N): radial unit vectors, with the centroid's shift subtracted."""
        p = np.asarray(x, float).reshape(-1, 3)
        W = self.w.sum()
        c = self.w @ p / W
        rhat = (p - c) / np.linalg.norm(p - c, axis=1)[:, None]
        n = p.shape[0]
        J = np.zeros((n, 3 * n))
        for a in range(3):
            J[np.arange(n), 3 * np.arange(n) + a] = rhat[:, a]
        # centroid: d f_i / d x_j = rhat_i (delta_ij - w_j / W)
        J -= (rhat[:, None, :] * (self.w / W)[None, :, None]).reshape(n, 3 * n)
        return self.B @ J

    def per_l(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(l, mean over m of values) for values per mode (e.g. f_lm^2)."""
        ls = np.arange(self.l_min, self.l_max + 1)
        return ls, np.array([values[..., self.l == l].mean(axis=-1) for l in ls]).T


def sphere_kernel(l, kappa, Y, nu, p, R0=1.0, b=0.0):
    """D(l) of the linear thin-shell theory of the sphere (module docstring), enthalpy per R0^2 f_lm^2 / 2."""
    L = np.asarray(l, float) * (np.asarray(l, float) + 1.0)
    return (kappa * (L - 2.0) * (L - 2.0 + b) / R0**4 - 0.5 * p * R0 * (L - 2.0) / R0**2
            + Y / R0**2 * (L - 2.0) / (L - 1.0 + nu))


def shallow_kernel(l, kappa, Y, p, R0=1.0):
    """Eq. (eq:Gff) denominator kappa q^4 - p R0 q^2/2 + Y/R0^2 at q^2 = l(l+1)/R0^2."""
    q2 = np.asarray(l, float) * (np.asarray(l, float) + 1.0) / R0**2
    return kappa * q2 * q2 - 0.5 * p * R0 * q2 + Y / R0**2


def numerical_hessian(force, params, x, pressure, eps=1e-6) -> np.ndarray:
    """Symmetrised central-difference Hessian of the enthalpy from its gradient kernel."""
    x = np.asarray(x, float)
    n = x.size
    H = np.empty((n, n))
    gp, gm = np.zeros(n), np.zeros(n)
    xp = x.copy()
    for j in range(n):
        xp[j] = x[j] + eps
        force(xp, gp, pressure, params)
        xp[j] = x[j] - eps
        force(xp, gm, pressure, params)
        xp[j] = x[j]
        H[:, j] = (gp - gm) / (2 * eps)
    return 0.5 * (H + H.T)


def discrete_spectrum(hessian, x_min, projector: Projector, kT: float = 1.0, n_zero: int = 6):
    """<f_lm^2> per mode of the harmonic approximation of the model at its minimum x_min.

    hessian: the (dense or sparse) Hessian of the enthalpy at x_min.
    Returns (variances per mode, Hessian eigenvalues).  The n_zero smallest |eigenvalues|
    (rigid translations and rotations) are dropped.
    """
    H = hessian.toarray() if hasattr(hessian, "toarray") else np.asarray(hessian)
    lam, V = np.linalg.eigh(0.5 * (H + H.T))
    order = np.argsort(np.abs(lam))
    keep = np.sort(order[n_zero:])
    C = projector.linear_map(x_min) @ V[:, keep]
    var = kT * (C * C / lam[keep][None, :]).sum(axis=1)
    return var, lam


def minimize_enthalpy(force, params, x0, pressure, gtol=1e-10, maxiter=20000):
    """The local minimum of H near x0 (L-BFGS), returned flat."""
    from scipy.optimize import minimize

    g = np.zeros(np.asarray(x0).size)

    def fun(x):
        e = force(x, g, pressure, params)
        return e, g.copy()

    res = minimize(fun, np.asarray(x0, float), jac=True, method="L-BFGS-B",
                   options={"gtol": gtol, "ftol": 1e-16, "maxiter": maxiter, "maxcor": 30})
    return res.x


def discrete_spectrum_sparse(hessian, x_min, projector: Projector, kT: float = 1.0):
    """As discrete_spectrum, for large meshes: sparse LU of the Hessian with the 6 rigid modes pinned.

    Six coordinates (3 of the top vertex, 2 of the bottom one, 1 of the one furthest along x)
    are fixed, which removes translations and rotations; since every row of C is orthogonal
    to the rigid modes, c^T H^+ c = c_r^T H_r^-1 c_r on the remaining coordinates.
    """
    import scipy.sparse as sps
    from scipy.sparse.linalg import splu

    p = np.asarray(x_min, float).reshape(-1, 3)
    top, bottom, side = int(np.argmax(p[:, 2])), int(np.argmin(p[:, 2])), int(np.argmax(p[:, 0]))
    pinned = [3 * top, 3 * top + 1, 3 * top + 2, 3 * bottom, 3 * bottom + 1, 3 * side + 1]
    free = np.setdiff1d(np.arange(p.size), pinned)
    H = sps.csc_matrix(hessian)
    lu = splu(H[free][:, free].tocsc())
    C = projector.linear_map(x_min)
    Y = lu.solve(np.ascontiguousarray(C[:, free].T))
    return kT * np.einsum("ij,ji->i", C[:, free], Y)
