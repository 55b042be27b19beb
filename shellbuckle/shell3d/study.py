"""3D barriers as records (the `barrier --method mesh|saddle` command and tools/shell3d_study.py).

``saddle_barrier``: the transition state (index-1 saddle of the enthalpy) started from the
axisymmetric solver's barrier shape, F_B = E(saddle) - E(compressed sphere).
``constrained_barrier``: the paper's pole-distance constraint, max_zeta [F(zeta) - F(0)] along the
branch of constrained minima that pass the second-order check; if the branch loses stability
before its force-free point the record says so (``branch_complete`` False) and F_B is the largest
value on the stable part, a lower bound of the constrained maximum.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..barrier.axisym import barrier as axisym_barrier
from . import minimize as mn
from . import saddle as sd
from .energy import ShellEnergy, critical_pressure
from .grading import graded
from .mesh import MESHES


def _setup(gamma, nu, p_ratio, kind, frequency, pole="regular", grading: float = 0.0):
    if kind not in MESHES:
        raise ValueError(f"mesh = {kind!r} must be one of {sorted(MESHES)}")
    m = mn.oriented(MESHES[kind](frequency), pole)
    if grading:
        m = graded(m, grading)
    se = ShellEnergy(m, gamma, nu, p_ratio * critical_pressure(gamma))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    if not (sph.converged and sph.second_order):
        raise RuntimeError(f"compressed sphere failed at gamma={gamma}, p/p_c={p_ratio} on {kind} n={frequency}")
    return se, ga, sph


def saddle_barrier(gamma: float, nu: float, p_ratio: float, kind: str = "ico", frequency: int = 12,
                   axisym=None, pole="regular", maxit: int = 60, grading: float = 0.0, start=None,
                   keep_state: bool = False, trust: bool = False, trace: list | None = None) -> dict:
    """Index-1 saddle from the axisymmetric start; record with the axisymmetric comparison.
    ``grading`` a > 0: the mesh graded towards the pole (shellbuckle.shell3d.grading).
    ``start``: vertex positions to start from instead of the axisymmetric shape (pressure continuation:
    the saddle of a nearby pressure on the same mesh); the record's ``start`` says which was used.
    ``keep_state``: the record also carries the saddle's positions under ``x`` (not JSON-serialisable).
    ``trust``: the trust-region search (saddle.newton_stationary(trust=True)); the record's ``trust`` says
    which search ran.  ``trace``: passed to newton_stationary (one dict per iteration)."""
    t0 = time.perf_counter()
    ax = axisym or axisym_barrier(gamma, nu, p_ratio)
    se, ga, sph = _setup(gamma, nu, p_ratio, kind, frequency, pole, grading)
    if start is None:
        x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    else:
        x0 = np.array(start, float)
        if x0.shape != sph.x.shape:
            raise ValueError(f"start has {x0.size} coordinates; the {kind} n={frequency} mesh has {sph.x.size}")
    r = sd.newton_stationary(se, x0, ga, maxit=maxit, trust=trust, trace=trace)
    F = r.energy - sph.energy
    depth = sd.radial_depth(se, r.x)
    epl = edges_per_elastic_length(se)
    return {
        "gamma": gamma, "nu": nu, "p_ratio": p_ratio, "method": "saddle", "mesh": kind, "frequency": frequency,
        "grading": grading, "n_vertices": se.n_vertices, "F_B_over_YR2": F, "zeta_B_over_R0": float(depth.max()),
        "dimple_polar_angle": float(np.arccos(np.clip(r.x.reshape(-1, 3)[int(np.argmax(depth)), 2]
                                                      / np.linalg.norm(r.x.reshape(-1, 3)[int(np.argmax(depth))]),
                                                      -1, 1))),
        "F_B_axisym": ax.F_B_over_YR2, "ratio_to_axisym": F / ax.F_B_over_YR2,
        "converged": r.converged, "gradient_norm": r.gnorm, "newton_iterations": r.iterations,
        "n_negative": r.n_negative, "eigenvalues": r.eigenvalues, "is_saddle": r.is_saddle,
        "n_dimples": sd.count_dimples(se, r.x), "edges_per_elastic_length": epl,
        "resolved": epl >= MIN_EDGES_PER_ELASTIC_LENGTH, "seconds": time.perf_counter() - t0,
        "start": "axisymmetric" if start is None else "continuation", "trust": trust,
        **({"trust_version": sd.TRUST_VERSION} if trust else {}),
        **({"x": r.x} if keep_state else {}),
    }


# Below this many mean edge lengths per elastic length gamma^(-1/4) a converged index-1 "saddle" is a
# mesh artefact (gamma = 1e5 on 162 vertices, 0.19 edges: F_B 19x the axisymmetric barrier; ico n = 8 at
# gamma = 1e3, 1.2 edges: the search collapses); 1.8 edges give F_B 7 % low (docs/shapes.md).
MIN_EDGES_PER_ELASTIC_LENGTH = 1.5


def min_resolved_vertices(gamma: float, kind: str = "ico") -> int:
    """Smallest vertex count of a uniform ``kind`` mesh with MIN_EDGES_PER_ELASTIC_LENGTH (mean edge ~ c/n)."""
    c = 8 * ShellEnergy(MESHES[kind](8), 1.0).edge_length()
    n = math.ceil(MIN_EDGES_PER_ELASTIC_LENGTH * c * gamma**0.25)
    return (10 if kind in ("ico", "icosahedral") else 12) * n * n + 2


def edges_per_elastic_length(se: ShellEnergy) -> float:
    """gamma^(-1/4) / mean rest edge length; for a graded mesh the mean edge times the spacing factor at the
    fine pole (1 - a; the area average of the spacing factor 1 + a cos(theta) is 1)."""
    from .grading import pole_spacing_factor

    return se.gamma ** -0.25 / (se.edge_length() * pole_spacing_factor(getattr(se.mesh, "grading", 0.0)))


def constrained_barrier(gamma: float, nu: float, p_ratio: float, kind: str = "ico", frequency: int = 12,
                        pole="regular", steps: int = 60) -> dict:
    """The pole-distance-constrained barrier (Sec. III.E), with the branch's stability recorded."""
    t0 = time.perf_counter()
    se, ga, sph = _setup(gamma, nu, p_ratio, kind, frequency, pole)
    zest = min(mn.pogorelov_zeta(gamma, p_ratio), 1.0)
    zN0 = sph.x[3 * ga.north + 2]
    fz = 3 * ga.north + 2
    x, best, points, complete = sph.x, (0.0, 0.0), [], False
    prev_force = None
    for k in range(1, steps + 1):
        zeta = k * 3.0 * zest / steps
        r = mn.constrained_minimum(se, ga, x, zN0 - zeta)
        if not (r.converged and r.second_order):
            break
        x = r.x
        F = r.energy - sph.energy
        force = -float(se.gradient(x)[fz])
        points.append((zeta, F, force))
        if F > best[1]:
            best = (zeta, F)
        if prev_force is not None and force < 0 < prev_force:
            complete = True
            break
        prev_force = force
    return {
        "gamma": gamma, "nu": nu, "p_ratio": p_ratio, "method": "mesh", "mesh": kind, "frequency": frequency,
        "n_vertices": se.n_vertices, "F_B_over_YR2": best[1], "zeta_B_over_R0": best[0],
        "branch_complete": complete, "zeta_last_stable": points[-1][0] if points else 0.0,
        "curve": points, "seconds": time.perf_counter() - t0, "error_estimate": math.nan,
    }


