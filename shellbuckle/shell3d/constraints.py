"""Constrained minima at fixed Delta R^2 (the paper's Surface Evolver constraint, Sec. III.E), alone or with z.

The constraint itself is shellbuckle.shell3d.variance, the KKT linear algebra shellbuckle.shell3d.kkt.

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
import scipy.sparse.linalg as spla

from .energy import ShellEnergy
from .kkt import (  # noqa: F401  (BACKENDS, _KSystem, _SparseSolve: used by the benches and tests through here)
    BACKENDS,
    _kkt_solve,
    _KSystem,
    _SparseSolve,
    resolve_backend,
    tangent_lowest,
    tangent_negative_count,
)
from .linalg import pardiso_available  # noqa: F401  (re-exported)
from .variance import VarianceHessian, variance, variance_gradient, variance_hessian  # noqa: F401

log = logging.getLogger(__name__)  # one DEBUG line per Newton step (state, |g|, shift, step length)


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
