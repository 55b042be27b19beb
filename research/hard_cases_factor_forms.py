"""Exploration: the coefficients a_j of dk/ds = sum_j a_j d^-j, factored (issue 5, item 4).

Prints factor(a_j) for the three flows, then compares three float64 evaluation
forms of dk/ds with mpmath at 50 digits along the Tbar = 1e-3 flow at p_c + 1e-6:
(1) the generated flow_rhs (Horner in 1/d over expanded polynomial coefficients),
(2) the same sum with each a_j evaluated in factored form (powers of kx^2 - P and
    kx^2 - 2P), and (3) form (2) with d also evaluated as (kx^2-P)x^2 - P x^2 + y.
"""
import math

import mpmath
import numpy as np
import sympy as sp

from derive import rg
from derive.model import paper_model
from generated import rg_flow
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, run

k, P, y, x, d, T = rg.k, rg.P, rg.y, rg.x, rg.d, rg.Tbar
dl = rg.dimensionless(paper_model())
inv = sp.Symbol("invd")
forms = {}
for name, e in (("k", dl.k), ("P", dl.P), ("y", dl.y)):
    poly = sp.Poly(sp.expand(sp.expand(e).subs(d, 1 / inv)), inv)
    coeffs = {m[0]: sp.factor(c) for m, c in zip(poly.monoms(), poly.coeffs())}
    print(name, {j: coeffs[j] for j in sorted(coeffs)})
    forms[name] = coeffs

u, v = sp.symbols("u v")  # u = k x^2 - P, v = k x^2 - 2P
fk = sum(c * inv**j for j, c in forms["k"].items())
f_fact = sp.lambdify((k, P, y, x, T, inv), fk, "math")
f_ref = sp.lambdify((k, P, y, x, T), dl.k.subs(d, dl.d), "mpmath")
mpmath.mp.dps = 50
A = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8)
tb = 1e-3
pc = critical_pressure(tb, 1e8, "dr", A).pc_ratio
summ, traj = run(tb, 1e8, pc + 1e-6, A, record=4000)
e1, e2, e3 = [], [], []
for _, s, kk, PP, yy in traj:
    xx = math.exp(-s)
    ref = f_ref(*[mpmath.mpf(a) for a in (kk, PP, yy, xx, tb)])
    g1 = rg_flow.flow_rhs.py_func(kk, PP, yy, xx, tb)[0]
    dd = kk * xx**4 - 2 * PP * xx**2 + yy
    g2 = f_fact(kk, PP, yy, xx, tb, 1.0 / dd)
    x2 = xx * xx
    dd3 = (kk * x2 - PP) * x2 - PP * x2 + yy
    g3 = f_fact(kk, PP, yy, xx, tb, 1.0 / dd3)
    for lst, g in ((e1, g1), (e2, g2), (e3, g3)):
        lst.append(float(abs((mpmath.mpf(g) - ref) / ref)))
for name, e in (("generated", e1), ("factored a_j", e2), ("factored a_j, d regrouped", e3)):
    e = np.array(e)
    print(f"{name:28s} max {e.max():.2e} median {np.median(e):.2e}")
