"""Outputs people look at and load: sweep Datasets, Parquet, figures, progress, the top-level API."""

from __future__ import annotations

import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
pytest.importorskip("matplotlib")

import shellbuckle as sb  # noqa: E402
from shellbuckle import plots  # noqa: E402
from shellbuckle.progress import Progress  # noqa: E402
from shellbuckle.rg.flow import Accuracy  # noqa: E402
from shellbuckle.sweep import run_sweep  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
SPEC = {
    "title": "outputs test",
    "axes": {"criterion": ["kn"], "tbar": [8.0, 0.5, 2.0], "gamma": [1e8, 1e6]},
    "accuracy": {"rtol": 1e-6, "atol": 1e-8, "p_tol": 1e-8},
}
ACC = Accuracy(rtol=1e-6, atol=1e-8, p_tol=1e-8)


def _sweep(out, **kw):
    return run_sweep(SPEC, out, workers=1, progress=False, stream=io.StringIO(), **kw)


@pytest.fixture(scope="module")
def csv_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "grid.csv"
    _sweep(out)
    return out


# ----------------------------------------------------------------------------- Dataset


def test_dataset_is_indexed_by_the_axes_in_spec_order(csv_sweep):
    ds = sb.sweep.load(csv_sweep)
    assert ds.pc_ratio.dims == ("criterion", "tbar", "gamma", "nu", "ln_time_ratio")
    assert dict(ds.sizes) == {"criterion": 1, "tbar": 3, "gamma": 2, "nu": 1, "ln_time_ratio": 1}
    assert list(ds.tbar.values) == [8.0, 0.5, 2.0] and list(ds.gamma.values) == [1e8, 1e6]
    assert list(ds.criterion.values) == ["kn"]
    assert (ds.status == "ok").all()
    assert ds.attrs["accuracy.rtol"] == 1e-6 and ds.attrs["accuracy.max_steps"] == 200_000
    assert ds.attrs["barrier_model"] == "num" and ds.attrs["points_ok"] == 6
    # the value at a coordinate is the one computed for that point
    direct = sb.critical_pressure(2.0, 1e6, "kn", ACC).pc_ratio
    assert float(ds.pc_ratio.sel(tbar=2.0, gamma=1e6).squeeze()) == direct
    # p_c falls with temperature (KN, Fig. pcs) at every gamma
    pc = ds.pc_ratio.squeeze().sortby("tbar")
    assert (pc.diff("tbar") < 0).all()
    assert sb.sweep.load(csv_sweep, squeeze=True).pc_ratio.dims == ("tbar", "gamma")


def test_failed_point_is_nan_with_its_status(tmp_path, monkeypatch):
    from shellbuckle import api

    real = api.pc_record

    def flaky(criterion, tbar, gamma, **kw):
        if tbar == 0.5 and gamma == 1e6:
            raise RuntimeError("no bracket (test)")
        return real(criterion, tbar, gamma, **kw)

    monkeypatch.setattr(api, "pc_record", flaky)
    out = tmp_path / "flaky.csv"
    rep = _sweep(out)
    assert rep.errors == 1
    ds = sb.sweep.load(out)
    bad = ds.sel(tbar=0.5, gamma=1e6).squeeze()
    assert str(bad.status.values) == "RuntimeError: no bracket (test)"
    assert math.isnan(bad.pc_ratio) and math.isnan(bad.q_star_over_q_el) and math.isnan(bad.boundary)
    good = ds.pc_ratio.where(ds.status == "ok")
    assert int(good.notnull().sum()) == 5 and ds.attrs["points_ok"] == 5


def test_unfinished_journal_loads_with_missing_points(csv_sweep, tmp_path):
    lines = csv_sweep.read_text().splitlines(keepends=True)  # header, then tbar 8 (2 rows), 0.5 (2), 2 (2)
    part = tmp_path / "part.csv"
    part.write_text("".join(lines[:4]) + lines[4][:-10])  # the last two rows lost, one of them torn
    ds = sb.sweep.load(part)  # without the spec the axes know only what the rows hold
    assert list(ds.tbar.values) == [8.0, 0.5] and ds.attrs["points_missing"] == 1
    assert str(ds.status.sel(tbar=0.5, gamma=1e6).squeeze().values) == "missing"
    full = sb.sweep.load(part, spec=SPEC)
    assert list(full.tbar.values) == [8.0, 0.5, 2.0] and full.attrs["points_missing"] == 3
    assert int((full.status == "missing").sum()) == 3 and int(full.pc_ratio.notnull().sum()) == 3


