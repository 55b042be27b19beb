"""The smallest root, certified: the scan below the first root, and the scan above it for windows (to the ceiling).

docs/notes/numerics/, "Certified smallest root".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shellbuckle.rg.margin import MarginCache
from shellbuckle.rg.roots import brentq
from shellbuckle.rg.zero import classical_pc_ratio, x_double_zero

CERT_SPACING = 0.02  # first grid of the certifying scan, in p_c(0) (refined where the margin could dip)
CERT_POINTS = 50  # at most this many cells in the first grid (wider cells over a long range)
CERT_MIN_WIDTH = 1e-6  # cells are not refined below this: a window narrower than it can be missed
CERT_SAFETY = 2.0  # the margin's Lipschitz constant is taken as this times the largest secant slope seen
CERT_MAX_FLOWS = 600  # a scan that needs more flows does not certify (root_uncertified)
WINDOW_SPACING = 0.0025  # grid of the scan above the root for windows, to the ceiling (see window_ceiling): a
# window narrower than it can be missed (paper-asymmetric, Tbar = 2: gaps of 0.0039 and 0.0130)
WINDOW_POINTS = 100  # at most this many points (a coarser grid over a long range)


@dataclass
class Certificate:
    """What the certifying scan of [p0, p1) found: a buckled cell below p1, or none."""

    cell: tuple | None = None  # (lo, hi): margin > 0 at lo, <= 0 at hi, every cell below certified
    uncertified: list = field(default_factory=list)  # reasons
    flows: int = 0
    samples: list = field(default_factory=list)  # (p, margin) in increasing p


def certify_below(f: "MarginCache", p0: float, p1: float) -> Certificate:
    """Certify that the margin stays > 0 on [p0, p1], or find the first cell where it does not.

    Upwards from p0 on a grid of CERT_SPACING; a cell with both margins > 0 is accepted if
    (m_a + m_b)/2 > L w/2, L = CERT_SAFETY x the largest secant slope of the accepted cells so far
    and this one (a margin with Lipschitz constant L cannot reach 0 inside), else halved, down to
    CERT_MIN_WIDTH.  A cell still not accepted at that width is uncertified unless it ends at p1 (the
    approach to the root already found there).  Non-finite margins and flows that failed or hit
    max_steps make the scan uncertified."""
    out = Certificate()
    flows0 = f.flows
    if not p1 > p0:
        return out
    n = max(1, min(CERT_POINTS, int(math.ceil((p1 - p0) / CERT_SPACING))))
    todo = [float(p) for p in np.linspace(p0, p1, n + 1)[1:]][::-1]  # a stack: next point last

    def val(p):
        m = f.sign(p, cert=True)
        if m.summary.status in ("max_steps", "failed") or not math.isfinite(m.value):
            out.uncertified.append(f"flow at p = {p:.8g} {m.summary.status} (margin {m.value!r})")
        return m.value

    a, va = float(p0), val(p0)
    out.samples.append((a, va))
    if not va > 0.0:
        out.uncertified.append(f"the margin at the scan's lower end p = {a:.6g} is {va:.3g} (buckled): "
                               "the smallest root may lie below it")
        return out
    L = 0.0
    while todo:
        if f.flows - flows0 > CERT_MAX_FLOWS:
            out.uncertified.append(f"more than {CERT_MAX_FLOWS} flows to certify [{p0:.6g}, {p1:.6g}]")
            break
        b = todo.pop()
        vb = val(b)
        if not vb > 0.0:
            out.cell = (a, b)
            out.samples.append((b, vb))
            break
        w = b - a
        slope = abs(vb - va) / w
        if 0.5 * (va + vb) <= 0.5 * CERT_SAFETY * max(L, slope) * w:
            if w > 2 * CERT_MIN_WIDTH:
                todo.extend((b, 0.5 * (a + b)))
                continue
            if b < p1:
                out.uncertified.append(f"the margin could dip to 0 in [{a:.10f}, {b:.10f}] (values {va:.2e}, "
                                       f"{vb:.2e}, Lipschitz estimate {CERT_SAFETY * max(L, slope):.2e})")
        L = max(L, slope)
        a, va = b, vb
        out.samples.append((b, vb))
    out.flows = f.flows - flows0
    return out


def window_ceiling(kernels, root: float) -> float:
    """Upper end of the scan for windows above the root: the classical p_c (beyond it KN fires at the
    cutoff already, at the start of every flow: buckled), at least WINDOW_SPACING above the root."""
    classical = classical_pc_ratio(kernels)
    if classical is None:
        classical = x_double_zero(kernels, 1e8, 100.0)[1]  # (the bare kernel's double zero: gamma-free)
    return max(classical, root) + WINDOW_SPACING


def windows_above(f: "MarginCache", start: float, stop: float, known, xtol: float) -> list:
    """Non-buckling intervals in (start, stop] from a grid of WINDOW_SPACING (with the margins already
    known there), their ends refined by Brent to xtol; a window still open at stop ends at stop.  For
    kappa the scan ends at the first flow on which D_R reaches 0 before kappa_R does."""
    n = max(1, min(WINDOW_POINTS, int(math.ceil((stop - start) / WINDOW_SPACING))))
    pts = {float(p) for p in np.linspace(start, stop, n + 1)[1:]}
    pts |= {float(p) for p, v in known if start < p <= stop and math.isfinite(v)}
    pts = sorted(pts)
    vals = []
    for p in pts:
        m = f.sign(p, cert=True)
        if m.note == "dr_first":  # (kappa) D_R reaches 0 first from here on: the criterion is moot above
            pts = pts[:len(vals)]
            break
        vals.append(m.value)
    out, lo = [], None

    def edge(a, b):
        return float(brentq(lambda p: f.sign(p, cert=True).value if p in (a, b) else f.value(p), a, b,
                            xtol=xtol, maxiter=200))

    for i in range(1, len(pts)):
        a, b, va, vb = pts[i - 1], pts[i], vals[i - 1], vals[i]
        if va <= 0.0 < vb:
            lo = edge(a, b)
        elif va > 0.0 >= vb and lo is not None:
            out.append((lo, edge(a, b)))
            lo = None
    if lo is not None:
        out.append((lo, float(pts[-1])))
    return out
