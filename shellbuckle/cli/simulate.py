"""The `simulate` command: one thermal simulation of the triangulated shell, written to HDF5.

    shellbuckle simulate --gamma 1e3 --tbar 10 --p-ratio 0.2 --n-vertices 642 --steps 40000 --out run.h5
    shellbuckle simulate ... --p-rate 2e-4 --stop-on-collapse      (a pressure ramp, p in p_c(0) per time unit)
    shellbuckle simulate ... --checkpoint run.npz [--resume]       (continue bit for bit)
    shellbuckle simulate ... --self-avoid --integrator ghmc --dt 0.05  (exact at any dt; the mesh stays valid)

--stop-on-collapse first equilibrates at the starting pressure (--equilibration-steps, default 2000 as the
study) and takes the thermal mean volume there as the reference (collapse.CollapseCriterion, the test of
the study's ramps); the trajectory starts after it.  --n-vertices defaults to the smallest mesh the
sampler's resolution rule calls resolved (checks.py: mean edge <= l_el/2); a coarser explicit mesh gives
an answer flagged under_resolved.  The summary (one JSON line) carries converged, flags and trusted
(shellbuckle.validity.simulation); the exit code follows them (docs/reference/errors.md).

The file holds /trajectory (step, time, pressure, enthalpy, kinetic, volume, flm),
/spectrum (l, <f_lm^2> averaged over m with block errors, D = kT/(R0^2 <f_lm^2>),
the discrete harmonic theory and the sphere kernel) and the run's settings as attributes.
"""

from __future__ import annotations

import json

from shellbuckle import errors, formats, params
from shellbuckle.cli import options
from shellbuckle.simulate import ranges  # noqa: F401  (registers the sim_* ranges)


def add_cli(subparsers) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser("simulate", help="Langevin simulation of the triangulated shell (HDF5 output)")
    ea = options.add_argument
    ea(p, "--gamma", "sim_gamma", "Foeppl-von Karman number Y R0^2/kappa", default=1e3)
    ea(p, "--tbar", "tbar", "Tbar = kB T sqrt(gamma)/kappa", required=True)
    ea(p, "--nu", "sim_nu", "Poisson ratio", default=1.0 / 3.0)
    ea(p, "--p-ratio", "p_ratio", "pressure p/p_c(0) (at the start of a ramp; with --model p/p_c(model), its "
       "classical p_c)", default=0.0)
    ea(p, "--p-rate", "p_rate", "ramp rate d(p/p_c(0))/dt (0: fixed pressure; with --model in p_c(model))",
       default=0.0)
    p.add_argument("--mesh", default="ico", choices=["ico", "cube"])
    ea(p, "--n-vertices", "sim_vertices", "about this many vertices (default 642, or the smallest resolved "
       "mesh, mean edge <= l_el/2, if 642 is not)", default=None)
    ea(p, "--steps", "sim_steps", "Langevin steps", default=20000)
    ea(p, "--sample-every", "sample_every", "steps between samples", default=10)
    ea(p, "--dt", "sim_dt", "time step (unit vertex mass)", default=0.2)
    ea(p, "--friction", "friction", "Langevin friction rate", default=0.2)
    ea(p, "--seed", "seed", "random seed", default=0)
    ea(p, "--l-max", "l_max", "largest spherical-harmonic degree recorded", default=12)
    ea(p, "--burn-in", "burn_in", "samples dropped before the spectrum is averaged", default=0)
    p.add_argument("--stop-on-collapse", action="store_true",
                   help="equilibrate at the starting pressure, then stop when V drops 5%% below the thermal "
                        "unbuckled V (the study's criterion)")
    ea(p, "--equilibration-steps", "equilibration_steps", "steps at the starting pressure before a "
       "--stop-on-collapse run", default=2000)
    p.add_argument("--harmonic", action="store_true", help="also compute the discrete harmonic theory (Hessian)")
    options.add_model_args(p)  # the model's surface energy in the force (shellbuckle/simulate/model.py)
    p.add_argument("--out", required=True, help="HDF5 file to write")
    p.add_argument("--checkpoint", help="checkpoint file (.npz), written every 10 samples and at the end")
    p.add_argument("--resume", action="store_true", help="continue the run in --checkpoint")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--kernel", default="exact", choices=["exact", "fast", "parallel", "simd"],
                   help="the force kernel (shellbuckle/simulate/forces.py): exact (default, the landed trajectories), "
                        "fast (the same enthalpy, ~2x faster, equal to rounding), parallel (fast on numba threads), "
                        "simd (fast vectorised across triangles: bit for bit fast, ~2.6x faster a step)")
    p.add_argument("--integrator", default="baoab", choices=["baoab", "ghmc"],
                   help="baoab (default: Langevin, the landed runs) or ghmc (BAOAB's Metropolis-adjusted relative, "
                        "shellbuckle/simulate/ghmc.py: no dt bias, proposals into a crumpled mesh rejected; pick "
                        "--dt for an acceptance of 0.6-0.9, reported in the record)")
    p.add_argument("--vertex-area-guard", action="store_true",
                   help="also count a vertex area <= 0 of the bending energy (cotangent formula: its pole, past which "
                        "the energy is unbounded below) as a crumpled mesh: ghmc rejects such proposals, baoab stops "
                        "(checks.Integrity(vertex_areas=True); off: the landed criterion)")
    p.add_argument("--self-avoid", action="store_true",
                   help="self-avoidance: excluded volume between non-neighbouring vertices, fold and area barriers "
                        "(strength 10 max(kappa, kT); the paper's shell only; at Tbar >= 1000 use --dt 0.05)")
    p.add_argument("--export", default="", help="write frames for ParaView: a file pattern ending in .vtk, .vtu "
                   "or .ply, with {step} for one file per frame (meshio)")
    p.add_argument("--export-every", type=options.bounded_int("--export-every", 10**9), default=1,
                   help="samples between exported frames (>= 1; default 1; the last state is always written)")
    p.set_defaults(func=cmd_simulate)


