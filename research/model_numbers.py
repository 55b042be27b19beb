"""Critical pressures of the built-in models for docs/reference/models.md (routing, tension, substrate, kappa6).

    python research/model_numbers.py [routing|tension|substrate|kappa6|all]

Each number is p_c(T)/p_c(0) (p_c(0) = 4 sqrt(kappa Y)/R0^2) from shellbuckle.rg.criteria with the
default accuracy (p_tol 1e-10, rtol 1e-10, D_R threshold 1e-3) at gamma = 1e8, using the generated
kernels of each model (generated/models/<name>/).  Prints Markdown tables.
"""

import sys
import time

from shellbuckle.models import load
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy

GAMMA = 1e8
ACC = Accuracy()


def pc(model, tbar, crit, **params):
    m = load(model)
    r = critical_pressure(tbar, GAMMA, crit, ACC, kernels=m.kernels(params))
    return r.pc_ratio


def fmt(v):
    return "-" if v is None else f"{v:.6f}"


def routing():
    print("| Tbar | criterion | symmetric (paper) | asymmetric | difference |")
    print("|---|---|---|---|---|")
    for t in (0.01, 1.0, 100.0):
        for c in ("dr", "kn"):
            a, b = pc("paper", t, c), pc("paper-asymmetric", t, c)
            print(f"| {t:g} | {c} | {fmt(a)} | {fmt(b)} | {b - a:+.2e} |")


def tension():
    print("| tension | Tbar | criterion | p_c/p_c(0) | classical 1+tension | p_c/p_c,cl | paper (tension 0) |")
    print("|---|---|---|---|---|---|---|")
    for t in (0.01, 1.0, 10.0, 100.0):
        for c in ("dr", "kn"):
            ref = pc("paper", t, c)
            for tau in (0.0, 0.5, 1.0, 2.0):
                v = pc("tension", t, c, tension=tau)
                print(f"| {tau:g} | {t:g} | {c} | {fmt(v)} | {1 + tau:g} | {v / (1 + tau):.6f} | {fmt(ref)} |")


def substrate():
    print("| K | Tbar | criterion | p_c/p_c(0) | classical sqrt(1+K) |")
    print("|---|---|---|---|---|")
    for t in (0.01, 1.0, 100.0):
        for K in (0.5, 2.0):
            v = pc("substrate", t, "kn", K=K)
            print(f"| {K:g} | {t:g} | kn | {fmt(v)} | {(1 + K) ** 0.5:.6f} |")


def kappa6():
    m = load("kappa6")
    print("| kappa6 | Tbar | criterion | p_c/p_c(0) | classical |")
    print("|---|---|---|---|---|")
    for t in (1e-8, 0.01, 1.0, 100.0):
        for k6 in (0.1, 1.0):
            v = pc("kappa6", t, "kn", kappa6=k6)
            print(f"| {k6:g} | {t:g} | kn | {fmt(v)} | {m.classical_pc_ratio({'kappa6': k6}):.6f} |")


if __name__ == "__main__":
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    t0 = time.perf_counter()
    for name, fn in (("routing", routing), ("tension", tension), ("substrate", substrate), ("kappa6", kappa6)):
        if which in (name, "all"):
            print(f"\n### {name}\n")
            fn()
    print(f"\n({time.perf_counter() - t0:.0f} s)")
