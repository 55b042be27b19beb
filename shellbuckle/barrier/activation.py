"""Critical pressure from thermal activation alone, Eqs. (bcT1) and (bcT2).

p_c(T)/p_c is the smallest x = p/p_c with F_B(x)/kT = ln(t_exp/tau), i.e.

    f_p(x) = ln(t_exp/tau) Tbar gamma^(alpha - 3/2) / f_nu(nu)       (Eq. bcT2)

for the "num" and "app" models and x = (a(nu)/(ln(t/tau) Tbar))^(1/3) for the
Pogorelov model (Eq. bcT1).  f_p is decreasing on each branch of the fit; the
literal f_p,num jumps at its printed breakpoints, which is handled as follows:

* a downward jump (at 0.418 and 0.910) whose gap contains the target: the answer is
  the breakpoint itself, flagged ``"in_jump"`` (F_B/kT steps across ln(t/tau) there);
* the upward jump at 0.198 (f3 starts 0.019 above where f4 ends): a target in that gap
  is first reached on f4, just below 0.198; the set {F_B/kT <= ln(t/tau)} then has a
  gap, flagged ``"jump_ambiguous"``.

Root finding: Brent's method on the one branch that brackets the target (at most 200
iterations, x tolerance 1e-14).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from generated import barrier as gb
from shellbuckle.barrier.fits import (
    FIT_NU_MAX,
    FIT_NU_MIN,
    MODELS,
    POG_MAX_P_RATIO,
    THREE_HALVES,
    _f_nu,
    check_model,
    check_nu,
    check_positive,
    resolve_exponent,
)

MAXITER = 200
XTOL = 1e-14


@dataclass(frozen=True)
class ActivationResult:
    """p_c(T)/p_c from thermal activation, with the inputs and flags that qualify it."""

    pc_ratio: float
    model: str
    nu: float
    tbar: float
    ln_time_ratio: float
    gamma: float | None
    exponent: float
    fit: str
    target: float  # the value f_p(pc_ratio) has to take (Eq. bcT2)
    flags: tuple[str, ...] = field(default_factory=tuple)


def _num_pieces(fit: str):
    """[(lo, hi, branch index)] of f_p,num in increasing x, ending at its zero x0."""
    b = gb.f_p_num_breakpoints() if fit == "literal" else gb.f_p_num_continuous_breakpoints()
    edges = (0.0,) + tuple(b)
    return [(edges[i], edges[i + 1], i) for i in range(4)]


def _branch(i: int):
    return lambda x: gb.f_p_num_branches(x)[i]


def _root(f, a: float, b: float, xtol: float, maxiter: int) -> float:
    """Root of f on [a, b] (a sign change) by bisection, to xtol.

    Not scipy's brentq: importing scipy.optimize costs more than the whole activation
    computation (start-up of `shellbuckle pc --criterion activation`); ~50 halvings of
    a cheap scalar function take well under a millisecond."""
    fa, fb = f(a), f(b)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise ValueError(f"no sign change of f on [{a!r}, {b!r}]")
    for _ in range(maxiter):
        m = 0.5 * (a + b)
        if b - a <= xtol or m in (a, b):
            break
        fm = f(m)
        if fm == 0.0:
            return m
        if (fm > 0.0) == (fa > 0.0):
            a, fa = m, fm
        else:
            b, fb = m, fm
    return 0.5 * (a + b)


def _lower_bracket(g, target: float, hi: float) -> float:
    """A point in (0, hi) where g > target, halving from hi/2 (bounded: 1000 halvings)."""
    x = hi / 2.0
    for _ in range(1000):
        if g(x) > target:
            return x
        x /= 2.0
    raise ValueError(f"target f_p = {target!r} not reached above p/p_c = {x!r}")


def solve_piecewise_decreasing(pieces, target: float):
    """Smallest x with f(x) <= target for f decreasing on each piece; returns (x, flags).

    pieces: [(lo, hi, g)] in increasing x, g the branch on (lo, hi]; lo = 0 means
    g(0+) = +inf; f is taken as 0 at the last hi (the clamp at the zero of the fit).
    """
    for k, (lo, hi, g) in enumerate(pieces):
        last = k == len(pieces) - 1
        start = math.inf if lo == 0.0 else g(lo)
        end = 0.0 if last else g(hi)
        if start <= target:
            # not reached on the previous piece, which ended above target: a downward jump
            return lo, ["in_jump"]
        if end <= target:
            if g(hi) - target >= 0.0:  # only the clamp reaches the target (rounding at x0)
                return hi, []
            a = lo if lo > 0.0 else _lower_bracket(g, target, hi)
            x = _root(lambda t: g(t) - target, a, hi, XTOL, MAXITER)  # noqa: B023 - called at once, inside the loop
            flags = []
            if not last and pieces[k + 1][2](hi) > target:
                flags.append("jump_ambiguous")  # f rises above target again after the breakpoint hi
            return x, flags
    raise AssertionError("unreachable: the last piece ends at f = 0 <= target")


def activation_pc(tbar, nu, ln_time_ratio=1.0, model="num", gamma=None, exponent=THREE_HALVES, fit="literal"):
    """p_c(T)/p_c from F_B(p)/kT = ln(t_exp/tau) (Eq. bcT2; Eq. bcT1 for "pogorelov").

    tbar = kT sqrt(gamma)/kappa >= 0, ln_time_ratio = ln(t_exp/tau) >= 0 (default 1).
    exponent 3/2 (default, Eq. bcT2) or 1.52 ("num", needs gamma).  gamma, if given,
    also enables the Pogorelov validity check p_c(T) > p_cu.
    """
    check_model(model, fit)
    tbar = check_positive("tbar", tbar, allow_zero=True)
    L = check_positive("ln_time_ratio", ln_time_ratio, allow_zero=True)
    nu = check_nu(nu, model)
    alpha = resolve_exponent(model, exponent)
    if alpha != THREE_HALVES and gamma is None:
        raise ValueError(f"gamma = None: exponent = {alpha} leaves a residual gamma^{THREE_HALVES - alpha:+.2f}")
    g = None if gamma is None else check_positive("gamma", gamma)
    target = gb.activation_target(tbar, L, _f_nu(model, nu), 1.0 if g is None else g, alpha)
    flags: list[str] = []
    if model == "pogorelov":
        x = math.inf if tbar * L == 0.0 else gb.pc_ratio_pogorelov(tbar, L, nu, gb.c_pog_paper())
        if not x < POG_MAX_P_RATIO:
            flags.append("outside_validity")
        if g is not None and x <= gb.unbuckling_pressure_ratio(g, nu, gb.c_pog_paper()):
            flags.append("outside_validity")
            flags.append("below_unbuckling_pressure")
    elif model == "app":
        # f_p,app decreases from +inf at 0+ to 0 at x = 1
        x, _ = solve_piecewise_decreasing([(0.0, 1.0, gb.f_p_app)], target)
    else:
        pieces = [(lo, hi, _branch(i)) for lo, hi, i in _num_pieces(fit)]
        x, more = solve_piecewise_decreasing(pieces, target)
        flags += more
    if model != "pogorelov" and not FIT_NU_MIN <= nu <= FIT_NU_MAX:
        flags.append("outside_validity")  # the fits were simulated for 0.05 <= nu <= 0.5 (Sec. III.B)
    return ActivationResult(float(x), model, nu, tbar, L, g, alpha, fit, float(target), tuple(dict.fromkeys(flags)))


def activation_pc_record(tbar, gamma, nu, ln_time_ratio=1.0, model="num") -> dict:
    """JSON-ready record for `shellbuckle pc --criterion activation` (q* keys are None)."""
    return activation_record(activation_pc(tbar, nu, ln_time_ratio, model, gamma=gamma), gamma)


def activation_record(r: ActivationResult, gamma) -> dict:
    """The record of an activation result (api.pc_record adds its validity)."""
    rec = {
        "tbar": r.tbar,
        "gamma": gamma,
        "criterion": "activation",
        "pc_ratio": r.pc_ratio if math.isfinite(r.pc_ratio) else None,
        "q_star_over_q_el": None,
        "l_star_over_l_el": None,
        "l_star_over_R0": None,
        "boundary": None,
    }
    extra = {k: v for k, v in asdict(r).items() if k not in rec}
    extra["flags"] = list(r.flags)
    return {**rec, **extra}


__all__ = ["MODELS", "ActivationResult", "activation_pc", "activation_pc_record", "activation_record",
           "solve_piecewise_decreasing"]
