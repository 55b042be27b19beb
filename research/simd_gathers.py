"""The simd kernel's gathers against its previous scatters, the fused BAOAB passes, and the normal deviates (issue 23,
session 9, part S2), in one run: every number below is a ratio of times taken in the same run.

1. The force alone (V = 1962, gamma = 1e5, a thermal configuration): fast, the previous simd kernel (scalar
   scatters; generated/shell3d_sampler.py of commit f85a9e2, loaded from git into a temporary module) and the new
   one (vertex-centric gathers), interleaved, best of 40 x 5 calls; and the new kernel's passes alone.
2. A BAOAB step (Tbar = 10, dt 0.2, friction 0.2): previous simd force + previous (unfused) loop, new force +
   previous loop, new force + new (fused) loop; best of 7 blocks of 200 steps, interleaved.
3. The rest of a step: the integrator's passes with a force that does nothing (fused and unfused), and the normal
   deviates alone (rng.fill_normal: xoshiro256** + the polar method, the stream the landed runs use), against a
   projection of a vectorised generator: 8 independent xoshiro256** streams in lanes (a different stream: measured
   only, not used) and Box-Muller on those uniforms (scalar libm log/sqrt/sin/cos: no SVML in this numba, so the
   transform is measured scalar; a vector math library would cut it further, not measured).

Usage: PYTHONPATH=$PWD python research/simd_gathers.py  (output: research/simd_gathers.txt)
"""

import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from generated import shell3d_sampler as s
from shellbuckle.simulate import langevin, rng
from shellbuckle.simulate.model import shell_system

BEFORE = "f85a9e2"  # main before part S2: the scatter kernel
V, GAMMA, TBAR, DT, FRICTION = 1962, 1e5, 10.0, 0.2, 0.2
print(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} load {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
      f"numba {numba.__version__}")

src = subprocess.run(["git", "show", f"{BEFORE}:generated/shell3d_sampler.py"], capture_output=True, text=True,
                     check=True).stdout
tmp = tempfile.mkdtemp()
path = os.path.join(tmp, "simd_scatter.py")
open(path, "w").write(src.replace("cache=True", "cache=False"))
spec = importlib.util.spec_from_file_location("simd_scatter", path)
old = importlib.util.module_from_spec(spec)
sys.modules["simd_scatter"] = old
spec.loader.exec_module(old)

sy = shell_system(GAMMA, n_vertices=V, kernel="simd")
fa = shell_system(GAMMA, n_vertices=V, kernel="fast")
tris, tpar, c0, nu, ig = sy.params[:5]
old_params = (tris, tpar, c0, nu, ig) + tuple(old.simd_scratch(tpar, c0))


@numba.njit
def old_force(x, grad, pressure, params):
    tris, nu, inv_gamma, W, Wv, q, wv = params[0], params[3], params[4], params[5], params[6], params[7], params[8]
    return old.force_into_simd(x, grad, tris, nu, pressure, inv_gamma, W, Wv, q, wv)


@numba.njit
def no_force(x, grad, pressure, params):
    return 0.0


@numba.njit
def baoab_unfused(force, params, x, v, grad, pressure, inv_mass, dt, friction, kT, n_steps, rng_state, noise):
    """baoab_steps of commit f85a9e2 (one pass per B, A, O)."""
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


# 1. the force alone
x = sy.x_ref + 1e-3 * np.random.default_rng(1).standard_normal(sy.x_ref.size)
g0, g1, g2 = (np.zeros_like(x) for _ in range(3))
e_old = old_force(x, g1, 0.0, old_params)
e_new = sy.force(x, g2, 0.0, sy.params)
e_fast = fa.force(x, g0, 0.0, fa.params)
assert e_old == e_new == e_fast and np.array_equal(g1, g2) and np.array_equal(g0, g2)
nt = tris.shape[0]
B, R, VR = s.SIMD_BLOCK, s.SIMD_ROWS, s.VERT_ROWS
W, Wv, tv, tw, vg, vc, vn = sy.params[5:12]
ntb, nvb = (nt + B - 1) // B, (V + B - 1) // B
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
         "simd force, scatters (before)": lambda: old_force(x, g1, 0.0, old_params),
         "simd force, gathers (after)": lambda: sy.force(x, g2, 0.0, sy.params),
         "  corners gathered (9 per triangle)": lambda: p_corners(x, W, tv),
         "  tri_eg + tri_curv (arithmetic)": lambda: p_tri_arith(W, nu),
         "  vertex sums gathered (10 per slot)": lambda: p_vertex_sums(Wv, W, vg, vc, vn),
         "  vertex_eg (arithmetic)": lambda: p_vert_arith(Wv, ig),
         "  vjp weights gathered (21 per triangle)": lambda: p_weights(W, Wv, tw),
         "  tri_curv_vjp (arithmetic)": lambda: p_vjp_arith(W),
         "  gradient gathered (3 per slot)": lambda: p_gradient(g2, Wv, W, vg)}
