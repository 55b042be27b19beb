"""The q^6 term the one-loop flow generates (model running-kappa6): how large is what the paper's q^4 truncation drops?

    PYTHONPATH=$PWD python research/running_kappa6.py [--gamma 1e5]

For T̄ = 1, 10, 100 and p = f p_c(dr) (f = 0.5, 0.9, 0.99) it runs the flow of the built-in model running-kappa6 (the
paper's k, P, y and c6 = kappa_6,R q_el^2/kappa, which does not feed back) from the cutoff to q = pi/R0 and prints
the largest |kappa_6,R q^6| / (kappa_R q^4) = |c6| x^2 / k along the flow, where it occurs, the sign of c6 there,
and the minimum of d = D_R/(Y/R0^2).
"""

from __future__ import annotations

import argparse

import numpy as np

import shellbuckle as sb
from shellbuckle import models
from shellbuckle.rg.flow import Accuracy, renormalized_flow


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gamma", type=float, default=1e5)
    a = ap.parse_args(argv)
    g = models.load("running-kappa6").kernels()
    print(f"gamma = {a.gamma:g}; ratio = max |c6| x^2/k along the flow (kappa_6,R q^6 over kappa_R q^4)")
    print("| T̄ | p_c(dr)/p_c(0) | p/p_c(dr) | max ratio | at x = q/q_el | sign of c6 there | min d |")
    print("|---|---|---|---|---|---|---|")
    for tbar in (1.0, 10.0, 100.0):
        pc = sb.critical_pressure(tbar, a.gamma, criterion="dr").pc_ratio
        for f in (0.5, 0.9, 0.99):
            tr = renormalized_flow(tbar, a.gamma, f * pc, Accuracy(), stop_at_buckling=False, kernels=g)
            c6 = tr.extra["c6"]
            ratio = np.abs(c6) * tr.x**2 / np.abs(tr.k)
            i = int(np.argmax(ratio))
            print(f"| {tbar:g} | {pc:.5f} | {f:g} | {ratio[i]:.3g} | {tr.x[i]:.3g} | {'+' if c6[i] > 0 else '−'} | "
                  f"{tr.d.min():.3g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
