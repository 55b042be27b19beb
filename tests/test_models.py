"""Models as data: refused models, built-in models' limits, a user model, mutation checks.

Tier 1: the paper's dimensionless flow against a form typed here from the printed
equations (Eqs. BetaFunctionsR, eq:Is with the errata), independently of derive/rg.py.
Tier 3: classical (T -> 0) limits of every built-in model, from its generated model.py
and, for the tension model and a user model, from the solver.
"""

import json
import math
import re

import numpy as np
import pytest
import sympy as sp

from derive import rg
from derive.model import ModelError, paper_model

k, P, y, x, d, T = rg.k, rg.P, rg.y, rg.x, rg.d, rg.Tbar
pi = sp.pi


# ---------------------------------------------------------------- tier 1: typed dimensionless flow
def typed_dimensionless_flow():
    """d/ds of k, P, y typed from Eq. (BetaFunctionsR) with kappa_R q^4 -> (Y/R0^2) k x^4,
    p_R R0 q^2 -> (Y/R0^2) 4 P x^2, Y_R/R0^2 -> (Y/R0^2) y, D_R -> (Y/R0^2) d and the
    prefactors worked out by hand (kT = Tbar kappa^(3/2)/(sqrt(Y) R0), q_el^4 = Y/(kappa R0^2))."""
    K, Ph = k * x**4, 4 * P * x**2  # kappa_R q^4 and p_R R0 q^2 in units of Y/R0^2
    I_k1 = sp.Rational(1, 12) * (3 * Ph * y - Ph**2 - 16 * K * y + 7 * K * Ph - 8 * K**2)  # erratum 1 applied
    I_k2 = sp.Rational(1, 768) * (
        -24 * y**3 * K + y**2 * (9 * Ph**2 - 76 * Ph * K + 268 * K**2)
        + y * (-5 * Ph**3 + 52 * Ph**2 * K - 204 * Ph * K**2 + 160 * K**3)
        + (Ph**4 - 12 * Ph**3 * K + 56 * Ph**2 * K**2 - 96 * Ph * K**3 + 60 * K**4)
    )
    I_p = sp.Rational(1, 48) * (y * (3 * Ph - 16 * K) + (-Ph**2 + 7 * Ph * K - 8 * K**2))
    dk = 3 * T * y * x**2 / (16 * pi * d) - 3 * T * y**2 * x**2 / (8 * pi * d**2) * (
        sp.Rational(11, 12) + I_k1 / d**2 + I_k2 / d**4)  # erratum 2: Y_R^2
    dP = 3 * T * y**2 * x**4 / (16 * pi * d**2) * (1 + I_p / d**2)
    dy = -3 * T * y**2 * x**6 / (32 * pi * d**2)
    return {"k": dk, "P": dP, "y": dy}


def same_on_d(a, b) -> bool:
    num, _ = sp.fraction(sp.together(sp.expand(a - b)))
    return sp.expand(num.subs(d, k * x**4 - 2 * P * x**2 + y)) == 0


def flow_matches_typed(dl) -> dict:
    typed = typed_dimensionless_flow()
    return {name: same_on_d(dl.flows[name], typed[name]) for name in typed}


def test_dimensionless_flow_against_typed_form():
    dl = rg.dimensionless(paper_model())
    assert flow_matches_typed(dl) == {"k": True, "P": True, "y": True}
    assert sp.expand(dl.d - (k * x**4 - 2 * P * x**2 + y)) == 0


def test_mutation_halved_dP_is_caught():
    """Halving dP/ds (the mutation that left every tier-1 test green before) fails the typed check."""
    dl = rg.dimensionless(paper_model())
    mutated = rg.DimensionlessFlow({**dl.flows, "P": dl.flows["P"] / 2}, dl.d, dl.subs)
    assert flow_matches_typed(mutated)["P"] is False


