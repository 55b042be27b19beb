"""Every RG command and API entry takes the model (issue 22): flow, curve, accuracy, sb.flow, the figures' curves.

Properties checked against independent computations: the bare kernel of a model's flow at the cutoff is the
paper's plus the declared term; tension 0 reproduces the paper's flow; the T -> 0 threshold of each RG criterion is
the model's classical p_c; a model's curve rows are the records of api.pc_point for the same model."""

import json
import subprocess
import sys

import numpy as np
import pytest

import shellbuckle as sb
from shellbuckle import figures
from shellbuckle.rg.accuracy import work_precision

TAU = 0.5


@pytest.fixture(scope="module")
def flows():
    paper = sb.flow(1.0, 1e5, 0.9)
    tension = sb.flow(1.0, 1e5, 0.9, model="tension", params={"tension": TAU})
    zero = sb.flow(1.0, 1e5, 0.9, model="tension", params={"tension": 0.0})
    return paper, tension, zero


def test_flow_names_its_model_and_the_paper_flow_stays_unnamed(flows):
    paper, tension, _ = flows
    assert paper.model == {}
    assert tension.model["model"] == "tension" and tension.model["model_params"] == {"tension": TAU}
    assert tension.model["classical_pc_ratio"] == pytest.approx(1 + TAU, rel=1e-12)


def test_bare_kernel_of_a_model_flow_is_the_paper_kernel_plus_the_declared_term(flows):
    """At the cutoff nothing has renormalized: D R0^2/Y gains sigma q^2 R0^2/Y = 2 tau x^2 (x = q/q_el)."""
    paper, tension, _ = flows
    assert tension.x[0] == paper.x[0]
    assert tension.d[0] - paper.d[0] == pytest.approx(2 * TAU * paper.x[0] ** 2, rel=1e-9)


def test_tension_zero_reproduces_the_paper_flow(flows):
    paper, _, zero = flows
    n = min(len(paper.x), len(zero.x))
    assert n > 10
    for a, b in ((paper.k, zero.k), (paper.P, zero.P), (paper.y, zero.y)):
        np.testing.assert_allclose(a[:n], b[:n], rtol=1e-9, atol=0)


@pytest.mark.parametrize("criterion", ["dr", "kn"])
def test_rg_threshold_reaches_the_classical_pc_of_the_model_as_T_goes_to_zero(criterion):
    """p_c(T) -> classical p_c of the model (1 + tau; sqrt(1 + K)) as T -> 0, with a deviation that shrinks
    like the paper's own 1 - p_c(T)/p_c(0) (the touching regime is non-analytic: ~2e-3 left at Tbar = 1e-8)."""
    for model, params, classical in (("tension", {"tension": TAU}, 1 + TAU), ("substrate", {"K": 1.0}, np.sqrt(2))):
        dev = []
        for t in (1e-4, 1e-8):
            paper = 1 - sb.critical_pressure(t, 1e8, criterion).pc_ratio
            r = sb.critical_pressure(t, 1e8, criterion, model=model, model_params=params)
            dev.append(classical - r.pc_ratio)
            assert 0 < dev[-1] < 1.5 * classical * paper, (model, t)
        assert dev[1] < 0.3 * dev[0], model


def test_curve_rows_of_a_model_are_its_pc_records():
    tb = [1e-2, 1.0, 10.0]
    rows = figures.pc_curve(tb, 1e8, ("dr", "kn"), processes=1, model="tension", model_params={"tension": TAU})
    assert len(rows) == 6
    for r in rows:
        assert r["model"] == "tension" and r["model_params"] == {"tension": TAU}
        _, rec = sb.api.pc_point(r["criterion"], r["tbar"], 1e8, model="tension", model_params={"tension": TAU},
                                 check_interval=False)
        assert r["pc_ratio"] == pytest.approx(rec["pc_ratio"], abs=1e-8)
    paper = figures.pc_curve(tb, 1e8, ("dr",), processes=1)
    assert all("model" not in r for r in paper)
    assert all(t["pc_ratio"] > p["pc_ratio"] for t, p in zip(rows[::2], paper))  # a tension stiffens the shell


