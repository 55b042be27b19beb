"""What `python -m derive` generates: the list of modules and model folders, and how to write them.

Every model, the paper's included, is a folder generated/models/<slug>/ (model.py, rg_flow.py,
rg_stiff.py and contract.py: derive/contract.py).  generated/rg_flow.py and generated/rg_stiff.py
are aliases of the paper's folder, kept for their importers; generated/models/__init__.py lists the
built-in folders; generated/evolver_shell.fe.jinja is the Surface Evolver template shellbuckle renders.
"""

from __future__ import annotations

import time
from pathlib import Path

from .codegen import GeneratedModule, diff, exp_in_s, render, write_if_changed
from .contract import ModelFolder, check_tree, render_folder
from .model import ShellModel

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"


def dop853_tableau() -> dict:
    """DOP853 coefficients as printed float literals (only the nonzero entries)."""
    from scipy.integrate._ivp import dop853_coefficients as c

    def row(v):
        return [(j, repr(float(a))) for j, a in enumerate(v) if a != 0.0]

    n = c.N_STAGES
    return {
        "A": {st: row(c.A[st, :st]) for st in range(1, c.N_STAGES_EXTENDED)},
        "B": row(c.B),
        "E5": row(c.E5),
        "E3": row(c.E3),
        "D": [row(c.D[r]) for r in range(c.D.shape[0])],
        "n_stages": n,
    }


def rg_module(model: ShellModel, filename: str = "rg_flow.py", specs=None) -> GeneratedModule:
    """The compiled flow of a model (every identity of its derivation is checked on the way)."""
    from . import rg

    return GeneratedModule(
        filename=filename,
        derivation="derive.rg.kernel_specs",
        template="rg_flow.py.jinja",
        specs=exp_in_s(rg.kernel_specs(model) if specs is None else specs, max_mul_power=16),
        context={"model_name": model.name, "parameters": [pp.name for pp in model.parameters],
                 "pargs": "".join(f", param_{pp.name}" for pp in model.parameters), **dop853_tableau(),
                 **rg.state_context(model)},
    )


# Further derivations register here: (name, dotted module, function returning a
# GeneratedModule or a list of them).  Each runs on `python -m derive`.
EXTRA_DERIVATIONS: list[tuple[str, str, str]] = [
    ("axisym", "derive.axisym", "generated_module"),
    ("barrier", "derive.barrier", "generated_module"),
    ("shell3d", "derive.shell3d", "generated_module"),
    ("shell3d_sampler", "derive.shell3d", "sampler_module"),  # the sampler's force (issue 23)
]


def classical_module() -> GeneratedModule:
    from . import rg

    return GeneratedModule(
        filename="classical.py",
        derivation="derive.rg.classical_specs",
        template="kernels.py.jinja",
        specs=rg.classical_specs(),
        context={"module_doc": "Classical shell formulas and conversions (plain Python: scalars for the solvers).",
                 "jit": False},
    )


def model_info_module(model: ShellModel, filename: str, rg_name: str) -> GeneratedModule:
    """State layout, parameters and classical formulas of a model (plain Python)."""
    from . import rg

    q = __import__("sympy").Symbol("q", positive=True)
    couplings = [(c.name, c.degree, "runs" if c.runs else "fixed", c.state if c.runs else str(c.value))
                 for c in model.couplings]
    return GeneratedModule(
        filename=filename,
        derivation="derive.rg.model_info_specs",
        template="model_info.py.jinja",
        specs=rg.model_info_specs(model),
        context={"model_name": model.name, "model_doc": model.doc or model.name, "rg_module": rg_name,
                 "routing": model.routing, "parameters": list(model.parameters), "couplings": couplings,
                 "kernel": str(model.kernel(q**2)), "jit": False},
    )


def model_modules(model: ShellModel, folder: str = "", surface=None) -> list[GeneratedModule]:
    """A model's modules in ``folder``: rg_flow.py (compiled flow), rg_stiff.py (Rodas4 with the
    exact Jacobian, derive/jacobian.py), model.py (its data), pogorelov.py (its Pogorelov barrier) and, if it
    has one, axisym_surface.py (the surface energy of its couplings beyond the shell on the meridian;
    ``surface``: surface_module's answer)."""
    from . import rg
    from .jacobian import stiff_module

    pre = f"{folder}/" if folder else ""
    specs = rg.kernel_specs(model)
    mods = [rg_module(model, pre + "rg_flow.py", specs), stiff_module(model, pre + "rg_stiff.py", specs),
            model_info_module(model, pre + "model.py", "rg_flow")] + pogorelov_modules(model, folder)
    surface = surface_module(model, folder)[0] if surface is None else surface[0]
    return mods + ([surface] if surface is not None else [])


def pogorelov_modules(model: ShellModel, folder: str = "") -> list[GeneratedModule]:
    """The model's Pogorelov barrier, pogorelov.py (derive/pogorelov_model.py; a refused model's names why)."""
    from . import pogorelov_model

    return [pogorelov_model.generated_module(model, folder)]