def test_parquet_round_trip_equals_csv(csv_sweep, tmp_path):
    pytest.importorskip("pyarrow")
    from shellbuckle.cli import main

    out = tmp_path / "grid.parquet"
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[axes]\ncriterion = ["kn"]\ntbar = [8.0, 0.5, 2.0]\ngamma = [1e8, 1e6]\n'
        "[accuracy]\nrtol = 1e-6\natol = 1e-8\np_tol = 1e-8\n"
    )
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert out.read_bytes()[:4] == b"PAR1" and not (tmp_path / "grid.parquet.journal.csv").exists()
    a, b = sb.sweep.load(csv_sweep), sb.sweep.load(out)
    for name in ("pc_ratio", "q_star_over_q_el", "l_star_over_R0", "boundary", "nfev", "status", "point_id"):
        xr.testing.assert_equal(a[name], b[name])
    assert {k: v for k, v in a.attrs.items() if k != "source"} == {k: v for k, v in b.attrs.items() if k != "source"}
    nc = tmp_path / "grid.nc"
    b.to_netcdf(nc)  # the scipy (netCDF3) engine suffices: no bool attributes, strings as char arrays
    xr.testing.assert_equal(sb.sweep.load(nc).pc_ratio, b.pc_ratio)


# ----------------------------------------------------------------------------- figures


@pytest.fixture(scope="module")
def flow_fig():
    tr = sb.flow(1.0, 1e8, 0.5, ACC)
    return tr, plots.flow_figure(tr, 1.0, 1e8, {"kn": 2.0}, name="test shell")


def test_flow_figure_axes_lines_and_caption(flow_fig):
    tr, fig = flow_fig
    a1, a2 = fig.axes
    labels = [ln.get_label() for ln in a1.get_lines()]
    assert {r"$\kappa_R/\kappa$", r"$Y_R/Y$", r"$p_R/p_c(0)$"} <= set(labels)
    k_line = a1.get_lines()[labels.index(r"$\kappa_R/\kappa$")]
    np.testing.assert_array_equal(k_line.get_xdata(), 1.0 / tr.x)
    # l_el at 1 and l_th at sqrt(16 pi/(3 Tbar)) marked on the length axis, l* too
    xs = {round(float(ln.get_xdata()[0]), 6) for ln in a1.get_lines() if len(ln.get_xdata()) == 2}
    assert {1.0, round(math.sqrt(16 * math.pi / 3), 6), 2.0} <= xs
    d_labels = [ln.get_label() for ln in a2.get_lines()]
    bare = a2.get_lines()[d_labels.index("$D$ bare")]
    x = bare.get_xdata()
    np.testing.assert_allclose(bare.get_ydata(), x**4 - 2 * 0.5 * x**2 + 1.0, rtol=1e-12)  # D = kappa q^4 - p R0 q^2/2 + Y/R0^2
    assert a2.get_yscale() == "log" and "R_0^2/Y" in a2.get_ylabel() and "q_{el}" in a2.get_xlabel()
    assert fig._shellbuckle_caption == "test shell: Tbar = 1, gamma = 1e+08"


def test_png_and_svg_files(flow_fig, tmp_path):
    _, fig = flow_fig
    png = plots.save(fig, tmp_path / "f")  # no suffix: png
    svg = plots.save(fig, tmp_path / "f.png", "svg")  # --format wins over the suffix
    assert png.name == "f.png" and png.read_bytes()[:8] == PNG and png.stat().st_size > 10_000
    head = svg.read_bytes()[:400]
    assert svg.name == "f.svg" and b"<svg" in head
    with pytest.raises(plots.PlotError, match="suffix .pdf"):
        plots.out_path(tmp_path / "f.pdf")


