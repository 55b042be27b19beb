"""Enthalpy curves F(zeta) and F(Delta R^2) of the constrained 3D shell, forward and reverse, as rows.

Figs. Shapes and Lower_FB of the paper; the shapes as PNG (R(phi, theta) - R maps as in Fig. ShapesDisc, and
3D views; needs the plot extra).  The command is `shellbuckle shapes` (shellbuckle/cli/shapes.py).

Forward: zeta = pole indentation raised in equal steps from the compressed sphere, each constrained
minimum started from the previous one; reverse: lowered again from the last forward state.  Every
row carries the Newton flags (converged, second_order): a row with second_order = 0 is not a
minimum and is reported, never used as one.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from . import constraints as cs
from . import minimize as mn
from . import saddle as sd
from .energy import ShellEnergy


def enthalpy_curves(se: ShellEnergy, gauge: mn.Gauge, zeta_max: float, steps: int, reverse: bool = True):
    """Rows (direction, zeta, F - F_sphere, reaction force, converged, second_order, n_dimples) and the states."""
    sph = mn.compressed_sphere(se, gauge)
    zN0 = sph.x[3 * gauge.north + 2]
    fz = 3 * gauge.north + 2
    rows, states = [], []
    x = sph.x
    zetas = np.linspace(0.0, zeta_max, steps + 1)[1:]
    seq = [("forward", z) for z in zetas]
    if reverse:
        seq += [("reverse", z) for z in zetas[::-1][1:]] + [("reverse", 0.0)]
    for direction, z in seq:
        if direction == "forward" and rows and not rows[-1][5]:
            continue  # the forward branch was lost: no constrained minimum nearby (snap-through)
        r = mn.constrained_minimum(se, gauge, x, zN0 - z, maxit=40)
        if not (r.converged and r.second_order):
            rows.append((direction, float(z), r.energy - sph.energy, math.nan, int(r.converged),
                         int(r.second_order), -1))
            states.append(r.x)
            continue
        x = r.x
        force = -float(se.gradient(r.x)[fz])
        rows.append((direction, float(z), r.energy - sph.energy, force, int(r.converged), int(r.second_order),
                     sd.count_dimples(se, r.x) if z > 0 else 0))
        states.append(r.x)
    return rows, states, sph


@dataclass
class VariancePoint:
    """One constrained minimum at fixed Delta R^2 (and, if ``pole_fixed``, fixed pole distance)."""

    direction: str
    dR2: float  # Delta R^2 reached (units R0^2)
    F: float  # E - E(compressed sphere), units Y R0^2
    multiplier: float  # lambda = -dF/d(Delta R^2) along the branch
    zeta: float  # pole indentation: d_sphere - (z_N - z_S), units R0
    converged: bool
    second_order: bool
    n_dimples: int
    x: np.ndarray = field(repr=False)


def _variance_point(se, gauge, sph, x, target, fixed, direction, maxit=60):
    r = cs.constrained_newton(se, x, fixed, target, maxit=maxit)
    zN0 = sph.x[3 * gauge.north + 2]
    zeta = zN0 - r.x[3 * gauge.north + 2]
    ok = r.converged and r.second_order
    return VariancePoint(direction, r.variance, r.energy - sph.energy, r.multiplier, float(zeta), r.converged,
                         r.second_order, sd.count_dimples(se, r.x) if ok else -1, r.x)


def variance_curve(se: ShellEnergy, gauge: mn.Gauge, sph, targets, x_start=None, pole_fixed: bool = False,
                   reverse: bool = False, maxit: int = 60, fixed=None) -> list:
    """Constrained minima along ``targets`` (Delta R^2, ascending), each started from the previous
    accepted state (continuation); with ``reverse`` the branch is then followed back down from its last
    accepted state (the hysteresis of Fig. Lower_FB).  With ``pole_fixed`` the pole distance of
    ``x_start`` is held too (both constraints).  A failed point is kept (flags 0) and the next one
    starts from the last accepted state.  ``fixed`` overrides the pinned dofs (e.g. south_ring_fixed)."""
    fixed = gauge.fixed(pole_fixed) if fixed is None else fixed
    x = sph.x if x_start is None else x_start
    pts = []
    seq = [("forward", t) for t in targets]
    if reverse:
        seq += [("reverse", t) for t in list(targets)[::-1][1:]]
    for direction, t in seq:
        pt = _variance_point(se, gauge, sph, x, t, fixed, direction, maxit)
        pts.append(pt)
        if pt.converged and pt.second_order:
            x = pt.x
    return pts


def south_ring_fixed(se: ShellEnergy, gauge: mn.Gauge) -> np.ndarray:
    """The pole constraint with the south pole's one-ring pinned as well: pushing N towards a bare fixed
    S indents both poles by zeta/2 each (two dimples); with the ring pinned S cannot dimple, so the
    fixed-z states have the single dimple of the paper's construction ("one vertex fixed")."""
    t = se.mesh.triangles
    ring = np.unique(t[(t == gauge.south).any(axis=1)])
    dofs = (3 * ring[:, None] + np.arange(3)).ravel()
    return np.union1d(gauge.fixed(True), dofs)


