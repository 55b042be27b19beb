"""GHMC (shellbuckle/simulate/ghmc.py): exact at a large dt, guarded against crumpled meshes, BAOAB's limit at small dt,
reproducible and resumable (issue 23)."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy import integrate

from shellbuckle.simulate.checks import Integrity, integrity_measure
from shellbuckle.simulate.langevin import Integrator, Langevin
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import block_error, resume, sample


@numba.njit(cache=True)
def soft_well(x, grad, pressure, params):
    """H = sum 4 sqrt(1 + x_i^2): curvature <= 4 (BAOAB stable below dt = 1), linear tails (strongly anharmonic)."""
    H = 0.0
    for i in range(x.size):
        r = math.sqrt(1.0 + x[i] * x[i])
        grad[i] = 4.0 * x[i] / r
        H += 4.0 * r
    return H


@numba.njit(cache=True)
def nan_beyond_one(x, grad, pressure, params):
    """Harmonic inside |x_i| < 1, nan outside (an invalid state)."""
    H = 0.0
    for i in range(x.size):
        grad[i] = x[i]
        H += 0.5 * x[i] * x[i] if abs(x[i]) < 1.0 else math.nan
    return H


def _mean_x2(scheme, dt, seed, n_samples=20000):
    lg = Langevin(soft_well, (0.0,), Integrator(dt=dt, kT=1.0, friction=1.0, scheme=scheme))
    st = lg.start(np.zeros(2), seed)
    lg.advance(st, 200)
    xs = np.empty(n_samples)
    for k in range(n_samples):
        lg.advance(st, 4)
        xs[k] = np.mean(st.x * st.x)
    return block_error(xs, 20), st


def test_ghmc_is_exact_at_a_dt_where_baoab_is_biased():
    """<x^2> of exp(-4 sqrt(1 + x^2)) by quadrature; at dt = 0.9 (acceptance ~0.56) GHMC meets it within 4 of its
    standard errors, BAOAB at the same dt misses it by more than 4 (its dt bias, ~+0.025)."""
    w = lambda x: math.exp(-4.0 * math.sqrt(1.0 + x * x))  # noqa: E731
    exact = integrate.quad(lambda x: x * x * w(x), -np.inf, np.inf)[0] / integrate.quad(w, -np.inf, np.inf)[0]
    (m, e), st = _mean_x2("ghmc", 0.9, 0)
    acc = st.acceptance()
    assert 0.3 < acc["acceptance"] < 0.9 and acc["rejected_invalid"] == 0
    assert abs(m - exact) < 4.0 * e, (m, e, exact)
    (mb, eb), _ = _mean_x2("baoab", 0.9, 0)
    assert (mb - exact) > 4.0 * eb, (mb, eb, exact)


def test_invalid_proposals_are_rejected():
    """A vertex kicked through the shell (the proposal Integrity calls crumpled) and a state of nan enthalpy are
    rejected: x and grad stay bit for bit, v is flipped, and the guard's counter says why."""
    sy = shell_system(1e4, n_vertices=42, kernel="fast")
    ig = Integrity(sy)
    it = Integrator(dt=0.1, kT=1e-3, friction=0.0, scheme="ghmc")  # friction 0: no refresh, the flip is visible
    lg = Langevin(sy.force, sy.params, it, guard=ig.guard())
    st = lg.start(sy.x_ref, 0, thermal_velocities=False)
    p0 = sy.x_ref.reshape(-1, 3)
    j = sy.tris[np.any(sy.tris == 0, axis=1)][0].max()  # a neighbour of vertex 0
    st.v[:3] = 1.5 * (p0[j] - p0[0]) / it.dt  # vertex 0 past its neighbour in one step: triangles fold over
    proposal = st.x + it.dt * (st.v - 0.5 * it.dt * st.grad)
    assert ig.crumpled(proposal) != ""
    x0, g0, v0 = st.x.copy(), st.grad.copy(), st.v.copy()
    lg.advance(st, 1)
    assert np.array_equal(st.x, x0) and np.array_equal(st.grad, g0) and np.array_equal(st.v, -v0)
    assert st.counters.tolist() == [1, 0, 1]
    # without the guard the same proposal is accepted or rejected by energy alone (a valid-looking finite H)
    lg2 = Langevin(sy.force, sy.params, it)
    st2 = lg2.start(sy.x_ref, 0, thermal_velocities=False)
    st2.v[:] = v0
    lg2.advance(st2, 1)
    assert st2.counters[2] == 0
    # a non-finite enthalpy is an invalid state too (no mesh guard needed)
    lg3 = Langevin(nan_beyond_one, (0.0,), Integrator(dt=0.5, kT=1.0, friction=0.0, scheme="ghmc"))
    st3 = lg3.start(np.array([0.5, 0.0]), 0, thermal_velocities=False)
    st3.v[:] = [4.0, 0.0]
    lg3.advance(st3, 1)
    assert st3.x.tolist() == [0.5, 0.0] and st3.v.tolist() == [-4.0, -0.0] and st3.counters.tolist() == [1, 0, 1]
    assert st3.enthalpy == 0.125


