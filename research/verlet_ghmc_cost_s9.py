"""Cost of the Verlet list where it rebuilds most (issue 23, session 9): GHMC at the hot landed settings of
research/self_avoid_ghmc.json (fast kernel, self-avoidance 10 max(kappa, kT), Integrity guard, p = 0), the
excluded volume on the cell lists and on the Verlet list, alternated in one run (best of ROUNDS runs of STEPS
steps each, after one warm-up run), with the list's rebuild frequency.

    PYTHONPATH=$PWD python research/verlet_ghmc_cost_s9.py > research/verlet_ghmc_cost_s9.txt
"""

from __future__ import annotations

import math
import os

from shellbuckle.simulate import forces
from shellbuckle.simulate.checks import Integrity
from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import sample

ROUNDS, STEPS = 3, 4000
CASES = ((1e3, 100.0, 162, 0.2), (1e3, 100.0, 642, 0.05), (1e3, 1000.0, 162, 0.025), (1e4, 1000.0, 642, 0.1))


def main():
    print(f"# load average at start: {os.getloadavg()}")
    for gamma, tbar, nv, dt in CASES:
        eps = 10.0 * max(1.0, tbar / math.sqrt(gamma))
        base = shell_system(gamma, n_vertices=nv, kernel="fast", self_avoid=eps)
        it = Integrator(dt=dt, kT=base.kT_of_tbar(tbar), friction=0.2, scheme="ghmc")
        systems = {nb: forces.with_neighbour(base, nb) for nb in forces.NEIGHBOURS}
        best = dict.fromkeys(systems, math.inf)
        acc = {}
        for r in range(ROUNDS + 1):
            for nb, sy in systems.items():
                tr = sample(sy, it, STEPS, STEPS, seed=r, integrity=Integrity(sy))
                acc[nb] = tr.meta["acceptance"]["acceptance"]
                if r:
                    best[nb] = min(best[nb], tr.seconds / tr.final_state.step / nv)
        c = forces.verlet_counts(systems["verlet"].params)
        print(f"gamma {gamma:.0e} Tbar {tbar:g} V {nv} dt {dt}: cells {1e9 * best['cells']:.0f}, Verlet "
              f"{1e9 * best['verlet']:.0f} ns per vertex-step ({best['cells'] / best['verlet']:.2f}x; a rebuild every "
              f"{c['calls'] / c['builds']:.1f} force calls, {c['overflows']} overflows; acceptance {acc['verlet']:.3f})",
              flush=True)
    print(f"# load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
