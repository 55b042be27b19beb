"""Self-avoidance at high temperature (issue 23): does the shell stay valid at Tbar = 100 and 1000, gamma = 1e3, 1e4?

Mode ``baoab`` (the default; writes research/self_avoid_runs.json): the paper's shell on the `simulate` default
mesh (642 vertices) and a coarse one (162), p = 0, BAOAB friction 0.2, dt 0.2 (the `simulate` default) and 0.05,
fast kernel, seed 0, checks.Integrity after every 20 steps (a crumpled mesh stops the run); without
self-avoidance, with it at eps = max(kappa, kT) and at 10 max(kappa, kT) (the `--self-avoid` strength).  A run
lasts 800 time units (4000 steps at dt 0.2).  Printed: the stop reason, the steps reached, the smallest area ratio
and fold cosine seen, and shape.classify of the last configuration.

Mode ``ghmc`` (writes research/self_avoid_ghmc.json; the log is its stdout): the same shell with --self-avoid
(10 max(kappa, kT)), fast kernel, friction 0.2, sampled by GHMC (shellbuckle/simulate/ghmc.py) at gamma = 1e3,
Tbar = 100 and 1000 (V = 642 and 162) and gamma = 1e4, Tbar = 1000 (V = 642).  dt: the largest of 0.2 / 2^k
whose acceptance over a 2000-step pilot from the rest shape is >= 0.7; then, at p = 0 and 0.3 p_c(0), runs of
``steps`` steps (default 16 000) sampled every 20, each continuing the last, halving dt while a run's acceptance
is below 0.6 (the hot shell's acceptance falls as it leaves the rest shape; ``passes``).  Of the last run: the
acceptance, proposals rejected by the guard, Integrity's
verdict (valid by construction), shape.classify of every sample of the second half (verdict counts, the
smallest vertex area A_v of the bending energy and how many samples have an A_v <= 0), the measured strain
(rms of edge-length and triangle-area strain over the second half) beside checks.mesh_strain's estimate, the
enthalpy of the two halves (in kT).  Cost: seconds per step of GHMC and of BAOAB at the same dt and mesh, timed
alternately in this process (2000 steps each from the rest shape, at Tbar = 1 where BAOAB survives): their ratio.
Each case twice, ``guard``: "integrity" (checks.Integrity's criterion) and "integrity+vertex_areas" (also every
vertex area of the bending energy > 0: Integrity(vertex_areas=True), where that energy is bounded below).
Mode ``cost`` (its output: research/self_avoid_ghmc_cost.json): seconds per step of BAOAB, GHMC and GHMC with
the vertex-area guard on the same mesh and dt (gamma 1e3, Tbar 1, self-avoidance on, V = 162, 642, 2562),
alternated, best of 3 runs of 2000 steps each; the ratios to BAOAB.
Mode ``crosscheck`` (research/self_avoid_ghmc_crosscheck.json): where BAOAB stays valid (gamma 1e4, Tbar 1000,
V 642, p = 0, self-avoidance on, dt 0.05), its mean volume, enthalpy and edge strain against GHMC's at dt 0.05 and
0.1, ``steps`` steps each (default 48 000), block errors (16 blocks) over the second half.
Usage: PYTHONPATH=$PWD python research/self_avoid_runs.py [baoab|ghmc|cost|crosscheck] [steps]
"""

import json
import math
import sys
import time

import numpy as np

from shellbuckle.simulate.checks import Integrity, mesh_strain, resolution
from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import sample
from shellbuckle.simulate.shape import ShapeCheck


def baoab_grid(steps):
    rows = []
    cases = [(g, tb, nv, dt, f) for g in (1e3, 1e4) for tb in (100.0, 1000.0) for nv in (642, 162)
             for dt in (0.2, 0.05) for f in (0.0, 1.0, 10.0)]
    for gamma, tbar, nv, dt, factor in cases:
        eps = factor * max(1.0, tbar / math.sqrt(gamma))
        sy = shell_system(gamma, n_vertices=nv, kernel="fast", self_avoid=eps)
        it = Integrator(dt=dt, kT=sy.kT_of_tbar(tbar), friction=0.2)
        t = time.perf_counter()
        tr = sample(sy, it, int(round(steps * 0.2 / dt)), 20, seed=0, integrity=Integrity(sy))
        x = tr.final_state.x
        shape = ShapeCheck(sy).classify(x)
        row = {"gamma": gamma, "tbar": tbar, "n_vertices": nv, "dt": dt, "mesh_strain": mesh_strain(sy, it.kT),
               "edges_per_l_el": resolution(sy)["edges_per_l_el"],
               "self_avoid_eps_over_kappa": eps, "steps": int(tr.final_state.step),
               "stopped": tr.stopped, "min_area_ratio": tr.meta["min_area_ratio"],
               "min_fold_cos": tr.meta["min_fold_cos"], "final": shape, "seconds": time.perf_counter() - t}
        rows.append(row)
        print(json.dumps(row), flush=True)
    json.dump(rows, open("research/self_avoid_runs.json", "w"), indent=1)


