"""Transition states of the triangulated shell: stationary points of the enthalpy with one unstable mode.

The saddle is found by Newton's method on the gradient (all dofs free except the six gauge
pins of shellbuckle.shell3d.minimize, which cost no energy), from a starting shape, and is
accepted only after the second-order check: Cholesky of H - sigma I proves that no eigenvalue of
the reduced Hessian lies below sigma, and shift-invert Lanczos at sigma then gives the smallest
eigenvalues; a saddle has exactly one negative.  Starting shapes:

* ``axisym_start``: the axisymmetric solver's barrier shape r(s0), z(s0)
  (shellbuckle.barrier.axisym) wrapped onto the mesh about the pole;
* a state from the pole-constrained sweep near its force-free point.

``count_dimples`` counts the connected regions that are pushed in by more than a fraction of the
deepest indentation below the sphere fitted to the undeformed part.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .energy import ShellEnergy
from .linalg import lowest_eigenpairs
from .minimize import Gauge


def dimple_at_north(s0, r, z, pole: str = "north"):
    """The axisymmetric shape (s0, r, z) with its dimple on the north half (s0 < L/2), mirrored through the
    equator if it lies on the south half.  Which pole of the axisymmetric barrier shape snaps is decided by
    rounding (the N/S symmetry breaking of shellbuckle.barrier.axisym): OpenBLAS's Haswell and Prescott kernels
    put it at opposite poles at gamma 300, 0.97, at 1e3, 0.5 and at 1e5, 0.6 (docs/notes/shapes/, "A suite that
    passes on any machine"); the gauge of the 3D search (S pinned, N on the axis) is not mirror-symmetric, so
    the search from the two starts differs.  The dimple goes to N, away from the pinned vertex S (``pole`` =
    "south": to S instead)."""
    if pole not in ("north", "south"):
        raise ValueError(f"pole = {pole!r} must be 'north' or 'south'")
    s0, r, z = (np.asarray(a, float) for a in (s0, r, z))
    X = np.column_stack([r, np.zeros_like(r), z])
    c, R = fit_sphere(X)
    depth = R - np.linalg.norm(X - c, axis=1)
    L = s0[-1]
    if (s0[int(np.argmax(depth))] <= 0.5 * L) == (pole == "north"):
        return s0, r, z
    return L - s0[::-1], r[::-1].copy(), z[0] + z[-1] - z[::-1]  # both pole heights kept (S stays where it was)


def axisym_start(se: ShellEnergy, s0, r, z, dimple: str = "north") -> np.ndarray:
    """Wrap an axisymmetric shape (r(s0), z(s0), s0 = 0 at the north pole) onto the mesh, its dimple at the
    ``dimple`` pole (dimple_at_north)."""
    s0, r, z = dimple_at_north(s0, r, z, dimple)
    v = se.mesh.vertices
    s = np.arccos(np.clip(v[:, 2], -1, 1))
    phi = np.arctan2(v[:, 1], v[:, 0])
    rr = np.interp(s, s0, r)
    zz = np.interp(s, s0, z)
    return np.column_stack([rr * np.cos(phi), rr * np.sin(phi), zz]).ravel()


@dataclass
class SaddleResult:
    x: np.ndarray = field(repr=False)
    energy: float
    gnorm: float
    iterations: int
    converged: bool
    eigenvalues: list  # smallest eigenvalues of the reduced Hessian (ascending)
    n_negative: int  # among them; the saddle check asks for exactly 1
    seconds: float

    @property
    def is_saddle(self) -> bool:
        return self.converged and self.n_negative == 1


def hessian_index(se: ShellEnergy, x: np.ndarray, fixed: np.ndarray, k: int = 4, sigma: float | None = None):
    """(smallest k eigenvalues of the reduced Hessian, number of negative ones among them).  ``sigma``: the first
    shift tried (lowest_eigenpairs; the search passes 1.5 lambda_1 of its last iteration)."""
    free = np.setdiff1d(np.arange(x.size), fixed)
    S = se.reduced(free).at(x)
    vals, vecs, _ = lowest_eigenpairs(S.matrix(), k, sigma=sigma, system=S)
    return vals, int((vals < 0).sum()), vecs, free


def _complement_step(H, v1, mu, alpha, F, gf):
    """Solve P (H - mu I) P d = -P g, P = 1 - v1 v1^T, by CG preconditioned with the factor F (solver "cg")."""

    def proj(u):
        return u - (v1 @ u) * v1

    A = spla.LinearOperator(H.shape, dtype=float,
                            matvec=lambda u: proj(H @ proj(u) - mu * proj(u)) + alpha * (v1 @ u) * v1)
    Mi = spla.LinearOperator(H.shape, dtype=float, matvec=lambda u: proj(F.solve(proj(u))) + (v1 @ u) * v1)
    d, _ = spla.cg(A, -proj(gf), M=Mi, rtol=1e-10, maxiter=500)  # inexact steps only slow Newton down
    return proj(d)


def _woodbury_step(L, H, v1, shift, alpha, gf):
    """The same system solved directly (solver "direct"): A = P K P + alpha v1 v1^T with K = H - shift I is the
    rank-2 update K + U C U^T, U = [v1, K v1], C = [[v1^T K v1 + alpha, -1], [-1, 0]] (exact for any unit v1, an
    eigenvector or not), so A^-1 b = K^-1 b - K^-1 U (C^-1 + U^T K^-1 U)^-1 U^T K^-1 b with one two-column solve by
    L, the LDL^T factor of the indefinite K (PARDISO)."""
    b = -(gf - (v1 @ gf) * v1)
    Kv = H @ v1 - shift * v1
    U = np.column_stack([v1, Kv])
    C = np.array([[float(v1 @ Kv) + alpha, -1.0], [-1.0, 0.0]])
    Z = L.solve(np.column_stack([b, v1]))
    KiU = np.column_stack([Z[:, 1], v1])
    d = Z[:, 0] - KiU @ np.linalg.solve(np.linalg.inv(C) + U.T @ KiU, U.T @ Z[:, 0])
    return d - (v1 @ d) * v1


class _Complement:
    """The complement solves of one iteration: solver "cg" (CG preconditioned with the eigen solve's Cholesky
    factor, the earlier path) or "direct" (_woodbury_step with PARDISO's LDL^T of H - shift I, the factor of the
    inertia reused at shift 0, the last other shift kept)."""

    def __init__(self, solver, S, H, v1, alpha, ldl0=None):
        self.solver, self.S, self.H, self.v1, self.alpha = solver, S, H, v1, alpha
        self.F = lowest_eigenpairs.factor
        self._ldl = {} if ldl0 is None else {0.0: ldl0}

    def __call__(self, shift, gf):
        if self.solver == "cg":
            return _complement_step(self.H, self.v1, shift, self.alpha, self.F, gf)
        if shift not in self._ldl:
            self._ldl = {shift: self.S.ldl(-shift)}  # one PARDISO factor at a time (a new one makes the old stale)
        return _woodbury_step(self._ldl[shift], self.H, self.v1, shift, self.alpha, gf)


SOLVERS = ("direct", "cg")


def _default_solver() -> str:
    from .linalg import pardiso_available

    return "direct" if pardiso_available() else "cg"


def _eigen(S, H, shift, solver):
    """(lambda_1, v_1, lambda_2 or None, LDL^T factor of H or None) of one iteration.  "direct": H's inertia from
    PARDISO first; with exactly one negative eigenvalue only (lambda_1, v_1) are computed (lambda_2 > 0, value not
    needed: one Lanczos vector instead of the slow pair lambda_2 ~ lambda_3, the two sliding modes), else as "cg"."""
    L = None
    if solver == "direct":
        L = S.ldl(0.0)
        if L.n_negative == 1:
            vals, vecs, _ = lowest_eigenpairs(H, 1, sigma=shift, system=S)
            return float(vals[0]), vecs[:, 0], None, L
    vals, vecs, _ = lowest_eigenpairs(H, 2, sigma=shift, system=S)
    return float(vals[0]), vecs[:, 0], float(vals[1]), L


# trust region of newton_stationary: a rejected step is recomputed with a 4-fold larger Levenberg shift of
# the complement system, the first one TRUST_TAU0 |lambda_1|, at most TRUST_SHRINKS times
TRUST_SHRINKS = 8
TRUST_VERSION = 3  # 1: without the index-2 / capped-step switch and the cap on tau (the first gamma 1e5
# records); 2: without the capped-step switch
TRUST_TAU0 = 1e-4
TRUST_GROWTH = 10.0
TRUST_MODEL = 0.5
TRUST_TAU_MAX = 1e2
TRUST_INDEX2 = 1e-2  # the trust region is off while lambda_2 < -TRUST_INDEX2 |lambda_1|


def newton_stationary(se: ShellEnergy, x: np.ndarray, gauge: Gauge, gtol: float | None = None,
                      maxit: int = 60, trace: list | None = None, trust: bool = False,
                      solver: str | None = None) -> SaddleResult:
    """Eigenvector-following Newton search for an index-1 saddle over the free dofs.

    At every step the lowest eigenpair (lambda_1, v_1) of the reduced Hessian H is computed;
    the step is Newton uphill along v_1, d_1 = (v_1.g)/|lambda_1|, and downhill in the complement,
    P (H - mu I) P d = -P g (P = 1 - v_1 v_1^T), where mu = 0 unless the second eigenvalue is negative
    too (a soft mode, e.g. the dimple sliding over the mesh), then mu = 1.5 lambda_2 so that those
    modes are relaxed rather than climbed.  The complement system is positive definite and is solved
    by conjugate gradients preconditioned with the Cholesky factor of H - sigma I (sigma < lambda_1)
    that the eigen solve has already computed.  Steps are capped at 0.3 edge lengths and keep every triangle
    unfolded.  The result carries the index check (smallest eigenvalues after convergence).
    ``trace``: a list that receives one dict per iteration (energy, max |g|, lambda_1, lambda_2, the step
    length taken in edge lengths, the dimple count, the trials the trust region rejected).

    ``trust``: a Levenberg trust region on the complement step.  Without it a near-zero second
    eigenvalue (|lambda_2| ~ 1e-9 near p_c: the dimple sliding over the mesh) makes the Newton step along
    v_2 as long as the cap, and such a step lands in the collapsed shell (docs/notes/shapes/, "gamma = 1e5").
    With it a trial step is followed by one second-order correction (the same damped step from the trial
    point, same H and v_1: it brings the stiff modes back into a curved valley), and the total step s is
    accepted if it is shorter than the cap, |g|_2 falls and the linear model g + H s of the gradient is
    right to TRUST_MODEL |g|, or if |g|_2 grows less than TRUST_GROWTH-fold while the energy falls below
    the climb along v_1 and the
    quadratic model predicts the energy change to TRUST_MODEL (the dimple sliding down a nearly flat
    valley).  Otherwise the complement system is solved again with P (H - (mu - tau) I) P, tau raised to
    TRUST_TAU0 |lambda_1| and then 4-fold (at most TRUST_SHRINKS times; the last trial is then taken).  That
    shortens the steps along the soft modes only; stiff modes and v_1 keep their Newton steps.  tau falls
    4-fold after every step accepted at once, to 0 below TRUST_TAU0 |lambda_1|, and never exceeds
    TRUST_TAU_MAX |lambda_1|.  The trust region acts only near an index-1 saddle: lambda_2 > -TRUST_INDEX2
    |lambda_1| and the previous step shorter than the cap.  Elsewhere the plain step is taken: there the
    acceptance tests made the search wander into the collapsed shell (gamma 1e4, 0.85, 5762 V, where the
    plain search passes through F < 0 at the cap and still converges in 53 iterations).  The iterates
    differ from the plain search's (the correction), but where the plain search converges to an index-1
    saddle the trust region converges to the same one (tested on 362 V; gamma 1e4, 0.85, 5762 V: F_B
    to 1.4e-11).

    ``solver``: "direct" (the default where PARDISO loads) factorizes H - mu I by LDL^T, takes its inertia (one
    negative eigenvalue: only lambda_1 is computed, mu = 0) and solves the complement system exactly
    (_woodbury_step); "cg" is the earlier path (lambda_1, lambda_2 by Lanczos, the complement by preconditioned CG).
    At gamma 1e5, 0.6 on 10892 V one iteration costs ~3 s against ~12 s (docs/notes/shapes/, "Speed")."""
    t0 = time.perf_counter()
    solver = solver or _default_solver()
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r} must be one of {SOLVERS}")
    fixed = gauge.fixed(False)
    free = np.setdiff1d(np.arange(x.size), fixed)
    x = np.array(x, float)
    gtol = gtol if gtol is not None else 1e-10 * max(se.inv_gamma, 1e-6)
    cap = 0.3 * se.edge_length()
    system = se.reduced(free)  # fixed pattern, one symbolic Cholesky analysis
    e, g = se.energy_gradient(x)
    converged = False
    it = 0
    shift = None
    tau = 0.0  # Levenberg shift of the complement system (trust region)
    capped = False
    for it in range(1, maxit + 1):
        gf = g[free]
        gn = float(np.abs(gf).max())
        if gn < gtol:
            converged = True
            break
        S = system.at(x)
        H = S.matrix()
        lam1, v1, lam2, L = _eigen(S, H, shift, solver)
        shift = 1.5 * lam1 if lam1 < 0 else None
        mu = 1.5 * lam2 if lam2 is not None and lam2 < 0 else 0.0
        g1 = float(v1 @ gf)
        d1 = g1 / max(abs(lam1), 1e-3 * abs(lam2 or 0.0))  # uphill along v1 (Newton where lam1 < 0)
        # downhill in the complement of v1: P (H - mu I) P d = -P g (_Complement)
        alpha = abs(lam1) + abs(lam2 or 0.0) + 1e-30
        # the trust region acts in the index-1 region only; where a second eigenvalue is clearly negative
        # (far from the saddle, e.g. gamma 1e4, 0.85 from the axisymmetric start) the plain step is taken
        active = trust and (lam2 is None or lam2 > -TRUST_INDEX2 * abs(lam1)) and not capped
        if not active:
            tau = 0.0
        comp = _Complement(solver, S, H, v1, alpha, L)
        xt, et, gt, t, dmax, rejected, tau = _trial_step(se, x, e, free, gf, comp, H, v1, lam1, lam2 or 0.0, mu, g1,
                                                         d1, cap, active, tau)
        capped = t * dmax >= 0.999 * cap  # a step at the cap: far from the saddle, the next step is plain
        if active and not rejected:
            tau = tau / 4.0 if tau > TRUST_TAU0 * abs(lam1) else 0.0
        if trace is not None:
            trace.append({"it": it, "energy": float(e), "gnorm": gn, "lam1": float(lam1), "lam2": lam2,
                          "step_edges": float(t * dmax / se.edge_length()), "rejected": rejected, "tau": tau,
                          "trust_active": bool(active),
                          "seconds": time.perf_counter() - t0,
                          "n_dimples": count_dimples(se, x)})
        x, e, g = xt, et, gt
    gn = float(np.abs(g[free]).max())
    vals, nneg, _, _ = hessian_index(se, x, fixed, sigma=shift)
    return SaddleResult(x, float(e), gn, it, converged, vals.tolist(), nneg, time.perf_counter() - t0)


def _trial_step(se, x, e, free, gf, comp, H, v1, lam1, lam2, mu, g1, d1, cap, active, tau):
    """The step of one eigenvector-following iteration (see newton_stationary): the complement step plus d1 along
    v1, capped and kept unfolded; with the trust region ``active``, a second-order correction and the acceptance
    tests, tau raised after each rejected trial.  Returns (xt, et, gt, t, dmax, rejected, tau)."""
    rejected = 0
    while True:
        d = comp(mu - tau, gf) + d1 * v1
        dmax = max(float(np.abs(d).max()), 1e-300)
        if active and dmax > cap and rejected < TRUST_SHRINKS:  # the cap would shorten the stiff modes too
            rejected += 1
            tau = min(max(4.0 * tau, TRUST_TAU0 * abs(lam1)), TRUST_TAU_MAX * abs(lam1))
            continue
        t = min(1.0, cap / dmax)
        for _ in range(30):
            xt = x.copy()
            xt[free] += t * d
            if se.admissible(xt):
                break
            t *= 0.5
        et, gt = se.energy_gradient(xt)
        if active:  # second-order correction: the same damped step from the trial point, same H and v1
            dc = (comp(mu - tau, gt[free])
                  + float(v1 @ gt[free]) / max(abs(lam1), 1e-3 * abs(lam2)) * v1)
            xc = xt.copy()
            xc[free] += min(1.0, cap / max(float(np.abs(dc).max()), 1e-300)) * dc
            if se.admissible(xc):
                xt = xc
                et, gt = se.energy_gradient(xt)
        if not active or rejected == TRUST_SHRINKS:
            break
        gtn, gfn = np.linalg.norm(gt[free]), np.linalg.norm(gf)
        st = xt[free] - x[free]
        Hs = H @ st
        pred = float(gf @ st + 0.5 * st @ Hs)  # the quadratic model's energy change
        climb = t * d1 * g1 + 0.5 * lam1 * (t * d1) ** 2  # its part along v1
        grad_ok = np.linalg.norm(gt[free] - gf - Hs) <= TRUST_MODEL * gfn  # the linear gradient model holds
        energy_ok = abs(et - e - pred) <= TRUST_MODEL * abs(pred) + 1e-15 * abs(e)
        if (gtn < gfn and grad_ok) or (gtn < TRUST_GROWTH * gfn and et < e + climb and energy_ok):
            break
        rejected += 1
        tau = min(max(4.0 * tau, TRUST_TAU0 * abs(lam1)), TRUST_TAU_MAX * abs(lam1))
    return xt, et, gt, t, dmax, rejected, tau


def fit_sphere(X: np.ndarray, iterations: int = 3):
    """Centre and radius of the sphere through the undeformed part of the shape X (V x 3):
    algebraic least squares, refitted without the points farther than 3 median deviations."""
    keep = np.ones(X.shape[0], bool)
    for _ in range(iterations):
        A = np.column_stack([2 * X[keep], np.ones(keep.sum())])
        b = (X[keep] ** 2).sum(axis=1)
        sol = np.linalg.lstsq(A, b, rcond=None)[0]
        c = sol[:3]
        R = float(np.sqrt(sol[3] + c @ c))
        res = np.linalg.norm(X - c, axis=1) - R
        mad = np.median(np.abs(res[keep])) + 1e-15
        keep = np.abs(res) < 3 * mad + 1e-12
    return c, R


def radial_depth(se: ShellEnergy, x: np.ndarray) -> np.ndarray:
    """Inward displacement of every vertex from the sphere fitted to the undeformed part (units R0)."""
    X = x.reshape(-1, 3)
    c, R = fit_sphere(X)
    return R - np.linalg.norm(X - c, axis=1)


def count_dimples(se: ShellEnergy, x: np.ndarray, fraction: float = 0.3, floor: float = 0.0) -> int:
    """Connected regions of vertices pushed in by more than ``fraction`` of the deepest indentation
    (and more than ``floor``, units R0)."""
    depth = radial_depth(se, x)
    mask = depth > max(fraction * depth.max(), floor)
    e = se.mesh.edges()
    keep = mask[e[:, 0]] & mask[e[:, 1]]
    n = se.n_vertices
    A = sps.coo_matrix((np.ones(keep.sum()), (e[keep, 0], e[keep, 1])), shape=(n, n))
    _, labels = sps.csgraph.connected_components(A, directed=False)
    return int(np.unique(labels[mask]).size)