# observed convergence order of the 3D barrier in the mesh spacing (docs/shapes.md)
OBSERVED_ORDER = 2.0


def cli_record(method: str, gamma: float, nu: float, p_ratio: float, kind: str, n_vertices: int) -> dict:
    """`barrier --method mesh|saddle` record: the keys of the axisymmetric record plus method, mesh,
    n_vertices, n_dimples, n_negative.  error_estimate is the Richardson estimate from a second mesh
    of 3/4 the frequency with the observed order OBSERVED_ORDER."""
    from .mesh import frequency_for

    if method not in ("mesh", "saddle"):
        raise ValueError(f"method = {method!r} must be 'mesh' or 'saddle'")
    if not 40 <= n_vertices <= 20000:
        raise ValueError(f"vertices = {n_vertices} must lie in [40, 20000]")
    n = frequency_for(kind, n_vertices)
    nc = max(3, round(0.75 * n))
    ax = axisym_barrier(gamma, nu, p_ratio)
    if method == "saddle":
        fine, coarse = (saddle_barrier(gamma, nu, p_ratio, kind, f, axisym=ax) for f in (n, nc))
        ok = fine["is_saddle"] and coarse["is_saddle"]
    else:
        fine, coarse = (constrained_barrier(gamma, nu, p_ratio, kind, f) for f in (n, nc))
        fine.pop("curve")
        ok = fine["branch_complete"] and coarse["branch_complete"]
        fine.update(n_dimples=1, n_negative=0)
    q = (n / nc) ** OBSERVED_ORDER - 1
    err = abs(fine["F_B_over_YR2"] - coarse["F_B_over_YR2"]) / q if ok else math.nan
    rich = fine["F_B_over_YR2"] + (fine["F_B_over_YR2"] - coarse["F_B_over_YR2"]) / q if ok else math.nan
    fine.update(error_estimate=err, F_B_richardson=rich, F_B_coarse=coarse["F_B_over_YR2"],
                n_vertices_coarse=coarse["n_vertices"], F_B_axisym=ax.F_B_over_YR2, trusted=bool(ok))
    return fine
