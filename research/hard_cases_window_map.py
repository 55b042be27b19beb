"""Exploration: buckling sets {p: dr margin <= 0} on a dense p grid, per Tbar (issue 5, item 2).

Prints, per Tbar, the intervals of p (grid resolution dp) where the D_R criterion
fires, and the x* ranges; compares with critical_pressure.
"""
import sys

import numpy as np

from shellbuckle.rg.criteria import critical_pressure, margin
from shellbuckle.rg.flow import Accuracy

A = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-9)
t0, t1, nt = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
p0, p1, dp = float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
gamma = float(sys.argv[7]) if len(sys.argv) > 7 else 1e8
ps = np.arange(p0, p1 + dp / 2, dp)
for tb in np.linspace(t0, t1, nt):
    tb = float(tb)
    b = []
    xs = []
    for p in ps:
        m = margin("dr", float(p), tb, gamma, A)
        b.append(m.value <= 0)
        xs.append(m.x_star)
    b = np.array(b)
    ivs = []
    i = 0
    while i < len(ps):
        if b[i]:
            j = i
            while j + 1 < len(ps) and b[j + 1]:
                j += 1
            ivs.append((round(ps[i], 7), round(ps[j], 7), round(xs[i], 3)))
            i = j + 1
        else:
            i += 1
    cp = critical_pressure(tb, gamma, "dr", A)
    print(f"Tbar={tb:.6f} cp={cp.pc_ratio:.7f} q*={cp.q_star_over_q_el:.4f} win={cp.windows} buckling sets: {ivs[:6]}", flush=True)
