"""What the simd kernel vectorises and where its time goes (issue 23, session 9), in one run.

1. The assembly of each ``_soa_*`` loop of generated/shell3d_sampler.py (compiled afresh with the generated
   options; numba does not inspect cached code): packed (…pd on xmm/ymm/zmm) against scalar (…sd) arithmetic,
   divisions and square roots. A vectorised loop keeps a scalar copy for the remainder of a block, so both appear;
   zmm registers mean AVX-512 (8 doubles a lane group).
2. The passes of force_into_simd timed alone (best of 40 blocks of 5 calls; V = 1962, gamma = 1e5): the
   arithmetic loops (vectorised) against the gathers and scatters (scalar), as fractions of the force, and the
   fast kernel in the same run.
3. The fastmath variant not taken: the same module with the ``_soa_*`` loops compiled with
   fastmath {'contract', 'nsz', 'reassoc'} (FMA contraction, reassociation): its speed-up and its difference from
   the IEEE (bit-for-bit fast) kernel.

Usage: PYTHONPATH=$PWD python research/simd_vectorisation.py  (output: research/simd_vectorisation.txt)
"""

import importlib.util
import os
import re
import sys
import tempfile
import time

import numba
import numpy as np

from generated import shell3d_sampler as s
from shellbuckle.simulate.model import shell_system

B, R = s.SIMD_BLOCK, s.SIMD_ROWS
print(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} load {os.getloadavg()[0]:.2f} numba {numba.__version__} "
      f"cpu {numba.config.CPU_NAME or __import__('llvmlite.binding', fromlist=['x']).get_host_cpu_name()}")

# 1. assembly
print("\n## 1. assembly of the SoA loops (instructions in the function: packed pd / scalar sd)")
print(f"{'loop':<20s} {'zmm':>5s} {'ymm':>5s} {'arith pd':>9s} {'arith sd':>9s} {'div pd/sd':>10s} {'sqrt pd/sd':>11s}")
for name, extra in (("_soa_tri_eg", (0.3, 0.0)), ("_soa_tri_curv", ()), ("_soa_tri_curv_vjp", ()),
                    ("_soa_vertex_eg", (1e-4,))):
    gen = getattr(s, name)
    f = numba.njit(**{k: v for k, v in gen.targetoptions.items() if k not in ("cache", "nopython")})(gen.py_func)
    f(np.ones(R * B), 1, *extra)
    asm = f.inspect_asm(f.signatures[0])
    c = {k: len(re.findall(p, asm)) for k, p in (
        ("zmm", r"%zmm"), ("ymm", r"%ymm"), ("pd", r"\bv(?:add|sub|mul|fmadd\w*|fnmadd\w*|fmsub\w*)pd\b"),
        ("sd", r"\bv(?:add|sub|mul|fmadd\w*|fnmadd\w*|fmsub\w*)sd\b"), ("divpd", r"\bvdivpd\b"),
        ("divsd", r"\bvdivsd\b"), ("sqrtpd", r"\bvsqrtpd\b"), ("sqrtsd", r"\bvsqrtsd\b"))}
    print(f"{name:<20s} {c['zmm']:5d} {c['ymm']:5d} {c['pd']:9d} {c['sd']:9d} {c['divpd']:5d}/{c['divsd']:<4d} "
          f"{c['sqrtpd']:5d}/{c['sqrtsd']:<4d}")

# 2. passes
sy = shell_system(1e5, n_vertices=1962, kernel="simd")
fa = shell_system(1e5, n_vertices=1962, kernel="fast")
tris, tpar, c0, nu, ig, W, Wv, q, wv = sy.params[:9]
x = sy.x_ref + 1e-3 * np.random.default_rng(1).standard_normal(sy.x_ref.size)
nv, nt = x.size // 3, tris.shape[0]
g = np.zeros_like(x)
sy.force(x, g, 0.01, sy.params)


