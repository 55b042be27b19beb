"""The sampler's force kernels on the paper's shell: exact (generated/shell3d.py, as it was), fast, parallel and simd
(generated/shell3d_sampler.py), each optionally with the excluded volume between non-neighbouring vertices.

* ``exact``: generated/shell3d.energy_gradient, bit for bit the trajectories the studies landed (the default).
* ``fast``: the fused in-place force of generated/shell3d_sampler.py; the same enthalpy, its gradient by reverse
  accumulation (~3.6x fewer operations), equal to the exact one to rounding (a few 1e-16 relative), so a
  trajectory agrees with the exact one until chaos amplifies the rounding, and the distributions agree.
* ``parallel``: the fast force in numba prange loops, bit for bit equal to ``fast`` with any number of threads
  (each vertex gathers its triangles in ascending order, the serial order).
* ``simd``: the fast force vectorised across triangles (force_into_simd: the kernels as loops over blocks of
  triangles in a structure of arrays, which LLVM packs into SIMD registers), bit for bit equal to ``fast``
  (no fastmath: packed IEEE arithmetic is the scalar one, lane by lane; the scatter keeps fast's order).

Self-avoidance (``self_avoid`` = eps > 0, in units of kappa), two terms, both zero on the rest shape:

* excluded volume: U = eps (r_c^2/r^2 - 1)^2 between vertices closer than r_c that share no edge; r_c =
  ``RC_FACTOR`` times the smallest rest distance of such a pair (a vertex cannot reach a far triangle's interior
  without coming within r_c of one of its corners, so the surface cannot pass through itself).  Its pairs come
  from a Verlet list (``neighbour="verlet"``, the default: the pairs within r_c + skin, skin = ``SKIN_FACTOR``
  r_c, rebuilt on the cell lists when a vertex has moved more than skin/2; the same terms as the cell list,
  summed in another order) or from the cell lists at every call (``neighbour="cells"``, the path before);
* fold barrier: U = eps ((c_min - c)/(1 + c))^2 on every pair of adjacent triangles whose normals' cosine c is
  below c_min = cos ``FOLD_START_DEG`` (a triangle folding flat onto its neighbour: an inverted triangle, the
  degeneration the hot shell showed; a vertex crossing its own 1-ring is not seen by the excluded volume);
* area barrier: U = eps ((a_min - a)/a)^2 on every triangle whose area ratio a = A/A0 is below a_min =
  ``AREA_START`` (an inversion through a zero-area triangle, which the fold barrier cannot see coming).

The two barriers act only where checks.Integrity's thresholds are near (folds past 120 degrees, areas below
0.3 of the rest area), beyond every state the valid thermal runs visited.  The scratch arrays (the Verlet
list's too) live in the params tuple: one sampler at a time per params (replicas in one process need their own
shell_system).
"""

from __future__ import annotations

import numba
import numpy as np

from generated import shell3d as _k
from generated import shell3d_sampler as _s

KERNELS = ("exact", "fast", "parallel", "simd")
NEIGHBOURS = ("verlet", "cells")  # how the excluded volume finds its pairs (the default first)
RC_FACTOR = 0.8
SKIN_FACTOR = 0.75  # the Verlet list's skin in units of r_c (chosen by measurement: research/verlet_skin_s9.txt)
VERLET_CAPACITY = 32  # list entries per vertex (pairs j > i); a longer list runs that call on the cell list
FOLD_START_DEG = 120.0  # valid thermal runs fold up to 119 degrees (checks.py); crumpled: past 150
AREA_START = 0.3  # valid thermal runs keep every triangle above 0.38 of its rest area (checks.py); crumpled: 0.1


@numba.njit(cache=False)
def exact_force(x, grad, pressure, params):
    """generated/shell3d.energy_gradient in the force protocol (the sampler's path before issue 23)."""
    tris, tpar, c0, nu, inv_gamma = params[:5]
    e, g = _k.energy_gradient(x, tris, tpar, c0, nu, pressure, inv_gamma)
    for i in range(x.size):
        grad[i] = g[i]
    return e


@numba.njit(cache=False)
def fast_force(x, grad, pressure, params):
    tris, tpar, c0, nu, inv_gamma, q, wv = params[:7]
    return _s.force_into(x, grad, tris, tpar, c0, nu, pressure, inv_gamma, q, wv)


