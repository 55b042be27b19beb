"""Scenes on the one path (issue 20 items 5 and 8): a scene row is the record `pc`/`barrier` build for the same
inputs (same numbers, same flags, same validity), figures draw the scene's model, `run` exits with the rows'
validity, and hostile scene inputs are refused through the one range table (exit 2, one line naming the field)."""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from shellbuckle import api, cli, errors, validity
from shellbuckle import scenes as sc
from shellbuckle.rg.flow import Accuracy
from shellbuckle.scenes import run as scene_run

LOOSE = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
LOOSE_TOML = "[accuracy]\nrtol = 1e-8\natol = 1e-10\np_tol = 1e-8\n"


def _scene(**d):
    d.setdefault("accuracy", {"rtol": LOOSE.rtol, "atol": LOOSE.atol, "p_tol": LOOSE.p_tol})
    return sc.Scene.from_dict(d)


def _run(scene):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sc.SceneWarning)  # gamma < 1e3, nu beyond a fit: said in res.warnings
        return scene.run()


def _row(res, criterion):
    (e,) = [e for e in res.critical_pressures if e.criterion == criterion]
    return e


def _same(e, rec):
    """A scene row holds the record's numbers, flags and validity."""
    assert e.pc_ratio == rec["pc_ratio"]
    assert e.flags == rec["flags"] and e.trusted is rec["trusted"] and e.converged is rec["converged"]
    for key in ("q_star_over_q_el", "l_star_over_l_el", "l_star_over_R0"):
        v = rec[key]
        assert (getattr(e, key) is None) if v is None else getattr(e, key) == pytest.approx(v, rel=1e-14)


# ----------------------------------------------------------------------------- rows are the records


def test_rg_and_combined_rows_are_pc_records_of_the_same_inputs():
    s = _scene(shell={"gamma": 1e6, "nu": 0.3}, conditions={"tbar": 1.0}, outputs=["pc", "l_star"],
               effects={"renormalization": ["dr", "kn"], "combination": ["combined-dr"]})
    res = s.run()
    for crit in ("dr", "kn"):
        rec = api.pc_record(crit, 1.0, 1e6, nu=0.3, accuracy=LOOSE)
        e = _row(res, crit)
        _same(e, rec)
        assert e.flows == rec["flows"] and e.rhs_evaluations == rec["nfev"]  # cost read off the record
    comb = api.pc_record("combined-dr", 1.0, 1e6, nu=0.3, accuracy=LOOSE)
    e = _row(res, "combined-dr")
    # the scene reuses its own dr record for q*; pc computes it again: the same root to the tolerance
    assert e.pc_ratio == pytest.approx(comb["pc_ratio"], abs=2 * LOOSE.p_tol)
    assert e.flags == comb["flags"] and e.trusted is comb["trusted"]
    assert e.q_star_over_q_el == pytest.approx(comb["q_star_over_q_el"], abs=1e-12)
    assert e.flows > 0 and res.cost.flows == sum(r.flows for r in res.critical_pressures)
    assert res.cost.rhs_evaluations == sum(r.rhs_evaluations for r in res.critical_pressures) > 0
    doc = res.to_dict()
    assert all(row["trusted"] is True for row in doc["critical_pressures"])
    json.dumps(doc, allow_nan=False)


@given(tbar=st.floats(1e-3, 1e3), gamma=st.floats(2e2, 1e12), nu=st.floats(-0.5, 0.75),
       L=st.floats(0.0, 30.0), model=st.sampled_from(sc.FIT_MODELS))