DEFAULT_VERTICES = 642
SELF_AVOID_FACTOR = 10.0  # --self-avoid strength over max(kappa, kT): research/self_avoid_runs.py (issue 23)


def _vertices(a) -> int:
    """--n-vertices, or 642, or the smallest mesh the resolution rule calls resolved if 642 is not (InputError
    if that is above the allowed range)."""
    from shellbuckle.simulate.checks import MIN_EDGES_PER_L_EL, resolved_vertices

    if a.n_vertices is not None:
        return a.n_vertices
    need = resolved_vertices(a.gamma, a.mesh)
    if need <= DEFAULT_VERTICES:
        return DEFAULT_VERTICES
    hi = params.RANGES["sim_vertices"].hi
    if need > hi:
        raise errors.InputError(f"--gamma = {a.gamma:g}: a resolved {a.mesh} mesh ({MIN_EDGES_PER_L_EL:g} edges per "
                                f"l_el = pi R0 gamma^-1/4) needs {need} vertices, above the allowed {hi:g}; give "
                                "--n-vertices for an answer flagged under_resolved, or a smaller gamma")
    return need


def _check(a, n_vertices):
    if a.resume and not a.checkpoint:
        raise errors.InputError("--resume needs --checkpoint FILE")
    samples = a.steps // a.sample_every
    if a.burn_in >= samples:
        raise errors.InputError(f"--burn-in = {a.burn_in}: drops every one of the {samples} samples (--steps "
                                f"{a.steps} / --sample-every {a.sample_every}); --burn-in counts samples, not steps")
    if a.l_max * a.l_max > 4 * n_vertices:
        raise errors.InputError(f"--l-max = {a.l_max}: at most about 2 sqrt(n_vertices) = "
                                f"{int(2 * n_vertices**0.5)} harmonics are resolved by {n_vertices} vertices")


