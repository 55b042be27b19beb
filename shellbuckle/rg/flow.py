"""The renormalized, unrescaled RG flow (Eq. BetaFunctionsR) in dimensionless form.

Variables (derived in derive/rg.py): k = kappa_R/kappa, P = p_R/p_c(0),
y = Y_R/Y at x = q/q_el, s = -ln x, with q_el = (Y/(kappa R0^2))^(1/4).  The flow
depends on Tbar = kB T sqrt(gamma)/kappa only; gamma enters through the end of the
flow, q = pi/R0, i.e. x_min = pi gamma^(-1/4).

The kernels come from generated/models/paper/rg_flow.py (or another model folder's, with the
same interface, see ``kernels=`` and shellbuckle.models): a compiled DOP853 integrator of the flow
parametrized by arc length, which tracks the three buckling margins

    r = D_R/m   (m = sqrt((kappa_R q^4)^2 + (p_R R0 q^2/2)^2 + (Y_R/R0^2)^2)),
    h = sqrt(k y) - P   (Kosmrlj-Nelson, p_R = 4 sqrt(kappa_R Y_R)/R0^2),
    k                   (kappa_R = 0),

along the trajectory, refined between steps on the dense output.
"""

from __future__ import annotations

import contextvars
import math
import time
from dataclasses import asdict, dataclass, field, fields
from types import ModuleType

import numpy as np

from generated import classical as _classical
from shellbuckle import params as _params

_DEFAULT_KERNELS: ModuleType | None = None


def default_kernels() -> ModuleType:
    global _DEFAULT_KERNELS
    if _DEFAULT_KERNELS is None:
        from generated.models.paper import rg_flow  # the paper's model folder (generated.rg_flow: an alias)

        _DEFAULT_KERNELS = rg_flow
    return _DEFAULT_KERNELS


DR_METHODS = ("limit", "threshold", "extrapolate")


