"""Cost of one BAOAB step (force of generated/shell3d.py + integrator + random numbers) against mesh size.

    python research/simulation_cost.py        (prints ms per step for V = 162 ... 10242; run on an idle machine)
"""

import time

import numpy as np

from shellbuckle.simulate.langevin import Integrator, Langevin
from shellbuckle.simulate.model import shell_system

for nv in (162, 642, 2562, 10242):
    sy = shell_system(1e3, 1.0 / 3.0, "ico", nv)
    lg = Langevin(sy.force, sy.params, Integrator(dt=0.1, kT=sy.kT_of_tbar(1.0), friction=0.2))
    st = lg.start(sy.x_ref, seed=1)
    lg.advance(st, 5)
    n = max(20, int(2e5 / nv))
    t0, c0 = time.perf_counter(), time.process_time()
    lg.advance(st, n)
    wall, cpu = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
    g = np.zeros_like(st.x)
    t0 = time.perf_counter()
    for _ in range(n):
        sy.force(st.x, g, 0.0, sy.params)
    f = (time.perf_counter() - t0) / n
    print(f"V = {sy.n_vertices:6d}: {1e3 * wall:8.3f} ms per step (cpu {1e3 * cpu:.3f} ms), force alone {1e3 * f:.3f} ms")