@numba.njit
def tri_arith(W, nt, nu, p):
    for b in range((nt + B - 1) // B):
        n = min(B, nt - b * B)
        Wb = W[b * R * B:(b + 1) * R * B]
        s._soa_tri_eg(Wb, n, nu, p)
        s._soa_tri_curv(Wb, n)


@numba.njit
def vjp_arith(W, nt):
    for b in range((nt + B - 1) // B):
        s._soa_tri_curv_vjp(W[b * R * B:(b + 1) * R * B], min(B, nt - b * B))


@numba.njit
def vert_arith(Wv, nv, ig):
    for b in range((nv + B - 1) // B):
        s._soa_vertex_eg(Wv[b * s.VERT_ROWS * B:(b + 1) * s.VERT_ROWS * B], min(B, nv - b * B), ig)


gf = np.zeros_like(x)
cases = {"fast force": (fa.force, x, gf, 0.01, fa.params), "simd force": (sy.force, x, g, 0.01, sy.params),
         "triangles pass": (s._simd_triangles, x, g, tris, nu, 0.01, q, W),
         "  its arithmetic (tri_eg, tri_curv)": (tri_arith, W, nt, nu, 0.01),
         "vertices pass": (s._simd_vertices, q, ig, wv, Wv), "  its arithmetic (vertex_eg)": (vert_arith, Wv, nv, ig),
         "vjp pass": (s._simd_vjp, g, tris, wv, W), "  its arithmetic (tri_curv_vjp)": (vjp_arith, W, nt)}
for c in cases.values():
    c[0](*c[1:])
best = {k: 1e9 for k in cases}
for _ in range(40):
    for k, c in cases.items():
        t = time.perf_counter()
        for _ in range(5):
            c[0](*c[1:])
        best[k] = min(best[k], (time.perf_counter() - t) / 5 / nv * 1e9)
print(f"\n## 2. passes of the force, V = {nv}, T = {nt} (ns per vertex, best of 40 x 5 calls)")
for k, v in best.items():
    print(f"{k:<38s} {v:7.1f}  ({100 * v / best['simd force']:5.1f} % of the simd force)")
ar = sum(v for k, v in best.items() if "arithmetic" in k)
print(f"vectorised arithmetic {ar:.1f} ns = {100 * ar / best['simd force']:.0f} % of the simd force; the gathers, "
      f"scatters and copies (scalar) the rest; fast / simd = {best['fast force'] / best['simd force']:.2f}")

# 3. the fastmath variant
src = open(s.__file__).read().replace('@numba.njit(cache=True, error_model="numpy")',
                                      "@numba.njit(error_model=\"numpy\", fastmath={'contract', 'nsz', 'reassoc'})")
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, "simd_fastmath.py")
    open(path, "w").write(src.replace("cache=True", "cache=False"))
    spec = importlib.util.spec_from_file_location("simd_fastmath", path)
    fm = importlib.util.module_from_spec(spec)
    sys.modules["simd_fastmath"] = fm
    spec.loader.exec_module(fm)
    W2, Wv2, q2, wv2 = fm.simd_scratch(tpar, c0)
    x2 = sy.x_ref + 3e-2 * np.random.default_rng(2).standard_normal(sy.x_ref.size)
    g1, g2 = np.zeros_like(x2), np.zeros_like(x2)
    fns = {"ieee": lambda: s.force_into_simd(x2, g1, tris, nu, 0.02, ig, W, Wv, q, wv),
           "fastmath": lambda: fm.force_into_simd(x2, g2, tris, nu, 0.02, ig, W2, Wv2, q2, wv2)}
    e1, e2 = fns["ieee"](), fns["fastmath"]()
    tb = {k: 1e9 for k in fns}
    for _ in range(40):
        for k, f in fns.items():
            t = time.perf_counter()
            for _ in range(5):
                f()
            tb[k] = min(tb[k], (time.perf_counter() - t) / 5 / nv * 1e9)
print("\n## 3. fastmath {'contract', 'nsz', 'reassoc'} on the SoA loops (not taken: simd stays bit for bit fast)")
print(f"ieee {tb['ieee']:.1f}, fastmath {tb['fastmath']:.1f} ns per vertex: {tb['ieee'] / tb['fastmath']:.3f}x; "
      f"|dE|/|E| = {abs(e2 - e1) / abs(e1):.1e}, max|dg|/max|g| = {np.max(np.abs(g2 - g1)) / np.max(np.abs(g1)):.1e} "
      "(strongly deformed shell, p = 0.02)")
print(f"# load after {os.getloadavg()[0]:.2f}")
