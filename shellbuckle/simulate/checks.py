"""What a simulation answer must say about itself: the mesh's resolution, the shell's integrity, the
checkpoint it continues.  The flags themselves are those of shellbuckle.validity (one table); this module
computes the facts they are set from, and :func:`record` sends a simulation record through
``shellbuckle.validity.simulation``.

* **Resolution rule of the sampler.**  The mesh is resolved when its mean rest edge a is at most half the
  elastic length l_el = pi R0 gamma^(-1/4) (the paper's l_el, Eq. eq:lel): ``edges_per_l_el = l_el/a >= 2``,
  i.e. four edges per wavelength 2 pi/q_el of the buckling mode.  The scene effect used this rule from the
  start; the mesh study (docs/notes/simulation/, gamma = 1e3, Tbar = 1) found the thermal shift
  1 - p_c(T)/p_c,mesh(0) the same within +-0.02 at 3.7, 5.6 and 7.4 edges per l_el, and 2.6 (gamma = 1e4,
  V = 1002) is the coarsest mesh measured.  Below 2 the answer is flagged ``under_resolved`` (untrusted).
  The recorded harmonics are a separate, hard rule (the command refuses l_max^2 > 4 V).
* **Crumpled, not buckled** (flag ``collapsed``).  A sample whose smallest triangle has less than
  ``MIN_AREA_RATIO`` = 0.1 of its rest area, or two adjacent triangles folded flat onto each other (normals
  more than 150 degrees apart: an inverted triangle), or a run stopped by a zero-area triangle: the
  triangulated model has left its validity, so a volume drop there is not a buckling, and the run stops.
  Measured (from the rest shape at p = 0, dt 0.2, friction 0.2): valid runs keep every triangle above 0.38
  (gamma 1e3, V 642, Tbar 10, 2e4 steps at 0.2 p_c(0); folds up to 99 degrees) and 0.54 (gamma 1e4,
  V 1002, Tbar 100, 6000 steps; folds up to 119 degrees: kB T ~ kappa makes the mesh-scale normals rough);
  gamma 1e3, V 642, Tbar 30 folds past 150 degrees at step 130, drops below 0.1 of a rest area at step 200
  and then blows up (V ~ -4e9 at step 4000).  Not caught: a volume drop that precedes the degeneration (the
  same run is 20 % below its rest volume at step 100, before the first flat fold; a vertex pushed through the
  centre, whose fan of triangles turns inside out without a flat fold or a small area).  The measure is one numba
  function, :func:`integrity_measure`, shared with the GHMC guard (shellbuckle/simulate/ghmc.py), so "valid"
  means the same there.  ``Integrity(vertex_areas=True)`` adds a criterion: a vertex area <= 0 of the bending
  energy (:func:`vertex_areas`, the cotangent formula), past which that energy is unbounded below.
* **Checkpoints.**  A checkpoint continues one run: its mesh, vertex count, kernel hash and the run's
  physical and integrator parameters must equal the run's, else :func:`check_checkpoint` raises an
  InputError naming the mismatch (a checkpoint of another mesh used to be read into the wrong arrays:
  "malloc(): invalid size", SIGABRT).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from generated import classical as _cl
from generated import shell3d as _k
from shellbuckle import errors, formats
from shellbuckle import validity as _validity  # the one table of flags

MIN_EDGES_PER_L_EL = 2.0
MIN_AREA_RATIO = 0.1
MAX_FOLD_COS = math.cos(math.radians(150.0))


def l_el(gamma: float, R0: float = 1.0) -> float:
    """The elastic length pi R0 gamma^(-1/4) (Eq. eq:lel; generated.classical.boundary_x is l_el/R0)."""
    return R0 * _cl.boundary_x(gamma)


def resolution(system) -> dict:
    """The sampler's resolution rule (module docstring) for a ShellSystem: edges per l_el and resolved."""
    a = system.mean_edge()
    epl = l_el(system.gamma, system.R0) / a
    return {"mean_edge": a, "edges_per_l_el": epl, "min_edges_per_l_el": MIN_EDGES_PER_L_EL,
            "resolved": bool(epl >= MIN_EDGES_PER_L_EL)}


def mesh_strain(system, kT: float) -> float:
    """Thermal in-plane strain at the mesh scale, (kB T/(Y a^2))^(1/2) (docs/notes/simulation/: ~0.25 degenerates)."""
    return math.sqrt(kT / (system.Y * system.mean_edge() ** 2))


def _mean_edge_of(kind: str, frequency: int) -> float:
    from shellbuckle.shell3d.mesh import MESHES

    m = MESHES[kind](frequency)
    p, t = m.vertices, m.triangles
    return float(np.mean(np.linalg.norm(p[t[:, 0]] - p[t[:, 1]], axis=1)))


