"""`shellbuckle simulate`: one thermal simulation of the triangulated shell, written to HDF5.

    shellbuckle simulate --gamma 1e3 --tbar 10 --p-ratio 0.2 --n-vertices 642 --steps 40000 --out run.h5
    shellbuckle simulate ... --p-rate 2e-4 --stop-on-collapse      (a pressure ramp, p in p_c(0) per time unit)
    shellbuckle simulate ... --checkpoint run.npz [--resume]       (continue bit for bit)

The file holds /trajectory (step, time, pressure, enthalpy, kinetic, volume, flm),
/spectrum (l, <f_lm^2> averaged over m with block errors, D = kT/(R0^2 <f_lm^2>),
the discrete harmonic theory and the sphere kernel) and the run's settings as attributes.
"""

from __future__ import annotations

import json
import math


def add_cli(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="Langevin simulation of the triangulated shell (HDF5 output)")
    p.add_argument("--gamma", type=float, default=1e3, help="Foeppl-von Karman number Y R0^2/kappa")
    p.add_argument("--tbar", type=float, required=True, help="Tbar = kB T sqrt(gamma)/kappa")
    p.add_argument("--nu", type=float, default=1.0 / 3.0, help="Poisson ratio")
    p.add_argument("--p-ratio", type=float, default=0.0, help="pressure p/p_c(0) (at the start of a ramp)")
    p.add_argument("--p-rate", type=float, default=0.0, help="ramp rate d(p/p_c(0))/dt (0: fixed pressure)")
    p.add_argument("--mesh", default="ico", choices=["ico", "cube"])
    p.add_argument("--n-vertices", type=int, default=642, help="about this many vertices (up to ~10k)")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--sample-every", type=int, default=10)
    p.add_argument("--dt", type=float, default=0.2, help="time step (units R0 sqrt(m/Y), unit vertex mass)")
    p.add_argument("--friction", type=float, default=0.2, help="Langevin friction rate")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--l-max", type=int, default=12, help="largest spherical-harmonic degree recorded")
    p.add_argument("--burn-in", type=int, default=0, help="samples dropped before the spectrum is averaged")
    p.add_argument("--stop-on-collapse", action="store_true", help="stop when V drops 5%% below the unbuckled V")
    p.add_argument("--harmonic", action="store_true", help="also compute the discrete harmonic theory (Hessian)")
    p.add_argument("--out", required=True, help="HDF5 file to write")
    p.add_argument("--checkpoint", help="checkpoint file (.npz), written every 10 samples and at the end")
    p.add_argument("--resume", action="store_true", help="continue the run in --checkpoint")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_simulate)


def _check(a):
    for name, v, lo, hi in (("gamma", a.gamma, 97.41, 1e10), ("tbar", a.tbar, 0.0, 1e6), ("nu", a.nu, -0.999, 0.5),
                            ("n_vertices", a.n_vertices, 12, 20000), ("steps", a.steps, 1, 10**10),
                            ("sample_every", a.sample_every, 1, 10**8), ("dt", a.dt, 1e-6, 2.0),
                            ("friction", a.friction, 0.0, 1e3), ("l_max", a.l_max, 2, 60)):
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"--{name.replace('_', '-')} = {v!r} outside the allowed range [{lo:g}, {hi:g}]")
    if a.resume and not a.checkpoint:
        raise ValueError("--resume needs --checkpoint FILE")


def cmd_simulate(a) -> int:
    _check(a)
    import numpy as np

    from shellbuckle.progress import Progress
    from shellbuckle.simulate import io as sio
    from shellbuckle.simulate.langevin import Integrator, load_checkpoint
    from shellbuckle.simulate.model import shell_system
    from shellbuckle.simulate.run import sample
    from shellbuckle.simulate.spectrum import Projector, minimize_enthalpy

    sy = shell_system(a.gamma, a.nu, a.mesh, a.n_vertices)
    it = Integrator(dt=a.dt, kT=sy.kT_of_tbar(a.tbar), friction=a.friction)
    p0 = a.p_ratio * sy.pc0
    proj = Projector(sy.x_ref, sy.tris, a.l_max, l_min=2)
    state = None
    if a.resume:
        state, _ = load_checkpoint(a.checkpoint)
    xm = minimize_enthalpy(sy.force, sy.params, sy.x_ref, p0)
    stop = None
    if a.stop_on_collapse:
        from shellbuckle.simulate.collapse import compression_slope

        slope, v0 = compression_slope(sy, p0), sy.volume(xm)

        def stop(row):
            return "collapse" if row["volume"] < 0.95 * (v0 - slope * (row["pressure"] - p0)) else ""

    prog = Progress(a.steps, enabled=not a.no_progress, label="steps")
    tr = sample(sy, it, a.steps, a.sample_every, seed=a.seed, pressure=p0, pressure_rate=a.p_rate * sy.pc0,
                projector=proj, x0=xm, state=state, checkpoint=a.checkpoint,
                checkpoint_every=10 * a.sample_every if a.checkpoint else 0, stop=stop, progress=prog)
    prog.close()
    harmonic = None
    if a.harmonic:
        from shellbuckle.simulate.spectrum import discrete_spectrum

        harmonic, _ = discrete_spectrum(sy.hessian(xm, p0), xm, proj, it.kT)
    spec = sio.write_run(a.out, sy, it, tr, proj, burn_in=a.burn_in, harmonic=harmonic,
                         settings={k: v for k, v in vars(a).items() if k != "func"})
    summary = {"out": a.out, "steps": int(tr.final_state.step), "samples": int(tr.step.size),
               "stopped": tr.stopped, "seconds": round(tr.seconds, 3),
               "p_end_over_pc0": float(tr.pressure[-1] / sy.pc0) if tr.pressure.size else None,
               "mean_volume": float(np.mean(tr.volume)) if tr.volume.size else None,
               "D_over_harmonic_l2_to_l5": spec.get("D_over_harmonic_l2_to_l5")}
    print(json.dumps(summary))
    return 0