def test_cli_flow_and_run_write_figures(tmp_path):
    from shellbuckle.cli import main

    f = tmp_path / "flow.svg"
    assert main(["flow", "--tbar", "1", "--p-ratio", "0.5", "--rtol", "1e-6", "--csv", str(tmp_path / "f.csv"),
                 "--plot", str(tmp_path / "flow.png"), "--format", "svg"]) == 0
    assert b"<svg" in f.read_bytes()[:400] and not (tmp_path / "flow.png").exists()
    scene = tmp_path / "my_shell.toml"
    scene.write_text(
        'name = "my shell"\noutputs = ["pc", "l_star", "barrier"]\n[shell]\ngamma = 1e8\n'
        "[conditions]\ntbar = 1.0\np_ratio = 0.5\n[effects]\nrenormalization = \"kn\"\nactivation = [\"num\", \"app\"]\n"
        "[accuracy]\nrtol = 1e-6\natol = 1e-8\np_tol = 1e-8\n"
    )
    figs = tmp_path / "figs"
    assert main(["run", str(scene), "--plot", str(figs)]) == 0
    files = sorted(p.name for p in figs.iterdir())
    assert files == ["my_shell_barrier.png", "my_shell_flow.png"]
    assert all((figs / n).read_bytes()[:8] == PNG for n in files)


def test_scene_barrier_figure_marks_pressures_and_activation_pc():
    from shellbuckle.scenes import Scene, run_scene
    from shellbuckle.scenes.figures import scene_figures

    scene = Scene.from_dict({
        "name": "capsule", "outputs": ["pc", "barrier"], "shell": {"gamma": 1e8},
        "conditions": {"tbar": 1.0, "p_ratio": [0.3, 0.6]},
        "effects": {"activation": ["num", "pogorelov"]},
    })
    res = run_scene(scene)
    fig = scene_figures(scene, res)["barrier"]
    (ax,) = fig.axes
    vlines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]]
    xs = [float(ln.get_xdata()[0]) for ln in vlines]
    assert 0.3 in xs and 0.6 in xs
    pcs = {e.barrier_model: e.pc_ratio for e in res.critical_pressures}
    for m in ("num", "pogorelov"):
        assert any(math.isclose(x, pcs[m]) for x in xs)
        curve = next(ln for ln in ax.get_lines() if ln.get_label() == f"F_B/kT, {m}")
        # the curve crosses ln(t_exp/tau) = 1 at the activation p_c
        assert float(np.interp(pcs[m], curve.get_xdata(), curve.get_ydata())) == pytest.approx(1.0, rel=2e-2)
    assert ax.get_yscale() == "log" and "k_BT" in ax.get_ylabel()
    assert fig._shellbuckle_caption.startswith("capsule: Tbar = 1, gamma = 1e+08, nu = 0.3333")


def test_axisym_barrier_figure(tmp_path):
    from shellbuckle.barrier import axisym

    res = axisym.barrier(1e4, 0.3, 0.5, refine=False)
    fig = plots.barrier_figure(res)
    a1, a2 = fig.axes
    F = a1.get_lines()[0].get_ydata()
    assert max(F) == pytest.approx(res.F_B_over_YR2 * 1e6, rel=1e-9)  # the barrier is the maximum of F(zeta)
    assert a2.get_aspect() == 1.0
    from shellbuckle.cli import barrier as barrier_cli

    p = barrier_cli._plot(res, str(tmp_path / "b.svg"))
    assert b"<svg" in Path(p).read_bytes()[:400]