@numba.njit(cache=False)
def parallel_force(x, grad, pressure, params):
    tris, tpar, c0, nu, inv_gamma, q, wv, vt_ptr, vt_tri, vt_corner, bt, ev = params[:12]
    return _s.force_into_parallel(x, grad, tris, tpar, c0, nu, pressure, inv_gamma, q, wv, vt_ptr, vt_tri,
                                  vt_corner, bt, ev)


@numba.njit(cache=False)
def simd_force(x, grad, pressure, params):
    tris, nu, inv_gamma, W, Wv, q, wv = params[0], params[3], params[4], params[5], params[6], params[7], params[8]
    return _s.force_into_simd(x, grad, tris, nu, pressure, inv_gamma, W, Wv, q, wv)


@numba.njit(cache=False)
def _plus_avoidance(e, x, grad, params):
    """e + the area barrier + the fold barrier + the excluded volume (in that order), their gradients added to grad."""
    skin, vref, nb_ptr, nb_idx, counts, ex_ptr, ex_idx, rc, eps, hinges, cmin, amin = params[-12:]
    e += _s.area_barrier(x, grad, params[0], params[1], amin, eps)[0]
    e += _s.fold_barrier(x, grad, hinges, cmin, eps)[0]
    return e + _s.excluded_volume_verlet(x, grad, ex_ptr, ex_idx, rc, eps, skin, vref, nb_ptr, nb_idx, counts)[0]


@numba.njit(cache=False)
def exact_force_avoiding(x, grad, pressure, params):
    return _plus_avoidance(exact_force(x, grad, pressure, params), x, grad, params)


@numba.njit(cache=False)
def fast_force_avoiding(x, grad, pressure, params):
    return _plus_avoidance(fast_force(x, grad, pressure, params), x, grad, params)


@numba.njit(cache=False)
def parallel_force_avoiding(x, grad, pressure, params):
    return _plus_avoidance(parallel_force(x, grad, pressure, params), x, grad, params)


@numba.njit(cache=False)
def simd_force_avoiding(x, grad, pressure, params):
    return _plus_avoidance(simd_force(x, grad, pressure, params), x, grad, params)


FORCES = {("exact", False): exact_force, ("fast", False): fast_force, ("parallel", False): parallel_force,
          ("simd", False): simd_force, ("exact", True): exact_force_avoiding, ("fast", True): fast_force_avoiding,
          ("parallel", True): parallel_force_avoiding, ("simd", True): simd_force_avoiding}


