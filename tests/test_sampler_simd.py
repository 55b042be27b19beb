"""The simd force kernel (generated/shell3d_sampler.py force_into_simd, issue 23): bit for bit the fast kernel,
to rounding the exact one; and the fused BAOAB loop, bit for bit the unfused one.

Whether LLVM vectorised the loops depends on the CPU it targets (NUMBA_CPU_NAME=generic packs no square root), so
it is not asserted here: `shellbuckle bench sampler` reports it (shellbuckle/bench/sampler_asm.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from generated import shell3d_sampler as _s
from shellbuckle.simulate import forces, rng
from shellbuckle.simulate.langevin import Integrator, Langevin, baoab_steps
from shellbuckle.simulate.model import shell_system

B = _s.SIMD_BLOCK


def _perturbed(sy, scale, seed=0):
    rng = np.random.default_rng(seed)
    return sy.x_ref + scale * rng.standard_normal(sy.x_ref.size)


@pytest.fixture(scope="module")
def shells():
    # 42, 162, 642 vertices: 80, 320, 1280 triangles (less than a block, a partial last block, whole blocks)
    return {(k, n): shell_system(1e4, n_vertices=n, kernel=k) for k in ("exact", "fast", "simd")
            for n in (42, 162, 642)}


def _force(sy, x, p):
    g = np.zeros_like(x)
    return sy.force(x, g, p, sy.params), g


@pytest.mark.parametrize("n", [42, 162, 642])
@pytest.mark.parametrize("scale,p", [(1e-3, 0.0), (3e-2, 0.02)])
def test_simd_equals_fast_bit_for_bit(shells, n, scale, p):
    """Packed IEEE arithmetic is the scalar one lane by lane and every sum keeps fast's order: equal bits, on
    every block layout, at a thermal and at a strongly deformed configuration under pressure; a second call on
    the same scratch gives the same (no state kept between calls); and the exact force to rounding."""
    fa, si, ex = shells[("fast", n)], shells[("simd", n)], shells[("exact", n)]
    assert si.tris.shape[0] % B != 0 or n == 642
    x = _perturbed(fa, scale, seed=n)
    ef, gf = _force(fa, x, p)
    es, gs = _force(si, x, p)
    assert es == ef and np.array_equal(gs, gf)
    es2, gs2 = _force(si, x, p)
    assert es2 == es and np.array_equal(gs2, gs)
    ee, ge = _force(ex, x, p)
    assert abs(es - ee) <= 1e-13 * abs(ee)
    assert np.max(np.abs(gs - ge)) <= 1e-12 * np.max(np.abs(ge))


def test_soa_loops_equal_the_scalar_kernels():
    """Each _soa_* loop is the printed kernel on its rows (the template's row layout): a block of real triangles
    (and of random vertex sums) through the loop equals the scalar kernel element by element."""
    sy = shell_system(1e4, n_vertices=162)
    tris, tpar = sy.params[0], sy.params[1]
    x = _perturbed(sy, 2e-2, seed=5)
    rng = np.random.default_rng(2)
    W = np.zeros(_s.SIMD_ROWS * B)
    for t in range(B):
        for c in range(3):
            for d in range(3):
                W[(_s.TRI_X + 3 * c + d) * B + t] = x[3 * tris[t, c] + d]
        for j in range(5):
            W[(_s.TRI_PAR + j) * B + t] = tpar[t, j]
    w = rng.standard_normal((B, 15))
    W[_s.CURV_OUT * B:(_s.CURV_OUT + 15) * B] = w.T.ravel()  # the vjp's weights, read before tri_curv writes q
    _s._soa_tri_curv_vjp(W, B)
    vjp = W[(_s.EG_OUT + 1) * B:(_s.EG_OUT + 10) * B].reshape(9, B).copy()
    _s._soa_tri_eg(W, B, 0.3, 0.01)
    _s._soa_tri_curv(W, B)
    rows = W.reshape(_s.SIMD_ROWS, B)
    for t in range(B):
        xs = rows[:9, t]
        assert np.array_equal(rows[_s.EG_OUT:_s.EG_OUT + 10, t], _s.tri_eg(*xs, *tpar[t], 0.3, 0.01))
        assert np.array_equal(rows[_s.CURV_OUT:_s.CURV_OUT + 15, t], _s.tri_curv(*xs))
        assert np.array_equal(vjp[:, t], _s.tri_curv_vjp(*xs, *w[t]))
    Wv = np.zeros(_s.VERT_ROWS * B)
    qv = np.column_stack([rng.standard_normal((B, 6)), rng.uniform(0.5, 1.5, (B, 2))])  # K, N, A, c0
    Wv[:8 * B] = qv.T.ravel()
    _s._soa_vertex_eg(Wv, B, 1e-4)
    out = Wv.reshape(_s.VERT_ROWS, B)[_s.VERT_OUT:]
    for t in range(B):
        assert np.array_equal(out[:, t], _s.vertex_eg(*qv[t], 1e-4))


def test_simd_with_self_avoidance_equals_fast():
    """The self-avoidance terms (scalar) on top of the simd force: the fast kernel's bits, with the terms acting
    (two non-neighbouring vertices pushed inside r_c)."""
    fa = shell_system(1e4, n_vertices=162, kernel="fast", self_avoid=1.0)
    si = shell_system(1e4, n_vertices=162, kernel="simd", self_avoid=1.0)
    plain = shell_system(1e4, n_vertices=162, kernel="simd")
    x = _perturbed(fa, 1e-3, seed=1).reshape(-1, 3)
    ptr, idx = forces.neighbours(fa.tris, x.shape[0])
    far = next(j for j in range(1, x.shape[0]) if j not in set(idx[ptr[0]:ptr[1]]) and
               np.linalg.norm(x[j] - x[0]) < 2.5 * np.linalg.norm(x[idx[ptr[0]]] - x[0]))
    x[0] += 0.8 * (x[far] - x[0])  # inside r_c of a vertex it shares no edge with
    x = x.ravel()
    ef, gf = _force(fa, x, 0.0)
    es, gs = _force(si, x, 0.0)
    assert es == ef and np.array_equal(gs, gf)
    assert es > _force(plain, x, 0.0)[0]  # the excluded volume acts


def test_simd_trajectory_is_the_fast_one():
    """Same force bits, same integrator: a simd run is the fast run, step for step."""
    runs = {}
    for k in ("fast", "simd"):
        sy = shell_system(1e4, n_vertices=162, kernel=k)
        lg = Langevin(sy.force, sy.params, Integrator(dt=0.2, kT=sy.kT_of_tbar(10.0), friction=0.2))
        st = lg.start(sy.x_ref, 11)
        lg.advance(st, 40)
        runs[k] = st.x.copy()
    assert np.array_equal(runs["simd"], runs["fast"]) and not np.array_equal(runs["fast"], sy.x_ref)


def test_simd_is_a_kernel_of_the_cli():
    from shellbuckle.cli import build_parser

    assert "simd" in forces.KERNELS
    sim = build_parser("simulate")._subparsers._group_actions[0].choices["simulate"]
    kernel = next(a for a in sim._actions if a.dest == "kernel")
    assert tuple(kernel.choices) == forces.KERNELS and kernel.default == "exact"


# ----------------------------------------------------------------------------- the gathers (session 9, part S2)


def _valences(tris, nv):
    return np.bincount(np.asarray(tris).ravel(), minlength=nv)


def _gathered(sy):
    """(force, scratch) of force_into_simd_gathered on a shell_system's paper params."""
    tris, tpar, c0, nu, ig = sy.params[:5]
    sc = _s.simd_gather_scratch(np.asarray(tris, np.int64), tpar, c0)

    def force(x, g, p):
        return _s.force_into_simd_gathered(x, g, tris, nu, p, ig, *sc)
    return force, sc


@pytest.mark.parametrize("mesh,n", [("ico", 42), ("ico", 162), ("ico", 642), ("ico", 2562), ("cube", 110),
                                    ("cube", 434)])
def test_gathered_simd_equals_fast(mesh, n):
    """The gathered kernel on 42/162/642/2562 vertices (80 .. 5120 triangles: less than a block, partial last
    blocks of triangles and of vertices, whole blocks) and the cube meshes (valence 4 and 6): fast's energy and
    gradient bits (np.array_equal, and even the int64 views: no zero changes sign), at a strongly deformed
    configuration under pressure; a second call on the same scratch gives the same."""
    fa = shell_system(1e4, mesh=mesh, n_vertices=n, kernel="fast")
    force, _ = _gathered(fa)
    assert set(_valences(fa.tris, fa.n_vertices).tolist()) == ({5, 6} if mesh == "ico" else {4, 6})
    x = _perturbed(fa, 3e-2, seed=n)
    ef, gf = _force(fa, x, 0.02)
    for _ in range(2):
        gs = np.zeros_like(x)
        es = force(x, gs, 0.02)
        assert es == ef and np.array_equal(gs, gf) and np.array_equal(gs.view(np.int64), gf.view(np.int64))


@pytest.mark.parametrize("mesh,n", [("ico", 162), ("ico", 642), ("cube", 434)])
def test_padded_tables_round_trip(mesh, n):
    """simd_scratch's tables: every (triangle, corner) in exactly one slot of its vertex, the slots of a vertex in
    ascending triangle order, the padding after them and only there, pointing at the block of W that stays zero
    (still zero after a force call); the corner tables give the triangles' corners."""
    sy = shell_system(1e4, mesh=mesh, n_vertices=n, kernel="fast")
    tris, nv, nt = np.asarray(sy.tris), sy.n_vertices, sy.tris.shape[0]
    force, (W, Wv, tv, tw, vg, vc, vn) = _gathered(sy)
    R, VR = _s.SIMD_ROWS, _s.GATHER_VROWS
    ntb, nvb = -(-nt // B), -(-nv // B)
    zero = ntb * R * B
    val = _valences(tris, nv)
    m = vg.size // (nvb * B)
    assert m == val.max() and W.size == zero + R * B
    seen = np.zeros((nt, 3), np.int64)
    for v in range(nv):
        slots = [((v // B) * m + j) * B + v % B for j in range(m)]
        last = -1
        for j, i in enumerate(slots):
            if j >= val[v]:
                assert vg[i] == vc[i] == vn[i] == zero
                continue
            tb, lane = divmod(int(vn[i]), R * B)
            t = tb * B + lane
            k, r = divmod(int(vg[i] - vn[i]), 3 * B)
            assert r == 0 and lane < B and vc[i] - vn[i] == 4 * k * B and tris[t, k] == v and t > last
            last = t
            seen[t, k] += 1
    assert np.all(seen == 1)
    t = np.arange(nt)
    for c in range(3):
        i = (3 * (t // B) + c) * B + t % B
        assert np.array_equal(tv[i], 3 * tris[:, c])
        v = tris[:, c]
        assert np.array_equal(tw[i], (v // B) * VR * B + v % B)
    force(_perturbed(sy, 3e-2, seed=3), np.zeros(3 * nv), 0.02)
    assert not np.any(W[zero:])


def _baoab_unfused(force, params, x, v, grad, pressure, inv_mass, dt, friction, kT, n_steps, rng_state, noise):
    """The reference: one pass per B, A, O (baoab_steps before its passes were fused), in numba below."""
    c1 = math.exp(-friction * dt)
    c2 = math.sqrt(max(1.0 - c1 * c1, 0.0) * kT * inv_mass)
    h = 0.5 * dt
    n = x.size
    H = 0.0
    for _ in range(n_steps):
        for i in range(n):
            v[i] -= h * inv_mass * grad[i]
            x[i] += h * v[i]
        if c2 > 0.0:
            rng.fill_normal(rng_state, noise)
            for i in range(n):
                v[i] = c1 * v[i] + c2 * noise[i]
        elif c1 != 1.0:
            for i in range(n):
                v[i] = c1 * v[i]
        for i in range(n):
            x[i] += h * v[i]
        H = force(x, grad, pressure, params)
        for i in range(n):
            v[i] -= h * inv_mass * grad[i]
    return H


@pytest.mark.parametrize("friction,tbar", [(0.2, 10.0), (0.0, 10.0), (0.5, 0.0)])
def test_fused_baoab_is_the_unfused_loop(friction, tbar):
    """Thermal, friction 0 (velocity Verlet) and kT = 0 with friction (damping only): the fused loop's x, v, grad,
    enthalpy and random state are the unfused loop's bits after 30 steps, in two calls (a checkpoint between)."""
    import numba

    ref = numba.njit(_baoab_unfused)
    sy = shell_system(1e4, n_vertices=162, kernel="simd")
    kT = sy.kT_of_tbar(tbar) if tbar else 0.0
    out = []
    for loop in (baoab_steps, ref):
        x = _perturbed(sy, 1e-3, seed=4)
        g = np.zeros_like(x)
        sy.force(x, g, 0.01, sy.params)
        st = rng.seed_state(9)
        v = np.random.default_rng(5).standard_normal(x.size) * 1e-3
        H = [loop(sy.force, sy.params, x, v, g, 0.01, 1.0, 0.2, friction, kT, k, st, np.empty_like(x))
             for k in (10, 20)]
        out.append((x, v, g, st, H))
    (xa, va, ga, sa, ha), (xb, vb, gb, sb, hb) = out
    assert np.array_equal(xa, xb) and np.array_equal(va, vb) and np.array_equal(ga, gb) and np.array_equal(sa, sb)
    assert ha == hb and not np.array_equal(xa, _perturbed(sy, 1e-3, seed=4))


class _Counting(np.ndarray):
    """An array that counts its element reads and writes by its tag (the simd kernel's passes, run as Python)."""

    counts: dict = {}

    def __getitem__(self, i):
        _Counting.counts[self.tag, "r"] = _Counting.counts.get((self.tag, "r"), 0) + 1
        return np.asarray(self)[i]

    def __setitem__(self, i, v):
        _Counting.counts[self.tag, "w"] = _Counting.counts.get((self.tag, "w"), 0) + 1
        np.asarray(self)[i] = v


def _counting(a, tag):
    c = np.array(a, dtype=float).view(_Counting)
    c.tag = tag
    return c


def test_bench_counts_the_indexed_accesses():
    """The bench's indexed accesses per triangle (counted in the source) are those the kernel makes: its
    triangle and vjp passes run as Python on counting arrays (x, wv: loads; grad, q: every write a
    read-modify-write)."""
    from shellbuckle.bench.sampler import indexed_accesses

    sy = shell_system(1e4, n_vertices=42, kernel="simd")
    tris, nu = sy.params[0], sy.params[3]
    W, Wv, q, wv = sy.params[5:9]
    nt = tris.shape[0]
    x, grad, qc, wvc = (_counting(a, t) for a, t in ((_perturbed(sy, 1e-3), "x"), (np.zeros(3 * sy.n_vertices), "grad"),
                                                      (q, "q"), (wv, "wv")))
    _Counting.counts = {}
    _s._simd_triangles.py_func(x, grad, tris, nu, 0.0, qc, W)
    _s._simd_vjp.py_func(grad, tris, wvc, W)
    c = _Counting.counts
    assert c["grad", "r"] == c["grad", "w"] and c["q", "r"] == c["q", "w"] and ("x", "w") not in c
    assert indexed_accesses(_s.__file__) == {"loads": (c["x", "r"] + c["wv", "r"]) / nt,
                                              "rmw": (c["grad", "w"] + c["q", "w"]) / nt}
