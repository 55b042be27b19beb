"""The simd kernel's scatters against vertex-centric gathers, the fused BAOAB passes, and the normal deviates (issue
23, session 9, part S2), in one run: every comparison below is a ratio of times taken in the same run.

1. Indexed accesses on this machine: vectorised gathers (vgatherqpd, jit option noalias) against scalar indexed
   loads and scattered read-modify-writes (random indices, 32 kB and 1.2 MB tables), elements per ns.
2. The force alone (V = 1962, gamma = 1e5, a thermal configuration): fast, force_into_simd (the sampler's simd:
   scalar scatters), force_into_simd_gathered (vectorised gathers) and the same gathered code compiled without
   noalias (scalar gathers), interleaved, best of 300 single calls; all four give the same bits; and the gathered
   kernel's passes alone.
3. A BAOAB step (Tbar = 10, dt 0.2, friction 0.2), simd force: the previous (unfused) loop of commit f85a9e2
   against baoab_steps (fused); best of 400 blocks of 2 steps, interleaved (short blocks: under load a long block
   is nearly always cut by the scheduler, which the bench's "rest of a step" then counts); their trajectories
   compared bit for bit.
4. The rest of a step: the integrator's passes with a force that does nothing (fused and unfused), and the normal
   deviates alone (rng.fill_normal: xoshiro256** + the polar method, the stream the landed runs use), against a
   projection of a vectorised generator: 8 independent xoshiro256** streams in lanes (a different stream: measured
   only, not used) and Box-Muller on those uniforms (scalar libm log/sqrt/sin/cos: no SVML in this numba, so the
   transform is measured scalar; a vector math library would cut it, not measured here).

Usage: PYTHONPATH=$PWD python research/simd_gathers.py  (output: research/simd_gathers.txt)
"""

import math
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

from generated import shell3d_sampler as s
from shellbuckle.simulate import langevin, rng
from shellbuckle.simulate.model import shell_system

V, GAMMA, TBAR, DT, FRICTION = 1962, 1e5, 10.0, 0.2, 0.2
print(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} load {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
      f"numba {numba.__version__}")

sy = shell_system(GAMMA, n_vertices=V, kernel="simd")
fa = shell_system(GAMMA, n_vertices=V, kernel="fast")
tris, tpar, c0, nu, ig = sy.params[:5]
gparams = s.simd_gather_scratch(np.asarray(tris, np.int64), tpar, c0)
# the same loops without noalias: LLVM does not vectorise them (scalar indexed loads)
sc_gather_corners = numba.njit(error_model="numpy")(s._gather_corners.py_func)
sc_gather_vertex_sums = numba.njit(error_model="numpy")(s._gather_vertex_sums.py_func)
sc_gather_weights = numba.njit(error_model="numpy")(s._gather_weights.py_func)
sc_gather_gradient = numba.njit(error_model="numpy")(s._gather_gradient.py_func)
B, R, VR = s.SIMD_BLOCK, s.SIMD_ROWS, s.GATHER_VROWS
nt = tris.shape[0]
ntb, nvb = (nt + B - 1) // B, (V + B - 1) // B


@numba.njit
def gathered_scalar(x, grad, tris, nu, p, inv_gamma, W, Wv, tv, tw, vg, vc, vn):
    """force_into_simd_gathered with its gathers compiled without noalias (scalar indexed loads)."""
    m = vg.size // (nvb * B)
    e = 0.0
    for b in range(ntb):
        n = min(B, nt - b * B)
        Wb = W[b * R * B:(b + 1) * R * B]
        sc_gather_corners(Wb, x, tv, 3 * b * B, n)
        s._soa_tri_eg(Wb, n, nu, p)
        s._soa_tri_curv(Wb, n)
        for t in range(n):
            e += Wb[s.EG_OUT * B + t]
    eb = 0.0
    for b in range(nvb):
        n = min(B, V - b * B)
        Wb = Wv[b * VR * B:(b + 1) * VR * B]
        sc_gather_vertex_sums(Wb, W, vg, vc, vn, b * m * B, m, n)
        s._soa_vertex_eg(Wb, n, inv_gamma)
        for t in range(n):
            eb += Wb[s.VERT_OUT * B + t]
    e += eb
    for b in range(ntb):
        n = min(B, nt - b * B)
        Wb = W[b * R * B:(b + 1) * R * B]
        sc_gather_weights(Wb, Wv, tw, 3 * b * B, n)
        s._soa_tri_curv_vjp(Wb, n)
    for b in range(nvb):
        sc_gather_gradient(grad, Wv[b * VR * B:(b + 1) * VR * B], W, vg, b * m * B, b * B, m, min(B, V - b * B))
    return e