def incidence(tris: np.ndarray, n_vertices: int):
    """(vt_ptr, vt_tri, vt_corner): the triangles of every vertex in ascending order (CSR)."""
    flat = np.asarray(tris, np.int64).ravel()
    order = np.argsort(flat, kind="stable")  # within a vertex: ascending flat index, i.e. ascending triangle
    ptr = np.zeros(n_vertices + 1, np.int64)
    np.cumsum(np.bincount(flat, minlength=n_vertices), out=ptr[1:])
    return ptr, (order // 3).astype(np.int64), (order % 3).astype(np.int64)


def neighbours(tris: np.ndarray, n_vertices: int):
    """(ptr, idx): every vertex's edge neighbours, sorted (CSR)."""
    t = np.asarray(tris, np.int64)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e = np.unique(np.concatenate([e, e[:, ::-1]]), axis=0)  # sorted by (i, j)
    ptr = np.zeros(n_vertices + 1, np.int64)
    np.cumsum(np.bincount(e[:, 0], minlength=n_vertices), out=ptr[1:])
    return ptr, e[:, 1].copy()


def hinges(tris: np.ndarray) -> np.ndarray:
    """(u, v, w_A, w_B) per edge: triangles A = (u, v, w_A) and B = (v, u, w_B), both as oriented in tris."""
    opp = {}
    for a, b, c in np.asarray(tris, np.int64):
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            opp[(int(u), int(v))] = int(w)
    out = [(u, v, w, opp[(v, u)]) for (u, v), w in opp.items() if u < v]
    return np.array(out, dtype=np.int64).reshape(-1, 4)


def min_free_distance(x_ref: np.ndarray, ptr: np.ndarray, idx: np.ndarray) -> float:
    """The smallest rest distance between two vertices that share no edge."""
    p = np.asarray(x_ref, float).reshape(-1, 3)
    best = np.inf
    for i in range(p.shape[0]):
        d = np.linalg.norm(p[i + 1:] - p[i], axis=1)
        excl = idx[ptr[i]:ptr[i + 1]]
        excl = excl[excl > i] - i - 1
        d[excl] = np.inf
        if d.size:
            best = min(best, float(d.min()))
    return best


def _neighbour_scratch(neighbour: str, rc: float, n_vertices: int) -> tuple:
    """(skin, vref, nb_ptr, nb_idx, counts) of excluded_volume_verlet; skin 0 (the cell lists) for "cells"."""
    n = n_vertices if neighbour == "verlet" else 0
    return (SKIN_FACTOR * rc if neighbour == "verlet" else 0.0, np.full(3 * n_vertices, np.inf),
            np.zeros(n + 1, np.int64), np.zeros(VERLET_CAPACITY * n, np.int64), np.zeros(3, np.int64))


def with_neighbour(system, neighbour: str):
    """The self-avoiding ``system`` (a ShellSystem) with its excluded volume on ``neighbour`` (NEIGHBOURS) and a
    fresh list: the same force otherwise (the bench compares the two in one run)."""
    import dataclasses

    from shellbuckle import errors

    sa = system.info.get("self_avoid")
    _check_neighbour(neighbour)
    if sa is None:
        raise errors.InputError(f"neighbour = {neighbour!r}: system {system.name!r} has no self-avoidance")
    scratch = _neighbour_scratch(neighbour, sa["rc"], system.x_ref.size // 3)
    sa = {k: v for k, v in sa.items() if k not in ("neighbour", "skin_factor")}
    info = {**system.info, "self_avoid": {**sa, **_neighbour_info(neighbour)}}
    return dataclasses.replace(system, params=system.params[:-12] + scratch + system.params[-7:], info=info)


def _check_neighbour(neighbour: str) -> None:
    from shellbuckle import errors

    if neighbour not in NEIGHBOURS:
        raise errors.InputError(f"neighbour = {neighbour!r}: the excluded volume's pairs come from "
                                f"{' or '.join(NEIGHBOURS)}")


def _neighbour_info(neighbour: str) -> dict:
    return {"neighbour": neighbour, **({"skin_factor": SKIN_FACTOR} if neighbour == "verlet" else {})}


def verlet_counts(params) -> dict:
    """The Verlet list's counters of a self-avoiding params: force calls, rebuilds, calls on the cell list
    because the list overflowed (all 0 with neighbour "cells")."""
    c = params[-8]
    return {"calls": int(c[_s.VERLET_CALLS]), "builds": int(c[_s.VERLET_BUILDS]),
            "overflows": int(c[_s.VERLET_OVERFLOWS])}


def force_params(kernel: str, base: tuple, x_ref: np.ndarray, tris: np.ndarray, self_avoid: float, kappa: float,
                 neighbour: str = "verlet"):
    """(force, params, info) of a kernel on the paper's params base = (tris, tpar, c0, nu, inv_gamma); with
    self-avoidance its pairs from ``neighbour`` (NEIGHBOURS)."""
    from shellbuckle import errors

    if kernel not in KERNELS:
        raise errors.InputError(f"kernel = {kernel!r}: the sampler's force kernels are {', '.join(KERNELS)}")
    _check_neighbour(neighbour)
    if not (np.isfinite(self_avoid) and self_avoid >= 0.0):
        raise errors.InputError(f"self_avoid = {self_avoid!r}: the excluded-volume strength in units of kappa "
                                "must be >= 0 (0: off)")
    nv = x_ref.size // 3
    params = tuple(base)
    info = {"kernel": kernel}
    if kernel != "exact":
        info["kernel_module"] = "generated/shell3d_sampler.py"
        info["sampler_input_hash"] = _s.INPUT_HASH
    if kernel in ("fast", "parallel"):
        params += (np.zeros((nv, 7)), np.zeros((nv, 7)))
    if kernel == "parallel":
        params += incidence(tris, nv) + (np.zeros((tris.shape[0], 25)), np.zeros(nv))
    if kernel == "simd":
        params += _s.simd_scratch(np.asarray(base[1], float), np.asarray(base[2], float))
    if self_avoid > 0.0:
        ptr, idx = neighbours(tris, nv)
        rc = RC_FACTOR * min_free_distance(x_ref, ptr, idx)
        cmin = float(np.cos(np.radians(FOLD_START_DEG)))
        params += _neighbour_scratch(neighbour, float(rc), nv)
        params += (ptr, idx, float(rc), float(self_avoid * kappa), hinges(tris), cmin, AREA_START)
        info["self_avoid"] = {"eps_over_kappa": float(self_avoid), "rc": float(rc), "rc_factor": RC_FACTOR,
                              "fold_start_deg": FOLD_START_DEG, "area_start": AREA_START,
                              **_neighbour_info(neighbour)}
    return FORCES[(kernel, self_avoid > 0.0)], params, info
