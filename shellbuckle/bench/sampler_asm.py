"""Did LLVM vectorise the simd kernel's loops on this machine?  The assembly of each loop, compiled afresh.

Vectorisation is the compiler's choice for the CPU it targets (``NUMBA_CPU_NAME=generic`` targets plain x86-64 and
packs less), so it is reported by ``shellbuckle bench sampler``, never asserted by a test: the tests assert what holds
on any CPU (simd equals fast bit for bit).  numba does not inspect cached code, so each loop is compiled again with
its generated options (error_model, noalias; no fastmath) on a small input.
"""

from __future__ import annotations

import re

import numpy as np

PACKED_DIV = re.compile(r"\bv?divpd\b")
PACKED_SQRT = re.compile(r"\bv?sqrtpd\b")
PACKED_GATHER = re.compile(r"\bvgather[dq]pd\b")
WIDEST = (("zmm", "512"), ("ymm", "256"), ("xmm", "128"))


def _asm(gen, *args) -> str:
    import numba

    opts = {k: v for k, v in gen.targetoptions.items() if k not in ("cache", "nopython")}
    f = numba.njit(**opts)(gen.py_func)
    f(*args)
    return f.inspect_asm(f.signatures[0])


def _width(asm: str, pattern) -> str:
    lines = [ln for ln in asm.splitlines() if pattern.search(ln)]
    for reg, bits in WIDEST:
        if any(f"%{reg}" in ln for ln in lines):
            return bits
    return "-"


def soa_loops() -> dict:
    """name -> {div, sqrt: the widest packed register (bits) carrying a packed division / square root, '-' none}."""
    from generated import shell3d_sampler as s

    rows = s.SIMD_ROWS * s.SIMD_BLOCK
    out = {}
    for name, extra in (("_soa_tri_eg", (0.3, 0.0)), ("_soa_tri_curv", ()), ("_soa_tri_curv_vjp", ()),
                        ("_soa_vertex_eg", (1e-4,))):
        asm = _asm(getattr(s, name), np.ones(rows), 1, *extra)
        out[name] = {"div": _width(asm, PACKED_DIV), "sqrt": _width(asm, PACKED_SQRT)}
    return out


def gather_loops(system) -> dict:
    """name -> the widest register of a packed gather (vgatherdpd/qpd) in force_into_simd_gathered's loops."""
    from generated import shell3d_sampler as s

    tris, tpar, c0 = system.params[:3]
    W, Wv, tv, tw, vg, vc, vn = s.simd_gather_scratch(np.asarray(tris, np.int64), tpar, c0)
    g = np.zeros_like(system.x_ref)
    Wt, Wvb = W[:s.SIMD_ROWS * s.SIMD_BLOCK], Wv[:s.GATHER_VROWS * s.SIMD_BLOCK]
    cases = (("_gather_corners", (Wt, system.x_ref, tv, 0, 5)),
             ("_gather_vertex_sums", (Wvb, W, vg, vc, vn, 0, 6, 5)),
             ("_gather_weights", (Wt, Wv, tw, 0, 5)), ("_gather_gradient", (g, Wvb, W, vg, 0, 0, 6, 5)))
    return {name: _width(_asm(getattr(s, name), *args), PACKED_GATHER) for name, args in cases}


def report(system) -> str:
    """One line: each loop and the widest packed register of its divisions, square roots or gathers."""
    soa = ", ".join(f"{k[5:]} div {v['div']} / sqrt {v['sqrt']}" for k, v in soa_loops().items())
    try:
        gat = ", ".join(f"{k[8:]} {v}" for k, v in gather_loops(system).items())
    except Exception as exc:  # noqa: BLE001 - the gathered experiment needs numba's noalias flag
        gat = f"not compiled ({type(exc).__name__})"
    return f"vectorised (widest packed register, bits; '-' scalar): simd loops: {soa}; gathered experiment: {gat}"
