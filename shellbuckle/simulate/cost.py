"""What a simulation costs: measured seconds per sampler step, extrapolated to ramps, and the sampler's accuracy table.

* :func:`step_seconds`: a short run of the ramps' sampling loop (BAOAB, a sample every 20 steps with the mesh's
  integrity check, as ramp_collapse samples) on one mesh: wall and CPU seconds per step;
* :func:`ramp_cost`: a ramp spec (grid.ramp_point's) priced from that: its steps (equilibration + the ramp up to
  a collapse at a given p/p_c, at most max_steps) times the seconds per step;
* :func:`sampler_table`: the thermal criterion's accuracy against its cost: a few real ramps per rate give the
  seed-to-seed spread of p_c; the standard error of a mean over n seeds is spread / sqrt(n) and its CPU time n
  times the measured CPU per ramp (measured rows for n up to the seeds run, extrapolated beyond).
"""

from __future__ import annotations

import math
import statistics
import time


def step_seconds(gamma: float, n_vertices: int, tbar: float = 10.0, steps: int = 200, nu: float = 1.0 / 3.0,
                 dt: float | None = None, mass: float = 1.0, model=None, model_params=None) -> dict:
    """Seconds per step of the ramps' sampling loop on the mesh of about n_vertices vertices (``steps`` measured
    after 20 warm-up steps, at p = 0 and Tbar), with the system built (and cached) as grid.ramp_point builds it."""
    from shellbuckle.simulate import grid
    from shellbuckle.simulate.checks import Integrity
    from shellbuckle.simulate.langevin import Integrator
    from shellbuckle.simulate.run import sample

    mk = grid.model_key(model, model_params)
    sy = grid._system(gamma, n_vertices, nu) if mk is None else grid._system(gamma, n_vertices, nu, model,
                                                                             model_params)
    it = Integrator(dt=grid.DT if dt is None else dt, kT=sy.kT_of_tbar(tbar), friction=grid.FRICTION, mass=mass)
    integrity = Integrity(sy)
    warm = sample(sy, it, 20, 20, seed=1, integrity=integrity)
    t0, c0 = time.perf_counter(), time.process_time()
    sample(sy, it, steps, 20, seed=1, state=warm.final_state, integrity=integrity)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"n_vertices": sy.n_vertices, "steps": steps, "wall_per_step": wall / steps, "cpu_per_step": cpu / steps,
            "cpu_per_vertex_step": cpu / steps / sy.n_vertices}


def ramp_steps(ramp: dict, p_collapse_ratio: float | None = None) -> int:
    """Steps of a ramp spec: its equilibration plus the ramp from p_start to p_collapse_ratio (in the ramp's units
    of p_c), at most max_steps (None: max_steps, the bound of a ramp without a collapse)."""
    dt = ramp.get("dt", 0.2)
    eq = ramp.get("equilibration_steps", 2000)
    if p_collapse_ratio is None:
        return eq + ramp["max_steps"]
    up = max(0.0, p_collapse_ratio - ramp["p_start"]) / ramp["rate"] / dt
    return eq + min(ramp["max_steps"], math.ceil(up))


def ramp_cost(ramp: dict, cpu_per_step: float, p_collapse_ratio: float | None = None) -> float:
    """CPU seconds of a ramp spec at cpu_per_step (ramp_steps; the setup, two minimisations, not included)."""
    return ramp_steps(ramp, p_collapse_ratio) * cpu_per_step


def sampler_table(gamma: float = 1e3, n_vertices: int = 642, tbar: float = 10.0, rates=(2e-3, 1e-3), seeds: int = 4,
                  ns=(2, 4, 8, 16, 32), progress=None) -> dict:
    """The thermal criterion's standard error of p_c against CPU time, from ``seeds`` measured ramps per rate.

    Each ramp is grid.ramp_point (p_start by grid.default_p_start, the scene's dt and friction) over the continuum
    p_c(0) (mesh_pc0 off: the mesh threshold is one constant factor, 0.996 at gamma 1e3 on 642 vertices, and costs
    more than the ramps).  Per rate: the mean and sample standard deviation s of p_c/p_c(0) over the seeds (s has a
    relative uncertainty ~ 1/sqrt(2 (seeds - 1))), the steps and CPU seconds per ramp; rows n -> s/sqrt(n),
    n x CPU per ramp (``measured`` for n <= seeds).  The rates' means differ by the ramp-rate bias (activation)."""
    from shellbuckle.simulate import grid

    out = []
    for rate in rates:
        ps, cpus, steps = [], [], []
        for seed in range(1, seeds + 1):
            spec = {"kind": "ramps", "gamma": gamma, "n_vertices": n_vertices, "tbar": tbar, "rate": rate,
                    "p_start": grid.default_p_start(tbar), "seed": seed, "max_steps": int(1.6 / rate / grid.DT),
                    "mesh_pc0": False}
            c0 = time.process_time()
            r = grid.ramp_point(spec)
            cpus.append(time.process_time() - c0)
            steps.append(r["steps"] + spec.get("equilibration_steps", 2000))
            if r["p_ratio"] is not None and not r["crumpled"]:
                ps.append(r["p_ratio"])
            if progress is not None:
                progress.update()
        s = statistics.stdev(ps) if len(ps) > 1 else math.nan
        cpu = statistics.mean(cpus)
        rows = [{"seeds": n, "se": s / math.sqrt(n), "cpu_seconds": n * cpu, "measured": n <= len(ps)} for n in ns]
        out.append({"rate": rate, "mean": statistics.mean(ps) if ps else math.nan, "std": s,
                    "std_rel_uncertainty": 1.0 / math.sqrt(2 * (len(ps) - 1)) if len(ps) > 1 else math.nan,
                    "answered": len(ps), "ramps": seeds, "steps_per_ramp": statistics.mean(steps),
                    "cpu_per_ramp": cpu, "rows": rows})
    return {"gamma": gamma, "n_vertices": n_vertices, "tbar": tbar, "seeds": seeds, "rates": out}
