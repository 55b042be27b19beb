"""Single-dimple buckling energy barrier F_B(p) of an axisymmetric nonlinear shell.

The shell of Baumgarten & Kierfeld PRE 97, 052801, Eq. (eq:Fdim) -- Hookean
stretching (Y, nu) in the stretches lambda_s, lambda_phi, Helfrich bending
(kappa, spontaneous curvature 1/R0, nu_b = 1), pressure work -p Delta V -- is
discretised along the meridian (derive/axisym.py, kernels in
generated/axisym_shell.py).  Units: energies Y R0^2, lengths R0, pressure Y/R0;
the parameters are gamma = Y R0^2/kappa, nu and p/p_c with p_c = 4 gamma^(-1/2).

The barrier (Sec. III.B): the south pole is fixed, the north pole is pushed in by
the indentation depth zeta (measured from the compressed sphere), and the energy
is minimised at every fixed zeta by Newton's method on the banded Hessian.  The
constrained minimum F(zeta) - F(0) rises, passes a maximum where the reaction
force dF/dzeta vanishes (the force-free saddle = transition state) and falls;
F_B = max_zeta [F(zeta) - F(0)].  The maximum is located as the root of the
reaction force by Brent's method.  The mesh (uniform in s0, ~14 elements per elastic length
R0 gamma^(-1/4)) is doubled to estimate the error.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.linalg import LinAlgError, eig_banded, solve_banded, solveh_banded
from scipy.optimize import brentq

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
    amplified by F(0)/F_B ~ 50 (docs/barrier.md)."""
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

    def args(self):
        return (self.L0, self.rm0, self.dV0, self.c0, float(self.nu), float(self.p), self.inv_gamma)

    def energy(self, x) -> float:
        return _k.energy(x, *self.args())

    def egh(self, x):
        return _k.energy_gradient_hessian(x, *self.args())

    def with_pressure(self, p):
        s = Shell.__new__(Shell)
        s.__dict__.update(self.__dict__)
        s.p = p
        return s

    def fixed_dofs(self, constrain_north: bool) -> np.ndarray:
        """r = 0 at both poles, z fixed at the south pole, optionally z at the north pole."""
        n = self.n_nodes
        f = [0, 2 * n - 2, 2 * n - 1]
        if constrain_north:
            f.append(1)
        return np.array(sorted(f))

    def uniform_sphere(self, R: float) -> np.ndarray:
        """Reference scaled by R about the (fixed) south pole."""
        x = self.x_ref.copy()
        x[0::2] *= R
        x[1::2] = -1.0 + R * (self.z_ref + 1.0)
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
    for it in range(maxit):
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
                        raise NewtonFailure("Hessian shift exceeded the diagonal scale")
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


def numerical_critical_pressure(gamma: float, nu: float, n_elements: int = 400, rtol: float = 1e-7) -> dict:
    """Pressure where the compressed sphere stops being a minimum, i.e. where the lowest
    eigenvalue of its Hessian crosses zero (axisymmetric modes), by bisection on p.

    A pressure counts as stable when Newton minimisation continued from the last stable
    sphere converges to a sphere with a positive definite Hessian.  Returns the pressure in
    units of Y/R0 and of p_c = 4 gamma^(-1/2), and the lowest eigenvalues at the bracket."""
    pc = critical_pressure(gamma)
    shell = Shell(gamma, nu, pc, uniform_nodes(n_elements))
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
    ok_hi, _ = stable(hi)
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
    return {"p_c_num": p_num, "p_c_num_over_p_c": p_num / pc, "gamma": gamma, "nu": nu,
            "n_elements": n_elements, "lowest_eigenvalue_below": lam_lo, "bracket": (lo / pc, hi / pc)}


# ---------------------------------------------------------------------------------
# Barrier by indentation-depth control
# ---------------------------------------------------------------------------------


@dataclass
class SweepResult:
    F_B: float
    zeta_B: float
    zeta: np.ndarray
    F: np.ndarray
    force: np.ndarray
    x_barrier: np.ndarray
    x_sphere: np.ndarray
    R_sphere: float
    E_sphere: float
    n_elements: int
    newton_iterations: int
    solves: int
    seconds: float


class BranchJump(RuntimeError):
    pass


