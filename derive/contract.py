"""The contract a model folder carries: render its files under one derivation hash, and check a folder.

A model folder (generated/models/<slug>/, or the --out DIR of `python -m derive --model`) holds
model.py, rg_flow.py, rg_stiff.py, pogorelov.py, contract.py and, for a model with couplings beyond the paper's
shell that all have a closed-surface density, axisym_surface.py (derive/axisym.py) and shell3d_surface.py
(derive/shell3d_surface.py; else the contract records why not).  Every file's header carries the folder's one
DERIVATION_HASH (derived from the input hashes of all its files); contract.py also names the
modules, the kernels of each, the kernels that take the model's parameters, and the SHA-256 of each
file's bytes.  shellbuckle.models reads contract.py instead of keeping lists; :func:`check_folder`
(run first by `python -m derive --check`) refuses a folder whose files do not match it.
"""

from __future__ import annotations

import ast
import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

from .codegen import GeneratedModule, derivation_hash, prepare, render

CONTRACT = "contract.py"
INFO_MODULE, FLOW_MODULE, STIFF_MODULE = "model", "rg_flow", "rg_stiff"
POGORELOV_MODULE = "pogorelov"  # the model's Pogorelov barrier (derive/pogorelov_model.py)
AXISYM_SURFACE_MODULE = "axisym_surface"  # the model's surface kernels on the meridian (derive/axisym.py)
SHELL3D_SURFACE_MODULE = "shell3d_surface"  # the model's surface kernels per triangle (derive/shell3d_surface.py)
FOLDER_ORDER = ("rg_flow.py", "rg_stiff.py", "model.py", "pogorelov.py", "axisym_surface.py", "shell3d_surface.py")
_HASH_LINE = re.compile(r"^# Derivation hash: ([0-9a-f]{64})$", re.M)


@dataclass
class ModelFolder:
    """A model's modules, to be rendered together into ``folder`` ('' for the --out DIR itself)."""

    folder: str
    model_name: str
    slug: str
    parameters: tuple[str, ...]
    modules: list[GeneratedModule]
    surface_refusal: str = ""  # why the closed-surface solvers refuse the model ('' if they do not)
    kept: list = field(default_factory=list)  # [(filename, text)] of files kept from an earlier derivation (--only)


def _functions(text: str) -> list[str]:
    return [n.name for n in ast.parse(text).body if isinstance(n, ast.FunctionDef)]


def _param_functions(text: str, parameters) -> list[str]:
    """Functions whose last arguments are param_<name> for the model's parameters, in order."""
    tail = [f"param_{p}" for p in parameters]
    if not tail:
        return []
    out = []
    for node in ast.parse(text).body:
        if isinstance(node, ast.FunctionDef):
            args = [a.arg for a in node.args.args]
            if args[len(args) - len(tail):] == tail:
                out.append(node.name)
    return out


@dataclass(frozen=True)
class _Kept:
    """A file kept from an earlier derivation (``--only``): its input hash, read from its header."""

    input_hash: str


_INPUT_LINE = re.compile(r"^# Input hash: ([0-9a-f]{64})$", re.M)


