"""The variance constraint Delta R^2 of the paper's Surface Evolver runs (Sec. III.E), alone or with z.

Delta R^2 = (1/V) sum_i (R_i - Rbar)^2 with R_i = |x_i - c|, c = (1/V) sum_i x_i the centroid
and Rbar = (1/V) sum_i R_i.  Written as (1/V) sum |x_i|^2 - |c|^2 - Rbar^2, its Hessian is a sparse
block diagonal D plus a dense part of rank 7 through the centroid and Rbar:

    C'' = D + U S U^T,   D = (2/V) I - (2 Rbar/V) blockdiag(Q_i),   Q_i = (I - n_i n_i^T)/R_i,
    U = [T, B, grad Rbar] (3V x 7),  T = 1 (x) I_3,  B = stacked Q_i,
    S = [[-(2/V^2) I - (2 Rbar/V^3) sum Q, (2 Rbar/V^2) I, 0], [(2 Rbar/V^2) I, 0, 0], [0, 0, -2]].

``constrained_newton`` minimises the enthalpy E at fixed Delta R^2 (and, with ``fixed`` containing
the pole's z, at fixed pole distance) by a feasible sequential-quadratic Newton method: the
Lagrangian Hessian W = H + lambda C'' = K + U (lambda S) U^T, K = H + lambda D sparse, and the KKT
system [[W, a], [a^T, 0]] is solved by eliminating the rank-8 border [U, a] against a sparse
factorization of K: by default (``backend="auto"`` with pypardiso installed) one symmetric indefinite
LDL^T of MKL PARDISO on the reduced Hessian's fixed pattern (one symbolic analysis per mesh and free
set), which also gives K's inertia; ``backend="superlu"`` is the earlier path (CHOLMOD if K is positive
definite, SuperLU otherwise, a fresh analysis per step).  Every step is line searched on E after the
state is projected back onto the constraint.  Levenberg shifts K + mu I are used where the step is not
a descent direction.

Second-order check (every accepted state): the Lagrangian Hessian restricted to the tangent
space {d : a.d = 0} has no negative eigenvalue.  By the Haynsworth inertia additivity,

    n_-(Z^T W Z) = n_-(K) + n_-(G) - n_+(Lambda) - 1,
    G = [[-Lambda^-1, 0], [0, 0]] - [U', a]^T K^-1 [U', a],

where U' Lambda U'^T = U (lambda S) U^T with Lambda the nonzero eigenvalues; n_-(K) is the inertia of the
LDL^T factor (Sylvester), 0 if K has a Cholesky factor, otherwise (SuperLU, or a PARDISO factor with
perturbed pivots) it is counted by shift-invert Lanczos (shellbuckle.shell3d.linalg).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .energy import ShellEnergy
from .linalg import cholesky, lowest_eigenpairs, pardiso_available

log = logging.getLogger(__name__)  # one DEBUG line per Newton step (state, |g|, shift, step length)

# ---------------------------------------------------------------------------------
# Delta R^2 and its derivatives
# ---------------------------------------------------------------------------------


def variance(x: np.ndarray) -> float:
    """Delta R^2 (units R0^2): variance of the vertex distances from the centroid."""
    X = x.reshape(-1, 3)
    R = np.linalg.norm(X - X.mean(axis=0), axis=1)
    return float(((R - R.mean()) ** 2).mean())


def variance_gradient(x: np.ndarray) -> np.ndarray:
    """d(Delta R^2)/dx (3V): (2/V)(x_i - c) - (2 Rbar/V)(n_i - nbar)."""
    X = x.reshape(-1, 3)
    V = X.shape[0]
    Y = X - X.mean(axis=0)
    R = np.linalg.norm(Y, axis=1)
    n = Y / R[:, None]
    return ((2.0 / V) * Y - (2.0 * R.mean() / V) * (n - n.mean(axis=0))).ravel()


@dataclass
class VarianceHessian:
    """C'' = D + U S U^T (see the module docstring)."""

    D: sps.csr_matrix
    U: np.ndarray
    S: np.ndarray
    blocks: np.ndarray = field(repr=False, default=None)  # V x 3 x 3: the diagonal blocks of D

    def matvec(self, v: np.ndarray) -> np.ndarray:
        return self.D @ v + self.U @ (self.S @ (self.U.T @ v))

    def dense(self) -> np.ndarray:
        return self.D.toarray() + self.U @ self.S @ self.U.T


def variance_hessian(x: np.ndarray) -> VarianceHessian:
    X = x.reshape(-1, 3)
    V = X.shape[0]
    Y = X - X.mean(axis=0)
    R = np.linalg.norm(Y, axis=1)
    n = Y / R[:, None]
    Rb = R.mean()
    Q = (np.eye(3)[None] - n[:, :, None] * n[:, None, :]) / R[:, None, None]  # V x 3 x 3
    blocks = (2.0 / V) * np.eye(3)[None] - (2.0 * Rb / V) * Q
    rows = (3 * np.arange(V)[:, None, None] + np.arange(3)[None, :, None]).repeat(3, axis=2)
    cols = rows.transpose(0, 2, 1)
    D = sps.csr_matrix((blocks.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * V, 3 * V))
    T = np.tile(np.eye(3), (V, 1))
    B = Q.reshape(3 * V, 3)
    gR = ((n - n.mean(axis=0)) / V).ravel()
    U = np.column_stack([T, B, gR])
    S = np.zeros((7, 7))
    S[:3, :3] = -(2.0 / V**2) * np.eye(3) - (2.0 * Rb / V**3) * Q.sum(axis=0)
    S[:3, 3:6] = S[3:6, :3] = (2.0 * Rb / V**2) * np.eye(3)
    S[6, 6] = -2.0
    return VarianceHessian(D, U, S, blocks)


# ---------------------------------------------------------------------------------
# Linear algebra of the bordered (KKT) system
# ---------------------------------------------------------------------------------


class _SparseSolve:
    """Factor of a sparse symmetric matrix: CHOLMOD if positive definite, else SuperLU (no inertia)."""

    def __init__(self, K: sps.spmatrix):
        self.chol = cholesky(K)
        self.pd = self.chol is not None
        self.n_negative = 0 if self.pd else None
        self.lu = None if self.pd else spla.splu(sps.csc_matrix(K), permc_spec="MMD_AT_PLUS_A")

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.chol.solve(b) if self.pd else self.lu.solve(np.asarray(b, float))


BACKENDS = ("auto", "pardiso", "superlu")


def resolve_backend(backend: str) -> str:
    """"auto" -> "pardiso" if MKL PARDISO loads, else "superlu"; an unknown name is an error."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: expected one of {', '.join(BACKENDS)}")
    if backend == "auto":
        return "pardiso" if pardiso_available() else "superlu"
    if backend == "pardiso" and not pardiso_available():
        raise ImportError("backend = 'pardiso' needs the pypardiso package (pip install 'shellbuckle[shell3d]')")
    return backend