def resolved_vertices(gamma: float, kind: str = "ico") -> int:
    """The smallest vertex count of a ``kind`` mesh that the rule calls resolved at gamma."""
    per = {"ico": 10, "cube": 12}[kind]
    c = 8 * _mean_edge_of(kind, 8)  # mean edge ~ c/frequency
    f = max(1, math.ceil(MIN_EDGES_PER_L_EL * c / l_el(gamma)) - 1)
    while f * f * per + 2 <= 200_000 and l_el(gamma) / _mean_edge_of(kind, f) < MIN_EDGES_PER_L_EL:
        f += 1
    return per * f * f + 2


# ----------------------------------------------------------------------------- integrity of the shell


@numba.njit(cache=True)
def integrity_measure(x, tris, rest, pairs):
    """(smallest area / rest area, smallest cosine between adjacent triangles' normals) of flat positions x.

    The one definition of the measure (Integrity.measure and the GHMC guard both call it): area = |n|/2 with
    n = (b - a) x (c - a); a zero-area triangle has a zero normal (cosine 0 with every neighbour)."""
    nt = tris.shape[0]
    nrm = np.empty((nt, 3))
    ratio = np.inf
    for t in range(nt):
        a, b, c = 3 * tris[t, 0], 3 * tris[t, 1], 3 * tris[t, 2]
        ux, uy, uz = x[b] - x[a], x[b + 1] - x[a + 1], x[b + 2] - x[a + 2]
        wx, wy, wz = x[c] - x[a], x[c + 1] - x[a + 1], x[c + 2] - x[a + 2]
        nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        ln = math.sqrt(nx * nx + ny * ny + nz * nz)
        if not math.isfinite(ln):
            return math.nan, math.nan
        ratio = min(ratio, 0.5 * ln / rest[t])
        s = 1.0 / ln if ln > 0.0 else 1.0
        nrm[t, 0], nrm[t, 1], nrm[t, 2] = nx * s, ny * s, nz * s
    cos = 1.0 if pairs.shape[0] == 0 else np.inf
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        cos = min(cos, nrm[i, 0] * nrm[j, 0] + nrm[i, 1] * nrm[j, 1] + nrm[i, 2] * nrm[j, 2])
    return ratio, cos


@numba.njit(cache=True)
def vertex_areas(x, tris, n_vertices):
    """The bending energy's vertex areas A_v: sums of generated/shell3d.tri_curv's corner contributions (the
    cotangent formula, the force's own); A_v <= 0 is possible with obtuse triangles (the energy's pole at 0)."""
    out = np.zeros(n_vertices)
    for t in range(tris.shape[0]):
        i0, i1, i2 = tris[t, 0], tris[t, 1], tris[t, 2]
        c = _k.tri_curv(x[3 * i0], x[3 * i0 + 1], x[3 * i0 + 2], x[3 * i1], x[3 * i1 + 1], x[3 * i1 + 2],
                        x[3 * i2], x[3 * i2 + 1], x[3 * i2 + 2])
        out[i0] += c[3]
        out[i1] += c[7]
        out[i2] += c[11]
    return out


@numba.njit(cache=True)
def vertex_areas_positive(x, tris, n_vertices):
    """Whether every vertex area A_v of the bending energy is > 0 (Integrity(vertex_areas=True))."""
    a = vertex_areas(x, tris, n_vertices)
    for v in range(n_vertices):
        if not a[v] > 0.0:
            return False
    return True


@numba.njit(cache=True)
def integrity_valid(ratio, cos):
    """Whether Integrity.reason(ratio, cos) is '' (the mesh is valid): finite, ratio >= MIN_AREA_RATIO and cos >=
    MAX_FOLD_COS (numba, for the GHMC guard; the thresholds are this module's constants)."""
    return math.isfinite(ratio) and math.isfinite(cos) and ratio >= MIN_AREA_RATIO and cos >= MAX_FOLD_COS


