"""The sweep spec: its TOML/dict form validated into a SweepSpec (axes, accuracy, barrier model, model), its
grid of Points, and the sweep's error types (SpecError, SweepError, OutputMismatch)."""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field

from shellbuckle import errors, params
from shellbuckle.errors import InputError, ResourceError
from shellbuckle.params import ALL_CRITERIA, FIT_MODELS
from shellbuckle.rg.flow import Accuracy
from shellbuckle.sweep.rows import ACCURACY_FIELDS, cell

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib


AXES = ("criterion", "tbar", "gamma", "nu", "ln_time_ratio")
REQUIRED_AXES = ("criterion", "tbar", "gamma")
AXIS_DEFAULTS = {"nu": (1.0 / 3.0,), "ln_time_ratio": (1.0,)}
TOP_KEYS = ("title", "barrier_model", "axes", "accuracy", "model", "model_params", "kind")


class SpecError(InputError):
    """The sweep spec is invalid; the message names the key, the value and what is allowed."""


class SweepError(ResourceError):
    """The sweep cannot go on (a lock held by another sweep, dead workers, a dead cluster): exit 4."""


class OutputMismatch(SweepError):
    """--out does not fit this sweep (exists without --resume, other spec, other version): bad input, exit 2."""

    exit_code = errors.EXIT_INPUT
    kind = InputError.kind


MAX_GRID_POINTS = params.RANGES["grid_points"].hi


MAX_SPEC_DEPTH = 32  # tables and lists inside a sweep spec (a real one has 3: spec, axes, a list of values)


def _nesting_exceeds(obj, limit: int) -> bool:
    """True if dicts/lists/tuples inside obj nest deeper than limit (iterative: no recursion to overflow)."""
    stack = [(obj, 0)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, dict):
            children = v.values()
        elif isinstance(v, (list, tuple)):
            children = v
        else:
            continue
        if depth + 1 > limit:
            return True
        stack.extend((c, depth + 1) for c in children)
    return False


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _axis_values(name: str, value) -> tuple:
    where = f"axes.{name}"
    if name == "criterion":
        vals = [value] if isinstance(value, str) else value
        if not isinstance(vals, list) or not vals:
            raise SpecError(f"{where} = {value!r}: must be a criterion name or a non-empty list of them")
        for v in vals:
            if v not in ALL_CRITERIA:
                raise SpecError(f"{where}: {v!r} is not a criterion; allowed: {', '.join(ALL_CRITERIA)}")
        return tuple(vals)
    if isinstance(value, (dict, list)) or _is_number(value):
        return params.range_values(where, value, error=SpecError, max_points=MAX_GRID_POINTS)
    raise SpecError(f"{where} = {value!r}: must be a number, a list, or a table {{start, stop, num, log}}")


def _no_duplicates(name: str, vals: tuple) -> tuple:
    """The axis values, or SpecError naming the axis and the repeated value (a grid point computed twice
    would have one row for two points: the sweep could never finish)."""
    seen = []
    for i, v in enumerate(vals):
        for j, w in enumerate(seen):
            if v == w:  # also 0.0 and -0.0, 1 and 1.0: the same point
                raise SpecError(
                    f"axes.{name}: the value {v!r} appears twice (positions {j + 1} and {i + 1} of {len(vals)}); "
                    "give each value once (a range with num > 1 needs start != stop)"
                )
        seen.append(v)
    return vals


@dataclass(frozen=True)
class Point:
    """One grid point; ``point_id`` is a hash of everything that determines its result."""

    index: int
    point_id: str
    criterion: str
    tbar: float
    gamma: float
    nu: float
    ln_time_ratio: float


