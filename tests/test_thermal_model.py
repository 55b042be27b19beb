"""The "simulation" criterion (shellbuckle.simulate.scene.thermal_pc) runs the model's shell (issue 22).

(1) with stubs for the minutes-long parts: the model reaches shell_system, mesh_pc0 and the ramps, the ramps'
pressures are in units of p_c(model), and grid.py's caches key on the model and its resolved parameters;
(2) one small real run (162 vertices, short fast ramps) where the tension shell collapses above the paper's;
(3) the paper's record is the one the code before this change (commit BASE) gives, call for call.
"""

from __future__ import annotations

import math
import subprocess
import types
from pathlib import Path

import pytest

from shellbuckle import api
from shellbuckle.errors import InputError
from shellbuckle.simulate import collapse, grid, scene
from shellbuckle.simulate import model as simmodel
from shellbuckle.simulate.collapse import RampResult

ROOT = Path(__file__).resolve().parents[1]
BASE = "b34f46b269700aab14143af92c7fa05fb7d101aa"  # main before the simulation criterion took a model
TAU = 0.5


@pytest.fixture
def spies(monkeypatch):
    """Record the calls of shell_system, mesh_pc0, compression_slope and ramp_collapse; the systems are real
    (42 vertices, whatever V the scene asks for), the threshold 1.05 p_c(model), each ramp collapses at
    0.9 + 0.01 seed of the mesh threshold.  Empty caches, restored afterwards."""
    calls = types.SimpleNamespace(systems=[], pc0=[], slopes=[], ramps=[])
    real = simmodel.shell_system

    def shell_system(gamma, nu, mesh, n_vertices, **kw):
        calls.systems.append((gamma, nu, mesh, n_vertices, kw))
        return real(gamma, nu, mesh, 42, **kw)

    def mesh_pc0(sy):
        calls.pc0.append(sy)
        return {"pc0_mesh": 1.05 * sy.pc_model}

    def slope(sy, p):
        calls.slopes.append((sy, p))
        return 1.0

    def ramp(sy, it, tbar, start, rate, seed, eq, max_steps, pc0_mesh=None, slope=None):
        calls.ramps.append({"sy": sy, "start": start, "rate": rate, "seed": seed, "eq": eq, "max_steps": max_steps,
                            "pc0_mesh": pc0_mesh, "slope": slope, "kT": it.kT})
        p = (0.9 + 0.01 * seed) * pc0_mesh
        return RampResult(tbar=tbar, rate=rate, seed=seed, p_collapse=p, p_ratio=p / sy.pc0,
                          p_ratio_mesh=p / pc0_mesh, steps=100, seconds=0.0, V_eq_start=4.0)

    monkeypatch.setattr(simmodel, "shell_system", shell_system)
    monkeypatch.setattr(collapse, "mesh_pc0", mesh_pc0)
    monkeypatch.setattr(collapse, "compression_slope", slope)
    monkeypatch.setattr(collapse, "ramp_collapse", ramp)
    monkeypatch.setattr(grid, "PC0_STORE", "")
    monkeypatch.setattr(grid, "_SYSTEMS", {})
    monkeypatch.setattr(grid, "_PC0", {})
    return calls


