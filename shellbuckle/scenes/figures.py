"""Figures of a computed scene (`shellbuckle run --plot DIR`): the flow of the scene's model and its
barrier landscape, drawn with shellbuckle.plots.  This module imports nothing of shellbuckle.scenes (the
scene passes itself in), so the scene runner may import it without a cycle."""

from __future__ import annotations

import math
from pathlib import Path

from shellbuckle.params import FIT_MODELS
from shellbuckle.plots import barrier_landscape_figure, fit_barrier_curves, flow_figure, save


def _scene_extra(scene, res) -> str:
    p = res.parameters
    bits = []
    if p.get("model", "paper") != "paper":
        mp = ", ".join(f"{k} = {v:.4g}" for k, v in sorted(p.get("model_params", {}).items()))
        bits.append(f"model {p['model']}" + (f" ({mp})" if mp else ""))
    if p.get("R0_m"):
        bits.append(f"R0 = {p['R0_m']:.3g} m")
    if p.get("temperature_K"):
        bits.append(f"T = {p['temperature_K']:.4g} K")
    if p.get("l_el_m"):
        bits.append(f"l_el = {p['l_el_m']:.3g} m")
    return ", ".join(bits)


def scene_flows(scene, res, max_pressures: int = 3):
    """Flows to show for a scene: at its pressures, else at p = 0 and just below the first RG p_c.

    Each is shellbuckle.scenes.scene_trajectory: the scene's model, kernels and accuracy, the same flow as
    the scene's flow rows (whose thinned points lie on it)."""
    ps = list(scene.p_ratios)[:max_pressures]
    if not ps:
        ps = [0.0]
        rg = [e for e in res.critical_pressures if e.effect == "renormalization" and e.pc_ratio is not None]
        if rg:
            ps.append(rg[0].pc_ratio * (1 - 1e-3))
    return [scene.trajectory(p) for p in ps]


def scene_figures(scene, res) -> dict:
    """{"flow": Figure, "barrier": Figure} for a computed scene (Scene, SceneResult)."""
    name, tbar, gamma, nu = res.name, scene.tbar, scene.gamma, scene.shell.nu
    extra = _scene_extra(scene, res)
    l_star = {e.criterion: e.l_star_over_l_el for e in res.critical_pressures if e.l_star_over_l_el is not None}
    figs = {"flow": flow_figure(scene_flows(scene, res), tbar, gamma, l_star, name=name, nu=nu, extra=extra,
                                kernels=scene.kernels())}
    models = [m for m in scene.effects.activation if m in FIT_MODELS] or list(FIT_MODELS)
    apc = {e.barrier_model: e.pc_ratio for e in res.critical_pressures if e.effect == "activation"}
    shown = [v for v in list(apc.values()) + list(scene.p_ratios) if v is not None and math.isfinite(v)]
    from shellbuckle.scenes.records import pc_scale

    scale = pc_scale(scene)  # p_c(model)/p_c(0): a model's pressures reach its own classical p_c
    p_max = min(1.5 * scale, max([scale] + [1.1 * v for v in shown]))  # the Pogorelov p_c can exceed p_c(0)
    curves = fit_barrier_curves(tbar, gamma, nu, models, exponent=scene.effects.exponent, p_max=p_max)
    own = None if scene.paper_model else _model_pogorelov_curve(scene, p_max)
    if own is not None:  # the model's own Pogorelov barrier replaces the paper's Pogorelov form
        curves.pop("pogorelov", None)
        curves[own[0]] = own[1]
        if "pogorelov" in apc:  # the scene's pogorelov activation row is the model's own (api._compute)
            apc[own[0]] = apc.pop("pogorelov")
    sim = [(b.p_ratio, b.F_B_over_kT, None if b.error_estimate_over_YR0sq is None else
            b.error_estimate_over_YR0sq * b.F_B_over_kT / b.F_B_over_YR0sq)
           for b in res.barriers if b.model == "simulate" and b.F_B_over_kT]
    asked = [m for m in scene.effects.activation if m in FIT_MODELS]
    note = "" if asked else "fit models not asked for by the scene, shown for comparison"
    if not scene.paper_model:  # the fits know only the paper's shell: say so on the figure (flag paper_component)
        fits = [m for m in curves if m in ("num", "app")]
        note = "; ".join(filter(None, [note, f"{', '.join(fits)}: the paper's barrier fits, not the model "
                                             f"{scene.model_name!r} (paper_component: not trusted)" if fits else "",
                                       f"{own[0]}: the model's own Pogorelov barrier (the paper's ridge)"
                                       if own is not None else "",
                                       f"the simulated points are the model {scene.model_name!r}'s axisymmetric "
                                       "shell" if sim else ""]))
    figs["barrier"] = barrier_landscape_figure(
        curves, tbar, gamma, scene.p_ratios, apc, scene.conditions.ln_time_ratio, sim, name=name, nu=nu,
        pc0_Pa=res.parameters.get("pc0_Pa"), extra="; ".join(filter(None, [extra, note])),
    )
    return figs


def _model_pogorelov_curve(scene, p_max: float, points: int = 300):
    """("pogorelov(<model>)", (p/p_c(0), F_B/kT)) of the scene's model's own Pogorelov barrier
    (shellbuckle.barrier.model_pogorelov), or None if the model has none (refused, e.g. kappa6)."""
    import numpy as np

    from generated import classical
    from shellbuckle.barrier import model_pogorelov as mp
    from shellbuckle.errors import InputError

    try:
        mb = mp.bind(scene.model_name, dict(scene.model_params))
    except InputError:
        return None
    x = np.linspace(0.01, p_max, points)
    to_kT = classical.YR2_over_kT(scene.gamma, scene.tbar)
    fb = np.array([mp.barrier(mb, float(v), scene.gamma, scene.shell.nu) * to_kT for v in x])
    return f"pogorelov({scene.model_name})", (x, np.where(np.isfinite(fb), fb, np.nan))


def write_scene_figures(scenes, results, folder, fmt: str | None = None) -> list[Path]:
    """run --plot DIR: FOLDER/<scene>_flow.png and FOLDER/<scene>_barrier.png per scene."""
    folder = Path(folder)
    files = []
    for sc, res in zip(scenes, results):
        stem = "".join(c if c.isalnum() or c in "-_." else "_" for c in res.name) or "scene"
        for kind, fig in scene_figures(sc, res).items():
            files.append(save(fig, folder / f"{stem}_{kind}", fmt or "png"))
    return files
