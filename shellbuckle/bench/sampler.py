"""The sampler bench (`shellbuckle bench sampler`): ours against the hardware limit and a peer, in one run.

    shellbuckle bench sampler [--sampler-vertices 1962] [--sampler-steps 400] [--json]

Case: the paper's shell at gamma = 1e5 on its resolved icosahedral mesh (1962 vertices), Tbar = 10, p = 0,
BAOAB with dt = 0.2, friction 0.2 (the `simulate` defaults).

*The limit.*  The operations of one step are counted from the printed kernels of generated/shell3d_sampler.py
(``kernel_ops``: every add, subtract, multiply of the kernels' source, divisions and square roots apart),
times the triangles and vertices of the mesh, plus the scatter-adds and the BAOAB update; the bytes are those
of the arrays one step must read and write (the force's inputs, outputs and scratch, x, v, noise).  The
machine's peaks are measured in the same run, best of 5 (numba): a vectorised FMA loop (the hardware's
arithmetic peak), 16 independent scalar multiply-add chains (the ceiling of scalar code, which the exact, fast
and parallel kernels are: LLVM does not vectorise them), independent divisions and square roots, and a
STREAM-like triad (bandwidth).
The limit of a step is max(flops / peak, (div + sqrt) / their rate, bytes / bandwidth) (a roofline: the
multiply-add pipes, the divide unit and memory work at the same time); it is printed for both peaks, with
ours over each.

*The algorithmic floor* (a second floor, beside the limits): the simd kernel's indexed accesses, counted in
its source (``indexed_accesses``: loads of x and wv, read-modify-writes of grad and q, per triangle), at this
machine's measured rates of scalar indexed loads and scattered read-modify-writes (``indexed_peaks``), added
to the SIMD limit: the kernel runs its arithmetic loops and its gathers and scatters one after the other, so
their times add (the max, for a kernel overlapping them perfectly, is printed too).

*Ours*: microseconds per vertex and step of the BAOAB loop with the exact (previous), fast, parallel and simd
kernels (shellbuckle.simulate.forces; simd: the same kernels vectorised across triangles, bit for bit fast, so
the same operation count), best of 3 blocks; the force alone (fast, simd), to show what the rest of a step
costs; fast and simd again in short blocks (best of 400 blocks of 2 steps: under load a long block is nearly
always cut by the scheduler, a short one often not); with self-avoidance (fast, simd), its excluded volume on the
cell lists at every call (the path before) and on the Verlet list (the default), side by side; and the throughput
of two independent replicas (one process per
core, fast and simd kernels) against the parallel kernel on two threads.

*The peer*: the same mesh with harmonic bonds (k = 2 Y/sqrt 3, the rest edge lengths) and dihedral bending
(k = 2 kappa/sqrt 3 about the rest dihedral) in OpenMM's CPU platform, LangevinMiddleIntegrator at the same
kT, dt and friction (no pressure term); vertex-steps per second beside ours.  Skipped with a message when
OpenMM is not installed (`pip install shellbuckle[bench]`).
"""

from __future__ import annotations

import ast
import math
import time
from pathlib import Path

import numba
import numpy as np

GAMMA, TBAR, DT, FRICTION = 1e5, 10.0, 0.2, 0.2
N_VERTICES = 1962
TARGET_RATIO = 2.0  # the target: within 2x of the limit


# ----------------------------------------------------------------------------- counting the kernels


def kernel_ops(path, names) -> dict:
    """{kernel: {'flops', 'divsqrt'}} counted in the printed source (binary +, -, * between non-constants as
    flops; / and math.sqrt as divsqrt; a constant quotient such as (1.0/2.0) is folded by the compiler)."""
    tree = ast.parse(Path(path).read_text())
    out = {}
    for fn in tree.body:
        if not (isinstance(fn, ast.FunctionDef) and fn.name in names):
            continue
        fl = ds = 0
        for n in ast.walk(fn):
            if isinstance(n, ast.BinOp):
                if isinstance(n.left, ast.Constant) and isinstance(n.right, ast.Constant):
                    continue
                if isinstance(n.op, (ast.Add, ast.Sub, ast.Mult)):
                    fl += 1
                elif isinstance(n.op, (ast.Div, ast.Pow)):
                    ds += 1
            elif isinstance(n, ast.Call) and ast.unparse(n.func) == "math.sqrt":
                ds += 1
        out[fn.name] = {"flops": fl, "divsqrt": ds}
    return out


