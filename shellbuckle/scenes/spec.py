"""A scene (docs/reference/scenes.md): its shell, conditions, effects and outputs, checked together; read from a dict or a
TOML file; the built-in scenes."""

from __future__ import annotations

import importlib.resources
import math
from dataclasses import dataclass, field
from pathlib import Path

from shellbuckle import api
from shellbuckle.params import COMBINED_CRITERIA, RANGES, RG_CRITERIA, SCENE_BARRIER_MODELS
from shellbuckle.rg.flow import Accuracy
from shellbuckle.scenes.checks import SceneError, _dimensionless, _is_number, _names, _num, _positive, _safe, _values
from shellbuckle.scenes.parts import SHELL_FORMS, Conditions, Effects, Shell
from shellbuckle.scenes.records import scene_trajectory
from shellbuckle.scenes.results import SceneResult
from shellbuckle.scenes.run import run_scene
from shellbuckle.scenes.units import K_B, quantity

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

OUTPUTS = ("pc", "q_star", "l_star", "barrier", "kramers_time", "flow")
DEFAULT_OUTPUTS = ("pc", "q_star", "l_star")
TOP_KEYS = ("name", "description", "assumptions", "shell", "conditions", "effects", "outputs", "accuracy", "model",
            "model_params")
SHELL_KEYS = ("E", "h", "R0", "nu", "kappa", "Y", "gamma")
CONDITION_KEYS = ("temperature", "tbar", "pressure", "p_ratio", "ln_time_ratio", "time_ratio", "t_exp", "tau")
EFFECT_KEYS = (
    "renormalization", "activation", "combination", "combination_barrier", "combination_tbar_mode",
    "barrier_exponent", "simulation", "saddle_vertices", "saddle_mesh",
)


def _unknown(table: dict, valid: tuple, where: str) -> None:
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {table!r}: must be a table with keys from {', '.join(valid)}")
    unknown = sorted(set(table) - set(valid))
    if unknown:
        hint = ""
        if where != "scene" and set(unknown) & set(TOP_KEYS):
            hint = " (in TOML, top-level keys such as outputs must come before the first [table])"
        raise SceneError(f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(valid)}{hint}")


