"""3D barriers as records (the `barrier --method mesh|saddle` command and research/shell3d_study.py).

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

# what a model changes in a 3D barrier record (its key model_components)
MODEL_COMPONENTS = ("shell3d surface energy (energy, gradient, Hessian)", "axisymmetric start and comparison",
                    "p_ratio = p/p_c(model), the model's classical p_c")


def _model_keys(se: ShellEnergy, model) -> dict:
    """The record's model keys (none for model None: the paper's record, as it was)."""
    if model is None:
        return {}
    from ..barrier.meridian import model_pc_ratio

    return {"model": se.model_name, "model_params": se.model_resolved,
            "p_c_model_over_p_c": model_pc_ratio(model, se.model_resolved), "model_components": list(MODEL_COMPONENTS)}


def _setup(gamma, nu, p_ratio, kind, frequency, pole="regular", grading: float = 0.0, model=None, model_params=None):
    """(ShellEnergy, gauge, compressed sphere); with a model p = p_ratio p_c(model) (its classical p_c)."""
    if kind not in MESHES:
        raise ValueError(f"mesh = {kind!r} must be one of {sorted(MESHES)}")
    m = mn.oriented(MESHES[kind](frequency), pole)
    if grading:
        m = graded(m, grading)
    if model is None:
        se = ShellEnergy(m, gamma, nu, p_ratio * critical_pressure(gamma))
    else:
        from ..barrier.meridian import model_pc_ratio

        p = p_ratio * critical_pressure(gamma) * model_pc_ratio(model, model_params)
        se = ShellEnergy(m, gamma, nu, p, model=model, model_params=model_params)
    ga = mn.gauge_for(se)
    sph = mn.compressed_sphere(se, ga)
    if not (sph.converged and sph.second_order):
        from shellbuckle.errors import NumericalError

        raise NumericalError(f"compressed sphere failed at gamma={gamma}, p/p_c={p_ratio} on {kind} n={frequency}")
    return se, ga, sph


def saddle_barrier(gamma: float, nu: float, p_ratio: float, kind: str = "ico", frequency: int = 12,
                   axisym=None, pole="regular", maxit: int = 60, grading: float = 0.0, start=None,
                   keep_state: bool = False, trust: bool = False, trace: list | None = None, model=None,
                   model_params=None, solver: str | None = None) -> dict:
    """Index-1 saddle from the axisymmetric start; record with the axisymmetric comparison.
    ``grading`` a > 0: the mesh graded towards the pole (shellbuckle.shell3d.grading).
    ``start``: vertex positions to start from instead of the axisymmetric shape (pressure continuation:
    the saddle of a nearby pressure on the same mesh); the record's ``start`` says which was used.
    ``keep_state``: the record also carries the saddle's positions under ``x`` (not JSON-serialisable).
    ``trust``: the trust-region search (saddle.newton_stationary(trust=True)); the record's ``trust`` says
    which search ran.  ``trace``: passed to newton_stationary (one dict per iteration).  ``model``,
    ``model_params``: the model's surface energy on the mesh and in the axisymmetric start, p_ratio = p/p_c(model);
    the record names them (model, model_params, p_c_model_over_p_c, model_components).  ``solver``: of
    newton_stationary (default "direct" where PARDISO loads)."""
    t0 = time.perf_counter()
    ax = axisym or axisym_barrier(gamma, nu, p_ratio, model=model, model_params=model_params)
    se, ga, sph = _setup(gamma, nu, p_ratio, kind, frequency, pole, grading, model, model_params)
    if start is None:
        x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    else:
        x0 = np.array(start, float)
        if x0.shape != sph.x.shape:
            raise ValueError(f"start has {x0.size} coordinates; the {kind} n={frequency} mesh has {sph.x.size}")
    r = sd.newton_stationary(se, x0, ga, maxit=maxit, trust=trust, trace=trace, solver=solver)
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
        **_model_keys(se, model),
    }


# Below this many mean edge lengths per elastic length gamma^(-1/4) a converged index-1 "saddle" is a
# mesh artefact (gamma = 1e5 on 162 vertices, 0.19 edges: F_B 19x the axisymmetric barrier; ico n = 8 at
# gamma = 1e3, 1.2 edges: the search collapses); 1.8 edges give F_B 7 % low (docs/notes/shapes/).
MIN_EDGES_PER_ELASTIC_LENGTH = 1.5


def min_resolved_vertices(gamma: float, kind: str = "ico") -> int:
    """Smallest vertex count of a uniform ``kind`` mesh with MIN_EDGES_PER_ELASTIC_LENGTH (mean edge ~ c/n)."""
    c = 8 * ShellEnergy(MESHES[kind](8), 1.0).edge_length()
    n = math.ceil(MIN_EDGES_PER_ELASTIC_LENGTH * c * gamma**0.25)
    return (10 if kind in ("ico", "icosahedral") else 12) * n * n + 2


def edges_per_elastic_length(se: ShellEnergy) -> float:
    """gamma^(-1/4) / mean rest edge length; for a graded mesh the spacing at the fine pole: the mean edge of the
    ungraded mesh times the spacing factor there (1 - |a|).  (Before issue 23 the graded mesh's own mean edge was
    used, which is 0.96 / 0.92 of the ungraded one at |a| = 0.5 / 0.7: it overstated the pole resolution.)"""
    from .grading import pole_spacing_factor

    a = getattr(se.mesh, "grading", 0.0)
    h = getattr(se.mesh, "uniform_edge", None) if a else None
    return se.gamma ** -0.25 / ((h or se.edge_length()) * pole_spacing_factor(a))


def constrained_barrier(gamma: float, nu: float, p_ratio: float, kind: str = "ico", frequency: int = 12,
                        pole="regular", steps: int = 60, model=None, model_params=None, grading: float = 0.0,
                        keep_state: bool = False) -> dict:
    """The pole-distance-constrained barrier (Sec. III.E), with the branch's stability recorded (F_B None when
    not even the first step has a stable constrained minimum; converged says whether one had).  ``model``: as
    saddle_barrier (with a substrate the pole's height is measured from the fixed centre, not from S).
    ``grading``, ``keep_state`` (the state of the largest F under ``x``): as saddle_barrier."""
    t0 = time.perf_counter()
    se, ga, sph = _setup(gamma, nu, p_ratio, kind, frequency, pole, grading, model=model, model_params=model_params)
    zest = min(mn.pogorelov_zeta(gamma, p_ratio), 1.0)
    zN0 = sph.x[3 * ga.north + 2]
    fz = 3 * ga.north + 2
    x, best, points, complete, x_best = sph.x, (0.0, 0.0), [], False, sph.x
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
            best, x_best = (zeta, F), x
        if prev_force is not None and force < 0 < prev_force:
            complete = True
            break
        prev_force = force
    epl = edges_per_elastic_length(se)
    return {
        "gamma": gamma, "nu": nu, "p_ratio": p_ratio, "method": "mesh", "mesh": kind, "frequency": frequency,
        "n_vertices": se.n_vertices, "F_B_over_YR2": best[1] if points else None, "zeta_B_over_R0": best[0],
        "branch_complete": complete, "zeta_last_stable": points[-1][0] if points else 0.0,
        "converged": bool(points), "edges_per_elastic_length": epl, "resolved": epl >= MIN_EDGES_PER_ELASTIC_LENGTH,
        "curve": points, "seconds": time.perf_counter() - t0, "grading": grading,
        **({"x": x_best} if keep_state else {}), **_model_keys(se, model),
    }


# The error estimate of a 3D barrier (docs/notes/shapes/, "`barrier --method mesh|saddle`: resolution, ..."): the
# answer's mesh (frequency n) and two coarser ones (frequencies round(0.8 n), round(0.64 n)) give the observed
# order p of F(h) = F_0 + C h^p (h the mean rest edge); within EXPECTED_ORDER +- ORDER_TOLERANCE it confirms the
# asymptotic range (the bending discretisation is second order: 1.76-2.05 observed, docs/notes/shapes/), and only
# then is an error estimate given.
SEQUENCE_RATIOS = (0.8, 0.64)
EXPECTED_ORDER = 2.0
ORDER_TOLERANCE = 0.5
OBSERVED_ORDER = EXPECTED_ORDER  # (the name of earlier versions)


def observed_order(h, F) -> float | None:
    """The order p of F(h) = F_0 + C h^p through three points (h ascending: finest first), or None when the
    differences change sign (oscillation: no order) or no p in [0.05, 20] fits."""
    from scipy.optimize import brentq

    (h1, h2, h3), (F1, F2, F3) = h, F
    if not (0 < h1 < h2 < h3) or not all(math.isfinite(f) for f in F):
        return None
    d21, d32 = F2 - F1, F3 - F2
    if d21 == 0 or d32 / d21 <= 0:
        return None
    rho = d32 / d21

    def f(p):
        return (h3**p - h2**p) / (h2**p - h1**p) - rho

    lo, hi = 0.05, 20.0
    if f(lo) * f(hi) > 0:
        return None
    return float(brentq(f, lo, hi, xtol=1e-10))


def _limit(h_fine, F_fine, h_coarse, F_coarse, p):
    return F_fine + (F_fine - F_coarse) / ((h_coarse / h_fine) ** p - 1.0)


def sequence_estimate(h, F) -> dict:
    """Observed order and (where it confirms the asymptotic range) the error estimate of F[0] from three meshes
    (h ascending).  The limit is second-order Richardson on the two finest meshes; its error is the larger of
    |limit(p_obs) - limit(2)| and |limit(2; two finest) - limit(2; two coarsest)| (the three-mesh rule of
    docs/notes/shapes/); the error estimate of F[0] is |F[0] - limit| plus that error."""
    p = observed_order(h, F)
    out = {"observed_order": p, "order_confirmed": p is not None and abs(p - EXPECTED_ORDER) <= ORDER_TOLERANCE,
           "error_estimate": None, "F_B_richardson": None, "F_B_richardson_error": None}
    if out["order_confirmed"]:
        L2 = _limit(h[0], F[0], h[1], F[1], EXPECTED_ORDER)
        Lp = _limit(h[0], F[0], h[1], F[1], p)
        Lc = _limit(h[1], F[1], h[2], F[2], EXPECTED_ORDER)
        err = max(abs(Lp - L2), abs(L2 - Lc))
        out.update(error_estimate=abs(F[0] - L2) + err, F_B_richardson=L2, F_B_richardson_error=err)
    return out


def mesh_sequence(kind: str, frequency: int) -> list[int]:
    """The frequencies of the sequence: the answer's and round(0.8 n), round(0.64 n) (distinct, >= 2)."""
    out = [frequency]
    for r in SEQUENCE_RATIOS:
        f = max(2, round(r * frequency))
        if f < out[-1]:
            out.append(f)
    return out


# The default mesh of `barrier --method saddle` at gamma >= GRADED_FROM (docs/notes/shapes/, "Graded meshes"):
# graded towards N (grading.graded, a = DEFAULT_GRADING: the spacing at N is 0.3 of the uniform mesh's, at S 1.7),
# the smallest frequency with DEFAULT_POLE_EDGES edges per elastic length at N, where the dimple sits
# (saddle.axisym_start): 3.6 edges, where the uniform meshes' second-order error law (10 % at 1.54 edges at gamma
# 1e5, p/p_c 0.6) gives 1.8 %.  At gamma 1e5, p/p_c 0.6: ico n = 24, 5762 V, 3.74 edges, F_B 1.8 % below the
# axisymmetric barrier, against 10 % on the earlier default (uniform 10892 V, 1.54 edges).  Validated at gamma 1e5
# only: at gamma 1e3 (ico n = 10, a = -0.5) the dimple slides 44 degrees off N to the coarser mesh (the bias of
# docs/notes/shapes/, "Graded meshes"), so below GRADED_FROM the default stays the uniform resolved mesh.
DEFAULT_GRADING = -0.7
DEFAULT_POLE_EDGES = 3.6
GRADED_FROM = 1e5


def default_mesh(gamma: float, kind: str = "ico", method: str = "saddle") -> tuple[int, float]:
    """(frequency, grading) of the default mesh: for the saddle graded (DEFAULT_GRADING, DEFAULT_POLE_EDGES at N) at
    gamma >= GRADED_FROM, else (and for the constrained method, where the graded mesh has not been measured) the
    uniform default_vertices; InputError when its vertex count is outside the allowed range."""
    from shellbuckle import errors, params

    from . import ranges  # noqa: F401  (registers shape_vertices)
    from .mesh import frequency_for

    if gamma < GRADED_FROM or method != "saddle":
        return frequency_for(kind, default_vertices(gamma, kind)), 0.0
    c = 8 * ShellEnergy(MESHES[kind](8), 1.0).edge_length()
    n = math.ceil(DEFAULT_POLE_EDGES * c * gamma**0.25 * (1.0 - abs(DEFAULT_GRADING)))
    need = (10 if kind in ("ico", "icosahedral") else 12) * n * n + 2
    r = params.RANGES["shape_vertices"]
    if not r.contains(need):
        raise errors.InputError(
            f"gamma = {gamma:g}: the default graded {kind} mesh ({DEFAULT_POLE_EDGES} edges per elastic length at the "
            f"dimple) needs {need} vertices, outside the allowed range {r.text()}; give --vertices")
    return n, DEFAULT_GRADING


def default_vertices(gamma: float, kind: str = "ico") -> int:
    """The resolved default mesh: min_resolved_vertices, or InputError when it exceeds the allowed range."""
    from shellbuckle import errors, params

    from . import ranges  # noqa: F401  (registers shape_vertices)

    need = min_resolved_vertices(gamma, kind)
    r = params.RANGES["shape_vertices"]
    if not r.contains(need):
        raise errors.InputError(
            f"gamma = {gamma:g}: a resolved {kind} mesh ({MIN_EDGES_PER_ELASTIC_LENGTH} edges per elastic length "
            f"gamma^(-1/4)) needs vertices >= {need}, outside the allowed range {r.text()}; give --vertices "
            f"(an answer below {need} vertices is flagged under_resolved)")
    return need


def _sequence_runs(method, gamma, nu, p_ratio, kind, freqs, ax, trust, maxit, model=None, model_params=None,
                   grading: float = 0.0, keep_first: bool = False):
    runs = []
    mk = {} if model is None else {"model": model, "model_params": model_params}
    for f in freqs:
        mk = {**mk, "grading": grading, "keep_state": keep_first and not runs}
        if method == "saddle":
            # the plain search first (every landed record), the trust region where it does not end at an index-1
            # saddle: either answer passes the same index check (gamma 1e5, 0.85 on 11.6k V: the plain search
            # collapses, the trust region converges; gamma 100, 642 V: the same saddle, the plain one 2x faster)
            r = saddle_barrier(gamma, nu, p_ratio, kind, f, axisym=ax, maxit=maxit, **mk)
            if trust and not (r["is_saddle"] and r["F_B_over_YR2"] > 0):
                plain_seconds = r["seconds"]
                r = saddle_barrier(gamma, nu, p_ratio, kind, f, axisym=ax, trust=True, maxit=maxit, **mk)
                r["seconds"] += plain_seconds
            r["accepted"] = bool(r["is_saddle"] and r["F_B_over_YR2"] > 0)
        else:
            r = constrained_barrier(gamma, nu, p_ratio, kind, f, **mk)
            r.pop("curve")
            r["accepted"] = bool(r["branch_complete"] and r["F_B_over_YR2"] is not None and r["F_B_over_YR2"] > 0)
        runs.append(r)
        if not runs[0]["accepted"]:
            break  # no answer on the answer's mesh: the coarser meshes cannot give it an estimate
    return runs


def barrier_record(method: str, gamma: float, nu: float, p_ratio: float, kind: str = "ico",
                   n_vertices: int | None = None, trust: bool = True, maxit: int = 80, model=None,
                   model_params=None, grading: float | None = None, states: dict | None = None) -> dict:
    """The record of `barrier --method mesh|saddle` (also for scenes and the API), through validity.barrier.
    ``trust``: where the plain saddle search does not end at an index-1 saddle, the trust-region search is run
    from the same start (the record's ``trust`` says which search gave it).

    The answer is F_B on the mesh of about ``n_vertices`` vertices, uniform unless ``grading`` is given (default:
    default_mesh, graded at gamma >= GRADED_FROM; InputError if that is outside the allowed range); the sequence's
    coarser meshes have the same grading.  ``states``: a dict that receives the answer's state (``x``, flat 3V) and
    its mesh (``mesh``), for export (shellbuckle.shell3d.export).  Keys: those of the axisymmetric
    record (F_B_over_YR2, zeta_B_over_R0, error_estimate, F_B_richardson) plus method, mesh, n_vertices,
    edges_per_elastic_length, resolved, n_dimples, n_negative, the sequence (``sequence``: frequency,
    n_vertices, edges, F_B, accepted for each mesh), observed_order, order_confirmed, F_B_richardson_error,
    F_B_axisym and ratio_to_axisym; converged, flags, trusted from shellbuckle.validity.barrier.  With ``model``
    (``model_params``): the model's shell on every mesh and the axisymmetric barrier of the same model, p_ratio =
    p/p_c(model); the record names them (model, model_params, p_c_model_over_p_c, model_components).

    Flags: saddle: not_a_saddle and no_answer (F_B null; the last iterate's value as F_B_last_iterate) unless the
    search ends at an index-1 saddle with F_B > 0; mesh: branch_incomplete when the constrained branch loses
    stability before its force-free point (F_B is then a lower bound of the constrained maximum), no_answer when no
    step is stable; under_resolved below MIN_EDGES_PER_ELASTIC_LENGTH; order_unconfirmed (error_estimate and
    F_B_richardson null) when the sequence does not give an order within EXPECTED_ORDER +- ORDER_TOLERANCE."""
    from shellbuckle import errors, params, validity

    from . import ranges  # noqa: F401
    from .mesh import frequency_for

    if method not in ("mesh", "saddle"):
        raise errors.InputError(f"method = {method!r} must be 'mesh' or 'saddle'")
    if kind not in MESHES:
        raise errors.InputError(f"mesh = {kind!r} must be one of {sorted(MESHES)}")
    gamma = params.check("barrier_gamma", gamma, "gamma")
    nu = params.check("nu", nu)
    p_ratio = params.check("shape_p_ratio", p_ratio, "p_ratio")
    if n_vertices is None:
        frequency, a = default_mesh(gamma, kind, method)
        grading = a if grading is None else grading
    else:
        frequency = frequency_for(kind, params.check("shape_vertices", n_vertices, "vertices"))
    grading = 0.0 if grading is None else float(grading)
    t0 = time.perf_counter()
    ax = axisym_barrier(gamma, nu, p_ratio, model=model, model_params=model_params)
    freqs = mesh_sequence(kind, frequency)
    runs = _sequence_runs(method, gamma, nu, p_ratio, kind, freqs, ax, trust, maxit, model, model_params, grading,
                          keep_first=states is not None)
    rec = dict(runs[0])
    rec.pop("accepted")
    x = rec.pop("x", None)  # a state kept for the caller is no part of the record
    if states is not None:
        m = mn.oriented(MESHES[kind](frequency))
        states.update(x=x, mesh=graded(m, grading) if grading else m)
    flags = set()
    if method == "mesh":
        rec.update(n_dimples=1, n_negative=0)
        if rec["F_B_over_YR2"] is None:
            flags.add("no_answer")
        elif not rec["branch_complete"]:
            flags.add("branch_incomplete")
    elif not runs[0]["accepted"]:
        flags |= {"not_a_saddle", "no_answer"}
        rec["F_B_last_iterate"] = rec["F_B_over_YR2"]
        rec["F_B_over_YR2"] = None
    seq = [{"frequency": r["frequency"], "n_vertices": r["n_vertices"],
            "edges_per_elastic_length": r["edges_per_elastic_length"], "F_B_over_YR2": r["F_B_over_YR2"],
            "accepted": r["accepted"], "seconds": r["seconds"]} for r in runs]
    est = {"observed_order": None, "order_confirmed": False, "error_estimate": None, "F_B_richardson": None,
           "F_B_richardson_error": None}
    if len(runs) == 3 and all(r["accepted"] for r in runs):
        est = sequence_estimate([1.0 / r["edges_per_elastic_length"] for r in runs],
                                [r["F_B_over_YR2"] for r in runs])
    if rec["F_B_over_YR2"] is not None and not est["order_confirmed"]:
        flags.add("order_unconfirmed")
    F = rec["F_B_over_YR2"]
    rec.update(est, sequence=seq, F_B_axisym=ax.F_B_over_YR2, F_B_axisym_error=ax.error_estimate,
               ratio_to_axisym=None if F is None else F / ax.F_B_over_YR2, seconds=time.perf_counter() - t0,
               flags=sorted(flags))
    rec.pop("trusted", None)
    return validity.barrier(rec)


def cli_record(method: str, gamma: float, nu: float, p_ratio: float, kind: str = "ico",
               n_vertices: int | None = None, **kw) -> dict:
    """The `barrier --method mesh|saddle` record (barrier_record)."""
    return barrier_record(method, gamma, nu, p_ratio, kind, n_vertices, **kw)
