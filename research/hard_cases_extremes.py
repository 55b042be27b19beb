"""Exploration: extremes of Tbar and gamma, boundary q*, gamma and cutoff independence (issue 5)."""
import time

from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

A = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
R = Accuracy(rtol=1e-11, atol=1e-13, p_tol=1e-11)
C = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8, cutoff_factor=300.0)
cases = [(1e-6, 1e8), (1e-4, 1e8), (1e5, 1e8), (1e3, 1e8), (1.0, 1e3), (1.0, 1e14), (1e-6, 1e14), (1e5, 1e14),
         (1e5, 1e3), (100.0, 1e3), (1e3, 1e3), (10.0, 1e3)]
for tb, g in cases:
    t = time.time()
    a = critical_pressure(tb, g, "dr", A)
    ta = time.time() - t
    r = critical_pressure(tb, g, "dr", R)
    c = critical_pressure(tb, g, "dr", C)
    print(f"Tbar={tb:g} gamma={g:g}: pc={a.pc_ratio!r} ref={r.pc_ratio!r} diff={a.pc_ratio - r.pc_ratio:.2e} "
          f"cut300 diff={c.pc_ratio - a.pc_ratio:.2e} q*={a.q_star_over_q_el:.4g} bnd={a.boundary} l*/R0={a.l_star_over_R0:.3g} "
          f"flows={a.flows} nfev={a.nfev} conv={a.converged} refflows={r.flows} refnfev={r.nfev} t={ta:.2f}s note={a.note}", flush=True)
for tb in (1e-3, 0.1, 1.0):
    vals = [critical_pressure(tb, g, "dr", A).pc_ratio for g in (1e6, 1e8, 1e10, 1e12)]
    print(f"gamma independence Tbar={tb}: {[f'{v:.10f}' for v in vals]}", flush=True)
