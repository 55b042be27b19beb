"""Measurement files of `shellbuckle infer`: CSV with a header of conditions, columns with units, checked input.

Format (both commands)::

    # kT = 4.28e-21 J            conditions: "# key = value [unit]" lines before the column header
    # R0 = 3.9 um
    l,u2 [nm^2],u2_err [nm^2]    the column header: names, each with an optional unit in brackets
    3,1520.0,30.1
    ...

Units: either every dimensional quantity carries a unit (pint, the `units` extra; values are converted to SI)
or none does (reduced units: any consistent system, e.g. the sampler's lengths R0 and energies Y R0^2, and the
estimates come back in it).  A file that mixes the two, a unit of the wrong dimension, a missing column, a
non-positive variance or error, a non-finite value or too few points is refused as an InputError naming it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from shellbuckle.errors import InputError

K_B = 1.380649e-23  # J/K (exact, SI 2019)

# quantity -> (pint dimensionality, SI unit)
DIMENSIONS = {
    "length": ("[length]", "m"),
    "area": ("[length] ** 2", "m**2"),
    "inverse_length": ("1 / [length]", "1/m"),
    "energy": ("[energy]", "J"),
    "temperature": ("[temperature]", "K"),
    "pressure": ("[pressure]", "Pa"),
    "tension": ("[force] / [length]", "N/m"),
    "dimensionless": ("", ""),
}
_UREG = None
_HEADER = re.compile(r"^#\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.+?)\s*$")
_COLUMN = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[(.*)\])?\s*$")


def _ureg():
    try:
        import pint
    except ImportError:
        raise InputError("values with units need pint: pip install 'shellbuckle[units]' (or give every value "
                         "without units, in one consistent system)") from None
    global _UREG
    if _UREG is None:
        _UREG = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    return _UREG


def convert(value: float, unit: str | None, kind: str, where: str) -> float:
    """value [unit] in SI units of ``kind`` (DIMENSIONS); unit None: returned unchanged (reduced units)."""
    if unit is None or unit == "":
        return float(value)
    dim, si = DIMENSIONS[kind]
    ureg = _ureg()
    from pint.errors import PintError

    try:
        q = ureg.Quantity(float(value), unit)
    except (PintError, ValueError, TypeError, AttributeError, SyntaxError, AssertionError, KeyError) as exc:
        raise InputError(f"{where}: unit {unit!r} is not a unit pint knows ({exc})") from None
    want = ureg.get_dimensionality(dim) if dim else ureg.dimensionless.dimensionality
    if q.dimensionality != want:
        raise InputError(f"{where}: unit {unit!r} has the dimension {q.dimensionality}, expected "
                         f"{dim or 'dimensionless'} (e.g. {si or 'no unit'})")
    return float(q.to(si).magnitude) if si else float(q.to("dimensionless").magnitude)


def _split_value(text: str, where: str):
    """'3.9 um' -> (3.9, 'um'); '0.5' -> (0.5, None)."""
    parts = text.strip().split(None, 1)
    try:
        v = float(parts[0])
    except (ValueError, IndexError):
        raise InputError(f"{where} = {text!r}: must be a number with an optional unit, e.g. '3.9 um'") from None
    if not math.isfinite(v):
        raise InputError(f"{where} = {text!r}: must be finite")
    return v, (parts[1].strip() if len(parts) > 1 else None)


@dataclass
class Table:
    """A parsed measurement file: header conditions (value, unit), columns (unit, values), the source."""

    header: dict = field(default_factory=dict)
    columns: dict = field(default_factory=dict)
    source: str = ""

    def value(self, key: str):
        """(number, unit or None) of header entry ``key``; InputError naming the line if it is not a number."""
        text, where = self.header[key]
        return _split_value(text, where)

    def units_given(self, keys) -> set:
        """Which of ``keys`` (header entries and columns) carry units."""
        out = {k for k in keys if k in self.header and self.value(k)[1]}
        return out | {k for k, (u, _) in self.columns.items() if u and k in keys}


def read_table(path) -> Table:
    """Parse a measurement CSV (module docstring); InputError for an unreadable or malformed file."""
    from shellbuckle import errors

    with errors.naming(str(path), "FILE"), open(path) as fh:
        lines = fh.read().splitlines()
    t = Table(source=str(path))
    names, rows = None, []
    for n, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            m = _HEADER.match(line)
            if m and names is None:  # parsed when read (value [unit]): other "# key = text" lines are comments
                t.header[m.group(1)] = (m.group(2), f"{path}:{n}: {m.group(1)}")
            continue
        cells = [c.strip() for c in line.split(",")]
        if names is None:
            parsed = [_COLUMN.match(c) for c in cells]
            if not all(parsed):
                raise InputError(f"{path}:{n}: column header {line!r}: each column is a name with an optional "
                                 "[unit], e.g. 'u2 [nm^2]'")
            names = [(m.group(1), (m.group(2) or "").strip() or None) for m in parsed]
            continue
        if len(cells) != len(names):
            raise InputError(f"{path}:{n}: {len(cells)} values for {len(names)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise InputError(f"{path}:{n}: {line!r}: every value must be a number") from None
    if names is None:
        raise InputError(f"{path}: no column header (a line of column names) found")
    arr = np.array(rows, float).reshape(len(rows), len(names))
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{path}: a value is not finite (nan or inf)")
    for j, (name, unit) in enumerate(names):
        t.columns[name] = (unit, arr[:, j])
    return t


def one_system(t: Table, dimensional: list) -> bool:
    """True if the file gives its dimensional quantities with units (SI), False if none has one (reduced units);
    InputError if it mixes the two (a bare number would be read in an unknown system)."""
    given = t.units_given(dimensional)
    present = [k for k in dimensional if k in t.header or k in t.columns]
    with_units = [k for k in present if k in given]
    if with_units and len(with_units) != len(present):
        bare = [k for k in present if k not in given]
        raise InputError(f"{t.source}: units that do not fit: {', '.join(with_units)} carry units but "
                         f"{', '.join(bare)} do not; give every dimensional value a unit, or none (reduced units)")
    return bool(with_units)


def require(t: Table, *alternatives: str, what: str) -> str:
    """The first of the column names present; InputError naming the column(s) otherwise."""
    for a in alternatives:
        if a in t.columns:
            return a
    raise InputError(f"{t.source}: missing column {' or '.join(repr(a) for a in alternatives)} ({what}); "
                     f"columns found: {', '.join(t.columns) or 'none'}")


def positive(name: str, v: np.ndarray, source: str, zero_ok: bool = False) -> np.ndarray:
    """InputError if any value of column ``name`` is negative (or zero unless zero_ok), naming the first row."""
    bad = np.nonzero(v < 0 if zero_ok else v <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{source}: column {name!r} row {i + 1} = {v[i]!r}: must be {'>= 0' if zero_ok else '> 0'}"
                         f" ({'a variance' if name.startswith('u2') else 'an error' if 'err' in name else 'a value'} "
                         "cannot be negative)")
    return v


def condition(t: Table, key: str, kind: str, given, default=None, required=True, si=False):
    """A condition from the function argument ``given`` (a number in the file's system, or a string with a unit),
    else the file's header, else default; converted to SI when the file uses units."""
    where = f"{t.source}: {key}"
    if given is not None:
        if isinstance(given, str):
            v, unit = _split_value(given, key)
        else:
            v, unit = float(given), None
    elif key in t.header:
        v, unit = t.value(key)
    elif default is not None or not required:
        return default
    else:
        raise InputError(f"{where}: not given (a header line '# {key} = VALUE [unit]' or the option --{key})")
    if si and unit is None and kind != "dimensionless":
        raise InputError(f"{where} = {v!r}: units that do not fit: the file gives units, so {key} needs one too")
    if not si and unit is not None and kind != "dimensionless":
        raise InputError(f"{where} = {v!r} {unit}: units that do not fit: the file's other values have no units")
    return convert(v, unit, kind, where)
