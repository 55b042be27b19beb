"""What a sampled shell looks like: intact, buckled (dimples, a volume drop) or crumpled (a broken mesh).

:func:`classify` reads one configuration:

* **crumpled** -- the mesh has left the model's validity: checks.Integrity's reason (a triangle below
  MIN_AREA_RATIO of its rest area, two adjacent triangles folded flat), or a *self-contact*: two vertices
  further apart than two edges along the mesh (not in each other's 2-ring) closer than ``CONTACT_FACTOR``
  times the smallest rest distance of such a pair (the surface has met itself);
* **buckled** -- the mesh is valid, it has a dimple, and the volume is at least ``DROP`` below the reference (the rest volume,
  or the caller's unbuckled volume at the pressure), with the inward dimples counted: connected sets (over mesh
  edges) of at least 3 vertices whose distance from the centroid is below median - max(0.1 R0, 4 sigma_r)
  (sigma_r = 1.4826 MAD of the radii: the thermal roughness is not a dimple);
* **intact** -- neither (a volume drop without a dimple is the thermal shrinking of a hot shell, not a buckle).

The counts are returned with the verdict, so a caller can tell one dimple (a Pogorelov buckle) from several.
Also returned, not part of the verdict: the smallest cotangent (Voronoi) vertex area A_v of the bending energy
over its rest value, and how many are <= 0.  With obtuse triangles A_v can reach zero and turn negative, where
the discrete bending energy (1/2 gamma) A_v (2H_v - c0)^2, 2H_v ~ 1/A_v, has a pole and is unbounded below: the
triangulated model is then no discretisation of a smooth shell (research/self_avoid_runs.py, ghmc).
"""

from __future__ import annotations

import numpy as np

from shellbuckle.simulate import checks
from shellbuckle.simulate.checks import vertex_areas

DROP = 0.05
CONTACT_FACTOR = 0.5


def rings(tris: np.ndarray, n_vertices: int, depth: int = 2):
    """(ptr, idx): every vertex's neighbours up to ``depth`` edges away (itself excluded), sorted (CSR)."""
    from shellbuckle.simulate.forces import neighbours

    ptr, idx = neighbours(tris, n_vertices)
    sets = [set(idx[ptr[v]:ptr[v + 1]]) for v in range(n_vertices)]
    for _ in range(depth - 1):
        sets = [s.union(*(sets[u] for u in s)) for s in sets]
    out = [np.array(sorted(s - {v}), np.int64) for v, s in enumerate(sets)]
    new_ptr = np.zeros(n_vertices + 1, np.int64)
    np.cumsum([o.size for o in out], out=new_ptr[1:])
    return new_ptr, np.concatenate(out)


class ShapeCheck:
    """classify() for one system (rest data, rings and contact distance computed once)."""

    def __init__(self, system):
        from shellbuckle.simulate.forces import min_free_distance

        self.system = system
        self.integrity = checks.Integrity(system)
        nv = system.n_vertices
        self.ptr1, self.idx1 = rings(system.tris, nv, 1)
        self.ptr2, self.idx2 = rings(system.tris, nv, 2)
        self.r_contact = CONTACT_FACTOR * min_free_distance(system.x_ref, self.ptr2, self.idx2)
        self.v_rest = system.volume(system.x_ref)
        self.tris = np.ascontiguousarray(system.tris, dtype=np.int64)
        self.a_rest = vertex_areas(np.ascontiguousarray(system.x_ref, dtype=np.float64), self.tris, nv)

    def vertex_area_ratios(self, x) -> np.ndarray:
        """A_v / A_v(rest) of the bending energy's vertex areas (module docstring)."""
        return vertex_areas(np.ascontiguousarray(x, dtype=np.float64).ravel(), self.tris,
                            self.system.n_vertices) / self.a_rest

    def contacts(self, x) -> int:
        """Pairs of vertices outside each other's 2-ring closer than r_contact."""
        from generated import shell3d_sampler as _s

        return int(_s.excluded_volume(np.ascontiguousarray(x, dtype=np.float64), np.zeros(x.size), self.ptr2,
                                      self.idx2, self.r_contact, 0.0)[1])

    def dimples(self, x) -> int:
        """Connected inward sets of >= 3 vertices (module docstring)."""
        p = np.asarray(x, float).reshape(-1, 3)
        r = np.linalg.norm(p - p.mean(axis=0), axis=1)
        med = np.median(r)
        sigma = 1.4826 * np.median(np.abs(r - med))
        inward = r < med - max(0.1 * self.system.R0, 4.0 * sigma)
        seen = np.zeros(r.size, bool)
        count = 0
        for v in np.flatnonzero(inward):
            if seen[v]:
                continue
            stack, size = [v], 0
            seen[v] = True
            while stack:
                u = stack.pop()
                size += 1
                for w in self.idx1[self.ptr1[u]:self.ptr1[u + 1]]:
                    if inward[w] and not seen[w]:
                        seen[w] = True
                        stack.append(w)
            count += size >= 3
        return int(count)

    def classify(self, x, v_ref: float | None = None) -> dict:
        """{'verdict': intact|buckled|crumpled, 'reason', 'volume_ratio', 'dimples', 'self_contacts',
        'min_area_ratio', 'min_fold_cos', 'min_vertex_area_ratio', 'nonpositive_vertex_areas'} of configuration x
        (v_ref: the unbuckled volume, default the rest's)."""
        ar, fc = self.integrity.measure(x)
        reason = self.integrity.reason(ar, fc)
        nc = self.contacts(x) if np.all(np.isfinite(x)) else 0
        if not reason and nc:
            reason = f"crumpled: {nc} self-contact(s) (vertices beyond the 2-ring closer than {self.r_contact:.3g} R0)"
        vr = self.system.volume(x) / (self.v_rest if v_ref is None else v_ref)
        nd = self.dimples(x) if np.all(np.isfinite(x)) else 0
        verdict = "crumpled" if reason else ("buckled" if vr < 1.0 - DROP and nd >= 1 else "intact")
        av = self.vertex_area_ratios(x)
        return {"verdict": verdict, "reason": reason, "volume_ratio": float(vr), "dimples": nd, "self_contacts": nc,
                "min_area_ratio": ar, "min_fold_cos": fc, "min_vertex_area_ratio": float(np.min(av)),
                "nonpositive_vertex_areas": int(np.sum(~(av > 0.0)))}
