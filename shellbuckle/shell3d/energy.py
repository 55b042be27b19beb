"""Enthalpy of the triangulated shell (kernels and assembly in generated/shell3d.py).

Units as the paper and shellbuckle.barrier.axisym: energies Y R0^2, lengths R0, pressure
Y/R0 (p > 0 compressive), kappa/(Y R0^2) = 1/gamma.  The rest state is the mesh on the
unit sphere: stretching is measured against each rest triangle and the spontaneous
curvature of each vertex is its discrete rest 2H, so the rest mesh is stress-free.

Stable interface (used by shellbuckle.simulate)::

    from shellbuckle.shell3d.mesh import icosphere, cubesphere, sphere_mesh
    from shellbuckle.shell3d.energy import ShellEnergy
    se = ShellEnergy(icosphere(8), gamma=1e4, nu=0.3, p=0.0)
    x = se.x0.copy()                  # flat float64, 3 V coordinates
    se.energy(x); se.gradient(x); e, g = se.energy_gradient(x); H = se.hessian(x)  # scipy CSR

A model (``model=`` name or folder, ``model_params=``; shellbuckle.models) adds the closed-surface energy of its
couplings beyond the paper's shell (its folder's shell3d_surface.py, derive/shell3d_surface.py: one element per
triangle) to the enthalpy, its gradient and its Hessian (the same fixed pattern: a triangle's 9 x 9 block is in it);
model None (or the paper's) runs the paper's kernels alone, bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import scipy.sparse as sps

from generated import shell3d as _k

from .mesh import Mesh


def critical_pressure(gamma: float) -> float:
    """Classical buckling pressure p_c = 4 gamma^(-1/2) in units Y/R0 (Eq. eq:pcb)."""
    return 4.0 / math.sqrt(gamma)


@numba.njit(cache=True)
def uniform_radius_estimate(nu: float, p: float) -> float:
    """Radius of the uniformly compressed sphere from the stretching energy alone, R - 1 = -p R^2 (1 - nu)/2 (units
    R0, p in Y/R0; the meridian's sphere_radius_estimate): a bracket for the exact one, and the sampler's R_p
    (compiled: the sampler's force calls it at its current pressure)."""
    R = 1.0
    for _ in range(50):
        R = 1.0 - p * R * R * (1 - nu) / 2
    return R


def rest_parameters(mesh: Mesh) -> np.ndarray:
    """Per triangle (a00, a01, a11, A0, V0): inverse rest metric, rest area, rest tetra volume."""
    v, t = mesh.vertices, mesh.triangles
    e1 = v[t[:, 1]] - v[t[:, 0]]
    e2 = v[t[:, 2]] - v[t[:, 0]]
    g11 = np.einsum("ij,ij->i", e1, e1)
    g12 = np.einsum("ij,ij->i", e1, e2)
    g22 = np.einsum("ij,ij->i", e2, e2)
    det = g11 * g22 - g12**2
    out = np.empty((t.shape[0], 5))
    out[:, 0] = g22 / det
    out[:, 1] = -g12 / det
    out[:, 2] = g11 / det
    out[:, 3] = 0.5 * np.sqrt(det)
    out[:, 4] = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])) / 6.0
    return out