def cmd_simulate(a) -> int:
    """Run one simulation: the system, its start, the sampler, the record (one JSON line), the HDF5 file."""
    n_vertices = _vertices(a)
    _check(a, n_vertices)
    from shellbuckle.progress import Progress
    from shellbuckle.simulate import checks
    from shellbuckle.simulate import io as sio
    from shellbuckle.simulate.langevin import Integrator
    from shellbuckle.simulate.model import shell_system
    from shellbuckle.simulate.run import sample
    from shellbuckle.simulate.spectrum import Projector

    formats.check_output_file(a.out, "--out")
    model, model_params = options.model_choice(a)
    extra = {"kernel": a.kernel,
             "self_avoid": SELF_AVOID_FACTOR * max(1.0, a.tbar / a.gamma**0.5) if a.self_avoid else 0.0}
    if model is None and not model_params:
        sy = shell_system(a.gamma, a.nu, a.mesh, n_vertices, **extra)
    else:
        sy = shell_system(a.gamma, a.nu, a.mesh, n_vertices, model=model or "paper", model_params=model_params,
                          **extra)
    frames = None
    if a.export:
        from shellbuckle.simulate.export import FrameWriter

        frames = FrameWriter(a.export, sy.tris, a.export_every)
    if a.integrator == "ghmc" and not a.tbar > 0:
        raise errors.InputError(f"--tbar = {a.tbar:g}: --integrator ghmc needs Tbar > 0 (its Metropolis test)")
    it = Integrator(dt=a.dt, kT=sy.kT_of_tbar(a.tbar), friction=a.friction, scheme=a.integrator)
    p0 = a.p_ratio * sy.pc_model
    proj = Projector(sy.x_ref, sy.tris, a.l_max, l_min=2)
    integrity = checks.Integrity(sy, vertex_areas=a.vertex_area_guard)
    identity = checks.run_identity(sy, it, tbar=a.tbar, p_ratio=a.p_ratio, p_rate=a.p_rate, seed=a.seed,
                                   sample_every=a.sample_every, stop_on_collapse=bool(a.stop_on_collapse),
                                   equilibration_steps=a.equilibration_steps if a.stop_on_collapse else 0,
                                   **({"scheme": "ghmc"} if a.integrator == "ghmc" else {}),
                                   **({"vertex_area_guard": True} if a.vertex_area_guard else {}),
                                   **({"model": sy.info["model"], "model_params": sy.info["model_params"]}
                                      if "model" in sy.info else {}))
    state, crit, x0, stopped_early = _start(a, sy, it, p0, integrity, identity)
    meta = {"identity": identity}
    if crit is not None:
        meta["collapse"] = crit.as_dict()
    prog = Progress(a.steps, enabled=not a.no_progress, label="steps")
    tr = sample(sy, it, 0 if stopped_early else a.steps, a.sample_every, seed=a.seed, pressure=p0,
                pressure_rate=a.p_rate * sy.pc_model, projector=proj, x0=x0 if x0 is not None else sy.x_ref, state=state,
                checkpoint=a.checkpoint, checkpoint_every=10 * a.sample_every if a.checkpoint else 0, stop=crit,
                progress=prog, integrity=integrity, meta=meta, on_sample=frames)
    prog.close()
    if frames is not None and tr.final_state is not None and (not frames.written or frames.count % frames.every != 1):
        frames.write(tr.final_state)  # the last state is always among the frames
    stopped = stopped_early or tr.stopped
    harmonic = None
    if a.harmonic:
        from shellbuckle.simulate.spectrum import discrete_spectrum, minimize_enthalpy

        xm = x0 if x0 is not None else minimize_enthalpy(sy.force, sy.params, sy.x_ref, p0)
        harmonic, _ = discrete_spectrum(sy.hessian(xm, p0), xm, proj, it.kT)
    rec = _record(a, sy, it, tr, stopped, crit)
    spec = sio.write_run(a.out, sy, it, tr, proj, burn_in=a.burn_in, harmonic=harmonic,
                         settings={k: v for k, v in vars(a).items() if k != "func"}, record=rec)
    rec["D_over_harmonic_l2_to_l5"] = spec.get("D_over_harmonic_l2_to_l5")
    return _report(rec, getattr(a, "best_effort", False))