class Integrity:
    """Detects a crumpled mesh (module docstring) from positions; one per system (rest areas, adjacency).

    vertex_areas=True adds a criterion (default off: the landed runs' criterion): a vertex area A_v <= 0 of the
    bending energy (cotangent formula; its energy (1/2 gamma) A_v (2H_v - c0)^2 with 2H_v ~ 1/A_v has a pole at
    A_v = 0 and is unbounded below past it) is crumpled too -- in :meth:`assess`, and in the GHMC guard."""

    def __init__(self, system, vertex_areas: bool = False):
        self.vertex_areas = bool(vertex_areas)
        self.n_vertices = int(system.x_ref.size // 3)
        self.tris = np.ascontiguousarray(system.tris, dtype=np.int64)
        self.rest = self._areas(system.x_ref)[0]
        edges = {}
        pairs = []
        for t, (a, b, c) in enumerate(self.tris):
            for u, v in ((a, b), (b, c), (c, a)):
                k = (min(u, v), max(u, v))
                if k in edges:
                    pairs.append((edges.pop(k), t))
                else:
                    edges[k] = t
        self.pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)

    def _areas(self, x):
        p = np.asarray(x, float).reshape(-1, 3)
        n = np.cross(p[self.tris[:, 1]] - p[self.tris[:, 0]], p[self.tris[:, 2]] - p[self.tris[:, 0]])
        a = np.linalg.norm(n, axis=1)
        return 0.5 * a, n / np.where(a > 0, a, 1.0)[:, None]

    def guard(self) -> tuple:
        """(tris, rest areas, adjacent pairs, vertex_areas, n_vertices): the GHMC guard's arguments (ghmc.py)."""
        return self.tris, self.rest, self.pairs, self.vertex_areas, self.n_vertices

    def assess(self, x) -> tuple[float, float, str]:
        """(smallest area ratio, smallest fold cosine, crumpled reason or ''), with the vertex-area criterion if on."""
        ratio, cos = self.measure(x)
        why = self.reason(ratio, cos)
        if not why and self.vertex_areas and not vertex_areas_positive(
                np.ascontiguousarray(x, dtype=np.float64).ravel(), self.tris, self.n_vertices):
            why = "crumpled: a vertex area of the bending energy <= 0 (its pole)"
        return ratio, cos, why

    def measure(self, x) -> tuple[float, float]:
        """(smallest area / rest area, smallest cosine between the normals of adjacent triangles)."""
        ratio, cos = integrity_measure(np.ascontiguousarray(x, dtype=np.float64).ravel(), *self.guard()[:3])
        return float(ratio), float(cos)

    def crumpled(self, x) -> str:
        """A reason if the mesh at x is crumpled, else ''."""
        return self.assess(x)[2]

    @staticmethod
    def reason(ratio: float, cos: float) -> str:
        """A reason if (smallest area ratio, smallest fold cosine) say crumpled, else ''."""
        if not (math.isfinite(ratio) and math.isfinite(cos)):
            return "crumpled: non-finite positions"
        if ratio < MIN_AREA_RATIO:
            return f"crumpled: a triangle at {ratio:.3g} of its rest area (< {MIN_AREA_RATIO:g})"
        if cos < MAX_FOLD_COS:
            deg = math.degrees(math.acos(max(cos, -1.0)))
            return f"crumpled: two adjacent triangles folded flat ({deg:.0f} degrees)"
        return ""


def stop_is_crumpled(stopped: str) -> bool:
    """Whether a run's stop reason (run.sample's ``stopped``) is a degenerate or crumpled mesh."""
    return stopped.startswith(("degenerate", "crumpled"))


# ----------------------------------------------------------------------------- checkpoints


def run_identity(system, integrator, **run) -> dict:
    """What a checkpoint must share with the run that continues it (system, integrator, ramp, sampling)."""
    ident = {"system": system.name, "mesh": system.info.get("mesh"), "n_vertices": system.n_vertices,
             "kernel_hash": system.info.get("input_hash"), "gamma": system.gamma, "nu": system.nu,
             "dt": integrator.dt, "kT": integrator.kT, "friction": integrator.friction, "mass": integrator.mass}
    ident.update(run)
    return ident


def check_checkpoint(path, state, meta: dict, expected: dict) -> None:
    """InputError unless the checkpoint (state, meta) continues the run described by ``expected``."""
    where = f"--checkpoint {path}"
    n3 = 3 * int(expected["n_vertices"])
    for k in ("x", "v", "grad"):
        arr = getattr(state, k)
        if arr.ndim != 1 or arr.size != n3:
            raise errors.InputError(f"{where}: {k} has {arr.size} coordinates, the run's mesh has {n3} "
                                    f"({expected['n_vertices']} vertices): the checkpoint is of another mesh")
    if state.rng_state.shape != (4,):
        raise errors.InputError(f"{where}: rng_state has shape {state.rng_state.shape}, expected (4,)")
    ident = meta.get("identity")
    if not isinstance(ident, dict):
        raise errors.InputError(f"{where}: the checkpoint does not record the run it belongs to (written by an "
                                "older version); start a new run")
    bad = []
    for k, want in expected.items():
        got = ident.get(k)
        same = (math.isclose(got, want, rel_tol=1e-12, abs_tol=0.0) if isinstance(want, float)
                and isinstance(got, (int, float)) else got == want)
        if not same:
            bad.append(f"{k} = {got!r} in the checkpoint, {want!r} in this run")
    if bad:
        raise errors.InputError(f"{where} is not a checkpoint of this run: {'; '.join(bad)} (resume with the "
                                "settings it was written with, or start a new run)")


# ----------------------------------------------------------------------------- the record


def record(rec: dict) -> dict:
    """A simulation record through shellbuckle.validity.simulation: ``collapsed`` from ``crumpled``,
    ``under_resolved`` from ``resolved``, non-finite numbers set to None (JSON without NaN)."""
    flags = set(rec.get("flags") or ())
    if rec.get("crumpled"):
        flags.add("collapsed")
    rec["flags"] = sorted(flags)
    rec = formats.json_safe(rec)
    return _validity.simulation(rec)
