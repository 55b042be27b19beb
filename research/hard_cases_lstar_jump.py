"""Exploration: Tbar of the l* jump vs dr_threshold, by bisection on q* (issue 5, item 2)."""
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

for thr in (1e-3, 1e-4, 1e-5, 1e-6):
    A = Accuracy(rtol=1e-10, atol=1e-12, p_tol=1e-9, dr_threshold=thr)
    lo, hi = 0.0095, 0.0115
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        if critical_pressure(mid, 1e8, "dr", A).q_star_over_q_el > 0.85:
            lo = mid
        else:
            hi = mid
    a, b = critical_pressure(lo, 1e8, "dr", A), critical_pressure(hi, 1e8, "dr", A)
    print(f"thr={thr:g}: jump at Tbar in [{lo:.7f}, {hi:.7f}]: q* {a.q_star_over_q_el:.4f} -> {b.q_star_over_q_el:.4f}, "
          f"l*/l_el {1/a.q_star_over_q_el:.4f} -> {1/b.q_star_over_q_el:.4f}, pc {a.pc_ratio:.7f} -> {b.pc_ratio:.7f}", flush=True)
