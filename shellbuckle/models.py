"""Models on the solver side: find a generated model, bind its parameters, list the built-in ones.

A model is a folder written by derive/ (``python -m derive`` for the built-in ones in
generated/models/<slug>/, the paper's included; ``python -m derive --model FILE.py --out DIR`` for a user's):

    contract.py what derive wrote: the module names, the kernels of each, the kernels that take the
                parameters, the one derivation hash all files carry (derive/contract.py)
    model.py    state layout, parameters (defaults, ranges), classical formulas, KN threshold
    rg_flow.py  the compiled flow and integrator (generated/rg_flow.py is an alias of the paper's)
    rg_stiff.py the stiff twin: Rodas4 with the exact Jacobian (generated/rg_stiff.py: the paper's)

:func:`load` returns a :class:`Model`; ``Model.kernels(params)`` is an object with the
interface of rg_flow.py (integrate, margins, ...) whose kernels receive the parameters, so the
integrator, the criteria and the combined criterion run any model unchanged (``kernels=``
argument); ``.stiff()`` of it is the same for rg_stiff.py.  Which kernels take the parameters and
which module is the stiff one is read from the folder's contract.py; nothing here knows a
particular model.  The command ``shellbuckle models`` is shellbuckle/cli/models.py.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from generated.models import BUILTIN as _BUILTIN  # name -> folder, written by derive
from shellbuckle.errors import InputError

BUILTIN_DIR = Path(importlib.util.find_spec("generated.models").origin).parent
DEFAULT = "paper"
REGENERATE = ("regenerate the folder (`python -m derive --model FILE.py --out DIR`; "
              "the built-in ones: `python -m derive`)")


def builtin_names() -> list[str]:
    """Names of the generated built-in models (generated/models/__init__.py), in the order of their folders."""
    return [name for name, _ in sorted(_BUILTIN.items(), key=lambda kv: kv[1])]


def _builtin_folder(name: str) -> str | None:
    """The folder name of a built-in model given by its name or its folder's name; None if not built in."""
    return _BUILTIN.get(name) or (name if name in _BUILTIN.values() else None)


def _module_key(folder: Path) -> str:
    """A module name for the files of a user's model folder (numba's cache and pickling look modules up by name)."""
    return "shellbuckle_model_" + re.sub(r"[^0-9A-Za-z_]", "_", str(folder.resolve()).strip("/"))


def _load_file(path: Path, name: str) -> ModuleType:
    """Import ``path`` as module ``name``; whatever the file does wrong (a syntax error, an exception,
    sys.exit) is an InputError naming the file, and leaves nothing in sys.modules."""
    if name in sys.modules and getattr(sys.modules[name], "__file__", None) == str(path):
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # numba's cache locator and pickling look the module up by name
    try:
        spec.loader.exec_module(mod)
    except BaseException as exc:  # noqa: BLE001 - a model folder is input: its files' failures are bad input
        sys.modules.pop(name, None)
        if isinstance(exc, KeyboardInterrupt):
            raise
        if isinstance(exc, SyntaxError):
            what = f"does not parse (line {exc.lineno}: {exc.msg})"
        elif isinstance(exc, SystemExit):
            what = f"calls sys.exit({exc.code!r}) when imported"
        else:
            what = f"raises {type(exc).__name__}: {exc} when imported"
        raise InputError(f"model file {str(path)!r} {what}; {REGENERATE}") from exc
    return mod


def _folder_module(folder: Path, stem: str, suffix: str) -> ModuleType:
    """``folder``/``stem``.py: a built-in folder's as generated.models.<slug>.<stem> (the paper's rg_flow is then
    the one module object generated.rg_flow), a user's loaded from its file."""
    if folder.parent.resolve() == BUILTIN_DIR.resolve() and _builtin_folder(folder.name) == folder.name:
        return importlib.import_module(f"generated.models.{folder.name}.{stem}")
    return _load_file(folder / f"{stem}.py", _module_key(folder) + suffix)


# what shellbuckle reads from a generated contract.py (derive/templates/contract.py.jinja) and model.py
# (derive/templates/model_info.py.jinja)
_CONTRACT_NAMES = ("MODEL_NAME", "DERIVATION_HASH", "PARAMETERS", "FLOW_MODULE", "STIFF_MODULE", "KERNELS",
                   "PARAM_KERNELS", "FILES")
_INFO_NAMES = ("MODEL_NAME", "ROUTING", "PARAMETERS", "DEFAULTS", "RANGES", "PARAMETER_DOCS",
               "COUPLINGS", "KERNEL", "classical_pc_ratio", "kn_ratio")


