"""Exploration: dense scan of the dr margin over p at fixed Tbar (issue 5, item 2)."""
import sys

import numpy as np

from shellbuckle.rg.criteria import margin
from shellbuckle.rg.flow import Accuracy

A = Accuracy(rtol=1e-10, atol=1e-12)
tb, lo, hi, n = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
gamma = float(sys.argv[5]) if len(sys.argv) > 5 else 1e8
for p in np.linspace(lo, hi, n):
    m = margin("dr", float(p), tb, gamma, A)
    s = m.summary
    print(f"p={p:.7f} margin={m.value:+.6e} min_r={s.min_r:+.3e} x*={m.x_star:.4f} status={s.status} nfev={s.nfev}")