@dataclass(frozen=True)
class Scene:
    """A shell under conditions, the effects to include and the outputs to compute (docs/reference/scenes.md)."""

    name: str
    shell: Shell
    conditions: Conditions
    effects: Effects
    outputs: tuple = DEFAULT_OUTPUTS
    accuracy: Accuracy = field(default_factory=Accuracy)
    description: str = ""
    assumptions: tuple = ()
    source: str | None = None
    model: str | None = None  # built-in model name or generated model folder (docs/reference/models.md); None: paper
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
        self._check_conditions()
        self._check_outputs()
        if "saddle" in self.effects.activation:
            self._check_saddle()
        e = self.effects
        if e.barrier_exponent == 1.52 and "num" not in e.activation + (e.combination_barrier,):
            raise SceneError("effects.barrier_exponent = 1.52 applies to the num barrier only, which is not used")
        if not isinstance(self.accuracy, Accuracy):
            raise SceneError(f"accuracy = {self.accuracy!r} must be a shellbuckle.rg.flow.Accuracy")

    def _check_conditions(self):
        """The conditions fit the shell: a temperature for a physical shell (Tbar in the table's range), tbar for a
        dimensionless one, pressures in the range of p/p_c(0)."""
        s, c = self.shell, self.conditions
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

    def _check_outputs(self):
        """Each output asked for has what it needs: effects for a critical pressure, a barrier model and pressures
        for a barrier, pressures for a flow."""
        e, o = self.effects, self.outputs
        if not o:
            raise SceneError(f"outputs = []: ask for at least one of {', '.join(OUTPUTS)}")
        if self.wants_pc and not e.any:
            raise SceneError(
                "effects: none asked for, so there is no critical pressure to compute; set effects.renormalization "
                f"({'|'.join(RG_CRITERIA)}), effects.activation ({'|'.join(SCENE_BARRIER_MODELS)}) or "
                f"effects.combination ({'|'.join(COMBINED_CRITERIA)})"
            )
        wants_barrier = self.wants_barrier
        if wants_barrier and not e.activation:
            raise SceneError(
                f"outputs = {list(o)!r} asks for a barrier but effects.activation names no barrier model "
                f"({', '.join(SCENE_BARRIER_MODELS)})"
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

    def _check_saddle(self):
        """Activation "saddle" (the 3D shell energy): nu <= 0.5, a resolved mesh within the table's range of
        vertices, pressures in the range of the 3D saddle."""
        s, e = self.shell, self.effects
        if s.nu > 0.5:
            raise SceneError(f"nu = {s.nu:.6g}: activation \"saddle\" (the 3D shell energy) takes nu in (-1, 0.5]")
        from shellbuckle.shell3d.records import MIN_EDGES_PER_ELASTIC_LENGTH, min_resolved_vertices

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
        if self.wants_barrier:
            for x in self.p_ratios:
                if not RANGES["shape_p_ratio"].contains(x):
                    raise SceneError(f"p_ratio = {x!r}: the 3D saddle needs p/p_c(0) in "
                                     f"{RANGES['shape_p_ratio'].text()}")

    # derived ------------------------------------------------------------------
    @property
    def gamma(self) -> float:
        return self.shell.gamma

    @property
    def saddle_vertices(self) -> int:
        """Vertices of the 3D mesh of activation "saddle": as given, else the smallest resolved mesh."""
        if self.effects.saddle_vertices is not None:
            return self.effects.saddle_vertices
        from shellbuckle.shell3d.records import min_resolved_vertices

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

    @property
    def wants_barrier(self) -> bool:
        return "barrier" in self.outputs or "kramers_time" in self.outputs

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
        """A Scene from a parsed TOML table (keys: docs/reference/scenes.md). bare_numbers="si" reads plain numbers as SI."""
        _unknown(d, TOP_KEYS, "scene")

        def q(key, v):
            return quantity(key, v, bare_numbers)

        sh = d.get("shell")
        if sh is None:
            raise SceneError(f"scene: the table [shell] is required ({'; '.join(SHELL_FORMS)})")
        _unknown(sh, SHELL_KEYS, "shell")
        assumptions = list(d.get("assumptions", ()))
        if not isinstance(d.get("assumptions", []), list) or not all(isinstance(a, str) for a in assumptions):
            raise SceneError(f"assumptions = {d.get('assumptions')!r}: must be a list of strings")
        shell = _shell_of(sh, q, assumptions)
        conditions = _conditions_of(d.get("conditions", {}), q, assumptions)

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



def _shell_of(sh: dict, q, assumptions: list) -> Shell:
    """The [shell] table in one of its forms (SHELL_FORMS); q(key, value) reads a quantity."""
    given = set(sh) - {"nu"}
    nu = sh.get("nu", 1.0 / 3.0)
    if "nu" not in sh:
        assumptions.append("nu = 1/3 (not given)")
    if given == {"E", "h", "R0"}:
        return Shell.from_material(q("E", sh["E"]), q("h", sh["h"]), q("R0", sh["R0"]), nu)
    if given == {"kappa", "Y", "R0"}:
        return Shell.from_moduli(q("kappa", sh["kappa"]), q("Y", sh["Y"]), q("R0", sh["R0"]), nu)
    if given == {"gamma"}:
        g = sh["gamma"]
        if not _is_number(g):
            raise SceneError(f"gamma = {g!r} must be a number (dimensionless)")
        return Shell.dimensionless(float(g), nu)
    raise SceneError(
        f"shell: keys {', '.join(sorted(sh))} do not describe a shell; give one of: {'; '.join(SHELL_FORMS)}"
    )


def _conditions_of(co: dict, q, assumptions: list) -> Conditions:
    """The [conditions] table: a temperature or tbar, pressures or p_ratio, and the time ratio (_ln_time_ratio)."""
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
    _ln_time_ratio(co, q, kw, assumptions)
    return Conditions(**kw)


def _ln_time_ratio(co: dict, q, kw: dict, assumptions: list) -> None:
    """kw["tau"] and kw["ln_time_ratio"] from one of ln_time_ratio, time_ratio, t_exp (with tau); none: 1, assumed."""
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


# the paper's order
DEFAULT_SCENES = ("polymer_capsule", "red_blood_cell", "red_blood_cell_flicker", "gram_negative_bacterium")


def default_scene_paths() -> list:
    """The built-in scenes (shellbuckle/scenes/data/*.toml): the paper's three examples first, then any others by
    name."""
    root = importlib.resources.files("shellbuckle.scenes").joinpath("data")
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

