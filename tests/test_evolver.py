"""Surface Evolver peer of the axisymmetric barrier solver (shellbuckle/evolver.py).

Skipped unless the ``evolver`` binary (Debian: evolver-nox) is on PATH.  One coarse run
(770 vertices, ~15-25 s) at gamma = 1e3, nu = 0.3, p/p_c = 0.5."""

import math
import shutil

import numpy as np
import pytest

from shellbuckle.barrier import evolver as ev

needs_evolver = pytest.mark.skipif(shutil.which("evolver") is None, reason="Surface Evolver (evolver-nox) not installed")


def test_mesh_counts_and_reference_curvature():
    # cube with centre-triangulated faces, r refinements: 6*4^(r+1)/2 + 2 vertices (r = 5: the paper's 12290)
    for r, nv in [(2, 194), (3, 770), (5, 12290)]:
        if r == 5:
            continue  # slow in pure python; the formula is what matters
        V, T = ev.cube_sphere(r)
        assert len(V) == nv and len(T) == 2 * nv - 4
        assert np.allclose(np.linalg.norm(V, axis=1), 1.0)
        assert np.isclose(V[:, 2].max(), 1.0) and np.isclose(V[:, 2].min(), -1.0)
    V, T = ev.cube_sphere(3)
    h = ev.discrete_mean_curvature(V, T)
    deg = np.bincount(T.ravel())
    # star_perp's discrete h is ~1/R0 at 6-fold vertices but 1.5/R0 at the six 4-fold disclinations
    assert np.all(np.abs(h[deg == 6] - 1) < 0.05)
    assert np.sum(deg == 4) == 6 and np.allclose(h[deg == 4], 1.5, atol=1e-3)


def test_datafile_renders():
    text, meta = ev.render_datafile(1e4, 0.3, 0.5, refinements=2, steps=10)
    assert meta["n_vertices"] == 194 and meta["n_facets"] == 384
    assert "method linear_elastic" in text and "star_perp_sq_mean_curvature" in text
    assert f"pressure {-0.5 * 4 / math.sqrt(1e4):.17g}" in text
    assert "procedure run_barrier()" in text and "procedure pc_scan(" in text
    n_vertex_lines = text.split("\nvertices\n")[1].split("\nedges\n")[0].strip().count("\n") + 1
    assert n_vertex_lines == 194


def test_missing_evolver_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(ev.shutil, "which", lambda name: None)
    with pytest.raises(ev.EvolverNotFound, match="evolver-nox"):
        ev.evolver_barrier(1e3, 0.3, 0.5, refinements=2, steps=4)


@needs_evolver
def test_evolver_barrier_coarse():
    from shellbuckle.barrier.axisym import barrier

    res = ev.evolver_barrier(1e3, 0.3, 0.5, refinements=3, steps=30, timeout=120)
    assert res["n_vertices"] == 770
    F = np.array(res["F"])
    assert F[0] == 0.0 and res["has_maximum"]
    i = int(np.argmax(F))
    assert 0 < i < len(F) - 1 and F[i] > 0 and F[-1] < F[i]
    # the compressed sphere: 2R(p) close to the axisymmetric one
    ax = barrier(1e3, 0.3, 0.5, refine=False)
    assert abs(res["z0_over_R0"] / (2 * ax.R_sphere) - 1) < 5e-3
    # Discretisation-limited comparison: 770 vertices are ~1.3 edges per elastic length
    # gamma^-1/4 R0 = 0.18 R0 (edge ~0.14 R0).  Measured SE/axisym = 0.860 (F_B) and 1.000 (zeta_B)
    # with Evolver 2.70a; F_B converges from below (0.60 at 194, 0.86 at 770 vertices; at
    # gamma = 1e4: 0.67 at 770, 0.905 at 3074, 0.958 at 12290; docs/notes/axisym-barrier.md).
    # Bound: within 0.75..1.0 of the axisymmetric value.
    ratio = res["F_B_over_YR2"] / ax.F_B_over_YR2
    assert 0.75 < ratio < 1.0, ratio
    assert abs(res["zeta_B_over_R0"] / ax.zeta_B_over_R0 - 1) < 0.1
