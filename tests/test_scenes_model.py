"""A scene with a model computes its closed-surface rows with that model (issue 22): the "simulate" barrier row is
axisym.barrier of the model at p/p_c(model), the simulate activation root moves with the model, the 3D saddle gets the
model and the converted pressure, a model the closed-surface solvers refuse (kappa6) gives refused rows naming why,
and the thermal simulation runs the model's shell (tests/test_thermal_model.py)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from shellbuckle import api
from shellbuckle.barrier import axisym
from shellbuckle.models import load
from shellbuckle.scenes import Scene, run_scene

RBC = Path(__file__).resolve().parents[1] / "shellbuckle" / "scenes" / "data" / "red_blood_cell.toml"
TAU = 0.5  # tension tau = sigma R0/(2 sqrt(kappa Y)): classical p_c = (1 + tau) p_c(0)


def _scene(tmp_path, activation, model=None, params=None) -> Scene:
    """The red blood cell scene (gamma ~ 1.8e3, Tbar ~ 0.9) copied into tmp with only the given activation models,
    outputs pc and barrier, p = 0.5 Pa (p/p_c(0) ~ 0.87), and the model."""
    text = RBC.read_text()
    head, _ = text.split("[effects]")
    head = head.replace('outputs = ["pc", "q_star", "l_star", "barrier", "kramers_time"]', 'outputs = ["pc", "barrier"]')
    head = head.replace('pressure = "0.3 Pa"', 'pressure = "0.5 Pa"')
    if model is not None:
        head = head.replace('outputs = ["pc", "barrier"]', f'outputs = ["pc", "barrier"]\nmodel = "{model}"')
    assert 'outputs = ["pc", "barrier"]' in head and '"0.5 Pa"' in head
    text = head + "[effects]\nactivation = " + repr(list(activation)).replace("'", '"') + "\n"
    if params:
        text += "[model_params]\n" + "".join(f"{k} = {v!r}\n" for k, v in params.items())
    p = tmp_path / f"scene_{model or 'paper'}.toml"
    p.write_text(text)
    return Scene.from_toml(p)


def _row(res, criterion):
    (e,) = [e for e in res.critical_pressures if e.criterion == criterion]
    return e


def _h(scene, y):
    """F_B/kT - ln(t_exp/tau) of the tension shell at p/p_c(model) = y (the activation root's function)."""
    b = axisym.barrier(scene.gamma, scene.shell.nu, y, model="tension", model_params={"tension": TAU})
    return b.F_B_over_YR2 * scene.gamma**1.5 / scene.tbar - scene.conditions.ln_time_ratio


def test_tension_scene_simulate_rows_are_the_models_axisymmetric_shell(tmp_path):
    s = _scene(tmp_path, ["simulate", "pogorelov"], "tension", {"tension": TAU})
    scale = load("tension").classical_pc_ratio({"tension": TAU})
    assert scale == pytest.approx(1.0 + TAU, rel=1e-12)  # the units of docs/reference/models.md
    res = run_scene(s)
    b, pog = res.barriers
    x = b.p_ratio  # p/p_c(0) of the scene's 0.5 Pa
    assert x == pytest.approx(0.5 / s.shell.pc0, rel=1e-12)
    ref = axisym.barrier(s.gamma, s.shell.nu, x / scale, model="tension", model_params={"tension": TAU})
    assert b.F_B_over_YR0sq == ref.F_B_over_YR2 and b.error_estimate_over_YR0sq == ref.error_estimate
    assert b.p_over_pc_model == pytest.approx(x / scale, rel=1e-15)
    paper = axisym.barrier(s.gamma, s.shell.nu, x)  # what the scene computed before: the paper's shell at x
    assert abs(b.F_B_over_YR0sq - paper.F_B_over_YR2) > 10 * (ref.error_estimate + paper.error_estimate)
    assert b.trusted and "paper_component" not in b.flags
    assert b.shell_model == "tension" and b.model_params == {"tension": TAU}
    assert b.components == {"axisymmetric shell energy": "tension"}

    # the model's own Pogorelov barrier at the same converted pressure (api.barrier with shell_model), not the fit
    ref = api.barrier(x / scale, s.gamma, s.shell.nu, "pogorelov", tbar=s.tbar, shell_model="tension",
                      model_params={"tension": TAU})
    assert pog.F_B_over_YR0sq == ref.F_B_over_YR0sq and "paper_component" not in pog.flags
    assert pog.F_B_over_YR0sq != api.barrier(x, s.gamma, s.shell.nu, "pogorelov").F_B_over_YR0sq
    assert pog.components == {"Pogorelov barrier": "tension"}

    act = _row(res, "activation-simulate")
    assert act.trusted and "paper_component" not in act.flags and "'tension'" in act.note
    assert act.components == {"axisymmetric shell energy": "tension"}
    y = act.pc_ratio / scale  # the root in the solver's unit: F_B/kT = ln(t_exp/tau) changes sign across it
    assert _h(s, y - 2e-4) > 0.0 > _h(s, y + 2e-4)

    p_act = _row(run_scene(_scene(tmp_path, ["simulate"])), "activation-simulate")
    assert p_act.components == {"axisymmetric shell energy": "paper"} and p_act.shell_model == "paper"
    assert abs(act.pc_ratio - p_act.pc_ratio) > 1e-2  # the model moves the activation p_c (brent: 1e-4)


def test_kappa6_scene_refuses_the_closed_surface_rows_by_name(tmp_path):
    s = _scene(tmp_path, ["simulate", "saddle", "num"], "kappa6", {"kappa6": 0.1})
    res = run_scene(s)
    refused = [_row(res, "activation-simulate"), _row(res, "activation-saddle")]
    refused += [b for b in res.barriers if b.model in ("simulate", "saddle")]
    assert len(refused) == 4
    for e in refused:
        answer = e.pc_ratio if hasattr(e, "pc_ratio") else e.F_B_over_YR0sq
        assert answer is None and not e.trusted and "no_answer" in e.flags
        assert e.note.startswith("refused:") and "kappa_6" in e.note and "surface" in e.note
        assert list(e.components.values()) == ["kappa6"]
    # the paper's fit is not refused but flagged: its component says "paper"
    for e in (_row(res, "activation-num"), *[b for b in res.barriers if b.model == "num"]):
        assert e.components == {"barrier fit num": "paper"} and "paper_component" in e.flags and not e.trusted
    assert res.exit_code() != 0


class _Called(RuntimeError):
    pass


@pytest.mark.parametrize("model, params", [("tension", {"tension": TAU}), (None, None)])
def test_saddle_rows_get_the_model_and_p_over_pc_model(tmp_path, monkeypatch, model, params):
    """The 3D saddle (minutes per search) is replaced by a spy: the scene passes the model and p/p_c(model) (the
    paper's scene: p/p_c(0) and no model keyword, its call as before); the spy's failure makes the rows failures."""
    from shellbuckle.shell3d import records

    calls = []

    def spy(name):
        def f(*args, **kw):
            calls.append((name, args, kw))
            raise _Called(f"spy {name}")
        return f

    monkeypatch.setattr(records, "barrier_record", spy("barrier_record"))
    monkeypatch.setattr(records, "saddle_barrier", spy("saddle_barrier"))
    s = _scene(tmp_path, ["saddle"], model, params)
    res = run_scene(s)
    x = res.barriers[0].p_ratio
    scale = 1.0 + TAU if model else 1.0
    (rec_call,) = [c for c in calls if c[0] == "barrier_record"]
    act_calls = [c for c in calls if c[0] == "saddle_barrier"]
    assert len(act_calls) == 1  # the activation root's first evaluation, then the row failed
    assert rec_call[1][3] == pytest.approx(x / scale, rel=1e-15)
    expect = {"model": "tension", "model_params": {"tension": TAU}} if model else {}
    assert rec_call[2] == expect and {k: act_calls[0][2][k] for k in expect} == expect
    if model is None:
        assert act_calls[0][2] == {}
    assert 0.02 <= act_calls[0][1][2] <= 0.97  # the activation bracket lives in p/p_c(model)
    assert _row(res, "activation-saddle").pc_ratio is None and "spy saddle_barrier" in _row(res, "activation-saddle").note
    assert res.barriers[0].F_B_over_YR0sq is None and "spy barrier_record" in res.barriers[0].note
    assert res.barriers[0].components == {"3D shell energy": model or "paper"}


def test_thermal_simulation_of_another_model_runs_its_shell(monkeypatch):
    """The scene's thermal simulation runs the model's shell (shellbuckle.simulate.scene.thermal_pc takes the model;
    tests/test_thermal_model.py checks what it does with it): the record is not paper_component, names the model and
    reaches thermal_pc with it.  thermal_pc (minutes) is replaced by a stub; only the routing is checked."""
    from shellbuckle.simulate import scene as sim

    seen = []

    def stub(gamma, tbar, nu, model=None, model_params=None):
        seen.append((model, model_params))
        return {"pc_ratio": 0.9, "error": 0.01, "steps": 10, "n_vertices": 642, "edges_per_l_el": 3.0,
                "min_edges_per_l_el": 2.0, "resolved": True, "mesh_strain": 0.0, "crumpled": False, "flags": [],
                "pc0_mesh_ratio": 1.0, "note": "stub"}

    monkeypatch.setattr(sim, "thermal_pc", stub)
    paper = api.pc_record("simulation", 1.0, 1e4)
    tension = api.pc_record("simulation", 1.0, 1e4, model="tension", model_params={"tension": TAU})
    assert seen == [(None, None), ("tension", {"tension": TAU})]
    assert "paper_component" not in paper["flags"] and "paper_component" not in tension["flags"]
    assert tension["trusted"] and "pc_over_pc_model" in tension
    assert tension["model"] == "tension" and math.isclose(tension["classical_pc_ratio"], 1.0 + TAU)


def test_substrate_scene_activation_passes_the_dimple_onset(monkeypatch):
    """Below a substrate's dimple onset the axisymmetric shell has no barrier (axisym.NoDimpleState): the simulated
    activation root brackets from the onset (axisym.dimple_onset) instead of failing.  At Tbar = 3 the root lies above
    the onset, where F_B/kT - ln(t_exp/tau) changes sign; at Tbar = 10 F_B/kT is already below ln(t_exp/tau) just above
    the onset (the barrier is born finite in a fold there), so the root is the onset itself, flagged in_jump."""
    from shellbuckle.scenes import records

    calls = []
    real = records._simulated_barrier_over_YR0sq

    def spy(scene, y, cost):
        try:
            return real(scene, y, cost)
        except axisym.NoDimpleState:
            calls.append(y)
            raise

    monkeypatch.setattr(records, "_simulated_barrier_over_YR0sq", spy)
    K = {"K": 1.0}
    scale = load("substrate").classical_pc_ratio(K)
    onset = axisym.dimple_onset(1e3, 0.3, model="substrate", model_params=K)["p_on_over_p_c_model"]

    def scene(tbar):
        return Scene.from_dict({"shell": {"gamma": 1e3, "nu": 0.3}, "conditions": {"tbar": tbar},
                                "effects": {"activation": ["simulate"]}, "outputs": ["pc"], "model": "substrate",
                                "model_params": K}, bare_numbers="si")

    def h(s, v):
        b = axisym.barrier(s.gamma, s.shell.nu, v, model="substrate", model_params=K)
        return b.F_B_over_YR2 * s.gamma**1.5 / s.tbar - s.conditions.ln_time_ratio

    s = scene(3.0)
    act = _row(run_scene(s), "activation-simulate")
    assert calls, "the bracket search did not pass below the onset: the test does not test the path"
    assert act.trusted and not act.flags, act.flags
    y = act.pc_ratio / scale
    assert y > onset + records.ONSET_STEP
    assert h(s, y - 2e-4) > 0.0 > h(s, y + 2e-4)

    s = scene(10.0)
    act = _row(run_scene(s), "activation-simulate")
    assert "in_jump" in act.flags and act.converged and "dimple onset" in act.note
    assert act.pc_ratio / scale == pytest.approx(onset, abs=2e-6)  # dimple_onset: Brent, xtol 1e-6
    assert h(s, onset + records.ONSET_STEP) <= 0.0  # just above the onset the barrier is already low enough
    with pytest.raises(axisym.NoDimpleState):
        h(s, onset - records.ONSET_STEP)
