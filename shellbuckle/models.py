"""Models on the solver side: find a generated model, bind its parameters, list the built-in ones.

A model is a folder written by derive/ (``python -m derive`` for the built-in ones in
generated/models/<slug>/, ``python -m derive --model FILE.py --out DIR`` for a user's):

    model.py    state layout, parameters (defaults, ranges), classical formulas, KN threshold
    rg_flow.py  the compiled flow and integrator (for the paper: generated/rg_flow.py)
    rg_stiff.py the stiff twin: Rodas4 with the exact Jacobian (for the paper: generated/rg_stiff.py)

:func:`load` returns a :class:`Model`; ``Model.kernels(params)`` is an object with the
interface of generated/rg_flow.py (integrate, margins, ...) whose kernels receive the
parameters, so the integrator, the criteria and the combined criterion run any model
unchanged (``kernels=`` argument); ``.stiff()`` of it is the same for rg_stiff.py.  Nothing here knows a particular model.

    shellbuckle models                 (lists the built-in models and their parameters)
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from shellbuckle.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
BUILTIN_DIR = ROOT / "generated" / "models"
DEFAULT = "paper"

# kernels of rg_flow.py that take the model's parameters as trailing arguments
_PARAM_KERNELS = ("integrate", "reduced_kernel", "flow_rhs", "regularized_rhs", "margins", "margin_slopes", "dd_ds",
                  "regularized_jac", "variational_rhs", "jacobian", "_rhs")  # the last three: rg_stiff.py


def _slug(name: str) -> str:
    return name.replace("-", "_").replace("+", "_")


def builtin_names() -> list[str]:
    """Names of the generated built-in models (their folders under generated/models/)."""
    out = []
    for d in sorted(BUILTIN_DIR.iterdir()) if BUILTIN_DIR.is_dir() else []:
        if (d / "model.py").is_file():
            out.append(_info_module(d).MODEL_NAME)
    return out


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
        raise InputError(f"model file {str(path)!r} {what}; regenerate the folder with "
                         "`python -m derive --model FILE.py --out DIR`") from exc
    return mod


# what shellbuckle reads from a generated model.py (derive/templates/model_info.py.jinja)
_INFO_NAMES = ("MODEL_NAME", "RG_MODULE", "ROUTING", "PARAMETERS", "DEFAULTS", "RANGES", "PARAMETER_DOCS",
               "COUPLINGS", "KERNEL", "classical_pc_ratio", "kn_ratio")


def _info_module(folder: Path) -> ModuleType:
    key = "shellbuckle_model_" + _slug(str(folder.resolve()).strip("/").replace("/", "_").replace(".", "_"))
    mod = _load_file(folder / "model.py", key + "_info")
    missing = [n for n in _INFO_NAMES if not hasattr(mod, n)]
    if missing:
        sys.modules.pop(key + "_info", None)
        raise InputError(f"model file {str(folder / 'model.py')!r} is not a model written by derive: it lacks "
                         f"{', '.join(missing)}; generate the folder with `python -m derive --model FILE.py --out DIR`")
    return mod


@dataclass
class BoundKernels:
    """generated/rg_flow.py's interface with the model's parameters bound (pass as kernels=)."""

    module: ModuleType
    info: ModuleType
    params: tuple = ()
    model: Model | None = None

    def __getattr__(self, name):
        attr = getattr(self.module, name)
        if name in _PARAM_KERNELS and self.params:
            params = self.params
            return lambda *a: attr(*a, *params)
        return attr

    def stiff(self) -> BoundKernels | None:
        """The model's stiff kernels (rg_stiff.py) with the same parameters; None if not generated."""
        mod = self.model.stiff_module() if self.model is not None else None
        return None if mod is None else BoundKernels(mod, self.info, self.params, self.model)

    def kn_ratio(self, k, P, y):
        """p_R/p_c,R of this model (Eq. bcT3's argument)."""
        return self.info.kn_ratio(k, P, y, *self.params)


