"""Equality of distributions, exact against fast kernel (issue 23): the same enthalpy to rounding, so trajectories
part after ~100 steps (chaos) and only the statistics can agree.  gamma = 1e4, V = 642, Tbar = 10, p = 0.2 p_c(0),
dt 0.2, friction 0.2; per kernel 4 seeds x 20000 steps (the first 4000 dropped); mean volume, enthalpy and
kinetic energy with block errors (16 blocks per seed, combined over seeds).
Usage: PYTHONPATH=$PWD python research/sampler_distributions.py  (writes research/sampler_distributions.json)"""

import json
import math
import time

import numpy as np

from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.model import shell_system
from shellbuckle.simulate.run import block_error, sample

out = {}
for kernel in ("exact", "fast"):
    sy = shell_system(1e4, n_vertices=642, kernel=kernel)
    it = Integrator(dt=0.2, kT=sy.kT_of_tbar(10.0), friction=0.2)
    stats = {"volume": [], "enthalpy": [], "kinetic": []}
    t = time.perf_counter()
    for seed in range(4):
        tr = sample(sy, it, 20000, 10, seed=seed, pressure=0.2 * sy.pc0)
        for k in stats:
            stats[k].append(block_error(getattr(tr, k)[400:], 16))
    row = {}
    for k, v in stats.items():
        m = np.array([a for a, _ in v])
        e = np.array([b for _, b in v])
        row[k] = (float(m.mean()), float(math.sqrt(np.sum(e**2)) / len(v)))
    row["seconds"] = time.perf_counter() - t
    out[kernel] = row
    print(kernel, row, flush=True)
for k in ("volume", "enthalpy", "kinetic"):
    (a, ea), (b, eb) = out["exact"][k], out["fast"][k]
    z = (b - a) / math.hypot(ea, eb)
    out[f"z_{k}"] = z
    print(f"{k}: exact {a:.6g} +- {ea:.2g}, fast {b:.6g} +- {eb:.2g}, z = {z:+.2f}")
json.dump(out, open("research/sampler_distributions.json", "w"), indent=1)
