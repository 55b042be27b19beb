"""Scenes: a physical shell, its conditions, the effects asked for, and what to compute.

    shellbuckle run                         (the built-in scenes: polymer capsule, red blood cell, bacterium)
    shellbuckle run my_scene.toml --json

A scene (docs/scenes.md) names

* a shell, by material (E, h, R0, nu), by moduli (kappa, Y, R0, nu) or
  dimensionless (gamma, nu) -- kappa = E h^3/(12(1-nu^2)), Y = E h (Sec. I),
  gamma = Y R0^2/kappa (Eq. eq:FvK);
* conditions: a temperature (or, dimensionless, Tbar = kB T sqrt(gamma)/kappa,
  Eq. eq:barT), pressures (in Pa or as p/p_c(0), p_c(0) = 4 sqrt(kappa Y)/R0^2,
  Eq. eq:pcb) and t_exp/tau (Sec. III.C, F_B = kB T ln(t_exp/tau));
* effects: renormalization (criterion dr | kn | kappa), thermal activation
  (barrier model num | app | pogorelov | simulate) and their combination
  (combined-dr | combined-kn, Eq. bcT3);
* outputs: pc, q_star, l_star, barrier, kramers_time, flow.

Only what a scene asks for is computed; the result reports what was computed and
what it cost (flows integrated, RHS evaluations, barrier evaluations, wall time).

One path: every critical pressure of a scene is the record of
:func:`shellbuckle.api.pc_record` (what `shellbuckle pc` prints and a sweep row holds),
every barrier the record of the builder `barrier` uses (:func:`shellbuckle.api.barrier`
for the fits and the axisymmetric simulation, ``shell3d.study.cli_record`` for the 3D
saddle), and their ``converged``/``flags``/``trusted`` come from shellbuckle.validity.
Flows and RHS evaluations are read off those records (``flows``, ``nfev``).
Inputs are checked through the one range table (shellbuckle.params.RANGES).

Quantities in TOML files carry units ("0.1 GPa", "1 nm", "10 um", "300 K",
"1 kPa"), parsed by pint (the optional extra ``units``).  Python callers may also
pass plain numbers, read as SI.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import types
import importlib.resources
import json
import math
import sys
import time
import tokenize
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from generated import classical as _cl
from shellbuckle import api, errors, params, validity
from shellbuckle.cli import boundary
from shellbuckle.cli import options
from shellbuckle.errors import InputError
from shellbuckle.params import RANGES
from shellbuckle.formats import json_safe
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.flow import Accuracy

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

K_B = 1.380649e-23  # J/K, exact since the 2019 SI redefinition
GAMMA_MIN = math.pi**4  # l_el = pi R0 gamma^(-1/4) < R0 (flow.check_inputs)


RG_CRITERIA = ("dr", "kn", "kappa")
BARRIER_MODELS = ("num", "app", "pogorelov", "simulate", "saddle")
SADDLE_MESHES = ("ico", "cube")  # effects.saddle_mesh (shellbuckle.shell3d.mesh)
from shellbuckle.barrier.fits import MODELS as FIT_MODELS  # noqa: E402  (the names, defined once)
COMBINED_CRITERIA = ("combined-dr", "combined-kn")
OUTPUTS = ("pc", "q_star", "l_star", "barrier", "kramers_time", "flow")
DEFAULT_OUTPUTS = ("pc", "q_star", "l_star")
EXPONENTS = (1.5, 1.52)
TBAR_MODES = ("bare", "renormalized")
FLOW_POINTS = 101  # points kept of a flow's trajectory in a result

TOP_KEYS = ("name", "description", "assumptions", "shell", "conditions", "effects", "outputs", "accuracy", "model",
            "model_params")
SHELL_KEYS = ("E", "h", "R0", "nu", "kappa", "Y", "gamma")
SHELL_FORMS = ("E, h, R0 [, nu]", "kappa, Y, R0 [, nu]", "gamma [, nu]")
CONDITION_KEYS = ("temperature", "tbar", "pressure", "p_ratio", "ln_time_ratio", "time_ratio", "t_exp", "tau")
EFFECT_KEYS = (
    "renormalization", "activation", "combination", "combination_barrier", "combination_tbar_mode",
    "barrier_exponent", "simulation", "saddle_vertices", "saddle_mesh",
)
SIMULATIONS = ("thermal",)  # shellbuckle.simulate.scene: simulated pressure ramps (minutes per scene)
from shellbuckle.params import RANGE_KEYS  # noqa: E402, F401
ACCURACY_FIELDS = tuple(f.name for f in dataclasses.fields(Accuracy))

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


class SceneError(InputError):
    """A scene that cannot be computed: names the field, the value and what is allowed."""


class SceneWarning(UserWarning):
    """A scene outside the range where the models are meant to hold (computed anyway)."""


# ----------------------------------------------------------------------------- units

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


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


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


# ----------------------------------------------------------------------------- checks


def _check(name: str, value, where: str | None = None):
    """``value`` checked against the one range table (params.RANGES[name]); SceneError names ``where``."""
    try:
        return RANGES[name].check(value, where or name)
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
        raise SceneError(f"{field_name} = {value!r}: {', '.join(map(repr, bad))} not allowed; allowed: {', '.join(allowed)}")
    return tuple(dict.fromkeys(items))


def _unknown(table: dict, valid: tuple, where: str) -> None:
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {table!r}: must be a table with keys from {', '.join(valid)}")
    unknown = sorted(set(table) - set(valid))
    if unknown:
        hint = ""
        if where != "scene" and set(unknown) & set(TOP_KEYS):
            hint = " (in TOML, top-level keys such as outputs must come before the first [table])"
        raise SceneError(f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(valid)}{hint}")


# ----------------------------------------------------------------------------- the scene


@dataclass(frozen=True)
class Shell:
    """A spherical shell: SI moduli (kappa in J, Y in N/m, R0 in m), or only gamma (dimensionless).

    Build with :meth:`from_material`, :meth:`from_moduli` or :meth:`dimensionless`.
    E (Pa) and h (m) are kept when the shell was given by material.
    """

    nu: float = 1.0 / 3.0
    kappa: float | None = None
    Y: float | None = None
    R0: float | None = None
    gamma_value: float | None = None
    E: float | None = None
    h: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "nu", _check_nu(self.nu))
        if self.E is not None or self.h is not None:
            _positive("E", self.E, "Pa")
            _positive("h", self.h, "m")
        if self.gamma_value is not None:
            if any(v is not None for v in (self.kappa, self.Y, self.R0)):
                raise SceneError("shell: give either gamma or kappa, Y, R0, not both")
            _positive("gamma", self.gamma_value)
        else:
            for name, v, unit in (("kappa", self.kappa, "J"), ("Y", self.Y, "N/m"), ("R0", self.R0, "m")):
                if v is None:
                    raise SceneError(f"shell: {name} is missing; a shell is given by one of: {'; '.join(SHELL_FORMS)}")
                _positive(name, v, unit)
        if self.h is not None and self.R0 is not None and self.h >= self.R0:
            raise SceneError(f"h = {self.h:.6g} m outside the allowed range (0, R0 = {self.R0:.6g} m): a thin shell")
        if not self.physical:
            _check("gamma", self.gamma_value)
            return
        self._check_derived()

    def _check_derived(self):
        """gamma = Y R0^2/kappa in the table's range (naming what each modulus may be, the others as given);
        p_c(0) and l_el representable (no 0 or inf: they divide the scene's pressures and lengths)."""
        k, Y, R0 = self.kappa, self.Y, self.R0
        g = _safe(lambda: _cl.foppl_von_karman(Y, R0, k))
        r = RANGES["gamma"]
        if not r.contains(g):
            lk, lY, lR = math.log10(k), math.log10(Y), math.log10(R0)
            lo, hi = math.log10(r.lo), math.log10(r.hi)
            src = f" (from E = {self.E:.4g} Pa, h = {self.h:.4g} m)" if self.E is not None else ""
            raise SceneError(
                f"shell: gamma = Y R0^2/kappa = {_num(g)} (kappa = {k:.4g} J, Y = {Y:.4g} N/m, R0 = {R0:.4g} m"
                f"{src}) is outside the allowed range {r.text()} of gamma; with the other two as given, "
                f"kappa must lie in [{_pow10(lY + 2 * lR - hi)}, {_pow10(lY + 2 * lR - lo)}) J, "
                f"Y in ({_pow10(lo + lk - 2 * lR)}, {_pow10(hi + lk - 2 * lR)}] N/m, "
                f"R0 in ({_pow10((lo + lk - lY) / 2)}, {_pow10((hi + lk - lY) / 2)}] m"
            )
        for what, formula, unit, fn in (
            ("p_c(0)", "4 sqrt(kappa Y)/R0^2", "Pa", lambda: _cl.classical_pc(k, Y, R0)),
            ("l_el", "pi R0 gamma^(-1/4)", "m", lambda: _cl.elastic_length(k, Y, R0)),
        ):
            v = _safe(fn)
            if not (math.isfinite(v) and v > 0.0):
                raise SceneError(
                    f"shell: {what} = {formula} = {_num(v)} {unit} (kappa = {k:.4g} J, Y = {Y:.4g} N/m, "
                    f"R0 = {R0:.4g} m): outside (0, +oo) in double precision; give moduli of a less extreme size"
                )

    @classmethod
    def from_material(cls, E: float, h: float, R0: float, nu: float = 1.0 / 3.0) -> Shell:
        """Isotropic material of Young's modulus E (Pa) and thickness h (m): kappa = E h^3/(12(1-nu^2)), Y = E h."""
        nu = _check_nu(nu)
        E, h = _positive("E", E, "Pa"), _positive("h", h, "m")
        kappa = _safe(lambda: _cl.kappa_from_material(E, h, nu))
        Y = _safe(lambda: _cl.Y_from_material(E, h))
        for name, v, formula, unit in (("kappa", kappa, "E h^3/(12(1-nu^2))", "J"), ("Y", Y, "E h", "N/m")):
            if not (math.isfinite(v) and v > 0.0):
                raise SceneError(f"shell: E = {E:.4g} Pa, h = {h:.4g} m give {name} = {formula} = {_num(v)} {unit}, "
                                 "outside (0, +oo) in double precision")
        return cls(nu=nu, kappa=kappa, Y=Y, R0=R0, E=E, h=h)

    @classmethod
    def from_moduli(cls, kappa: float, Y: float, R0: float, nu: float = 1.0 / 3.0) -> Shell:
        """Bending rigidity kappa (J), 2D Young's modulus Y (N/m), radius R0 (m)."""
        return cls(nu=nu, kappa=kappa, Y=Y, R0=R0)

    @classmethod
    def dimensionless(cls, gamma: float, nu: float = 1.0 / 3.0) -> Shell:
        """Only the Foeppl-von Karman number gamma (and nu): no pressures in Pa, lengths in m."""
        return cls(nu=nu, gamma_value=gamma)

    @property
    def physical(self) -> bool:
        return self.gamma_value is None

    @property
    def gamma(self) -> float:
        """Foeppl-von Karman number Y R0^2/kappa (Eq. eq:FvK)."""
        return self.gamma_value if self.gamma_value is not None else _cl.foppl_von_karman(self.Y, self.R0, self.kappa)

    @property
    def pc0(self) -> float | None:
        """Classical buckling pressure 4 sqrt(kappa Y)/R0^2 in Pa (Eq. eq:pcb)."""
        return _cl.classical_pc(self.kappa, self.Y, self.R0) if self.physical else None

    @property
    def l_el(self) -> float | None:
        """Elastic length pi R0 gamma^(-1/4) in m (Eq. eq:lel)."""
        return _cl.elastic_length(self.kappa, self.Y, self.R0) if self.physical else None

    def tbar(self, temperature: float) -> float:
        """Tbar = kB T sqrt(gamma)/kappa (Eq. eq:barT) at temperature in K."""
        return _cl.tbar_of(K_B * temperature, self.Y, self.R0, self.kappa)

    def tbar_scaling(self, temperature: float) -> float | None:
        """kB T R0/(E h^4): the scaling form of Tbar (the Conclusions' "Tbar ~ 400"); material shells only."""
        if self.E is None:
            return None
        return K_B * temperature * self.R0 / (self.E * self.h**4)


@dataclass(frozen=True)
class Conditions:
    """Temperature (K) or Tbar, pressures (Pa) or p/p_c(0), ln(t_exp/tau), tau (s, optional)."""

    temperature: float | None = None
    tbar: float | None = None
    pressures: tuple = ()
    p_ratios: tuple = ()
    ln_time_ratio: float = 1.0
    tau: float | None = None

    def __post_init__(self):
        if (self.temperature is None) == (self.tbar is None):
            raise SceneError("conditions: give exactly one of temperature (physical shell) or tbar (dimensionless shell)")
        if self.temperature is not None:
            _positive("temperature", self.temperature, "K")
        if self.tbar is not None:
            _positive("tbar", self.tbar)
            _check("tbar", self.tbar)
        if self.pressures and self.p_ratios:
            raise SceneError("conditions: give pressure or p_ratio, not both")
        for name, vals in (("pressure", self.pressures), ("p_ratio", self.p_ratios)):
            for v in vals:
                if not (_is_number(v) and math.isfinite(v)):
                    raise SceneError(f"{name} = {v!r} must be a finite number")
        L = self.ln_time_ratio
        if not _is_number(L):
            raise SceneError(f"ln_time_ratio = {L!r} must be a number in {RANGES['ln_time_ratio'].text()}")
        _check("ln_time_ratio", L)
        if self.tau is not None:
            _positive("tau", self.tau, "s")


@dataclass(frozen=True)
class Effects:
    """Which physics: RG criteria, barrier models of activation, combined criteria (and their options)."""

    renormalization: tuple = ()
    activation: tuple = ()
    combination: tuple = ()
    combination_barrier: str = "num"
    combination_tbar_mode: str = "bare"
    barrier_exponent: float = 1.5
    simulation: tuple = ()
    saddle_vertices: int | None = None  # mesh of activation "saddle" (about; ico 10 n^2 + 2, cube 12 n^2 + 2);
    # None: the smallest resolved mesh at the scene's gamma (shell3d.study.min_resolved_vertices)
    saddle_mesh: str = "ico"

    def __post_init__(self):
        if self.saddle_mesh not in SADDLE_MESHES:
            raise SceneError(f"effects.saddle_mesh = {self.saddle_mesh!r}: allowed: {', '.join(SADDLE_MESHES)}")
        from shellbuckle.shell3d import ranges as _ranges3d  # noqa: F401  (registers the shape_* ranges)

        sv = RANGES["shape_vertices"]
        if self.saddle_vertices is not None and not (
                isinstance(self.saddle_vertices, int) and not isinstance(self.saddle_vertices, bool)
                and sv.contains(self.saddle_vertices)):
            raise SceneError(f"effects.saddle_vertices = {self.saddle_vertices!r} outside the allowed range {sv.text()}")
        object.__setattr__(self, "simulation", _names(self.simulation, "effects.simulation", SIMULATIONS))
        object.__setattr__(self, "renormalization", _names(self.renormalization, "effects.renormalization", RG_CRITERIA))
        object.__setattr__(self, "activation", _names(self.activation, "effects.activation", BARRIER_MODELS))
        object.__setattr__(self, "combination", _names(self.combination, "effects.combination", COMBINED_CRITERIA))
        if self.combination_barrier not in FIT_MODELS:
            raise SceneError(
                f"effects.combination_barrier = {self.combination_barrier!r}: allowed: {', '.join(FIT_MODELS)}"
            )
        if self.combination_tbar_mode not in TBAR_MODES:
            raise SceneError(
                f"effects.combination_tbar_mode = {self.combination_tbar_mode!r}: allowed: {', '.join(TBAR_MODES)}"
            )
        if not (_is_number(self.barrier_exponent) and float(self.barrier_exponent) in EXPONENTS):
            raise SceneError(
                f"effects.barrier_exponent = {self.barrier_exponent!r}: allowed: 1.5 (Eq. bcT2) or 1.52 (Eq. eq:alpha, "
                "model num only)"
            )

    @property
    def any(self) -> bool:
        return bool(self.renormalization or self.activation or self.combination or self.simulation)

    def exponent(self, model: str) -> float:
        """alpha for a fit model: 1.52 applies to "num" only, the others use 3/2."""
        return float(self.barrier_exponent) if model == "num" else 1.5


@dataclass(frozen=True)
class Scene:
    """A shell under conditions, the effects to include and the outputs to compute (docs/scenes.md)."""

    name: str
    shell: Shell
    conditions: Conditions
    effects: Effects
    outputs: tuple = DEFAULT_OUTPUTS
    accuracy: Accuracy = field(default_factory=Accuracy)
    description: str = ""
    assumptions: tuple = ()
    source: str | None = None
    model: str | None = None  # built-in model name or generated model folder (docs/models.md); None: paper
    model_params: dict = field(default_factory=dict)

    def trajectory(self, p_ratio: float):
        """The renormalized flow of this scene at p/p_c(0) = p_ratio (scene_trajectory; drawn by the figures)."""
        return scene_trajectory(self, p_ratio)

    def kernels(self):
        """The model's bound kernels for the RG criteria (None: the paper's generated/rg_flow.py)."""
        if self.model is None and not self.model_params:
            return None
        from shellbuckle.models import load

        return load(self.model).kernels(self.model_params)

    def __post_init__(self):
        object.__setattr__(self, "outputs", _names(self.outputs, "outputs", OUTPUTS))
        s, c, e, o = self.shell, self.conditions, self.effects, self.outputs
        if not s.physical:
            if c.temperature is not None:
                raise SceneError("conditions.temperature needs a physical shell (kappa); with gamma only give tbar")
            if c.pressures:
                raise SceneError("conditions.pressure (Pa) needs a physical shell (p_c(0) in Pa); give p_ratio instead")
        elif c.tbar is not None:
            raise SceneError("conditions.tbar: a physical shell takes a temperature; Tbar follows from it")
        if c.temperature is not None:
            t = _safe(lambda: s.tbar(c.temperature))
            r = RANGES["tbar"]
            if not r.contains(t):
                t_max = _safe(lambda: r.hi * s.kappa / (K_B * math.sqrt(s.gamma)))
                raise SceneError(
                    f"conditions.temperature = {c.temperature:.6g} K gives Tbar = kB T sqrt(gamma)/kappa = {_num(t)}, "
                    f"outside the allowed range {r.text()} of tbar: for this shell the temperature must lie in "
                    f"(0, {_num(t_max)}] K"
                )
        pr = RANGES["p_ratio"]
        for i, x in enumerate(self.p_ratios):
            if not pr.contains(x):
                shown = (f"pressure = {c.pressures[i]:.6g} Pa (p/p_c(0) = {_num(x)}, p_c(0) = {s.pc0:.4g} Pa)"
                         if c.pressures else f"p_ratio = {_num(x)}")
                raise SceneError(f"conditions.{shown} is outside the allowed range {pr.text()} of p/p_c(0)")
        if not o:
            raise SceneError(f"outputs = []: ask for at least one of {', '.join(OUTPUTS)}")
        if self.wants_pc and not e.any:
            raise SceneError(
                "effects: none asked for, so there is no critical pressure to compute; set effects.renormalization "
                f"({'|'.join(RG_CRITERIA)}), effects.activation ({'|'.join(BARRIER_MODELS)}) or effects.combination "
                f"({'|'.join(COMBINED_CRITERIA)})"
            )
        wants_barrier = "barrier" in o or "kramers_time" in o
        if wants_barrier and not e.activation:
            raise SceneError(
                f"outputs = {list(o)!r} asks for a barrier but effects.activation names no barrier model "
                f"({', '.join(BARRIER_MODELS)})"
            )
        if (wants_barrier or "flow" in o) and not self.p_ratios:
            raise SceneError(
                f"outputs = {list(o)!r} asks for barrier/kramers_time/flow at a pressure: give conditions.pressure "
                "(Pa) or conditions.p_ratio"
            )
        if wants_barrier:
            for x in self.p_ratios:
                if not x > 0.0:  # at p = 0 there is no barrier to cross (F_B infinite)
                    raise SceneError(f"p_ratio = {x!r}: a barrier needs p/p_c(0) in (0, +oo)")
                if "simulate" in e.activation and not RANGES["barrier_p_ratio"].contains(x):
                    raise SceneError(f"p_ratio = {x!r}: the simulated barrier needs p/p_c(0) in "
                                     f"{RANGES['barrier_p_ratio'].text()}")
        if "saddle" in e.activation:
            if s.nu > 0.5:
                raise SceneError(f"nu = {s.nu:.6g}: activation \"saddle\" (the 3D shell energy) takes nu in (-1, 0.5]")
            from shellbuckle.shell3d.study import MIN_EDGES_PER_ELASTIC_LENGTH, min_resolved_vertices

            n = min_resolved_vertices(self.gamma, e.saddle_mesh)  # an under-resolved F_B is wrong by ~x19
            sv = RANGES["shape_vertices"]
            if e.saddle_vertices is None and not sv.contains(n):
                raise SceneError(
                    f"activation \"saddle\" at gamma = {self.gamma:.4g} needs a {e.saddle_mesh} mesh of >= {n} "
                    f"vertices ({MIN_EDGES_PER_ELASTIC_LENGTH} edges per elastic length), outside the allowed range "
                    f"{sv.text()} of effects.saddle_vertices"
                )
            if e.saddle_vertices is not None and e.saddle_vertices < n:
                raise SceneError(
                    f"effects.saddle_vertices = {e.saddle_vertices} is under-resolved at gamma = {self.gamma:.4g} "
                    f"(the 3D saddle needs {MIN_EDGES_PER_ELASTIC_LENGTH} edges per elastic length gamma^(-1/4)): "
                    f"effects.saddle_vertices >= {n}, or leave it out (the default is the resolved count)"
                )
            if wants_barrier:
                for x in self.p_ratios:
                    if not RANGES["shape_p_ratio"].contains(x):
                        raise SceneError(f"p_ratio = {x!r}: the 3D saddle needs p/p_c(0) in "
                                         f"{RANGES['shape_p_ratio'].text()}")
        if e.barrier_exponent == 1.52 and "num" not in e.activation + (e.combination_barrier,):
            raise SceneError("effects.barrier_exponent = 1.52 applies to the num barrier only, which is not used")
        if not isinstance(self.accuracy, Accuracy):
            raise SceneError(f"accuracy = {self.accuracy!r} must be a shellbuckle.rg.flow.Accuracy")

    # derived ------------------------------------------------------------------
    @property
    def gamma(self) -> float:
        return self.shell.gamma

    @property
    def saddle_vertices(self) -> int:
        """Vertices of the 3D mesh of activation "saddle": as given, else the smallest resolved mesh."""
        if self.effects.saddle_vertices is not None:
            return self.effects.saddle_vertices
        from shellbuckle.shell3d.study import min_resolved_vertices

        return min_resolved_vertices(self.gamma, self.effects.saddle_mesh)

    @property
    def model_name(self) -> str:
        """The model's name ("paper" for the paper's own)."""
        if self.model is None:
            return "paper"
        from shellbuckle.models import load

        return load(self.model).name

    @property
    def paper_model(self) -> bool:
        """True for the paper's model: the components that know only the paper (barrier fits, the axisymmetric
        and 3D shell energies) then apply; for any other model their answers are flagged paper_component."""
        return self.model_name == "paper"

    @property
    def tbar(self) -> float:
        """Tbar = kB T sqrt(gamma)/kappa (Eq. eq:barT), or as given for a dimensionless scene."""
        c = self.conditions
        return c.tbar if c.tbar is not None else self.shell.tbar(c.temperature)

    @property
    def p_ratios(self) -> tuple:
        """Scene pressures as p/p_c(0)."""
        c = self.conditions
        if c.pressures:
            pc0 = self.shell.pc0
            return tuple(_safe(lambda p=p: p / pc0) for p in c.pressures)
        return tuple(float(x) for x in c.p_ratios)

    @property
    def wants_pc(self) -> bool:
        return any(k in self.outputs for k in ("pc", "q_star", "l_star"))

    def check(self) -> list[str]:
        """Warnings: the scene is computed, but outside where the models are meant to hold."""
        out = []
        g = self.gamma
        if g < api.GAMMA_PAPER_MIN:
            out.append(
                f"gamma = {g:.4g} < 1e3: outside the shallow-shell, universal regime (results depend on gamma, "
                "not on Tbar alone; l_el is not small against R0)"
            )
        fits = [m for m in self.effects.activation if m in ("num", "app")]
        if self.effects.combination:
            fits.append(self.effects.combination_barrier)
        fits = sorted({m for m in fits if m in ("num", "app")})
        if fits and self.shell.nu > 0.5:
            out.append(
                f"nu = {self.shell.nu:.6g}: the barrier fit ({', '.join(fits)}) is for nu <= 0.5 (extrapolating)"
            )
        if self.shell.nu < 0.05 and fits:
            out.append(f"nu = {self.shell.nu:.6g}: the barrier fit was made for 0.05 <= nu <= 0.5 (extrapolating)")
        return out

    # construction ----------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: dict, bare_numbers: str = "si", source: str | None = None, name: str = "") -> Scene:
        """A Scene from a parsed TOML table (keys: docs/scenes.md). bare_numbers="si" reads plain numbers as SI."""
        _unknown(d, TOP_KEYS, "scene")

        def q(key, v):
            return quantity(key, v, bare_numbers)

        sh = d.get("shell")
        if sh is None:
            raise SceneError(f"scene: the table [shell] is required ({'; '.join(SHELL_FORMS)})")
        _unknown(sh, SHELL_KEYS, "shell")
        given = set(sh) - {"nu"}
        nu = sh.get("nu", 1.0 / 3.0)
        assumptions = list(d.get("assumptions", ()))
        if not isinstance(d.get("assumptions", []), list) or not all(isinstance(a, str) for a in assumptions):
            raise SceneError(f"assumptions = {d.get('assumptions')!r}: must be a list of strings")
        if "nu" not in sh:
            assumptions.append("nu = 1/3 (not given)")
        if given == {"E", "h", "R0"}:
            shell = Shell.from_material(q("E", sh["E"]), q("h", sh["h"]), q("R0", sh["R0"]), nu)
        elif given == {"kappa", "Y", "R0"}:
            shell = Shell.from_moduli(q("kappa", sh["kappa"]), q("Y", sh["Y"]), q("R0", sh["R0"]), nu)
        elif given == {"gamma"}:
            g = sh["gamma"]
            if not _is_number(g):
                raise SceneError(f"gamma = {g!r} must be a number (dimensionless)")
            shell = Shell.dimensionless(float(g), nu)
        else:
            raise SceneError(
                f"shell: keys {', '.join(sorted(sh))} do not describe a shell; give one of: {'; '.join(SHELL_FORMS)}"
            )

        co = d.get("conditions", {})
        _unknown(co, CONDITION_KEYS, "conditions")
        kw = {}
        if "temperature" in co:
            kw["temperature"] = q("temperature", co["temperature"])
        if "tbar" in co:
            if not _is_number(co["tbar"]):
                raise SceneError(f"tbar = {co['tbar']!r} must be a number (dimensionless)")
            kw["tbar"] = float(co["tbar"])
        if "pressure" in co:
            kw["pressures"] = _values("pressure", co["pressure"], lambda v: q("pressure", v))
        if "p_ratio" in co:
            kw["p_ratios"] = _values("p_ratio", co["p_ratio"], _dimensionless("p_ratio"))
        time_keys = [k for k in ("ln_time_ratio", "time_ratio", "t_exp") if k in co]
        if len(time_keys) > 1:
            raise SceneError(f"conditions: give one of ln_time_ratio, time_ratio, t_exp (+ tau), not {time_keys}")
        if "tau" in co:
            kw["tau"] = _positive("tau", q("tau", co["tau"]), "s")
        if "ln_time_ratio" in co:
            kw["ln_time_ratio"] = _dimensionless("ln_time_ratio")(co["ln_time_ratio"])
        elif "time_ratio" in co:
            r = _dimensionless("time_ratio")(co["time_ratio"])
            if not r >= 1.0:
                raise SceneError(f"time_ratio = {r!r} outside the allowed range [1, inf) (t_exp/tau)")
            kw["ln_time_ratio"] = math.log(r)
        elif "t_exp" in co:
            if "tau" not in co:
                raise SceneError("conditions.t_exp needs conditions.tau (the microscopic time of Kramers' rate)")
            t_exp = _positive("t_exp", q("t_exp", co["t_exp"]), "s")
            if t_exp < kw["tau"]:
                raise SceneError(f"t_exp = {co['t_exp']!r} must be at least tau = {co['tau']!r}")
            kw["ln_time_ratio"] = _safe(lambda: math.log(t_exp / kw["tau"]))
        else:
            assumptions.append("ln(t_exp/tau) = 1 (not given; the paper's F_B = kB T)")
        conditions = Conditions(**kw)

        ef = d.get("effects", {})
        _unknown(ef, EFFECT_KEYS, "effects")
        effects = Effects(**ef)

        accuracy = Accuracy.from_table(d.get("accuracy", {}), "accuracy", SceneError)

        nm = d.get("name", name)
        desc = d.get("description", "")
        for key, v in (("name", nm), ("description", desc)):
            if not isinstance(v, str):
                raise SceneError(f"{key} = {v!r} must be a string")
        from shellbuckle.models import checked

        try:
            model, mparams = checked(d.get("model"), d.get("model_params", {}))
        except ValueError as exc:
            raise SceneError(str(exc)) from None
        return cls(
            name=nm or "scene", shell=shell, conditions=conditions, effects=effects,
            outputs=d.get("outputs", DEFAULT_OUTPUTS), accuracy=accuracy, description=desc,
            assumptions=tuple(assumptions), source=source, model=model, model_params=mparams,
        )

    @classmethod
    def from_toml(cls, path) -> Scene:
        """Read a scene file; quantities must carry units. Errors start with the file name."""
        path = Path(path)
        try:
            with open(path, "rb") as fh:
                d = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"{path}: not valid TOML: {exc}") from None
        except RecursionError:  # tomllib parses nested arrays and inline tables recursively
            raise SceneError(f"{path}: arrays or tables nested deeper than the TOML reader can follow "
                             "(a scene nests at most 3 levels: [conditions] pressure = {start = ...})") from None
        try:
            return cls.from_dict(d, bare_numbers="error", source=str(path), name=path.stem)
        except SceneError as exc:
            raise SceneError(f"{path}: {exc}") from None

    def run(self) -> SceneResult:
        return run_scene(self)