def test_the_model_reaches_the_system_the_threshold_and_the_ramps_in_units_of_its_pc(spies):
    rec = api.pc_record("simulation", 1.0, 1e3, model="tension", model_params={"tension": TAU})
    assert [s[4] for s in spies.systems] == [{"model": "tension", "model_params": {"tension": TAU}}]
    (sy,) = {id(c): c for c in spies.pc0}.values()
    assert sy.info["model"] == "tension" and sy.pc_ratio == pytest.approx(1.0 + TAU, rel=1e-12)
    assert "model_kernels" in sy.info  # the force is the model's (its surface energy), not the paper's
    pc_mesh = 1.05 * sy.pc_model
    assert len(spies.ramps) == len(scene.SEEDS)
    for r in spies.ramps:  # Tbar = 1: start 0.2 p_c(model), rate RATE p_c(model) per time, in p_c(0) units
        assert r["sy"] is sy and r["pc0_mesh"] == pc_mesh
        assert r["start"] == pytest.approx(0.2 * (1.0 + TAU), rel=1e-14)
        assert r["rate"] == pytest.approx(scene.RATE * (1.0 + TAU), rel=1e-14)
        assert r["kT"] == sy.kT_of_tbar(1.0)
    assert [p for _, p in spies.slopes] == pytest.approx([0.2 * sy.pc_model] * 2, rel=1e-14)
    vals = [0.9 + 0.01 * s for s in scene.SEEDS]
    mean = sum(vals) / len(vals)
    assert rec["pc_over_pc_model"] == pytest.approx(mean, rel=1e-14)
    assert rec["pc_ratio"] == pytest.approx(mean * (1.0 + TAU), rel=1e-14)  # p_c/p_c(0): times the classical ratio
    assert rec["pc_error"] == pytest.approx(rec["pc_over_pc_model_error"] * (1.0 + TAU), rel=1e-14)
    assert rec["pc_model_mesh_ratio"] == pytest.approx(1.05, rel=1e-14)
    assert rec["pc0_mesh_ratio"] == pytest.approx(1.05 * (1.0 + TAU), rel=1e-14)
    assert "paper_component" not in rec["flags"] and rec["model"] == "tension"
    assert rec["classical_pc_ratio"] == pytest.approx(1.0 + TAU, rel=1e-12)


def test_the_caches_key_on_the_model_and_its_resolved_parameters(spies):
    scene.thermal_pc(1e3, 1.0, 1.0 / 3.0)
    scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="tension", model_params={"tension": TAU})
    scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="tension", model_params={"tension": TAU})  # cached
    scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="tension", model_params={"tension": 2 * TAU})
    default = scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="tension")  # the default tension is 1.0 = 2 TAU: cached
    scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="paper")  # the paper's keys: cached
    assert [s[4] for s in spies.systems] == [{}, {"model": "tension", "model_params": {"tension": TAU}},
                                             {"model": "tension", "model_params": {"tension": 2 * TAU}}]
    assert [sy.pc_ratio for sy in spies.pc0] == pytest.approx([1.0, 1.0 + TAU, 1.0 + 2 * TAU], rel=1e-12)
    assert default["pc_ratio"] == pytest.approx(default["pc_over_pc_model"] * (1.0 + 2 * TAU), rel=1e-14)
    assert len(grid._SYSTEMS) == len(grid._PC0) == 3


def test_the_store_key_of_a_model_is_its_own_and_the_papers_is_unchanged(spies, tmp_path, monkeypatch):
    store = tmp_path / "pc0.json"
    monkeypatch.setattr(grid, "PC0_STORE", str(store))
    grid.mesh_pc0_cached(1e3, 642)
    grid.mesh_pc0_cached(1e3, 642, 1.0 / 3.0, "substrate", {"K": 1.0})
    import json

    keys = sorted(json.loads(store.read_text()))
    paper = [k for k in keys if len(k.split()) == 4]
    assert paper == [f"{1e3:g} 42 {1.0 / 3.0!r} {spies.pc0[0].info['input_hash']}"]
    (sub,) = [k for k in keys if k not in paper]
    assert "substrate:K=1.0:" in sub and sub.split()[-1].endswith(spies.pc0[1].info["model_input_hash"])


def test_kappa6_is_refused_by_name():
    with pytest.raises(InputError, match="kappa_6"):
        scene.thermal_pc(1e3, 1.0, 1.0 / 3.0, model="kappa6")
    with pytest.raises(InputError, match="kappa_6"):
        api.pc_record("simulation", 1.0, 1e3, model="kappa6")


