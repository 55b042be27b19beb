"""Scenes: a physical shell, its conditions, the effects asked for, and what to compute.

    shellbuckle run                         (the built-in scenes: polymer capsule, red blood cell, bacterium)
    shellbuckle run my_scene.toml --json

A scene (docs/reference/scenes.md) names

* a shell, by material (E, h, R0, nu), by moduli (kappa, Y, R0, nu) or
  dimensionless (gamma, nu) -- kappa = E h^3/(12(1-nu^2)), Y = E h (Sec. I),
  gamma = Y R0^2/kappa (Eq. eq:FvK);
* conditions: a temperature (or, dimensionless, Tbar = kB T sqrt(gamma)/kappa,
  Eq. eq:barT), pressures (in Pa or as p/p_c(0), p_c(0) = 4 sqrt(kappa Y)/R0^2,
  Eq. eq:pcb) and t_exp/tau (Sec. III.C, F_B = kB T ln(t_exp/tau));
* effects: renormalization (criterion dr | kn | kappa), thermal activation
  (barrier model num | app | pogorelov | simulate) and their combination
  (combined-dr | combined-kn, Eq. bcT3);
* outputs: pc, q_star, l_star, barrier, kramers_time, flow.

Only what a scene asks for is computed; the result reports what was computed and
what it cost (flows integrated, RHS evaluations, barrier evaluations, wall time).

One path: every critical pressure of a scene is the record of
:func:`shellbuckle.api.pc_record` (what `shellbuckle pc` prints and a sweep row holds),
every barrier the record of the builder `barrier` uses (:func:`shellbuckle.api.barrier`
for the fits and the axisymmetric simulation, ``shell3d.records.barrier_record`` for the 3D
saddle), and their ``converged``/``flags``/``trusted`` come from shellbuckle.validity.
Flows and RHS evaluations are read off those records (``flows``, ``nfev``).
Inputs are checked through the one range table (shellbuckle.params.RANGES).

Quantities in TOML files carry units ("0.1 GPa", "1 nm", "10 um", "300 K",
"1 kPa"), parsed by pint (the optional extra ``units``).  Python callers may also
pass plain numbers, read as SI.

The package (docs/reference/scenes.md): units (pint, quantity), checks (SceneError, the field checks), parts (Shell,
Conditions, Effects), spec (Scene, from_dict/from_toml, the built-in scenes in data/), records (the record of
each row), run (run_scene), results (the rows and the result), report (format_table), figures (`run --plot`).
The command `shellbuckle run` lives in shellbuckle.cli.scenes.
"""

from shellbuckle.params import COMBINED_CRITERIA, FIT_MODELS, RG_CRITERIA, SCENE_BARRIER_MODELS  # noqa: F401
from shellbuckle.scenes.checks import SceneError, SceneWarning
from shellbuckle.scenes.parts import Conditions, Effects, Shell
from shellbuckle.scenes.records import scene_trajectory
from shellbuckle.scenes.report import format_table
from shellbuckle.scenes.results import BarrierEntry, Cost, CriticalPressureEntry, FlowEntry, SceneResult
from shellbuckle.scenes.run import FLOW_POINTS, run_scene
from shellbuckle.scenes.spec import (
    DEFAULT_OUTPUTS,
    DEFAULT_SCENES,
    OUTPUTS,
    Scene,
    default_scene_paths,
    default_scenes,
    load_scene,
)
from shellbuckle.scenes.units import DIMENSIONS, K_B, quantity, unit_registry

__all__ = [
    "BarrierEntry", "COMBINED_CRITERIA", "Conditions", "Cost", "CriticalPressureEntry", "DEFAULT_OUTPUTS",
    "DEFAULT_SCENES", "DIMENSIONS", "Effects", "FIT_MODELS", "FLOW_POINTS", "FlowEntry", "K_B", "OUTPUTS",
    "RG_CRITERIA", "SCENE_BARRIER_MODELS", "Scene", "SceneError", "SceneResult", "SceneWarning", "Shell",
    "default_scene_paths", "default_scenes", "format_table", "load_scene", "quantity", "run_scene",
    "scene_trajectory", "unit_registry",
]