best = best_of(cases, 40, 5, V)
ref = best["simd force, gathers (after)"]
print(f"\n## 1. the force alone, V = {V}, T = {nt}, max valence {m} (ns per vertex, best of 40 x 5 calls, one run)")
for k, v in best.items():
    print(f"{k:<42s} {v:7.1f}  ({100 * v / ref:5.1f} % of the new simd force)")
ar = sum(v for k, v in best.items() if "arithmetic" in k)
ga = sum(v for k, v in best.items() if "gathered" in k)
print(f"before / after = {best['simd force, scatters (before)'] / ref:.2f}x; fast / after = {best['fast force'] / ref:.2f}x;"
      f" arithmetic {ar:.1f} ns ({100 * ar / ref:.0f} %), gathers {ga:.1f} ns ({100 * ga / ref:.0f} %), the rest "
      f"(energy sums in order, block slicing, calls) {ref - ar - ga:.1f} ns")

# 2. a BAOAB step
kT = sy.kT_of_tbar(TBAR)
states = {}
for k in ("before", "new force, old loop", "after"):
    xs = sy.x_ref.copy()
    gs = np.zeros_like(xs)
    force, params = (old_force, old_params) if k == "before" else (sy.force, sy.params)
    force(xs, gs, 0.0, params)
    st = rng.seed_state(1)
    vs = np.zeros_like(xs)
    rng.fill_normal(st, vs)
    vs *= math.sqrt(kT)
    states[k] = (force, params, xs, vs, gs, st, np.empty_like(xs))
loops = {"before": baoab_unfused, "new force, old loop": baoab_unfused, "after": langevin.baoab_steps}
NSTEP = 200
step_cases = {k: (lambda k=k: loops[k](states[k][0], states[k][1], states[k][2], states[k][3], states[k][4], 0.0, 1.0,
                                      DT, FRICTION, kT, NSTEP, states[k][5], states[k][6])) for k in loops}
sb = best_of(step_cases, 7, 1, V * NSTEP)
xa, xb, xc = (states[k][2] for k in loops)
same = np.array_equal(xa, xb) and np.array_equal(xb, xc) and np.array_equal(states["before"][3], states["after"][3])
print(f"\n## 2. a BAOAB step (Tbar {TBAR}, dt {DT}, friction {FRICTION}; ns per vertex-step, best of 7 x {NSTEP} steps)")
for k, v in sb.items():
    print(f"{k:<42s} {v:7.1f}")
print(f"before / after = {sb['before'] / sb['after']:.2f}x; the three trajectories equal bit for bit after "
      f"{8 * NSTEP} steps each: {same}")

# 3. the rest of a step and the normal deviates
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
rb = best_of(rest, 15, 1, V * 50)
print("\n## 3. the rest of a step (ns per vertex-step, 3 deviates a vertex; best of 15 x 50 steps)")
for k, v in rb.items():
    print(f"{k:<50s} {v:7.2f}")
vec = rb["  uniforms: 8 xoshiro256** streams in lanes"] + rb["  Box-Muller on them (scalar libm)"]
passes = rb["BAOAB passes, no force (after, fused)"] - rb["  normals: rng.fill_normal (polar, 3 per vertex)"]
print(f"the passes without their normals: {passes:.2f} ns; a vectorised-uniform generator with Box-Muller: "
      f"{vec:.2f} ns against the polar stream's {rb['  normals: rng.fill_normal (polar, 3 per vertex)']:.2f} ns")
proj = ref + passes + vec
print(f"projected step with it (new force alone + fused passes + that generator): {proj:.1f} ns per vertex-step "
      f"(measured step now: {sb['after']:.1f})")
print(f"# load after {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
