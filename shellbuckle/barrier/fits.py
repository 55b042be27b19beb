"""Energy barrier F_B of a dimple and the Kramers time (Sec. III.A-C, App. B.C).

Three models of F_B/(Y R0^2) = f_nu(nu) gamma^(-alpha) f_p(p/p_c), all single dimple:

* ``"num"``: the paper's Surface Evolver fit, f_nu of Eq. (eq:fnu), alpha = 1.52
  (Eq. eq:alpha), f_p,num of Eq. (eq:fnum) halved (the printed cases are the
  two-dimple barrier).  ``fit="literal"`` (default) keeps the printed breakpoints,
  where the fit jumps by < 0.21 %; ``fit="continuous"`` moves them to the branch
  crossings.  Both are clamped to 0 from the zero x0 = 0.99513 of the last branch on.
* ``"app"``: f_nu = 1, alpha = 3/2, f_p,app of Eq. (eq:fapp), 0 for p >= p_c.
* ``"pogorelov"``: f_nu = a(nu), alpha = 3/2, f_p = x^-3 (Eq. FbarrTh).

All formulas come from :mod:`generated.barrier`; this module validates, dispatches
and vectorises.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np

from generated import barrier as gb
from shellbuckle.params import FIT_MODELS as MODELS  # noqa: E402

FITS = ("literal", "continuous")
THREE_HALVES = 1.5
POG_MAX_P_RATIO, FIT_NU_MIN, FIT_NU_MAX = gb.validity_bounds()


def _f_p(model: str, fit: str) -> Callable[[float], float]:
    if model == "num":
        return gb.f_p_num if fit == "literal" else gb.f_p_num_continuous
    return gb.f_p_app if model == "app" else gb.f_p_pogorelov


def _f_nu(model: str, nu: float) -> float:
    if model == "num":
        return gb.f_nu(nu)
    return 1.0 if model == "app" else gb.pogorelov_a(nu, gb.c_pog_paper())


def check_nu(nu: float, model: str) -> float:
    """ValueError outside -1 < nu < 1; a warning where a fit is used outside 0.05 <= nu <= 0.5."""
    nu = float(nu)
    if not -1.0 < nu < 1.0:
        raise ValueError(f"nu = {nu!r} outside the allowed range -1 < nu < 1")
    if model in ("num", "app") and not FIT_NU_MIN <= nu <= FIT_NU_MAX:
        warnings.warn(f"nu = {nu!r}: the {model!r} barrier fit is for nu <= {FIT_NU_MAX} and nu >= {FIT_NU_MIN} "
                      "(extrapolating)", stacklevel=3)  # (scenes recognise "barrier fit is for nu")
    return nu


def check_model(model: str, fit: str = "literal") -> None:
    if model not in MODELS:
        raise ValueError(f"model = {model!r} not one of {MODELS}")
    if fit not in FITS:
        raise ValueError(f"fit = {fit!r} not one of {FITS}")


def check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    ok = value >= 0.0 if allow_zero else value > 0.0
    if not ok or math.isnan(value):
        rng = "[0, inf)" if allow_zero else "(0, inf)"
        raise ValueError(f"{name} = {value!r} outside the allowed range {rng}")
    return value


def resolve_exponent(model: str, exponent: float | None) -> float:
    """The gamma exponent alpha: 1.52 (the fit, Eq. eq:alpha) or 3/2; app/pogorelov only 3/2."""
    allowed = (gb.alpha_fit(), THREE_HALVES) if model == "num" else (THREE_HALVES,)
    if exponent is None:
        return allowed[0]
    if float(exponent) not in allowed:
        raise ValueError(f"exponent = {exponent!r} not allowed for model {model!r}; allowed: {allowed}")
    return float(exponent)


def scaling_function(p_ratio: float, model: str = "num", fit: str = "literal") -> float:
    """f_p(p/p_c) of the model (single dimple, >= 0; +inf at p = 0)."""
    check_model(model, fit)
    x = check_positive("p_ratio", p_ratio, allow_zero=True)
    if x == 0.0:
        return math.inf
    return max(0.0, _f_p(model, fit)(x))


def _vectorize(fn):
    def wrapper(p_ratio, *args, **kw):
        if np.ndim(p_ratio) == 0:
            return fn(float(p_ratio), *args, **kw)
        flat = [fn(float(v), *args, **kw) for v in np.ravel(p_ratio)]
        return np.reshape(np.array(flat, dtype=float), np.shape(p_ratio))

    wrapper.__doc__, wrapper.__name__ = fn.__doc__, fn.__name__
    return wrapper


@_vectorize
def barrier(p_ratio, gamma, nu, model="num", exponent=None, dimples=1, fit="literal"):
    """F_B/(Y R0^2) at p/p_c = p_ratio, Eq. (eq:FBarrnum) / (eq:fapp) / (FbarrTh).

    exponent: alpha, default 1.52 for "num" (Eq. eq:alpha) and 3/2 otherwise; "num"
    also accepts 3/2.  dimples: number of independent dimples (2 reproduces the
    printed 2 F_B,num).  Accepts an array of p_ratio.
    """
    check_model(model, fit)
    gamma = check_positive("gamma", gamma)
    nu = check_nu(nu, model)
    alpha = resolve_exponent(model, exponent)
    if int(dimples) != dimples or dimples < 1:
        raise ValueError(f"dimples = {dimples!r} outside the allowed range 1, 2, ...")
    fp = scaling_function(p_ratio, model, fit)
    return dimples * gb.barrier_scaling(_f_nu(model, nu), fp, gamma, alpha)


@_vectorize
def barrier_over_kT(p_ratio, tbar, nu, model="num", exponent=THREE_HALVES, gamma=None, dimples=1, fit="literal"):
    """F_B/kT = f_nu f_p gamma^(3/2 - alpha)/Tbar with Tbar = kT sqrt(gamma)/kappa (Eq. bcT2).

    With exponent = 3/2 (default, as in Eq. bcT2) gamma drops out; exponent = 1.52
    (the fit of Eq. eq:alpha, "num" only) keeps the residual gamma^(-0.02) and needs gamma.
    """
    check_model(model, fit)
    tbar = check_positive("tbar", tbar)
    nu = check_nu(nu, model)
    alpha = resolve_exponent(model, exponent)
    if alpha != THREE_HALVES and gamma is None:
        raise ValueError(f"gamma = None: exponent = {alpha} leaves a residual gamma^{THREE_HALVES - alpha:+.2f}")
    g = 1.0 if gamma is None else check_positive("gamma", gamma)
    fp = scaling_function(p_ratio, model, fit)
    return dimples * gb.barrier_over_kT(_f_nu(model, nu), fp, g, tbar, alpha)


def kramers_time_ratio(p_ratio, tbar, nu, **kw):
    """t_B/tau = exp(F_B/kT) (Kramers, Sec. III.C); +inf on overflow."""
    with np.errstate(over="ignore"):
        return np.exp(barrier_over_kT(p_ratio, tbar, nu, **kw))