def _dimensionless(name):
    def conv(v):
        if not _is_number(v):
            raise SceneError(f"{name} = {v!r} must be a plain number (dimensionless)")
        return float(v)

    return conv


def _values(name: str, v, conv) -> tuple:
    """One value, a list of values, or a range table {start, stop, num, log} (params.range_values)."""
    return params.range_values(name, v, conv=lambda _where, x: conv(x), error=SceneError, max_points=10_000)


# ----------------------------------------------------------------------------- results


@dataclass
class Cost:
    """What a scene cost: flows integrated and their RHS evaluations, barrier evaluations, wall time.

    flows and rhs_evaluations are read off the records (their ``flows`` and ``nfev``), not counted by
    wrapping the integrator: they are what each answer reports it cost."""

    flows: int = 0
    rhs_evaluations: int = 0
    barrier_evaluations: int = 0  # F_B of a fit model at a scene pressure
    activation_solves: int = 0  # F_B(p)/kT = ln(t_exp/tau) solved for p with a fit model
    simulated_barriers: int = 0  # axisym.barrier calls (0.1-15 s each)
    saddle_barriers: int = 0  # 3D saddle searches: those of a barrier row (the `barrier --method saddle` record
    # searches a mesh sequence) and one per evaluation of the activation "saddle" p_c (one mesh)
    saddle_seconds: float = 0.0  # their wall time
    simulated_steps: int = 0  # Langevin steps of effects.simulation (about 1-2 ms each at 642-1002 vertices)
    seconds: float = 0.0
    computed: list = field(default_factory=list)


