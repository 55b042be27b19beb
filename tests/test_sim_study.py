"""Simulation studies: grid points run the model's shell (issue 22), and collapse ramps are sweep points (issue 23).

Tiny meshes (42 vertices, gamma 300: under-resolved on purpose, so rows say ``untrusted: under_resolved``) and
short fast ramps keep every test to seconds; the properties checked do not depend on the resolution.
"""

from __future__ import annotations

import csv
import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from shellbuckle.simulate import grid
from shellbuckle.sweep import SpecError, run_sweep
from shellbuckle.sweep.simulation import SIM_COLUMNS, VOLATILE_SIM_COLUMNS, SimulationSpec

ROOT = Path(__file__).resolve().parents[1]
TAU = 0.5


def _ramp(**kw):
    spec = {"kind": "ramps", "gamma": 300.0, "n_vertices": 42, "tbar": 0.01, "rate": 1e-3, "p_start": 0.2,
            "seed": 1, "max_steps": int(1.6 / 1e-3 / grid.DT), "equilibration_steps": 300}
    spec.update(kw)
    return grid.ramp_point(spec)


def test_near_T0_a_tension_ramp_collapses_at_its_own_mesh_threshold(monkeypatch):
    """Tbar = 0.01, slow ramps (1e-3 p_c per time unit): each shell collapses at or just above its own mesh's T = 0
    threshold (a ramp overshoots by rate x response time).  The tension shell's threshold lies ~(1 + tau) above the
    paper's, so over the paper's threshold its ratio would be ~1.5: the ramp follows the model's own threshold."""
    monkeypatch.setattr(grid, "PC0_STORE", "")
    paper = _ramp()
    ten = _ramp(model="tension", model_params={"tension": TAU})
    assert paper["model"] == "paper" and ten["model"] == "tension" and ten["model_params"] == {"tension": TAU}
    assert ten["classical_pc_ratio"] == pytest.approx(1.0 + TAU, rel=1e-12)
    for r in (paper, ten):
        assert r["p_collapse"] is not None and not r["crumpled"]
        assert 1.0 <= r["p_ratio_mesh"] < 1.05, r
    # the thresholds differ by ~(1 + tau) (the mesh's own discretisation on top), and the collapses with them
    thresholds = ten["pc0_mesh_ratio"] / paper["pc0_mesh_ratio"]
    assert thresholds > 1.0 + 0.8 * TAU
    assert ten["p_ratio"] / paper["p_ratio"] == pytest.approx(thresholds, rel=0.05)
    assert ten["p_ratio"] / paper["pc0_mesh_ratio"] > 1.0 + 0.8 * TAU  # over the paper's threshold: far above 1
    assert ten["p_ratio_model"] == pytest.approx(ten["p_ratio"] / (1.0 + TAU), rel=1e-14)
    assert ten["pc_model_mesh_ratio"] == pytest.approx(ten["pc0_mesh_ratio"] / (1.0 + TAU), rel=1e-12)


def test_the_papers_ramp_point_makes_the_calls_it_made(monkeypatch):
    """model None and "paper" reach ramp_collapse with the same arguments (the paper's path, bit for bit)."""
    from shellbuckle.simulate import collapse

    calls = []

    def ramp(sy, it, *args, **kw):
        calls.append((sy.info["input_hash"], "model" in sy.info, it.dt, it.kT, it.friction, it.mass, args,
                      sorted(kw.items())))
        return collapse.RampResult(tbar=args[0], rate=args[2], seed=args[3], p_collapse=None, p_ratio=None,
                                   p_ratio_mesh=None, steps=0, seconds=0.0, V_eq_start=0.0)

    monkeypatch.setattr(collapse, "ramp_collapse", ramp)
    monkeypatch.setattr(grid, "PC0_STORE", "")
    a, b = _ramp(), _ramp(model="paper")
    assert calls[0] == calls[1] and not calls[0][1] and a == b and a["model"] == "paper"


def _spec(**settings):
    return {"kind": "simulation", "title": "tiny",
            "axes": {"gamma": 300.0, "n_vertices": 42, "tbar": [0.01, 1.0], "rate": [5e-3], "seed": [1, 2, 3]},
            "simulation": {"equilibration_steps": 300, **settings}}


def rows(path):
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        assert tuple(r.fieldnames) == SIM_COLUMNS
        return [{k: v for k, v in row.items() if k not in VOLATILE_SIM_COLUMNS} for row in r]