@dataclass(frozen=True)
class Accuracy:
    """Numerical settings of one flow and of the root finding built on it.

    rtol, atol: DOP853 tolerances (mixed error per component, as in scipy).
    dr_threshold: the D_R criterion fires when r = D_R/m <= dr_threshold (see
      docs/notes/numerics/ for the limit dr_threshold -> 0).
    stall_ds: a flow that advances less than this in s = -ln q over 64 steps while
      the terms of D_R shrink has reached a finite-scale singularity (D_R -> 0).
    window_width, window_points: after the first root, if the margin jumps there
      (a blow-up starts), [p_c - window_width, p_c) is scanned with window_points
      points for a thin buckling window (the S-shape near Tbar = 0.0123) and
      [p_c, p_c + window_width] with half as many for gaps; windows narrower than
      window_width/window_points can be missed.  window_points = 0 disables.
    dr_extrapolate: compute the D_R critical pressure at dr_threshold and at
      dr_threshold/10 and extrapolate to threshold -> 0 with p_c(t) = p_c - A t^(1/2)
      (min D_R/m vanishes quadratically in p_c - p, docs/notes/numerics/); about 10-30x the
      cost where the threshold matters (Tbar <~ 0.011), no change elsewhere.
    cutoff_factor: Lambda/q_el = cutoff_factor * max(1, q_th/q_el).
    p_tol: absolute tolerance of the critical pressure, in units of p_c(0).
    dr_method: "limit" (default): the D_R critical pressure is p0 = the limit
      dr_threshold -> 0.  Where it depends on the threshold (the touching regime,
      Tbar <~ 0.011; the margin is continuous at the threshold root) it is found
      from turned-away flows integrated with the stiff integrator (shellbuckle/rg/
      limit.py), with an error estimate; in the blow-up regime the threshold root is
      already threshold-independent and is returned unchanged.  "threshold": the
      smallest p with r <= dr_threshold.  "extrapolate": as dr_extrapolate.
    dr_limit_tol: requested absolute accuracy of p0 (converged only if the error
      estimate is below it).
    dr_limit_floor: smallest min r used in the fit (smaller minima are not resolved
      reliably, docs/notes/numerics/).
    stiff_rtol: relative tolerance of the stiff (Rodas4) flows (atol = rtol/100).
    scan_rtol: (kn) DOP853 rtol of the flows that only need the margin's sign: the
      bracket expansion, the upward scan, the jump test and the interval check
      (atol = scan_rtol/100).  A loose margin is trusted only where |margin| >
      scan_safety * scan_rtol; otherwise that pressure is re-run at rtol.  The root
      iterations and q* always run at rtol.  0 (or scan_rtol <= rtol): every flow at
      rtol (docs/notes/numerics/, "Loose sign flows").
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 200_000
    dr_threshold: float = 1e-3
    cutoff_factor: float = 100.0
    p_tol: float = 1e-10
    scan_points: int = 16
    stall_ds: float = 1e-3
    window_width: float = 0.01
    window_points: int = 64
    dr_extrapolate: bool = False
    dr_method: str = "limit"
    dr_limit_tol: float = 1e-5
    dr_limit_floor: float = 2e-6
    stiff_rtol: float = 1e-11
    scan_rtol: float = 1e-6
    scan_safety: float = 100.0

    @classmethod
    def beyond_honoured(cls, base: Accuracy | None = None, **changes) -> Accuracy:
        """An Accuracy whose rtol and atol may lie beyond the ranges a critical pressure honours, up to the
        integrator's limits (RANGES "sign_rtol", "sign_atol": rtol <= 0.1, atol <= 1).  Only for flows whose
        margin gives a sign that is trusted only beyond its error bound (the loose flows of
        shellbuckle.rg.criteria) and for studies of the error itself (the work-precision table); never
        for an answer reported as p_c.  ``base``: the Accuracy to change (dataclasses.replace)."""
        from dataclasses import replace

        token = _BEYOND_HONOURED.set(True)
        try:
            return replace(base, **changes) if base is not None else cls(**changes)
        finally:
            _BEYOND_HONOURED.reset(token)

    @classmethod
    def from_table(cls, table, where: str = "accuracy", error=None) -> Accuracy:
        """An Accuracy from a scene's or sweep's ``[accuracy]`` table: unknown keys and bad values are refused
        as ``error`` (an InputError subclass) naming the key; the one parser of accuracy tables."""
        from shellbuckle.errors import InputError

        error = error or InputError
        names = tuple(f.name for f in fields(cls))
        if not isinstance(table, dict):
            raise error(f"{where} = {table!r}: must be a table with keys from {', '.join(names)}")
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise error(f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(names)}")
        try:  # every field typed and ranged (coerced only where exact, else refused, naming the field)
            return cls(**table)
        except (TypeError, ValueError) as exc:
            raise error(f"{where}: {exc}") from None

    def __post_init__(self):
        # every field typed and ranged through the one table (shellbuckle.params.RANGES): a value is
        # coerced only where that is exact (16.0 -> 16 for an integer field), otherwise refused
        from shellbuckle.errors import InputError
        from shellbuckle.params import RANGES, shown_value

        beyond = _BEYOND_HONOURED.get()
        for f in fields(self):
            v, where = getattr(self, f.name), f"accuracy.{f.name}"
            kind = type(f.default)
            if kind is bool:
                if type(v).__name__ == "bool_":  # numpy's boolean
                    v = bool(v)
                if not isinstance(v, bool):
                    raise InputError(f"{where} = {shown_value(v)}: must be true or false (a boolean, not "
                                     f"{type(v).__name__})")
            elif kind is str:
                if not isinstance(v, str) or v not in DR_METHODS:
                    raise InputError(f"{where} = {shown_value(v)} must be one of {', '.join(DR_METHODS)}")
            else:
                r = RANGES[f"sign_{f.name}" if beyond and f.name in ("rtol", "atol") else f.name]
                if isinstance(v, str) or not _is_real(v):
                    raise InputError(f"{where} = {shown_value(v)}: must be a {'whole ' if r.integer else ''}number in "
                                     f"{r.text()}, not {type(v).__name__}")
                v = r.check(v, where)
                v = int(v) if r.integer else float(v)
            object.__setattr__(self, f.name, v)
        object.__setattr__(self, "_beyond_honoured", bool(beyond))  # not a field: records and sweeps unchanged

    def replace(self, **changes) -> Accuracy:
        """dataclasses.replace that keeps an Accuracy made by beyond_honoured beyond the honoured ranges (the
        internal copies of a loose study accuracy, e.g. the threshold D_R bracket of the kappa criterion)."""
        from dataclasses import replace

        if getattr(self, "_beyond_honoured", False):
            return Accuracy.beyond_honoured(self, **changes)
        return replace(self, **changes)


_BEYOND_HONOURED = contextvars.ContextVar("beyond_honoured", default=False)  # inside Accuracy.beyond_honoured only


def _is_real(v) -> bool:
    """A real number (int, float, numpy's), not a bool."""
    import numbers

    return isinstance(v, numbers.Real) and not isinstance(v, bool) and type(v).__name__ != "bool_"


def thermal_x(tbar: float) -> float:
    """q_th/q_el = l_el/l_th (= sqrt(3 Tbar/(16 pi)), derived in derive/rg.py)."""
    return _classical.thermal_x(tbar)


cutoff_x = _params.cutoff_x  # defined once, beside the accuracy ranges (the validity contract reads it too)


def boundary_x(gamma: float) -> float:
    """(pi/R0)/q_el = pi gamma^(-1/4): the largest length scale of the sphere."""
    return _classical.boundary_x(gamma)


def check_inputs(tbar: float, gamma: float) -> None:
    if not (isinstance(tbar, (int, float)) and math.isfinite(tbar) and tbar >= 0.0):
        raise ValueError(f"tbar = {tbar!r}: the dimensionless temperature must be finite and >= 0")
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma = {gamma!r}: the Foeppl-von Karman number must be finite and > 0")
    if boundary_x(gamma) >= 1.0:
        raise ValueError(
            f"gamma = {gamma:g}: l_el = pi R0 gamma^-1/4 exceeds R0 (need gamma > pi^4 = 97.4); "
            "shallow-shell theory does not apply"
        )


@dataclass
class FlowSummary:
    """What one integration of the flow found (margins are dimensionless, see module doc)."""

    tbar: float
    gamma: float
    p_ratio: float
    status: str
    steps: int
    rejected: int
    nfev: int
    min_r: float
    x_min_r: float
    min_h: float
    x_min_h: float
    min_k: float
    x_min_k: float
    x_end: float
    k_end: float
    P_end: float
    y_end: float
    x_max: float
    x_boundary: float
    reached_boundary: bool
    seconds: float = 0.0
    extra_end: dict = field(default_factory=dict)  # the extra running states at the end (a model's; {} for the paper)

    def as_dict(self):
        return asdict(self)


_NO_TRAJ = np.empty((0, 5))


def n_columns(g) -> int:
    """Columns of a recorded trajectory of kernels g: tau, then the state (s, k, P, y, extras...)."""
    return int(getattr(g, "N_STATE", 4)) + 1


def extra_states(g) -> tuple[str, ...]:
    """The extra running states of kernels g after (s, k, P, y) (derive.model.ShellModel.extra_running)."""
    return tuple(getattr(g, "STATES", ("s", "k", "P", "y"))[4:])
_ENDS: dict = {}  # (tbar, gamma, cutoff_factor, x_max, x_end) -> (x_max, x_end, s0, s_end), checked
_STATUS = {0: "end", 1: "stopped", 2: "max_steps", 3: "failed", 4: "singular"}


def run(
    tbar: float,
    gamma: float,
    p_ratio: float,
    accuracy: Accuracy = Accuracy(),
    stop_r: float = -math.inf,
    stop_h: float = -math.inf,
    stop_k: float = -math.inf,
    record: int = 0,
    kernels: ModuleType | None = None,
    x_max: float | None = None,
    x_end: float | None = None,
    buffer: np.ndarray | None = None,
):
    """Integrate one flow from q = Lambda to q = pi/R0 for bare p = p_ratio p_c(0).

    x_end (>= pi gamma^-1/4) ends the flow at another q/q_el instead.
    buffer: an (n >= record, 1 + N_STATE) array to record into (the trajectory returned is then a
    view of it, overwritten by the next flow recorded into it).

    Returns (FlowSummary, trajectory) with trajectory an (n, 1 + N_STATE) array of
    (tau, s, k, P, y, extras...) at accepted steps (n <= record); N_STATE = 4 unless the model has
    extra running couplings (their names: the kernels' STATES).
    """
    g = kernels or default_kernels()
    key = (tbar, gamma, accuracy.cutoff_factor, x_max, x_end)
    ends = _ENDS.get(key)
    if ends is None:  # checked once per (Tbar, gamma, ends): a root needs ~15 flows of the same
        check_inputs(tbar, gamma)
        xm = cutoff_x(tbar, accuracy.cutoff_factor) if x_max is None else x_max
        xb0 = boundary_x(gamma)
        xb = xb0 if x_end is None else float(x_end)
        if not (xb0 * (1 - 1e-12) <= xb < xm):
            raise ValueError(f"x_end = {xb!r} outside [pi gamma^-1/4, Lambda/q_el) = [{xb0:g}, {xm:g})")
        if len(_ENDS) > 256:
            _ENDS.clear()
        ends = _ENDS[key] = (xm, xb, -math.log(xm), -math.log(xb))
    xm, xb, s0, s1 = ends
    # only the first OUT_NTRAJ rows are written and returned (a view of buffer if given)
    if record == 0:
        traj = _NO_TRAJ
    elif buffer is not None and buffer.shape[0] >= record and buffer.shape[1] == n_columns(g):
        traj = buffer[:record]
    else:
        traj = np.empty((record, n_columns(g)))
    t0 = time.perf_counter()
    out = g.integrate(
        s0,
        s1,
        1.0,
        float(p_ratio),
        1.0,
        float(tbar),
        accuracy.rtol,
        accuracy.atol,
        accuracy.max_steps,
        stop_r,
        stop_h,
        stop_k,
        accuracy.stall_ds,
        traj,
    )
    dt = time.perf_counter() - t0
    o = out.tolist()  # Python floats (indexing the array would make a numpy scalar each)
    status = _STATUS[int(o[g.OUT_STATUS])]
    summ = FlowSummary(
        float(tbar), float(gamma), float(p_ratio), status,
        int(o[g.OUT_STEPS]), int(o[g.OUT_REJECTED]), int(o[g.OUT_NFEV]),
        o[g.OUT_MIN_R], math.exp(-o[g.OUT_S_MIN_R]),
        o[g.OUT_MIN_H], math.exp(-o[g.OUT_S_MIN_H]),
        o[g.OUT_MIN_K], math.exp(-o[g.OUT_S_MIN_K]),
        math.exp(-o[g.OUT_S]), o[g.OUT_K], o[g.OUT_P], o[g.OUT_Y],
        xm, xb, status == "end", dt,
        {e: o[getattr(g, "OUT_" + e.upper())] for e in extra_states(g)},
    )
    return summ, traj[: int(o[g.OUT_NTRAJ])]


@dataclass
class Trajectory:
    """A renormalized flow: arrays over x = q/q_el, from the cutoff down to pi/R0.

    k = kappa_R/kappa, y = Y_R/Y, P = p_R/p_c(0), d = D_R/(Y/R0^2) (Eq. eq:DRq),
    ratio_kn = p_R/p_c,R with p_c,R = 4 sqrt(kappa_R Y_R)/R0^2.  ``model``: the model keys of
    shellbuckle.models.bind (empty for the paper's flow).  ``extra``: the model's extra running states
    over x (e.g. c6 = kappa_6,R q_el^2/kappa of the model running-kappa6; {} for the paper).
    """

    x: np.ndarray
    k: np.ndarray
    P: np.ndarray
    y: np.ndarray
    d: np.ndarray
    summary: FlowSummary
    model: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @property
    def ell_over_lel(self):
        return 1.0 / self.x

    @property
    def generated_tension(self) -> np.ndarray:
        """The tension the fluctuations generate, in the tension model's units tau = sigma R0/(2 sqrt(kappa Y)):
        P(Lambda) - P(q).  D_R has one q^2 coefficient, sigma_R - p_R R0/2, so a running tension and the running
        pressure are one state (Kosmrlj and Nelson 2017: a negative effective tension, i.e. an inward pressure);
        with p_c(0) = 4 sqrt(kappa Y)/R0^2 the shift of p_R R0/2 is exactly -tau 2 sqrt(kappa Y)/R0."""
        return self.P[0] - self.P


def renormalized_flow(
    tbar: float,
    gamma: float,
    p_ratio: float,
    accuracy: Accuracy = Accuracy(),
    stop_at_buckling: bool = True,
    kernels: ModuleType | None = None,
    max_points: int = 100_000,
) -> Trajectory:
    """kappa_R, Y_R, p_R and D_R over q for bare pressure p = p_ratio p_c(0).

    With stop_at_buckling the flow ends where D_R/m first falls below
    accuracy.dr_threshold (beyond that the one-loop flow is singular).
    """
    g = kernels or default_kernels()
    stop_r = accuracy.dr_threshold if stop_at_buckling else -math.inf
    summ, traj = run(tbar, gamma, p_ratio, accuracy, stop_r=stop_r, record=max_points, kernels=g)
    s, k, P, y = traj[:, 1], traj[:, 2], traj[:, 3], traj[:, 4]
    x = np.exp(-s)
    d = np.array([g.reduced_kernel(a, b, c, e) for a, b, c, e in zip(k, P, y, x)])
    extra = {e: traj[:, 5 + i].copy() for i, e in enumerate(extra_states(g))}
    return Trajectory(x=x, k=k, P=P, y=y, d=d, summary=summ, extra=extra)