def step_cost(n_vertices: int, n_triangles: int) -> dict:
    """Operations and bytes of one BAOAB step with the fast force (module docstring), per vertex."""
    from generated import shell3d_sampler as s

    ops = kernel_ops(s.__file__, ("tri_eg", "tri_curv", "tri_curv_vjp", "vertex_eg"))
    per_tri = ops["tri_eg"]["flops"] + ops["tri_curv"]["flops"] + ops["tri_curv_vjp"]["flops"]
    per_tri += 9 + 21 + 9 + 6  # scatter of the gradient (9 + 9), of the vertex sums (21), the summed N weights (6)
    ds_tri = ops["tri_eg"]["divsqrt"] + ops["tri_curv"]["divsqrt"] + ops["tri_curv_vjp"]["divsqrt"]
    update = 13 * 3 + 3 * 6  # BAOAB per coordinate (13), polar normals (~6 flops per deviate; log not counted)
    flops = n_triangles * per_tri + n_vertices * (ops["vertex_eg"]["flops"] + update)
    divsqrt = n_triangles * ds_tri + n_vertices * (ops["vertex_eg"]["divsqrt"] + 3)  # a sqrt and a / per pair
    # bytes: x read (24) + grad written and read (48) + v read and written (48) + noise (48), tris (24) and tpar
    # (40) per triangle, c0 (8), q and wv written and read (2 x 112)
    nbytes = n_vertices * (24 + 48 + 48 + 48 + 8 + 224) + n_triangles * (24 + 40)
    return {"ops": ops, "flops_per_vertex": flops / n_vertices, "divsqrt_per_vertex": divsqrt / n_vertices,
            "bytes_per_vertex": nbytes / n_vertices}


def indexed_accesses(path, functions=("_simd_triangles", "_simd_vjp")) -> dict:
    """Indexed accesses of the simd kernel per triangle, counted in its source (generated/shell3d_sampler.py):
    loads of x and wv (the corners, the vjp's weights: 'loads') and read-modify-writes of grad and q (the
    scatters: 'rmw'), each weighted by the constant trip counts (range(3), range(9)) of its enclosing loops."""
    tree = ast.parse(Path(path).read_text())
    out = {"loads": 0, "rmw": 0}

    def trips(loop):
        it = loop.iter
        if (isinstance(it, ast.Call) and ast.unparse(it.func) == "range" and len(it.args) == 1
                and isinstance(it.args[0], ast.Constant)):
            return it.args[0].value
        return 1

    def walk(node, w):
        for child in ast.iter_child_nodes(node):
            cw = w * trips(child) if isinstance(child, ast.For) else w
            if isinstance(child, ast.AugAssign) and isinstance(child.target, ast.Subscript):
                if ast.unparse(child.target.value) in ("grad", "q"):
                    out["rmw"] += cw
                walk(child.value, cw)
                continue
            if (isinstance(child, ast.Subscript) and isinstance(child.ctx, ast.Load)
                    and ast.unparse(child.value) in ("x", "wv")):
                out["loads"] += cw
            walk(child, cw)

    for fn in tree.body:
        if isinstance(fn, ast.FunctionDef) and fn.name in functions:
            walk(fn, 1)
    return out


# ----------------------------------------------------------------------------- the machine's peaks


@numba.njit(cache=True, fastmath=True)
def _simd_fma(n, m, c):
    acc = np.empty(128)
    for j in range(128):
        acc[j] = j * 1e-3
    for _ in range(n):
        for j in range(128):
            acc[j] = acc[j] * m + c
    return acc.sum()