class ShellEnergy:
    """Enthalpy E_S + E_B + p (V - V0) of a triangulated shell, rest state = ``mesh`` (unit sphere).

    gamma = Y R0^2/kappa (> 0), nu in (-1, 0.5], p in units Y/R0 (p > 0 compressive); ``model``, ``model_params``:
    the model whose surface energy is added (module doc; ``surface`` None: the paper's shell alone)."""

    newton_chord = True  # minimize.newton_minimize reuses a factor for chord steps (the bench's old path: False)
    surface = None  # the model's shell3d_surface module (None: the paper's shell alone)
    pins_translation = False  # the model's energy depends on r - R0 (a substrate): no translation gauge
    model_name = None  # with a model: its name and resolved parameters (records name them)
    model_resolved = None

    def __init__(self, mesh: Mesh, gamma: float, nu: float = 0.3, p: float = 0.0, model=None, model_params=None):
        if not (gamma > 0 and math.isfinite(gamma)):
            raise ValueError(f"gamma = {gamma} must be a finite number > 0")
        if not (-1 < nu <= 0.5):
            raise ValueError(f"nu = {nu} must lie in (-1, 0.5]")
        if not math.isfinite(p):
            raise ValueError(f"p = {p} must be finite")
        self.mesh = mesh
        self.gamma, self.nu, self.p = float(gamma), float(nu), float(p)
        self.inv_gamma = 1.0 / self.gamma
        self.tris = mesh.triangles
        self.tpar = rest_parameters(mesh)
        self.x0 = mesh.x()
        self.c0 = _k.mean_curvature(self.x0, self.tris)
        self.V0 = float(self.tpar[:, 4].sum())
        if model is not None or model_params:
            self._bind_model(model, model_params)

    def _bind_model(self, model, model_params):
        from shellbuckle.models import shell3d_surface

        surf = shell3d_surface(model, model_params)
        self.model_name, self.model_resolved = surf.model, surf.params
        if surf.module is not None:
            self.surface, self.pins_translation = surf.module, surf.pins_translation
            self.model_couplings = surf.couplings(self.gamma)  # c_<name> in units Y R0^2, R0
            self._anchor()

    def _anchor(self):
        """The kernel arguments at this pressure: the couplings, and for a density in RADIAL the radius R_p of the
        uniformly compressed sphere (c_r_ref: RADIAL is measured from it, derive/surface.py), the minimiser of the
        paper's enthalpy over the rest mesh scaled about the centre (R_p = 1 at p = 0)."""
        if not self.pins_translation:
            self.couplings = tuple(self.model_couplings)
            return
        from scipy.optimize import minimize_scalar

        self.R_p = 1.0
        if self.p != 0.0:
            guess = uniform_radius_estimate(self.nu, self.p)
            self.R_p = float(minimize_scalar(lambda R: _k.energy(R * self.x0, *self._args()),
                                             bracket=(guess * (1 - 1e-3), guess), method="brent", tol=1e-12).x)
        self.couplings = tuple(self.model_couplings) + (self.R_p,)

    @property
    def n_vertices(self) -> int:
        return self.mesh.n_vertices

    def with_pressure(self, p: float) -> ShellEnergy:
        other = object.__new__(ShellEnergy)
        other.__dict__.update(self.__dict__)
        other.p = float(p)
        if other.surface is not None:
            other._anchor()
        return other

    def _args(self):
        return (self.tris, self.tpar, self.c0, self.nu, self.p, self.inv_gamma)

    def energy(self, x: np.ndarray) -> float:
        """Enthalpy (units Y R0^2) at flat coordinates x (3V)."""
        if self.surface is None:
            return _k.energy(x, *self._args())
        return _k.energy(x, *self._args()) + self.surface.surface_energy(x, self.tris, self.tpar, *self.couplings)

    def energy_gradient(self, x: np.ndarray):
        """(enthalpy, gradient (3V))."""
        if self.surface is None:
            return _k.energy_gradient(x, *self._args())
        e, g = _k.energy_gradient(x, *self._args())
        es, gs = self.surface.surface_energy_gradient(x, self.tris, self.tpar, *self.couplings)
        return e + es, g + gs

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return self.energy_gradient(x)[1]

    def hessian(self, x: np.ndarray) -> sps.csr_matrix:
        """Sparse symmetric Hessian (3V x 3V, CSR with sorted indices, the mesh's fixed pattern)."""
        pat = hessian_pattern(self.mesh)
        n = x.size
        return sps.csr_matrix((self.hessian_data(x), pat.indices, pat.indptr), shape=(n, n))

    def hessian_data(self, x: np.ndarray) -> np.ndarray:
        """The Hessian's values in the fixed CSR pattern ``hessian_pattern(self.mesh)`` (no sort per call)."""
        m = self.mesh
        pat = hessian_pattern(m)
        data = _k.hessian_csr_data(x, *self._args(), m.vt_ptr, m.vt_tri, m.vt_corner, pat.slot, pat.nnz)
        if self.surface is not None:
            self.surface.surface_hessian_add(x, self.tris, self.tpar, pat.triangle_slots(self.tris), data,
                                             *self.couplings)
        return data

    def reduced(self, free: np.ndarray):
        """The Hessian restricted to the dofs ``free`` with a Cholesky factorization whose symbolic
        analysis is done once per (mesh, free set); see shellbuckle.shell3d.linalg.ReducedHessian."""
        from .linalg import ReducedHessian

        free = np.asarray(free, np.int64)
        cache = self.mesh.__dict__.setdefault("_reduced_cache", {})
        key = hash(free.tobytes())
        rh = cache.get(key)
        if rh is None or not np.array_equal(rh.free, free):
            rh = cache[key] = ReducedHessian(hessian_pattern(self.mesh), free, self.mesh)
        return rh.bind(self)

    def parts(self, x: np.ndarray) -> dict:
        """Stretching, bending, pressure work (units Y R0^2) and volume (R0^3)."""
        es, eb, vol = _k.energy_parts(x, self.tris, self.tpar, self.c0, self.nu, self.inv_gamma)
        out = {"stretch": es, "bend": eb, "pressure": self.p * (vol - self.V0), "volume": vol}
        if self.surface is not None:
            out["model"] = self.surface.surface_energy(x, self.tris, self.tpar, *self.couplings)
        return out

    def mean_curvature(self, x: np.ndarray) -> np.ndarray:
        """Discrete 2H per vertex (1/R0)."""
        return _k.mean_curvature(x, self.tris)

    def admissible(self, x: np.ndarray) -> bool:
        """No folded triangle: every Voronoi area positive and every triangle normal within 90 degrees
        of the normals of its corners.  Outside this set the cotangent energy is meaningless."""
        q = _k.vertex_sums(x, self.tris)
        if not (q[:, 6] > 0).all():
            return False
        X = x.reshape(-1, 3)
        t = self.tris
        nt = np.cross(X[t[:, 1]] - X[t[:, 0]], X[t[:, 2]] - X[t[:, 0]])
        nv = q[:, 3:6]
        return bool(all((np.einsum("ij,ij->i", nt, nv[t[:, c]]) > 0).all() for c in range(3)))

    def edge_length(self) -> float:
        """Mean rest edge length (units R0)."""
        e = self.mesh.edges()
        return float(np.linalg.norm(self.mesh.vertices[e[:, 0]] - self.mesh.vertices[e[:, 1]], axis=1).mean())

    def volume(self, x: np.ndarray) -> float:
        return _k.volume(x, self.tris)


