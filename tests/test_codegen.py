"""Tier 2: generated kernels against their SymPy source; codegen determinism; model changes."""

import math
import os
import random
import subprocess
import sys
from pathlib import Path

import mpmath
import pytest
import sympy as sp

from derive import build, codegen, rg
from derive.model import paper_model

ROOT = Path(__file__).resolve().parent.parent
MODEL = paper_model()


@pytest.fixture(scope="module")
def specs():
    return {s.name: s for s in rg.kernel_specs(MODEL)}


def _random_point(rng, names):
    pt = {}
    for n in names:
        if n == "s":
            pt[n] = rng.uniform(-3.0, 2.5)
        elif n == "x":
            pt[n] = math.exp(rng.uniform(-3.0, 3.0))
        elif n == "Tbar":
            pt[n] = 10 ** rng.uniform(-4, 4)
        elif n in ("ds", "dk", "dP", "dy"):
            pt[n] = rng.uniform(-1, 1)
        else:  # k, P, y
            pt[n] = rng.uniform(0.2, 1.5) if n != "P" else rng.uniform(-1.0, 1.2)
    return pt


@pytest.mark.parametrize(
    "name", ["reduced_kernel", "flow_rhs", "regularized_rhs", "margins", "margin_slopes", "dd_ds"]
)
def test_kernel_matches_sympy_at_30_digits(specs, name):
    from generated import rg_flow

    spec = specs[name]
    fn = getattr(rg_flow, name).py_func  # the same source, without compiling the world
    rng = random.Random(1234 + len(name))
    names = [str(a) for a in spec.args]
    mpmath.mp.dps = 30
    checked = 0
    for _ in range(40):
        pt = _random_point(rng, names)
        args = [pt[n] for n in names]
        d = pt.get("k", 1) * pt.get("x", 1) ** 4 - 2 * pt.get("P", 0) * pt.get("x", 1) ** 2 + pt.get("y", 1)
        if "x" in pt and abs(d) < 1e-2 * (1 + pt["x"] ** 4):
            continue  # keep away from D_R = 0 here; hard-case tests probe it with mpmath
        got = fn(*args)
        got = got if isinstance(got, tuple) else (got,)
        subs = {a: sp.Float(v, 30) for a, v in zip(spec.args, args)}
        for (oname, expr), g in zip(spec.outputs, got):
            ref = complex(sp.N(expr.subs(subs), 30)).real
            scale = max(abs(ref), 1e-300)
            assert abs(g - ref) <= 1e-12 * scale + 1e-300, (name, oname, args, g, ref)
        checked += 1
    assert checked >= 20


def _tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*.py"))}


