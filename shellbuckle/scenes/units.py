"""Quantities with units in scene files: the pint registry and ``quantity`` (a field's value in SI units).

pint is the optional extra ``units``; Python callers may pass plain numbers, read as SI."""

from __future__ import annotations

import math
import tokenize

from shellbuckle.scenes.checks import SceneError, _is_number

K_B = 1.380649e-23  # J/K, exact since the 2019 SI redefinition

# field -> (pint dimensionality, SI unit written out, example)
DIMENSIONS = {
    "E": ("[pressure]", "Pa", "0.1 GPa"),
    "h": ("[length]", "m", "1 nm"),
    "R0": ("[length]", "m", "10 um"),
    "kappa": ("[energy]", "J", "2e-19 J"),
    "Y": ("[force] / [length]", "N/m", "0.1 N/m"),
    "temperature": ("[temperature]", "K", "300 K"),
    "pressure": ("[pressure]", "Pa", "1 kPa"),
    "t_exp": ("[time]", "s", "1 s"),
    "tau": ("[time]", "s", "1 us"),
}

_UREG = None


def unit_registry():
    """The module's pint UnitRegistry, created on first use (pint: the extra ``units``)."""
    global _UREG
    if _UREG is None:
        try:
            import pint
        except ImportError:
            raise SceneError(
                "quantities with units need pint: pip install 'shellbuckle[units]' "
                "(or pass plain numbers in SI units)"
            ) from None
        _UREG = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return _UREG


# what pint's parser raises on malformed text, besides its own PintError (e.g. "1 ++" fails an assert)
_PARSE_ERRORS = (TypeError, ValueError, AttributeError, SyntaxError, tokenize.TokenError, AssertionError, IndexError,
                 KeyError)


def quantity(name: str, value, bare_numbers: str = "si") -> float:
    """``value`` of field ``name`` as a float in SI units (see DIMENSIONS).

    value: a string with units ("10 um"), a pint Quantity, or a plain number (SI)
    when bare_numbers == "si"; with bare_numbers == "error" a plain number is
    rejected (scene files must say their units).
    """
    dim, si, example = DIMENSIONS[name]
    if _is_number(value):
        if bare_numbers != "si":
            raise SceneError(f"{name} = {value!r} has no unit: write it with one, e.g. {name} = {example!r} ({dim})")
        v = float(value)
    else:
        if isinstance(value, str) and "," in value:  # pint reads "3,9 um" as 39 um and "0,3 Pa" as 0 Pa
            raise SceneError(f"{name} = {value!r}: a comma is not allowed in a quantity (not as a decimal point, "
                             f"not between thousands); write the decimal point as '.', e.g. {example!r}")
        ureg = unit_registry()
        from pint.errors import PintError

        try:
            q = ureg.Quantity(value) if isinstance(value, str) else value
            if not hasattr(q, "dimensionality"):
                raise TypeError
            if q.dimensionality != ureg.get_dimensionality(dim):
                raise SceneError(
                    f"{name} = {value!r} has the dimension {q.dimensionality}, expected {dim} (e.g. {example!r})"
                )
            v = float(q.to(si).magnitude)
        except SceneError:
            raise
        except _PARSE_ERRORS + (PintError,) as exc:
            raise SceneError(f"{name} = {value!r} is not a quantity in {dim} (e.g. {example!r}): {exc}") from None
    if not math.isfinite(v):
        raise SceneError(f"{name} = {value!r} must be finite")
    return v