@numba.njit
def no_force(x, grad, pressure, params):
    return 0.0


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_sampler_simd import _baoab_unfused  # noqa: E402  (the tests' reference: baoab_steps of commit f85a9e2)

baoab_unfused = numba.njit(_baoab_unfused)


def _timed(f, args):
    t = time.perf_counter()
    f(*args)
    return time.perf_counter() - t


def best_of(cases, blocks, reps, per):
    for f in cases.values():
        f()
    best = {k: math.inf for k in cases}
    for _ in range(blocks):
        for k, f in cases.items():
            t = time.perf_counter()
            for _ in range(reps):
                f()
            best[k] = min(best[k], (time.perf_counter() - t) / reps / per * 1e9)
    return best


# 1. indexed accesses on this machine


def _gather_body(out, a, idx, reps):
    for _ in range(reps):
        for i in range(idx.size):
            out[i] = a[idx[i]]


def _rmw_body(a, b, idx, reps):
    for _ in range(reps):
        for i in range(idx.size):
            a[idx[i]] += b[i]


kinds = {"vectorised gather (noalias)": numba.njit(error_model="numpy", noalias=True)(_gather_body),
         "scalar indexed loads": numba.njit(error_model="numpy")(_gather_body),
         "scalar scattered read-modify-writes": numba.njit(error_model="numpy")(_rmw_body)}
print("\n## 1. indexed accesses, one core (elements per ns, best of 5 x 200 passes over 4096 random indices)")
g = np.random.default_rng(0)
for size in (4096, 150_000):
    a = g.standard_normal(size)
    idx = g.integers(0, size, 4096).astype(np.int64)
    vals = g.standard_normal(4096)
    row = []
    for k, f in kinds.items():
        args = (a.copy(), vals, idx, 200) if "write" in k else (np.empty(4096), a, idx, 200)
        f(*args)
        row.append(f"{k} {4096 * 200 / min(_timed(f, args) for _ in range(5)) / 1e9:.2f}")
    print(f"table {8 * size / 1024:.0f} kB: " + ", ".join(row))

# 2. the force alone
x = sy.x_ref + 1e-3 * np.random.default_rng(1).standard_normal(sy.x_ref.size)
g0, g1, g2, g3 = (np.zeros_like(x) for _ in range(4))
e_fast = fa.force(x, g0, 0.0, fa.params)
e_simd = sy.force(x, g1, 0.0, sy.params)
e_gat = s.force_into_simd_gathered(x, g2, tris, nu, 0.0, ig, *gparams)
e_gsc = gathered_scalar(x, g3, tris, nu, 0.0, ig, *gparams)
assert e_fast == e_simd == e_gat == e_gsc and all(np.array_equal(g0, h) for h in (g1, g2, g3))
W, Wv, tv, tw, vg, vc, vn = gparams
m = vg.size // (nvb * B)


@numba.njit
def p_corners(x, W, tv):
    for b in range(ntb):
        s._gather_corners(W[b * R * B:(b + 1) * R * B], x, tv, 3 * b * B, min(B, nt - b * B))


@numba.njit
def p_tri_arith(W, nu):
    for b in range(ntb):
        Wb = W[b * R * B:(b + 1) * R * B]
        s._soa_tri_eg(Wb, min(B, nt - b * B), nu, 0.0)
        s._soa_tri_curv(Wb, min(B, nt - b * B))


@numba.njit
def p_vertex_sums(Wv, W, vg, vc, vn):
    for b in range(nvb):
        s._gather_vertex_sums(Wv[b * VR * B:(b + 1) * VR * B], W, vg, vc, vn, b * m * B, m, min(B, V - b * B))


@numba.njit
def p_vert_arith(Wv, ig):
    for b in range(nvb):
        s._soa_vertex_eg(Wv[b * VR * B:(b + 1) * VR * B], min(B, V - b * B), ig)


