"""The T = 0 threshold of the triangulated shell: where the compressed sphere's lowest Hessian eigenvalue crosses zero.

The compressed sphere at pressure p is minimized by Newton (minimize.compressed_sphere, the gauge pins only) and
the lowest eigenvalue lambda(p) of its reduced Hessian (the gauge's dofs removed: no rigid zero) is computed by
shift-invert Lanczos (linalg.lowest_eigenpairs).  lambda is evaluated on the stable side only (past the root the
Newton minimizer leaves the sphere): the root is extrapolated through the last stable points (a line, then a
parabola; not above the lowest unstable pressure found) and the next trial goes ``relax`` of the way there (half
way to that unstable pressure if beyond it), as shellbuckle.simulate.collapse.mesh_pc0 does with the sampler's
minimizer; here Newton on the exact Hessian makes one evaluation a fraction of a second at 642
vertices.  With a model (ShellEnergy's model=, model_params=) the search starts at its classical p_c.
"""

from __future__ import annotations

import math

import numpy as np

from . import minimize as mn
from .energy import ShellEnergy, critical_pressure
from .linalg import lowest_eigenpairs


def sphere_eigenvalue(se: ShellEnergy, gauge: mn.Gauge, p: float, maxit: int = 15):
    """(lowest eigenvalue of the reduced Hessian of the compressed sphere at p, its state x, its mean radius about
    the centroid); lambda -1 when Newton (at most ``maxit`` steps from the best uniformly scaled sphere: a stable
    sphere takes a few) does not converge to a second-order minimum."""
    from scipy.optimize import minimize_scalar

    s = se.with_pressure(p)
    x0 = se.x0
    centre = np.zeros(3) if gauge.pins_translation else x0[3 * gauge.south:3 * gauge.south + 3].copy()

    def scaled(R):
        return (centre + R * (x0.reshape(-1, 3) - centre)).ravel()

    best = minimize_scalar(lambda R: s.energy(scaled(R)), bounds=(0.5, 1.5), method="bounded",
                           options={"xatol": 1e-12})
    sph = mn.newton_minimize(s, scaled(best.x), gauge.fixed(False), maxit=maxit)
    X = sph.x.reshape(-1, 3)
    R = float(np.linalg.norm(X - X.mean(axis=0), axis=1).mean())
    if not (sph.converged and sph.second_order):
        return -1.0, sph.x, R
    free = np.setdiff1d(np.arange(sph.x.size), gauge.fixed(False))
    S = s.reduced(free).at(sph.x)
    vals, _, _ = lowest_eigenpairs(S.matrix(), 1, system=S)
    return float(vals[0]), sph.x, R


def _root(stable):
    ps = np.array([q[0] for q in stable[-3:]])
    ls = np.array([q[1] for q in stable[-3:]])
    if ps.size == 3:
        c2, c1, c0 = np.polyfit(ps - ps[-1], ls, 2)
        disc = c1 * c1 - 4.0 * c2 * c0
        if disc >= 0.0 and c2 != 0.0:
            r = [v for v in ((-c1 + sg * math.sqrt(disc)) / (2.0 * c2) for sg in (1.0, -1.0)) if v > 0.0]
            if r:
                return ps[-1] + min(r)
    return ps[-1] - ls[-1] * (ps[-1] - ps[-2]) / (ls[-1] - ls[-2])


def mesh_critical_pressure(se: ShellEnergy, tol: float = 1e-6, max_iter: int = 30, relax: float = 0.95) -> dict:
    """The T = 0 threshold of ``se``'s shell (module doc): p_c_mesh (units Y/R0), over the paper's p_c(0) and over
    the model's classical p_c, the last stable pressure, its lambda and its sphere's mean radius R_sphere_below
    (units R0; a substrate anchored at R0 carries K (1 - R) - K (1 - R)^2/R of the load), the evaluations."""
    from shellbuckle.models import load

    ratio = 1.0 if se.model_name is None else load(se.model_name).classical_pc_ratio(se.model_resolved)
    pc0 = critical_pressure(se.gamma)
    pc = pc0 * ratio
    ga = mn.gauge_for(se)
    stable, evaluations = [], 0
    for f in (0.8, 0.9):
        lam, x, R = sphere_eigenvalue(se, ga, f * pc)
        evaluations += 1
        if lam <= 0:
            raise RuntimeError(f"mesh_critical_pressure: the compressed sphere is unstable at {f} p_c(model) already")
        stable.append((f * pc, lam, R))
    hi = math.inf  # the lowest pressure where the sphere was found unstable
    r_old, r = math.inf, _root(stable)
    for _ in range(max_iter):
        lo = stable[-1][0]
        if abs(r - r_old) < tol * pc or hi - lo < tol * pc:
            break
        trial = lo + relax * (min(r, lo + 0.5 * pc) - lo)
        if not lo < trial < hi:
            trial = 0.5 * (lo + hi)  # the extrapolation lies past an unstable pressure: bisect the bracket
        lam, x, R = sphere_eigenvalue(se, ga, trial)
        evaluations += 1
        if lam > 0:
            stable.append((trial, lam, R))
            r_old, r = r, _root(stable)
        else:
            hi = trial
    r = min(max(r, stable[-1][0]), hi)
    out = {"p_c_mesh": float(r), "p_c_mesh_over_p_c": float(r / pc0), "p_c_mesh_over_p_c_model": float(r / pc),
           "p_c_model_over_p_c": ratio, "root_step": float(abs(r - r_old)), "last_stable_p": float(stable[-1][0]),
           "lambda_below": float(stable[-1][1]), "R_sphere_below": float(stable[-1][2]), "evaluations": evaluations,
           "gamma": se.gamma, "nu": se.nu, "n_vertices": se.n_vertices}
    if se.model_name is not None:
        out.update(model=se.model_name, model_params=se.model_resolved)
    return out
