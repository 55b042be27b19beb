"""Thermal activation with renormalized parameters: the combined criterion, Eq. (bcT3).

    f_p,num( p_R(q*)/p_c,R(q*) ) = ln(t_exp/tau) Tbar / f_nu(nu)

p_c,R = 4 sqrt(kappa_R Y_R)/R0^2.  The critical pressure is the smallest bare p for
which it can be fulfilled.  Readings (the paper leaves them open; see
docs/notes/reproduction.md):

* ``criterion``: q* from the D_R criterion ("dr", the paper's choice) or from
  Kosmrlj-Nelson's ("kn"), taken at the renormalization-only critical pressure and
  held fixed while the bare pressure is lowered (the ridge scale of the transition
  state, Sec. III.C);
* ``tbar_mode``: "bare" (literal Eq. bcT3) or "renormalized", Tbar_R =
  kT sqrt(gamma_R)/kappa_R = Tbar y^(1/2) k^(-3/2) at q* (the barrier scale
  Y_R R0^2 gamma_R^(-3/2) with renormalized moduli);
* ``dimples``: 1 (single-dimple barrier, default) or 2 (the printed 2 f_p,num);
* ``exponent``: 3/2 (default, as in Eq. bcT2) or 1.52 (Eq. eq:alpha).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from types import SimpleNamespace

import numpy as np
from scipy.optimize import brentq

from generated import classical as _classical
from shellbuckle.barrier.activation import activation_pc
from shellbuckle.barrier.fits import THREE_HALVES
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.contract import PcContract
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy


@dataclass
class CombinedResult(PcContract):
    rg_pc_ratio: float | None
    activation_pc_ratio: float | None
    x_R_at_pc: float | None
    tbar_R_at_pc: float | None
    nu: float
    ln_time_ratio: float
    barrier_model: str
    tbar_mode: str
    dimples: int
    exponent: float
    flows: int = 0
    seconds: float = 0.0
    note: str = ""
    flags: list = field(default_factory=list)
    converged: bool = True
    nfev: int = 0  # RHS evaluations of the flows (with those of the renormalization-only p_c it starts from)
    pc_error_estimate: float | None = None  # combined-dr: the change of p_c with q* over two decades of p_tol
    q_star_loose: float | None = None  # combined-dr: q*/q_el of the D_R root at 100 p_tol (the estimate's q*)


def _tbar_eff(tbar, mode, sm):
    if mode == "bare":
        return tbar
    return tbar * _classical.tbar_ratio_renormalized(sm.k_end, sm.y_end)


def _state_at(tbar, gamma, p, x_star, acc, kernels=None):
    if x_star >= _flow.cutoff_x(tbar, acc.cutoff_factor) * (1.0 - 1e-12):
        # q* at the cutoff Lambda (kn at Tbar = 0; the record is flagged "cutoff"): no flow between
        # Lambda and q*, the state there is the bare one, the start of every flow (k = y = 1, P = p)
        return SimpleNamespace(status="end", k_end=1.0, P_end=float(p), y_end=1.0)
    summ, _ = _flow.run(tbar, gamma, p, acc, x_end=x_star, kernels=kernels)
    return summ


def combined_pc(
    tbar: float,
    gamma: float,
    criterion: str = "dr",
    nu: float = 1.0 / 3.0,
    ln_time_ratio: float = 1.0,
    accuracy: Accuracy = Accuracy(),
    barrier_model: str = "num",
    tbar_mode: str = "bare",
    dimples: int = 1,
    exponent: float = THREE_HALVES,
    rg_result=None,
    kernels=None,
    model_barrier=None,
) -> CombinedResult:
    """Smallest bare p/p_c(0) fulfilling Eq. (bcT3) under the chosen reading.

    ``kernels``: another model's bound kernels (shellbuckle.models); its own KN ratio
    p_R/p_c,R is used (default: the paper's).  ``model_barrier``: that model's Pogorelov barrier
    (shellbuckle.barrier.model_pogorelov.bind) at kappa_R, Y_R, p_R of q* with the fixed couplings at their
    bare values; the margin is then p_R/p_c,R with the paper's p_c,R = 4 sqrt(kappa_R Y_R)/R0^2 (the barrier's
    pressure unit) minus the model's activation p_c at the (bare or renormalized) Tbar."""
    _check_reading(criterion, tbar_mode, dimples)
    t0 = time.perf_counter()
    rg = rg_result or critical_pressure(tbar, gamma, criterion, accuracy, kernels=kernels, check_interval=False)
    base = dict(tbar=float(tbar), gamma=float(gamma), criterion=f"combined-{criterion}", nu=nu,
                ln_time_ratio=ln_time_ratio, barrier_model=barrier_model, tbar_mode=tbar_mode, dimples=dimples,
                exponent=exponent)
    # the renormalization-only root (its q*, its upper bound) is part of every answer: its flags and its
    # convergence go into every return below, as do the activation fit's flags
    rg_flags = set(getattr(rg, "flags", None) or ()) - {"non_interval", "boundary"}  # recomputed from this record
    base["converged"] = bool(getattr(rg, "converged", True))
    if rg.pc_ratio is None:
        return CombinedResult(pc_ratio=None, q_star_over_q_el=None, l_star_over_l_el=None, l_star_over_R0=None,
                              boundary=None, rg_pc_ratio=None, activation_pc_ratio=None, x_R_at_pc=None,
                              tbar_R_at_pc=None, note="no renormalization-only critical pressure: " + rg.note,
                              flags=sorted(rg_flags), **base)
    g = _Margin(tbar, gamma, nu, ln_time_ratio / dimples, barrier_model, tbar_mode, exponent, accuracy, kernels,
                rg.q_star_over_q_el, getattr(rg, "nfev", 0), rg_flags, model_barrier)
    x_star = g.x_star
    hi = rg.pc_ratio - 10 * accuracy.p_tol
    if g(hi) < 0.0:
        return CombinedResult(pc_ratio=rg.pc_ratio, q_star_over_q_el=x_star, l_star_over_l_el=1 / x_star,
                              l_star_over_R0=_flow.boundary_x(gamma) / x_star, boundary=rg.boundary,
                              rg_pc_ratio=rg.pc_ratio, activation_pc_ratio=None, x_R_at_pc=None, tbar_R_at_pc=None,
                              flows=g.n + rg.flows, nfev=g.nfev, seconds=time.perf_counter() - t0,
                              flags=sorted(g.flags),
                              note="activation does not lower p_c below the renormalization-only value", **base)
    root = _smallest_root(g, hi, accuracy, hi_checked=True)  # g(hi) >= 0 was just evaluated
    est, x_loose = _drift_estimate(g, root, criterion) if criterion == "dr" else (None, None)
    if root is None:
        raise RuntimeError("combined criterion: no pressure below the renormalization-only p_c where it is not met")
    sm = g.state(root)
    t_eff = _tbar_eff(tbar, tbar_mode, sm)
    return CombinedResult(
        pc_ratio=float(root), q_star_over_q_el=x_star, l_star_over_l_el=1 / x_star,
        l_star_over_R0=_flow.boundary_x(gamma) / x_star, boundary=rg.boundary, rg_pc_ratio=rg.pc_ratio,
        activation_pc_ratio=g.x_target(t_eff, sm.k_end, sm.y_end), tbar_R_at_pc=t_eff,
        x_R_at_pc=g.kn_ratio(sm.k_end, sm.P_end, sm.y_end) if sm.k_end > 0 else None,
        flows=g.n + rg.flows, nfev=g.nfev, seconds=time.perf_counter() - t0, flags=sorted(g.flags),
        pc_error_estimate=est if est is not None else accuracy.p_tol, q_star_loose=x_loose,
        **base,
    )