def test_activation_rows_are_pc_records_and_barrier_rows_are_barrier_records(tbar, gamma, nu, L, model):
    """Generated shells (gamma down to 2e2, nu beyond the fits' range): the rows carry the records' numbers and
    flags, whatever flags the records have (gamma < 1e3, a fit outside its range, ...)."""
    s = _scene(shell={"gamma": gamma, "nu": nu}, conditions={"tbar": tbar, "ln_time_ratio": L, "p_ratio": 0.5},
               effects={"activation": [model]}, outputs=["pc", "barrier"])
    res = _run(s)
    rec = api.pc_record("activation", tbar, gamma, nu=nu, ln_time_ratio=L, barrier_model=model, accuracy=LOOSE)
    _same(_row(res, f"activation-{model}"), rec)
    (b,) = res.barriers
    ref = api.barrier(0.5, gamma, nu, model, tbar=tbar, exponent=s.effects.exponent(model))
    brec = validity.barrier({"F_B_over_YR2": ref.F_B_over_YR0sq, "error_estimate": ref.error_estimate,
                             "flags": list(getattr(ref, "flags", None) or ()),
                             "converged": getattr(ref, "converged", True)})
    assert b.F_B_over_YR0sq == brec["F_B_over_YR2"] and b.flags == brec["flags"] and b.trusted is brec["trusted"]
    if b.F_B_over_kT is not None:
        assert b.F_B_over_kT == pytest.approx(ref.F_B_over_kT, rel=1e-13)


def test_small_gamma_is_flagged_as_pc_flags_it_not_by_the_scene():
    """gamma = 500 < 1e3: the scene warns; its rows carry exactly the flags api.pc_record gives (one place)."""
    s = _scene(shell={"gamma": 500.0}, conditions={"tbar": 2.0}, effects={"renormalization": ["kn"],
                                                                           "activation": ["num"]})
    res = _run(s)
    assert any("gamma = 500" in w for w in res.warnings)
    for crit, kw in (("kn", {}), ("activation", {"barrier_model": "num"})):
        rec = api.pc_record(crit, 2.0, 500.0, accuracy=LOOSE, **kw)
        _same(_row(res, crit if crit == "kn" else "activation-num"), rec)


def test_small_gamma_flags_the_scene_only_activation_rows_too(monkeypatch):
    """The simulate/saddle activation rows are computed in the scene, not by pc_record: they get the same gamma
    rule (api.regime_flags), so gamma = 500 is outside_validity there as well."""
    monkeypatch.setattr(scene_run, "_simulated_activation_pc", lambda scene, cost, saddle=False: (0.9, [], "stub root"))
    s = _scene(shell={"gamma": 500.0}, conditions={"tbar": 2.0}, effects={"activation": ["simulate"]})
    e = _row(_run(s), "activation-simulate")
    assert e.pc_ratio == 0.9 and "outside_validity" in e.flags and e.trusted is False
    s = _scene(shell={"gamma": 1e4}, conditions={"tbar": 2.0}, effects={"activation": ["simulate"]})
    e = _row(_run(s), "activation-simulate")
    assert "outside_validity" not in e.flags and e.trusted is True


# ----------------------------------------------------------------------------- a model the fits do not know


TENSION = {"model": "tension", "model_params": {"tension": 2.0}}


def _tension_scene(outputs, effects):
    return _scene(shell={"gamma": 1e6}, conditions={"tbar": 1.0, "p_ratio": 0.5}, outputs=outputs,
                  effects=effects, **TENSION)