def test_guard_measure_is_integritys():
    """The numba measure against an independent numpy one (cross products), on thermal-like, folded and degenerate
    configurations; the guard's verdict is Integrity.reason's."""
    from shellbuckle.simulate.checks import integrity_valid

    sy = shell_system(1e3, n_vertices=162)
    ig = Integrity(sy)
    rng = np.random.default_rng(4)
    p0 = sy.x_ref.reshape(-1, 3)
    t = sy.tris

    def brute(x):
        p = x.reshape(-1, 3)
        n = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
        a = np.linalg.norm(n, axis=1)
        u = n / np.where(a > 0, a, 1.0)[:, None]
        n0 = np.cross(p0[t[:, 1]] - p0[t[:, 0]], p0[t[:, 2]] - p0[t[:, 0]])
        cos = np.einsum("ij,ij->i", u[ig.pairs[:, 0]], u[ig.pairs[:, 1]])
        return np.min(a / np.linalg.norm(n0, axis=1)), np.min(cos)

    configs = [sy.x_ref + s * rng.standard_normal(sy.x_ref.size) for s in (0.01, 0.05, 0.1)]
    flat = p0.copy()
    flat[t[3, 2]] = 0.5 * (flat[t[3, 0]] + flat[t[3, 1]])  # a zero-area triangle
    configs.append(flat.ravel())
    verdicts = set()
    for x in configs:
        r, c = integrity_measure(x, *ig.guard()[:3])
        rb, cb = brute(x)
        assert abs(r - rb) <= 1e-12 and abs(c - cb) <= 1e-12
        assert integrity_valid(r, c) == (ig.reason(r, c) == "")
        verdicts.add(bool(integrity_valid(r, c)))
    assert verdicts == {True, False}
    assert not integrity_valid(math.nan, 1.0)