def test_mutation_in_loops_is_caught(monkeypatch):
    """Break one coefficient of the diagram sum in derive/loops.py: the pipeline refuses the model."""
    from derive import loops

    orig = loops._second_order_terms

    def broken(model, order=loops.ORDER):
        terms, record = orig(model, order)
        return [t * sp.Rational(11, 10) for t in terms], record  # -(1/2kT) -> -(11/20kT)

    monkeypatch.setattr(loops, "_second_order_terms", broken)
    loops.self_energy.cache_clear()
    try:
        with pytest.raises(ModelError, match="equal delta Y from the 2- and 3-point"):
            rg.check_vertex_consistency(paper_model().with_(name="mutated"))
    finally:
        loops.self_energy.cache_clear()


# ---------------------------------------------------------------- refused models
def test_inconsistent_cubic_vertex_is_refused(tmp_path, capsys):
    """Cubic vertex scaled by 3/2: delta Y/Y = -27 kT L^6/(128 pi D^2) (2-pt) vs -3 kT L^6/(32 pi D^2) (3-pt)."""
    from derive.__main__ import main

    f = tmp_path / "bad_model.py"
    f.write_text(
        "import sympy as sp\n"
        "from derive.model import paper_model, paper_vertices\n"
        "V3, V4 = paper_vertices(cubic_factor=sp.Rational(3, 2))\n"
        "MODEL = paper_model().with_(name='cubic-x1.5', cubic=V3)\n"
    )
    out = tmp_path / "out"
    assert main(["--model", str(f), "--out", str(out), "-q"]) == 2  # a refused model is bad input, as in shellbuckle
    assert not out.exists() or not any(out.iterdir())  # nothing written
    msg = capsys.readouterr().err
    assert "refused" in msg and "cubic-x1.5" in msg and "2- and 3-point" in msg
    assert "27*Lambda**6*Y*kT/(128*pi*D**2)" in msg and "3*Lambda**6*Y*kT/(32*pi*D**2)" in msg


def test_declaration_errors_name_the_model():
    from derive.model import Coupling

    m = paper_model()
    odd = m.with_(name="odd", couplings=m.couplings + (Coupling("c3", sp.Symbol("c3"), 3, sp.Symbol("c3"),
                                                                 (1, -1), False, value=sp.S.Zero),))
    with pytest.raises(ModelError, match="'odd'.*polynomial in q\\^2"):
        odd.validate()
    wrong_dim = m.with_(name="dim", couplings=m.couplings + (Coupling("s", sp.Symbol("s2"), 2, sp.Symbol("s2"),
                                                                      (1, 0), False, value=sp.S.Zero),))
    with pytest.raises(ModelError, match="dimension"):
        wrong_dim.validate()


# ---------------------------------------------------------------- built-in models, classical limits
def _minimize(f):
    u = np.exp(np.linspace(-4, 4, 400001))
    return float(np.min(f(u)))


@pytest.mark.parametrize("value", [0.0, 0.3, 2.0])
def test_classical_limits_of_builtin_models(value):
    from shellbuckle.models import builtin_names, load

    assert {"paper", "paper-frozen-projector", "substrate", "tension", "kappa6"} <= set(builtin_names())
    for name in ("paper", "paper-frozen-projector", "paper-asymmetric"):
        assert load(name).classical_pc_ratio() == pytest.approx(1.0, rel=1e-14)
    assert load("tension").classical_pc_ratio({"tension": value}) == pytest.approx(1 + value, rel=1e-14)
    assert load("substrate").classical_pc_ratio({"K": value}) == pytest.approx(math.sqrt(1 + value), rel=1e-14)
    # kappa6: p_c/p_c(0) = min_u (kappa6 u^2 + u + 1/u)/2, u = (q/q_el)^2
    got = load("kappa6").classical_pc_ratio({"kappa6": value})
    assert got == pytest.approx(_minimize(lambda u: (value * u**2 + u + 1 / u) / 2), rel=1e-9)


