"""Tbar = 0: the bare kernel's classical double zero, the closed-form answer of every criterion."""

from __future__ import annotations

import math
import time

import numpy as np

from shellbuckle.rg import flow as _flow
from shellbuckle.rg.flow import Accuracy
from shellbuckle.rg.record import CriticalPressure, accuracy_dict


def classical_pc_ratio(kernels) -> float | None:
    """p_c/p_c(0) at T = 0 of the kernels' model (the double zero of its bare kernel; 1 for the paper);
    None for a bare module of another model (its parameters are not known here)."""
    model = getattr(kernels, "model", None)
    if kernels is None or (model is None and getattr(kernels, "MODEL_NAME", "paper") == "paper"):
        return 1.0
    if model is None:
        return None
    return float(model.classical_pc_ratio(dict(zip(model.parameters, kernels.params))))


def x_double_zero(kernels, gamma: float, cutoff_factor: float) -> tuple[float, float, float]:
    """(x, p_min, x_boundary): min over pi/R0 <= q <= Lambda of A(x)/(2 x^2), A = D_R + 2 P x^2 of the
    bare kernel (k = y = 1): at T = 0 the D_R criterion fires first there.  A dense grid in ln x, then
    golden section around its best point."""
    g = kernels or _flow.default_kernels()
    xb, xm = _flow.boundary_x(gamma), _flow.cutoff_x(0.0, cutoff_factor)

    def pstar(ls):
        x = math.exp(ls)
        return float(g.reduced_kernel(1.0, 0.0, 1.0, x)) / (2.0 * x * x)

    grid = np.linspace(math.log(xb), math.log(xm), 4001)
    vals = [pstar(v) for v in grid]
    i = int(np.argmin(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    gr = 0.6180339887498949
    c, d = b - gr * (b - a), a + gr * (b - a)
    fc, fd = pstar(c), pstar(d)
    for _ in range(80):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - gr * (b - a)
            fc = pstar(c)
        else:
            a, c, fc = c, d, fd
            d = a + gr * (b - a)
            fd = pstar(d)
    ls, pm = (c, fc) if fc < fd else (d, fd)
    for end in (grid[0], grid[-1]):
        if pstar(end) <= pm:
            ls, pm = end, pstar(end)
    return math.exp(ls), pm, xb


def zero_temperature(gamma: float, criterion: str, accuracy: Accuracy, kernels) -> "CriticalPressure":
    """Tbar = 0: nothing renormalizes (k = y = 1, P = p along the flow), D_R is the bare kernel and
    every criterion is closed-form.  dr and kn: the classical double zero of the model's kernel
    (model.classical_pc_ratio; 1 for the paper), exactly, if it lies inside pi/R0 <= q* <= Lambda (else
    for dr the minimum of p*(q) over that range, at its end); kappa: kappa_R = kappa > 0, never met."""
    t0 = time.perf_counter()
    x, p_min, xb = x_double_zero(kernels, gamma, accuracy.cutoff_factor)
    classical = classical_pc_ratio(kernels)
    if classical is None:  # a bare module of another model: the compiled kernel's own minimum
        classical = p_min
    inside = abs(math.log(x / xb)) > 1e-6 and abs(math.log(x / _flow.cutoff_x(0.0, accuracy.cutoff_factor))) > 1e-6
    note = "Tbar = 0: no fluctuations, the bare kernel: "
    flags = []
    if criterion == "kappa":
        pc, err, x_star = None, None, math.nan
        note += "kappa_R = kappa > 0 on every flow, the criterion is never met"
    elif criterion == "kn" or inside:
        pc, err, x_star = classical, 0.0, x
        note += "the classical double zero of the kernel"
        if abs(p_min - classical) > 1e-9 * max(1.0, abs(classical)) and inside:
            flags.append("root_uncertified")  # the formula and the kernel disagree: a derivation bug
            note += f" (the kernel's minimum {p_min!r} differs from the classical formula {classical!r})"
    else:
        pc, err, x_star = p_min, 4 * np.finfo(float).eps * abs(p_min), x
        note += "the double zero lies outside pi/R0 <= q <= Lambda: the smallest p*(q) on that range"
    return CriticalPressure(
        tbar=0.0, gamma=float(gamma), criterion=criterion, pc_ratio=pc,
        q_star_over_q_el=float(x_star), l_star_over_l_el=float(1.0 / x_star),
        l_star_over_R0=float(xb / x_star), boundary=bool(abs(math.log(x_star / xb)) < 1e-6) if pc is not None else None,
        pc_error_estimate=err, method="classical (Tbar = 0)", seconds=time.perf_counter() - t0,
        converged=pc is not None, note=note, flags=flags, accuracy=accuracy_dict(accuracy),
    )
