"""The Pogorelov barrier of any model (its folder's pogorelov.py): F_B(p), the activation p_c and the combined margin.

The generated h(sigma; x) (derive/pogorelov_model.py) is the model's dimple enthalpy on the metastable sphere in
units gamma^(-3/2) Y_R R0^2, sigma = gamma DeltaV_d/V0; the barrier is its first maximum over sigma > 0:

* closed form where the model only shifts the pressure (CLOSED_FORM, a fixed tension): F_B = a(nu) (x - x_shift)^-3
  gamma^(-3/2) with the paper's a(nu) (generated/barrier.py), infinite for x <= x_shift (no barrier: the dimple
  never lowers the enthalpy);
* otherwise numerically: dh/dsigma is +inf at sigma -> 0 (the U_Pog sigma^(3/4) term); sigma is scanned
  geometrically (factor SCAN_FACTOR from SIGMA_MIN to SIGMA_MAX) for the first sign change of dh/dsigma, which is
  then bisected in log sigma to a relative 1e-15 (the maximum's value is stationary there: its error is rounding).
  No sign change: no maximum, F_B infinite.  A dip of dh/dsigma below 0 narrower than the scan step (just above
  the pressure where the barrier first appears, maximum and minimum close together) is caught at each sampled
  local minimum of dh/dsigma by a golden-section search for its minimum (to 1e-13 in ln sigma).

F_B/kT = h_max(x)/Tbar (with Y R0^2/kT = gamma^(3/2)/Tbar), so the activation p_c (F_B = ln(t/tau) kT) is the
smallest x with h_max(x) <= ln(t/tau) Tbar: closed form x_shift + (a/(ln(t/tau) Tbar))^(1/3) (Eq. bcT1 shifted),
else bisection in x (h_max decreases in x: x enters h only through the pressure term, linear in x) to 1e-14.
The ridge energy is the paper's (the couplings' effect in the ridge neglected): every answer says so in its
record ("barrier": "pogorelov(<model>; paper ridge)").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType

from generated import barrier as gb
from shellbuckle.barrier.activation import MAXITER, XTOL, ActivationResult, _root
from shellbuckle.barrier.fits import POG_MAX_P_RATIO, THREE_HALVES, check_positive

SIGMA_MIN, SIGMA_MAX, SCAN_FACTOR = 1e-12, 1e16, 1.1
PAPER_COUPLINGS = ("kappa", "p", "Y")


@dataclass(frozen=True)
class ModelPogorelov:
    """A model's Pogorelov kernels with its parameters bound."""

    name: str
    values: dict
    module: ModuleType
    params: tuple
    classical_pc_ratio: float
    extra_couplings: tuple

    @property
    def component(self) -> str:
        """The record's name of this barrier."""
        return f"pogorelov({self.name}; paper ridge)" if self.extra_couplings else f"pogorelov({self.name})"

    @property
    def note(self) -> str:
        if not self.extra_couplings:
            return ""
        return (f"the activation part uses the Pogorelov barrier of the model {self.name!r} (coupling(s) "
                f"{', '.join(self.extra_couplings)} on the Pogorelov shape); its ridge energy is the paper's "
                "U_Pog (the couplings' effect inside the ridge is neglected)")


def bind(model=None, model_params=None) -> ModelPogorelov:
    """The model's Pogorelov barrier (InputError if the model has none, e.g. a coupling without surface energy)."""
    from shellbuckle.models import load, pogorelov_module

    m = load(model)
    values = m.resolve(model_params)
    mod = pogorelov_module(m)
    extra = tuple(c[0] for c in m.info.COUPLINGS if c[0] not in PAPER_COUPLINGS)
    return ModelPogorelov(m.name, values, mod, tuple(values[n] for n in m.parameters), m.classical_pc_ratio(values),
                          extra)


def _c() -> float:
    return gb.c_pog_paper()


def shift(mb: ModelPogorelov, k: float = 1.0, y: float = 1.0) -> float | None:
    """x_shift of a model that only shifts the pressure (None otherwise)."""
    return mb.module.pressure_shift(k, y, *mb.params) if mb.module.CLOSED_FORM else None


def h_max(mb: ModelPogorelov, x: float, nu: float, k: float = 1.0, y: float = 1.0) -> float:
    """max_sigma h(sigma; x): F_B = gamma^(-3/2) Y_R R0^2 h_max; +inf where h has no maximum (no barrier)."""
    s = shift(mb, k, y)
    if s is not None:
        xe = x - s
        return math.inf if xe <= 0.0 else gb.pogorelov_a(nu, _c()) / xe**3
    return _h_max_numeric(mb, x, nu, k, y)