def test_pTJump_b_shows_both_minima(tmp_path):
    """Fig. pTJump(b): at Tbar = 0.011 (above the jump of l*) D_R has two minima just above p_c, a positive one at
    l_el and one near 1.4 l_el that has dived below 0 (l* = 1.4 l_el); the symlog axis shows both."""
    from matplotlib.figure import Figure

    from shellbuckle.figures import pTJump_b_axes, pTJump_profiles

    rows = pTJump_profiles(Accuracy(p_tol=1e-8), tbars=(0.011,))
    lel = math.pi * 1e8**-0.25

    def local_minima(side):
        pr = [r for r in rows if r["side"] == side]
        return [(pr[i]["ell_over_R0"] / lel, pr[i]["D_R"]) for i in range(1, len(pr) - 1)
                if pr[i]["D_R"] < pr[i - 1]["D_R"] and pr[i]["D_R"] <= pr[i + 1]["D_R"]]

    above = local_minima("above")
    first = [d for l, d in above if abs(l - 1.0) < 0.02]
    second = [d for l, d in above if 1.25 < l < 1.55]
    assert first and 0 < first[0] < 0.01, above
    assert second and second[0] < 0, above
    assert any(abs(l - 1.0) < 0.02 and d > 0 for l, d in local_minima("below"))
    ax = Figure().subplots()
    pTJump_b_axes(ax, rows)
    lo, hi = ax.get_ylim()
    assert ax.get_yscale() == "symlog" and lo < second[0] and hi > 1.0 and len(ax.get_lines()) >= 2
    from shellbuckle.figures import _write_csv

    _write_csv(tmp_path / "b.csv", rows)  # plain numbers (not numpy reprs) in pTJump_b.csv
    lines = (tmp_path / "b.csv").read_text().splitlines()
    assert lines[0] == "tbar,p_ratio,side,ell_over_R0,D_R"
    assert all(math.isfinite(float(c)) for line in lines[1:] for i, c in enumerate(line.split(",")) if i != 2)


# ----------------------------------------------------------------------------- progress, API


def test_plain_progress_uses_the_calibration_until_work_is_done():
    s = io.StringIO()
    p = Progress(10, stream=s, min_interval=0.0, seconds_per_unit=2.0)
    assert p.eta() == 20.0 and "ETA 0:20" in p.line()
    p.update(0, force=True)
    assert "\r" not in s.getvalue() and s.getvalue().endswith("\n")


def test_tqdm_bar_on_a_terminal():
    s = io.StringIO()
    p = Progress(4, done=1, stream=s, use_tqdm=True, label="points", min_interval=0.0)
    assert p._bar is not None
    p.update(3)
    p.close()
    out = s.getvalue()
    assert "4/4" in out and "points" in out and "\r" in out