def _start(a, sy, it, p0, integrity, identity):
    """(state, collapse criterion, x0, stopped_early): a resumed checkpoint, a thermal start at the starting
    pressure (--stop-on-collapse), or the enthalpy minimum."""
    from shellbuckle.simulate import checks
    from shellbuckle.simulate.collapse import CollapseCriterion, CollapsedDuringEquilibration, thermal_start
    from shellbuckle.simulate.langevin import load_checkpoint
    from shellbuckle.simulate.spectrum import minimize_enthalpy

    state, crit, x0, stopped_early = None, None, None, ""
    if a.resume:
        state, meta = load_checkpoint(a.checkpoint)
        checks.check_checkpoint(a.checkpoint, state, meta, identity)
        if a.stop_on_collapse:
            crit = CollapseCriterion.from_dict(meta["collapse"])
    elif a.stop_on_collapse:
        try:
            state, crit = thermal_start(sy, it, p0, a.equilibration_steps, a.seed, integrity=integrity)
        except CollapsedDuringEquilibration as exc:
            stopped_early = str(exc) if not exc.crumpled else f"crumpled while equilibrating: {exc}"
    else:
        x0 = minimize_enthalpy(sy.force, sy.params, sy.x_ref, p0)
    return state, crit, x0, stopped_early


def _record(a, sy, it, tr, stopped: str, crit) -> dict:
    """The run's record through the validity contract (checks.record)."""
    import numpy as np

    from shellbuckle.simulate import checks

    res = checks.resolution(sy)
    rec = {"out": a.out, "steps": int(tr.final_state.step), "samples": int(tr.step.size), "stopped": stopped,
           "seconds": round(tr.seconds, 3), "n_vertices": sy.n_vertices, "mesh": a.mesh,
           "kernel_hash": sy.info["input_hash"], **res, "mesh_strain": checks.mesh_strain(sy, it.kT),
           "p_end_over_pc0": float(tr.pressure[-1] / sy.pc0) if tr.pressure.size else None,
           "mean_volume": float(np.mean(tr.volume)) if tr.volume.size else None,
           "min_area_ratio": tr.meta.get("min_area_ratio"), "min_fold_cos": tr.meta.get("min_fold_cos"),
           "crumpled": checks.stop_is_crumpled(stopped),
           "flags": ["nonfinite"] if stopped.startswith("non-finite") else []}
    if crit is not None:
        rec["collapse_reference"] = {**crit.as_dict(), "rule": "V < (1 - drop)(v_eq - slope (p - p_start)), v_eq "
                                                               "the thermal mean volume at p_start"}
        rec["p_collapse_over_pc0"] = rec["p_end_over_pc0"] if stopped == "collapse" else None
    if "model" in sy.info:  # the model, its parameters and what used them (the paper's record: as it was)
        rec.update(model=sy.info["model"], model_params=sy.info["model_params"],
                   pc_model_over_pc0=sy.info["pc_model_over_pc0"],
                   model_components=["force (surface energy)", "Hessian (harmonic theory)",
                                     "p_ratio, p_rate = p/p_c(model)"],
                   p_end_over_pc_model=None if rec["p_end_over_pc0"] is None
                   else rec["p_end_over_pc0"] / sy.info["pc_model_over_pc0"])
    if sy.info.get("kernel", "exact") != "exact" or "self_avoid" in sy.info:
        rec.update(kernel=sy.info["kernel"], self_avoid=sy.info.get("self_avoid"))
    if it.scheme == "ghmc":  # the acceptance counters of the whole run (a resumed one: since its start)
        rec.update(integrator="ghmc", dt=it.dt, **tr.final_state.acceptance())
    if a.vertex_area_guard:
        rec["vertex_area_guard"] = True
    rec["converged"] = not rec["flags"]
    return checks.record(rec)


def _report(rec: dict, best_effort: bool) -> int:
    """Print the record (one JSON line) and, for an untrusted run, one line on stderr; the exit code."""
    import sys

    from shellbuckle import validity

    print(json.dumps(formats.json_safe(rec), allow_nan=False, sort_keys=True))
    code = validity.exit_code_of(rec["flags"], best_effort, answered=True)
    bad = validity.untrusted(rec["flags"])
    if bad:
        print(f"shellbuckle simulate: the run is not trusted ({', '.join(bad)}); exit {code}"
              + ("" if best_effort else ", --best-effort to accept it") + " (docs/reference/errors.md)",
              file=sys.stderr)
    return code