def _check_reading(criterion, tbar_mode, dimples) -> None:
    if criterion not in ("dr", "kn"):
        raise ValueError(f"criterion = {criterion!r}: the combined criterion takes q* from 'dr' or 'kn'")
    if tbar_mode not in ("bare", "renormalized"):
        raise ValueError(f"tbar_mode = {tbar_mode!r}: must be 'bare' or 'renormalized'")
    if dimples not in (1, 2):
        raise ValueError(f"dimples = {dimples!r}: must be 1 or 2")


class _Margin:
    """g(p) = p_R/p_c,R at q* minus the activation p_c at the (bare or renormalized) Tbar: >= 0 where the
    combined criterion is met.  Counts its flows (n, nfev) and gathers the activation fit's flags."""

    def __init__(self, tbar, gamma, nu, L, barrier_model, tbar_mode, exponent, accuracy, kernels, x_star, nfev,
                 flags, model_barrier=None):
        self.tbar, self.gamma, self.nu, self.L = tbar, gamma, nu, L
        self.barrier_model, self.tbar_mode, self.exponent = barrier_model, tbar_mode, exponent
        self.accuracy, self.kernels, self.x_star = accuracy, kernels, x_star
        self.kn_ratio = getattr(kernels, "kn_ratio", None) or _classical.kn_ratio
        self.model_barrier = model_barrier
        if model_barrier is not None:  # the model's barrier is in units of the paper's p_c,R (model_pogorelov)
            self.kn_ratio = _classical.kn_ratio
        self.n, self.nfev = 0, nfev
        self.flags: set[str] = set(flags)

    def x_target(self, t_eff, k=1.0, y=1.0):
        if self.model_barrier is not None:
            from shellbuckle.barrier.model_pogorelov import activation_pc as model_activation_pc

            r = model_activation_pc(self.model_barrier, t_eff, self.nu, self.L, self.gamma, k, y)
            self.flags.update(r.flags)
            return r.pc_ratio
        r = activation_pc(t_eff, self.nu, self.L, self.barrier_model, gamma=self.gamma, exponent=self.exponent)
        self.flags.update(r.flags)
        return r.pc_ratio

    def state(self, p):
        """The flow's state at q* (counted)."""
        self.n += 1
        sm = _state_at(self.tbar, self.gamma, p, self.x_star, self.accuracy, self.kernels)
        self.nfev += getattr(sm, "nfev", 0)  # (a state at the cutoff integrates nothing)
        return sm

    def __call__(self, p):
        sm = self.state(p)
        if sm.status != "end":
            return 1.0  # buckled by renormalization before q*: the criterion is surely met
        if sm.k_end <= 0.0:
            return 1.0
        x_R = self.kn_ratio(sm.k_end, sm.P_end, sm.y_end)
        return x_R - self.x_target(_tbar_eff(self.tbar, self.tbar_mode, sm), sm.k_end, sm.y_end)