def test_generation_is_deterministic_across_hash_seeds(tmp_path):
    """One model derived under two hash seeds gives the same bytes, and those are the committed files.

    The whole tree against the committed files is `python -m derive --check`, which CI runs after
    the tests; deriving all models twice here would double that cost (~80 s on 2 loaded cores).
    """
    def derive(seed, out, *extra):
        env = dict(os.environ, PYTHONHASHSEED=seed, PYTHONPATH=str(ROOT))
        r = subprocess.run([sys.executable, "-m", "derive", "--out", str(out), "-q", *extra], env=env, cwd=ROOT,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr

    derive("0", tmp_path / "seed0", "--model", "substrate")
    derive("12345", tmp_path / "seed12345", "--model", "substrate")
    a, b = _tree(tmp_path / "seed0"), _tree(tmp_path / "seed12345")
    assert a and a == b, "generation depends on PYTHONHASHSEED"
    committed = _tree(ROOT / "generated")
    assert a == {k[len("models/substrate/"):]: v for k, v in committed.items() if k.startswith("models/substrate/")}


def test_header_has_hash_and_no_date():
    text = (ROOT / "generated" / "models" / "paper" / "rg_flow.py").read_text()
    head = "\n".join(text.splitlines()[:4])
    assert "Input hash:" in head and "derive.rg.kernel_specs" in head and "rg_flow.py.jinja" in head
    assert "Derivation hash:" in head
    assert "20" + "26" not in head and "date" not in head.lower()


def test_every_model_folder_is_one_derivation_and_the_paper_is_one_of_them():
    """Each generated/models/<slug>/ (the paper's too) has the same files, a contract.py whose hash every
    file's header carries, and generated.rg_flow/rg_stiff are the paper folder's module objects."""
    import generated.rg_flow
    import generated.rg_stiff
    from derive.contract import check_tree, model_folders, read_contract
    from derive.models import BUILTIN, slug
    from generated.models import BUILTIN as INDEX
    from generated.models.paper import rg_flow, rg_stiff

    folders = model_folders(ROOT / "generated")
    assert sorted(d.name for d in folders) == sorted(slug(n) for n in BUILTIN) == sorted(INDEX.values())
    for d in folders:
        c = read_contract(d / "contract.py")
        surface = ["axisym_surface.py"] if c["AXISYM_SURFACE_MODULE"] else []
        shell3d = ["shell3d_surface.py"] if c["SHELL3D_SURFACE_MODULE"] else []
        assert bool(surface) == bool(shell3d) == (not c["SURFACE_REFUSAL"] and c["MODEL_NAME"] in ("tension", "substrate"))
        files = sorted(surface + ["model.py", "pogorelov.py", "rg_flow.py", "rg_stiff.py"] + shell3d)
        assert sorted(p.name for p in d.glob("*.py")) == sorted(files + ["contract.py"])
        assert c["SLUG"] == d.name and INDEX[c["MODEL_NAME"]] == d.name
        assert sorted(c["FILES"]) == files
    assert check_tree(ROOT / "generated") == []
    assert generated.rg_flow is rg_flow and generated.rg_stiff is rg_stiff


def test_contract_names_the_parameter_kernels():
    """PARAM_KERNELS: every function whose last arguments are the parameters (none for the paper)."""
    from derive.contract import read_contract

    ten = read_contract(ROOT / "generated" / "models" / "tension" / "contract.py")
    assert ten["PARAMETERS"] == ("tension",)
    for name in ("integrate", "reduced_kernel", "flow_rhs", "regularized_rhs", "margins", "margin_slopes", "dd_ds"):
        assert name in ten["PARAM_KERNELS"]["rg_flow"] and name in ten["KERNELS"]["rg_flow"]
    for name in ("integrate", "regularized_jac", "jacobian", "_rhs", "forward_sensitivities", "end_slope"):
        assert name in ten["PARAM_KERNELS"]["rg_stiff"]
    # the sensitivity's right-hand side takes S after the parameters: not bound by appending them
    assert "variational_rhs" in ten["KERNELS"]["rg_stiff"] and "variational_rhs" not in ten["PARAM_KERNELS"]["rg_stiff"]
    assert set(ten["PARAM_KERNELS"]["rg_flow"]) <= set(ten["KERNELS"]["rg_flow"])
    paper = read_contract(ROOT / "generated" / "models" / "paper" / "contract.py")
    assert paper["PARAMETERS"] == () and paper["PARAM_KERNELS"] == {"rg_flow": (), "rg_stiff": (), "pogorelov": ()}
    assert paper["STIFF_MODULE"] == "rg_stiff" and "integrate" in paper["KERNELS"]["rg_stiff"]


def _copy_models(tmp_path, *names):
    import shutil

    for n in names:
        shutil.copytree(ROOT / "generated" / "models" / n, tmp_path / "models" / n,
                        ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


@pytest.mark.parametrize("tamper", ["mixed", "edited", "missing"])
def test_check_refuses_a_folder_not_from_one_derivation(tmp_path, tamper, capsys):
    """`python -m derive --check` on a copy of two model folders: untouched they pass the contract stage;
    a file taken from another folder (another derivation), a hand edit below an intact header, or a file
    removed, and the check refuses before deriving anything (exit 1, naming the file)."""
    from derive.__main__ import main as derive_main
    from derive.contract import check_tree

    out = _copy_models(tmp_path, "tension", "substrate")
    assert check_tree(out) == []
    target = out / "models" / "tension" / "rg_stiff.py"
    if tamper == "mixed":
        target.write_bytes((out / "models" / "substrate" / "rg_stiff.py").read_bytes())
    elif tamper == "edited":
        target.write_text(target.read_text().replace("ORDER = 4", "ORDER = 3"))
    else:
        target.unlink()
    problems = check_tree(out)
    assert len(problems) == 1 and str(target) in problems[0], problems
    assert derive_main(["--check", "--out", str(out), "-q"]) == 1
    assert "CONTRACT broken" in capsys.readouterr().out


def test_write_if_changed_keeps_mtime(tmp_path):
    f = tmp_path / "k.py"
    assert codegen.write_if_changed(f, "x = 1\n")
    t0 = f.stat().st_mtime_ns
    assert not codegen.write_if_changed(f, "x = 1\n")
    assert f.stat().st_mtime_ns == t0
    assert codegen.write_if_changed(f, "x = 2\n")


def test_check_detects_hand_edit(tmp_path):
    from derive.models import substrate

    out = tmp_path / "gen"
    assert build.generate(out, model=substrate(), verbose=False) == 0
    assert build.generate(out, model=substrate(), check=True, verbose=False) == 0
    f = out / "rg_flow.py"
    f.write_text(f.read_text().replace("return -2.0*P*(x*x)", "return -2.5*P*(x*x)"))
    assert build.generate(out, model=substrate(), check=True, verbose=False) == 1


def test_printer_rejects_piecewise_without_default():
    x = sp.Symbol("x")
    with pytest.raises(ValueError):
        codegen.NumbaPrinter().doprint(sp.Piecewise((x, x > 0), (-x, x < 0)))


def test_model_change_frozen_projector_is_a_different_flow():
    frozen = paper_model(freeze_internal_projector=True)
    assert rg.flow(frozen).zeta == 1
    a = rg.flow(MODEL).loop_kappa
    b = rg.flow(frozen).loop_kappa
    assert sp.expand(a - b) != 0
    assert sp.expand(rg.flow(MODEL).loop_Y - rg.flow(frozen).loop_Y) == 0  # q^0 part needs no projector shift


def test_printer_parenthesizes_compound_exponents():
    g, a = sp.symbols("gamma alpha", positive=True)
    src = codegen.NumbaPrinter().doprint(g ** (a - sp.Rational(3, 2)))
    assert eval(src, {"math": math, "gamma": 10.0, "alpha": 1.52}) == pytest.approx(10.0**0.02)


def test_evolver_template_is_generated_and_renders_the_same_datafile(monkeypatch):
    """shellbuckle reads generated/evolver_shell.fe.jinja (not derive/templates/): the copy renders the
    same Evolver datafile as derive's source."""
    from shellbuckle.barrier import evolver

    assert evolver.TEMPLATE_DIR.resolve() == (ROOT / "generated").resolve()
    text, _ = evolver.render_datafile(1e4, 0.3, 0.6, refinements=1, steps=3)
    monkeypatch.setattr(evolver, "TEMPLATE_DIR", ROOT / "derive" / "templates")
    ref, _ = evolver.render_datafile(1e4, 0.3, 0.6, refinements=1, steps=3)
    assert text == ref and "parameter gamma_ = 10000.0" in text
