"""Constrained minima of the triangulated shell: the gauge, the compressed sphere, the indentation sweep.

Rigid-body modes are removed by a gauge: the mesh is rotated so that a chosen vertex N sits at
the north pole and its antipode S (both meshes are centrally symmetric) at the south pole; S is
fixed (3 translations), N moves only along z (2 rotations), and the vertex E nearest to the
+x axis keeps its y (rotation about z).  These six pins fix the gauge and cost no energy.
The pole-distance constraint of the paper (Sec. III.E) additionally fixes z_N, i.e. the
indentation zeta = d_sphere - (z_N - z_S), exactly as the axisymmetric solver does.

Minimisation is Newton's method on the generated sparse Hessian, factorised by CHOLMOD; where
the Hessian is not positive definite a multiple of the identity is added (Levenberg) and
the step is line searched on the energy.  Every accepted minimum passes the second-order check:
the reduced Hessian (free degrees of freedom) has a Cholesky factorization, i.e. no negative
eigenvalue; a state that fails is flagged (``NewtonResult.second_order`` False), never silently
accepted.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .energy import ShellEnergy, critical_pressure
from .mesh import Mesh


def rotation_to_pole(v: np.ndarray) -> np.ndarray:
    """Rotation matrix taking the unit vector v to +z (Rodrigues)."""
    v = v / np.linalg.norm(v)
    ez = np.array([0.0, 0.0, 1.0])
    c = float(v @ ez)
    if c > 1 - 1e-15:
        return np.eye(3)
    if c < -1 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(v, ez)
    s = np.linalg.norm(k)
    k /= s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def regular_pole_vertex(mesh: Mesh) -> int:
    """The vertex farthest from every disclination (a regular, sixfold vertex); of the symmetry-equivalent
    vertices that tie (20 to 60 on the icosahedral mesh, equal to 1e-16) the one of smallest index.  argmin alone
    picked among them by the last bit of a BLAS product, i.e. by the machine (docs/notes/shapes/, "A suite that
    passes on any machine")."""
    d = mesh.vertices[mesh.disclinations()]
    dist = (mesh.vertices @ d.T).max(axis=1)  # cos of the angle to the nearest disclination
    return int(np.flatnonzero(dist <= dist.min() + 1e-9)[0])


def oriented(mesh: Mesh, pole: str | int = "regular") -> Mesh:
    """The mesh rotated so that the pole vertex ('regular', 'disclination' or an index) is at +z."""
    if pole == "regular":
        iv = regular_pole_vertex(mesh)
    elif pole == "disclination":
        iv = int(mesh.disclinations()[0])
    elif isinstance(pole, (int, np.integer)):
        iv = int(pole)
    else:
        raise ValueError(f"pole = {pole!r} must be 'regular', 'disclination' or a vertex index")
    Rm = rotation_to_pole(mesh.vertices[iv])
    v = mesh.vertices @ Rm.T
    return Mesh(v, mesh.triangles, mesh.kind, mesh.frequency)


@dataclass
class Gauge:
    """The pinned dofs: S fixed, N on the z axis, E in the xz plane (translations and rotations); with
    ``pins_translation`` (a model whose energy fixes the centre, r - R0: a substrate) N on the axis and E in the
    xz plane only (the rotations about the centre)."""

    north: int
    south: int
    east: int
    pins_translation: bool = False

    def fixed(self, constrain_pole: bool) -> np.ndarray:
        f = [3 * self.south, 3 * self.south + 1, 3 * self.south + 2, 3 * self.north, 3 * self.north + 1,
             3 * self.east + 1]
        if self.pins_translation:
            f = f[3:]
        if constrain_pole:
            f.append(3 * self.north + 2)
        return np.array(sorted(f), np.int64)


def gauge_of(mesh: Mesh, pins_translation: bool = False) -> Gauge:
    v = mesh.vertices
    n = int(np.argmax(v[:, 2]))
    s = int(np.argmin(v[:, 2]))
    if np.linalg.norm(v[n] + v[s]) > 1e-9 or abs(v[n, 2] - 1) > 1e-9:
        raise ValueError("mesh must be oriented with a vertex at the north pole and its antipode (see oriented())")
    key = v[:, 0] - 10 * np.abs(v[:, 2])
    e = int(np.flatnonzero(key >= key.max() - 1e-9)[0])  # ties (none on the meshes used) by index, not by rounding
    return Gauge(n, s, e, bool(pins_translation))


def gauge_for(se: ShellEnergy) -> Gauge:
    """The gauge of ``se``'s mesh for its energy (gauge_of; no translation pinned if the model fixes the centre)."""
    return gauge_of(se.mesh, se.pins_translation)


@dataclass
class NewtonResult:
    x: np.ndarray = field(repr=False)
    energy: float
    gnorm: float
    iterations: int
    converged: bool
    second_order: bool  # reduced Hessian positive definite (no negative eigenvalue)
    seconds: float
    factorizations: int = 0


def _chord_steps(se: ShellEnergy, F, x, e, g, free, gtol, max_step, shrink=0.25, maxit=4):
    """Newton steps with the last Cholesky factor F (a solve and a gradient each, no assembly or
    factorization), accepted while each cuts the free gradient's max-norm ``shrink``-fold, decreases
    the energy and keeps every triangle unfolded.  The final second-order check is unaffected."""
    for _ in range(maxit):
        gf = g[free]
        gn = float(np.abs(gf).max())
        if gn < gtol:
            break
        d = -F.solve(gf)
        if float(np.abs(d).max()) > max_step:
            break
        xt = x.copy()
        xt[free] += d
        if not se.admissible(xt):
            break
        et, gt = se.energy_gradient(xt)
        if not (float(np.abs(gt[free]).max()) < shrink * gn and et <= e + 1e-4 * float(gf @ d)):
            break
        x, e, g = xt, et, gt
    return x, e, g


def newton_minimize(se: ShellEnergy, x: np.ndarray, fixed: np.ndarray, gtol: float | None = None,
                    maxit: int = 200) -> NewtonResult:
    """Minimise the enthalpy over the free dofs (``fixed`` dofs keep their values in ``x``).

    gtol is the max-norm of the free gradient (default 1e-10 / gamma: well below the bending
    forces at the mesh scale).  Steps are capped at 0.3 mean edge lengths (max-norm) and never
    fold a triangle (ShellEnergy.admissible).  Returns the last state with its flags."""
    t0 = time.perf_counter()
    x = np.array(x, float)
    free = np.setdiff1d(np.arange(x.size), fixed)
    gtol = gtol if gtol is not None else 1e-10 * max(se.inv_gamma, 1e-6)
    max_step = 0.3 * se.edge_length()
    system = se.reduced(free)  # fixed pattern, one symbolic Cholesky analysis per (mesh, free set)
    e, g = se.energy_gradient(x)
    mu = 0.0
    nfac = 0
    it = 0
    converged = False
    for it in range(1, maxit + 1):  # noqa: B007 - the count is returned after the loop
        gf = g[free]
        gn = float(np.abs(gf).max())
        if gn < gtol:
            converged = True
            break
        H = system.at(x)
        scale = float(abs(H.diagonal()).mean())
        while True:
            F = H.cholesky(mu)
            nfac += 1
            if F is not None:
                break
            mu = max(10 * mu, 1e-8 * scale)
        d = -F.solve(gf)
        slope = float(gf @ d)
        dmax = float(np.abs(d).max())
        t = min(1.0, max_step / dmax) if dmax > 0 else 1.0
        accepted = False
        for _ in range(40):
            xt = x.copy()
            xt[free] += t * d
            if not se.admissible(xt):
                t *= 0.5
                continue
            et, gt = se.energy_gradient(xt)
            if et <= e + 1e-4 * t * slope or (abs(et - e) <= 1e-13 * max(abs(e), 1e-300)
                                                and np.abs(gt[free]).max() < gn):
                accepted = True
                break
            t *= 0.5
        if not accepted:
            mu = max(10 * mu, 1e-6 * scale)
            continue
        x, e, g = xt, et, gt
        if t == 1.0 and mu == 0.0 and se.newton_chord:  # Newton's region: chord steps with this factor
            x, e, g = _chord_steps(se, F, x, e, g, free, gtol, max_step)
        mu = mu / 10 if t == 1.0 else mu
        if mu < 1e-12 * scale:
            mu = 0.0
    gn = float(np.abs(g[free]).max())
    pd = system.at(x).cholesky() is not None
    return NewtonResult(x, float(e), gn, it, converged, pd, time.perf_counter() - t0, nfac)


def compressed_sphere(se: ShellEnergy, gauge: Gauge) -> NewtonResult:
    """The metastable, uniformly compressed sphere at se.p (gauge pins only; scaled about S, or about the centre
    when the gauge pins no translation)."""
    from scipy.optimize import minimize_scalar

    x0 = se.x0
    south = np.zeros(3) if gauge.pins_translation else x0[3 * gauge.south:3 * gauge.south + 3].copy()

    def scaled(R):
        return (south + R * (x0.reshape(-1, 3) - south)).ravel()

    r = minimize_scalar(lambda R: se.energy(scaled(R)), bounds=(0.5, 1.5), method="bounded",
                        options={"xatol": 1e-12})
    return newton_minimize(se, scaled(r.x), gauge.fixed(False), maxit=50)


@dataclass
class SweepPoint:
    zeta: float
    F: float  # F(zeta) - F(0), units Y R0^2
    force: float  # reaction force dF/dzeta on the pole, units Y R0
    converged: bool
    second_order: bool
    iterations: int
    x: np.ndarray = field(repr=False)


def constrained_minimum(se: ShellEnergy, gauge: Gauge, x_start: np.ndarray, zN: float,
                        maxit: int = 200) -> NewtonResult:
    """Minimum at pole height z_N (S fixed), started from x_start with its pole moved to z_N."""
    x = x_start.copy()
    x[3 * gauge.north + 2] = zN
    return newton_minimize(se, x, gauge.fixed(True), maxit=maxit)


@dataclass
class MeshBarrier:
    """Constrained barrier of one dimple at the pole: max_zeta of F(zeta) - F(0) (Newton at fixed zeta)."""

    F_B: float
    zeta_B: float
    points: list
    x_sphere: np.ndarray = field(repr=False)
    x_barrier: np.ndarray = field(repr=False)
    E_sphere: float = 0.0
    all_second_order: bool = True
    seconds: float = 0.0


def pole_barrier(se: ShellEnergy, gauge: Gauge, zeta_step: float, zeta_max: float = 1.0, xtol: float = 1e-9,
                 sphere: NewtonResult | None = None) -> MeshBarrier:
    """Sweep zeta upward from the compressed sphere until the reaction force changes sign, then
    locate the force-free point (the maximum of F) by Brent's method on the force."""
    from scipy.optimize import brentq

    t0 = time.perf_counter()
    sph = sphere or compressed_sphere(se, gauge)
    if not (sph.converged and sph.second_order):
        raise RuntimeError(f"compressed sphere not a converged minimum (|g| = {sph.gnorm:.2e}, "
                           f"second order {sph.second_order}) at p = {se.p}")
    zN0 = sph.x[3 * gauge.north + 2]
    fz = 3 * gauge.north + 2
    pts = [SweepPoint(0.0, 0.0, 0.0, True, True, 0, sph.x)]
    states = {0.0: sph.x}

    def solve(zeta, start):
        r = constrained_minimum(se, gauge, start, zN0 - zeta)
        g = se.gradient(r.x)
        # F(zeta) = E(x(zeta)); dF/dzeta = -dE/dz_N
        pt = SweepPoint(zeta, r.energy - sph.energy, -float(g[fz]), r.converged, r.second_order, r.iterations, r.x)
        return pt

    zeta = 0.0
    bracket = None
    while zeta < zeta_max:
        zeta += zeta_step
        pt = solve(zeta, pts[-1].x)
        pts.append(pt)
        states[zeta] = pt.x
        if len(pts) > 2 and pts[-1].force < 0 < pts[-2].force:
            bracket = (pts[-2], pts[-1])
            break
    if bracket is None:
        raise RuntimeError(f"no force-free point up to zeta = {zeta_max} (p = {se.p})")
    a, b = bracket
    cache = {}

    def force(z):
        start = a.x if abs(z - a.zeta) < abs(z - b.zeta) else b.x
        cache[z] = solve(z, start)
        return cache[z].force

    zB = brentq(force, a.zeta, b.zeta, xtol=xtol)
    best = cache.get(zB) or solve(zB, a.x)
    pts.append(best)
    pts.sort(key=lambda q: q.zeta)
    return MeshBarrier(best.F, zB, pts, sph.x, best.x, sph.energy,
                       all(q.second_order for q in pts), time.perf_counter() - t0)


def pogorelov_zeta(gamma: float, p_ratio: float) -> float:
    """Rough zeta_B (Pogorelov, units R0) for the step of the sweep, as the axisymmetric solver."""
    from ..barrier.axisym import pogorelov_zeta_estimate

    return pogorelov_zeta_estimate(gamma, p_ratio)


def p_of(gamma: float, p_ratio: float) -> float:
    return p_ratio * critical_pressure(gamma)


__all__ = [
    "Gauge",
    "MeshBarrier",
    "NewtonResult",
    "compressed_sphere",
    "constrained_minimum",
    "gauge_for",
    "gauge_of",
    "newton_minimize",
    "oriented",
    "pole_barrier",
]