def _checked_module(folder: Path, stem: str, suffix: str, names: tuple[str, ...]) -> ModuleType:
    path = folder / f"{stem}.py"
    if not path.is_file():
        raise InputError(f"model folder {str(folder)!r} has no {stem}.py: not a folder written by derive "
                         f"(or written before {stem}.py existed); {REGENERATE}")
    mod = _folder_module(folder, stem, suffix)
    missing = [n for n in names if not hasattr(mod, n)]
    if missing:
        sys.modules.pop(mod.__name__, None)
        raise InputError(f"model file {str(path)!r} is not a model written by derive: it lacks "
                         f"{', '.join(missing)}; {REGENERATE}")
    return mod


@dataclass
class BoundKernels:
    """A model module's interface (rg_flow.py, rg_stiff.py) with the model's parameters bound (pass as kernels=).

    ``param_kernels``: the functions that take the parameters as trailing arguments (contract.py's PARAM_KERNELS)."""

    module: ModuleType
    info: ModuleType
    params: tuple = ()
    model: Model | None = None
    param_kernels: tuple[str, ...] = ()

    def __getattr__(self, name):
        attr = getattr(self.module, name)
        if name in self.param_kernels and self.params:
            params = self.params
            return lambda *a: attr(*a, *params)
        return attr

    def stiff(self) -> BoundKernels | None:
        """The model's stiff kernels (rg_stiff.py) with the same parameters; None if not generated."""
        mod = self.model.stiff_module() if self.model is not None else None
        return None if mod is None else BoundKernels(mod, self.info, self.params, self.model,
                                                     self.model.param_kernels(self.model.contract.STIFF_MODULE))

    def kn_ratio(self, k, P, y):
        """p_R/p_c,R of this model (Eq. bcT3's argument)."""
        return self.info.kn_ratio(k, P, y, *self.params)


@dataclass
class Model:
    """A generated model: its contract, its data module, its compiled modules (loaded lazily) and its folder."""

    name: str
    folder: Path
    info: ModuleType
    contract: ModuleType
    _rg: ModuleType | None = field(default=None, repr=False)
    _stiff: ModuleType | None = field(default=None, repr=False)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(self.info.PARAMETERS)

    def resolve(self, values: dict | None = None) -> dict:
        """Defaults updated with ``values``; unknown names and values outside the range are refused."""
        values = dict(values or {})
        out = dict(self.info.DEFAULTS)
        for key, val in values.items():
            if key not in out:
                allowed = ", ".join(self.parameters) or "none"
                raise InputError(f"model {self.name!r}: parameter {key!r} unknown (parameters: {allowed})")
            try:
                v = float(val)
            except (TypeError, ValueError):
                raise InputError(f"model {self.name!r}: parameter {key} = {val!r} is not a number") from None
            lo, hi = self.info.RANGES[key]
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InputError(f"model {self.name!r}: parameter {key} = {v!r} outside the allowed range "
                                 f"[{lo:g}, {hi:g}]")
            out[key] = v
        return out

    def param_kernels(self, module: str) -> tuple[str, ...]:
        """The functions of ``module`` (contract.FLOW_MODULE, STIFF_MODULE) that take the parameters."""
        return tuple(self.contract.PARAM_KERNELS.get(module, ()))

    def rg_module(self) -> ModuleType:
        """The compiled flow (contract.FLOW_MODULE)."""
        if self._rg is None:
            self._rg = _folder_module(self.folder, self.contract.FLOW_MODULE, "_rg")
        return self._rg

    def stiff_module(self) -> ModuleType | None:
        """The stiff twin (contract.STIFF_MODULE); None if the contract names none."""
        if self._stiff is None and self.contract.STIFF_MODULE:
            self._stiff = _folder_module(self.folder, self.contract.STIFF_MODULE, "_stiff")
        return self._stiff

    def kernels(self, values: dict | None = None) -> BoundKernels:
        params = self.resolve(values)
        return BoundKernels(self.rg_module(), self.info, tuple(params[n] for n in self.parameters), self,
                            self.param_kernels(self.contract.FLOW_MODULE))

    def classical_pc_ratio(self, values: dict | None = None) -> float:
        """p_c/p_c(0) at T = 0 (p_c(0) = 4 sqrt(kappa Y)/R0^2, the paper's)."""
        params = self.resolve(values)
        return float(self.info.classical_pc_ratio(*(params[n] for n in self.parameters)))

    def describe(self) -> dict:
        return {
            "model": self.name,
            "doc": self.info.__doc__.strip().splitlines()[2] if self.info.__doc__ else "",
            "kernel": self.info.KERNEL,
            "routing": self.info.ROUTING,
            "parameters": {n: {"default": self.info.DEFAULTS[n], "range": list(self.info.RANGES[n]),
                               "doc": self.info.PARAMETER_DOCS[n]} for n in self.parameters},
            "couplings": [list(c) for c in self.info.COUPLINGS],
            "solvers": self.solvers(),
        }

    def solvers(self) -> dict:
        """Which solvers the model reaches: {"rg": True, "pogorelov", "axisym", "mesh": True or why not} (contract.py;
        a folder generated before the closed-surface modules existed says so)."""
        c = self.contract
        refusal = getattr(c, "SURFACE_REFUSAL", None)
        old = "not generated (a folder from before the closed-surface modules: regenerate it)"
        surface = {"axisym": getattr(c, "AXISYM_SURFACE_MODULE", None), "mesh": getattr(c, "SHELL3D_SURFACE_MODULE", None)}
        out = {"rg": True, "pogorelov": True if getattr(c, "POGORELOV_MODULE", None) and not refusal else (refusal or old)}
        for k, mod in surface.items():
            # the paper's shell (no coupling beyond it) needs no surface module: its solvers are the paper's
            out[k] = True if mod or (mod == "" and not refusal) else (refusal or old)
        return out