def test_tension_scene_flags_the_paper_components_and_says_so(tmp_path, capsys):
    s = _tension_scene(["pc", "l_star", "barrier"],
                       {"renormalization": ["kn"], "activation": ["num"], "combination": ["combined-kn"]})
    res = s.run()
    kn, act, comb = (_row(res, c) for c in ("kn", "activation-num", "combined-kn"))
    _same(kn, api.pc_record("kn", 1.0, 1e6, accuracy=LOOSE, **TENSION))
    assert "paper_component" not in kn.flags  # the flow is the model's own
    for e in (act, comb, *res.barriers):
        assert "paper_component" in e.flags and e.trusted is False
    _same(act, api.pc_record("activation", 1.0, 1e6, accuracy=LOOSE, **TENSION))
    assert comb.flags == api.pc_record("combined-kn", 1.0, 1e6, accuracy=LOOSE, **TENSION)["flags"]
    table = res.table()
    assert "NOT TRUSTED (paper_component)" in table and "model 'tension'" in table
    assert res.exit_code() == 5 and res.exit_code(best_effort=True) == 0
    # the command: exit 5 with the flag on stderr, --best-effort 0; JSON carries trusted per row, no NaN
    p = tmp_path / "tension.toml"
    p.write_text('outputs = ["pc", "barrier"]\nmodel = "tension"\n[model_params]\ntension = 2\n[shell]\n'
                 'gamma = 1e6\n[conditions]\ntbar = 1.0\np_ratio = 0.5\n[effects]\nactivation = ["num"]\n' + LOOSE_TOML)
    assert cli.main(["run", str(p)]) == 5
    out, err = capsys.readouterr()
    assert "NOT TRUSTED (paper_component)" in out and "paper_component" in err and "exit 5" in err
    assert cli.main(["run", "--json", str(p), "--best-effort"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (scene,) = doc["scenes"]
    rows = scene["critical_pressures"] + scene["barriers"]
    assert rows and all(r["trusted"] is False and "paper_component" in r["flags"] for r in rows)


def test_tension_scene_figures_draw_the_tension_models_flow():
    pytest.importorskip("matplotlib")
    from shellbuckle.rg.flow import renormalized_flow
    from shellbuckle.scenes.figures import scene_figures

    s = _tension_scene(["pc", "l_star", "flow"], {"renormalization": ["kn"]})
    res = s.run()
    (f,) = res.flows
    fig = scene_figures(s, res)["flow"]
    a1, a2 = fig.axes
    kline = next(ln for ln in a1.get_lines() if ln.get_label().startswith(r"$\kappa_R"))
    ell, k = np.asarray(kline.get_xdata()), np.asarray(kline.get_ydata())
    # the figure's flow is the scene row's flow: every point of the row lies on the plotted line
    plotted = dict(zip(np.round(1.0 / ell, 12), k))
    assert all(plotted[round(x, 12)] == pytest.approx(kv, rel=1e-13) for x, kv in zip(f.x, f.k))
    # ... and not the paper's flow at the same pressure
    paper = renormalized_flow(1.0, 1e6, 0.5, LOOSE)
    assert len(paper.k) != len(k) or not np.allclose(paper.k, k, rtol=1e-6)
    assert f.status != paper.summary.status or abs(f.kappa_R_over_kappa - paper.summary.k_end) > 1e-3
    # the bare kernel drawn in (b) is the model's: x^4 - 2 p x^2 + 2 tension x^2 + 1 (docs/reference/models.md)
    bare = next(ln for ln in a2.get_lines() if ln.get_label().startswith("$D$ bare"))
    x, d = np.asarray(bare.get_xdata()), np.asarray(bare.get_ydata())
    assert np.allclose(d, x**4 - 2 * 0.5 * x**2 + 2 * 2.0 * x**2 + 1.0, rtol=1e-13)
    # the l* line is the record's
    (kn,) = res.critical_pressures
    lines = [ln for ln in a1.get_lines() if ln.get_label().startswith("l* (kn)")]
    assert lines and float(lines[0].get_xdata()[0]) == pytest.approx(kn.l_star_over_l_el, rel=1e-12)
    assert "model tension (tension = 2)" in fig._shellbuckle_caption
    assert f.trusted and f.flags == [] and f.converged
    bfig = scene_figures(_tension_scene(["pc"], {"activation": ["num"]}), res)["barrier"]
    assert "paper_component" in bfig._shellbuckle_caption


# ----------------------------------------------------------------------------- exit code of `run`


def test_run_exit_code_is_that_of_the_rows(tmp_path, capsys):
    """Trusted rows exit 0; a row the record flags (the Pogorelov fit at Tbar = 1e-6, beyond its validity)
    gives the record's exit code."""
    ok = tmp_path / "ok.toml"
    ok.write_text('[shell]\ngamma = 1e6\n[conditions]\ntbar = 1.0\n[effects]\nactivation = ["num"]\n')
    assert cli.main(["run", str(ok)]) == 0
    assert "every answer is trusted" in capsys.readouterr().out
    res = _scene(shell={"gamma": 1e6}, conditions={"tbar": 1e-6}, effects={"activation": ["pogorelov"]}).run()
    e = _row(res, "activation-pogorelov")
    rec = api.pc_record("activation", 1e-6, 1e6, barrier_model="pogorelov", accuracy=LOOSE)
    _same(e, rec)
    assert res.exit_code() == validity.exit_code_of(rec["flags"], answered=rec["pc_ratio"] is not None)


# ----------------------------------------------------------------------------- hostile inputs


RBC = ('[shell]\nkappa = "2e-19 J"\nY = "24 uN/m"\nR0 = "{R0}"\n[conditions]\ntemperature = "{T}"\n'
       'pressure = "{p}"\n{extra}[effects]\nactivation = ["num"]\n')


@pytest.mark.parametrize("text, words", [
    (RBC.format(R0="3,9 um", T="310 K", p="0.3 Pa", extra=""), ["R0 = '3,9 um'", "comma"]),
    (RBC.format(R0="3.9 um", T="310 K", p="0,3 Pa", extra=""), ["pressure = '0,3 Pa'", "comma"]),
    (RBC.format(R0="3.9 um", T="310 K", p="0.3 Pa", extra='t_exp = "1 s"\ntau = "0 s"\n'), ["tau = 0", "(0, "]),
    (RBC.format(R0="1e300 m", T="310 K", p="0.3 Pa", extra=""), ["gamma", "R0 = 1e+300 m", "R0 in (", "97.4"]),
    (RBC.format(R0="3.9 um", T="310 K", p="0.3 Pa", extra="").replace("2e-19 J", "1e-300 J"),
     ["kappa = 1e-300 J", "kappa must lie in [", "1e+16]"]),
    (RBC.format(R0="3.9 um", T="1e12 K", p="0.3 Pa", extra=""), ["temperature = 1e+12 K", "Tbar", "[0, 1e+06]"]),
    (RBC.format(R0="3.9 um", T="310 K", p="1 MPa", extra=""), ["pressure = 1e+06 Pa", "[-10, 10]"]),
    ('[shell]\ngamma = 1e6\n[conditions]\ntbar = 1e7\n[effects]\nactivation = "num"\n', ["tbar = 1", "[0, 1e+06]"]),
    ('[shell]\ngamma = 1e300\n[conditions]\ntbar = 1.0\n[effects]\nactivation = "num"\n', ["gamma = 1e+300",
                                                                                           "1e+16]"]),
    ('[shell]\ngamma = 1e6\n[conditions]\ntbar = 1.0\ntime_ratio = inf\n[effects]\nactivation = "num"\n',
     ["ln_time_ratio", "[0, 10000]"]),
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", ["nested deeper"]),
])
def test_hostile_scene_inputs_exit_2_naming_the_field(tmp_path, capsys, text, words):
    p = tmp_path / "s.toml"
    p.write_text(text)
    assert cli.main(["run", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "bad input" in err, err
    for w in words:
        assert w in err, err


def test_decimal_comma_is_refused_also_from_python():
    with pytest.raises(sc.SceneError, match="comma"):
        sc.quantity("R0", "3,9 um")
    assert sc.quantity("R0", "3.9 um") == pytest.approx(3.9e-6)


def test_scene_cost_is_every_flow_integrated(monkeypatch):
    """The cost is read off the records (no wrapper in the runner); here a test-only counter at
    rg.flow.run checks that the records' flows/nfev miss none (the kappa criterion's own D_R bracket, the
    combined criterion's flows, the flow output)."""
    from shellbuckle.rg import flow as _flow

    seen = {"flows": 0, "nfev": 0}
    inner = _flow.run

    def counting(*a, **k):
        summ, traj = inner(*a, **k)
        seen["flows"] += 1
        seen["nfev"] += summ.nfev
        return summ, traj

    monkeypatch.setattr(_flow, "run", counting)
    s = _scene(shell={"gamma": 1e9}, conditions={"tbar": 1.4e4, "p_ratio": 0.4}, outputs=["pc", "flow"],
               effects={"renormalization": ["dr", "kn", "kappa"], "combination": ["combined-dr"]})
    res = s.run()
    assert res.cost.flows == seen["flows"] and res.cost.rhs_evaluations == seen["nfev"] > 0


def test_flow_rows_carry_validity():
    """A flow that hit max_steps is not converged (validity.flow), the row untrusted, the scene's exit code 3."""
    s = sc.Scene.from_dict({"shell": {"gamma": 1e8}, "conditions": {"tbar": 1.0, "p_ratio": [0.5]},
                            "effects": {"renormalization": ["kn"]}, "outputs": ["flow"],
                            "accuracy": {"max_steps": 10}})
    (f,) = s.run().flows
    assert f.status == "max_steps" and f.flags == ["not_converged"] and not f.trusted and not f.converged
    res = sc.Scene.from_dict({"shell": {"gamma": 1e8}, "conditions": {"tbar": 1.0, "p_ratio": [0.5]},
                              "effects": {"renormalization": ["kn"]}, "outputs": ["flow"]}).run()
    (g,) = res.flows
    assert g.status == "end" and g.trusted and g.flags == [] and res.exit_code() == 0
    assert dataclasses.replace(res, flows=[f]).exit_code() == 3


@pytest.mark.parametrize("exc, flags, note, code", [
    (errors.InputError("gamma = 1e8: the method allows gamma <= 1.9e5"), ["no_answer", "outside_validity"], "refused:",
     3),
    (RuntimeError("no bracket"), ["no_answer", "not_converged"], "failed:", 3),
])
def test_a_row_whose_builder_raises_has_no_answer_and_says_why(monkeypatch, exc, flags, note, code):
    def raising(scene, criterion, **kw):
        raise exc

    monkeypatch.setattr(scene_run, "_pc_record", raising)
    res = _scene(shell={"gamma": 1e6}, conditions={"tbar": 1.0}, effects={"renormalization": ["kn"]}).run()
    (e,) = res.critical_pressures
    assert e.pc_ratio is None and e.flags == flags and not e.trusted and e.note.startswith(note)
    assert str(exc) in e.note and res.exit_code() == code and res.exit_code(best_effort=True) == code


def test_tension_scene_barrier_figure_draws_the_models_own_pogorelov_barrier():
    """A model's scene draws its own Pogorelov barrier (api's, shellbuckle.barrier.model_pogorelov), not the paper's
    Pogorelov form; the paper's fits it draws are named as the paper's."""
    pytest.importorskip("matplotlib")
    import shellbuckle as sb
    from generated import classical
    from shellbuckle.scenes.figures import scene_figures

    s = _tension_scene(["pc"], {"activation": ["num", "pogorelov"]})
    fig = scene_figures(s, s.run())["barrier"]
    (ax,) = fig.axes[:1]
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert "F_B/kT, pogorelov(tension)" in labels and "F_B/kT, pogorelov" not in labels
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "F_B/kT, pogorelov(tension)")
    x, f = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    i = len(x) // 2
    want = sb.barrier(x[i] / 3.0, 1e6, s.shell.nu, model="pogorelov", shell_model="tension",
                      model_params={"tension": 2.0}).F_B_over_YR0sq * classical.YR2_over_kT(1e6, 1.0)
    assert f[i] == pytest.approx(want, rel=1e-12)
    assert "num: the paper's barrier fits" in fig._shellbuckle_caption
