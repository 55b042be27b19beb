"""The root of a margin: bracket, coarse scan, Newton/Brent in the root's cell, jump test, fine window scans.

Each takes a ``MarginCache`` (shellbuckle/rg/margin.py) and samples margins through it (docs/notes/numerics/).
"""

from __future__ import annotations

import math

import numpy as np

from shellbuckle.rg.flow import Accuracy
from shellbuckle.rg.kn import hermite_dips
from shellbuckle.rg.margin import BracketError, MarginCache
from shellbuckle.rg.roots import brentq  # scipy's algorithm without importing scipy.optimize (~1 s)


def _linear_response_guess(f: MarginCache) -> float | None:
    """First guess from one flow at p = 0: the renormalized threshold sqrt(k_R y_R)
    minus the fluctuation-generated pressure, both read at the end of that flow.

    Only a starting point for the bracket (flows moderately above p_c collapse
    slowly and are the expensive ones; this avoids sampling them).
    """
    m = f.sign(0.0)  # a starting point only: the loose flow will do
    sm = m.summary
    if sm.status != "end":
        return None
    return math.sqrt(max(sm.k_end, 0.0) * sm.y_end) - sm.P_end


def expand_bracket(f: MarginCache, hint: float | None = None, width: float = 0.05, max_expand: int = 40,
             probe: bool = False):
    """[p_lo, p_hi] with margin(p_lo) > 0 >= margin(p_hi), expanding from a guess.

    Without a hint the guess is p_c(0) = 1 (fluctuations only lower p_c); a hint
    (e.g. the neighbour on a curve) starts a narrower search there.  probe: a lower
    candidate whose loose sign is not trusted is skipped instead of re-run at rtol
    (a slow collapse just above p_c costs ~1 ms at rtol); without the interval check
    only, which would sample the wider bracket's grid above the root.
    """
    if hint is None:
        hint = _linear_response_guess(f)
    p_hi = 1.0 if hint is None else hint + width
    n = 0
    while f.sval(p_hi) > 0.0:
        p_hi = p_hi + width * 2**n
        n += 1
        if n > max_expand:
            raise BracketError(f"no buckling up to p/p_c(0) = {p_hi:g}")
    p_lo = p_hi - width if hint is None else hint - width
    n = 0
    while (m := f.sign(p_lo, probe=probe)) is None or m.value <= 0.0:
        if m is not None:  # (None: the loose sign is not trusted, skipped: only a lower end is sought)
            p_hi = p_lo  # a closer upper bound for free
        p_lo = p_lo - width * 2**n
        n += 1
        if n > max_expand:
            raise BracketError(f"buckling down to p/p_c(0) = {p_lo:g}")
    return p_lo, p_hi


def coarse_scan(f: MarginCache, grid, stride: int):
    """Values on the grid upwards to the first margin <= 0 (index ``first``).

    stride 2 (slopes available): every second grid point; the one between two
    evaluated points is sampled too where hermite_dips says the margin may dip
    between them, and always in the cell of the first non-positive value (so the
    root's cell is the grid cell of the stride-1 scan).  Unsampled points stay NaN.
    """
    vals = np.full(grid.size, np.nan)
    last = grid.size - 1
    vals[0] = f.sval(grid[0])
    i = 0
    while i < last:
        j = min(i + stride, last)
        vals[j] = f.sval(grid[j])
        if j - i == 2 and (vals[j] <= 0.0 or hermite_dips(grid[i], grid[j], f.sign(grid[i]), f.sign(grid[j]))):
            vals[i + 1] = f.sval(grid[i + 1])
            if vals[i + 1] <= 0.0:
                return vals, i + 1
        if vals[j] <= 0.0:
            return vals, j
        i = j
    return vals, last


def brent_between(f: MarginCache, a: float, b: float, xtol: float) -> float:
    """Brent between two pressures whose signs came from f.sval (loose where trusted): the ends keep
    those signs, the iterates run at rtol (a full-tolerance margin at an end can differ in sign from
    the trusted loose one by its error near D_R ~ 0; kappa6 = 1 at Tbar = 1e-8 lost its bracket so)."""
    ends = {float(a), float(b)}
    return float(brentq(lambda p: f.sval(p) if p in ends else f.value(p), a, b, xtol=xtol,
                        rtol=4 * np.finfo(float).eps, maxiter=200))


def _gaps(f: MarginCache, grid, acc: Accuracy):
    """Non-buckling intervals (edges to p_tol) between consecutive grid points."""
    out, start = [], None
    vals = [f.sval(p) for p in grid]  # cached; the actual sign also at the roots
    for i in range(1, len(grid)):
        a, b, va, vb = grid[i - 1], grid[i], vals[i - 1], vals[i]
        if va <= 0.0 < vb:
            start = brent_between(f, a, b, acc.p_tol)
        elif va > 0.0 >= vb and start is not None:
            out.append((float(start), brent_between(f, a, b, acc.p_tol)))
            start = None
    if start is not None:
        out.append((float(start), float(grid[-1])))
    return out


