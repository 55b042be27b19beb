"""The scene's error types and the checks its fields go through (the one range table, params.RANGES)."""

from __future__ import annotations

import math

from shellbuckle import params
from shellbuckle.errors import InputError
from shellbuckle.params import RANGES


class SceneError(InputError):
    """A scene that cannot be computed: names the field, the value and what is allowed."""


class SceneWarning(UserWarning):
    """A scene outside the range where the models are meant to hold (computed anyway)."""


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check(name: str, value, where: str | None = None):
    """``value`` checked against the one range table (params.RANGES[name]); SceneError names ``where``."""
    try:
        return params.check(name, value, where or name)
    except InputError as exc:
        raise SceneError(str(exc)) from None


def _safe(fn) -> float:
    """fn() as a float; an overflow is +inf and a division by zero nan (refused by the checks that follow)."""
    try:
        return float(fn())
    except OverflowError:
        return math.inf
    except ZeroDivisionError:
        return math.nan


def _num(v: float) -> str:
    """A number in a message: never 'inf' or 'nan' as if it were one."""
    if math.isnan(v):
        return "undefined (0/0)"
    if math.isinf(v):
        return "+oo (beyond double precision)" if v > 0 else "-oo"
    return f"{v:.4g}"


def _pow10(e: float) -> str:
    """10**e for a message, also where it is beyond double precision."""
    if not math.isfinite(e):
        return _num(e)
    return f"{10.0 ** e:.4g}" if -300 < e < 300 else f"1e{e:+.0f}"


def _positive(name: str, v: float, unit: str = "") -> float:
    if v is None:
        raise SceneError(f"{name} is missing")
    if not (_is_number(v) and math.isfinite(v) and v > 0.0):
        shown = f"{v:.6g}" if _is_number(v) else repr(v)
        raise SceneError(f"{name} = {shown}{' ' + unit if unit else ''} outside the allowed range (0, inf)")
    return float(v)


def _check_nu(nu) -> float:
    if not _is_number(nu):
        raise SceneError(f"nu = {nu!r} must be a number in {RANGES['nu'].text()}")
    return float(_check("nu", float(nu)))


def _names(value, field_name: str, allowed: tuple) -> tuple:
    """A string or list of strings, each one of allowed; [] / false / "" mean none."""
    if value is False or value is None or value == "" or value == []:
        return ()
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(s, str) for s in items):
        raise SceneError(f"{field_name} = {value!r}: a name or a list of names from {', '.join(allowed)}")
    bad = [s for s in items if s not in allowed]
    if bad:
        raise SceneError(f"{field_name} = {value!r}: {', '.join(map(repr, bad))} not allowed; "
                         f"allowed: {', '.join(allowed)}")
    return tuple(dict.fromkeys(items))


def _dimensionless(name):
    def conv(v):
        if not _is_number(v):
            raise SceneError(f"{name} = {v!r} must be a plain number (dimensionless)")
        return float(v)

    return conv


def _values(name: str, v, conv) -> tuple:
    """One value, a list of values, or a range table {start, stop, num, log} (params.range_values)."""
    return params.range_values(name, v, conv=lambda _where, x: conv(x), error=SceneError, max_points=10_000)

