"""Exploration: local minima of D_R(x) along flows just below p_c (issue 5, item 2)."""
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, renormalized_flow

A = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-10)
for tb in (0.0100, 0.01096, 0.01097, 0.0110, 0.0115, 0.0123):
    cp = critical_pressure(tb, 1e8, "dr", A)
    for dp in (1e-3, 1e-5, 1e-7):
        tr = renormalized_flow(tb, 1e8, cp.pc_ratio - dp, A, stop_at_buckling=False)
        x, d = tr.x, tr.d
        mins = [(round(float(x[i]), 4), float(d[i])) for i in range(1, len(d) - 1) if d[i] < d[i - 1] and d[i] <= d[i + 1]]
        print(f"Tbar={tb} pc={cp.pc_ratio:.8f} q*={cp.q_star_over_q_el:.4f} p=pc-{dp:g}: minima of d(x) {mins}", flush=True)