def _strains(sy, xs):
    """rms edge-length strain and rms triangle-area strain over the configurations xs."""
    t = sy.tris
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    p0 = sy.x_ref.reshape(-1, 3)
    l0 = np.linalg.norm(p0[e[:, 0]] - p0[e[:, 1]], axis=1)

    def area(p):
        return 0.5 * np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1)

    a0 = area(p0)
    le, ae = [], []
    for x in xs:
        p = x.reshape(-1, 3)
        le.append(np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1) / l0 - 1.0)
        ae.append(area(p) / a0 - 1.0)
    return float(np.sqrt(np.mean(np.square(le)))), float(np.sqrt(np.mean(np.square(ae))))


def _pick_dt(sy, kT, va, target=0.7):
    pilots = []
    for k in range(9):
        dt = 0.2 / 2**k
        it = Integrator(dt=dt, kT=kT, friction=0.2, scheme="ghmc")
        tr = sample(sy, it, 2000, 100, seed=1, integrity=Integrity(sy, vertex_areas=va))
        acc = tr.meta["acceptance"]["acceptance"]
        pilots.append({"dt": dt, "acceptance": acc})
        if acc >= target:
            return dt, pilots
    return dt, pilots


def _cost(sy, kT, dt, n=2000, reps=2):
    """(GHMC seconds per step, BAOAB seconds per step, BAOAB's stop reason) at dt, alternating (best of reps)."""
    sec = {"ghmc": [], "baoab": []}
    stopped = ""
    for _ in range(reps):
        for scheme in ("baoab", "ghmc"):
            it = Integrator(dt=dt, kT=kT, friction=0.2, scheme=scheme)
            tr = sample(sy, it, n, n, seed=2)
            sec[scheme].append(tr.seconds / max(tr.final_state.step, 1))
            if scheme == "baoab" and tr.stopped:
                stopped = tr.stopped
    return min(sec["ghmc"]), min(sec["baoab"]), stopped


def _production(sy, kT, dt, steps, p_ratio, va, low=0.6, dt_min=1e-3):
    """(trajectory, its sampled positions, passes, dt) of the last of the runs described in the module docstring."""
    state, passes = None, []
    while True:
        it = Integrator(dt=dt, kT=kT, friction=0.2, scheme="ghmc")
        xs = []
        if state is not None:
            state.step, state.counters[:] = 0, 0
        tr = sample(sy, it, steps, 20, seed=0, pressure=p_ratio * sy.pc0, integrity=Integrity(sy, vertex_areas=va),
                    state=state,
                    on_sample=lambda st, xs=xs: xs.append(st.x.copy()))
        acc = tr.meta["acceptance"]["acceptance"]
        passes.append({"dt": dt, "acceptance": acc, "stopped": tr.stopped})
        if acc >= low or dt / 2 < dt_min or tr.stopped:
            return tr, xs, passes, dt
        state, dt = tr.final_state, dt / 2


