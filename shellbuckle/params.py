"""The one table of parameter ranges (and the names of criteria and barrier models).

``RANGES`` maps a parameter name (the Python API's keyword, e.g. ``tbar``, ``p_ratio``) to a
:class:`Range`.  The command line (``shellbuckle.cli.options.add_argument``), the Python API
(``check``), scene and sweep files (``range_values``, ``accuracy_from_table``) and the help text
(``Range.text``) all read this one table.  Another module extends it with ``register(Range(...))`` at
import time.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from shellbuckle.errors import InputError


@dataclass(frozen=True)
class Range:
    """The allowed values of one parameter: lo..hi (None: unbounded), open or closed ends, float or int."""

    name: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    doc: str = ""

    def text(self) -> str:
        """'(0, 1e+06]', 'integer in [1, 1024]', ..."""
        lo = "-oo" if self.lo is None else f"{self.lo:g}"  # not "inf": never printed as if a number
        hi = "+oo" if self.hi is None else f"{self.hi:g}"
        left = "(" if (self.lo_open or self.lo is None) else "["
        right = ")" if (self.hi_open or self.hi is None) else "]"
        s = f"{left}{lo}, {hi}{right}"
        return f"{s} (whole numbers)" if self.integer else s

    def contains(self, v) -> bool:
        if not isinstance(v, int) and not math.isfinite(v):  # exact integers (seeds) may exceed any float
            return False
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        return not (self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)))

    def check(self, value, where: str | None = None, shown: str | None = None):
        """The value as float (int if integer), or InputError naming the field, the value and the range."""
        where = where or self.name
        shown = _short(shown_value(value) if shown is None else shown)
        if isinstance(value, bool) or value is None:
            raise InputError(f"{where} = {shown}: must be a {'whole ' if self.integer else ''}number in {self.text()}")
        exact = self.integer and hasattr(value, "__index__")  # float() would round integers above 2**53 (seeds)
        try:
            v = value.__index__() if exact else float(value)
        except OverflowError:  # an integer beyond the largest float (1.8e308): outside any range
            raise InputError(f"{where} = {shown} is outside the allowed range {self.text()}") from None
        except (TypeError, ValueError):
            raise InputError(f"{where} = {shown} is not a number; allowed: {self.text()}") from None
        if self.integer and not exact:
            if not math.isfinite(v) or v != int(v):
                raise InputError(f"{where} = {shown} is not a whole number; allowed: {self.text()}")
            v = int(v)
        if not self.contains(v):
            extra = f" ({self.doc})" if self.doc else ""
            raise InputError(f"{where} = {shown} is outside the allowed range {self.text()}{extra}")
        return v

    def argtype(self, flag: str):
        """An argparse ``type=`` converter for the option ``flag`` (a message names flag, value, range)."""

        def conv(s):
            if not isinstance(s, str):  # argparse hands over a list for "--flag=--"
                raise argparse.ArgumentTypeError(f"{flag} needs a value; allowed: {self.text()}")
            try:
                v = int(s) if self.integer else float(s)
            except ValueError:
                try:
                    f = float(s)
                except ValueError:
                    f = None
                if self.integer and f is not None and math.isfinite(f) and f == int(f):
                    v = int(f)
                else:
                    raise argparse.ArgumentTypeError(
                        f"{flag} = {s!r} is not a {'whole ' if self.integer else ''}number; allowed: {self.text()}"
                    ) from None
            try:
                return self.check(v, flag, shown=s)
            except InputError as exc:
                raise argparse.ArgumentTypeError(str(exc)) from None

        conv.__name__ = self.name  # argparse names the type in some messages
        conv.range = self  # the command-line fuzz test finds every ranged option through this
        return conv


def shown_value(v) -> str:
    """repr(v) for a message, bounded in depth and length (a list nested 5000 deep has no repr)."""
    import reprlib

    r = reprlib.Repr()
    r.maxlevel, r.maxstring, r.maxother, r.maxlong = 4, 40, 40, 40
    return r.repr(v)


def _short(s: str, n: int = 40) -> str:
    """A value as shown in a message: at most n characters (a 400-digit integer is not repeated whole)."""
    s = str(s)
    return s if len(s) <= n else f"{s[:n - 12]}... ({len(s)} characters)"


GAMMA_MIN = math.pi**4  # l_el = pi R0 gamma^-1/4 < R0: shallow-shell theory applies

RANGES: dict[str, Range] = {}


def register(*ranges: Range) -> None:
    """Add parameters to the table (another module may call this at import time).

    A name registered twice must have the same range (one table, no two truths)."""
    for r in ranges:
        old = RANGES.get(r.name)
        if old is not None and old != r:
            raise ValueError(f"range of {r.name!r} registered twice, differently: {old} and {r}")
        RANGES[r.name] = r


register(
    # the shell and the conditions
    Range("tbar", 0.0, 1e6, doc="Tbar = kB T sqrt(gamma)/kappa"),
    Range("gamma", GAMMA_MIN, 1e16, lo_open=True, doc="Foeppl-von Karman number; > pi^4 for a shallow shell"),
    Range("nu", -1.0, 1.0, lo_open=True, hi_open=True, doc="Poisson ratio"),
    Range("ln_time_ratio", 0.0, 1e4, doc="ln(t_exp/tau)"),
    Range("p_ratio", -10.0, 10.0, doc="bare pressure p/p_c(0)"),
    Range("barrier_p_ratio", 0.0, 1.05, lo_open=True, hi_open=True,
          doc="p/p_c of the barrier: a barrier exists below the discrete shell's own buckling pressure, "
              "1.044 p_c at gamma = 1e3, 1.000 at gamma = 1e6 (docs/notes/axisym-barrier.md)"),
    Range("barrier_gamma", GAMMA_MIN, 1e10, lo_open=True,
          doc="gamma of the simulated barrier (~14 elements per elastic length: 1.4e4 at 1e10)"),
    Range("barrier_nodes", 50, 20_000, integer=True, doc="elements of the coarse barrier mesh"),
    Range("fit_p_ratio", 0.0, 10.0, lo_open=True,
          doc="p/p_c(0) of a barrier fit: at p = 0 there is no barrier to cross (F_B infinite); 0 above p_c"),
    # accuracy (shellbuckle.rg.flow.Accuracy reads these)
    # rtol, atol: the loosest values at which p_c stays within ~2e-7 of the default's (dr, kn, kappa at
    # Tbar = 0.005 ... 100); cutoff_factor: p_c - p_c(Lambda -> oo) ~ -0.115/cutoff_factor^2 (Tbar 1 ... 100),
    # 1.3e-4 at 30 (docs/reference/errors.md "Where the limits come from")
    Range("rtol", 1e-15, 1e-6, doc="DOP853 relative tolerance (looser: p_c off by > 1e-7)"),
    Range("atol", 1e-300, 1e-8, doc="DOP853 absolute tolerance (looser: p_c off by > 1e-7)"),
    Range("sign_rtol", 1e-15, 1e-1, doc="rtol of a sign-only flow or an error study (Accuracy.beyond_honoured)"),
    Range("sign_atol", 1e-300, 1.0, doc="atol of a sign-only flow or an error study (Accuracy.beyond_honoured)"),
    Range("dr_threshold", 1e-12, 0.5, doc="D_R/m at which the D_R criterion fires"),
    Range("cutoff_factor", 30.0, 1e6, doc="Lambda/max(q_el, q_th) (p_c off by ~0.115/factor^2: 1.3e-4 at 30)"),
    Range("p_tol", 1e-15, 1e-1, doc="absolute tolerance of p_c/p_c(0)"),
    Range("max_steps", 10, 100_000_000, integer=True, doc="steps of one flow"),
    Range("scan_points", 3, 100_000, integer=True, doc="coarse scan of the pressure"),
    Range("stall_ds", 1e-12, 1.0, doc="stall length in s = -ln q"),
    Range("window_width", 0.0, 1.0, doc="width of the window scan in p/p_c(0)"),
    Range("window_points", 0, 100_000, integer=True, doc="points of the window scan (0: off)"),
    Range("dr_limit_tol", 1e-12, 1e-1, doc="requested accuracy of the threshold -> 0 D_R limit"),
    Range("dr_limit_floor", 1e-12, 1e-2, doc="smallest min D_R/m used in the limit fit"),
    # stiff_rtol: at 1e-9 (Tbar = 0.005) the limit switched method and p_c moved by 2.2e-4 with an estimate of 1.7e-6
    Range("stiff_rtol", 1e-15, 1e-10, doc="relative tolerance of the stiff (Rodas4) flows (looser: p_c off by > 1e-4)"),
    Range("scan_rtol", 0.0, 0.1, doc="rtol of the sign-only flows (0: every flow at rtol)"),
    Range("scan_safety", 1.0, 1e12, doc="a loose margin is trusted where |margin| > scan_safety * scan_rtol"),
    # work sizes
    Range("points", 2, 100_000, integer=True, doc="Tbar values of a curve"),
    Range("processes", 1, 1024, integer=True, doc="worker processes"),
    Range("workers", 1, 1024, integer=True, doc="worker processes"),
    Range("chunk", 1, 1_000_000, integer=True, doc="points per task"),
    Range("grid_points", 1, 1_000_000, integer=True, doc="points of a sweep grid (the product of its axes)"),
)


def check(name: str, value, where: str | None = None):
    """Check ``value`` against the range of parameter ``name`` (InputError if outside)."""
    return RANGES[name].check(value, where)


def ranges_table() -> str:
    """The table as text (docs/reference/errors.md; `shellbuckle ranges`)."""
    w = max(len(n) for n in RANGES)
    return "\n".join(f"{n:<{w}s}  {r.text():<28s}  {r.doc}" for n, r in sorted(RANGES.items()))


# --------------------------------------------------------------------------- the UV cutoff
def cutoff_x(tbar: float, factor: float = 100.0) -> float:
    """Lambda/q_el = factor * max(1, q_th/q_el): far above both q_el and q_th, so that results do not depend on
    it (Accuracy.cutoff_factor is ``factor``; the validity contract flags a q* at this cutoff)."""
    from generated import classical

    return factor * max(1.0, classical.thermal_x(tbar))


# --------------------------------------------------------------------------- names defined once
# The criteria of a critical pressure (api.pc_record, `shellbuckle pc`, scenes, sweeps).
RG_CRITERIA = ("dr", "kn", "kappa")  # one-loop renormalization only (shellbuckle.rg.criteria)
COMBINED_CRITERIA = ("combined-dr", "combined-kn")  # barrier with renormalized parameters (barrier.combined)
ACTIVATION_CRITERIA = ("activation",) + COMBINED_CRITERIA  # F_B = ln(t/tau) kB T (barrier.activation)
SIMULATION_CRITERIA = ("simulation",)  # the thermal sampler (shellbuckle.simulate.scene.thermal_pc, minutes)
ALL_CRITERIA = RG_CRITERIA + ACTIVATION_CRITERIA + SIMULATION_CRITERIA
# The barrier models: the paper's fits and Pogorelov's closed form (barrier.fits), the axisymmetric
# simulation (barrier.axisym), the triangulated saddle (shell3d.saddle: scenes only, minutes).
FIT_MODELS = ("num", "app", "pogorelov")
BARRIER_MODELS = FIT_MODELS + ("simulate",)
SCENE_BARRIER_MODELS = BARRIER_MODELS + ("saddle",)


# --------------------------------------------------------------------------- the one spec parser of values
RANGE_KEYS = ("start", "stop", "num", "log")


def _number(where: str, v, error) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise error(f"{where} = {shown_value(v)}: must be a finite number")
    return float(v)


def range_values(where: str, value, conv=None, error=InputError, max_points: int | None = None) -> tuple:
    """The values of a scene or sweep entry: one value, a list of values, or a range table
    ``{start, stop, num, log}`` (num points, linear or geometric, the end points exact).

    conv(where, v) -> float converts one value (default: a finite plain number); error is the InputError
    subclass raised, naming ``where``.  Scenes and sweeps both read their values through this function."""
    conv = conv or (lambda w, v: _number(w, v, error))
    if isinstance(value, dict):
        unknown = sorted(set(value) - set(RANGE_KEYS))
        if unknown:
            raise error(f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(RANGE_KEYS)}")
        for k in ("start", "stop", "num"):
            if k not in value:
                raise error(f"{where}: missing key {k!r} (a range needs start, stop, num and optionally log)")
        start, stop = conv(f"{where}.start", value["start"]), conv(f"{where}.stop", value["stop"])
        num, log = value["num"], value.get("log", False)
        limit = max_points if max_points is not None else int(RANGES["grid_points"].hi)
        if not (isinstance(num, int) and not isinstance(num, bool) and 1 <= num):
            raise error(f"{where}.num = {shown_value(num)}: must be an integer >= 1")
        if num > limit:  # checked before anything is allocated
            raise error(f"{where}.num = {num!r}: at most {limit:g} points")
        if not isinstance(log, bool):
            raise error(f"{where}.log = {shown_value(log)}: must be true or false")
        if log and not (start > 0 and stop > 0):
            raise error(f"{where}: log = true needs start > 0 and stop > 0, got start = {value['start']!r}, "
                        f"stop = {value['stop']!r}")
        if num == 1:
            return (start,)
        if log:  # geometric spacing computed in plain floats, so that the grid is the same everywhere
            r = math.log(stop / start)
            vals = [start * math.exp(r * i / (num - 1)) for i in range(num)]
        else:
            vals = [start + (stop - start) * i / (num - 1) for i in range(num)]
        vals[0], vals[-1] = start, stop
        return tuple(float(v) for v in vals)
    if isinstance(value, list):
        if not value:
            raise error(f"{where} = []: needs at least one value")
        return tuple(conv(f"{where}[{i}]", v) for i, v in enumerate(value))
    return (conv(where, value),)