def test_work_precision_runs_the_model():
    from shellbuckle import models

    kernels, _ = models.bind("tension", {"tension": TAU})
    rows = work_precision(1.0, 1e8, ("kn",), rtols=(1e-6, 1e-9), repeat=1, kernels=kernels)
    ref = sb.critical_pressure(1.0, 1e8, "kn", model="tension", model_params={"tension": TAU}).pc_ratio
    assert rows[-1]["reference"] == pytest.approx(ref, abs=1e-8)
    assert rows[-1]["error"] < 1e-7


def test_cli_flow_and_pc_take_model_and_set(tmp_path):
    out = subprocess.run([sys.executable, "-m", "shellbuckle", "flow", "--tbar", "1", "--gamma", "1e5",
                          "--p-ratio", "0.9", "--model", "substrate", "--set", "K=1"],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0].startswith("# model substrate (K=1;") and out[1].startswith("q_over_q_el,")
    bad = subprocess.run([sys.executable, "-m", "shellbuckle", "flow", "--tbar", "1", "--p-ratio", "0.9",
                          "--model", "substrate", "--set", "tension=1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "parameter 'tension' unknown" in bad.stderr
    rec = json.loads(subprocess.run([sys.executable, "-m", "shellbuckle", "pc", "--tbar", "1e-4", "--json",
                                     "--model", "substrate", "--set", "K=1"],
                                    capture_output=True, text=True, check=True).stdout)
    api = sb.critical_pressure(1e-4, 1e8, "dr", model="substrate", model_params={"K": 1.0})
    assert rec["model"] == "substrate" and rec["pc_ratio"] == api.pc_ratio


@pytest.mark.parametrize("model,params,at_end", [("tension", {"tension": TAU}, True), ("kappa6", {"kappa6": 0.1}, True),
                                                 ("substrate", {"K": 1.0}, False)])
def test_newton_on_the_sensitivities_runs_every_model(model, params, at_end):
    """The model's own end_slope (printed into its rg_stiff.py) against a central difference of its KN margin,
    and the Newton path against value-only Brent: the same root, in fewer flows where KN's minimum sits at the
    end point q = pi/R0 (tension, kappa6, as the paper's); with a substrate it sits inside (x* ~ 0.22 at
    Tbar = 1), the margin has no end-point slope and Newton falls back to Brent."""
    from shellbuckle import models
    from shellbuckle.rg.criteria import critical_pressure, margin
    from shellbuckle.rg.flow import Accuracy

    kernels, _ = models.bind(model, params)
    p = 0.6 * models.load(model).classical_pc_ratio(params)
    m = margin("kn", p, 1.0, 1e8, kernels=kernels, slopes=True)
    assert (m.slope is not None) == at_end
    if at_end:
        dp = 1e-5
        fd = (margin("kn", p + dp, 1.0, 1e8, kernels=kernels).value
              - margin("kn", p - dp, 1.0, 1e8, kernels=kernels).value) / (2 * dp)
        assert abs(m.slope - fd) < 1e-3 * abs(fd)
    acc = Accuracy(p_tol=1e-8)
    brent = critical_pressure(1.0, 1e8, "kn", acc, kernels=kernels, newton=False)
    newton = critical_pressure(1.0, 1e8, "kn", acc, kernels=kernels)
    assert abs(newton.pc_ratio - brent.pc_ratio) < acc.p_tol
    # flow counts are the iterations' path (measured 232 -> 226 tension, 225 -> 216 kappa6, 224 -> 224 substrate;
    # the ratio is a bench matter): only that Newton costs no more is asserted
    assert newton.flows <= brent.flows


def test_models_say_which_solvers_they_reach():
    from shellbuckle.models import load

    assert load("tension").solvers() == {"rg": True, "pogorelov": True, "axisym": True, "mesh": True}
    assert load("paper").solvers() == {"rg": True, "pogorelov": True, "axisym": True, "mesh": True}
    k6 = load("kappa6").solvers()
    assert k6["rg"] is True and all("kappa_6" in k6[k] for k in ("pogorelov", "axisym", "mesh"))
    out = subprocess.run([sys.executable, "-m", "shellbuckle", "models", "--json"], capture_output=True, text=True,
                         check=True).stdout
    assert {r["model"]: r["solvers"]["mesh"] is True for r in json.loads(out)}["kappa6"] is False