class _Indenter:
    """Constrained minima E(zeta) on one branch, with state continuation.

    Depth control does not make the constrained minimum unique: a shallow-dimple branch
    and deeper (or wrinkled) branches coexist at the same zeta, and a large continuation
    step lands on another branch.  A step is accepted only if the result is a minimum
    (positive definite Hessian) and its energy change agrees with the trapezoidal
    integral of the reaction force, int f dzeta, from the nearest accepted state."""

    def __init__(self, shell: Shell, x_sphere, E_sphere, stats, tol):
        self.shell, self.stats, self.tol = shell, stats, tol
        self.z_top = float(x_sphere[1])
        self.E0 = E_sphere
        self.fixed = shell.fixed_dofs(True)
        self.accepted = {0.0: (0.0, 0.0, x_sphere.copy())}
        self.switches = 0

    def _neighbours(self, zeta):
        zs = sorted(self.accepted, key=lambda z: abs(z - zeta))
        return zs[:2]

    def _switch_branch(self, x, zeta):
        """Newton stopped on a constrained saddle (past a bifurcation of the branch it followed):
        push along the unstable eigenvector both ways, minimise, keep the lower minimum."""
        _, g, ab = self.shell.egh(x)
        _, abf = _dirichlet(g, ab, self.fixed, diag=1e3 * float(np.max(ab[BW])))
        w = eig_banded(abf, lower=False, eigvals_only=True, select="i", select_range=(0, 1))
        # eigenvector by inverse iteration (eig_banded's vectors cost O(n^2))
        sigma = w[0] - 0.01 * abs(w[1] - w[0])
        a = _sym_to_general(abf)
        a[BW] -= sigma
        v = np.random.default_rng(0).standard_normal(x.size)
        for _ in range(4):
            v = solve_banded((BW, BW), a, v)
            v /= np.max(np.abs(v))
        v[self.fixed] = 0.0
        best = None
        for sign in (1.0, -1.0):
            try:
                xn, En, gn = newton(self.shell, x + sign * 0.05 * zeta * v, self.fixed, mode="min",
                                    stats=self.stats, tol=self.tol)
            except NewtonFailure:
                continue
            if self.stats.last_pd and (best is None or En < best[1]):
                best = (xn, En, gn)
        if best is None:
            raise BranchJump(f"zeta = {zeta}: no constrained minimum next to the saddle (eigenvalue {w[0]:.3e})")
        self.switches += 1
        return best

    def solve(self, zeta, consistency=0.05):
        if zeta in self.accepted:
            return self.accepted[zeta]
        nb = self._neighbours(zeta)
        z1 = nb[0]
        F1, f1, x1 = self.accepted[z1]
        if len(nb) == 1:
            # first step off the sphere: a smooth indentation on the elastic length, not a kink at the pole
            x = x1.copy()
            x[1::2] -= (zeta - z1) * np.exp(-((self.shell.s0 / (2 * elastic_length(self.shell.gamma))) ** 2))
        else:
            z2 = nb[1]
            x2 = self.accepted[z2][2]
            w = max(min((zeta - z1) / (z2 - z1), 1.5), -1.5)
            x = x1 + w * (x2 - x1)
        x[1] = self.z_top - zeta
        x, E, g = newton(self.shell, x, self.fixed, mode="min", stats=self.stats, tol=self.tol)
        if not self.stats.last_pd:
            x, E, g = self._switch_branch(x, zeta)
        F, f = E - self.E0, -float(g[1])  # dF/dzeta at the constrained minimum (z_north = z_top - zeta)
        dF = F - F1
        trap = 0.5 * (f + f1) * (zeta - z1)
        fscale = max(abs(f), abs(f1), max(abs(v[1]) for v in self.accepted.values()))
        if abs(dF - trap) > consistency * fscale * abs(zeta - z1) + 1e-13 * abs(self.E0):
            raise BranchJump(f"zeta = {zeta}: energy change {dF:.4e} != int f dzeta {trap:.4e}")
        self.accepted[zeta] = (F, f, x)
        return F, f, x


def sweep_barrier(shell: Shell, zeta_step: float, zeta_max: float = 1.6, xtol: float = 1e-10,
                  tol: float | None = None) -> SweepResult:
    """F(zeta) - F(0) by continuation in zeta along the shallow-dimple branch until the
    reaction force changes sign, then Brent's method on the force for zeta_B, F_B."""
    t0 = time.perf_counter()
    stats = NewtonStats()
    tol = tol if tol is not None else 1e-13 * shell.gamma**-1.5
    xs, Es, _ = compressed_sphere(shell, stats=stats)
    R = 0.5 * (xs[1] - xs[-1])
    ind = _Indenter(shell, xs, Es, stats, tol)
    zeta, step = 0.0, zeta_step
    max_step = 3 * zeta_step
    while True:
        zn = zeta + step
        if zn > zeta_max:
            raise RuntimeError(f"no barrier maximum found up to zeta = {zeta_max} (gamma={shell.gamma}, p={shell.p})")
        try:
            it0 = stats.iterations
            _, f, _ = ind.solve(zn)
            nit = stats.iterations - it0
        except (NewtonFailure, BranchJump):
            step *= 0.5
            if step < 1e-6 * zeta_step:
                raise
            continue
        if f < 0:
            lo, hi = zeta, zn
            break
        zeta = zn
        if nit <= 4:
            step = min(1.3 * step, max_step)
    zeta_B = brentq(lambda z: ind.solve(z)[1], lo, hi, xtol=xtol * hi, rtol=1e-13)
    FB, _, xB = ind.solve(zeta_B)
    items = sorted((z, v[0], v[1]) for z, v in ind.accepted.items())
    z, F, f = (np.array(a) for a in zip(*items))
    return SweepResult(FB, zeta_B, z, F, f, xB, xs, R, Es, shell.n_nodes - 1,
                       stats.iterations, stats.solves, time.perf_counter() - t0)