def _h_max_numeric(mb: ModelPogorelov, x: float, nu: float, k: float, y: float) -> float:
    """The first maximum of h by a geometric scan of dh/dsigma and bisection in log sigma (module doc)."""
    args = (x, nu, _c(), k, y, *mb.params)
    f = mb.module.dimple_enthalpy
    dh = lambda t: f(math.exp(t), *args)[1]  # in t = ln sigma
    step = math.log(SCAN_FACTOR)
    t0 = math.log(SIGMA_MIN)
    if not dh(t0) > 0.0:
        raise ValueError(f"model {mb.name!r}: dh/dsigma <= 0 at sigma = {SIGMA_MIN:g} (U_Pog should dominate there)")
    ts, ds = [t0], [dh(t0)]
    bracket = None
    while bracket is None:
        t = ts[-1] + step
        if t > math.log(SIGMA_MAX):
            return math.inf
        ts.append(t)
        ds.append(dh(t))
        if ds[-1] <= 0.0:
            bracket = (ts[-2], ts[-1])
        elif len(ds) >= 3 and ds[-2] < ds[-3] and ds[-2] <= ds[-1]:
            # a sampled local minimum of dh > 0: a dip below 0 narrower than the scan step?
            tm = _golden_min(dh, ts[-3], ts[-1])
            if dh(tm) <= 0.0:
                bracket = (ts[-3], tm)
    return f(math.exp(_root(dh, *bracket, 1e-15, MAXITER)), *args)[0]


def _golden_min(g, a: float, b: float, tol: float = 1e-13) -> float:
    """The minimum of g on [a, b] by golden-section search (g unimodal there)."""
    r = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - r * (b - a), a + r * (b - a)
    gc, gd = g(c), g(d)
    for _ in range(MAXITER):
        if b - a <= tol:
            break
        if gc < gd:
            b, d, gd = d, c, gc
            c = b - r * (b - a)
            gc = g(c)
        else:
            a, c, gc = c, d, gd
            d = a + r * (b - a)
            gd = g(d)
    return 0.5 * (a + b)


def barrier(mb: ModelPogorelov, p_ratio: float, gamma: float, nu: float, k: float = 1.0, y: float = 1.0) -> float:
    """F_B/(Y R0^2) of one dimple at p/p_c(0) = p_ratio (+inf: no barrier)."""
    return h_max(mb, p_ratio, nu, k, y) * gamma ** (-THREE_HALVES)


def activation_x(mb: ModelPogorelov, target: float, nu: float, k: float = 1.0, y: float = 1.0):
    """(smallest x with h_max(x) <= target, flags): +inf for target 0; "in_jump" where the barrier first appears
    below the target (h_max jumps from +inf)."""
    if target == 0.0:
        return math.inf, []
    s = shift(mb, k, y)
    if s is not None:  # Eq. (bcT1) shifted: h_max = a (x - s)^-3 = target
        return s + (gb.pogorelov_a(nu, _c()) / target) ** (1.0 / 3.0), []
    g = lambda x: h_max(mb, x, nu, k, y) - target
    hi = 1.0
    for _ in range(2000):
        if g(hi) <= 0.0:
            break
        hi *= 2.0
    else:
        raise ValueError(f"model {mb.name!r}: F_B/kT stays above ln(t/tau) up to p/p_c(0) = {hi:g}")
    lo = hi / 2.0
    for _ in range(2000):
        if g(lo) > 0.0:
            break
        lo /= 2.0
    x = _root(g, lo, hi, XTOL * hi, MAXITER)
    flags = []
    below = h_max(mb, x * (1.0 - 1e-9), nu, k, y)
    if math.isinf(below) and h_max(mb, x * (1.0 + 1e-9), nu, k, y) < target:
        flags.append("in_jump")
    return x, flags


def activation_pc(mb: ModelPogorelov, tbar, nu, ln_time_ratio=1.0, gamma=None, k: float = 1.0,
                  y: float = 1.0) -> ActivationResult:
    """p_c(T)/p_c(0) from the model's F_B(p)/kT = ln(t_exp/tau) (barrier_model "pogorelov")."""
    tbar = check_positive("tbar", tbar, allow_zero=True)
    L = check_positive("ln_time_ratio", ln_time_ratio, allow_zero=True)
    g = None if gamma is None else check_positive("gamma", gamma)
    target = tbar * L  # h_max(p_c) = ln(t/tau) Tbar
    x, flags = activation_x(mb, target, nu, k, y)
    if not x < POG_MAX_P_RATIO * mb.classical_pc_ratio:
        flags.append("outside_validity")  # the Pogorelov dimple holds for p < 0.8 p_c (of the model)
    return ActivationResult(float(x), "pogorelov", nu, tbar, L, g, THREE_HALVES, "model", float(target),
                            tuple(dict.fromkeys(flags)))