@dataclass
class CriticalPressureEntry:
    """p_c under one effect: pc_ratio = p_c(T)/p_c(0); pc_Pa in Pa; q* = x q_el, l* = pi/q* (m).

    The numbers, flags, converged and trusted are those of the record (api.pc_record, validity.pc)."""

    effect: str  # renormalization | activation | combination | simulation
    criterion: str  # dr | kn | kappa | activation-<model> | combined-dr | combined-kn | simulation-thermal
    barrier_model: str | None
    pc_ratio: float | None
    pc_Pa: float | None
    q_star_over_q_el: float | None = None
    q_star_per_m: float | None = None
    l_star_over_l_el: float | None = None
    l_star_m: float | None = None
    l_star_over_R0: float | None = None
    boundary: bool | None = None
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False
    note: str = ""
    flows: int = 0  # flows of this row (a combined row: beyond those of the scene's RG row it reuses)
    rhs_evaluations: int = 0
    seconds: float = 0.0


@dataclass
class BarrierEntry:
    """F_B at one scene pressure: in Y R0^2, kB T and J; Kramers time t_B/tau = exp(F_B/kB T)."""

    model: str
    p_ratio: float
    pressure_Pa: float | None
    F_B_over_YR0sq: float | None
    F_B_over_kT: float | None
    F_B_J: float | None
    ln_kramers_time_ratio: float | None  # = F_B/kT
    kramers_time_ratio: float | None  # t_B/tau; None on overflow (see ln_...)
    kramers_time_s: float | None  # tau e^(F_B/kT), with the scene's tau
    buckles_within_t_exp: bool | None  # t_B <= t_exp
    error_estimate_over_YR0sq: float | None = None  # simulate and saddle (Richardson)
    note: str = ""
    seconds: float = 0.0
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False