def test_generated_reduced_kernels_are_the_declared_kernels():
    """d = D_R/(Y/R0^2) of each model, typed here from its declaration."""
    from shellbuckle.models import load

    kk, PP, yy, xx = 0.7, 0.4, 0.9, 1.3
    paper_d = kk * xx**4 - 2 * PP * xx**2 + yy
    cases = {"paper": ({}, paper_d), "tension": ({"tension": 0.5}, paper_d + 2 * 0.5 * xx**2),
             "substrate": ({"K": 2.0}, paper_d + 2.0), "kappa6": ({"kappa6": 0.3}, paper_d + 0.3 * xx**6)}
    for name, (params, ref) in cases.items():
        m = load(name)
        fn = m.rg_module().reduced_kernel.py_func
        assert fn(kk, PP, yy, xx, *(m.resolve(params)[n] for n in m.parameters)) == pytest.approx(ref, rel=1e-14)


def test_models_command_and_bad_set(capsys):
    from shellbuckle.cli import main

    assert main(["models", "--json"]) == 0
    rows = {r["model"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["tension"]["parameters"]["tension"]["default"] == 1.0
    assert main(["pc", "--model", "tension", "--set", "tension=5000", "--tbar", "1", "--json"]) == 2
    err = capsys.readouterr().err
    assert "tension = 5000.0" in err and "[-0.9, 1000]" in err
    assert main(["pc", "--model", "tension", "--set", "sigma=1", "--tbar", "1", "--json"]) == 2
    assert "unknown" in capsys.readouterr().err


def test_tension_zero_temperature_limit_from_the_solver(capsys):
    """p_c(T -> 0)/p_c(0) = 1 + tension through `shellbuckle pc --model tension --set ...` (compiles once),
    and p_c(tension) = p_c,paper + tension at the same Tbar (the shift symmetry, through the whole solver)."""
    from shellbuckle.cli import main

    # at the threshold root the shift is exact to the root tolerance (the threshold -> 0 limit, through
    # each model's own stiff kernels, only to its error estimate ~1e-6: test_tension_dr_limit_...)
    args = ["--tbar", "1e-8", "--criterion", "kn", "--json", "--dr-method", "threshold"]
    assert main(["pc", "--model", "tension", "--set", "tension=0.5", *args]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert main(["pc", *args]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert rec["model"] == "tension" and rec["model_params"] == {"tension": 0.5}
    assert ref["model"] == "paper" and ref["model_params"] == {}
    assert rec["classical_pc_ratio"] == pytest.approx(1.5, rel=1e-14)
    # the paper's p_c(0) - p_c(T) ~ 0.11 Tbar^(1/5) (docs/notes/reproduction.md): ~3e-3 at 1e-8
    assert rec["pc_ratio"] == pytest.approx(1.5, abs=5e-3) and rec["pc_ratio"] < 1.5
    assert rec["pc_ratio"] - ref["pc_ratio"] == pytest.approx(0.5, abs=1e-8)


def test_tension_dr_limit_is_the_papers_plus_tension():
    """The threshold-free D_R limit (default) through the tension model's own stiff kernels
    (generated/models/tension/rg_stiff.py, tension bound): the shift symmetry p_c = p_c,paper +
    tension holds for the limit too, at Tbar = 1e-3 (touching regime; compiles one integrator)."""
    from dataclasses import replace

    from shellbuckle.models import load
    from shellbuckle.rg.criteria import critical_pressure
    from shellbuckle.rg.flow import Accuracy

    acc = Accuracy()
    ten = critical_pressure(1e-3, 1e8, "dr", acc, kernels=load("tension").kernels({"tension": 0.5}))
    ref = critical_pressure(1e-3, 1e8, "dr", acc)
    assert ten.method.startswith("limit: rodas4") and ten.stiff_flows > 0 and ten.converged
    assert ten.pc_ratio - ref.pc_ratio == pytest.approx(0.5, abs=1e-5)
    # the limit, not the threshold value (which is 3.1e-3 lower, docs/notes/models.md)
    thr = critical_pressure(1e-3, 1e8, "dr", replace(acc, dr_method="threshold"),
                            kernels=load("tension").kernels({"tension": 0.5}))
    assert ten.pc_ratio - thr.pc_ratio > 2e-3


# ---------------------------------------------------------------- a user's model
USER_MODEL = '''
"""A user's model: the paper's shell on a Winkler foundation of stiffness K Y/R0^2."""
import sympy as sp
from derive.model import (PAPER_VERTEX_TERMS, R0, Coupling, Parameter, ShellModel, Y, paper_couplings,
                          paper_vertices)

K = Parameter("K", 0.5, 0.0, 100.0, "foundation stiffness k R0^2/Y")
kf = sp.Symbol("k_f", nonnegative=True)
V3, V4 = paper_vertices()
MODEL = ShellModel(
    name="user-foundation",
    couplings=paper_couplings() + (Coupling("k_f", kf, 0, kf, (1, -4), False, value=K.symbol * Y / R0**2),),
    cubic=V3, quartic=V4, vertex_terms=PAPER_VERTEX_TERMS, parameters=(K,),
)
'''


def test_user_model_generates_and_solves(tmp_path):
    """python -m derive --model FILE --out DIR, then the unchanged solver: p_c -> sqrt(1 + K) as T -> 0,
    and at Tbar = 1 the foundation raises p_c above the paper's.  (Compiles one integrator.)"""
    from derive.__main__ import main as derive_main
    from shellbuckle.api import pc_record
    from shellbuckle.rg.flow import Accuracy

    f = tmp_path / "foundation.py"
    f.write_text(USER_MODEL)
    out = tmp_path / "foundation"
    assert derive_main(["--model", str(f), "--out", str(out), "-q"]) == 0
    assert derive_main(["--model", str(f), "--out", str(out), "--check", "-q"]) == 0
    assert sorted(p.name for p in out.glob("*.py")) == ["contract.py", "model.py", "pogorelov.py", "rg_flow.py",
                                                       "rg_stiff.py"]
    acc = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
    cold = pc_record("kn", 1e-10, 1e8, accuracy=acc, model=str(out), model_params={"K": 0.5})
    assert cold["model"] == "user-foundation" and cold["classical_pc_ratio"] == pytest.approx(math.sqrt(1.5))
    assert cold["pc_ratio"] == pytest.approx(math.sqrt(1.5), abs=3e-3)
    hot = pc_record("kn", 1.0, 1e8, accuracy=acc, model=str(out), model_params={"K": 0.5})
    ref = pc_record("kn", 1.0, 1e8, accuracy=acc)
    assert hot["pc_ratio"] > ref["pc_ratio"]


def test_tension_enters_only_through_sigma_minus_p_R0_over_2():
    """The vertices do not contain p, so the tension model's flow is the paper's with P -> P - tension:
    every margin, and hence p_c(T)/p_c(0) = p_c,paper(T)/p_c(0) + tension at every Tbar (docs/notes/models.md)."""
    from generated import rg_flow as paper
    from shellbuckle.models import load

    ten = load("tension").rg_module()
    rng = np.random.default_rng(7)
    for _ in range(20):
        kk, PP, yy, tau = rng.uniform(0.3, 1.5), rng.uniform(-1, 2), rng.uniform(0.3, 1.5), rng.uniform(-0.5, 3)
        xx, ss, tb = math.exp(rng.uniform(-2, 2)), rng.uniform(-2, 2), 10 ** rng.uniform(-2, 2)
        a = ten.flow_rhs.py_func(kk, PP, yy, xx, tb, tau)
        b = paper.flow_rhs.py_func(kk, PP - tau, yy, xx, tb)
        assert np.allclose(a, b, rtol=1e-12, atol=0)
        ma = ten.margins.py_func(ss, kk, PP, yy, tau)
        mb = paper.margins.py_func(ss, kk, PP - tau, yy)
        assert np.allclose(ma, mb, rtol=1e-12, atol=1e-15)


def test_equations_diff_against_the_print_shows_exactly_errata_1_and_2():
    """docs/equations/paper.md's comparison of whole expressions: only beta_kappa with the printed I_kappa1
    (erratum 1) and Eq. beta_kappaR (erratum 2) differ (the term-by-term rows: tests/test_derive_errors.py)."""
    from derive import printed
    from derive.equations import compare_printed, tex

    rows = compare_printed(paper_model(), printed)
    differing = {r.label: tex(r.difference) for r in rows if r.scope == "sum" and not r.agrees}
    assert set(differing) == {"eq:Ikappa1", "beta_kappaR"}
    assert r"\left(\Lambda - 1\right) \left(\Lambda + 1\right)" in differing["eq:Ikappa1"]  # the missing Lambda^2
    assert r"\left(Y_{R} - 1\right)" in differing["beta_kappaR"]  # Y_R where Y_R^2 belongs
    assert sum(r.agrees for r in rows) >= 10


def test_sweep_and_scene_take_a_model(tmp_path):
    """Sweep specs and scenes accept model/model_params; the paper's sweep points keep their ids."""
    from shellbuckle.scenes import Scene, run_scene
    from shellbuckle.sweep import SpecError, SweepSpec, compute_chunk

    axes = {"criterion": "kn", "tbar": 1.0, "gamma": 1e8}
    paper_spec = SweepSpec.from_dict({"axes": axes})
    spec = SweepSpec.from_dict({"axes": axes, "model": "tension", "model_params": {"tension": 0.5}})
    assert spec.model == "tension" and spec.model_params == {"tension": 0.5}
    assert spec.points()[0].point_id != paper_spec.points()[0].point_id
    assert paper_spec.points()[0].point_id == SweepSpec.from_dict({"axes": axes}).points()[0].point_id
    with pytest.raises(SpecError, match="tension = 5000.0"):
        SweepSpec.from_dict({"axes": axes, "model": "tension", "model_params": {"tension": 5000}})
    import dataclasses

    res = compute_chunk(spec.points(), (spec.barrier_model, tuple(spec.accuracy_cells())),
                        dataclasses.asdict(spec.accuracy), spec.barrier_model, spec.model, spec.model_params)
    assert res["errors"] == 0
    assert '""model"": ""tension""' in res["lines"][0] and '""model_params.tension"": 0.5' in res["lines"][0]
    assert ",1.22512114" in res["lines"][0]  # the paper's kn p_c(1) = 0.725121 + tension

    scene = Scene.from_dict({"shell": {"gamma": 1e8, "nu": 0.3}, "conditions": {"tbar": 1.0},
                             "effects": {"renormalization": ["kn"]}, "outputs": ["pc"],
                             "model": "tension", "model_params": {"tension": 0.5}}, bare_numbers="si")
    r = run_scene(scene)
    pc = {e.criterion: e.pc_ratio for e in r.critical_pressures}
    # the paper's kn p_c(Tbar = 1) = 0.725121 (docs/notes/models.md) plus the tension
    assert pc["kn"] == pytest.approx(0.725121 + 0.5, abs=2e-6)
    assert r.parameters["model"] == "tension"


@pytest.mark.parametrize("name, g_star, eta", [
    ("paper-asymmetric", 64 * pi / 15, sp.Rational(4, 5)),
    # frozen: [q P^T(k) (k + q/2)] = q^2 sin^2/2 exactly, while the full P^T(k - q/2) has q-linear parts
    # that add to the q^4 term: the derived flat-plate loop of beta_kappa is 1/4 of the paper's, eta = 1/2
    ("paper-frozen-projector", 32 * pi / 3, sp.Rational(1, 2)),
])
def test_flat_plate_limit_of_the_paper_variants(name, g_star, eta):
    """R0 -> infinity at p = 0 (flat membrane, g = kT Y/(kappa^2 Lambda^2)): the routing changes only
    curved-shell terms (g* = 64 pi/15, eta = 4/5 as for the paper); the frozen projector does not
    have the flat membrane's one-loop limit (docs/notes/models.md)."""
    from derive import loops
    from derive.model import R0, Lam, Y, kappa, kT, p, zeta_f
    from derive.models import BUILTIN

    fl = rg.flow(BUILTIN[name]())
    Dflat = kappa * Lam**4 + Y / R0**2
    bk = sp.limit(fl.betas["kappa"].subs({p: 0, zeta_f: 1, loops.D0: Dflat}), R0, sp.oo)
    bY = sp.limit(fl.betas["Y"].subs({p: 0, zeta_f: 1, loops.D0: Dflat}), R0, sp.oo)
    g = sp.Symbol("g", positive=True)
    sub = {kT: g * kappa**2 * Lam**2 / Y}
    fixed = [r for r in sp.solve(sp.expand((bY / Y - 2 * bk / kappa).subs(sub) * g), g) if r != 0]
    assert len(fixed) == 1 and sp.simplify(fixed[0] - g_star) == 0
    assert sp.simplify((bk / kappa).subs(sub).subs(g, fixed[0])) == eta


@pytest.mark.parametrize("tamper, must", [
    ("edit", "rg_stiff.py does not match its contract.py"),
    ("mix", "rg_flow.py does not match its contract.py"),
    ("no-contract", "has no contract.py"),
])
def test_a_model_folder_not_from_one_derivation_is_refused(tamper, must, tmp_path):
    """shellbuckle.models.load checks a folder's files against its contract.py (the digests derive wrote):
    an edited file, a file from another model's derivation, or a folder without a contract is bad input."""
    import shutil

    from shellbuckle.errors import InputError
    from shellbuckle.models import BUILTIN_DIR, load

    folder = tmp_path / "tension"
    shutil.copytree(BUILTIN_DIR / "tension", folder, ignore=shutil.ignore_patterns("__pycache__"))
    assert load(str(folder)).name == "tension"
    if tamper == "edit":
        f = folder / "rg_stiff.py"
        f.write_text(f.read_text().replace("ORDER = 4", "ORDER = 3"))
    elif tamper == "mix":
        shutil.copy(BUILTIN_DIR / "substrate" / "rg_flow.py", folder / "rg_flow.py")
    else:
        (folder / "contract.py").unlink()
    with pytest.raises(InputError, match=re.escape(must)):
        load(str(folder))


def test_sweep_and_run_commands_take_model_and_set(tmp_path, capsys):
    """`shellbuckle sweep|run --model NAME --set k=v` override the file's model (issue 22: every command)."""
    import csv
    import json

    from shellbuckle.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text('[axes]\ncriterion = "kn"\ntbar = [1.0]\ngamma = [1e8]\n')
    rows = {}
    for name, extra in (("paper", []), ("tension", ["--model", "tension", "--set", "tension=0.5"])):
        out = tmp_path / f"{name}.csv"
        assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress", *extra]) == 0
        rows[name] = next(csv.DictReader(out.open()))
    assert float(rows["tension"]["pc_ratio"]) == pytest.approx(float(rows["paper"]["pc_ratio"]) + 0.5, abs=2e-6)
    assert "tension" in rows["tension"]["extra"] and "tension" not in rows["paper"]["extra"]
    # --set alone updates the file's parameters
    spec2 = tmp_path / "t.toml"
    spec2.write_text('model = "tension"\n' + spec.read_text() + '[model_params]\ntension = 0.5\n')
    out = tmp_path / "t.csv"
    assert main(["sweep", str(spec2), "--out", str(out), "--workers", "1", "--no-progress", "--set", "tension=1"]) == 0
    assert float(next(csv.DictReader(out.open()))["pc_ratio"]) == pytest.approx(float(rows["paper"]["pc_ratio"]) + 1,
                                                                                abs=2e-6)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "x.csv"), "--set", "nope=1"]) == 2

    scene = tmp_path / "sc.toml"
    scene.write_text('outputs = ["pc"]\n[shell]\ngamma = 1e8\nnu = 0.3\n[conditions]\ntbar = 1.0\n[effects]\n'
                     'renormalization = ["kn"]\n')
    capsys.readouterr()
    assert main(["run", str(scene), "--json", "--model", "tension", "--set", "tension=0.5"]) == 0
    sc = json.loads(capsys.readouterr().out)["scenes"][0]
    assert sc["parameters"]["model"] == "tension" and sc["parameters"]["model_params"] == {"tension": 0.5}
    (kn,) = sc["critical_pressures"]
    assert kn["shell_model"] == "tension" and kn["pc_ratio"] == pytest.approx(0.725121 + 0.5, abs=2e-6)