@dataclass
class SweepSpec:
    """A validated sweep: axes (each a tuple of values), accuracy and barrier model."""

    axes: dict
    accuracy: Accuracy = field(default_factory=Accuracy)
    barrier_model: str = "num"
    title: str = ""
    model: str | None = None  # a built-in model name or a generated model folder (shellbuckle.models)
    model_params: dict = field(default_factory=dict)  # resolved: every parameter of the model

    @classmethod
    def from_dict(cls, d: dict) -> SweepSpec:
        if _nesting_exceeds(d, MAX_SPEC_DEPTH):  # checked explicitly: a RecursionError depends on the stack
            raise SpecError(f"spec: a value is nested too deeply to be part of a sweep spec (more than "
                            f"{MAX_SPEC_DEPTH} levels of tables and lists; a spec has at most a few, docs/reference/sweeps.md)")
        try:
            return cls._from_dict(d)
        except RecursionError:  # a value nested thousands deep (its repr, its checks)
            raise SpecError("spec: a value is nested too deeply to be part of a sweep spec (tables and lists are at "
                            "most a few levels deep, docs/reference/sweeps.md)") from None

    @classmethod
    def _from_dict(cls, d: dict) -> SweepSpec:
        if not isinstance(d, dict):
            raise SpecError(f"spec = {d!r}: must be a table")
        if d.get("kind", "pc") != "pc":
            raise SpecError(f"kind = {d['kind']!r}: allowed: \"pc\" (critical pressures, the default) or "
                            "\"simulation\" (collapse ramps of the sampler, docs/reference/sweeps.md)")
        unknown = sorted(set(d) - set(TOP_KEYS))
        if unknown:
            raise SpecError(f"spec: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(TOP_KEYS)}")
        axes_in = d.get("axes")
        if not isinstance(axes_in, dict):
            raise SpecError(f"spec: the table [axes] is required (axes: {', '.join(AXES)})")
        unknown = sorted(set(axes_in) - set(AXES))
        if unknown:
            raise SpecError(f"axes: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(AXES)}")
        for k in REQUIRED_AXES:
            if k not in axes_in:
                raise SpecError(f"axes: missing axis {k!r} (required: {', '.join(REQUIRED_AXES)})")
        axes = {k: _no_duplicates(k, _axis_values(k, axes_in[k])) if k in axes_in else AXIS_DEFAULTS[k]
                for k in AXES}
        for k in AXES[1:]:  # every value against the one table of ranges, before any work
            for v in axes[k]:
                try:
                    params.check(k, v, f"axes.{k}")
                except InputError as exc:
                    raise SpecError(str(exc)) from None
        size = math.prod(len(v) for v in axes.values())
        if size > MAX_GRID_POINTS:
            raise SpecError(
                f"axes: the grid has {size:,} points ({' x '.join(str(len(axes[k])) for k in AXES)}), more than the "
                f"limit of {MAX_GRID_POINTS:,.0f}: split it into several sweeps"
            )
        accuracy = Accuracy.from_table(d.get("accuracy", {}), "accuracy", SpecError)
        bm = d.get("barrier_model", "num")
        if bm not in FIT_MODELS:  # the paper's fits and Pogorelov's form (params.FIT_MODELS)
            raise SpecError(f"barrier_model = {bm!r}: allowed: {', '.join(FIT_MODELS)}")
        title = d.get("title", "")
        if not isinstance(title, str):
            raise SpecError(f"title = {title!r}: must be a string")
        from shellbuckle.models import checked

        try:
            model, mparams = checked(d.get("model"), d.get("model_params", {}))
        except ValueError as exc:
            raise SpecError(str(exc)) from None
        return cls(axes=axes, accuracy=accuracy, barrier_model=bm, title=title, model=model, model_params=mparams)

    @classmethod
    def from_toml(cls, path, from_dict=None) -> SweepSpec:
        """The spec in the TOML file ``path``, validated by ``from_dict`` (default cls.from_dict; a simulation
        sweep's SimulationSpec.from_dict); every error names the file."""
        require_regular(path, "spec", must_exist=True)
        try:
            with open(path, "rb") as fh:
                d = tomllib.load(fh)
        except RecursionError:
            raise SpecError(f"{path}: nested too deeply to be a sweep spec (tables and lists are at most a few "
                            "levels deep, docs/reference/sweeps.md)") from None
        except tomllib.TOMLDecodeError as exc:
            raise SpecError(f"{path}: not valid TOML: {exc}") from None
        except UnicodeDecodeError as exc:
            raise SpecError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        try:
            return (from_dict or cls.from_dict)(d)
        except SpecError as exc:
            raise SpecError(f"{path}: {exc}") from None

    def accuracy_cells(self) -> list[str]:
        return [cell(getattr(self.accuracy, f)) for f in ACCURACY_FIELDS]

    def points(self) -> list[Point]:
        """The grid in a fixed order: criterion slowest, then tbar, gamma, nu, ln_time_ratio."""
        acc = ",".join(f"{f}={getattr(self.accuracy, f)!r}" for f in ACCURACY_FIELDS)
        # the paper's points keep their ids (journals written before models existed resume)
        model_key = "" if self.model is None else f"|{self.model}|{sorted(self.model_params.items())!r}"
        out = []
        a = self.axes
        i = 0
        for c in a["criterion"]:
            for t in a["tbar"]:
                for g in a["gamma"]:
                    for nu in a["nu"]:
                        for lt in a["ln_time_ratio"]:
                            key = f"{c}|{t!r}|{g!r}|{nu!r}|{lt!r}|{self.barrier_model}|{acc}" + model_key
                            pid = hashlib.sha256(key.encode()).hexdigest()[:16]
                            out.append(Point(i, pid, c, t, g, nu, lt))
                            i += 1
        return out


def require_regular(path, what: str, must_exist: bool = False) -> None:
    """``path`` is a regular file (or, unless must_exist, absent): a device, a FIFO or a socket
    (/dev/zero, /dev/full) would be read without end or written into the void."""
    import stat

    try:
        st = os.stat(path)
    except FileNotFoundError:
        if must_exist:
            raise
        return
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (a device, FIFO or socket)"
        raise SpecError(f"{what} {path}: is {kind}; give a regular file")


def load_spec(spec) -> SweepSpec:
    """A SweepSpec from a path to a TOML file, a dict (parsed TOML) or a SweepSpec."""
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, dict):
        return SweepSpec.from_dict(spec)
    return SweepSpec.from_toml(spec)
