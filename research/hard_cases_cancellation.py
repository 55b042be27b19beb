"""Exploration: float64 kernels vs SymPy at 50 digits along real trajectories (issue 5, item 4).

For each Tbar, flows at p_c -/+ dp are recorded; at each recorded state the
generated kernels (.py_func) are compared with the SymPy expressions of
derive.rg.kernel_specs evaluated by mpmath at 50 digits at the same (binary) inputs.
Errors are reported componentwise (relative to |ref|) and normwise (relative
to the largest |ref| component of the output vector), binned by |r| = |D_R/m|.
"""
import math
import sys

import mpmath
import numpy as np
import sympy as sp

from derive import rg
from derive.model import paper_model
from generated import rg_flow
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, run

mpmath.mp.dps = 50
specs = {s.name: s for s in rg.kernel_specs(paper_model())}
NAMES = ("reduced_kernel", "flow_rhs", "regularized_rhs", "margins", "dd_ds")
lam = {n: sp.lambdify(specs[n].args, [e for _, e in specs[n].outputs], "mpmath") for n in NAMES}


def args_for(name, s, k, P, y, tbar):
    x = math.exp(-s)
    return {"reduced_kernel": (k, P, y, x), "flow_rhs": (k, P, y, x, tbar), "regularized_rhs": (s, k, P, y, tbar),
            "margins": (s, k, P, y), "dd_ds": (k, P, y, x, tbar)}[name]


def errors(name, a):
    got = getattr(rg_flow, name).py_func(*a)
    got = got if isinstance(got, tuple) else (got,)
    ref = lam[name](*[mpmath.mpf(v) for v in a])
    ref = ref if isinstance(ref, (list, tuple)) else [ref]
    n = min(len(got), len(ref))
    ref = [mpmath.re(mpmath.mpmathify(r)) for r in ref[:n]]
    scale = max(abs(r) for r in ref)
    comp = [float(abs(mpmath.mpf(g) - r) / abs(r)) if r != 0 else 0.0 for g, r in zip(got[:n], ref)]
    norm = float(max(abs(mpmath.mpf(g) - r) for g, r in zip(got[:n], ref)) / scale) if scale != 0 else 0.0
    return comp, norm


A = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
tbars = [float(t) for t in sys.argv[1:]] or [1e-3, 0.0123, 0.1, 10.0]
for tb in tbars:
    pc = critical_pressure(tb, 1e8, "dr", A).pc_ratio
    for dp in (-1e-6, 1e-6):
        summ, traj = run(tb, 1e8, pc + dp, A, record=4000)
        rows = {n: [] for n in NAMES}
        rs = []
        for t, s, k, P, y in traj:  # noqa: B007
            r = rg_flow.margins.py_func(s, k, P, y)[0]
            rs.append(r)
            for n in NAMES:
                rows[n].append(errors(n, args_for(n, s, k, P, y, tb)))
        rs = np.abs(np.array(rs))
        print(f"Tbar={tb:g} p=pc{dp:+g} status={summ.status} points={len(traj)} min|r|={rs.min():.2e}")
        for n in NAMES:
            comp = np.array([c for c, _ in rows[n]])
            norm = np.array([m for _, m in rows[n]])
            worst = int(np.argmax(comp.max(axis=1)))
            print(f"  {n:16s} comp max {comp.max(axis=0)} median {np.median(comp, axis=0)} | norm max {norm.max():.2e} "
                  f"median {np.median(norm):.2e} | worst comp at |r|={rs[worst]:.2e} s={traj[worst,1]:.4f} "
                  f"kx2-P={traj[worst,2]*math.exp(-2*traj[worst,1])-traj[worst,3]:.3e}")
            for lo, hi in ((0, 1e-6), (1e-6, 1e-3), (1e-3, 1e-1), (1e-1, 2)):
                sel = (rs >= lo) & (rs < hi)
                if sel.any():
                    print(f"      |r| in [{lo:g},{hi:g}): n={sel.sum():4d} comp max {comp[sel].max():.2e} norm max {norm[sel].max():.2e}")
        sys.stdout.flush()
