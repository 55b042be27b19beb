"""The Verlet list's skin by measurement (issue 23, session 9): BAOAB (simd kernel, self-avoidance at
10 max(kappa, kT) as `simulate --self-avoid`, friction 0.2, one thread) per vertex-step with no self-avoidance, with it
on the cell lists and on the Verlet list at skins 0.3-1.0 r_c, in one run: every configuration warmed up, then
ROUNDS rounds each timing one block of every configuration in turn (the machine is shared: best of the rounds),
with the list's rebuild frequency over the whole run.

    PYTHONPATH=$PWD python research/verlet_skin_s9.py > research/verlet_skin_s9.txt
"""

from __future__ import annotations

import os
import time

import numba

from shellbuckle.simulate import forces
from shellbuckle.simulate.langevin import Integrator, Langevin
from shellbuckle.simulate.model import shell_system

SKINS = (0.3, 0.5, 0.75, 1.0)
ROUNDS = 7
CASES = ((1e4, 642, 10.0, 0.05, 400), (1e4, 642, 100.0, 0.05, 400), (1e4, 2562, 10.0, 0.05, 100),
         (1e4, 2562, 100.0, 0.05, 100), (1e5, 1962, 10.0, 0.2, 200), (1e5, 1962, 100.0, 0.2, 200))


def runner(gamma, nv, tbar, dt, skin):
    """(system, Langevin, state) warmed up by 200 steps; skin None: cell lists; 0: no self-avoidance."""
    forces.SKIN_FACTOR = skin or 0.3
    sy = shell_system(gamma, n_vertices=nv, kernel="simd", self_avoid=0.0 if skin == 0 else
                      10.0 * max(1.0, tbar / gamma**0.5))
    if skin is None:
        sy = forces.with_neighbour(sy, "cells")
    lg = Langevin(sy.force, sy.params, Integrator(dt=dt, kT=sy.kT_of_tbar(tbar), friction=0.2))
    st = lg.start(sy.x_ref, 1)
    lg.advance(st, 200)
    return sy, lg, st


def main():
    numba.set_num_threads(1)
    print(f"# load average at start: {os.getloadavg()}")
    for gamma, nv, tbar, dt, steps in CASES:
        names = ["none", "cells"] + [f"skin {s}" for s in SKINS]
        runs = dict(zip(names, [runner(gamma, nv, tbar, dt, s) for s in (0, None) + SKINS]))
        best = dict.fromkeys(names, float("inf"))
        for _ in range(ROUNDS):
            for name, (sy, lg, st) in runs.items():
                t = time.perf_counter()
                lg.advance(st, steps)
                best[name] = min(best[name], (time.perf_counter() - t) / steps / sy.n_vertices)
        row = [f"gamma {gamma:.0e} V {nv} Tbar {tbar:g} dt {dt}: no self-avoidance {1e9 * best['none']:.0f} ns, "
               f"cells {1e9 * best['cells']:.0f} ns"]
        for s in SKINS:
            c = forces.verlet_counts(runs[f"skin {s}"][0].params)
            t = best[f"skin {s}"]
            row.append(f"skin {s}: {1e9 * t:.0f} ns ({best['cells'] / t:.2f}x; self-avoidance "
                       f"{1e9 * (t - best['none']):.0f} ns against {1e9 * (best['cells'] - best['none']):.0f}; "
                       f"a rebuild every {c['calls'] / max(c['builds'], 1):.1f} calls, {c['overflows']} overflows)")
        print("; ".join(row), flush=True)
    print(f"# load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
