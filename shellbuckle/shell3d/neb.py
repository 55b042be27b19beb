"""Minimum-energy path between the metastable sphere and a buckled state: a preconditioned string
method with a climbing image, then the climbing image refined to the index-1 saddle by the
eigenvector-following Newton search of shellbuckle.shell3d.saddle.

The string (simplified string method, E, Ren & Vanden-Eijnden, J. Chem. Phys. 126, 164103 (2007)) is
a chain of images phi_0 ... phi_N with fixed ends.  Every iteration moves each interior image down the
preconditioned gradient, phi <- phi - dt P^-1 grad E, and then redistributes the images at equal
arclength along the piecewise-linear path, which removes the component along the path.  The
preconditioner P is the reduced Hessian of the unpressurised rest sphere (positive definite under
the gauge pins), factorised once; it makes the step nearly independent of the stretching/bending
stiffness ratio.  After ``climb_after`` iterations the highest image climbs: the component of its
preconditioned force along the path tangent tau is reversed in the P-metric,
d = -P^-1 g + 2 (tau.g)/(tau.P tau) tau, and the two halves of the string are redistributed
separately.  The end state need not be a minimum (at fixed pressure the buckled shell has none
without self-contact); images behind the saddle then slide towards deeper states, so the climbing
image with the smallest gradient is kept and returned.

The climbing image is then refined by Newton (``refine_climbing_image``, saddle.newton_stationary),
accepted only with exactly one negative Hessian eigenvalue.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from .energy import ShellEnergy
from .linalg import cholesky
from .minimize import Gauge


@dataclass
class StringResult:
    images: np.ndarray = field(repr=False)  # (N+1) x 3V
    energies: np.ndarray  # E(phi_i) - E(phi_0)
    climbing: int  # index of the climbing image
    iterations: int
    residual: float  # max-norm of the perpendicular gradient of the climbing image at the end
    seconds: float
    history: list = field(default_factory=list, repr=False)  # (iteration, max energy, residual)
    best_iteration: int = 0  # iteration at which the climbing image had its smallest gradient (returned)

    @property
    def barrier(self) -> float:
        return float(self.energies[self.climbing])


def _redistribute(phi: np.ndarray, lo: int, hi: int) -> None:
    """Equal-arclength positions for images lo..hi (ends fixed), by linear interpolation, in place."""
    seg = phi[lo:hi + 1]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seg, axis=0), axis=1))])
    if s[-1] <= 0:
        return
    target = np.linspace(0.0, s[-1], hi - lo + 1)
    new = np.empty_like(seg)
    j = 0
    for k, st in enumerate(target):
        while j < len(s) - 2 and s[j + 1] < st:
            j += 1
        w = (st - s[j]) / max(s[j + 1] - s[j], 1e-300)
        new[k] = (1 - w) * seg[j] + w * seg[j + 1]
    phi[lo + 1:hi] = new[1:-1]


def string_method(se: ShellEnergy, x_start: np.ndarray, x_end: np.ndarray, gauge: Gauge, images: int = 12,
                  dt: float = 0.25, maxit: int = 300, climb_after: int = 60, rtol: float = 0.05,
                  path0: np.ndarray | None = None, diverge: float = 10.0) -> StringResult:
    """String from x_start (the compressed sphere) to x_end (a state beyond the barrier).

    ``images`` interior images; the initial path is the straight line (or ``path0``).  Stops when
    the climbing image's perpendicular preconditioned gradient falls below rtol x (its value at
    the start of climbing) or after maxit iterations."""
    t0 = time.perf_counter()
    fixed = gauge.fixed(False)
    free = np.setdiff1d(np.arange(x_start.size), fixed)
    Pm = se.with_pressure(0.0).hessian(se.x0)[free][:, free]
    P = cholesky(Pm)
    if P is None:
        raise RuntimeError("rest-sphere Hessian is not positive definite under the gauge pins")
    N = images + 1
    if path0 is None:
        phi = np.array([x_start + (x_end - x_start) * k / N for k in range(N + 1)])
    else:
        phi = np.array(path0, float)
        N = phi.shape[0] - 1
    cap = 0.3 * se.edge_length()
    e0 = se.energy(x_start)
    climb, res0, res, hist = None, None, np.inf, []
    best = (np.inf, None, 0)
    it = 0
    for it in range(1, maxit + 1):
        E = np.empty(N + 1)
        E[0], E[N] = e0, se.energy(phi[N])
        for k in range(1, N):
            e, g = se.energy_gradient(phi[k])
            E[k] = e
            d = -P.solve(g[free])
            if climb is not None and k == climb:
                tau = phi[k + 1, free] - phi[k - 1, free]
                # reverse the preconditioned force along the path (P-metric): d = -P^-1 g + 2 (tau.g)/(tau.P tau) tau
                d = d + 2.0 * float(tau @ g[free]) / float(tau @ (Pm @ tau)) * tau
                res = float(np.abs(g[free]).max())
                if res < best[0]:
                    best = (res, phi[k].copy(), it)
            step = dt * d
            smax = float(np.abs(step).max())
            if smax > cap:
                step *= cap / smax
            xt = phi[k].copy()
            xt[free] += step
            for _ in range(20):
                if se.admissible(xt):
                    break
                step *= 0.5
                xt = phi[k].copy()
                xt[free] += step
            phi[k] = xt
        if climb is None:
            _redistribute(phi, 0, N)
            if it >= climb_after:
                climb = int(np.argmax(E[1:N])) + 1
        else:
            _redistribute(phi, 0, climb)
            _redistribute(phi, climb, N)
            if res0 is None:
                res0 = res
            if res < rtol * max(res0, 1e-300) or res < 1e-10 * se.inv_gamma:
                break
            if res > diverge * best[0] and it > best[2] + 10:
                break  # the climbing image runs away (the string slides off the saddle): keep the best
        hist.append((it, float(E[1:N].max() - e0), float(res)))
    if best[1] is not None:
        phi[climb] = best[1]
        res = best[0]
    E = np.array([se.energy(p) for p in phi]) - e0
    c = climb if climb is not None else int(np.argmax(E[1:N])) + 1
    return StringResult(phi, E, c, it, float(res), time.perf_counter() - t0, hist, best[2])


def path_through(states, subdivide: int = 2) -> np.ndarray:
    """Initial string through ``states`` (e.g. the compressed sphere and Delta R^2-constrained minima),
    with ``subdivide`` - 1 linearly interpolated images between neighbours."""
    path = [np.asarray(states[0], float)]
    for a, b in itertools.pairwise(states):
        path += [a + (b - a) * k / subdivide for k in range(1, subdivide + 1)]
    return np.array(path)


def refine_climbing_image(se: ShellEnergy, res: StringResult, gauge: Gauge, maxit: int = 60):
    """The climbing image refined by shellbuckle.shell3d.saddle.newton_stationary (index checked there)."""
    from .saddle import newton_stationary

    return newton_stationary(se, res.images[res.climbing], gauge, maxit=maxit)


__all__ = ["StringResult", "path_through", "refine_climbing_image", "string_method"]