def test_small_dt_accepts_almost_all_and_matches_baoab():
    """On a 162-vertex shell (gamma 1e3, Tbar 10) at dt 0.02 GHMC accepts > 99 % and its mean volume and enthalpy
    agree with BAOAB's at the same dt within 4 combined standard errors; at 8x the dt it accepts fewer."""
    sy = shell_system(1e3, n_vertices=162, kernel="fast")
    kT = sy.kT_of_tbar(10.0)
    means = {}
    for scheme in ("ghmc", "baoab"):
        tr = sample(sy, Integrator(dt=0.02, kT=kT, friction=1.0, scheme=scheme), 30000, 10, seed=3)
        means[scheme] = [block_error(s[s.size // 5:], 16) for s in (tr.volume, tr.enthalpy)]
        if scheme == "ghmc":
            assert tr.meta["acceptance"]["acceptance"] > 0.99
    for (mg, eg), (mb, eb) in zip(means["ghmc"], means["baoab"]):
        assert abs(mg - mb) < 4.0 * math.hypot(eg, eb), (mg, eg, mb, eb)
    tr = sample(sy, Integrator(dt=0.16, kT=kT, friction=1.0, scheme="ghmc"), 2000, 100, seed=3)
    assert tr.meta["acceptance"]["acceptance"] < 0.99


def test_same_seed_same_run_and_resume_is_uninterrupted(tmp_path):
    """Two runs from one seed are equal (in this process), and a run resumed from its checkpoint ends where the
    uninterrupted one does, counters included; BAOAB's records carry no acceptance."""
    sy = shell_system(1e3, n_vertices=42, kernel="fast", self_avoid=10.0)
    it = Integrator(dt=0.2, kT=sy.kT_of_tbar(100.0), friction=0.2, scheme="ghmc")
    a = sample(sy, it, 400, 20, seed=5, integrity=Integrity(sy))
    b = sample(sy, it, 400, 20, seed=5, integrity=Integrity(sy))
    assert np.array_equal(a.final_state.x, b.final_state.x) and np.array_equal(a.enthalpy, b.enthalpy)
    ck = tmp_path / "g.npz"
    sample(sy, it, 200, 20, seed=5, integrity=Integrity(sy), checkpoint=ck)
    c = resume(sy, it, ck, 200, 20, integrity=Integrity(sy))
    fa, fc = a.final_state, c.final_state
    assert np.array_equal(fa.x, fc.x) and np.array_equal(fa.v, fc.v) and np.array_equal(fa.rng_state, fc.rng_state)
    assert fa.counters.tolist() == fc.counters.tolist() and 0 < fa.counters[1] < fa.counters[0] == 400
    assert c.meta["acceptance"] == a.meta["acceptance"]
    assert "acceptance" not in sample(sy, Integrator(dt=0.05, kT=it.kT), 20, 20, seed=5).meta


def test_bad_settings():
    with pytest.raises(ValueError, match="scheme = 'hmc'"):
        Integrator(dt=0.1, kT=1.0, scheme="hmc")
    with pytest.raises(ValueError, match="kT > 0"):
        Integrator(dt=0.1, kT=0.0, scheme="ghmc")


def test_simulate_command_reports_the_acceptance(tmp_path, capsys):
    """`simulate --integrator ghmc`: the record carries the integrator and its counters, a resumed run continues
    them, and a BAOAB checkpoint is refused by a ghmc run (the scheme is part of the run's identity)."""
    import json

    from shellbuckle.cli import main

    base = ["simulate", "--gamma", "1e3", "--tbar", "100", "--n-vertices", "42", "--l-max", "4", "--steps", "200",
            "--dt", "0.2", "--kernel", "fast", "--self-avoid", "--no-progress", "--best-effort"]
    ck = str(tmp_path / "c.npz")
    main(base + ["--integrator", "ghmc", "--out", str(tmp_path / "a.h5"), "--checkpoint", ck])
    rec = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rec["integrator"] == "ghmc" and rec["proposed"] == 200 and rec["acceptance"] == rec["accepted"] / 200
    main(base + ["--integrator", "ghmc", "--out", str(tmp_path / "b.h5"), "--checkpoint", ck, "--resume"])
    rec2 = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rec2["proposed"] == 400 and rec2["steps"] == 400
    main(base + ["--out", str(tmp_path / "c.h5"), "--checkpoint", str(tmp_path / "d.npz")])
    assert "acceptance" not in json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert main(base + ["--integrator", "ghmc", "--out", str(tmp_path / "e.h5"), "--checkpoint",
                        str(tmp_path / "d.npz"), "--resume"]) == 2
    assert "scheme" in capsys.readouterr().err
    main(base + ["--integrator", "ghmc", "--vertex-area-guard", "--out", str(tmp_path / "f.h5")])
    rec3 = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rec3["vertex_area_guard"] is True and rec3["proposed"] == 200 and not rec3["crumpled"]


def test_vertex_area_guard_keeps_the_bending_energy_bounded():
    """The cotangent vertex areas partition the surface (their sum is the mesh's area, any shape).  A hot coarse shell
    (gamma 1e3, Tbar 1000, V 162) under the Integrity guard visits states with a vertex area A_v <= 0 (the bending
    energy's pole); with Integrity(vertex_areas=True) the same run never does, and the guard says so."""
    from shellbuckle.simulate.checks import vertex_areas

    sy = shell_system(1e3, n_vertices=162, kernel="fast", self_avoid=10.0 * 1000.0 / 1e3**0.5)
    ig = Integrity(sy)
    rng = np.random.default_rng(6)
    x = sy.x_ref + 0.05 * rng.standard_normal(sy.x_ref.size)
    p, t = x.reshape(-1, 3), sy.tris
    area = 0.5 * np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1).sum()
    assert abs(vertex_areas(x, ig.tris, sy.n_vertices).sum() - area) <= 1e-12 * area
    it = Integrator(dt=0.025, kT=sy.kT_of_tbar(1000.0), friction=0.2, scheme="ghmc")
    seen = {}
    for flag in (False, True):
        guard = Integrity(sy, vertex_areas=flag)
        xs = []
        tr = sample(sy, it, 3000, 20, seed=0, integrity=guard, on_sample=lambda st, xs=xs: xs.append(st.x.copy()))
        seen[flag] = [s for s in xs if vertex_areas(s, ig.tris, sy.n_vertices).min() <= 0.0]
        assert tr.stopped == ""
        if flag:
            assert tr.meta["acceptance"]["rejected_invalid"] > 0
    assert len(seen[False]) > 0 and seen[True] == []
    assert "pole" in Integrity(sy, vertex_areas=True).crumpled(seen[False][0]) and ig.crumpled(seen[False][0]) == ""