@pytest.fixture(scope="module")
def serial_csv(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "serial.csv"
    rep = run_sweep(_spec(), out, workers=1, progress=False, stream=io.StringIO(), log=lambda s: None)
    assert rep.computed == 6 and rep.errors == 0
    return out


def test_a_simulation_sweep_row_holds_the_ramp_and_its_validity(serial_csv):
    got = rows(serial_csv)
    assert [(r["tbar"], r["seed"]) for r in got] == [(t, s) for t in ("0.01", "1.0") for s in ("1", "2", "3")]
    spec = SimulationSpec.from_dict(_spec())
    for r, p in zip(got, spec.points()):
        assert r["point_id"] == p.point_id == grid.point_id(p.ramp)  # the research journals' id of this ramp
        assert r["model"] == "paper" and r["mesh_vertices"] == "42" and r["resolved"] == "False"
        assert r["status"] == "untrusted: under_resolved" and float(r["p_ratio_mesh"]) > 0
        assert int(r["max_steps"]) == int(1.6 / 5e-3 / grid.DT)
    # the journal's seeds differ: the thermal start volumes are not all equal
    assert len({r["V_eq_start"] for r in got}) == 6
    # the ramp spec's values are the row's: rerun one point directly, the same collapse pressure bit for bit
    one = grid.ramp_point(spec.points()[4].ramp)
    assert repr(one["p_ratio_mesh"]) == got[4]["p_ratio_mesh"] and repr(one["V_eq_start"]) == got[4]["V_eq_start"]


def test_a_simulation_sweep_on_a_local_cluster_is_bit_identical(tmp_path, serial_csv):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "d.csv"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        rep = run_sweep(_spec(), out, scheduler=cl.scheduler_address, progress=False, stream=io.StringIO(),
                        log=lambda s: None)
    assert rep.backend == "dask" and rep.workers == 2 and rep.tasks == 6 and rep.calibration_points == 0
    assert rows(out) == rows(serial_csv)


def test_a_killed_simulation_sweep_resumes_to_the_uninterrupted_rows(tmp_path, serial_csv):
    """SIGKILL `python -m shellbuckle.sweep` on a simulation spec after 2 rows, --resume it (2 workers)."""
    import json

    d = _spec()
    toml = ['kind = "simulation"', 'title = "tiny"', "[axes]"] + [f"{k} = {json.dumps(v)}" for k, v in
                                                                   d["axes"].items()]
    toml += ["[simulation]", "equilibration_steps = 300"]
    spec = tmp_path / "sim.toml"
    spec.write_text("\n".join(toml) + "\n")
    out = tmp_path / "killed.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, "-m", "shellbuckle.sweep", str(spec), "--out", str(out), "--workers", "1", "--chunk",
           "1", "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:
        if (out.read_text().count("\n") - 1 if out.exists() else 0) >= 2 or proc.poll() is not None:
            break
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the sweep finished before it could be killed"
    partial = out.read_text().count("\n") - 1
    assert 2 <= partial < 6
    cmd2 = cmd[:6] + ["--workers", "2", "--chunk", "1", "--resume", "--no-progress"]
    done = subprocess.run(cmd2, env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    resumed = int(re.search(r"\((\d+) resumed", done.stderr).group(1))
    assert partial - 1 <= resumed <= partial
    assert rows(out) == rows(serial_csv)


@pytest.mark.parametrize("change, words", [
    ({"axes": {"gamma": 300.0, "tbar": 1.0, "rate": 1e-3, "seed": 1}}, ["missing n_vertices", "axes"]),
    ({"axes": {"gamma": 300.0, "n_vertices": 42, "tbar": 1.0, "rate": 1e-3, "seed": 1, "criterion": "kn"}},
     ["unknown key(s) criterion"]),
    ({"axes": {"gamma": 300.0, "n_vertices": 4.5, "tbar": 1.0, "rate": 1e-3, "seed": 1}}, ["axes.n_vertices"]),
    ({"axes": {"gamma": 300.0, "n_vertices": 42, "tbar": 1.0, "rate": 0.0, "seed": 1}}, ["axes.rate", "> 0"]),
    ({"simulation": {"p_start": "low"}}, ["simulation.p_start", "auto"]),
    ({"simulation": {"mass_scaled": 1}}, ["simulation.mass_scaled", "true or false"]),
    ({"simulation": {"steps": 10}}, ["simulation: unknown key(s) steps", "span"]),
    ({"accuracy": {"rtol": 1e-8}}, ["unknown key(s) accuracy", "simulation sweep"]),
    ({"kind": "ramps"}, ["kind = 'ramps'", "simulation"]),
])
def test_a_bad_simulation_spec_names_the_key(tmp_path, change, words):
    d = _spec()
    d.update(change)
    with pytest.raises(SpecError) as ei:
        run_sweep(d, tmp_path / "o.csv", workers=1, progress=False, stream=io.StringIO())
    for w in words:
        assert w in str(ei.value)
    assert not (tmp_path / "o.csv").exists()


def test_the_study_spec_is_valid_and_its_points_are_resolved():
    """research/sim_study_g1e5.toml: the p_c(T) comparison at gamma 1e5, Tbar 1, 10, 100, two resolved meshes."""
    from shellbuckle.simulate.checks import l_el, resolved_vertices
    from shellbuckle.sweep.simulation import load_any

    spec = load_any(ROOT / "research" / "sim_study_g1e5.toml")
    assert spec.axes["gamma"] == (1e5,) and spec.axes["tbar"] == (1.0, 10.0, 100.0)
    assert len(spec.axes["n_vertices"]) == 2 and min(spec.axes["n_vertices"]) >= resolved_vertices(1e5)
    assert l_el(1e5) > 0 and len({p.point_id for p in spec.points()}) == len(spec.points())


def test_the_sampler_table_is_the_spread_of_real_ramps_and_its_cost_extrapolates(capsys):
    """accuracy --sampler on 42 vertices: its spread is the sample std of ramp_point's p_c over the same seeds (run
    again here, bit for bit), SE = s/sqrt(n), CPU = n x CPU per ramp; cost.ramp_steps predicts a ramp's steps from its collapse
    pressure to within one sample (20 steps)."""
    import math
    import statistics

    from shellbuckle import cli
    from shellbuckle.simulate import cost

    t = cost.sampler_table(300.0, 42, 1.0, rates=(5e-3,), seeds=2, ns=(1, 2, 12))
    (r,) = t["rates"]
    direct = []
    for seed in (1, 2):
        spec = {"kind": "ramps", "gamma": 300.0, "n_vertices": 42, "tbar": 1.0, "rate": 5e-3,
                "p_start": grid.default_p_start(1.0), "seed": seed, "max_steps": int(1.6 / 5e-3 / grid.DT),
                "mesh_pc0": False}
        out = grid.ramp_point(spec)
        direct.append(out["p_ratio"])
        assert abs(cost.ramp_steps(spec, out["p_ratio"]) - (2000 + out["steps"])) <= 20
    assert r["std"] == statistics.stdev(direct) and r["mean"] == statistics.mean(direct) and r["std"] > 0
    assert [row["se"] for row in r["rows"]] == [r["std"] / math.sqrt(n) for n in (1, 2, 12)]
    assert [row["measured"] for row in r["rows"]] == [True, True, False]
    assert r["rows"][2]["cpu_seconds"] == pytest.approx(12 * r["cpu_per_ramp"], rel=1e-12)
    assert cli.main(["accuracy", "--sampler", "--sampler-gamma", "300", "--sampler-vertices", "42", "--sampler-seeds",
                     "2", "--sampler-rates", "1e-2", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "SE(p_c)/p_c(0)" in text and "extrapolated" in text and "42 vertices" in text
    assert cli.main(["accuracy", "--sampler", "--sampler-rates", "0", "--no-progress"]) == 2
    assert "--sampler-rates" in capsys.readouterr().err


def test_a_simulation_sweep_loads_as_a_dataset_over_its_axes(serial_csv):
    from shellbuckle.sweep import load

    pytest.importorskip("xarray")
    ds = load(serial_csv)
    assert tuple(ds.sizes) == ("gamma", "n_vertices", "tbar", "rate", "seed") and ds.sizes["seed"] == 3
    got = rows(serial_csv)
    assert list(ds["status"].values.ravel()) == [r["status"] for r in got]
    assert ds.attrs["points"] == 6 and ds.attrs["points_ok"] == 0  # under_resolved: outputs NaN, as sweep.load
    assert list(ds["steps"].values.ravel()) == [float(r["steps"]) for r in got]  # counts are kept
    assert list(ds["p_start"].values.ravel()) == [float(r["p_start"]) for r in got]  # inputs are kept
    assert bool(ds["V_eq_start"].isnull().all())