def load(name_or_dir: str | Path | None = None) -> Model:
    """A built-in model by name (default: the paper's) or a folder written by ``python -m derive --model``."""
    name_or_dir = DEFAULT if name_or_dir is None else str(name_or_dir)
    builtin = _builtin_folder(name_or_dir)
    folder = BUILTIN_DIR / builtin if builtin is not None else Path(name_or_dir)
    if not (folder / "model.py").is_file():
        raise InputError(f"model = {name_or_dir!r}: not a built-in model ({', '.join(builtin_names())}) "
                         "nor a folder with a generated model.py (python -m derive --model FILE.py --out DIR)")
    info = _checked_module(folder, "model", "_info", _INFO_NAMES)
    contract = _checked_module(folder, "contract", "_contract", _CONTRACT_NAMES)
    _check_files(folder, contract)
    return Model(info.MODEL_NAME, folder, info, contract)


def _check_files(folder: Path, contract: ModuleType) -> None:
    """Every file contract.FILES names has the bytes derive wrote (one derivation wrote the folder)."""
    for name, digest in contract.FILES.items():
        path = folder / name
        data = path.read_bytes() if path.is_file() else None
        if data is None or hashlib.sha256(data).hexdigest() != digest:
            what = ("is missing" if data is None
                    else "does not match its contract.py (edited, or from another derivation)")
            raise InputError(f"model folder {str(folder)!r}: {name} {what}; {REGENERATE}")


def pogorelov_module(model: Model) -> ModuleType:
    """The model folder's pogorelov.py (derive/pogorelov_model.py: the model's Pogorelov barrier kernels).

    InputError if the folder has none (written before it existed) or the model is refused: the message is the
    generated REFUSAL, which names the coupling (e.g. kappa_6: no surface energy)."""
    name = getattr(model.contract, "POGORELOV_MODULE", None)
    if not name or not (model.folder / f"{name}.py").is_file():
        raise InputError(f"model {model.name!r}: its folder {str(model.folder)!r} has no pogorelov.py (written "
                         f"before the model's Pogorelov barrier existed); {REGENERATE}")
    mod = _folder_module(model.folder, name, "_pogorelov")
    if getattr(mod, "REFUSAL", None):
        raise InputError(f"model {model.name!r} has no Pogorelov barrier: {mod.REFUSAL}")
    return mod


def checked(model, params) -> tuple:
    """(model, resolved parameters) of a scene or sweep spec's model/model_params keys; InputError if bad."""
    if model is not None and not isinstance(model, str):
        raise InputError(f"model = {model!r}: must be a model name or folder (see `shellbuckle models`)")
    if not isinstance(params, dict):
        raise InputError(f"model_params = {params!r}: must be a table PARAM = VALUE")
    if model is None and not params:
        return None, {}
    return model, load(model).resolve(params)