@dataclass
class FlowEntry:
    """One renormalized flow at a scene pressure, from the cutoff to q = pi/R0 (or to where D_R -> 0)."""

    p_ratio: float
    pressure_Pa: float | None
    status: str  # end: reached pi/R0; stopped/singular: D_R reached 0 (buckled); max_steps/failed: not converged
    buckled: bool
    q_end_over_q_el: float
    kappa_R_over_kappa: float  # at the end of the flow
    Y_R_over_Y: float
    p_R_over_pc0: float
    min_DR_margin: float  # min of D_R/m over the flow
    q_min_DR_over_q_el: float
    rhs_evaluations: int
    x: list = field(default_factory=list)  # q/q_el (<= FLOW_POINTS points)
    k: list = field(default_factory=list)  # kappa_R/kappa
    P: list = field(default_factory=list)  # p_R/p_c(0)
    y: list = field(default_factory=list)  # Y_R/Y
    d: list = field(default_factory=list)  # D_R R0^2/Y
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False


@dataclass
class SceneResult:
    """Everything a scene computed, with the derived parameters, cost and warnings."""

    name: str
    description: str
    source: str | None
    outputs: list
    parameters: dict
    assumptions: list
    critical_pressures: list = field(default_factory=list)
    barriers: list = field(default_factory=list)
    flows: list = field(default_factory=list)
    cost: Cost = field(default_factory=Cost)
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready (inf/nan become None)."""
        return _finite(dataclasses.asdict(self))

    def table(self) -> str:
        return format_table(self)

    def rows(self) -> list:
        """(label, entry) of every answer: critical pressures, barriers, flows."""
        out = [(f"pc {e.criterion}", e) for e in self.critical_pressures]
        out += [(f"barrier {b.model} at p/p_c(0) = {b.p_ratio:.4g}", b) for b in self.barriers]
        out += [(f"flow at p/p_c(0) = {f.p_ratio:.4g}", f) for f in self.flows]
        return out

    def untrusted(self) -> list:
        """[(label, untrusted flags)] of the rows that are not trusted."""
        return [(lbl, validity.untrusted(e.flags)) for lbl, e in self.rows() if not e.trusted]

    def exit_code(self, best_effort: bool = False) -> int:
        """validity.exit_code_of over the rows (a numerical failure, 3, before outside validity, 5)."""
        codes = [validity.exit_code_of(e.flags, best_effort, _answered(e)) for _, e in self.rows()]
        codes = [c for c in codes if c]
        return min(codes) if codes else errors.EXIT_OK


def _answered(e) -> bool:
    if isinstance(e, CriticalPressureEntry):
        return e.pc_ratio is not None
    if isinstance(e, BarrierEntry):
        return e.F_B_over_YR0sq is not None
    return True


_finite = json_safe


# ----------------------------------------------------------------------------- computing


@contextlib.contextmanager
def _timed(entry):
    t0 = time.perf_counter()
    yield
    entry.seconds = time.perf_counter() - t0


def _fill_lengths(e: CriticalPressureEntry, scene: Scene, x_star):
    if x_star is None or not (math.isfinite(x_star) and x_star > 0):
        return
    sh = scene.shell
    e.q_star_over_q_el = float(x_star)
    e.l_star_over_l_el = 1.0 / x_star
    e.l_star_over_R0 = _flow.boundary_x(scene.gamma) / x_star
    if sh.physical:
        e.q_star_per_m = x_star * _cl.qel_R0(scene.gamma) / sh.R0
        e.l_star_m = sh.l_el / x_star


def _pc_Pa(scene, x):
    return None if x is None or not scene.shell.physical else x * scene.shell.pc0


_ROW_ERRORS = (RuntimeError, ValueError, ArithmeticError)  # numpy's LinAlgError is a ValueError


def _failure(exc: Exception) -> dict:
    """The validity keys of a row whose builder raised: a method that refuses the scene's inputs (InputError,
    e.g. the thermal simulation above its gamma) is outside validity, anything else a numerical failure;
    either way the row has no answer (validity: no_answer) and the note says why."""
    if isinstance(exc, InputError):
        return {"flags": ["outside_validity"], "converged": True, "note": f"refused: {exc}"}
    return {"flags": [], "converged": False, "note": f"failed: {exc}"}


def _computed(fn, criterion: str, scene: Scene) -> dict:
    """fn() -> a record; a builder that raises gives a record without an answer (see _failure)."""
    try:
        return fn()
    except _ROW_ERRORS as exc:  # InputError is a ValueError
        return {"tbar": scene.tbar, "gamma": scene.gamma, "criterion": criterion, "pc_ratio": None,
                "q_star_over_q_el": None, "l_star_over_l_el": None, "l_star_over_R0": None, "boundary": None,
                **_failure(exc)}


def _from_record(e: CriticalPressureEntry, rec: dict, scene: Scene, shared: dict | None = None) -> None:
    """Copy a critical-pressure record into a scene row (the record's own numbers, flags and validity)."""
    rec = validity.pc(rec, scene.accuracy.cutoff_factor) if "trusted" not in rec else rec
    e.pc_ratio, e.boundary = rec["pc_ratio"], rec.get("boundary")
    e.flags, e.converged, e.trusted = list(rec["flags"]), rec["converged"], rec["trusted"]
    e.note = rec.get("note") or ""
    e.flows = int(rec.get("flows") or 0) - int((shared or {}).get("flows") or 0)
    e.rhs_evaluations = int(rec.get("nfev") or 0) - int((shared or {}).get("nfev") or 0)
    _fill_lengths(e, scene, rec.get("q_star_over_q_el"))
    e.pc_Pa = _pc_Pa(scene, e.pc_ratio)


def _pc_record(scene: Scene, criterion: str, **kw) -> dict:
    """api.pc_record of the scene's shell, conditions, accuracy and model (the record `shellbuckle pc` prints)."""
    from shellbuckle.api import pc_record

    return pc_record(criterion, scene.tbar, scene.gamma, nu=scene.shell.nu,
                     ln_time_ratio=scene.conditions.ln_time_ratio, accuracy=scene.accuracy,
                     model=scene.model, model_params=scene.model_params or None, **kw)


def scene_trajectory(scene: Scene, p_ratio: float):
    """The renormalized flow of the scene's model at p/p_c(0) = p_ratio (what the flow rows and the flow
    figure show): rg.flow.renormalized_flow with the scene's kernels and accuracy."""
    return _flow.renormalized_flow(scene.tbar, scene.gamma, p_ratio, scene.accuracy, kernels=scene.kernels())


def _simulated_barrier_over_YR0sq(scene: Scene, x: float, cost: Cost):
    from shellbuckle.barrier import axisym

    cost.simulated_barriers += 1
    return axisym.barrier(scene.gamma, scene.shell.nu, x)


def _saddle_barrier_over_YR0sq(scene: Scene, x: float, cost: Cost) -> dict:
    """F_B = E(index-1 saddle) - E(compressed sphere) on the scene's 3D mesh (shellbuckle.shell3d.study), one
    evaluation of the activation "saddle" p_c; RuntimeError unless resolved and exactly one negative eigenvalue."""
    from shellbuckle.shell3d.mesh import frequency_for
    from shellbuckle.shell3d.study import MIN_EDGES_PER_ELASTIC_LENGTH, min_resolved_vertices, saddle_barrier

    ef = scene.effects
    if not RANGES["shape_p_ratio"].contains(x):
        raise ValueError(f"p_ratio = {x!r}: the 3D saddle needs p/p_c(0) in {RANGES['shape_p_ratio'].text()}")
    t0 = time.perf_counter()
    cost.saddle_barriers += 1
    try:
        r = saddle_barrier(scene.gamma, scene.shell.nu, x, ef.saddle_mesh,
                           frequency_for(ef.saddle_mesh, scene.saddle_vertices))
    finally:
        cost.saddle_seconds += time.perf_counter() - t0
    if not r["resolved"]:
        raise RuntimeError(f"3D mesh of {r['n_vertices']} vertices has {r['edges_per_elastic_length']:.2f} edges per "
                           f"elastic length gamma^(-1/4) at gamma = {scene.gamma:.4g}; the saddle needs >= "
                           f"{MIN_EDGES_PER_ELASTIC_LENGTH}: effects.saddle_vertices >= "
                           f"{min_resolved_vertices(scene.gamma, ef.saddle_mesh)}")
    if not r["is_saddle"]:
        raise RuntimeError(f"3D saddle search at p/p_c(0) = {x:.4g} on {r['n_vertices']} vertices not accepted "
                           f"(converged {r['converged']}, {r['n_negative']} negative eigenvalues)")
    r["F_B_over_YR2"] = float(r["F_B_over_YR2"])
    return r


def _simulated_activation_pc(scene: Scene, cost: Cost, saddle: bool = False) -> tuple[float | None, list, str]:
    """p/p_c(0) with F_B(p)/kT = ln(t_exp/tau) (F_B decreases with p) for the simulated axisymmetric barrier
    or (saddle) the 3D saddle: bracket from the num fit, Brent."""
    from scipy.optimize import brentq

    from shellbuckle.barrier.activation import activation_pc

    g, T, L = scene.gamma, scene.tbar, scene.conditions.ln_time_ratio
    to_kT = g**1.5 / T

    def h(x):
        if saddle:
            return _saddle_barrier_over_YR0sq(scene, x, cost)["F_B_over_YR2"] * to_kT - L
        return _simulated_barrier_over_YR0sq(scene, x, cost).F_B_over_YR2 * to_kT - L

    x = activation_pc(T, min(scene.shell.nu, 0.5), L, "num", gamma=g).pc_ratio  # a start only
    x = min(max(x, 0.02), 0.97)
    hx = h(x)
    lo = hi = None
    for _ in range(10):
        if hx > 0.0:  # barrier still too high: more pressure
            lo, x = x, x + 0.5 * (1.0 - x) if hi is None else hi
        else:
            hi, x = x, 0.7 * x if lo is None else lo
        if lo is not None and hi is not None:
            break
        hx = h(x)
    else:
        return None, ["no_bracket"], f"simulated F_B/kT - ln(t_exp/tau) keeps its sign down/up to p/p_c(0) = {x:.4g}"
    if saddle:
        root = brentq(h, lo, hi, xtol=1e-3, rtol=1e-4, maxiter=40)
        return float(root), [], (f"3D saddle barrier ({scene.effects.saddle_mesh}, ~{scene.saddle_vertices} "
                                 "vertices, mesh error of F_B several % on coarse meshes: docs/shapes.md), "
                                 "p/p_c(0) to 1e-3")
    root = brentq(h, lo, hi, xtol=1e-4, rtol=1e-6, maxiter=40)
    return float(root), [], "simulated barrier (axisym), p/p_c(0) to 1e-4"


PAPER_COMPONENT_NOTE = ("the paper's {what} (model-independent) used for the model {model!r}: flagged "
                        "paper_component, not trusted")


def _paper_component(scene: Scene, rec: dict, what: str) -> dict:
    """A component that knows only the paper produced ``rec`` for another model: flag it (validity.FLAGS)."""
    if not scene.paper_model:
        rec["flags"] = sorted(set(rec.get("flags") or ()) | {"paper_component"})
        note = PAPER_COMPONENT_NOTE.format(what=what, model=scene.model_name)
        rec["note"] = "; ".join(n for n in (rec.get("note") or "", note) if n)
    return rec


def _barrier_record(scene: Scene, model: str, x: float, cost: Cost) -> dict:
    """The barrier record at p/p_c(0) = x, built as `barrier` builds it: api.barrier for the fits and the
    axisymmetric simulation, shell3d.study.cli_record (`barrier --method saddle`) for the 3D saddle; then
    validity.barrier.  F_B_over_kT = F_B/(Y R0^2) * Y R0^2/kT."""
    from shellbuckle import api

    ef = scene.effects
    if model == "saddle":
        from shellbuckle.shell3d.study import MIN_EDGES_PER_ELASTIC_LENGTH, cli_record, min_resolved_vertices

        t0 = time.perf_counter()
        try:
            rec = dict(cli_record("saddle", scene.gamma, scene.shell.nu, x, ef.saddle_mesh, scene.saddle_vertices))
        finally:
            cost.saddle_seconds += time.perf_counter() - t0
        seq = rec.get("sequence")  # the record's mesh sequence (or a fine and a coarse mesh)
        cost.saddle_barriers += len(seq) if seq else (2 if rec.get("n_vertices_coarse") else 1)
        if not _validated(rec) and (rec.get("is_saddle") is False or rec.get("n_negative") not in (None, 1)):
            rec["flags"] = sorted(set(rec.get("flags") or ()) | {"not_a_saddle"})  # validity.barrier cannot see it
        ratio = rec.get("ratio_to_axisym")
        rec["note"] = (f"3D saddle, {rec.get('n_vertices')} vertices, {rec.get('n_dimples', '?')} dimple(s), "
                       + (f"{ratio:.4f} x axisym" if isinstance(ratio, float) and math.isfinite(ratio) else "no F_B"))
        if rec.get("resolved") is False:
            rec["note"] += (f"; under-resolved: {rec['edges_per_elastic_length']:.2f} edges per elastic length < "
                            f"{MIN_EDGES_PER_ELASTIC_LENGTH}: effects.saddle_vertices >= "
                            f"{min_resolved_vertices(scene.gamma, ef.saddle_mesh)}")
        what = "3D shell energy"
    else:
        if model == "simulate":
            cost.simulated_barriers += 1
        else:
            cost.barrier_evaluations += 1
        b = api.barrier(x, scene.gamma, scene.shell.nu, model, tbar=scene.tbar,
                        exponent=ef.exponent(model) if model in FIT_MODELS else None)
        rec = {"F_B_over_YR2": b.F_B_over_YR0sq, "error_estimate": b.error_estimate,
               "flags": list(getattr(b, "flags", None) or ()), "converged": getattr(b, "converged", True),
               "note": "simulated barrier (axisym)" if model == "simulate" else ""}
        if hasattr(b, "trusted"):
            rec["trusted"] = b.trusted
        what = "axisymmetric shell energy" if model == "simulate" else "barrier fit"
    if _validated(rec) and scene.paper_model:
        return rec  # the builder's record as it is: its flags, its validity
    _paper_component(scene, rec, what)
    return validity.barrier(rec)


def _validated(rec: dict) -> bool:
    """The record went through shellbuckle.validity already (its builder called it)."""
    return "flags" in rec and "trusted" in rec and "converged" in rec


def _barrier_entry(scene: Scene, model: str, x: float, cost: Cost) -> BarrierEntry:
    co, t0 = scene.conditions, time.perf_counter()
    kT = K_B * co.temperature if co.temperature is not None else None
    try:
        rec = _barrier_record(scene, model, x, cost)
    except _ROW_ERRORS as exc:
        rec = validity.barrier({"F_B_over_YR2": None, **_failure(exc)})
    fy = rec["F_B_over_YR2"]
    fkT = None if fy is None else _safe(lambda: fy * _cl.YR2_over_kT(scene.gamma, scene.tbar))
    if fkT is not None and not math.isfinite(fkT):
        fkT = None
    t_ratio = None if fkT is None else (math.exp(fkT) if fkT < 700.0 else math.inf)
    return BarrierEntry(
        model, x, _pc_Pa(scene, x), fy, fkT, fkT * kT if (kT and fkT is not None) else None, fkT, t_ratio,
        co.tau * t_ratio if (co.tau is not None and t_ratio is not None) else None,
        (fkT <= co.ln_time_ratio) if fkT is not None else None, rec.get("error_estimate"), rec.get("note") or "",
        time.perf_counter() - t0, list(rec["flags"]), rec["converged"], rec["trusted"],
    )


def _flow_entry(scene: Scene, x: float) -> FlowEntry:
    tr = scene_trajectory(scene, x)
    sm = tr.summary
    step = max(1, math.ceil(len(tr.x) / FLOW_POINTS))
    idx = list(range(0, len(tr.x), step))
    if idx and idx[-1] != len(tr.x) - 1:
        idx.append(len(tr.x) - 1)
    keys = ("x_end", "k_end", "y_end", "P_end", "min_r", "x_min_r")
    rec = validity.flow({"status": sm.status, "value_keys": keys, **{k: getattr(sm, k) for k in keys}})
    return FlowEntry(
        x, _pc_Pa(scene, x), sm.status, sm.status in ("stopped", "singular"), rec["x_end"], rec["k_end"],
        rec["y_end"], rec["P_end"], rec["min_r"], rec["x_min_r"], sm.nfev,
        *([float(getattr(tr, a)[i]) for i in idx] for a in ("x", "k", "P", "y", "d")),
        flags=list(rec["flags"]), converged=rec["converged"], trusted=rec["trusted"],
    )


def run_scene(scene: Scene) -> SceneResult:
    """Compute what the scene asks for (and nothing else)."""
    t_start = time.perf_counter()
    sh, co, ef = scene.shell, scene.conditions, scene.effects
    gamma, tbar, L = scene.gamma, scene.tbar, co.ln_time_ratio
    kT = K_B * co.temperature if co.temperature is not None else None
    warn_list = scene.check()
    for w in warn_list:
        warnings.warn(w, SceneWarning, stacklevel=2)
    parameters = {
        "nu": sh.nu, "gamma": gamma, "tbar": tbar, "E_Pa": sh.E, "h_m": sh.h,
        "kappa_J": sh.kappa, "Y_N_per_m": sh.Y, "R0_m": sh.R0,
        "temperature_K": co.temperature, "kT_J": kT, "kappa_over_kT": sh.kappa / kT if kT else None,
        "tbar_scaling_kTR0_over_Eh4": sh.tbar_scaling(co.temperature) if co.temperature else None,
        "pc0_Pa": sh.pc0, "l_el_m": sh.l_el, "l_el_over_R0": _cl.boundary_x(gamma),
        "ln_time_ratio": L, "tau_s": co.tau,
        "pressures_Pa": list(co.pressures) if co.pressures else ([x * sh.pc0 for x in co.p_ratios] if sh.physical else None),
        "p_ratios": list(scene.p_ratios),
        "model": scene.model_name, "model_params": dict(scene.model_params),
    }
    res = SceneResult(
        name=scene.name, description=scene.description, source=scene.source, outputs=list(scene.outputs),
        parameters=parameters, assumptions=list(scene.assumptions),
    )
    cost = res.cost
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rg = {}  # the scene's RG records, reused by its combined criteria
        if scene.wants_pc:
            for crit in ef.renormalization:
                e = CriticalPressureEntry("renormalization", crit, None, None, None)
                with _timed(e):
                    rec = _computed(lambda: _pc_record(scene, crit), crit, scene)
                    _from_record(e, rec, scene)
                if rec.get("pc_ratio") is not None:
                    rg[crit] = rec
                cost.computed.append(f"pc:{crit}")
                res.critical_pressures.append(e)
            for model in ef.activation:
                e = CriticalPressureEntry("activation", f"activation-{model}", model, None, None)
                with _timed(e):
                    if model in ("simulate", "saddle"):  # scene-only: no `pc` criterion of its own

                        def sim(model=model):
                            root, flags, note = _simulated_activation_pc(scene, cost, model == "saddle")
                            rf, rn = api.regime_flags(gamma)  # the same gamma rule as pc_record's
                            rec = {"tbar": tbar, "gamma": gamma, "criterion": f"activation-{model}",
                                   "pc_ratio": root, "q_star_over_q_el": None, "l_star_over_l_el": None,
                                   "l_star_over_R0": None, "boundary": None, "flags": sorted(set(flags) | rf),
                                   "note": "; ".join(x for x in [note] + rn if x)}
                            what = "3D shell energy" if model == "saddle" else "axisymmetric shell energy"
                            return _paper_component(scene, rec, what)

                        rec = _computed(sim, f"activation-{model}", scene)
                    else:
                        cost.activation_solves += 1
                        rec = _computed(lambda model=model: _pc_record(
                            scene, "activation", barrier_model=model, exponent=ef.exponent(model)),
                            "activation", scene)
                    _from_record(e, rec, scene)
                cost.computed.append(f"pc:activation-{model}")
                res.critical_pressures.append(e)
            for cc in ef.combination:
                base = cc.split("-", 1)[1]
                e = CriticalPressureEntry("combination", cc, ef.combination_barrier, None, None)
                shared = rg.get(base)  # the scene's own RG record of the same criterion: not computed twice
                opts = {"tbar_mode": ef.combination_tbar_mode, "exponent": ef.exponent(ef.combination_barrier)}
                if shared is not None:
                    opts["rg_result"] = types.SimpleNamespace(**shared)
                with _timed(e):
                    rec = _computed(lambda cc=cc, opts=opts: _pc_record(
                        scene, cc, barrier_model=ef.combination_barrier, **opts), cc, scene)
                    _from_record(e, rec, scene, shared if rec.get("flows") else None)
                cost.computed.append(f"pc:{cc}" + (f" (q* of pc:{base})" if shared is not None else ""))
                res.critical_pressures.append(e)
            for sim in ef.simulation:
                e = CriticalPressureEntry("simulation", f"simulation-{sim}", None, None, None)
                with _timed(e):
                    rec = _computed(lambda: _pc_record(scene, "simulation"), "simulation", scene)
                    cost.simulated_steps += int(rec.get("steps") or 0)
                    if rec.get("pc_ratio") is not None:
                        _paper_component(scene, rec, "thermal simulation of the shell")
                        rec.pop("trusted", None)
                    _from_record(e, rec, scene)
                cost.computed.append(f"pc:simulation-{sim}")
                res.critical_pressures.append(e)
            for e in res.critical_pressures:
                cost.flows += e.flows
                cost.rhs_evaluations += e.rhs_evaluations

        if "barrier" in scene.outputs or "kramers_time" in scene.outputs:
            for model in ef.activation:
                for x in scene.p_ratios:
                    res.barriers.append(_barrier_entry(scene, model, x, cost))
                    cost.computed.append(f"barrier:{model}@p/p_c(0)={x:.6g}")

        if "flow" in scene.outputs:
            for x in scene.p_ratios:
                f = _flow_entry(scene, x)
                res.flows.append(f)
                cost.flows += 1
                cost.rhs_evaluations += f.rhs_evaluations
                cost.computed.append(f"flow@p/p_c(0)={x:.6g}")
    for w in caught:
        msg = str(w.message)
        if "barrier fit is for nu" in msg and any("barrier fit" in m for m in warn_list):
            continue  # already said by Scene.check
        if msg not in res.warnings:
            res.warnings.append(msg)
    res.warnings = warn_list + [m for m in res.warnings if m not in warn_list]
    cost.seconds = time.perf_counter() - t_start
    return res


# ----------------------------------------------------------------------------- loading


DEFAULT_SCENES = ("polymer_capsule", "red_blood_cell", "red_blood_cell_flicker", "gram_negative_bacterium")  # paper order


def default_scene_paths() -> list:
    """The built-in scenes (shellbuckle/scenes/*.toml): the paper's three examples first, then any others by name."""
    root = importlib.resources.files("shellbuckle").joinpath("scenes")
    paths = [p for p in root.iterdir() if p.name.endswith(".toml")]
    rank = {n: i for i, n in enumerate(DEFAULT_SCENES)}
    return sorted(paths, key=lambda p: (rank.get(p.name[:-5], len(rank)), p.name))


def load_scene(scene) -> Scene:
    """A Scene from a Scene, a dict (plain numbers: SI) or a path to a TOML file."""
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, dict):
        return Scene.from_dict(scene)
    return Scene.from_toml(scene)