def _drift_estimate(g: _Margin, root, criterion):
    """(pc_error_estimate or None, q*/q_el of the looser root) for combined-dr.

    q* of the D_R blow-up is where the flow at the bracket's upper end p_c + dp blows up, and it drifts
    as dp^0.02 (docs/notes/numerics/, "q* of the D_R criterion in the blow-up regime"): the combined p_c
    depends on how close that bracket came.  Its estimate: the same root with q* from a bracket 100x
    wider (two decades of p_tol), which is about the drift per two decades."""
    accuracy, est = g.accuracy, None
    loose = critical_pressure(g.tbar, g.gamma, criterion, accuracy.replace(p_tol=100 * accuracy.p_tol),
                              kernels=g.kernels, check_interval=False)
    g.n += loose.flows
    g.nfev += getattr(loose, "nfev", 0)
    x_loose = loose.q_star_over_q_el
    if x_loose is not None and loose.pc_ratio is not None:
        x_fine = g.x_star
        g.x_star = x_loose
        try:
            root_loose = _smallest_root(g, loose.pc_ratio - 10 * accuracy.p_tol, accuracy)
        finally:
            g.x_star = x_fine
        if root_loose is not None and root is not None:
            est = max(abs(root_loose - root), accuracy.p_tol)
            if abs(x_loose - x_fine) > 1e-6 * x_fine:
                g.flags.add("q_star_bracket_dependent")
    return est, x_loose


def _smallest_root(g, hi, accuracy, hi_checked: bool = False):
    """The smallest root of g below hi (None if g(hi) < 0): scan downwards for a pressure where the criterion
    is not met, then Brent on the first cell of a grid above it."""
    if not hi_checked and g(hi) < 0.0:
        return None
    lo, width = hi, 0.05
    for n in range(40):
        lo = hi - width * 2**n
        if g(lo) < 0.0:
            break
    else:
        raise RuntimeError(f"combined criterion met at every pressure down to p/p_c(0) = {lo:g}")
    grid = np.linspace(lo, hi, accuracy.scan_points)
    vals = [g(p) for p in grid]
    first = next(i for i, v in enumerate(vals) if v >= 0.0)
    return brentq(g, grid[first - 1], grid[first], xtol=accuracy.p_tol, maxiter=200)


def combined_pc_record(tbar, gamma, criterion, nu=1.0 / 3.0, ln_time_ratio=1.0, accuracy=None,
                       barrier_model="num", **options) -> dict:
    return asdict(combined_pc(tbar, gamma, criterion, nu, ln_time_ratio, accuracy or Accuracy(),
                              barrier_model, **options))


PAPER_DELTA = {1.0: 0.07, 10.0: 0.11, 100.0: 0.17, 1000.0: 0.27}  # conclusions: |Delta p_c|/p_c(0)


def delta_table(gamma=1e8, nu=1.0 / 3.0, accuracy=Accuracy()):
    """|p_c(renormalization only) - p_c(combined)| / p_c(0) under each reading."""
    readings = [
        ("dr", "bare", 1, 1.5), ("dr", "renormalized", 1, 1.5), ("dr", "bare", 2, 1.5), ("dr", "bare", 1, 1.52),
        ("kn", "bare", 1, 1.5), ("kn", "renormalized", 1, 1.5), ("kn", "bare", 2, 1.5),
    ]
    rows = []
    for t in PAPER_DELTA:
        rg = {c: critical_pressure(t, gamma, c, accuracy, check_interval=False) for c in ("dr", "kn")}
        act = activation_pc(t, nu, 1.0, "num").pc_ratio
        for crit, mode, dim, ex in readings:
            r = combined_pc(t, gamma, crit, nu, 1.0, accuracy, "num", mode, dim, ex, rg_result=rg[crit])
            rows.append({
                "tbar": t, "q_star_from": crit, "tbar_mode": mode, "dimples": dim, "exponent": ex,
                "pc_rg_dr": rg["dr"].pc_ratio, "pc_rg_kn": rg["kn"].pc_ratio, "pc_activation": act,
                "pc_combined": r.pc_ratio,
                "delta_vs_dr": None if r.pc_ratio is None else abs(rg["dr"].pc_ratio - r.pc_ratio),
                "delta_vs_same": None if r.pc_ratio is None else abs(rg[crit].pc_ratio - r.pc_ratio),
                "paper_delta": PAPER_DELTA[t],
            })
    return rows