def pogorelov_zeta_estimate(gamma: float, p_ratio: float) -> float:
    """Rough barrier indentation ~ 0.8 gamma^(-1/2) (p/p_c)^(-2) R0 (Pogorelov scaling), for meshing."""
    return 0.8 * gamma**-0.5 * p_ratio**-2


@dataclass
class BarrierResult:
    """Single-dimple energy barrier F_B (units Y R0^2) at depth zeta_B (units R0)."""

    gamma: float
    nu: float
    p_ratio: float
    F_B_over_YR2: float
    zeta_B_over_R0: float
    error_estimate: float  # absolute, units Y R0^2 (Richardson estimate of the error of F_B)
    F_B_richardson: float
    F_B_coarse: float
    zeta_B_coarse: float
    n_elements: int  # fine mesh
    R_sphere: float
    zeta: list = field(repr=False)
    F: list = field(repr=False)
    force: list = field(repr=False)
    s0: list = field(repr=False)
    r_barrier: list = field(repr=False)
    z_barrier: list = field(repr=False)
    seconds: float = 0.0
    newton_iterations: int = 0
    linear_solves: int = 0

    def to_json(self, full=False) -> dict:
        d = asdict(self)
        if not full:
            for k in ("zeta", "F", "force", "s0", "r_barrier", "z_barrier"):
                d.pop(k)
        return d


def barrier(gamma: float, nu: float, p_ratio: float, n_nodes: int | None = None, refine: bool = True,
            zeta_estimate: float | None = None) -> BarrierResult:
    """Single-dimple barrier F_B/(Y R0^2) at gamma = Y R0^2/kappa, nu and p/p_c (p_c = 4 sqrt(Y kappa)/R0^2).

    Sweeps the indentation depth on a uniform mesh of ``n_nodes`` elements (default
    :func:`default_elements`) and, with refine=True, on 2 n_nodes.  F_B is the fine value;
    error_estimate = |F_2n - F_n|/3 is the Richardson estimate of its error (the scheme is
    second order, checked in docs/barrier.md) and F_B_richardson the extrapolation."""
    from shellbuckle import params

    gamma = params.check("barrier_gamma", gamma, "gamma")
    nu = params.check("nu", nu)
    p_ratio = params.check("barrier_p_ratio", p_ratio, "p_ratio")
    n_nodes = params.check("barrier_nodes", n_nodes or default_elements(gamma), "n_nodes")
    t0 = time.perf_counter()
    p = p_ratio * critical_pressure(gamma)
    zest = min(zeta_estimate or pogorelov_zeta_estimate(gamma, p_ratio), 1.0)
    sh1 = Shell(gamma, nu, p, uniform_nodes(n_nodes))
    r1 = sweep_barrier(sh1, zeta_step=zest / 25)
    runs = [r1]
    if refine:
        sh2 = Shell(gamma, nu, p, uniform_nodes(2 * n_nodes))
        r2 = sweep_barrier(sh2, zeta_step=r1.zeta_B / 20)
        runs.append(r2)
        fine, fine_shell = r2, sh2
        err = abs(r2.F_B - r1.F_B) / 3.0
        rich = r2.F_B + (r2.F_B - r1.F_B) / 3.0
    else:
        fine, fine_shell, err, rich = r1, sh1, float("nan"), float("nan")
    return BarrierResult(
        gamma=gamma, nu=nu, p_ratio=p_ratio,
        F_B_over_YR2=fine.F_B, zeta_B_over_R0=fine.zeta_B, error_estimate=err, F_B_richardson=rich,
        F_B_coarse=r1.F_B, zeta_B_coarse=r1.zeta_B, n_elements=fine.n_elements,
        R_sphere=fine.R_sphere,
        zeta=fine.zeta.tolist(), F=fine.F.tolist(), force=fine.force.tolist(),
        s0=fine_shell.s0.tolist(), r_barrier=fine.x_barrier[0::2].tolist(), z_barrier=fine.x_barrier[1::2].tolist(),
        seconds=time.perf_counter() - t0,
        newton_iterations=sum(r.newton_iterations for r in runs),
        linear_solves=sum(r.solves for r in runs),
    )