def surface_module(model: ShellModel, folder: str = ""):
    """(the model's axisym_surface.py or None, why the closed-surface solvers refuse it or ''): derive/axisym.py."""
    from .axisym import surface_module as axisym_surface
    from .contract import AXISYM_SURFACE_MODULE

    pre = f"{folder}/" if folder else ""
    return axisym_surface(model, f"{pre}{AXISYM_SURFACE_MODULE}.py")


def shell3d_surface_modules(model: ShellModel, folder: str = "") -> list[GeneratedModule]:
    """[the model's shell3d_surface.py] (derive/shell3d_surface.py), or [] when it has no coupling beyond the
    paper's shell or the closed-surface solvers refuse it (the reason is the folder's SURFACE_REFUSAL)."""
    from .contract import SHELL3D_SURFACE_MODULE
    from .shell3d_surface import surface_module as shell3d_surface

    pre = f"{folder}/" if folder else ""
    mod = shell3d_surface(model, f"{pre}{SHELL3D_SURFACE_MODULE}.py")
    return [] if mod is None else [mod]


PARTS = {"rg": ("rg_flow.py", "rg_stiff.py", "model.py"), "barrier": ("pogorelov.py",),
         "surface": ("axisym_surface.py", "shell3d_surface.py")}  # `python -m derive --model F --out D --only PART`


def model_folder(model: ShellModel, folder: str = "", only: str | None = None, outdir: Path | None = None) -> ModelFolder:
    """A model's modules as one folder (rendered with one derivation hash and a contract.py).

    ``only`` (a key of PARTS, with ``outdir`` the folder written before): derive that part alone and keep the other
    files of ``outdir`` as they are (their input hashes enter the one derivation hash; derive/contract.py)."""
    from .models import slug

    params = tuple(pp.name for pp in model.parameters)
    if only is None:
        surface = surface_module(model, folder)
        mods = model_modules(model, folder, surface) + shell3d_surface_modules(model, folder)
        return ModelFolder(folder, model.name, slug(model.name), params, mods, surface[1])
    from .surface import refusal

    pre = f"{folder}/" if folder else ""
    if only == "rg":
        from . import rg
        from .jacobian import stiff_module

        specs = rg.kernel_specs(model)
        mods = [rg_module(model, pre + "rg_flow.py", specs), stiff_module(model, pre + "rg_stiff.py", specs),
                model_info_module(model, pre + "model.py", "rg_flow")]
    elif only == "barrier":
        mods = pogorelov_modules(model, folder)
    else:
        surf = surface_module(model, folder)[0]
        mods = ([surf] if surf is not None else []) + shell3d_surface_modules(model, folder)
    made = {m.filename for m in mods}
    kept = [(pre + name, (Path(outdir) / name).read_text()) for part, names in PARTS.items() if part != only
            for name in names if (Path(outdir) / name).is_file() and pre + name not in made]
    return ModelFolder(folder, model.name, slug(model.name), params, mods, refusal(model) or "", kept)


def builtin_modules(timings: dict | None = None) -> list[ModelFolder]:
    """generated/models/<slug>/ for every built-in model, the paper's included."""
    from .models import BUILTIN, slug

    out = []
    for name, fn in BUILTIN.items():
        t = time.perf_counter()
        out.append(model_folder(fn(), f"models/{slug(name)}"))
        if timings is not None:
            timings[f"derive model {name}"] = time.perf_counter() - t
    return out


def package_modules() -> list[GeneratedModule]:
    """generated/models/__init__.py (the built-in folders) and the paper's aliases generated/rg_flow.py,
    generated/rg_stiff.py (one module object with generated.models.paper.rg_flow, rg_stiff)."""
    from .models import BUILTIN, slug

    paper = {"model_name": "paper"}
    return [GeneratedModule("models/__init__.py", "derive.build.package_modules", "models_index.py.jinja", [],
                            {"models": [(n, slug(n)) for n in BUILTIN]})] + [
        GeneratedModule(f"{mod}.py", "derive.build.package_modules", "alias.py.jinja", [],
                        {**paper, "module": mod, "target": f"generated.models.paper.{mod}"})
        for mod in ("rg_flow", "rg_stiff")]


# generated/<name> copied from derive/templates/<name> with a header: templates shellbuckle renders itself
RUNTIME_TEMPLATES = ("evolver_shell.fe.jinja",)


def runtime_templates() -> list[tuple[str, str]]:
    """[(filename, text)] of RUNTIME_TEMPLATES: a Jinja comment naming the source, then its bytes
    (the comment's ``-#}`` eats its newline: the rendered datafiles are unchanged)."""
    from .codegen import TEMPLATE_DIR

    out = []
    for name in RUNTIME_TEMPLATES:
        src = (TEMPLATE_DIR / name).read_text()
        out.append((name, f"{{# Generated by derive (derive.build.runtime_templates) from template {name}.\n"
                          f"   Do not edit; edit derive/templates/{name} and run `python -m derive`. -#}}\n{src}"))
    return out


