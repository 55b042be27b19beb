"""Cost estimate per point of a simulation sweep spec (issue 23): measure a short run per mesh, extrapolate.

    PYTHONPATH=. python research/sim_study_cost.py research/sim_study_g1e5.toml [--steps 200] [--threshold]

Per mesh (gamma, V, mass, dt): simulate.cost.step_seconds (the ramps' sampling loop, ``--steps`` steps after a
warm-up, one core) and one compression_slope (two L-BFGS minimisations, the setup of every ramp); with
--threshold one evaluation of the mesh threshold's lambda(p) (a minimisation at 0.8 p_c plus the lowest Hessian
eigenvalues; mesh_pc0 needs 5-16 of them, once per mesh with SHELLBUCKLE_MESH_PC0_STORE).  Per point: CPU =
setup + steps x CPU per step, with steps = equilibration + the ramp to a collapse at p = p_c(0) (p/p_c = 1, the
T = 0 threshold: a thermal shell collapses lower, so this is the typical upper end) and the bound of a ramp
without a collapse (equilibration + max_steps).  Prints one JSON line per mesh and a table per point group.
"""

from __future__ import annotations

import argparse
import json
import time

from shellbuckle.simulate import cost, grid
from shellbuckle.simulate.collapse import compression_slope
from shellbuckle.sweep.simulation import load_any


def mesh_costs(spec, steps: int, threshold: bool) -> dict:
    out = {}
    for p in spec.points():
        r = p.ramp
        key = (r["gamma"], r["n_vertices"], r["mass"], r["dt"])
        if key in out:
            continue
        m = cost.step_seconds(r["gamma"], r["n_vertices"], tbar=10.0, steps=steps, nu=r["nu"], dt=r["dt"],
                              mass=r["mass"], model=r.get("model"), model_params=r.get("model_params"))
        sy = grid._system(r["gamma"], r["n_vertices"], r["nu"])
        c0 = time.process_time()
        compression_slope(sy, 0.0)
        m["setup_cpu"] = time.process_time() - c0
        if threshold:
            from shellbuckle.simulate.collapse import lowest_internal_eigenvalue
            from shellbuckle.simulate.spectrum import minimize_enthalpy

            c0 = time.process_time()
            x = minimize_enthalpy(sy.force, sy.params, sy.x_ref, 0.8 * sy.pc0)
            lowest_internal_eigenvalue(sy, x, 0.8 * sy.pc0, sy.n_rigid)
            m["threshold_eval_cpu"] = time.process_time() - c0
        print(json.dumps({"gamma": r["gamma"], "mass": r["mass"], "dt": r["dt"], **m}), flush=True)
        out[key] = m
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("spec")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--threshold", action="store_true")
    a = ap.parse_args(argv)
    spec = load_any(a.spec)
    meshes = mesh_costs(spec, a.steps, a.threshold)
    groups: dict = {}
    for p in spec.points():
        r = p.ramp
        groups.setdefault((r["n_vertices"], r["tbar"], r["rate"]), []).append(r)
    print(f"{'V':>6s} {'Tbar':>6s} {'rate':>7s} {'seeds':>5s} {'steps to p_c(0)':>15s} {'CPU/pt':>9s} "
          f"{'bound steps':>11s} {'CPU/pt max':>10s}")
    total, total_max = 0.0, 0.0
    for (nv, tbar, rate), rs in groups.items():
        r = rs[0]
        m = meshes[(r["gamma"], nv, r["mass"], r["dt"])]
        s1, s2 = cost.ramp_steps(r, 1.0), cost.ramp_steps(r)
        c1 = m["setup_cpu"] + s1 * m["cpu_per_step"]
        c2 = m["setup_cpu"] + s2 * m["cpu_per_step"]
        total += c1 * len(rs)
        total_max += c2 * len(rs)
        print(f"{nv:6d} {tbar:6g} {rate:7.0e} {len(rs):5d} {s1:15d} {c1:8.0f}s {s2:11d} {c2:9.0f}s")
    print(f"total: {total / 3600:.1f} CPU-hours to p_c(0) per ramp, {total_max / 3600:.1f} CPU-hours at the bound, "
          f"{len(spec.points())} points")


if __name__ == "__main__":
    main()