def default_scenes() -> list:
    return [load_scene(p) for p in default_scene_paths()]


# ----------------------------------------------------------------------------- table


def _g(v, fmt=".4g", none="-"):
    if v is None:
        return none
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"  # never print nan or inf as a number
    return format(v, fmt)


def format_table(res: SceneResult) -> str:
    """A readable summary of one scene's result."""
    p = res.parameters
    out = [f"== {res.name}" + (f": {res.description}" if res.description else "") + " =="]
    if res.source:
        out.append(f"   scene file      {res.source}")
    if p["kappa_J"] is not None:
        line = f"   shell           kappa = {_g(p['kappa_J'])} J"
        if p["kappa_over_kT"] is not None:
            line += f" ({_g(p['kappa_over_kT'])} kT)"
        line += f", Y = {_g(p['Y_N_per_m'])} N/m, R0 = {_g(p['R0_m'])} m, nu = {_g(p['nu'])}"
        if p["E_Pa"] is not None:
            line += f"   [E = {_g(p['E_Pa'])} Pa, h = {_g(p['h_m'])} m]"
        out.append(line)
    else:
        out.append(f"   shell           dimensionless, nu = {_g(p['nu'])}")
    line = f"   Tbar, gamma     Tbar = {_g(p['tbar'])}, gamma = {_g(p['gamma'])}"
    if p["temperature_K"] is not None:
        line += f"   (T = {_g(p['temperature_K'])} K"
        if p["tbar_scaling_kTR0_over_Eh4"] is not None:
            line += f"; scaling kT R0/(E h^4) = {_g(p['tbar_scaling_kTR0_over_Eh4'])}"
        line += ")"
    out.append(line)
    if p["pc0_Pa"] is not None:
        out.append(f"   p_c(0), l_el    p_c(0) = {_g(p['pc0_Pa'])} Pa, l_el = {_g(p['l_el_m'])} m "
                   f"(l_el/R0 = {_g(p['l_el_over_R0'])})")
    out.append(f"   ln(t_exp/tau)   {_g(p['ln_time_ratio'])}")
    wants = set(res.outputs)
    if res.critical_pressures:
        out.append("   critical pressures")
        cols = ["effect", "criterion", "p_c [Pa]", "p_c/p_c(0)"]
        if "q_star" in wants:
            cols += ["q*/q_el", "q* [1/m]"]
        if "l_star" in wants:
            cols += ["l*/l_el", "l* [m]", "l*/R0"]
        cols += ["flows", "seconds", "flags/note"]
        rows = []
        for e in res.critical_pressures:
            r = [e.effect, e.criterion + (f" ({e.barrier_model})" if e.effect == "combination" else ""),
                 _g(e.pc_Pa), _g(e.pc_ratio, ".6f")]
            if "q_star" in wants:
                r += [_g(e.q_star_over_q_el), _g(e.q_star_per_m)]
            if "l_star" in wants:
                r += [_g(e.l_star_over_l_el), _g(e.l_star_m), _g(e.l_star_over_R0)]
            r += [str(e.flows), f"{e.seconds:.2f}", _flags_note(e)]
            rows.append(r)
        out += _columns(cols, rows)
    if res.barriers:
        out.append("   barrier at the scene pressure(s)")
        cols = ["model", "p [Pa]", "p/p_c(0)"]
        if "barrier" in wants:
            cols += ["F_B/(Y R0^2)", "F_B/kT", "F_B [J]"]
        if "kramers_time" in wants:
            cols += ["t_B/tau", "t_B [s]", "t_B <= t_exp"]
        rows = []
        for b in res.barriers:
            r = [b.model, _g(b.pressure_Pa), _g(b.p_ratio)]
            if "barrier" in wants:
                r += [_g(b.F_B_over_YR0sq), _g(b.F_B_over_kT), _g(b.F_B_J)]
            if "kramers_time" in wants:
                tr = _g(b.kramers_time_ratio) if b.kramers_time_ratio not in (None, math.inf) else (
                    f"e^{b.ln_kramers_time_ratio:.4g}" if b.ln_kramers_time_ratio is not None else "-")
                r += [tr, _g(b.kramers_time_s), _g(b.buckles_within_t_exp)]
            cols_b = cols + ["flags/note"]
            r.append(_flags_note(b))
            rows.append(r)
        out += _columns(cols_b, rows)
    if res.flows:
        out.append("   renormalized flow at the scene pressure(s) (values at the end of the flow)")
        cols = ["p/p_c(0)", "status", "buckled", "q_end/q_el", "kappa_R/kappa", "Y_R/Y", "p_R/p_c(0)", "min D_R/m",
                "flags"]
        rows = [[_g(f.p_ratio), f.status, _g(f.buckled), _g(f.q_end_over_q_el), _g(f.kappa_R_over_kappa),
                 _g(f.Y_R_over_Y), _g(f.p_R_over_pc0), _g(f.min_DR_margin), _flags_note(f)] for f in res.flows]
        out += _columns(cols, rows)
    c = res.cost
    out.append(f"   cost            {c.flows} flows, {c.rhs_evaluations} RHS evaluations, {c.barrier_evaluations} barrier "
               f"evaluations, {c.activation_solves} activation solves, {c.simulated_barriers} simulated barriers, "
               f"{c.saddle_barriers} saddle searches ({c.saddle_seconds:.1f} s), "
               f"{c.simulated_steps} simulated steps, {c.seconds:.2f} s")
    bad = res.untrusted()
    if bad:
        out.append("   validity        NOT TRUSTED: " + "; ".join(f"{lbl} ({', '.join(f)})" for lbl, f in bad))
        seen = sorted({f for _, fl in bad for f in fl})
        for f in seen:
            doc = validity.FLAGS[f].doc
            if f == "paper_component":
                doc += f" (here: the model {p['model']!r})"
            out.append(f"     {f}: {doc}")
    else:
        out.append("   validity        every answer is trusted (no untrusted flag)")
    for a in res.assumptions:
        out.append(f"   assumption      {a}")
    for w in res.warnings:
        out.append(f"   warning         {w}")
    return "\n".join(out)