def variance_maximum(se: ShellEnergy, gauge: mn.Gauge, sph, a: VariancePoint, b: VariancePoint,
                     pole_fixed: bool = False, rtol: float = 1e-6) -> VariancePoint:
    """The maximum of F(Delta R^2) between two accepted points whose multipliers bracket zero
    (lambda = -dF/d(Delta R^2) changes sign from - to +), by Brent's method on lambda."""
    from scipy.optimize import brentq

    if not (a.multiplier < 0 < b.multiplier):
        raise ValueError(f"multipliers {a.multiplier:g}, {b.multiplier:g} do not bracket a maximum")
    fixed = gauge.fixed(pole_fixed)
    cache = {}

    def lam(t):
        start = a.x if abs(t - a.dR2) < abs(t - b.dR2) else b.x
        cache[t] = _variance_point(se, gauge, sph, start, t, fixed, "max", maxit=200)
        return cache[t].multiplier

    t = brentq(lam, a.dR2, b.dR2, xtol=rtol * b.dR2)
    return cache.get(t) or _variance_point(se, gauge, sph, a.x, t, fixed, "max")


def curve_maximum(se, gauge, sph, pts, pole_fixed: bool = False):
    """Maximum of an ascending accepted forward curve (None if the multiplier never changes sign)."""
    ok = [p for p in pts if p.direction == "forward" and p.converged and p.second_order]
    for a, b in itertools.pairwise(ok):
        if a.multiplier < 0 < b.multiplier:
            return variance_maximum(se, gauge, sph, a, b, pole_fixed)
    return None


def depth_map_png(se: ShellEnergy, states, labels, path: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = se.mesh.vertices
    theta = np.degrees(np.arccos(np.clip(v[:, 2], -1, 1)))
    phi = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    k = len(states)
    fig = plt.figure(figsize=(5 * k, 8))
    for i, (x, lab) in enumerate(zip(states, labels)):
        d = -sd.radial_depth(se, x)  # R - R_fit
        ax = fig.add_subplot(2, k, i + 1)
        sc = ax.tripcolor(phi, theta, d, shading="gouraud", cmap="RdBu_r")
        ax.set_xlabel(r"$\phi$ [deg]")
        ax.set_ylabel(r"$\theta$ [deg]")
        ax.invert_yaxis()
        ax.set_title(lab, fontsize=9)
        fig.colorbar(sc, ax=ax, label=r"$R - \bar R$ [$R_0$]")
        X = x.reshape(-1, 3)
        a3 = fig.add_subplot(2, k, k + i + 1, projection="3d")
        surf = a3.plot_trisurf(X[:, 0], X[:, 1], X[:, 2], triangles=se.mesh.triangles, cmap="RdBu_r", linewidth=0,
                               antialiased=False)
        surf.set_array(d[se.mesh.triangles].mean(axis=1))  # colour = R - R_fit per triangle
        surf.autoscale()
        a3.set_box_aspect((1, 1, 1))
        a3.view_init(elev=25, azim=30)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def variance_rows(se, ga, p_ratio: float, constraint: str, steps: int, dr2_max=None, zeta=None, reverse: bool = True):
    """Rows (direction, Delta R^2, F - F_sphere, multiplier, zeta, converged, second_order, n_dimples) and states
    of a Delta R^2 sweep at p = p_ratio p_c (se's pressure; see variance_curve).  constraint "dr2": z free,
    from the compressed sphere up to dr2_max (default 2 x that of the axisymmetric barrier shape); "both":
    Delta R^2 about the z-only minimum at the fixed pole indentation zeta (default the axisymmetric zeta_B)."""
    from ..barrier.axisym import barrier as axisym_barrier

    sph = mn.compressed_sphere(se, ga)
    mk = {} if se.model_name is None else {"model": se.model_name, "model_params": se.model_resolved}
    ax = axisym_barrier(se.gamma, se.nu, p_ratio, **mk)  # the same model's axisymmetric barrier shape
    xa = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    if constraint == "dr2":
        vmax = dr2_max or 2 * cs.variance(xa)
        targets = vmax * np.linspace(0.0, 1.0, steps + 1)[1:] ** 2  # dense at small Delta R^2
        pts = variance_curve(se, ga, sph, targets, reverse=reverse)
    else:
        zeta = zeta or ax.zeta_B_over_R0
        f = zeta / ax.zeta_B_over_R0
        zN0 = sph.x[3 * ga.north + 2]
        r = mn.constrained_minimum(se, ga, sph.x + f * (xa - sph.x), zN0 - zeta)
        v0 = cs.variance(r.x)
        targets = v0 * np.linspace(0.5, 1.5, steps + 1)
        lo, hi = targets[targets < v0][::-1], targets[targets > v0]
        pts = [VariancePoint("z_only", v0, r.energy - sph.energy, 0.0, zeta, r.converged, r.second_order,
                             sd.count_dimples(se, r.x), r.x)]
        if r.converged and r.second_order:
            for side, name in ((lo, "down"), (hi, "up")):
                for p in variance_curve(se, ga, sph, side, x_start=r.x, pole_fixed=True):
                    p.direction = name
                    pts.append(p)
    rows = [(p.direction, p.dR2, p.F, p.multiplier, p.zeta, int(p.converged), int(p.second_order), p.n_dimples)
            for p in pts]
    return rows, [p.x for p in pts]


__all__ = ["depth_map_png", "enthalpy_curves", "variance_curve", "variance_rows"]
