"""The margin of each criterion along one flow, and the cache of margins by pressure (loose or full-tolerance).

A margin is the signed distance from a criterion (dr, kn, kappa) along the renormalized flow at one bare
pressure: positive while the criterion is not met.  ``MarginCache`` caches margins by pressure and decides
where a loose flow (accuracy.scan_rtol) can be trusted for the sign (docs/notes/numerics/, "Loose sign flows").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from shellbuckle.params import RG_CRITERIA as CRITERIA
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.flow import Accuracy

_KN_STOP = 0.05  # stop a flow once its margin is this far past the criterion


class BracketError(RuntimeError):
    """No sign change of the margin could be found (the bracket was lost)."""


@dataclass
class Margin:
    value: float
    x_star: float
    summary: _flow.FlowSummary
    note: str = ""
    _slope: float | None = None
    traj: np.ndarray | None = field(default=None, repr=False)  # the recorded flow, for the slope
    tbar: float = 0.0
    stiff: object = field(default=None, repr=False)  # the model's stiff kernels for the slope (None: the paper's)

    @property
    def slope(self) -> float | None:
        """d value/dp from the forward sensitivities, where smooth (computed when first asked)."""
        if self._slope is None and self.traj is not None:
            from shellbuckle.rg.sensitivity import end_slope

            self._slope, self.traj = end_slope(self.traj, self.tbar, 1, stiff=self.stiff), None
        return self._slope


def margin(
    criterion: str,
    p_ratio: float,
    tbar: float,
    gamma: float,
    accuracy: Accuracy = Accuracy(),
    kernels: ModuleType | None = None,
    slopes: bool = False,
) -> Margin:
    """Signed distance from the criterion along the flow for bare p = p_ratio p_c(0).

    slopes (kn, any model with a stiff module): also its derivative in p from the forward sensitivities
    (shellbuckle/rg/sensitivity.py) where the margin is smooth, i.e. h = sqrt(k y) - P at
    the end point q = pi/R0 of a flow that reached it (Margin.slope, else None).
    """
    thr = accuracy.dr_threshold
    if criterion == "kn" and slopes:
        summ, traj = _flow.run(tbar, gamma, p_ratio, accuracy, stop_h=-_KN_STOP, stop_r=0.5 * thr,
                               record=_SLOPE_RECORD, kernels=kernels,
                               buffer=_record_buffer(_flow.n_columns(kernels or _flow.default_kernels())))
        if (summ.status == "end" and summ.min_r > thr and summ.min_h > -_KN_STOP and len(traj) < _SLOPE_RECORD
                and abs(math.log(summ.x_min_h / summ.x_boundary)) < 1e-6):
            return Margin(summ.min_h, summ.x_min_h, summ, traj=traj.copy(), tbar=tbar, stiff=_stiff_of(kernels))
        return _kn_margin(summ, thr)  # recording does not change the flow
    if criterion == "dr":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_r=0.5 * thr, kernels=kernels)
        if summ.status == "singular":  # D_R -> 0 at a finite scale: the criterion is met there
            return Margin(-0.5 * thr, summ.x_end, summ, note="singular")
        return Margin(max(summ.min_r, 0.5 * thr) - thr, summ.x_min_r, summ)
    if criterion == "kn":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_h=-_KN_STOP, stop_r=0.5 * thr, kernels=kernels)
        return _kn_margin(summ, thr)
    if criterion == "kappa":
        summ, _ = _flow.run(tbar, gamma, p_ratio, accuracy, stop_k=-_KN_STOP, stop_r=0.5 * thr, kernels=kernels)
        if summ.min_k > 0.0 and (summ.min_r <= thr or summ.status == "singular"):
            # D_R reached ~0 before kappa_R did: kappa_R = 0 is never reached on this flow
            return Margin(summ.min_k, summ.x_min_k, summ, note="dr_first")
        return Margin(max(summ.min_k, -_KN_STOP), summ.x_min_k, summ)
    raise ValueError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")


def _stiff_of(kernels):
    """The stiff kernels whose end_slope belongs to ``kernels`` (None: the paper's generated/rg_stiff.py)."""
    if kernels is None:
        return None
    twin = getattr(kernels, "stiff", None)
    if callable(twin):  # a model's BoundKernels (shellbuckle.models): its rg_stiff.py, parameters bound
        return twin()
    if getattr(kernels, "MODEL_NAME", "") == "paper":
        return None
    raise ValueError("slopes=True needs the paper's kernels or a model's BoundKernels (shellbuckle.models)")


_BUFFER: dict = {}


def _record_buffer(columns: int = 5) -> np.ndarray:
    """One reused recording buffer per trajectory width (the slope path copies what it keeps)."""
    if columns not in _BUFFER:
        _BUFFER[columns] = np.empty((_SLOPE_RECORD, columns))
    return _BUFFER[columns]


_LOOSE_ACC: dict = {}


def _kn_margin(summ: _flow.FlowSummary, thr: float) -> Margin:
    if summ.status == "singular":
        return Margin(min(summ.min_h, 0.0) - 0.5 * thr, summ.x_end, summ, note="singular")
    if summ.min_r <= thr:
        # D_R ~ 0 implies p_R >= p_c,R (h > 0 forces D_R >= 2 q^2 h > 0): triggered
        return Margin(min(summ.min_h, 0.0) - (thr - summ.min_r), summ.x_min_h, summ, note="dr_stop")
    return Margin(max(summ.min_h, -_KN_STOP), summ.x_min_h, summ)


_R_TRUST = 10.0  # a loose margin is trusted only if min D_R/m > _R_TRUST * dr_threshold on its flow
_PROBE_STEPS = 40  # a probe (a candidate lower bracket end, skipped if not trusted): trusted loose
# flows took <= 39 steps (accepted + rejected; 677 flows, 36 (Tbar, gamma), docs/notes/numerics/)
_LOOSE_STEPS = 64  # loose sign flows that are trusted take <= 48 steps (docs/notes/numerics/); longer ones
# (singular, D_R-threshold stops) are not trusted anyway
_SLOPE_RECORD = 4096  # steps recorded for the sensitivities (a longer flow gets no slope)


class MarginCache:
    """Margins by pressure, cached.  f(p) / f.value(p): at accuracy.rtol.  f.sign(p): a
    margin whose sign (or distance from ``about``) can be trusted: from a loose flow
    (accuracy.scan_rtol) where it is farther than scan_safety * scan_rtol from ``about``,
    else the full-tolerance one (docs/notes/numerics/, "Loose sign flows")."""

    def __init__(self, criterion, tbar, gamma, accuracy, kernels, slopes=False, loose=False):
        self.args = (criterion, tbar, gamma, accuracy, kernels)
        self.slopes = slopes
        self.flows = 0
        self.nfev = 0
        self.failed: list[float] = []  # pressures whose flow hit max_steps or failed
        self.cache: dict[float, Margin] = {}
        self.loose_cache: dict[float, Margin] = {}
        self.loose_flows = 0  # flows run at scan_rtol
        self.fallbacks = 0  # loose margins within their error bound, re-run at rtol
        self.loose_acc = None
        self.loose_default = loose  # loose flows for every sign (kn); else only for the certifying scan
        self.cert_cache: dict[float, Margin] = {}  # the certifying scan's loose flows (kept apart: the
        # touching limit picks its seed among loose_cache)
        if accuracy.scan_rtol > accuracy.rtol:
            r = accuracy.scan_rtol
            self.loose_acc = _LOOSE_ACC.get(accuracy)
            if self.loose_acc is None:  # (validated once per Accuracy)
                if len(_LOOSE_ACC) > 64:
                    _LOOSE_ACC.clear()
                la = Accuracy.beyond_honoured(accuracy, rtol=r, atol=max(accuracy.atol, r * 1e-2),  # sign-only
                                              max_steps=min(accuracy.max_steps, _LOOSE_STEPS))
                self.loose_acc = _LOOSE_ACC[accuracy] = (
                    la, Accuracy.beyond_honoured(la, max_steps=min(la.max_steps, _PROBE_STEPS)))
            self.loose_acc, self.probe_acc = self.loose_acc
            self.bound = accuracy.scan_safety * r

    criterion = property(lambda self: self.args[0])
    tbar = property(lambda self: self.args[1])
    gamma = property(lambda self: self.args[2])
    accuracy = property(lambda self: self.args[3])

    def _run(self, p: float, acc: Accuracy) -> Margin:
        c, t, g, _, k = self.args
        m = margin(c, p, t, g, acc, k, slopes=self.slopes)
        self.flows += 1
        self.nfev += m.summary.nfev
        return m

    def __call__(self, p: float) -> Margin:
        p = float(p)
        if p not in self.cache:
            m = self._run(p, self.args[3])
            if m.summary.status in ("max_steps", "failed"):
                self.failed.append(p)
            self.cache[p] = m
        return self.cache[p]

    def value(self, p: float) -> float:
        return self(p).value

    def sign(self, p: float, about: float = 0.0, probe: bool = False, cert: bool = False) -> Margin | None:
        """probe: None instead of the full-tolerance flow where the loose one is not
        trusted (e.g. a slow collapse just above p_c that does not end within
        _LOOSE_STEPS steps).  cert: for the certifying scan (loose flows for every criterion,
        cached apart)."""
        p = float(p)
        if self.loose_acc is None or p in self.cache or not (self.loose_default or cert):
            return self(p)
        cache = self.cert_cache if cert and not self.loose_default else self.loose_cache
        m = cache.get(p)
        if m is None:
            m = cache[p] = self._run(p, self.probe_acc if probe else self.loose_acc)
            self.loose_flows += 1
        # near D_R ~ 0 (threshold stop, singular flow, a deep dip of D_R/m) a loose flow's
        # error is not bounded by its tolerance (it can step across the dip): not trusted
        clean = m.note == "" and m.summary.min_r > _R_TRUST * self.args[3].dr_threshold
        if m.summary.status in ("max_steps", "failed") or not clean or abs(abs(m.value) - about) <= self.bound:
            if probe:
                return None
            self.fallbacks += 1
            return self(p)
        return m

    def sval(self, p: float) -> float:
        return self.sign(p).value