def test_import_is_cheap_and_api_is_lazy():
    code = ("import sys, shellbuckle as sb; assert 'numba' not in sys.modules, 'numba at import'; "
            "assert 'critical_pressure' in dir(sb); sb.Scene; assert 'numba' in sys.modules or True; "
            "print(sb.critical_pressure.__module__, sb.Scene.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["shellbuckle.api", "shellbuckle.scenes.spec"]
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        sb.nope  # noqa: B018


def test_api_barrier_units():
    b = sb.barrier(0.5, 1e8, 0.3, "num", tbar=2.0)
    from shellbuckle.barrier.fits import barrier, barrier_over_kT

    assert b.F_B_over_YR0sq == float(barrier(0.5, 1e8, 0.3, "num"))
    # kT/(Y R0^2) = Tbar gamma^(-3/2); with alpha = 1.52 the kT value keeps gamma^(-0.02)
    assert b.F_B_over_kT == pytest.approx(b.F_B_over_YR0sq * 1e8**1.5 / 2.0, rel=1e-12)
    assert b.F_B_over_kT == pytest.approx(float(barrier_over_kT(0.5, 2.0, 0.3, "num", exponent=1.52, gamma=1e8)),
                                          rel=1e-12)
    with pytest.raises(ValueError, match="model = 'x'"):
        sb.barrier(0.5, 1e8, 0.3, "x")


def test_api_doc_examples(tmp_path, monkeypatch):
    """Every ```python block of docs/reference/api.md runs, in order, in one namespace (its asserts check)."""
    import re

    text = (Path(__file__).resolve().parents[1] / "docs" / "reference" / "api.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"docs/reference/api.md[block {i}]", "exec"), ns)  # noqa: S102
    assert (tmp_path / "flow.png").read_bytes()[:8] == PNG and (tmp_path / "grid.csv").exists()


def test_without_matplotlib_the_error_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # import matplotlib.figure now raises ImportError
    tr = sb.flow(1.0, 1e8, 0.5, ACC)
    with pytest.raises(plots.PlotError, match=r"pip install 'shellbuckle\[plot\]'"):
        plots.flow_figure(tr, 1.0, 1e8)
    from shellbuckle.cli import main

    assert main(["flow", "--tbar", "1", "--p-ratio", "0.5", "--rtol", "1e-6", "--plot", "x.png"]) == 2



def test_api_simulation_criterion_is_the_pc_record(monkeypatch):
    """sb.critical_pressure(..., "simulation") returns the simulation's record with attribute access (the
    simulation itself takes minutes: replaced here by a record of the same shape)."""
    scene = pytest.importorskip("shellbuckle.simulate.scene")
    seen = {}

    def fake(tbar, gamma, nu=1.0 / 3.0, model=None, model_params=None):
        seen.update(tbar=tbar, gamma=gamma, nu=nu, model=model, model_params=model_params)
        return {"tbar": tbar, "gamma": gamma, "criterion": "simulation", "pc_ratio": 0.61, "q_star_over_q_el": None,
                "l_star_over_l_el": None, "l_star_over_R0": None, "boundary": None, "pc_error": 0.02, "note": "",
                "converged": True, "flags": []}

    monkeypatch.setattr(scene, "thermal_pc_record", fake)
    r = sb.critical_pressure(2.0, 1e5, "simulation", nu=0.3)
    assert seen == {"tbar": 2.0, "gamma": 1e5, "nu": 0.3, "model": None, "model_params": None}
    assert r.pc_ratio == 0.61 and r.pc_error == 0.02 and r.criterion == "simulation"


def test_pc_curve_interleaved_chunks_keep_tbar_order_and_values():
    """Fig. pcs on 2 processes (interleaved Tbar chunks, hints from the chunk's own neighbours)
    returns the rows in Tbar order with the serial values to the root tolerance."""
    from shellbuckle.figures import pc_curve
    from shellbuckle.rg.flow import Accuracy

    tb = np.logspace(-1, 2, 5)
    acc = Accuracy(p_tol=1e-7, rtol=1e-8, atol=1e-10)
    serial = pc_curve(tb, 1e8, ("dr", "kn"), acc, processes=1)
    par = pc_curve(tb, 1e8, ("dr", "kn"), acc, processes=2)
    order = [(float(t), c) for t in tb for c in ("dr", "kn")]
    assert [(r["tbar"], r["criterion"]) for r in serial] == order
    assert [(r["tbar"], r["criterion"]) for r in par] == order
    for a, b in zip(serial, par):
        assert abs(a["pc_ratio"] - b["pc_ratio"]) < 10 * acc.p_tol, (a, b)


def test_figure_data_are_the_records_of_the_same_inputs():
    """Issue 20: a figure's numbers and flags are those of `shellbuckle pc` for the same inputs (one path)."""
    from shellbuckle.api import pc_record
    from shellbuckle.figures import fbarr_curve, pc_curve
    from shellbuckle.rg.flow import Accuracy

    acc = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
    for row in pc_curve([0.01, 100.0], 1e8, ("dr", "kn", "kappa"), acc, processes=1):
        rec = pc_record(row["criterion"], row["tbar"], 1e8, accuracy=acc)
        # the curve starts each bracket from its neighbour's p_c (a hint): both roots lie within p_tol of
        # the root, so they agree to 2 p_tol, not bit for bit
        if rec["pc_ratio"] is None:
            assert row["pc_ratio"] is None
        else:
            assert abs(row["pc_ratio"] - rec["pc_ratio"]) <= 2 * acc.p_tol
        assert row["flags"] == rec["flags"]
        assert row["trusted"] == rec["trusted"]
    (row,) = fbarr_curve([1.0], 1e8, accuracy=acc)
    assert row["renormalization_dr"] == pc_record("dr", 1.0, 1e8, accuracy=acc)["pc_ratio"]
    assert row["activation"] == pc_record("activation", 1.0, 1e8)["pc_ratio"]
    assert row["untrusted"] == ""
