"""The axisymmetric shell on its meridian: the model (Shell), banded Newton, the compressed sphere, the linear p_c.

Kernels in generated/axisym_shell.py (derive/axisym.py); units and parameters as in shellbuckle/barrier/axisym.py,
which traces the barrier on this solver.  A model (``model=`` name or folder, ``model_params=``) adds the surface
energy of its couplings beyond the paper's shell (its folder's axisym_surface.py, shellbuckle.models.axisym_surface)
on the same unknowns and banded layout; model None (or the paper's) runs the paper's kernels alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, eig_banded, solve_banded, solveh_banded

from generated import axisym_shell as _k

BW = _k.HESS_BANDWIDTH


def critical_pressure(gamma: float) -> float:
    """Classical buckling pressure p_c = 4 gamma^(-1/2) in units of Y/R0 (Eq. eq:pcb)."""
    return 4.0 / math.sqrt(gamma)


def elastic_length(gamma: float) -> float:
    """Elastic (bending-stretching) length gamma^(-1/4) in units of R0."""
    return gamma**-0.25


# ---------------------------------------------------------------------------------
# Mesh and model
# ---------------------------------------------------------------------------------


def uniform_nodes(n_elements: int) -> np.ndarray:
    """Reference arc lengths s0 = 0..pi, uniform.

    Graded meshes (fine over the dimple, coarse elsewhere) were tried and lose: the barrier
    is a small difference of global energies (it involves the relaxation of the whole
    sphere's compression), so O(h^2) errors of the coarse region's compliance enter F_B
    amplified by F(0)/F_B ~ 50 (docs/notes/axisym-barrier.md)."""
    if n_elements < 8:
        raise ValueError(f"n_elements = {n_elements} must be >= 8")
    return np.linspace(0.0, math.pi, n_elements + 1)


def default_elements(gamma: float) -> int:
    """Coarse-mesh element count: ~14 elements per elastic length, at least 200."""
    return int(max(200, 50 * math.ceil(14 * math.pi / elastic_length(gamma) / 50)))


@dataclass
class Shell:
    """Discrete shell: reference meridian, element data, material and load."""

    gamma: float
    nu: float
    p: float  # units Y/R0
    s0: np.ndarray
    model: str | None = None  # a model name or folder (shellbuckle.models); None: the paper's shell
    model_params: dict | None = None

    def __post_init__(self):
        if not (self.gamma > 0):
            raise ValueError(f"gamma = {self.gamma} must be > 0")
        if not (-1 < self.nu < 0.5 + 1e-12):
            raise ValueError(f"nu = {self.nu} must lie in (-1, 0.5]")
        s0 = np.asarray(self.s0, float)
        self.r_ref = np.sin(s0)
        self.r_ref[0] = self.r_ref[-1] = 0.0
        self.z_ref = np.cos(s0)
        self.x_ref = np.empty(2 * s0.size)
        self.x_ref[0::2], self.x_ref[1::2] = self.r_ref, self.z_ref
        dr, dz = np.diff(self.r_ref), np.diff(self.z_ref)
        self.L0 = np.hypot(dr, dz)
        self.rm0 = 0.5 * (self.r_ref[1:] + self.r_ref[:-1])
        self.dV0 = np.pi / 3 * (self.z_ref[:-1] - self.z_ref[1:]) * (
            self.r_ref[:-1] ** 2 + self.r_ref[:-1] * self.r_ref[1:] + self.r_ref[1:] ** 2)
        # spontaneous curvature: the discrete 2H of the reference sphere (= 2/R0 + O(h^2)),
        # so that the undeformed polygon is exactly stress- and moment-free
        self.c0 = _k.mean_curvature_sum(self.x_ref)
        self.inv_gamma = 1.0 / self.gamma
        self.n_nodes = s0.size
        self.surface = None  # the model's surface kernels (None: the paper's shell alone)
        if self.model is not None:
            self._bind_model()

    def _bind_model(self):
        from shellbuckle.models import axisym_surface

        surf = axisym_surface(self.model, self.model_params)
        self.model_name, self.model_resolved = surf.model, surf.params
        if surf.module is None:
            return
        self.surface, self.pins_translation = surf.module, surf.pins_translation
        # reference distance of each chord midpoint from the centre: rho_e = 0 on the reference polygon
        self.d0 = np.hypot(self.rm0, 0.5 * (self.z_ref[1:] + self.z_ref[:-1]))
        self.surface_args = (self.L0, self.rm0, self.dV0, self.d0) + surf.couplings(self.gamma)
        self.surface_bw = int(surf.module.SURFACE_BANDWIDTH)
        if self.surface_bw > BW:
            raise ValueError(f"model surface bandwidth {self.surface_bw} > the shell's {BW}")

    def args(self):
        return (self.L0, self.rm0, self.dV0, self.c0, float(self.nu), float(self.p), self.inv_gamma)

    def energy(self, x) -> float:
        if self.surface is None:
            return _k.energy(x, *self.args())
        return _k.energy(x, *self.args()) + self.surface.surface_energy(x, *self.surface_args)

    def egh(self, x):
        if self.surface is None:
            return _k.energy_gradient_hessian(x, *self.args())
        e, g, ab = _k.energy_gradient_hessian(x, *self.args())
        es, gs, abs_ = self.surface.surface_energy_gradient_hessian(x, *self.surface_args)
        ab[BW - self.surface_bw:] += abs_  # upper form: row u + i - j holds H[i, j]; the same offsets
        return e + es, g + gs, ab

    def with_pressure(self, p):
        s = Shell.__new__(Shell)
        s.__dict__.update(self.__dict__)
        s.p = p
        return s

    def fixed_dofs(self, constrain_north: bool) -> np.ndarray:
        """r = 0 at both poles, z fixed at the south pole (unless the model fixes the centre), optionally z at the
        north pole."""
        n = self.n_nodes
        f = [0, 2 * n - 2, 2 * n - 1]
        if self.surface is not None and self.pins_translation:
            f.remove(2 * n - 1)  # the model's energy fixes the centre (r - R0): no translation to hold
        if constrain_north:
            f.append(1)
        return np.array(sorted(f))

    def uniform_sphere(self, R: float) -> np.ndarray:
        """Reference scaled by R about the (fixed) south pole (about the centre if the model fixes the centre)."""
        x = self.x_ref.copy()
        x[0::2] *= R
        x[1::2] = -1.0 + R * (self.z_ref + 1.0)
        if self.surface is not None and self.pins_translation:
            x[1::2] = R * self.z_ref
        return x


def _dirichlet(g, ab, fixed, diag=1.0):
    g = g.copy()
    g[fixed] = 0.0
    ab = ab.copy()
    m = ab.shape[1]
    for j in fixed:
        for k in range(1, BW + 1):
            if j - k >= 0:
                ab[BW - k, j] = 0.0  # H[j-k, j]
            if j + k < m:
                ab[BW - k, j + k] = 0.0  # H[j, j+k]
        ab[BW, j] = diag
    return g, ab


def _sym_to_general(ab):
    """Symmetric upper banded -> general (l = u = BW) banded for solve_banded."""
    m = ab.shape[1]
    full = np.zeros((2 * BW + 1, m))
    full[: BW + 1] = ab
    for k in range(1, BW + 1):
        full[BW + k, : m - k] = ab[BW - k, k:]
    return full


@dataclass
class NewtonStats:
    iterations: int = 0
    solves: int = 0
    shifted: int = 0
    last_pd: bool = True  # the last Newton step's Hessian was positive definite (a minimum)


class NewtonFailure(RuntimeError):
    pass


def newton(shell: Shell, x0, fixed, mode="min", tol=1e-26, maxit=60, stats: NewtonStats | None = None,
           trace: list | None = None):
    """Minimise (mode='min': Cholesky with Levenberg shift and Armijo backtracking) or find a
    critical point (mode='critical': plain Newton, LU) of the energy with ``fixed`` DOFs held.

    Converged when the Newton decrement -g.dx is below ``tol`` (units (Y R0^2)); the energy
    error is then ~ tol/2.  Returns (x, E, g) with g the unconstrained gradient."""
    x = x0.copy()
    stats = stats if stats is not None else NewtonStats()
    dec_prev = float("inf")
    for _it in range(maxit):
        E, g, ab = shell.egh(x)
        gf, abf = _dirichlet(g, ab, fixed, diag=max(1.0, float(np.max(ab[BW]))))
        if mode == "critical":
            dx = -solve_banded((BW, BW), _sym_to_general(abf), gf)
        else:
            shift, dmax = 0.0, float(np.max(abf[BW]))
            stats.last_pd = True
            while True:
                try:
                    a2 = abf.copy()
                    a2[BW] += shift
                    dx = -solveh_banded(a2, gf, lower=False, check_finite=False)
                    break
                except LinAlgError:
                    shift = max(1e-10 * dmax, 4 * shift)
                    stats.shifted += 1
                    stats.last_pd = False
                    if shift > dmax:
                        raise NewtonFailure("Hessian shift exceeded the diagonal scale") from None
        stats.solves += 1
        stats.iterations += 1
        dec = -float(gf @ dx)
        if trace is not None:
            trace.append((dec, shift if mode == "min" else 0.0))
        if not np.isfinite(dec):
            raise NewtonFailure("non-finite Newton step")
        if mode == "critical" or dec < 1e-14:
            x = x + dx
        else:
            t = 1.0
            while True:
                xn = x + t * dx
                En = shell.energy(xn)
                if np.isfinite(En) and En <= E - 1e-4 * t * dec:
                    break
                t *= 0.5
                if t < 1e-8:
                    raise NewtonFailure("line search failed")
            x = xn
        # converged, or at the round-off floor (decrement no longer falling quadratically)
        if abs(dec) < tol or (abs(dec) < 1e-18 and abs(dec) > 0.25 * dec_prev):
            E, g, _ = shell.egh(x)
            return x, E, g
        dec_prev = abs(dec)
    raise NewtonFailure(f"no convergence in {maxit} Newton iterations (decrement {dec:.3e})")


def sphere_radius_estimate(nu: float, p: float) -> float:
    """Radius of the uniformly compressed sphere from the stretching energy alone:
    R - 1 = -p R^2 (1 - nu)/2 (units R0, p in Y/R0)."""
    R = 1.0
    for _ in range(50):
        R = 1.0 - p * R * R * (1 - nu) / 2
    return R


def compressed_sphere(shell: Shell, x0=None, stats=None):
    """The compressed sphere (north pole free) as a *minimum* at the shell's pressure.

    Started from the uniformly scaled sphere; if that fails (close to p_c, where the soft
    mode makes Newton's basin small), by continuation in p from half the pressure."""
    fixed = shell.fixed_dofs(False)
    if x0 is None:
        x0 = shell.uniform_sphere(sphere_radius_estimate(shell.nu, shell.p))
    try:
        return newton(shell, x0, fixed, mode="min", stats=stats)
    except NewtonFailure:
        pass
    x = shell.uniform_sphere(sphere_radius_estimate(shell.nu, 0.5 * shell.p))
    for q in np.linspace(0.5, 1.0, 11):
        x, E, g = newton(shell.with_pressure(q * shell.p), x, fixed, mode="min", stats=stats)
    return x, E, g


def lowest_eigenvalue(shell: Shell, x) -> float:
    """Smallest eigenvalue of the Hessian (poles' r and the south pole's z held)."""
    _, g, ab = shell.egh(x)
    _, abf = _dirichlet(g, ab, shell.fixed_dofs(False), diag=1e3 * float(np.max(ab[BW])))
    w = eig_banded(abf, lower=False, eigvals_only=True, select="i", select_range=(0, 0))
    return float(w[0])


def _is_sphere(shell: Shell, x, tol=0.05) -> bool:
    k = _k.mean_curvature_sum(x)
    return bool(np.ptp(k) < tol * np.mean(k))


def model_pc_ratio(model, model_params) -> float:
    """The model's classical p_c/p_c(0) (1 for model None): the scale of its pressures."""
    if model is None:
        return 1.0
    from shellbuckle.models import load

    return load(model).classical_pc_ratio(model_params)


def numerical_critical_pressure(gamma: float, nu: float, n_elements: int = 400, rtol: float = 1e-7,
                                model=None, model_params=None) -> dict:
    """Pressure where the compressed sphere stops being a minimum, i.e. where the lowest
    eigenvalue of its Hessian crosses zero (axisymmetric modes), by bisection on p.

    A pressure counts as stable when Newton minimisation continued from the last stable
    sphere converges to a sphere with a positive definite Hessian.  Returns the pressure in
    units of Y/R0 and of p_c = 4 gamma^(-1/2), and the lowest eigenvalues at the bracket.
    With a model: bracketed about its classical p_c (model_pc_ratio), which the record adds
    (p_c_model_over_p_c) with p_c_num_over_p_c_model, the model, its parameters and the radius of the last
    stable sphere R_sphere_below (units R0); the bracket is widened upwards (x 1.25, up to 8 times) if the
    sphere is still stable at 1.1 times the classical p_c (a substrate anchored at R0 carries part of the load)."""
    ratio = model_pc_ratio(model, model_params)
    pc = critical_pressure(gamma) * ratio
    shell = Shell(gamma, nu, pc, uniform_nodes(n_elements), model, model_params)
    state = {"x": None}

    def stable(p):
        sh = shell.with_pressure(p)
        try:
            x, _, _ = compressed_sphere(sh, x0=state["x"])
        except NewtonFailure:
            return False, float("nan")
        lam = lowest_eigenvalue(sh, x)
        ok = lam > 0 and _is_sphere(sh, x)
        if ok:
            state["x"] = x
        return ok, lam

    lo, hi = 0.9 * pc, 1.1 * pc
    ok_lo, lam_lo = stable(lo)
    if not ok_lo:
        raise RuntimeError(f"sphere unstable already at 0.9 p_c (gamma={gamma}, nu={nu})")
    ok_hi, lam_hi = stable(hi)
    for _ in range(8 if model is not None else 0):  # a model's threshold may lie above its classical p_c
        if not ok_hi:
            break
        lo, lam_lo, hi = hi, lam_hi, 1.25 * hi
        ok_hi, lam_hi = stable(hi)
    if ok_hi:
        raise RuntimeError(f"sphere still stable at 1.1 p_c (gamma={gamma}, nu={nu})")
    while (hi - lo) > rtol * pc:
        mid = 0.5 * (lo + hi)
        ok, lam = stable(mid)
        if ok:
            lo, lam_lo = mid, lam
        else:
            hi = mid
    p_num = 0.5 * (lo + hi)
    if model is None:
        return {"p_c_num": p_num, "p_c_num_over_p_c": p_num / pc, "gamma": gamma, "nu": nu,
                "n_elements": n_elements, "lowest_eigenvalue_below": lam_lo, "bracket": (lo / pc, hi / pc)}
    pc0 = critical_pressure(gamma)
    return {"p_c_num": p_num, "p_c_num_over_p_c": p_num / pc0, "p_c_num_over_p_c_model": p_num / pc,
            "p_c_model_over_p_c": ratio, "model": shell.model_name, "model_params": shell.model_resolved,
            "gamma": gamma, "nu": nu, "n_elements": n_elements, "lowest_eigenvalue_below": lam_lo,
            "bracket": (lo / pc, hi / pc), "R_sphere_below": 0.5 * float(state["x"][1] - state["x"][-1])}
