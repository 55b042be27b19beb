"""Exploration: p_c, q* and windows over Tbar in 0.0100..0.0125 (issue 5, item 2)."""
import sys

import numpy as np

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

A = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-9, scan_points=int(sys.argv[4]) if len(sys.argv) > 4 else 16)
lo, hi, n = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
for tb in np.linspace(lo, hi, n):
    r = critical_pressure(float(tb), 1e8, "dr", A)
    print(f"{tb:.6f} pc={r.pc_ratio:.9f} q*={r.q_star_over_q_el:.5f} win={r.windows} flows={r.flows} note={r.note}")