def _input_hash(filename: str, text: str) -> str:
    got = _INPUT_LINE.findall(text)
    if len(got) != 1:
        from .errors import InputError

        raise InputError(f"{filename}: no input hash in its header (not written by derive); regenerate the folder "
                          "without --only")
    return got[0]


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def render_folder(mf: ModelFolder, timings: dict | None = None) -> list[tuple[str, str]]:
    """[(filename, text)] of a model folder: its modules and contract.py, all under one derivation hash."""
    import time

    pre = f"{mf.folder}/" if mf.folder else ""
    t = time.perf_counter()
    preps = [(m.filename, prepare(m)) for m in mf.modules]
    kept = [(f, x, _Kept(_input_hash(f, x))) for f, x in mf.kept]
    dh = derivation_hash([(f[len(pre):], p) for f, p in preps] + [(f[len(pre):], k) for f, _, k in kept])
    texts = [(m.filename, render(m, p, dh)) for m, (_, p) in zip(mf.modules, preps)]
    texts += [(f, _HASH_LINE.sub(f"# Derivation hash: {dh}", x, count=1)) for f, x, _ in kept]
    if kept:  # the order of a full derivation (derive/build.py: model_folder), so FILES reads the same
        texts.sort(key=lambda fx: FOLDER_ORDER.index(fx[0][len(pre):]))
    if timings is not None:
        timings[f"render {mf.folder or mf.model_name}"] = time.perf_counter() - t
    stem = {f"{pre}{name}.py": name for name in (INFO_MODULE, FLOW_MODULE, STIFF_MODULE, AXISYM_SURFACE_MODULE,
                                                 SHELL3D_SURFACE_MODULE)}
    surface = AXISYM_SURFACE_MODULE if f"{pre}{AXISYM_SURFACE_MODULE}.py" in dict(texts) else ""
    stem[f"{pre}{POGORELOV_MODULE}.py"] = POGORELOV_MODULE
    shell3d = SHELL3D_SURFACE_MODULE if f"{pre}{SHELL3D_SURFACE_MODULE}.py" in dict(texts) else ""
    kernels = [(stem[f], _functions(x)) for f, x in texts if f in stem and stem[f] != INFO_MODULE]
    params = [(stem[f], _param_functions(x, mf.parameters)) for f, x in texts if f in stem and stem[f] != INFO_MODULE]
    contract = GeneratedModule(
        filename=pre + CONTRACT, derivation="derive.contract.render_folder", template="contract.py.jinja", specs=[],
        context={"model_name": mf.model_name, "slug": mf.slug, "parameters": list(mf.parameters),
                 "info_module": INFO_MODULE, "flow_module": FLOW_MODULE, "stiff_module": STIFF_MODULE,
                 "pogorelov_module": POGORELOV_MODULE,
                 "kernel_names": kernels, "param_kernels": params, "surface_module": surface,
                 "surface_refusal": repr(mf.surface_refusal), "shell3d_surface_module": shell3d,
                 "files": [(f[len(pre):], sha256(x)) for f, x in texts]})
    return texts + [(contract.filename, render(contract, derivation_hash=dh))]


def read_contract(path: Path) -> dict:
    """The constants of a contract.py, read as data (literals; nothing is imported or run)."""
    out = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            out[node.targets[0].id] = ast.literal_eval(node.value)
    return out


def check_folder(folder: Path) -> list[str]:
    """What is wrong with a model folder (empty if its files come from the derivation its contract names)."""
    cpath = folder / CONTRACT
    if not cpath.is_file():
        return [f"{folder}: no {CONTRACT} (a folder written before the contract; regenerate it)"]
    try:
        c = read_contract(cpath)
        want, files = c["DERIVATION_HASH"], dict(c["FILES"])
    except (SyntaxError, ValueError, KeyError, TypeError) as exc:
        return [f"{cpath}: not a contract written by derive ({type(exc).__name__}: {exc})"]
    problems = []
    for name, digest in sorted(files.items()):
        path = folder / name
        if not path.is_file():
            problems.append(f"{path}: missing (named in {CONTRACT})")
            continue
        text = path.read_text()
        got = _HASH_LINE.findall(text)
        if got != [want]:
            problems.append(f"{path}: derivation hash {got[0] if got else 'none'} != {want} of {CONTRACT} "
                            "(not from the derivation that wrote the folder)")
        elif sha256(text) != digest:
            problems.append(f"{path}: bytes differ from those {CONTRACT} records (hand-edited)")
    if _HASH_LINE.findall(cpath.read_text()) != [want]:
        problems.append(f"{cpath}: its header's derivation hash is not its DERIVATION_HASH")
    return problems


def model_folders(outdir: Path) -> list[Path]:
    """The model folders under ``outdir``: outdir/models/*/ with a model.py, or outdir itself."""
    outdir = Path(outdir)
    found = [d for d in sorted((outdir / "models").glob("*")) if (d / "model.py").is_file()]
    if (outdir / "model.py").is_file():
        found.append(outdir)
    return found


def check_tree(outdir: Path) -> list[str]:
    """check_folder for every model folder under ``outdir``."""
    return [p for d in model_folders(outdir) for p in check_folder(d)]