def jumps_at(f: MarginCache, root: float, acc: Accuracy) -> bool:
    """Is the margin discontinuous at the root (a blow-up starts there)?

    Hidden buckling windows are looked for only then: under a continuous margin a
    window is a dip of the margin, which the coarse scan already refines.
    """
    d = 100 * acc.p_tol

    def side(p_d: float, above: bool) -> float:
        # a full-tolerance root iterate between the root and p_d on that side, with a
        # slope (a smooth margin there; KN with Newton), stands in for the flow at p_d where its tangent
        # puts the margin at p_d clearly below the jump level: that side is continuous
        for p, m in f.cache.items():
            if (root <= p <= p_d and m.value <= 0.0) if above else (p_d <= p < root and m.value > 0.0):
                sl = m._slope  # only if already computed (a slope costs more than a loose flow)
                if sl is not None and abs(m.value + sl * (p_d - p)) < 0.1 * _JUMP:
                    return m.value + sl * (p_d - p)
        return f.sign(p_d, about=_JUMP).value

    lo, hi = side(root - d, False), side(root + d, True)
    return max(abs(lo), abs(hi)) > _JUMP


_JUMP = 1e-3  # |margin| 100 p_tol from the root above which the margin jumps there


def window_check(f: MarginCache, root: float, acc: Accuracy):
    """Fine scans around a root: a thin buckling window below it (the S-shape), and
    non-buckling gaps just above it.

    Returns (smallest root, [(gap_lo, gap_hi)] gaps without buckling above it, note).
    """
    grid = np.linspace(root - acc.window_width, root, acc.window_points, endpoint=False)
    vals = [f.sval(p) for p in grid]
    neg = [i for i, v in enumerate(vals) if v <= 0.0]
    note = ""
    if neg:
        i = neg[0]
        if i == 0:
            lo = root - 2 * acc.window_width
            if f.sval(lo) <= 0.0:
                return root, [], f"buckling also at p = {lo:.6f} below the scan: result may not be the smallest root"
        else:
            lo = grid[i - 1]
        root_new = brent_between(f, lo, grid[i], acc.p_tol)
        gaps = _gaps(f, [root_new] + list(grid[i:]) + [root], acc)
        root, note = root_new, "buckling window below the first root found by the fine scan"
    else:
        gaps = []
    above = np.linspace(root, root + acc.window_width, acc.window_points // 2 + 1)
    gaps += _gaps(f, list(above), acc)
    return root, merge_intervals(gaps, 10 * acc.p_tol), note


def merge_intervals(intervals, tol):
    """Intervals closer than tol joined; what is then narrower than tol dropped (not resolved: two
    Brent edges at one pressure, where a loose and a full-tolerance margin differ in sign)."""
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + tol:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return [(a, b) for a, b in out if b - a > tol]


def first_cell(f: MarginCache, p_lo: float, p_hi: float, accuracy: Accuracy, stride: int):
    """(grid, vals, lo, hi, note): the coarse scan of [p_lo, p_hi] upwards to its first cell [lo, hi] with
    margin > 0 at lo and <= 0 at hi; a dip of the margin between scan points (a thin buckling window) is
    looked into by a bounded minimization, whose first minimum <= 0 then ends the cell (note says so)."""
    grid = np.linspace(p_lo, p_hi, accuracy.scan_points)
    vals, first = coarse_scan(f, grid, stride)  # upwards: flows far above p_c are the expensive ones
    lo, hi = grid[first - 1], grid[first]
    note = ""
    seen = [i for i in range(first + 1) if np.isfinite(vals[i])]
    for a, j, b in zip(seen, seen[1:], seen[2:]):
        if vals[j] <= vals[a] and vals[j] <= vals[b]:
            from scipy.optimize import minimize_scalar  # rare path: imported only here

            res = minimize_scalar(
                f.value, bounds=(grid[a], grid[b]), method="bounded",
                options={"xatol": 10 * accuracy.p_tol, "maxiter": 60},
            )
            if res.fun <= 0.0:
                lo, hi = grid[a], float(res.x)
                note = "window found inside a dip of the margin"
                break
    return grid, vals, lo, hi, note


def kappa_bracket(f: MarginCache, accuracy: Accuracy, dr) -> tuple[float, float]:
    """kappa_R = 0 must happen before D_R = 0: search below the D_R critical pressure ``dr`` (a record)."""
    p_dr = dr.pc_threshold if dr.pc_threshold is not None else dr.pc_ratio
    if p_dr is None:
        raise BracketError("no D_R critical pressure to bound the kappa_R = 0 search")
    for n in range(12):
        p_hi = p_dr + accuracy.p_tol * 4**n
        if f.sval(p_hi) <= 0.0:
            break
    else:
        raise BracketError(
            f"kappa_R stays positive on every flow up to the D_R critical pressure {p_dr:.10f}: "
            "D_R reaches 0 first"
        )
    n = 0
    p_lo = p_hi - 0.05
    while f.sval(p_lo) <= 0.0:
        n += 1
        p_lo = p_hi - 0.05 * 2**n
        if n > 40:
            raise BracketError(f"kappa_R <= 0 down to p/p_c(0) = {p_lo:g}")
    return p_lo, p_hi