@numba.njit(cache=True)
def _scalar_madd(n, m, c):
    a = np.arange(16.0)
    a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    b0, b1, b2, b3, b4, b5, b6, b7 = a[8], a[9], a[10], a[11], a[12], a[13], a[14], a[15]
    for _ in range(n):
        a0 = a0 * m + c
        a1 = a1 * m + c
        a2 = a2 * m + c
        a3 = a3 * m + c
        a4 = a4 * m + c
        a5 = a5 * m + c
        a6 = a6 * m + c
        a7 = a7 * m + c
        b0 = b0 * m + c
        b1 = b1 * m + c
        b2 = b2 * m + c
        b3 = b3 * m + c
        b4 = b4 * m + c
        b5 = b5 * m + c
        b6 = b6 * m + c
        b7 = b7 * m + c
    return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7 + b0 + b1 + b2 + b3 + b4 + b5 + b6 + b7


@numba.njit(cache=True)
def _divsqrt(n):
    """Independent divisions and square roots with numba's default error model (a zero or negative check each:
    the kernels' kind, not packed into vectors)."""
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for i in range(n):
        x = 1.0 + i * 1e-9
        s0 += 1.0 / (x + 1.0)
        s1 += 1.0 / (x + 2.0)
        s2 += 1.0 / (x + 3.0)
        s3 += 1.0 / (x + 4.0)
        s4 += math.sqrt(x + 5.0)
        s5 += math.sqrt(x + 6.0)
        s6 += math.sqrt(x + 7.0)
        s7 += math.sqrt(x + 8.0)
    return s0 + s1 + s2 + s3 + s4 + s5 + s6 + s7


@numba.njit(cache=True, error_model="numpy")
def _divsqrt_simd(a, b, reps):
    for _ in range(reps):
        for j in range(a.size):
            b[j] = math.sqrt(a[j]) + 1.0 / a[j]


@numba.njit(cache=True)
def _triad(a, b, c, s):
    for i in range(a.size):
        a[i] = b[i] + s * c[i]


@numba.njit(cache=True)
def _indexed_loads(out, a, idx, reps):
    """Indexed loads as the simd kernel does them (scalar: without noalias LLVM does not vectorise them)."""
    for _ in range(reps):
        for i in range(idx.size):
            out[i] = a[idx[i]]


@numba.njit(cache=True)
def _scattered_rmw(a, b, idx, reps):
    for _ in range(reps):
        for i in range(idx.size):
            a[idx[i]] += b[i]


def indexed_peaks() -> dict:
    """Indexed loads and scattered read-modify-writes per ns on one core (best of 5): random indices into an
    array of 16384 doubles (128 kB: the size of the vertex sums q of ~2000 vertices, in L2)."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal(16384), rng.standard_normal(8192)
    idx = rng.integers(0, a.size, b.size).astype(np.int64)
    out = np.empty(b.size)
    reps = 400
    return {"indexed_loads_per_ns": reps * idx.size / _best(_indexed_loads, out, a, idx, reps) / 1e9,
            "scattered_rmw_per_ns": reps * idx.size / _best(_scattered_rmw, a.copy(), b, idx, reps) / 1e9}


def _best(f, *args, repeat=5):
    f(*args)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        f(*args)
        best = min(best, time.perf_counter() - t)
    return best


def machine_peaks() -> dict:
    """Measured peaks of this machine on one core (best of 5): GFlop/s SIMD and scalar, G div-or-sqrt/s, GB/s."""
    n = 400_000
    simd = 2 * 128 * n / _best(_simd_fma, n, 0.999, 1e-3) / 1e9
    n = 10_000_000
    scalar = 32 * n / _best(_scalar_madd, n, 0.999, 1e-3) / 1e9
    ds = 8 * n / _best(_divsqrt, n) / 1e9
    a = np.linspace(1.0, 2.0, 512)
    ds_simd = 2 * 512 * 20_000 / _best(_divsqrt_simd, a, np.empty_like(a), 20_000) / 1e9
    m = 8_000_000  # 3 x 64 MB: far beyond the caches
    a, b, c = np.zeros(m), np.ones(m), np.ones(m)
    bw = 24 * m / _best(_triad, a, b, c, 2.0) / 1e9
    return {"simd_gflops": simd, "scalar_gflops": scalar, "scalar_divsqrt_per_ns": ds, "simd_divsqrt_per_ns": ds_simd,
            "bandwidth_gbs": bw}


def limits(cost: dict, peaks: dict) -> dict:
    """Seconds per vertex-step at the limit: SIMD (the hardware) and scalar (the ceiling of scalar code)."""
    t_mem = cost["bytes_per_vertex"] / (peaks["bandwidth_gbs"] * 1e9)
    out = {}
    for k in ("simd", "scalar"):
        t_ds = cost["divsqrt_per_vertex"] / (peaks[f"{k}_divsqrt_per_ns"] * 1e9)
        t_fl = cost["flops_per_vertex"] / (peaks[f"{k}_gflops"] * 1e9)
        out[k] = {"seconds": max(t_fl, t_ds, t_mem), "flops_s": t_fl, "divsqrt_s": t_ds, "memory_s": t_mem}
    return out


# ----------------------------------------------------------------------------- ours


def sampler_seconds(kernel: str, n_vertices: int, steps: int, self_avoid: float = 0.0, blocks: int = 3,
                    threads: int | None = None, neighbour: str = "verlet", stats: dict | None = None) -> float:
    """Seconds per vertex and step of the BAOAB loop (best of ``blocks`` blocks of ``steps``, after warm-up); with
    self-avoidance its pairs from ``neighbour`` (forces.NEIGHBOURS), and ``stats`` (if given) gets the Verlet
    list's counters over the whole run (forces.verlet_counts)."""
    from shellbuckle.simulate import forces
    from shellbuckle.simulate.langevin import Integrator, Langevin
    from shellbuckle.simulate.model import shell_system

    if threads is not None:
        numba.set_num_threads(threads)
    sy = shell_system(GAMMA, n_vertices=n_vertices, kernel=kernel, self_avoid=self_avoid)
    if self_avoid and neighbour != "verlet":
        sy = forces.with_neighbour(sy, neighbour)
    it = Integrator(dt=DT, kT=sy.kT_of_tbar(TBAR), friction=FRICTION)
    lg = Langevin(sy.force, sy.params, it)
    st = lg.start(sy.x_ref, 1)
    lg.advance(st, 5)
    best = math.inf
    for _ in range(blocks):
        t = time.perf_counter()
        lg.advance(st, steps)
        best = min(best, time.perf_counter() - t)
    if stats is not None and self_avoid:
        stats.update(forces.verlet_counts(sy.params))
    return best / steps / sy.n_vertices