class _KSystem:
    """K = H + lambda D (+ mu I) over the free dofs at one state, and its factorizations.

    "pardiso": H's values in the reduced Hessian's fixed pattern (``se.reduced(free)``), D's 3 x 3 blocks
    added into their slots, factorized by PARDISO's LDL^T on that pattern (analysis once per mesh and free
    set; the factor carries K's inertia).  "superlu": the earlier path, H sliced from the full matrix,
    CHOLMOD or SuperLU with a fresh analysis per factorization."""

    def __init__(self, se: ShellEnergy, free: np.ndarray, backend: str):
        self.se, self.free, self.backend = se, free, backend
        if backend == "pardiso":
            self.S = se.reduced(free)
            rh = self.S.rh
            gi, gj = rh.free[rh.lower_rows], rh.free[rh.lower_cols]
            self.dpos = np.flatnonzero(gi // 3 == gj // 3)  # D's entries: dofs of one vertex
            self.dv, self.da, self.db = gi[self.dpos] // 3, gi[self.dpos] % 3, gj[self.dpos] % 3
            self.ddiag = rh.diag

    def at(self, x: np.ndarray, lam: float, Ch: VarianceHessian):
        free = self.free
        if self.backend == "pardiso":
            v = self.S.at(x).data[self.S.rh.lsel]
            v[self.dpos] += lam * Ch.blocks[self.dv, self.da, self.db]
            self.values = v
            self.scale = float(np.abs(v[self.ddiag]).mean())
        else:
            self.K0 = self.se.hessian(x)[free][:, free] + lam * Ch.D[free][:, free]
            self.scale = float(abs(self.K0.diagonal()).mean())
        return self

    def factor(self, mu: float = 0.0):
        if self.backend == "pardiso":
            v = self.values
            if mu > 0:
                v = v.copy()
                v[self.ddiag] += mu
            return self.S.rh.ldl().factor(v)
        return _SparseSolve(self.matrix(mu))

    def matrix(self, mu: float = 0.0) -> sps.csr_matrix:
        if self.backend == "pardiso":
            rh = self.S.rh
            L = sps.csr_matrix((self.values, (rh.lower_rows, rh.lower_cols)), shape=(rh.m, rh.m))
            K = (L + L.T - sps.diags(L.diagonal())).tocsr()
        else:
            K = self.K0
        return K + mu * sps.identity(K.shape[0], format="csr") if mu > 0 else K


def _kkt_solve(F: _SparseSolve, U: np.ndarray, M: np.ndarray, a: np.ndarray, r1: np.ndarray, r2: float):
    """Solve [[K + U M U^T, a], [a^T, 0]] [d; y] = [r1; r2] given a factor F of K."""
    Z = F.solve(np.column_stack([U, a, r1]))  # one solve with every right-hand side
    Z, z1 = Z[:, :-1], Z[:, -1]
    k = U.shape[1]
    # unknowns w = U^T d (k) and y: d = z1 - Z_U M w - Z_a y
    A = np.zeros((k + 1, k + 1))
    A[:k, :k] = np.eye(k) + U.T @ Z[:, :k] @ M
    A[:k, k] = U.T @ Z[:, k]
    A[k, :k] = a @ Z[:, :k] @ M
    A[k, k] = a @ Z[:, k]
    rhs = np.concatenate([U.T @ z1, [a @ z1 - r2]])
    sol = np.linalg.solve(A, rhs)
    w, y = sol[:k], sol[k]
    d = z1 - Z[:, :k] @ (M @ w) - Z[:, k] * y
    return d, y


def _negative_count(K, F, k: int = 8) -> int | None:
    """n_-(K): from the factor's inertia where it has one, else by shift-invert Lanczos on K (a matrix, or a
    callable that makes it)."""
    if F.pd:
        return 0
    if getattr(F, "n_negative", None) is not None:
        return F.n_negative
    K = K() if callable(K) else K
    vals, _, _ = lowest_eigenpairs(sps.csc_matrix(K), k)
    nneg = int((vals < 0).sum())
    return nneg if nneg < k else None


def tangent_negative_count(K, F, U: np.ndarray, M: np.ndarray, a: np.ndarray):
    """Number of negative eigenvalues of K + U M U^T restricted to {d : a.d = 0} (None if not decided).
    F is a factor of K (_SparseSolve or linalg.LDLFactor); K (matrix or callable) is used only when F
    does not know K's inertia."""
    nK = _negative_count(K, F)
    if nK is None:
        return None
    lam, Qm = np.linalg.eigh(0.5 * (M + M.T))
    keep = np.abs(lam) > 1e-14 * max(np.abs(lam).max(), 1e-300)
    Up = U @ Qm[:, keep]
    Lm = lam[keep]
    Bm = np.column_stack([Up, a])
    G = -Bm.T @ F.solve(Bm)
    G[: Lm.size, : Lm.size] -= np.diag(1.0 / Lm)
    g = np.linalg.eigvalsh(0.5 * (G + G.T))
    return nK + int((g < 0).sum()) - int((Lm > 0).sum()) - 1


def tangent_lowest(ks: _KSystem, U: np.ndarray, M: np.ndarray, a: np.ndarray, sigma: float, tol: float = 1e-6):
    """Lowest eigenpair (lambda, e) of the Lagrangian Hessian W = K + U M U^T on the tangent space {a.d = 0}.

    Lanczos on the tangent inverse of W - sigma I, i.e. d = the KKT solve of [[K - sigma I + U M U^T, a],
    [a^T, 0]] [d; y] = [v; 0] (its eigenvalues are 1 / (lambda_i - sigma) on the tangent space and 0 along a);
    sigma must lie below the tangent spectrum (a tangent count of 0 at K - sigma I proves it)."""
    F = ks.factor(-sigma)
    n = a.size
    op = spla.LinearOperator((n, n), dtype=float, matvec=lambda v: _kkt_solve(F, U, M, a, np.ravel(v), 0.0)[0])
    vals, vecs = spla.eigsh(op, k=1, which="LA", tol=tol, v0=np.ones(n))
    e = vecs[:, 0] - (a @ vecs[:, 0]) / (a @ a) * a
    return sigma + 1.0 / float(vals[0]), e / float(np.abs(e).max())


def _negative_curvature_step(se, ks, x, free, target, ctol, e0):
    """From a constrained stationary point with negative tangent curvature: the state, restored onto the
    constraint, a step along the lowest tangent eigenvector (either sign, 0.3 ... 5e-5 edge lengths) whose
    energy is lowest and below e0, or None.  The shift for the eigen solve is the smallest 10^k 1e-8 scale
    at which the tangent count vanishes (free with the LDL^T inertia)."""
    af = variance_gradient(x)[free]
    lam = -float(af @ se.gradient(x)[free]) / float(af @ af)
    Ch = variance_hessian(x)
    ks.at(x, lam, Ch)
    U, M = Ch.U[free], lam * Ch.S
    mu = 1e-8 * ks.scale
    for _ in range(12):
        if tangent_negative_count(lambda mu=mu: ks.matrix(mu), ks.factor(mu), U, M, af) == 0:
            break
        mu *= 10.0
    else:
        return None
    try:
        lmin, ev = tangent_lowest(ks, U, M, af, -mu)
    except (spla.ArpackNoConvergence, np.linalg.LinAlgError):
        return None
    if not lmin < 0:
        return None
    # the well along the mode can be very narrow: at gamma = 1e5 (16k V, a dimple on a Peierls ridge) the
    # energy is lowest 1e-3 edge lengths away (by 1e-14 Y R0^2) and rises again at 1e-2 (quartic terms), so
    # the amplitudes are scanned geometrically from 0.3 down to 5e-5 edge lengths and the lowest is kept
    best = None
    h = se.edge_length()
    for amp in 0.3 * (1.0 / 3.0) ** np.arange(9):
        for sign in (1.0, -1.0):
            xt = x.copy()
            xt[free] += sign * amp * h * ev
            xt, ok = _restore(xt, free, target, ctol)
            if ok and se.admissible(xt):
                et = se.energy(xt)
                if et < e0 and (best is None or et < best[0]):
                    best = (et, xt)
    log.debug("negative-curvature step: tangent lambda_min %.3e (shift %.1e), E %s -> %s", lmin, mu, e0,
              None if best is None else best[0])
    return None if best is None else best[1]


# ---------------------------------------------------------------------------------
# Constrained Newton
# ---------------------------------------------------------------------------------


@dataclass
class ConstrainedResult:
    x: np.ndarray = field(repr=False)
    energy: float
    target: float  # Delta R^2 asked for
    variance: float  # Delta R^2 reached
    multiplier: float  # lambda: grad E + lambda grad C = 0 on the free dofs (= -dF/d(Delta R^2))
    gnorm: float  # max-norm of the free Lagrangian gradient
    iterations: int
    converged: bool
    second_order: bool  # no negative eigenvalue of the Lagrangian Hessian on the tangent space
    n_negative_tangent: int | None
    seconds: float
    escaped_from: tuple = ()  # (energy, n_negative, ...) of constrained saddles left on the way


def _restore(x, free, target, tol, maxit=20):
    """Project x onto Delta R^2 = target along the constraint gradient (free dofs only): on each ray
    x + s grad C the root of Delta R^2 - target is bracketed (from the Newton step, doubling) and found by
    Brent's method; near a perfect sphere Delta R^2 is quadratic and a plain Newton step would overshoot."""
    from scipy.optimize import brentq

    x = x.copy()
    for _ in range(maxit):
        c = variance(x) - target
        if abs(c) <= tol:
            return x, True
        a = np.zeros_like(x)
        a[free] = variance_gradient(x)[free]
        s = -c / float(a @ a)

        def phi(t, x=x, a=a):
            return variance(x + t * a) - target

        for _ in range(40):
            if np.sign(phi(s)) != np.sign(c):
                s = brentq(phi, 0.0, s, xtol=1e-16, rtol=1e-15)
                break
            s *= 2.0
        else:
            s = -c / float(a @ a)
        x = x + s * a
    return x, abs(variance(x) - target) <= tol


def constrained_newton(se: ShellEnergy, x: np.ndarray, fixed: np.ndarray, target: float,
                       gtol: float | None = None, maxit: int = 80, escapes: int = 2,
                       convexify: bool = False, backend: str = "auto") -> ConstrainedResult:
    """Minimum of the enthalpy at Delta R^2 = target over the dofs not in ``fixed`` (see module).

    When a Levenberg-shifted step no longer lowers E (a stationary point with negative tangent curvature),
    the next step is taken along the unstable tangent mode (at most 4 times).
    If Newton converges to a stationary point that fails the second-order check, it is left along the
    lowest eigenvector of the tangent Hessian (``tangent_lowest``; a small seeded random displacement if
    that finds no lower state) and Newton descends again (at most ``escapes`` times), now with
    ``convexify``: every step's model is shifted (Levenberg) until it is positive definite on the
    tangent space, so that Newton cannot return to the saddle.  The energies and negative counts of
    the stationary points left are in ``escaped_from``.  ``backend``: the factorization of K (module
    docstring); both give the same states to rounding (tests/test_shell3d_paths.py)."""
    t0 = time.perf_counter()
    n = x.size
    free = np.setdiff1d(np.arange(n), fixed)
    ks = _KSystem(se, free, resolve_backend(backend))
    gtol = gtol if gtol is not None else 1e-10 * max(se.inv_gamma, 1e-6)
    ctol = 1e-11 * target + 1e-18
    max_step = 0.3 * se.edge_length()
    x, ok = _restore(np.array(x, float), free, target, ctol)
    if not ok:
        raise ValueError(f"target Delta R^2 = {target:g} cannot be reached from this state")
    e, g = se.energy_gradient(x)
    mu, it, converged, lam, curvature_steps = 0.0, 0, False, 0.0, 0
    for it in range(1, maxit + 1):
        gf = g[free]
        af = variance_gradient(x)[free]
        lam = -float(af @ gf) / float(af @ af)
        r = gf + lam * af
        gn = float(np.abs(r).max())
        if gn < gtol:
            converged = True
            break
        Ch = variance_hessian(x)
        ks.at(x, lam, Ch)
        scale = ks.scale
        accepted, mu, xt, et, gt, t = _shifted_step(se, ks, x, free, target, ctol, e, gf, r, af, Ch.U[free],
                                                    lam * Ch.S, mu, convexify, max_step)
        if not accepted:
            break
        if mu > 1e6 * scale:
            # the step is ~|r|/mu, i.e. nothing: the residual is at its rounding floor above gtol (seen at gamma =
            # 1e5, |r| ~ 3e-14 against gtol 1e-15, with mu growing to 1e20 over 150 steps); stop, flagged
            log.debug("dR2 Newton %d: Levenberg shift %.1e >> scale %.1e, |r| %.2e at its floor; stopped", it, mu,
                      scale, gn)
            break
        stalled = mu > 0 and abs(et - e) <= 1e-12 * max(abs(e), 1e-300)
        x, e, g = xt, et, gt
        log.debug("dR2 Newton %d: target %.4e, E %.10e, |r| %.2e, lambda %.4e, mu %.1e, t %.3g", it, target, e,
                  gn, lam, mu, t)
        if stalled and curvature_steps < 4:
            # the shifted step no longer lowers E: a stationary point with negative tangent curvature (e.g. a
            # dimple on a flat Peierls ridge of the mesh, where the Levenberg steps slide off exponentially
            # slowly, ~16 % growth of |r| per step at gamma = 1e5); step along the unstable mode instead
            curvature_steps += 1
            xs = _negative_curvature_step(se, ks, x, free, target, ctol, e)
            if xs is not None:
                x = xs
                e, g = se.energy_gradient(x)
                mu = 0.0
                continue
        mu = mu / 10 if t == 1.0 else mu
        if mu < 1e-12 * scale:
            mu = 0.0
    res = _result(se, ks, x, e, g, free, target, it, converged, t0)
    if converged and res.n_negative_tangent != 0 and escapes > 0:
        return _escape(se, ks, res, e, free, fixed, target, ctol, gtol, maxit, escapes, backend)
    return res


def _shifted_step(se, ks, x, free, target, ctol, e, gf, r, af, U, M, mu, convexify, max_step):
    """One accepted Levenberg-shifted KKT step from x: the shift mu is raised (x10, at most 12 times) until the
    step descends along the constraint manifold (with convexify: and K is positive definite on the tangent space)
    and its line search lowers E.  Returns (accepted, mu, xt, et, gt, t)."""
    scale = ks.scale
    xt = et = gt = None
    t = 1.0
    for _ in range(12):
        F = ks.factor(mu)
        d, _ = _kkt_solve(F, U, M, af, -gf, -(variance(x) - target))
        slope = float(r @ d)  # derivative of E along the constraint manifold (a.d ~ 0 is restored)
        if not slope < 0 or (convexify and tangent_negative_count(lambda mu=mu: ks.matrix(mu), F, U, M, af) != 0):
            mu = max(10 * mu, 1e-6 * scale)
            continue
        dmax = float(np.abs(d).max())
        t = min(1.0, max_step / dmax) if dmax > 0 else 1.0
        accepted, xt, et, gt, t = _backtrack(se, x, free, d, t, target, ctol, e, slope)
        if accepted:
            return True, mu, xt, et, gt, t
        mu = max(10 * mu, 1e-6 * scale)
    return False, mu, xt, et, gt, t


def _backtrack(se, x, free, d, t, target, ctol, e, slope):
    """Armijo backtracking along d (t halved, at most 30 times), each trial restored onto Delta R^2 = target;
    returns (accepted, xt, et, gt, t)."""
    xt = et = gt = None
    for _ in range(30):
        xt = x.copy()
        xt[free] += t * d
        xt, ok = _restore(xt, free, target, ctol)
        if ok and se.admissible(xt):
            et, gt = se.energy_gradient(xt)
            if et <= e + 1e-4 * t * slope or (abs(et - e) <= 1e-13 * max(abs(e), 1e-300)):
                return True, xt, et, gt, t
        t *= 0.5
    return False, xt, et, gt, t


def _result(se, ks, x, e, g, free, target, it, converged, t0) -> ConstrainedResult:
    """The state x as a result: multiplier, residual and the second-order check on the tangent space."""
    gf = g[free]
    af = variance_gradient(x)[free]
    lam = -float(af @ gf) / float(af @ af)
    gn = float(np.abs(gf + lam * af).max())
    Ch = variance_hessian(x)
    ks.at(x, lam, Ch)
    nneg = tangent_negative_count(ks.matrix, ks.factor(), Ch.U[free], lam * Ch.S, af)
    return ConstrainedResult(x, float(e), target, variance(x), lam, gn, it, converged, nneg == 0, nneg,
                             time.perf_counter() - t0)


def _escape(se, ks, res, e, free, fixed, target, ctol, gtol, maxit, escapes, backend) -> ConstrainedResult:
    """Leave the constrained saddle ``res`` (energy e) and descend again (convexified); the saddle is recorded."""
    # a constrained saddle (e.g. a symmetric pattern of dimples at the disclinations, or a dimple on a
    # Peierls ridge of the mesh): leave it downhill along its negative tangent curvature, else break the
    # symmetry by a small seeded random displacement, and descend again; the saddle is recorded.  (At a
    # stationary point the gradient along the unstable mode is ~0: a small kick along it is not undone by
    # the convexified steps, but it is too small to move the state: seen at gamma = 1e5 on 16k vertices.)
    x, nneg = res.x, res.n_negative_tangent
    xs = _negative_curvature_step(se, ks, x, free, target, ctol, e)
    if xs is None:
        xs = x.copy()
        xs[free] += 1e-3 * se.edge_length() * np.random.default_rng(escapes).standard_normal(free.size)
    out = constrained_newton(se, xs, fixed, target, gtol, maxit, escapes - 1, convexify=True, backend=backend)
    out.escaped_from = (res.energy, -1 if nneg is None else nneg, *res.escaped_from)
    out.seconds += res.seconds
    out.iterations += res.iterations
    return out

__all__ = [
    "BACKENDS",
    "ConstrainedResult",
    "VarianceHessian",
    "constrained_newton",
    "pardiso_available",
    "tangent_lowest",
    "tangent_negative_count",
    "variance",
    "variance_gradient",
    "variance_hessian",
]