def _flags_note(e) -> str:
    """The flags/note cell: NOT TRUSTED first (with the untrusted flags), then the informative ones, the note."""
    bad = validity.untrusted(e.flags)
    info = [f for f in e.flags if f not in bad]
    return ", ".join(filter(None, [f"NOT TRUSTED ({', '.join(bad)})" if bad else "", ", ".join(info),
                                   getattr(e, "note", "")]))


def _columns(cols, rows, indent="     "):
    n = max(len(cols), *(len(r) for r in rows))
    cols = cols + [""] * (n - len(cols))
    widths = [max(len(str(x[i])) if i < len(x) else 0 for x in [cols] + rows) for i in range(n)]

    def fmt(r):
        return indent + "  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip()

    return [fmt(cols)] + [fmt(r) for r in rows]


# ----------------------------------------------------------------------------- command line


def cmd_run(a) -> int:
    """Errors propagate to the boundary (shellbuckle.cli.main, boundary.run_boundary): one line, exit 2/3/4."""
    scenes = [load_scene(p) for p in a.scenes] if a.scenes else default_scenes()
    results = []
    for sc in scenes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SceneWarning)  # reported in the result, printed below
            results.append(run_scene(sc))
    for r in results:
        for w in r.warnings:
            print(f"shellbuckle run: warning: {r.name}: {w}", file=sys.stderr)
    if a.json:
        from shellbuckle import __version__

        doc = {"shellbuckle": __version__, "scenes": [r.to_dict() for r in results]}
        print(json.dumps(doc, indent=1, allow_nan=False))
    else:
        print("\n\n".join(r.table() for r in results))
    if getattr(a, "plot", None):
        from shellbuckle.scenes.figures import write_scene_figures

        for f in write_scene_figures(scenes, results, a.plot, a.format):
            print(f"wrote {f}", file=sys.stderr)
    # the exit code of the rows' flags (validity.exit_code_of): 3 before 5, --best-effort 0 for answers given
    best = bool(getattr(a, "best_effort", False))
    code = min([c for c in (r.exit_code(best) for r in results) if c] or [errors.EXIT_OK])
    kinds = {errors.EXIT_NUMERICAL: "not converged or no answer", errors.EXIT_OUTSIDE_VALIDITY: "outside validity"}
    for k, what in kinds.items():
        rows = [f"{r.name}: {lbl} ({', '.join(f)})" for r in results for lbl, f in r.untrusted()
                if validity.exit_code_of(f) == k]
        if rows:
            print(f"shellbuckle run: {what}: {'; '.join(rows)}", file=sys.stderr)
    if any(r.untrusted() for r in results):
        print(f"shellbuckle run: answers not trusted; exit {code}"
              + ("" if best else ", --best-effort to accept them") + " (docs/errors.md)", file=sys.stderr)
    return code


def add_cli(subparsers) -> None:
    """Register `shellbuckle run [SCENE.toml ...] [--json]`."""
    p = subparsers.add_parser("run", help="compute scenes (TOML); without arguments the built-in example scenes")
    p.add_argument("scenes", nargs="*", metavar="SCENE.toml", help="scene files (default: the built-in scenes)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.add_argument("--plot", metavar="DIR", help="write figures per scene into DIR (shellbuckle[plot]; docs/api.md)")
    p.add_argument("--format", choices=("png", "svg"), default=None, help="figure format (default png)")
    p.set_defaults(func=cmd_run)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m shellbuckle.scenes")
    add_cli(ap.add_subparsers(dest="command", required=True))
    argv, debug, best_effort = options.split_global_flags(list(sys.argv[1:] if argv is None else argv))

    def run():
        a = ap.parse_args(["run"] + argv)
        a.best_effort = best_effort
        return a.func(a)

    return boundary.run_boundary("run", run, debug)