def self_avoid_cases(ours: dict, n_vertices: int, steps: int, note) -> dict:
    """fast and simd with self-avoidance, the excluded volume on the cell lists (the path before) and on the
    Verlet list (the default), side by side in one run: seconds per vertex-step, their ratio, the list's
    rebuilds per force call."""
    out = {}
    for kernel in ("fast", "simd"):
        stats: dict = {}
        cells = sampler_seconds(kernel, n_vertices, steps, self_avoid=1.0, threads=1, neighbour="cells")
        verlet = sampler_seconds(kernel, n_vertices, steps, self_avoid=1.0, threads=1, stats=stats)
        base = ours[f"{kernel}/1"]
        out[kernel] = {"cells": cells, "verlet": verlet, "cells_over_verlet": cells / verlet,
                       "builds_per_call": stats["builds"] / stats["calls"], **stats}
        note(f"  {kernel} + self-avoidance: cell lists {1e6 * cells:.3f}, Verlet list {1e6 * verlet:.3f} us per "
             f"vertex-step ({cells / verlet:.2f}x faster; a rebuild every {stats['calls'] / stats['builds']:.0f} "
             f"force calls; self-avoidance {100 * (cells - base) / cells:.0f} -> {100 * (verlet - base) / verlet:.0f} "
             "% of a step)")
    return out


def force_seconds(kernel: str, n_vertices: int, calls: int = 20, blocks: int = 10) -> float:
    """Seconds per vertex of one force call alone (a perturbed rest shape, p = 0; best of ``blocks``)."""
    from shellbuckle.simulate.model import shell_system

    sy = shell_system(GAMMA, n_vertices=n_vertices, kernel=kernel)
    x = sy.x_ref + 1e-3 * np.random.default_rng(0).standard_normal(sy.x_ref.size)
    g = np.zeros_like(x)
    sy.force(x, g, 0.0, sy.params)
    best = math.inf
    for _ in range(blocks):
        t = time.perf_counter()
        for _ in range(calls):
            sy.force(x, g, 0.0, sy.params)
        best = min(best, time.perf_counter() - t)
    return best / calls / sy.n_vertices


