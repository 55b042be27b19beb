"""Physical symbols, their dimensions and the dimensional analysis of the model declarations (derive/model.py).

Every symbol's (energy, length) exponents; ``dimension_of`` of a monomial-like expression; the small text helpers
of the declaration checks (closest names, finite numbers, a factor of a missing dimension).
"""

from __future__ import annotations

import sympy as sp

# Physical symbols (all positive except the pressure, which may be tensile).
kappa, Y, R0, kT, Lam = sp.symbols("kappa Y R0 kT Lambda", positive=True)
p = sp.Symbol("p", real=True)
zeta_f = sp.Symbol("zeta_f", real=True)
k_sub = sp.Symbol("k_sub", nonnegative=True)  # substrate (Winkler) stiffness, a model change

# Dimensions: (energy, length) exponents of each symbol.
DIMENSIONS = {
    kappa: (1, 0),
    Y: (1, -2),
    R0: (0, 1),
    kT: (1, 0),
    Lam: (0, -1),
    p: (1, -3),
    k_sub: (1, -4),
}

# Reference scales of the dimensionless variables (the paper's: Eqs. eq:pcb, eq:lel).
GAMMA = Y * R0**2 / kappa
Q_EL = (Y / (kappa * R0**2)) ** sp.Rational(1, 4)
P_C0 = 4 * sp.sqrt(kappa * Y) / R0**2


def _close(word, options) -> str:
    """' (did you mean 'x'?)' for the closest of ``options`` to ``word``, else ''."""
    import difflib

    options = [str(o) for o in options]
    low = {o.lower(): o for o in options}
    hit = difflib.get_close_matches(str(word).lower(), list(low), n=1, cutoff=0.6)
    return f" (did you mean {low[hit[0]]!r}?)" if hit else ""


def _is_number(v) -> bool:
    import math

    if isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _factor_text(de: int, dl: int) -> str:
    """An example factor of dimension (E, L) = (de, dl) in kappa [E] and R0 [L]."""
    parts = ([f"kappa**{de}" if de != 1 else "kappa"] if de else []) + ([f"R0**{dl}" if dl != 1 else "R0"] if dl else [])
    return "*".join(parts) or "1"


def dimension_of(expr, dims=DIMENSIONS):
    """(energy, length) exponents of a monomial-like expression (symbols outside ``dims`` are
    dimensionless), or None if it is not homogeneous.  Integers where they are, else Rationals
    (sqrt(kappa) is (1/2, 0))."""
    E, L = sp.symbols("E_dim L_dim", positive=True)
    expr = sp.sympify(expr)
    scale = {s: s * E**a * L**b for s, (a, b) in dims.items()}
    ratio = sp.powsimp(sp.expand_power_base(sp.cancel(expr.subs(scale, simultaneous=True) / expr),
                                            force=True), force=True)
    if ratio.free_symbols - {E, L}:
        return None
    ea = sp.simplify(sp.diff(sp.log(ratio), E) * E)
    la = sp.simplify(sp.diff(sp.log(ratio), L) * L)
    if not (ea.is_number and la.is_number and ea.is_rational and la.is_rational):
        return None
    return tuple(int(v) if v.is_integer else sp.Rational(v) for v in (ea, la))