def bind(model=None, params=None) -> tuple[BoundKernels | None, dict]:
    """(kernels, record keys) of a model choice: a name or folder and its parameters (defaults otherwise).

    (None, {}) when neither is given: the paper's compiled kernels are then used directly, so the
    paper's numbers and records stay bit for bit what they were.  The record keys name the model, its
    resolved parameters and its classical p_c(0 K)/p_c(0) (api.pc_record adds the same keys)."""
    if model is None and not params:
        return None, {}
    m = load(model)
    values = m.resolve(params)
    return m.kernels(params), {"model": m.name, "model_params": values,
                               "classical_pc_ratio": m.classical_pc_ratio(values)}


def parse_sets(items) -> dict:
    """['tension=0.5', ...] -> {'tension': '0.5'} (checked against the model by Model.resolve)."""
    out = {}
    for it in items or []:
        key, sep, val = it.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {it!r}: expected PARAM=VALUE")
        out[key.strip()] = val.strip()
    return out


@dataclass
class AxisymSurface:
    """A model's closed-surface energy on the axisymmetric meridian (its folder's axisym_surface.py), bound to the
    model's parameters; ``module`` None: nothing beyond the paper's shell (the paper's path, untouched)."""

    model: str
    params: dict
    module: ModuleType | None = None

    @property
    def pins_translation(self) -> bool:
        """The energy depends on r - R0 (a substrate): the centre is fixed, the shell has no translation gauge."""
        return bool(self.module is not None and self.module.PINS_TRANSLATION)

    def couplings(self, gamma: float) -> tuple:
        """The kernels' coupling arguments c_<name> (units Y R0^2, R0) at gamma = Y R0^2/kappa."""
        if self.module is None:
            return ()
        v = self.module.surface_couplings(float(gamma), *self.params.values())
        return tuple(v) if isinstance(v, tuple) else (v,)


def axisym_surface(name_or_dir=None, values: dict | None = None) -> AxisymSurface:
    """The surface energy of a model on the meridian (shellbuckle/barrier/meridian.py); InputError for a model the
    closed-surface solvers refuse (the reason its contract.py records, naming the coupling)."""
    m = load(name_or_dir)
    params = m.resolve(values)
    refusal = getattr(m.contract, "SURFACE_REFUSAL", None)
    module = getattr(m.contract, "AXISYM_SURFACE_MODULE", None)
    if refusal is None or module is None:
        raise InputError(f"model folder {str(m.folder)!r} was written before the closed-surface energies "
                         f"(its contract.py names no AXISYM_SURFACE_MODULE); {REGENERATE}")
    if refusal:
        raise InputError(f"model {m.name!r}: the axisymmetric shell cannot take it: {refusal}")
    if not module:
        return AxisymSurface(m.name, params)
    mod = _checked_module(m.folder, module, "_axisym_surface",
                          ("COUPLINGS", "PINS_TRANSLATION", "SURFACE_BANDWIDTH", "surface_couplings",
                           "surface_energy", "surface_energy_gradient_hessian"))
    return AxisymSurface(m.name, {n: params[n] for n in m.parameters}, mod)


class Shell3dSurface(AxisymSurface):
    """A model's closed-surface energy on the triangulated shell (its folder's shell3d_surface.py), bound to the
    model's parameters; ``module`` None: nothing beyond the paper's shell (the paper's path, untouched)."""


def shell3d_surface(name_or_dir=None, values: dict | None = None) -> Shell3dSurface:
    """The surface energy of a model on the triangulated shell (shellbuckle/shell3d/energy.py, the sampler);
    InputError for a model the closed-surface solvers refuse (the reason its contract.py records, naming the
    coupling) or a folder written before the triangulated shell's surface kernels."""
    m = load(name_or_dir)
    params = m.resolve(values)
    refusal = getattr(m.contract, "SURFACE_REFUSAL", None)
    module = getattr(m.contract, "SHELL3D_SURFACE_MODULE", None)
    if refusal is None or module is None:
        raise InputError(f"model folder {str(m.folder)!r} was written before the closed-surface energies "
                         f"(its contract.py names no SHELL3D_SURFACE_MODULE); {REGENERATE}")
    if refusal:
        raise InputError(f"model {m.name!r}: the triangulated shell cannot take it: {refusal}")
    if not module:
        return Shell3dSurface(m.name, params)
    mod = _checked_module(m.folder, module, "_shell3d_surface",
                          ("COUPLINGS", "PINS_TRANSLATION", "surface_couplings", "surface_energy",
                           "surface_energy_gradient", "surface_energy_gradient_c", "surface_hessian_add"))
    return Shell3dSurface(m.name, {n: params[n] for n in m.parameters}, mod)