def _replica(args):
    kernel, n_vertices, steps, barrier = args
    from shellbuckle.simulate.langevin import Integrator, Langevin
    from shellbuckle.simulate.model import shell_system

    sy = shell_system(GAMMA, n_vertices=n_vertices, kernel=kernel)
    lg = Langevin(sy.force, sy.params, Integrator(dt=DT, kT=sy.kT_of_tbar(TBAR), friction=FRICTION))
    st = lg.start(sy.x_ref, 1)
    lg.advance(st, 5)
    barrier.wait()
    t = time.perf_counter()
    lg.advance(st, steps)
    return steps * sy.n_vertices / (time.perf_counter() - t)


def replicas_throughput(n_proc: int, n_vertices: int, steps: int, kernel: str = "fast") -> float:
    """Vertex-steps per second of n_proc independent replicas (one process each), summed."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    with ctx.Manager() as man:
        barrier = man.Barrier(n_proc)
        with ctx.Pool(n_proc) as pool:
            rates = pool.map(_replica, [(kernel, n_vertices, steps, barrier)] * n_proc)
    return float(sum(rates))


# ----------------------------------------------------------------------------- the bench


def run_bench(n_vertices: int = N_VERTICES, steps: int = 400, note=None) -> dict:
    """Every case of the module docstring, in one run; ``note`` gets one line per finished case."""
    note = note or (lambda line: None)
    from shellbuckle.bench import peer
    from shellbuckle.simulate.model import shell_system

    sy = shell_system(GAMMA, n_vertices=n_vertices)
    cost = step_cost(sy.n_vertices, sy.tris.shape[0])
    kern = ", ".join(f"{k} {v['flops']} + {v['divsqrt']}" for k, v in cost["ops"].items())
    note(f"one step, V = {sy.n_vertices}, T = {sy.tris.shape[0]}: {cost['flops_per_vertex']:.0f} flops, "
         f"{cost['divsqrt_per_vertex']:.1f} div/sqrt, {cost['bytes_per_vertex']:.0f} bytes per vertex "
         f"(flops + div/sqrt per call: {kern})")
    peaks = machine_peaks()
    from shellbuckle.bench.sampler_asm import report as _asm_report

    note(_asm_report(sy))
    note(f"machine (one core, best of 5): {peaks['simd_gflops']:.1f} GFlop/s SIMD FMA, {peaks['scalar_gflops']:.1f} "
         f"GFlop/s scalar multiply-add, {peaks['scalar_divsqrt_per_ns']:.2f} (scalar) and "
         f"{peaks['simd_divsqrt_per_ns']:.2f} (SIMD) div-or-sqrt/ns, "
         f"{peaks['bandwidth_gbs']:.1f} GB/s triad")
    lim = limits(cost, peaks)
    ours = {}
    for kernel, threads in (("exact", 1), ("fast", 1), ("simd", 1), ("parallel", 1), ("parallel", 2)):
        sec = ours[f"{kernel}/{threads}"] = sampler_seconds(kernel, n_vertices, steps, threads=threads)
        note(f"  {kernel:<8s} {threads} thread(s): {1e6 * sec:.3f} us per vertex-step "
             f"({sec / lim['scalar']['seconds']:.2f}x the scalar limit, {sec / lim['simd']['seconds']:.2f}x the SIMD "
             "limit)")
    note(f"  simd / fast: {ours['fast/1'] / ours['simd/1']:.2f}x faster (the same force, bit for bit)")
    short = {k: sampler_seconds(k, n_vertices, 2, blocks=400, threads=1) for k in ("fast", "simd")}
    note(f"  short blocks (best of 400 x 2 steps: under load a long block is nearly always cut by the scheduler): "
         f"fast {1e9 * short['fast']:.1f}, simd {1e9 * short['simd']:.1f} ns per vertex-step (simd "
         f"{short['simd'] / lim['simd']['seconds']:.2f}x the SIMD limit)")
    force = {k: force_seconds(k, n_vertices) for k in ("fast", "simd")}
    note(f"  the force alone: fast {1e9 * force['fast']:.1f}, simd {1e9 * force['simd']:.1f} ns per vertex "
         f"(simd {force['simd'] / lim['simd']['seconds']:.2f}x the SIMD limit of a step); the rest of a simd step "
         f"(BAOAB, noise) {1e9 * (ours['simd/1'] - force['simd']):.1f} ns (a difference of two separate timings: "
         "under load it can come out <= 0; the short blocks above are the better measure)")
    avoiding = self_avoid_cases(ours, n_vertices, steps, note)
    avoid, avoid_simd = avoiding["fast"]["verlet"], avoiding["simd"]["verlet"]
    rep = replicas_throughput(2, n_vertices, steps)
    note(f"  2 replicas (processes, fast): {rep / 1e6:.2f} M vertex-steps/s summed")
    rep_simd = replicas_throughput(2, n_vertices, steps, kernel="simd")
    note(f"  2 replicas (processes, simd): {rep_simd / 1e6:.2f} M vertex-steps/s summed")
    floor = algorithmic_floor(sy, lim, note)
    note(f"  simd over the algorithmic floor: {ours['simd/1'] / floor['sum_s']:.2f}x (sum), "
         f"{ours['simd/1'] / floor['max_s']:.2f}x (max); short blocks {short['simd'] / floor['sum_s']:.2f}x (sum), "
         f"{short['simd'] / floor['max_s']:.2f}x (max)")
    why = peer.available()
    peer_rows = []
    if why:
        note(f"  peer skipped: {why}")
    else:
        kT = sy.kT_of_tbar(TBAR)
        for th in (1, 2):
            r = peer.openmm_rate(sy, kT, DT, FRICTION, steps, threads=th)
            peer_rows.append(r)
            note(f"  OpenMM CPU, {th} thread(s): {r['vertex_steps_per_s'] / 1e6:.2f} M vertex-steps/s "
                 f"({r['bonds']} bonds, {r['hinges']} dihedrals; {r['precision']})")
    return {"n_vertices": sy.n_vertices, "gamma": GAMMA, "tbar": TBAR, "cost": cost, "peaks": peaks, "limits": lim,
            "ours_seconds": ours, "force_seconds": force, "self_avoid_seconds": avoid, "self_avoid_simd_seconds": avoid_simd,
            "self_avoid": avoiding,
            "replicas_vertex_steps_per_s": rep, "replicas_simd_vertex_steps_per_s": rep_simd,
            "peer": peer_rows, "peer_skipped": why, "floor": floor,
            "short_block_seconds": short}


def algorithmic_floor(sy, lim: dict, note) -> dict:
    """The second floor of a simd step: the SIMD limit's arithmetic and the indexed accesses the kernel needs
    (indexed_accesses, at indexed_peaks).  Summed: the kernel runs its arithmetic loops and its scalar gathers
    and scatters one after the other (their times add up to the force's, research/simd_vectorisation.txt), so
    the sum is its floor; the max is that of a kernel overlapping them perfectly."""
    from generated import shell3d_sampler as s

    acc = indexed_accesses(s.__file__)
    ip = indexed_peaks()
    per_v = sy.tris.shape[0] / sy.n_vertices
    t_irr = per_v * (acc["loads"] / ip["indexed_loads_per_ns"] + acc["rmw"] / ip["scattered_rmw_per_ns"]) * 1e-9
    t_lim = lim["simd"]["seconds"]
    out = {"accesses_per_triangle": acc, "peaks": ip, "irregular_s": t_irr, "sum_s": t_lim + t_irr,
           "max_s": max(t_lim, t_irr)}
    note(f"machine (one core, best of 5): {ip['indexed_loads_per_ns']:.2f} indexed loads/ns, "
         f"{ip['scattered_rmw_per_ns']:.2f} scattered read-modify-writes/ns (random, 128 kB)")
    note(f"floor per vertex-step, algorithmic (simd): {1e9 * out['sum_s']:.1f} ns = SIMD limit {1e9 * t_lim:.1f} + "
         f"indexed accesses {1e9 * t_irr:.1f} ns ({acc['loads']} loads + {acc['rmw']} read-modify-writes per "
         f"triangle, {per_v:.2f} triangles per vertex; sum: the kernel does them in separate passes); "
         f"max {1e9 * out['max_s']:.1f} ns (perfect overlap)")
    return out