@dataclass
class Model:
    """A generated model: its data module, its compiled module (loaded lazily) and its folder."""

    name: str
    folder: Path
    info: ModuleType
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
                raise InputError(f"model {self.name!r}: parameter {key} = {v!r} outside the allowed range [{lo:g}, {hi:g}]")
            out[key] = v
        return out

    def rg_module(self) -> ModuleType:
        if self._rg is None:
            ref = self.info.RG_MODULE
            if "." in ref:
                self._rg = importlib.import_module(ref)
            else:
                self._rg = _load_file(self.folder / f"{ref}.py", self.info.__name__[: -len("_info")] + "_rg")
        return self._rg

    def stiff_module(self) -> ModuleType | None:
        """rg_stiff.py next to rg_flow.py (generated.rg_stiff for the paper); None if absent
        (a model folder generated before rg_stiff.py existed)."""
        if self._stiff is None:
            ref = self.info.RG_MODULE.rsplit("rg_flow", 1)
            ref = "rg_stiff".join(ref) if len(ref) == 2 else None
            if ref is None:
                return None
            if "." in ref:
                self._stiff = importlib.import_module(ref)
            elif (self.folder / f"{ref}.py").is_file():
                self._stiff = _load_file(self.folder / f"{ref}.py", self.info.__name__[: -len("_info")] + "_stiff")
        return self._stiff

    def kernels(self, values: dict | None = None) -> BoundKernels:
        params = self.resolve(values)
        return BoundKernels(self.rg_module(), self.info, tuple(params[n] for n in self.parameters), self)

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
        }


def load(name_or_dir: str | Path | None = None) -> Model:
    """A built-in model by name (default: the paper's) or a folder written by ``python -m derive --model``."""
    name_or_dir = DEFAULT if name_or_dir is None else str(name_or_dir)
    folder = BUILTIN_DIR / _slug(name_or_dir)
    if not (folder / "model.py").is_file():
        folder = Path(name_or_dir)
    if not (folder / "model.py").is_file():
        raise InputError(f"model = {name_or_dir!r}: not a built-in model ({', '.join(builtin_names())}) "
                         "nor a folder with a generated model.py (python -m derive --model FILE.py --out DIR)")
    info = _info_module(folder)
    return Model(info.MODEL_NAME, folder, info)


def checked(model, params) -> tuple:
    """(model, resolved parameters) of a scene or sweep spec's model/model_params keys; InputError if bad."""
    if model is not None and not isinstance(model, str):
        raise InputError(f"model = {model!r}: must be a model name or folder (see `shellbuckle models`)")
    if not isinstance(params, dict):
        raise InputError(f"model_params = {params!r}: must be a table PARAM = VALUE")
    if model is None and not params:
        return None, {}
    return model, load(model).resolve(params)


def parse_sets(items) -> dict:
    """['tension=0.5', ...] -> {'tension': '0.5'} (checked against the model by Model.resolve)."""
    out = {}
    for it in items or []:
        key, sep, val = it.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {it!r}: expected PARAM=VALUE")
        out[key.strip()] = val.strip()
    return out


def cmd_models(a) -> int:
    rows = [load(n).describe() for n in builtin_names()]
    if a.json:
        print(json.dumps(rows, sort_keys=True))
        return 0
    for r in rows:
        print(f"{r['model']}")
        print(f"    D(q) = {r['kernel']}   routing {r['routing']}")
        if r["doc"]:
            print(f"    {r['doc']}")
        for n, p in r["parameters"].items():
            print(f"    --set {n}=VALUE   default {p['default']:g}, range [{p['range'][0]:g}, {p['range'][1]:g}]: {p['doc']}")
    return 0


def add_cli(sub) -> None:
    p = sub.add_parser("models", help="list the built-in models and their parameters")
    p.add_argument("--json", action="store_true", help="print one JSON list")
    p.set_defaults(func=cmd_models)