@numba.njit
def p_weights(W, Wv, tw):
    for b in range(ntb):
        s._gather_weights(W[b * R * B:(b + 1) * R * B], Wv, tw, 3 * b * B, min(B, nt - b * B))


@numba.njit
def p_vjp_arith(W):
    for b in range(ntb):
        s._soa_tri_curv_vjp(W[b * R * B:(b + 1) * R * B], min(B, nt - b * B))


@numba.njit
def p_gradient(grad, Wv, W, vg):
    for b in range(nvb):
        s._gather_gradient(grad, Wv[b * VR * B:(b + 1) * VR * B], W, vg, b * m * B, b * B, m, min(B, V - b * B))


cases = {"fast force": lambda: fa.force(x, g0, 0.0, fa.params),
         "simd force (scalar scatters)": lambda: sy.force(x, g1, 0.0, sy.params),
         "gathered, vectorised (vgatherqpd)": lambda: s.force_into_simd_gathered(x, g2, tris, nu, 0.0, ig, *gparams),
         "gathered, scalar (no noalias)": lambda: gathered_scalar(x, g3, tris, nu, 0.0, ig, *gparams),
         "  corners gathered (9 per triangle)": lambda: p_corners(x, W, tv),
         "  tri_eg + tri_curv (arithmetic)": lambda: p_tri_arith(W, nu),
         "  vertex sums gathered (10 per slot)": lambda: p_vertex_sums(Wv, W, vg, vc, vn),
         "  vertex_eg (arithmetic)": lambda: p_vert_arith(Wv, ig),
         "  vjp weights gathered (21 per triangle)": lambda: p_weights(W, Wv, tw),
         "  tri_curv_vjp (arithmetic)": lambda: p_vjp_arith(W),
         "  gradient gathered (3 per slot)": lambda: p_gradient(g2, Wv, W, vg)}
best = best_of(cases, 300, 1, V)
ref = best["gathered, vectorised (vgatherqpd)"]
print(f"\n## 2. the force alone, V = {V}, T = {nt}, max valence {m} (ns per vertex, best of 300 single calls, one run; "
      "the passes: of the vectorised gathered kernel)")
for k, v in best.items():
    print(f"{k:<42s} {v:7.1f}  ({100 * v / ref:5.1f} % of the gathered force)")
ar = sum(v for k, v in best.items() if "arithmetic" in k)
ga = sum(v for k, v in best.items() if k.startswith("  ") and "gathered" in k)
sc = best["simd force (scalar scatters)"]
print(f"simd (scatters) / gathered vectorised = {sc / ref:.2f}x, / gathered scalar = "
      f"{sc / best['gathered, scalar (no noalias)']:.2f}x; fast / simd = {best['fast force'] / sc:.2f}x; gathered:"
      f" arithmetic {ar:.1f} ns ({100 * ar / ref:.0f} %), gathers {ga:.1f} ns ({100 * ga / ref:.0f} %), the rest "
      f"(energy sums in order, block slicing, calls) {ref - ar - ga:.1f} ns")

# 3. a BAOAB step
kT = sy.kT_of_tbar(TBAR)
states = {}
loops = {"simd, unfused loop (f85a9e2)": baoab_unfused, "simd, fused loop (baoab_steps)": langevin.baoab_steps}
for k in loops:
    xs = sy.x_ref.copy()
    gs = np.zeros_like(xs)
    sy.force(xs, gs, 0.0, sy.params)
    st = rng.seed_state(1)
    vs = np.zeros_like(xs)
    rng.fill_normal(st, vs)
    vs *= math.sqrt(kT)
    states[k] = (xs, vs, gs, st, np.empty_like(xs))
NSTEP = 2  # short blocks: under load, a long block is nearly always cut by the scheduler, a short one often not
step_cases = {k: (lambda k=k: loops[k](sy.force, sy.params, states[k][0], states[k][1], states[k][2], 0.0, 1.0, DT,
                                      FRICTION, kT, NSTEP, states[k][3], states[k][4])) for k in loops}
sb = best_of(step_cases, 400, 1, V * NSTEP)
(xa, va, *_), (xb, vb, *_) = states.values()
same = np.array_equal(xa, xb) and np.array_equal(va, vb)
print(f"\n## 3. a BAOAB step (Tbar {TBAR}, dt {DT}, friction {FRICTION}; ns per vertex-step, best of 400 blocks of "
      f"{NSTEP} steps)")
