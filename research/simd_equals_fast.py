"""The simd kernel samples the fast kernel's distribution exactly (issue 23, session 9): the same seeds give the same
trajectories bit for bit over research/sampler_distributions.py's runs (gamma = 1e4, V = 642, Tbar = 10,
p = 0.2 p_c(0), dt 0.2, friction 0.2; 4 seeds x 20000 steps), so every statistic of fast (equal to exact's within
errors there, z = 0.00) is simd's.  Checked every 1000 steps: positions, velocities, gradient and enthalpy.
Usage: PYTHONPATH=$PWD python research/simd_equals_fast.py  (output: research/simd_equals_fast.txt)"""

import os
import time

import numpy as np

from shellbuckle.simulate.langevin import Integrator, Langevin
from shellbuckle.simulate.model import shell_system

GAMMA, V, TBAR, STEPS, CHUNK = 1e4, 642, 10.0, 20_000, 1000
systems = {k: shell_system(GAMMA, n_vertices=V, kernel=k) for k in ("fast", "simd")}
p = 0.2 * systems["fast"].pc0
print(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} load {os.getloadavg()[0]:.2f}; gamma {GAMMA:g}, V {V}, Tbar {TBAR}, "
      f"p {p:.6g}, {STEPS} steps per seed, compared every {CHUNK}")
seconds = {k: 0.0 for k in systems}
for seed in range(4):
    lgs, sts = {}, {}
    for k, sy in systems.items():
        lgs[k] = Langevin(sy.force, sy.params, Integrator(dt=0.2, kT=sy.kT_of_tbar(TBAR), friction=0.2))
        sts[k] = lgs[k].start(sy.x_ref, seed, pressure=p)
    same = True
    for _ in range(STEPS // CHUNK):
        for k in systems:
            t = time.perf_counter()
            lgs[k].advance(sts[k], CHUNK)
            seconds[k] += time.perf_counter() - t
        a, b = sts["fast"], sts["simd"]
        same &= (np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v) and np.array_equal(a.grad, b.grad)
                 and a.enthalpy == b.enthalpy)
    drift = float(np.sqrt(np.mean((sts["fast"].x - systems["fast"].x_ref) ** 2)))
    print(f"seed {seed}: bit for bit over {STEPS} steps: {same}; rms displacement from rest {drift:.3e}")
print(f"time: fast {seconds['fast']:.1f} s, simd {seconds['simd']:.1f} s ({seconds['fast'] / seconds['simd']:.2f}x); "
      f"load {os.getloadavg()[0]:.2f}")