class HessianPattern:
    """The CSR pattern (indptr, indices) of a mesh's Hessian and the slot of every hessian_coo triplet.

    The triplet order of generated.shell3d.hessian_coo depends on the topology only, so the map is
    computed once per mesh (one COO assembly and one sort) and every later Hessian is summed straight
    into the CSR values (generated.shell3d.hessian_csr_data)."""

    def __init__(self, mesh: Mesh):
        x = mesh.x()
        nv = mesh.n_vertices
        # any admissible state gives the pattern; values are irrelevant
        tpar = rest_parameters(mesh)
        c0 = np.zeros(nv)
        r, c, _ = _k.hessian_coo(x, mesh.triangles, tpar, c0, 0.3, 0.0, 1.0, mesh.vt_ptr, mesh.vt_tri,
                                 mesh.vt_corner)
        n = 3 * nv
        key = r * n + c
        uniq, slot = np.unique(key, return_inverse=True)
        self.n = n
        self.nnz = int(uniq.size)
        self.slot = slot.astype(np.int64).ravel()
        rows = uniq // n
        self.indices = (uniq % n).astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))]).astype(np.int32)
        self._tslot = None

    def triangle_slots(self, tris: np.ndarray) -> np.ndarray:
        """(T, 81) int64: the CSR slot of entry (a, b) of every triangle's 9 x 9 block (a = 3 corner + d) at
        column 9 a + b (computed on first use: a model's surface Hessian is added there)."""
        if self._tslot is None:
            n = self.n
            keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr)) * n + self.indices
            dof = (3 * tris[:, :, None] + np.arange(3)).reshape(-1, 9).astype(np.int64)
            want = (dof[:, :, None] * n + dof[:, None, :]).reshape(-1, 81)
            pos = np.searchsorted(keys, want)
            if not np.array_equal(keys[np.minimum(pos, keys.size - 1)], want):
                raise RuntimeError("a triangle's 9 x 9 block is not in the Hessian pattern")
            self._tslot = pos.astype(np.int64)
        return self._tslot


def hessian_pattern(mesh: Mesh) -> HessianPattern:
    """The mesh's HessianPattern (computed on first use, then kept on the mesh)."""
    pat = mesh.__dict__.get("_hessian_pattern")
    if pat is None:
        pat = mesh.__dict__["_hessian_pattern"] = HessianPattern(mesh)
    return pat


def rigid_modes(x: np.ndarray) -> np.ndarray:
    """Orthonormal basis (3V x 6) of the infinitesimal translations and rotations at x."""
    X = x.reshape(-1, 3)
    c = X - X.mean(axis=0)
    B = np.zeros((x.size, 6))
    for d in range(3):
        B[d::3, d] = 1.0
    for d in range(3):
        e = np.zeros(3)
        e[d] = 1.0
        B[:, 3 + d] = np.cross(e, c).ravel()
    q, _ = np.linalg.qr(B)
    return q
