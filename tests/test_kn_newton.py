"""The KN root path of issue 11 (session 3): Hermite start and a loose first Newton step,
the jump test on the Newton iterates, the compiled helpers, and the one-exp printing of
the rg kernels (docs/notes/numerics/, "KN p_c in 0.6 ms")."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from shellbuckle.rg import criteria as C
from shellbuckle.rg import flow
from shellbuckle.rg import kn as K
from shellbuckle.rg import margin as M
from shellbuckle.rg import scan as S
from shellbuckle.rg.flow import Accuracy

ACC8 = Accuracy(p_tol=1e-8)


def _brute_force_certificate(criterion, tbar, gamma, pc, acc, below=0.05, n=12):
    """The root is a sign change of the full-tolerance margin (within 2 p_tol), and no
    point of a uniform scan of [pc - below, pc) buckles."""
    m = lambda p: C.margin(criterion, p, tbar, gamma, acc).value  # noqa: E731
    assert m(pc - 2 * acc.p_tol) > 0.0 >= m(pc + 2 * acc.p_tol)
    assert all(m(p) > 0.0 for p in np.linspace(pc - below, pc - 10 * acc.p_tol, n))


@pytest.mark.parametrize("tbar,gamma", [(1.0, 1e8), (100.0, 1e4), (0.0123, 1e8), (1000.0, 1e8)])
def test_kn_newton_root_agrees_with_brent_and_a_brute_force_scan(tbar, gamma):
    new = C.critical_pressure(tbar, gamma, "kn", ACC8, check_interval=False)
    brent = C.critical_pressure(tbar, gamma, "kn", ACC8, check_interval=False, newton=False)
    assert abs(new.pc_ratio - brent.pc_ratio) <= 2 * ACC8.p_tol
    assert new.q_star_over_q_el == pytest.approx(brent.q_star_over_q_el, rel=1e-6)
    _brute_force_certificate("kn", tbar, gamma, new.pc_ratio, ACC8)


def test_d_r_root_at_a_jump_against_a_brute_force_scan():
    """Tbar = 1: the D_R margin jumps at its root (blow-up); bisection path, same certificate."""
    res = C.critical_pressure(1.0, 1e8, "dr", ACC8, check_interval=False)
    assert res.method.startswith("limit: threshold-independent")
    _brute_force_certificate("dr", 1.0, 1e8, res.pc_ratio, ACC8, n=6)


def test_kn_root_needs_two_full_tolerance_flows_at_tbar_1():
    """Hermite start + one loose Newton step: the root iterations at rtol are two flows
    (three before), and the jump test takes one loose flow (two before)."""
    res = C.critical_pressure(1.0, 1e8, "kn", ACC8, check_interval=False)
    assert res.flows - res.loose_flows == 2
    assert res.loose_fallbacks == 0


def test_jump_test_on_newton_iterates_gives_the_verdict_of_fresh_flows():
    for tbar in (1.0, 100.0):
        f = M.MarginCache("kn", tbar, 1e8, ACC8, None, slopes=True, loose=True)
        lo, hi = S.expand_bracket(f, None)
        grid = np.linspace(lo, hi, ACC8.scan_points)
        _, first = S.coarse_scan(f, grid, 2)
        root = K.newton_root(f, grid[first - 1], grid[first], ACC8.p_tol)
        d = 100 * ACC8.p_tol
        fresh = max(abs(C.margin("kn", p, tbar, 1e8, ACC8).value) for p in (root - d, root + d)) > S._JUMP
        n0 = f.flows
        assert S.jumps_at(f, root, ACC8) == fresh
        assert f.flows - n0 <= 1  # the side above the root comes from the last Newton iterate


def test_compiled_hermite_helpers_against_numpy():
    from shellbuckle.rg.sensitivity import hermite_dips_below_zero, hermite_root

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 33)[1:-1]
    h00, h10, h01, h11 = (1 + 2 * t) * (1 - t) ** 2, t * (1 - t) ** 2, t * t * (3 - 2 * t), t * t * (t - 1)
    for _ in range(300):
        va, vb = rng.uniform(0.0, 1.0), -rng.uniform(0.0, 1.0)
        da, db = rng.normal(0, 5), rng.normal(0, 5)
        w = rng.uniform(1e-3, 0.1)
        v = h00 * va + h10 * (w * da) + h01 * vb + h11 * (w * db)
        assert hermite_dips_below_zero(va, w * da, vb, w * db, 33) == bool((v <= 0.0).any())
        r = hermite_root(va, da, vb, db, w)
        c = [2.0 * (va - vb) + w * (da + db), 3.0 * (vb - va) - w * (2.0 * da + db), w * da, va]
        roots = sorted(z.real for z in np.roots(c) if abs(z.imag) < 1e-9 and 0.0 < z.real <= 1.0)
        assert r == pytest.approx(roots[0], abs=1e-8)  # the smallest root in (0, 1]


def test_one_exp_prints_the_same_functions():
    from derive.codegen import KernelSpec, kernel_body, one_exp

    s, k = sp.symbols("s k", real=True)
    exprs = [k * sp.exp(-4 * s) + sp.exp(-2 * s) ** 3 / (1 + sp.exp(-12 * s)), sp.sqrt(k) * sp.exp(-10 * s)]
    new, prelude = one_exp(exprs, s)
    assert sum(str(d).count("exp") for _, d in prelude) == 1 and all("exp" not in str(e) for e in new)
    spec = KernelSpec("f", (s, k), tuple((f"o{i}", e) for i, e in enumerate(exprs)), "test", exp_var="s")
    temps, outs = kernel_body(spec)
    src = "import math\ndef f(s, k):\n" + "".join(f"    {n} = {v}\n" for n, v in temps) + f"    return ({', '.join(outs)},)\n"
    ns = {}
    exec(src, ns)  # noqa: S102 (the printed kernel)
    ref = sp.lambdify((s, k), exprs, "math")
    for sv in (-2.0, 0.3, 4.0):
        for a, b in zip(ns["f"](sv, 1.7), ref(sv, 1.7)):
            assert a == pytest.approx(b, rel=1e-14)


def test_flow_recorded_into_a_buffer_is_the_same_flow():
    acc = Accuracy(rtol=1e-8, atol=1e-10)
    buf = np.zeros((4096, 5))
    s1, t1 = flow.run(1.0, 1e8, 0.6, acc, record=500)
    s2, t2 = flow.run(1.0, 1e8, 0.6, acc, record=500, buffer=buf)
    assert np.array_equal(t1, t2) and s1.min_h == s2.min_h and math.isfinite(s1.min_h)
    assert np.shares_memory(t2, buf)