def ghmc_runs(steps):
    rows = []
    for gamma, tbar, nv, va in [(g, tb, n, va) for g, tb, n in ((1e3, 100.0, 642), (1e3, 100.0, 162),
                                                                 (1e3, 1000.0, 642), (1e3, 1000.0, 162),
                                                                 (1e4, 1000.0, 642)) for va in (False, True)]:
        eps = 10.0 * max(1.0, tbar / math.sqrt(gamma))
        sy = shell_system(gamma, n_vertices=nv, kernel="fast", self_avoid=eps)
        kT = sy.kT_of_tbar(tbar)
        dt, pilots = _pick_dt(sy, kT, va)
        g_sec, b_sec, b_stop = _cost(sy, sy.kT_of_tbar(1.0), dt)
        sc = ShapeCheck(sy)
        for p_ratio in (0.0, 0.3):
            tr, xs, passes, dt_run = _production(sy, kT, dt, steps, p_ratio, va)
            half = xs[len(xs) // 2:]
            shapes = [sc.classify(x) for x in half]
            verdicts = {v: sum(s["verdict"] == v for s in shapes) for v in ("intact", "buckled", "crumpled")}
            le, ae = _strains(sy, half)
            H = tr.enthalpy / kT
            row = {"gamma": gamma, "tbar": tbar, "n_vertices": nv, "p_over_pc0": p_ratio, "dt": dt_run,
                   "guard": "integrity+vertex_areas" if va else "integrity",
                   "time_units": steps * dt_run, "pilots": pilots, "passes": passes, "self_avoid_eps_over_kappa": eps,
                   "edges_per_l_el": resolution(sy)["edges_per_l_el"], "steps": int(tr.final_state.step),
                   "stopped": tr.stopped, "integrity_valid": not tr.stopped, **tr.meta["acceptance"],
                   "min_area_ratio": tr.meta["min_area_ratio"], "min_fold_cos": tr.meta["min_fold_cos"],
                   "mesh_strain_estimate": mesh_strain(sy, kT), "edge_strain_rms": le, "area_strain_rms": ae,
                   "verdicts_second_half": verdicts,
                   "min_vertex_area_ratio": min(s["min_vertex_area_ratio"] for s in shapes),
                   "samples_with_nonpositive_vertex_area": sum(s["nonpositive_vertex_areas"] > 0 for s in shapes),
                   "samples_second_half": len(shapes),
                   "enthalpy_over_kT_halves": [float(np.mean(H[:H.size // 2])), float(np.mean(H[H.size // 2:]))],
                   "volume_ratio_second_half": float(np.mean(tr.volume[tr.volume.size // 2:]) / sc.v_rest),
                   "final": sc.classify(tr.final_state.x), "seconds": tr.seconds,
                   "ghmc_seconds_per_step": g_sec, "baoab_seconds_per_step": b_sec,
                   "ghmc_over_baoab_cost_per_step": g_sec / b_sec, "baoab_at_this_dt_stopped": b_stop}
            rows.append(row)
            print(json.dumps(row), flush=True)
    json.dump(rows, open("research/self_avoid_ghmc.json", "w"), indent=1)


def cost_table(n=2000, reps=3):
    rows = []
    for nv in (162, 642, 2562):
        sy = shell_system(1e3, n_vertices=nv, kernel="fast", self_avoid=10.0)
        kT = sy.kT_of_tbar(1.0)
        sec = {"baoab": [], "ghmc": [], "ghmc+vertex_areas": []}
        for _ in range(reps):
            for name in sec:
                it = Integrator(dt=0.05, kT=kT, friction=0.2, scheme="baoab" if name == "baoab" else "ghmc")
                ig = Integrity(sy, vertex_areas=name.endswith("areas"))
                tr = sample(sy, it, n, n, seed=2, integrity=ig if name != "baoab" else None)
                sec[name].append(tr.seconds / tr.final_state.step)
        best = {k: min(v) for k, v in sec.items()}
        row = {"n_vertices": nv, "seconds_per_step": best,
               "over_baoab": {k: v / best["baoab"] for k, v in best.items()}}
        rows.append(row)
        print(json.dumps(row), flush=True)
    json.dump(rows, open("research/self_avoid_ghmc_cost.json", "w"), indent=1)


def crosscheck(steps):
    from shellbuckle.simulate.run import block_error

    sy = shell_system(1e4, n_vertices=642, kernel="fast", self_avoid=100.0)
    kT = sy.kT_of_tbar(1000.0)
    v0 = sy.volume(sy.x_ref)
    rows = []
    for scheme, dt in (("baoab", 0.05), ("ghmc", 0.05), ("ghmc", 0.1)):
        it = Integrator(dt=dt, kT=kT, friction=0.2, scheme=scheme)
        xs = []
        tr = sample(sy, it, steps, 20, seed=0, integrity=Integrity(sy),
                    on_sample=lambda st, xs=xs: xs.append(st.x.copy()))
        h = tr.volume.size // 2
        vol, vol_e = block_error(tr.volume[h:] / v0)
        H, H_e = block_error(tr.enthalpy[h:] / kT)
        row = {"scheme": scheme, "dt": dt, "steps": int(tr.final_state.step), "stopped": tr.stopped,
               "volume_ratio": [float(vol), float(vol_e)], "enthalpy_over_kT": [float(H), float(H_e)],
               "edge_strain_rms": _strains(sy, xs[len(xs) // 2::10])[0], "seconds": tr.seconds,
               **({"acceptance": tr.meta["acceptance"]["acceptance"]} if scheme == "ghmc" else {})}
        rows.append(row)
        print(json.dumps(row), flush=True)
    json.dump(rows, open("research/self_avoid_ghmc_crosscheck.json", "w"), indent=1)


if __name__ == "__main__":
    mode = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].isdigit() else "baoab"
    rest = [a for a in sys.argv[1:] if a.isdigit()]
    if mode == "ghmc":
        ghmc_runs(int(rest[0]) if rest else 16000)
    elif mode == "cost":
        cost_table()
    elif mode == "crosscheck":
        crosscheck(int(rest[0]) if rest else 48000)
    else:
        baoab_grid(int(rest[0]) if rest else 4000)  # at dt 0.2