def _base_scene():
    """shellbuckle/simulate/scene.py as it was at BASE (the paper's only path), as a module."""
    try:
        src = subprocess.run(["git", "-C", str(ROOT), "show", f"{BASE}:shellbuckle/simulate/scene.py"],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip(f"git history with {BASE[:8]} not available")
    mod = types.ModuleType("scene_at_base")
    exec(compile(src, "scene_at_base.py", "exec"), mod.__dict__)  # noqa: S102 - the project's own file at BASE
    return mod


@pytest.mark.parametrize("tbar", [1.0, 50.0])
def test_the_papers_record_is_the_one_before_the_change(spies, tbar):
    old = _base_scene()
    want = old.thermal_pc_record(tbar, 1e3)
    calls_old = (list(spies.systems), [r | {"sy": None} for r in spies.ramps], [p for _, p in spies.slopes])
    for m in (None, "paper"):
        grid._SYSTEMS.clear()
        grid._PC0.clear()
        spies.systems.clear(), spies.ramps.clear(), spies.slopes.clear()
        got = scene.thermal_pc_record(tbar, 1e3, model=m)
        assert got == want  # every key and value, bit for bit
        assert (spies.systems, [r | {"sy": None} for r in spies.ramps], [p for _, p in spies.slopes]) == calls_old
    assert calls_old[0] == [(1e3, 1.0 / 3.0, "ico", 642, {})]


def test_a_small_real_run_the_tension_shell_collapses_above_the_papers(monkeypatch):
    """Real ramps on 162 vertices at gamma 300, Tbar 0.01 (near T = 0), fast (5e-3 p_c per time, 300 equilibration
    steps): the same dimensionless protocol for both shells.  Near T = 0 a ramp collapses at or above the mesh's
    own threshold (a fast ramp overshoots), and below (1 + tau) of it: with the paper's threshold in place of the
    model's, the tension shell's ratio would be ~(1 + tau) times larger."""
    monkeypatch.setattr(scene, "scene_vertices", lambda gamma: 162)
    monkeypatch.setattr(scene, "RATE", 5e-3)
    monkeypatch.setattr(scene, "EQUILIBRATION_STEPS", 300)
    paper = scene.thermal_pc(300.0, 0.01, 1.0 / 3.0)
    ten = scene.thermal_pc(300.0, 0.01, 1.0 / 3.0, model="tension", model_params={"tension": TAU})
    assert paper["flags"] == [] and ten["flags"] == []
    assert ten["pc_ratio"] > paper["pc_ratio"] + 3 * (ten["error"] + paper["error"])
    assert 1.0 <= ten["pc_over_pc_model"] < 1.0 + TAU and 1.0 <= paper["pc_ratio"] < 1.0 + TAU
    assert ten["pc_ratio"] == pytest.approx(ten["pc_over_pc_model"] * (1.0 + TAU), rel=1e-14)
    # the tension mesh's own T = 0 threshold lies above the paper mesh's (classical ratio 1 + tau)
    assert ten["pc0_mesh_ratio"] > paper["pc0_mesh_ratio"] * (1.0 + TAU) * 0.95
    assert math.isfinite(ten["mesh_strain"]) and ten["n_vertices"] == 162


def _thermal_scene(tmp_path, model=None, params=None):
    """The red blood cell scene (gamma ~ 1.8e3, Tbar ~ 0.9) with outputs pc and effects simulation = ["thermal"]."""
    from shellbuckle.scenes import Scene

    text = (ROOT / "shellbuckle" / "scenes" / "data" / "red_blood_cell.toml").read_text()
    head, _ = text.split("[effects]")
    out = 'outputs = ["pc", "q_star", "l_star", "barrier", "kramers_time"]'
    assert out in head
    head = head.replace(out, 'outputs = ["pc"]' + (f'\nmodel = "{model}"' if model else ""))
    text = head + '[effects]\nsimulation = ["thermal"]\n'
    if params:
        text += "[model_params]\n" + "".join(f"{k} = {v!r}\n" for k, v in params.items())
    p = tmp_path / f"scene_{model or 'paper'}.toml"
    p.write_text(text)
    return Scene.from_toml(p)


def test_a_scenes_thermal_row_runs_its_model_and_kappa6_is_an_error_row(spies, tmp_path):
    from shellbuckle.scenes import run_scene

    res = run_scene(_thermal_scene(tmp_path, "tension", {"tension": TAU}))
    (e,) = [e for e in res.critical_pressures if e.criterion == "simulation-thermal"]
    assert e.components == {"thermal simulation (triangulated shell)": "tension"}
    assert "paper_component" not in e.flags and e.pc_ratio is not None
    assert [s[4] for s in spies.systems] == [{"model": "tension", "model_params": {"tension": TAU}}]
    assert e.pc_ratio == pytest.approx((0.9 + 0.01 * 1.5) * (1.0 + TAU), rel=1e-14)  # seeds 1, 2: mean 0.915
    res = run_scene(_thermal_scene(tmp_path, "kappa6"))
    (e,) = [e for e in res.critical_pressures if e.criterion == "simulation-thermal"]
    assert e.pc_ratio is None and "kappa_6" in e.note and not spies.ramps[len(scene.SEEDS):]
