"""Scenes: material relations, units, validation, what is computed (and only that), the run command."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import pytest

from shellbuckle import cli
from shellbuckle import scenes as sc
from shellbuckle.api import pc_record
from shellbuckle.rg import criteria
from shellbuckle.rg import flow as _flow
from shellbuckle.rg.flow import Accuracy
from shellbuckle.scenes import units

LOOSE = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
KT300 = sc.K_B * 300.0


def scene_dict(**over):
    """A physical scene (plain SI numbers) with loose accuracy; over = {section: {key: value}} or top-level keys."""
    d = {
        "name": "t",
        "shell": {"kappa": 1.8e-19, "Y": 0.12, "R0": 0.5e-6, "nu": 1 / 3},
        "conditions": {"temperature": 310.0, "ln_time_ratio": 1.0},
        "effects": {"renormalization": ["dr"]},
        "outputs": ["pc"],
        "accuracy": {"rtol": 1e-8, "atol": 1e-10, "p_tol": 1e-8},
    }
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k] = {**d[k], **v}
        else:
            d[k] = v
    for sec in ("shell", "conditions"):  # None removes a key
        d[sec] = {k: v for k, v in d[sec].items() if v is not None}
    return d


def loose(scene):
    return dataclasses.replace(scene, accuracy=LOOSE)


# ----------------------------------------------------------------------------- material relations


def test_material_relations_against_the_papers_second_forms():
    E, h, R0, nu = 0.1e9, 1e-9, 10e-6, 1 / 3
    s = sc.Shell.from_material(E, h, R0, nu)
    c = 12 * (1 - nu**2)
    assert s.kappa == pytest.approx(E * h**3 / c, rel=1e-14)
    assert s.Y == pytest.approx(E * h, rel=1e-14)
    assert s.gamma == pytest.approx(c * (R0 / h) ** 2, rel=1e-12)  # Eq. eq:FvK, second form
    assert s.pc0 == pytest.approx(4 * E * h**2 / (R0**2 * math.sqrt(c)), rel=1e-12)  # Eq. eq:pcb, second form
    assert s.pc0 == pytest.approx(4 * s.Y / R0 / math.sqrt(s.gamma), rel=1e-12)  # third form
    # Eq. eq:lel: pi (kappa R0^2/Y)^(1/4) = pi R0 gamma^(-1/4) = pi sqrt(R0 h)/(12(1-nu^2))^(1/4); the middle form
    # printed in the paper, 12^(1/4) pi (1-nu^2)^(-1/4) sqrt(R0 h), is sqrt(12) too large (erratum, docs/reference/scenes.md)
    assert s.l_el == pytest.approx(math.pi * (s.kappa * R0**2 / s.Y) ** 0.25, rel=1e-12)
    assert s.l_el == pytest.approx(math.pi * math.sqrt(R0 * h) / c**0.25, rel=1e-12)
    printed = 12**0.25 * math.pi / (1 - nu**2) ** 0.25 * math.sqrt(R0 * h)
    assert printed / s.l_el == pytest.approx(math.sqrt(12), rel=1e-12)


def test_capsule_tbar_is_not_the_papers_400_but_its_scaling_is():
    s = sc.Shell.from_material(0.1e9, 1e-9, 10e-6, 1 / 3)
    scaling = s.tbar_scaling(300.0)
    assert scaling == pytest.approx(KT300 * 10e-6 / (0.1e9 * 1e-36), rel=1e-12)
    assert 380 < scaling < 450  # "Tbar ~ 400" of the Conclusions
    # the definition Tbar = kT sqrt(gamma)/kappa = (12(1-nu^2))^(3/2) kT R0/(E h^4)
    assert s.tbar(300.0) == pytest.approx((12 * (1 - 1 / 9)) ** 1.5 * scaling, rel=1e-12)
    assert 1.4e4 < s.tbar(300.0) < 1.5e4


def test_default_scenes_parameters():
    scenes = {s.name: s for s in sc.default_scenes()}
    assert list(scenes) == list(sc.DEFAULT_SCENES)
    rbc, bac = scenes["red_blood_cell"], scenes["gram_negative_bacterium"]
    # Tbar = kT sqrt(Y) R0/kappa^(3/2), written out independently
    assert rbc.tbar == pytest.approx(sc.K_B * 310 * math.sqrt(24e-6) * 3.9e-6 / 2e-19**1.5, rel=1e-12)
    assert 1e3 < rbc.gamma < 1e4 and 0.5 < rbc.tbar < 2  # kappa = 50 kT lies below the paper's "2-40"
    assert 4 < bac.tbar < 16  # the paper's "~8"
    flicker = scenes["red_blood_cell_flicker"]  # kappa = 4e-20 J: inside the paper's "2-40"
    assert flicker.tbar == pytest.approx(rbc.tbar * (2e-19 / 4e-20) ** 1.5, rel=1e-12) and 2 < flicker.tbar < 40
    assert bac.shell.Y == pytest.approx(0.12) and bac.shell.kappa == pytest.approx(1.8e-19, rel=1e-12)


# ----------------------------------------------------------------------------- units


def test_quantities_with_units_and_plain_si_numbers():
    assert sc.quantity("R0", "10 um") == pytest.approx(1e-5)
    assert sc.quantity("R0", "10 µm") == pytest.approx(1e-5)
    assert sc.quantity("E", "0.1 GPa") == pytest.approx(1e8)
    assert sc.quantity("Y", "24 uN/m") == pytest.approx(24e-6)
    assert sc.quantity("kappa", "50 k_B * 300 K") == pytest.approx(50 * KT300)
    assert sc.quantity("temperature", "27 degC") == pytest.approx(300.15)
    assert sc.quantity("pressure", "1 kPa") == pytest.approx(1e3)
    assert sc.quantity("R0", 1e-5) == 1e-5  # Python callers: SI
    ureg = sc.unit_registry()
    assert sc.quantity("h", ureg.Quantity(2, "nm")) == pytest.approx(2e-9)


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("h", "1 kg", ["h", "1 kg", "[length]"]),
        ("E", "3 N/m", ["E", "3 N/m", "[pressure]"]),
        ("temperature", "3 foo", ["temperature", "3 foo"]),
        ("R0", "1 ++", ["R0", "1 ++"]),
        ("R0", "nan m", ["R0", "finite"]),
    ],
)
def test_wrong_units_name_field_value_and_dimension(field, value, words):
    with pytest.raises(sc.SceneError) as ei:
        sc.quantity(field, value)
    for w in words:
        assert w in str(ei.value)


def test_scene_files_need_units(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[shell]\nkappa = "1e-19 J"\nY = "0.1 N/m"\nR0 = 1e-6\n[conditions]\ntemperature = "300 K"\n'
                 '[effects]\nactivation = "num"\n')
    with pytest.raises(sc.SceneError, match=r"R0 = 1e-06 has no unit.*\[length\]"):
        sc.Scene.from_toml(p)


def test_pressure_ranges():
    d = scene_dict(conditions={"pressure": {"start": 100.0, "stop": 1000.0, "num": 3, "log": True}})
    s = sc.Scene.from_dict(d)
    assert s.conditions.pressures == pytest.approx((100.0, 316.227766, 1000.0))
    assert s.p_ratios[1] == pytest.approx(316.227766 / s.shell.pc0)


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "over, words",
    [
        ({"shell": {"nu": 1.2}}, ["nu = 1.2", "(-1, 1)"]),
        ({"shell": {"nu": -1.0}}, ["nu = -1.0", "(-1, 1)"]),
        ({"shell": {"Y": -0.1}}, ["Y = -0.1", "(0, inf)"]),
        ({"shell": {"kappa": 0.0}}, ["kappa = 0", "(0, inf)"]),
        ({"shell": {"R0": -1e-6}}, ["R0 = -1e-06", "(0, inf)"]),
        ({"conditions": {"temperature": -3.0}}, ["temperature = -3", "(0, inf)"]),
        ({"shell": {"E": 1e8, "h": 2e-6, "R0": 1e-6, "kappa": None}}, ["shell"]),
        ({"shell": {"colour": "red"}}, ["colour", "valid keys", "kappa"]),
        ({"effects": {"activation": "nmu"}}, ["nmu", "num, app, pogorelov, simulate"]),
        ({"colour": "red"}, ["colour", "valid keys", "shell"]),
        ({"outputs": ["pc", "barrier"]}, ["barrier", "effects.activation"]),
        ({"conditions": {"ln_time_ratio": -1.0}}, ["ln_time_ratio = -1.0", "[0, 10000]"]),
        ({"conditions": {"time_ratio": 0.5, "ln_time_ratio": None}}, ["time_ratio = 0.5", "[1, inf)"]),
        ({"accuracy": {"rtol": 1.0}}, ["accuracy.rtol", "allowed range"]),
        ({"shell": {"gamma": 50.0, "kappa": None}}, ["shell"]),
    ],
)
def test_bad_input_names_field_value_and_range(over, words):
    d = scene_dict(**over)
    with pytest.raises(sc.SceneError) as ei:
        sc.Scene.from_dict(d)
    for w in words:
        assert w in str(ei.value), str(ei.value)


def test_thick_shell_rejected():
    with pytest.raises(sc.SceneError, match=r"h = 2e-06 m outside the allowed range \(0, R0 = 1e-06 m\)"):
        sc.Shell.from_material(1e8, 2e-6, 1e-6)


def test_dimensionless_scene_rules():
    base = {"shell": {"gamma": 1e6}, "effects": {"activation": "num"}, "outputs": ["pc"]}
    s = sc.Scene.from_dict({**base, "conditions": {"tbar": 3.0, "p_ratio": 0.5}})
    assert s.tbar == 3.0 and s.p_ratios == (0.5,)
    with pytest.raises(sc.SceneError, match="p_ratio"):
        sc.Scene.from_dict({**base, "conditions": {"tbar": 3.0, "pressure": 10.0}})
    with pytest.raises(sc.SceneError, match="tbar"):
        sc.Scene.from_dict({**base, "conditions": {"temperature": 300.0}})
    with pytest.raises(sc.SceneError, match=r"gamma = 50.0 is outside the allowed range \(97.4091, 1e\+16\]"):
        sc.Scene.from_dict({**base, "shell": {"gamma": 50.0}, "conditions": {"tbar": 3.0}})


def test_warnings_small_gamma_and_nu_beyond_the_fit():
    s = sc.Scene.from_dict({"shell": {"gamma": 500.0, "nu": 0.7}, "conditions": {"tbar": 2.0},
                            "effects": {"activation": ["num"]}, "outputs": ["pc"]})
    with pytest.warns(sc.SceneWarning) as rec:
        r = s.run()
    msgs = [str(w.message) for w in rec]
    assert any("gamma = 500" in m and "1e3" in m for m in msgs)
    assert any("nu = 0.7" in m and "nu <= 0.5" in m for m in msgs)
    assert r.warnings == msgs  # once each, not repeated by barrier.check_nu
    p = sc.Scene.from_dict({"shell": {"gamma": 1e6, "nu": 0.7}, "conditions": {"tbar": 2.0},
                            "effects": {"activation": ["pogorelov"]}, "outputs": ["pc"]})
    assert p.check() == []  # a(nu) of the Pogorelov model is not a fit


# ----------------------------------------------------------------------------- only what is asked for


def test_activation_only_scene_integrates_no_flow(monkeypatch):
    def no_flow(*a, **k):
        raise AssertionError("a flow was integrated")

    monkeypatch.setattr(_flow, "run", no_flow)
    s = sc.Scene.from_dict(scene_dict(effects={"renormalization": [], "activation": ["num", "app", "pogorelov"]},
                                      conditions={"pressure": 1000.0}, outputs=["pc", "barrier", "kramers_time"]))
    r = s.run()
    assert r.cost.flows == 0 and r.cost.rhs_evaluations == 0
    assert [e.criterion for e in r.critical_pressures] == ["activation-num", "activation-app", "activation-pogorelov"]
    assert r.cost.activation_solves == 3 and r.cost.barrier_evaluations == 3
    assert all(e.flows == 0 for e in r.critical_pressures)


def test_one_criterion_computes_only_that_one(monkeypatch):
    called = []
    inner = criteria.critical_pressure

    def spy(tbar, gamma, criterion="dr", *a, **k):
        called.append(criterion)
        acc = a[0] if a else k.get("accuracy")
        p_tols.append(None if acc is None else acc.p_tol)
        return inner(tbar, gamma, criterion, *a, **k)

    p_tols = []

    monkeypatch.setattr(criteria, "critical_pressure", spy)
    # barrier.combined binds the name at import: patch it there too, whichever test imported it first
    from shellbuckle.barrier import combined

    monkeypatch.setattr(combined, "critical_pressure", spy)
    r = sc.Scene.from_dict(scene_dict()).run()
    assert called == ["dr"]
    e = r.critical_pressures[0]
    assert r.cost.flows == e.flows > 0 and r.cost.rhs_evaluations == e.rhs_evaluations > 0
    assert r.cost.computed == ["pc:dr"]
    # the combined criterion reuses the dr result of the same scene: dr at the scene's accuracy once (the RG row);
    # the one other dr root is combined-dr's q* drift estimate, a bracket 100x wider (barrier.combined)
    called.clear()
    p_tols.clear()
    r = sc.Scene.from_dict(scene_dict(effects={"combination": ["combined-dr"]})).run()
    assert called == ["dr", "dr"] and p_tols == [LOOSE.p_tol, 100 * LOOSE.p_tol]
    assert r.cost.flows == sum(e.flows for e in r.critical_pressures)


def test_costs_add_up_and_match_the_records():
    s = sc.Scene.from_dict(scene_dict(effects={"renormalization": ["dr", "kn"], "activation": ["num"]}))
    r = s.run()
    rec = {c: pc_record(c, s.tbar, s.gamma, accuracy=LOOSE) for c in ("dr", "kn")}
    for e in r.critical_pressures[:2]:
        assert e.pc_ratio == pytest.approx(rec[e.criterion]["pc_ratio"], abs=1e-12)
        assert e.flows == rec[e.criterion]["flows"] and e.rhs_evaluations == rec[e.criterion]["nfev"]
    assert r.cost.flows == sum(e.flows for e in r.critical_pressures)


# ----------------------------------------------------------------------------- physics of the outputs


def test_barrier_at_the_activation_pressure_is_ln_time_ratio_kT():
    L = math.log(1e3)
    s = sc.Scene.from_dict(scene_dict(effects={"renormalization": [], "activation": ["app"]},
                                      conditions={"time_ratio": 1e3, "ln_time_ratio": None}))
    pc = s.run().critical_pressures[0].pc_ratio
    for x, below in ((pc * (1 - 1e-6), False), (pc * (1 + 1e-6), True)):
        d = scene_dict(effects={"renormalization": [], "activation": ["app"]}, outputs=["barrier", "kramers_time"],
                       conditions={"time_ratio": 1e3, "p_ratio": x, "ln_time_ratio": None})
        b = sc.Scene.from_dict(d).run().barriers[0]
        assert b.F_B_over_kT == pytest.approx(L, rel=1e-4)
        assert b.kramers_time_ratio == pytest.approx(math.exp(b.F_B_over_kT), rel=1e-12)
        assert b.buckles_within_t_exp is below
        assert b.F_B_J == pytest.approx(b.F_B_over_kT * sc.K_B * 310.0, rel=1e-12)
        assert b.F_B_J == pytest.approx(b.F_B_over_YR0sq * 0.12 * 0.25e-12, rel=1e-12)


def test_flow_output_buckles_above_the_dr_pressure_only():
    s = sc.Scene.from_dict(scene_dict())
    pc = s.run().critical_pressures[0].pc_ratio
    d = scene_dict(conditions={"p_ratio": [pc - 0.02, pc + 0.02]}, outputs=["flow"])
    r = sc.Scene.from_dict(d).run()
    assert r.critical_pressures == [] and r.cost.flows == 2
    below, above = r.flows
    assert not below.buckled and below.status == "end" and below.q_end_over_q_el == pytest.approx(
        math.pi * s.gamma**-0.25)
    assert above.buckled
    assert len(below.x) <= sc.FLOW_POINTS + 1 and below.x[0] > below.x[-1]


def test_lengths_in_metres():
    s = sc.Scene.from_dict(scene_dict(outputs=["pc", "q_star", "l_star"]))
    e = s.run().critical_pressures[0]
    assert e.l_star_m == pytest.approx(math.pi / e.q_star_per_m, rel=1e-12)
    assert e.l_star_over_R0 == pytest.approx(e.l_star_m / 0.5e-6, rel=1e-12)
    assert e.pc_Pa == pytest.approx(e.pc_ratio * s.shell.pc0, rel=1e-12)


# ----------------------------------------------------------------------------- command line


def test_cli_bad_scene_exits_2_with_message(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('[shell]\nE = "0.1 GPa"\nh = "1 kg"\nR0 = "10 um"\n[conditions]\ntemperature = "300 K"\n'
                 '[effects]\nrenormalization = "dr"\n')
    assert cli.main(["run", str(p)]) == 2
    err = capsys.readouterr().err
    assert "h = '1 kg'" in err and "[length]" in err and "Traceback" not in err
    assert cli.main(["run", str(tmp_path / "missing.toml")]) == 2


def test_cli_json_one_document(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('outputs = ["pc", "barrier", "kramers_time"]\n[shell]\ngamma = 1e6\n[conditions]\ntbar = 5.0\n'
                 'p_ratio = [0.2, 0.5]\n[effects]\nactivation = ["num", "pogorelov"]\n')
    assert cli.main(["run", "--json", str(p)]) == 0
    doc = json.loads(capsys.readouterr().out)
    (res,) = doc["scenes"]
    assert res["cost"]["flows"] == 0 and len(res["barriers"]) == 4
    assert {e["criterion"] for e in res["critical_pressures"]} == {"activation-num", "activation-pogorelov"}


def test_cli_default_scenes_table(capsys, monkeypatch):
    real = sc.default_scenes
    monkeypatch.setattr(sc, "default_scenes", lambda: [loose(s) for s in real()])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cli.main(["run"]) == 0
    out = capsys.readouterr().out
    for name in sc.DEFAULT_SCENES:
        assert f"== {name}" in out
    assert "p_c/p_c(0)" in out and "F_B/kT" in out and "t_B/tau" in out


def test_without_pint_units_fail_clearly_and_si_numbers_still_work(monkeypatch):
    import sys

    monkeypatch.setattr(units, "_UREG", None)
    monkeypatch.setitem(sys.modules, "pint", None)  # import pint -> ImportError
    with pytest.raises(sc.SceneError, match=r"need pint: pip install 'shellbuckle\[units\]'"):
        sc.quantity("R0", "10 um")
    assert sc.Scene.from_dict(scene_dict()).gamma == pytest.approx(0.12 * 0.25e-12 / 1.8e-19)


def test_kramers_time_in_seconds_with_tau():
    d = scene_dict(effects={"renormalization": [], "activation": ["num"]}, outputs=["kramers_time"],
                   conditions={"t_exp": 1.0, "tau": 1e-6, "pressure": 1000.0, "ln_time_ratio": None})
    s = sc.Scene.from_dict(d)
    assert s.conditions.ln_time_ratio == pytest.approx(math.log(1e6))
    b = s.run().barriers[0]
    assert b.kramers_time_s == pytest.approx(1e-6 * math.exp(b.F_B_over_kT), rel=1e-12)
    assert b.buckles_within_t_exp is (b.kramers_time_s <= 1.0)


def test_the_scenes_package_neither_prints_nor_imports_the_command_layer():
    """cli -> scenes: no module of shellbuckle.scenes (but the python -m shim) imports shellbuckle.cli, parses argv,
    prints or defines a command; the built-in scenes are package data under scenes/data/."""
    import ast
    import pathlib

    root = pathlib.Path(sc.__file__).parent
    for path in sorted(root.glob("*.py")):
        if path.name == "__main__.py":
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("shellbuckle.cli"), path.name
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("shellbuckle.cli") for a in node.names), path.name
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id != "print", f"{path.name}:{node.lineno} prints"
            if isinstance(node, ast.FunctionDef):
                assert node.name != "add_cli" and not node.name.startswith("cmd_"), path.name
            assert not (isinstance(node, ast.Attribute) and node.attr == "argv"), path.name
    assert [p.parent.name for p in sc.default_scene_paths()] == ["data"] * len(sc.DEFAULT_SCENES)
    assert [p.name[:-5] for p in sc.default_scene_paths()] == list(sc.DEFAULT_SCENES)