# The slowest derivation (~30 s of ~60 s) runs in a second process beside the others when
# `python -m derive` builds everything on a machine with two cores or more.
PARALLEL_DERIVATIONS = ("shell3d",)


def _derive_and_render(modname: str, fname: str) -> tuple[list[tuple[str, str]], dict]:
    """One registered derivation, rendered: [(filename, text)] and its timings (for a worker)."""
    import importlib

    timings = {}
    t = time.perf_counter()
    got = getattr(importlib.import_module(modname), fname)()
    timings[f"derive {modname.rsplit('.', 1)[-1]}"] = time.perf_counter() - t
    out = []
    for m in got if isinstance(got, list) else [got]:
        t = time.perf_counter()
        out.append((m.filename, render(m)))
        timings[f"render {m.filename}"] = time.perf_counter() - t
    return out, timings


def _start_parallel():
    """Fork a worker for PARALLEL_DERIVATIONS; None (serial) with one core or without fork."""
    import multiprocessing as mp
    import os
    from concurrent.futures import ProcessPoolExecutor

    if (os.cpu_count() or 1) < 2 or "fork" not in mp.get_all_start_methods():
        return None, []
    ex = ProcessPoolExecutor(1, mp_context=mp.get_context("fork"))
    jobs = [ex.submit(_derive_and_render, m, f) for n, m, f in EXTRA_DERIVATIONS if n in PARALLEL_DERIVATIONS]
    return ex, jobs


def modules(model: ShellModel | None = None, timings: dict | None = None,
            skip: tuple[str, ...] = (), only: str | None = None, outdir: Path | None = None
            ) -> list[GeneratedModule | ModelFolder]:
    """Everything `python -m derive` writes; with a (user) model only that model's folder (``only``: one part of it).

    skip: names of EXTRA_DERIVATIONS left out (derived elsewhere, e.g. in a worker)."""
    import importlib

    if model is not None:
        t = time.perf_counter()
        mods = [model_folder(model, only=only, outdir=outdir)]
        if timings is not None:
            timings[f"derive model {model.name}"] = time.perf_counter() - t
        return mods
    mods = []
    builders = [("classical", classical_module), ("built-in models", lambda: builtin_modules(timings)),
                ("package", package_modules)]
    for name, modname, fname in EXTRA_DERIVATIONS:
        if name in skip:
            continue
        builders.append((name, lambda m=modname, f=fname: getattr(importlib.import_module(m), f)()))
    for name, fn in builders:
        t = time.perf_counter()
        got = fn()
        mods.extend(got if isinstance(got, list) else [got])
        if timings is not None:
            timings[f"derive {name}"] = time.perf_counter() - t
    return mods


def generate(outdir: Path = GENERATED, model: ShellModel | None = None, check: bool = False, verbose=True,
             only: str | None = None) -> int:
    """Regenerate (or with check=True compare) every generated module; return exit code.

    With check=True the model folders' contracts are checked first (derive/contract.py: seconds); a
    folder whose files do not come from one derivation is refused before anything is derived."""
    if check:
        broken = check_tree(Path(outdir))
        if broken:
            for line in broken:
                print(f"CONTRACT broken: {line}")
            return 1
    timings: dict = {}
    t0 = time.perf_counter()
    ex, jobs = _start_parallel() if model is None else (None, [])
    mods = modules(model, timings, skip=PARALLEL_DERIVATIONS if ex is not None else (), only=only, outdir=outdir)
    stale = []
    outdir = Path(outdir)
    init = outdir / "__init__.py"
    init_text = '"""Kernels generated by derive/ (do not edit; run `python -m derive`)."""\n'

    def rendered():
        for m in mods:
            if isinstance(m, ModelFolder):
                yield from render_folder(m, timings)
                continue
            t = time.perf_counter()
            text = render(m)
            timings[f"render {m.filename}"] = time.perf_counter() - t
            yield m.filename, text
        if model is None:
            yield from runtime_templates()
        for job in jobs:
            pairs, tw = job.result()
            timings.update(tw)
            yield from pairs
        if ex is not None:
            ex.shutdown()

    texts = list(rendered())  # all derived and rendered before anything is written: a failure writes nothing
    for filename, text in texts:
        path = outdir / filename
        if check:
            if not path.exists() or path.read_text() != text:
                stale.append((path, diff(path, text)))
        else:
            written = write_if_changed(path, text)
            if verbose:
                shown = path.relative_to(outdir.parent) if outdir.parent in path.parents else path
                print(f"{'wrote' if written else 'unchanged'} {shown}")
    if model is None:  # the package marker of generated/ (a model folder needs none)
        if check:
            if not init.exists() or init.read_text() != init_text:
                stale.append((init, diff(init, init_text)))
        else:
            write_if_changed(init, init_text)
    timings["total"] = time.perf_counter() - t0
    if verbose:
        for k, v in timings.items():
            print(f"  {k:<32s} {v:8.3f} s")
    if stale:
        for path, d in stale:
            print(f"STALE or hand-edited: {path}")
            print(d[:20000])
        return 1
    if check and verbose:
        print("generated/ is up to date")
    return 0