for k, v in sb.items():
    print(f"{k:<42s} {v:7.1f}")
print(f"unfused / fused = {sb['simd, unfused loop (f85a9e2)'] / sb['simd, fused loop (baoab_steps)']:.3f}x; the two "
      f"trajectories equal bit for bit after {401 * NSTEP} steps: {same}")

# 4. the rest of a step and the normal deviates
n = 3 * V
xr, vr, gr = np.zeros(n), np.zeros(n), np.zeros(n)
sr, noise = rng.seed_state(3), np.empty(n)


@numba.njit
def xoshiro8(s8, out):
    """8 xoshiro256** streams in lanes (s8: 4 x 8 words), uniforms in [0, 1)."""
    for j in range(0, out.size - 7, 8):
        for lane in range(8):
            s0, s1, s2, s3 = s8[0, lane], s8[1, lane], s8[2, lane], s8[3, lane]
            r = s1 * np.uint64(5)
            r = ((r << np.uint64(7)) | (r >> np.uint64(57))) * np.uint64(9)
            t = s1 << np.uint64(17)
            s2 ^= s0
            s3 ^= s1
            s1 ^= s2
            s0 ^= s3
            s2 ^= t
            s3 = (s3 << np.uint64(45)) | (s3 >> np.uint64(19))
            s8[0, lane], s8[1, lane], s8[2, lane], s8[3, lane] = s0, s1, s2, s3
            out[j + lane] = float(r >> np.uint64(11)) * (1.0 / 9007199254740992.0) + 0.5 / 9007199254740992.0


@numba.njit(error_model="numpy")
def box_muller(u, out):
    for j in range(0, u.size - 1, 2):
        r = math.sqrt(-2.0 * math.log(u[j]))
        out[j] = r * math.cos(2.0 * math.pi * u[j + 1])
        out[j + 1] = r * math.sin(2.0 * math.pi * u[j + 1])


s8 = np.array([[rng.seed_state(10 + i)[w] for i in range(8)] for w in range(4)], dtype=np.uint64)
u = np.empty(n)
rest = {"BAOAB passes, no force (before, unfused)":
        lambda: baoab_unfused(no_force, (0,), xr, vr, gr, 0.0, 1.0, DT, FRICTION, kT, 50, sr, noise),
        "BAOAB passes, no force (after, fused)":
        lambda: langevin.baoab_steps(no_force, (0,), xr, vr, gr, 0.0, 1.0, DT, FRICTION, kT, 50, sr, noise),
        "  normals: rng.fill_normal (polar, 3 per vertex)": lambda: [rng.fill_normal(sr, noise) for _ in range(50)],
        "  uniforms: 8 xoshiro256** streams in lanes": lambda: [xoshiro8(s8, u) for _ in range(50)],
        "  Box-Muller on them (scalar libm)": lambda: [box_muller(u, noise) for _ in range(50)]}
rb = best_of(rest, 60, 1, V * 50)
print("\n## 4. the rest of a step (ns per vertex-step, 3 deviates a vertex; best of 60 x 50 steps)")
for k, v in rb.items():
    print(f"{k:<50s} {v:7.2f}")
vec = rb["  uniforms: 8 xoshiro256** streams in lanes"] + rb["  Box-Muller on them (scalar libm)"]
passes = rb["BAOAB passes, no force (after, fused)"] - rb["  normals: rng.fill_normal (polar, 3 per vertex)"]
print(f"the passes without their normals: {passes:.2f} ns; a vectorised-uniform generator with Box-Muller: "
      f"{vec:.2f} ns against the polar stream's {rb['  normals: rng.fill_normal (polar, 3 per vertex)']:.2f} ns")
polar = rb["  normals: rng.fill_normal (polar, 3 per vertex)"]
print(f"projected simd step: force {sc:.1f} + passes {passes:.2f} + polar normals {polar:.2f} = "
      f"{sc + passes + polar:.1f} ns (measured {sb['simd, fused loop (baoab_steps)']:.1f}); with uniforms from 8 lanes "
      f"and a transform as fast as the uniforms (vector math, not measured): {sc + passes + 2 * rb['  uniforms: 8 xoshiro256** streams in lanes']:.1f} ns")
print(f"# load after {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
