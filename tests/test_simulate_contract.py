"""The thermal simulation's validity (issue 20 items 8 and 10): the collapse criterion, checkpoints, seeds,
resolution, crumpled meshes, the records' flags, and the documented kernel hash and mesh p_c(0).

Tiny meshes and few steps; every assertion is a property (a reference volume, a refusal, a flag, an
equality of two code paths in one process), never the path a chaotic trajectory happens to take."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from shellbuckle import errors, params
from shellbuckle.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _run(capsys, args):
    code = main(args)
    out, err = capsys.readouterr()
    rec = json.loads(out.strip().splitlines()[-1], parse_constant=lambda c: pytest.fail(f"{c} in the JSON")) \
        if out.strip() else None
    return code, rec, err


# ------------------------------------------------------------------ item 10: the collapse criterion


def test_stop_on_collapse_compares_with_the_thermal_volume_not_the_T0_one(tmp_path, capsys):
    # the command, shortened: gamma 1e3, Tbar 10, V 642, ramp 2e-4.  Against the T = 0 volume the command
    # stopped "collapse" after 50 steps at p = 0.0016 p_c(0) (the thermal shell is 8 % smaller); with the thermal
    # reference 300 steps (p up to 0.012 p_c(0)) are far from any collapse (the 5 % drop is ~4.7 sigma of V here)
    from shellbuckle.simulate.model import shell_system
    from shellbuckle.simulate.spectrum import minimize_enthalpy

    args = ["simulate", "--gamma", "1e3", "--tbar", "10", "--p-rate", "2e-4", "--stop-on-collapse", "--n-vertices",
            "642", "--steps", "300", "--seed", "101", "--equilibration-steps", "1000", "--l-max", "4",
            "--no-progress", "--out", str(tmp_path / "f.h5")]
    code, rec, _ = _run(capsys, args)
    sy = shell_system(1e3, 1.0 / 3.0, "ico", 642)
    v_T0 = sy.volume(minimize_enthalpy(sy.force, sy.params, sy.x_ref, 0.0))
    ref = rec["collapse_reference"]
    assert ref["v_eq"] < 0.95 * v_T0  # the T = 0 reference would call the equilibrated shell collapsed
    assert ref["v_std"] < 0.02 * ref["v_eq"]
    assert rec["stopped"] == "" and rec["steps"] == 300 and code == 0, rec
    assert rec["trusted"] and rec["resolved"] and rec["flags"] == []


def test_the_command_and_ramp_collapse_share_one_collapse_criterion(tmp_path, capsys):
    # one criterion for both paths: the command's collapse pressure is ramp_collapse's, to the last bit
    from shellbuckle.simulate.collapse import ramp_collapse
    from shellbuckle.simulate.langevin import Integrator
    from shellbuckle.simulate.model import shell_system

    sy = shell_system(300.0, 1.0 / 3.0, "ico", 162)
    it = Integrator(dt=0.2, kT=sy.kT_of_tbar(1.0), friction=0.2)
    r = ramp_collapse(sy, it, 1.0, 0.2, 1e-2, 7, equilibration_steps=400, max_steps=2000, sample_every=20)
    assert r.p_collapse is not None and not r.crumpled
    code, rec, _ = _run(capsys, ["simulate", "--gamma", "300", "--tbar", "1", "--n-vertices", "162", "--l-max", "4",
                                 "--p-ratio", "0.2", "--p-rate", "1e-2", "--stop-on-collapse", "--seed", "7",
                                 "--equilibration-steps", "400", "--sample-every", "20", "--steps", "2000",
                                 "--no-progress", "--out", str(tmp_path / "r.h5")])
    assert code == 0 and rec["stopped"] == "collapse"
    assert rec["p_collapse_over_pc0"] == r.p_ratio
    assert rec["collapse_reference"]["v_eq"] == r.V_eq_start
    # interrupted and resumed (the criterion travels in the checkpoint): the same collapse
    args = ["simulate", "--gamma", "300", "--tbar", "1", "--n-vertices", "162", "--l-max", "4", "--p-ratio", "0.2",
            "--p-rate", "1e-2", "--stop-on-collapse", "--seed", "7", "--equilibration-steps", "400", "--sample-every",
            "20", "--no-progress", "--checkpoint", str(tmp_path / "r.npz")]
    code, first, _ = _run(capsys, args + ["--steps", "100", "--out", str(tmp_path / "r1.h5")])
    assert code == 0 and first["stopped"] == "" and first["steps"] == 100
    code, rec, _ = _run(capsys, args + ["--steps", "1900", "--resume", "--out", str(tmp_path / "r2.h5")])
    assert code == 0 and rec["p_collapse_over_pc0"] == r.p_ratio


# ------------------------------------------------------------------ item 8: checkpoints and seeds


def test_a_checkpoint_of_another_run_is_refused_naming_the_mismatch(tmp_path, capsys):
    # was: "malloc(): invalid size", SIGABRT (exit 134) for a checkpoint of another mesh
    ck = tmp_path / "ck.npz"
    base = ["simulate", "--tbar", "1", "--n-vertices", "42", "--l-max", "4", "--no-progress", "--checkpoint", str(ck),
            "--best-effort"]
    assert main(base + ["--steps", "20", "--out", str(tmp_path / "a.h5")]) == 0
    capsys.readouterr()
    for extra, named in ((["--mesh", "cube"], "mesh"), (["--n-vertices", "162", "--l-max", "4"], "162 vertices"),
                         (["--tbar", "2"], "tbar"), (["--dt", "0.1"], "dt"), (["--p-rate", "1e-3"], "p_rate")):
        code = main(base + extra + ["--steps", "40", "--resume", "--out", str(tmp_path / "b.h5")])
        err = capsys.readouterr().err
        assert code == errors.EXIT_INPUT, (extra, err)
        assert "checkpoint" in err and named in err, (extra, err)
    # the same run resumes
    assert main(base + ["--steps", "40", "--resume", "--out", str(tmp_path / "c.h5")]) == 0


def test_a_checkpoint_with_a_changed_kernel_hash_is_refused(tmp_path):
    from shellbuckle.simulate import checks
    from shellbuckle.simulate.langevin import Integrator, load_checkpoint, save_checkpoint
    from shellbuckle.simulate.model import shell_system
    from shellbuckle.simulate.run import sample

    sy = shell_system(300.0, 1.0 / 3.0, "ico", 42)
    it = Integrator(dt=0.2, kT=sy.kT_of_tbar(1.0), friction=0.2)
    ident = checks.run_identity(sy, it, seed=1)
    ck = tmp_path / "k.npz"
    sample(sy, it, 20, 10, seed=1, checkpoint=ck, meta={"identity": {**ident, "kernel_hash": "7f01765a"}})
    st, meta = load_checkpoint(ck)
    with pytest.raises(errors.InputError, match="kernel_hash = '7f01765a' in the checkpoint"):
        checks.check_checkpoint(ck, st, meta, ident)
    save_checkpoint(ck, st, {})  # no identity: written by an older version
    with pytest.raises(errors.InputError, match="does not record the run"):
        checks.check_checkpoint(ck, *load_checkpoint(ck), ident)


def test_the_documented_maximum_seed_is_accepted_exactly():
    from shellbuckle.cli import build_parser
    from shellbuckle.simulate.rng import seed_state

    top = 2**63 - 1
    a = build_parser("simulate").parse_args(["simulate", "--tbar", "1", "--out", "x.h5", "--seed", str(top)])
    assert a.seed == top and isinstance(a.seed, int)
    r = params.RANGES["seed"]
    assert r.check(top) == top and r.check(np.int64(top)) == top
    assert r.check(2**62 + 1) == 2**62 + 1  # not rounded through a float (2**62 + 1 -> 2**62 was another run)
    with pytest.raises(errors.InputError, match="seed"):
        r.check(2**63)
    assert seed_state(top).shape == (4,)


# ------------------------------------------------------------------ item 8/4: resolution, crumpling, flags


def test_resolution_rule_and_the_default_mesh(tmp_path, capsys):
    from shellbuckle.simulate import checks
    from shellbuckle.simulate.model import shell_system

    for g in (300.0, 1e4, 1e5):
        n = checks.resolved_vertices(g)
        assert checks.resolution(shell_system(g, 1.0 / 3.0, "ico", n))["resolved"]
        f = round(math.sqrt((n - 2) / 10))
        assert f == 1 or not checks.resolution(shell_system(g, 1.0 / 3.0, "ico", 10 * (f - 1) ** 2 + 2))["resolved"]
    # an explicit coarse mesh: an answer flagged under_resolved (exit 5; --best-effort 0)
    args = ["simulate", "--gamma", "1e3", "--tbar", "1", "--n-vertices", "42", "--l-max", "4", "--steps", "20",
            "--no-progress", "--out", str(tmp_path / "u.h5")]
    code, rec, err = _run(capsys, args)
    assert code == errors.EXIT_OUTSIDE_VALIDITY and rec["flags"] == ["under_resolved"] and not rec["trusted"]
    assert rec["edges_per_l_el"] < 2.0 and "under_resolved" in err
    assert main(args + ["--best-effort"]) == 0
    # the default mesh is refused with the count needed where it would exceed the allowed range
    code = main(["simulate", "--gamma", "1e8", "--tbar", "1", "--steps", "10", "--out", str(tmp_path / "g.h5")])
    assert code == errors.EXIT_INPUT and "needs 59292 vertices" in capsys.readouterr().err


def test_integrity_of_the_mesh():
    from shellbuckle.simulate.checks import Integrity
    from shellbuckle.simulate.model import shell_system

    sy = shell_system(300.0, 1.0 / 3.0, "ico", 162)
    ig = Integrity(sy)
    ratio, cos = ig.measure(sy.x_ref)
    assert ratio == pytest.approx(1.0) and cos > 0.9 and ig.crumpled(sy.x_ref) == ""
    t = sy.tris[np.any(sy.tris == 0, axis=1)][0]
    j = int(t[t != 0][0])  # a neighbour of vertex 0
    x0 = sy.x_ref.reshape(-1, 3)
    x = x0.copy()
    x[0] = x0[j]  # on its neighbour: zero-area triangles
    assert "rest area" in ig.crumpled(x.ravel())
    x[0] = x0[j] + 0.5 * (x0[j] - x0[0])  # past its neighbour: the triangles between them fold over
    assert "folded flat" in ig.crumpled(x.ravel())
    x = x0 * (1.0 + 0.05 * np.cos(3.0 * x0[:, :1]))  # a smooth deformation is not crumpled
    assert ig.crumpled(x.ravel()) == ""


def test_a_crumpled_shell_is_flagged_collapsed_not_buckled(tmp_path, capsys):
    # gamma 300, V 162, Tbar 100 (kB T = 5.8 kappa): the triangulation degenerates within a few hundred steps
    args = ["simulate", "--gamma", "300", "--tbar", "100", "--n-vertices", "162", "--l-max", "4", "--steps", "3000",
            "--no-progress", "--out", str(tmp_path / "c.h5")]
    code, rec, err = _run(capsys, args)
    assert rec["stopped"].startswith("crumpled") and rec["crumpled"], rec
    assert "collapsed" in rec["flags"] and not rec["trusted"] and code == errors.EXIT_OUTSIDE_VALIDITY
    assert rec["steps"] < 3000 and math.isfinite(rec["mean_volume"]) and rec["mean_volume"] > 0
    code, rec, _ = _run(capsys, args + ["--stop-on-collapse", "--equilibration-steps", "1000"])
    assert rec["stopped"].startswith("crumpled while equilibrating") and "collapsed" in rec["flags"]
    assert code == errors.EXIT_OUTSIDE_VALIDITY


def test_the_simulation_criterion_record_carries_the_simulation_flags(monkeypatch):
    # api.pc_record("simulation") goes through validity.simulation: a crumpled ramp is "collapsed" (it used to set
    # the undocumented flag "ramps_without_collapse", which validity refuses), a ramp without a collapse no_answer
    from shellbuckle import validity
    from shellbuckle.api import pc_record
    from shellbuckle.simulate import collapse, grid
    from shellbuckle.simulate.collapse import RampResult

    def ramp(crumpled, p):
        def f(sy, it, tbar, start, rate, seed, *a, pc0_mesh=None, **k):
            return RampResult(tbar=tbar, rate=rate, seed=seed, p_collapse=p, p_ratio=p, p_ratio_mesh=p, steps=10,
                              seconds=0.0, V_eq_start=4.0, crumpled=crumpled,
                              note="crumpled: a triangle at 0.03 of its rest area" if crumpled else "")
        return f

    monkeypatch.setattr(grid, "mesh_pc0_cached", lambda *a: 1.0)
    monkeypatch.setattr(collapse, "compression_slope", lambda *a: 1.0)
    monkeypatch.setattr(collapse, "ramp_collapse", ramp(True, 0.3))
    rec = pc_record("simulation", 1.0, 1e3)
    assert rec["pc_ratio"] is None and "collapsed" in rec["flags"] and not rec["trusted"]
    assert rec["resolved"] and rec["edges_per_l_el"] >= 2.0
    assert validity.exit_code_of(rec["flags"]) != errors.EXIT_OK  # no value (no_answer: 3), and why (collapsed)
    monkeypatch.setattr(collapse, "ramp_collapse", ramp(False, None))
    rec = pc_record("simulation", 1.0, 1e3)
    assert rec["flags"] == ["no_answer"] and not rec["trusted"]
    monkeypatch.setattr(collapse, "ramp_collapse", ramp(False, 0.7))
    rec = pc_record("simulation", 1.0, 1e3)
    assert rec["flags"] == [] and rec["trusted"] and rec["pc_ratio"] == pytest.approx(0.7)
    json.dumps(rec, allow_nan=False)


# ------------------------------------------------------------------ item 10: docs and data name the current kernel


def test_docs_and_the_mesh_pc0_store_name_the_generated_kernel():
    # docs/notes/simulation/ named kernel 7f01765a... after the kernel became cb60f4c9..., so the documented
    # SHELLBUCKLE_MESH_PC0_STORE=docs/data/sim_mesh_pc0.json silently recomputed into docs/data
    from generated import shell3d

    h = shell3d.INPUT_HASH
    doc = "\n".join(f.read_text() for f in sorted((ROOT / "docs" / "notes" / "simulation").glob("*.md")))
    named = set(re.findall(r"current kernel hash ([0-9a-f]{8})", doc))
    assert named == {h[:8]}, f"docs/notes/simulation/ names the kernel {named}, generated/shell3d.py is {h[:8]}"
    store = json.loads((ROOT / "docs" / "data" / "sim_mesh_pc0.json").read_text())
    key = f"1000 642 {1.0 / 3.0!r} {h}"
    assert key in store, "docs/data/sim_mesh_pc0.json has no p_c,mesh(0) of the current kernel (gamma 1e3, V 642)"
    m = re.search(r"p_c,mesh\(0\)/p_c\(0\) = (\d\.\d{4}) at\s+γ = 1e3, V = 642 \(current kernel", doc)
    assert m, "docs/notes/simulation/ does not state the current kernel's p_c,mesh(0)"
    assert float(m.group(1)) == round(store[key]["ratio"], 4)


def test_the_compression_slope_cache_returns_the_computed_value_per_system_and_pressure():
    from shellbuckle.simulate import collapse
    from shellbuckle.simulate.model import shell_system

    collapse._SLOPES.clear()
    sy = shell_system(1e3, n_vertices=42)
    p = 0.2 * sy.pc0
    first = collapse.compression_slope(sy, p)
    assert len(collapse._SLOPES) == 1 and collapse.compression_slope(sy, p) == first
    collapse._SLOPES.clear()
    assert collapse.compression_slope(sy, p) == first  # recomputed: the same number (a deterministic minimiser)
    other = collapse.compression_slope(sy, 0.4 * sy.pc0)
    stiffer = collapse.compression_slope(shell_system(1e4, n_vertices=42), p)
    assert len(collapse._SLOPES) == 3 and other != first and stiffer != first
    assert first > 0.0
