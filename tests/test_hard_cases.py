"""Hard cases stay numerically stable (issue 5); the catalog is docs/notes/hard-cases.md.

Each test asserts finite results, bounded work (flows, nfev, steps: counters, never
wall-clock) and agreement with a reference (a tighter-tolerance run, a dense
brute-force scan, or mpmath at 50 digits) within a stated tolerance.  The numbers
quoted in comments were measured on the committed kernels; see the catalog.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shellbuckle.rg.criteria import BracketError, critical_pressure, margin
from shellbuckle.rg.flow import Accuracy, run

ROOT = Path(__file__).resolve().parent.parent
GAMMA = 1e8
# the root finder on the threshold margin (dr_threshold = 1e-3) is under test here; the
# threshold -> 0 limit (the default dr_method) is tested in tests/test_stiff.py
FAST = Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8, dr_method="threshold")  # where the tolerance is not under test
REF = Accuracy(rtol=1e-11, atol=1e-13, p_tol=1e-11, dr_method="threshold")  # the high-precision reference
MAX_NFEV_PER_FLOW = 20_000  # measured <= 8.1e3 (Tbar = 1e-3, p = p_c + 1e-2)
MAX_FLOWS = 500  # critical_pressure, measured <= 160 (S-window, 64-point fine scan) before issue 20; the
# certifying scan below the root and the windows scan up to the classical p_c above it (docs/notes/numerics/,
# "Certified smallest root") bring it to <= 390 (Tbar = 1e5, gamma = 1e8: 390, of which 121 loose)


def _finite_result(cp):
    assert cp.pc_ratio is not None and math.isfinite(cp.pc_ratio), cp
    assert cp.q_star_over_q_el is not None and math.isfinite(cp.q_star_over_q_el) and cp.q_star_over_q_el > 0
    assert cp.converged, cp.note
    assert 0 < cp.flows <= MAX_FLOWS, cp.flows
    assert cp.nfev <= MAX_FLOWS * MAX_NFEV_PER_FLOW


# ---------------------------------------------------------------------------------
# 1. near-critical flows
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize("tbar", [1e-3, 0.1, 10.0])  # stall regime, blow-up regime, large Tbar
def test_near_critical_flows_bounded_work_and_consistent_classification(tbar):
    cp = critical_pressure(tbar, GAMMA, "dr", FAST)
    _finite_result(cp)
    ref = critical_pressure(tbar, GAMMA, "dr", REF)
    assert abs(cp.pc_ratio - ref.pc_ratio) < 1e-7  # measured <= 1.1e-9
    for kexp in range(2, 9):
        dp = 10.0**-kexp
        below = margin("dr", cp.pc_ratio - dp, tbar, GAMMA, FAST)
        above = margin("dr", cp.pc_ratio + dp, tbar, GAMMA, FAST)
        for m in (below, above):
            assert math.isfinite(m.value) and math.isfinite(m.x_star)
            assert m.summary.status in ("end", "stopped", "singular"), m.summary.status
            assert m.summary.nfev <= MAX_NFEV_PER_FLOW, (kexp, m.summary.nfev)
        if dp >= 100 * FAST.p_tol:
            # below the noise floor of the margin (~1e-8 at Tbar = 1e-3 with rtol = 1e-8:
            # the stall regime's margin is ~8 (p_c - p), its RHS error ~1e-6, see item 4)
            # the sign is not asserted
            assert below.value > 0.0 >= above.value, (kexp, below.value, above.value)


# ---------------------------------------------------------------------------------
# 2. non-interval buckling sets and jumps
# ---------------------------------------------------------------------------------


def _dense_buckling_sets(tbar, p0, p1, dp, acc=FAST):
    """Intervals [first, last] of grid pressures where the dr margin is <= 0."""
    ps = np.arange(p0, p1 + dp / 2, dp)
    b = np.array([margin("dr", float(p), tbar, GAMMA, acc).value <= 0.0 for p in ps])
    sets, i = [], 0
    while i < len(ps):
        if b[i]:
            j = i
            while j + 1 < len(ps) and b[j + 1]:
                j += 1
            sets.append((float(ps[i]), float(ps[j])))
            i = j + 1
        else:
            i += 1
    return sets


@pytest.mark.parametrize("tbar,island", [(0.01228, False), (0.01230, True), (0.01233, False)])
def test_s_window_smallest_root_against_dense_scan(tbar, island):
    dp = 2e-5
    sets = _dense_buckling_sets(tbar, 0.9470, 0.9515, dp)
    # measured at 1e-5 resolution: 0.01228 one set from 0.95012; 0.01230 island
    # [0.94840, 0.94890] then buckling again from 0.94993; 0.01233 one set from 0.94828
    assert (len(sets) == 2) == island, sets
    assert sets[-1][1] == pytest.approx(0.9515)
    cp = critical_pressure(tbar, GAMMA, "dr", FAST)
    _finite_result(cp)
    assert sets[0][0] - dp < cp.pc_ratio <= sets[0][0], (cp.pc_ratio, sets)
    if island:
        assert cp.non_interval
        gap_lo, gap_hi = cp.windows[0]
        assert sets[0][1] <= gap_lo < sets[0][1] + dp and sets[1][0] - dp < gap_hi <= sets[1][0], (cp.windows, sets)


def test_s_window_drop_of_pc_matches_the_paper():
    """Paper: p_c/p_c0 drops from 0.950 to 0.949 in 0.01228 < Tbar < 0.01233."""
    a = critical_pressure(0.01228, GAMMA, "dr", FAST)
    b = critical_pressure(0.01229, GAMMA, "dr", FAST)
    assert round(a.pc_ratio, 3) == 0.950
    assert 0.9480 < b.pc_ratio < 0.9490  # 0.948462 (the paper's 0.949 to +-0.0006)
    assert a.pc_ratio - b.pc_ratio > 1e-3  # 1.65e-3 over dTbar = 1e-5: a jump, not a slope


def test_s_window_gap_above_the_root_is_reported():
    """Was a limitation: a gap narrower than the coarse scan spacing (Tbar = 0.01232: gap
    [0.94926, 0.94958]) went unreported; the fine scan now covers [p_c, p_c + 0.01]."""
    sets = _dense_buckling_sets(0.01232, 0.9480, 0.9500, 2e-5)
    assert len(sets) == 2  # the gap exists
    assert critical_pressure(0.01232, GAMMA, "dr", FAST).non_interval


def test_lstar_jump_near_tbar_0011():
    """l* jumps from slightly below l_el to ~1.45 l_el; p_c stays continuous."""
    lo = critical_pressure(0.01096, GAMMA, "dr", FAST)
    hi = critical_pressure(0.01097, GAMMA, "dr", FAST)
    for c in (lo, hi):
        _finite_result(c)
    assert 0.98 < lo.l_star_over_l_el < 1.0  # measured 0.9948
    assert 1.35 < hi.l_star_over_l_el < 1.55  # measured 1.44-1.46 (q* is flat there, see catalog)
    assert 0.0 < lo.pc_ratio - hi.pc_ratio < 1e-4  # measured 4.4e-5: continuous, with a kink


# ---------------------------------------------------------------------------------
# 3. extremes
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "tbar,gamma,expect",
    [
        (1e-6, 1e8, dict(pc=0.99291927)),
        (1e5, 1e8, dict(pc=-0.0981141, negative=True)),
        (1e3, 1e8, dict(pc=-0.0302119, negative=True)),
        (1.0, 1e3, dict(pc=0.7368585)),
        (1.0, 1e14, dict(pc=0.7368581)),
        (1e-6, 1e14, dict(pc=0.99291927)),
        (10.0, 1e3, dict(pc=0.4303094, boundary=True)),
        (1e5, 1e3, dict(pc=8.324068, boundary=True)),
    ],
)
def test_extremes_finite_bounded_converged(tbar, gamma, expect):
    cp = critical_pressure(tbar, gamma, "dr", FAST)
    _finite_result(cp)
    ref = critical_pressure(tbar, gamma, "dr", REF)
    _finite_result(ref)
    assert abs(cp.pc_ratio - ref.pc_ratio) < 5e-8  # measured <= 1.1e-8
    assert cp.pc_ratio == pytest.approx(expect["pc"], abs=2e-7)
    assert (cp.pc_ratio < 0) == expect.get("negative", False)
    assert cp.boundary == expect.get("boundary", False)
    if cp.boundary:
        assert cp.l_star_over_R0 == pytest.approx(1.0, abs=1e-6)


# ---------------------------------------------------------------------------------
# 4. cancellation: float64 kernels vs 50-digit evaluation along real trajectories
# ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mp_kernels():
    from derive import rg
    from derive.model import paper_model

    specs = {s.name: s for s in rg.kernel_specs(paper_model())}
    names = ("reduced_kernel", "flow_rhs", "regularized_rhs", "margins")
    lam = {n: sp.lambdify(specs[n].args, [e for _, e in specs[n].outputs], "mpmath") for n in names}
    # dk/ds = sum_j a_j d^-j with each a_j factored (the evaluation form proposed in the catalog)
    dl = rg.dimensionless(paper_model())
    inv = sp.Symbol("invd")
    poly = sp.Poly(sp.expand(sp.expand(dl.k).subs(rg.d, 1 / inv)), inv)
    fk = sum(sp.factor(c) * inv ** m[0] for m, c in zip(poly.monoms(), poly.coeffs()))
    lam["factored_dk"] = sp.lambdify((rg.k, rg.P, rg.y, rg.x, rg.Tbar, inv), fk, "math")
    return lam


def _kernel_errors(lam, traj, tbar):
    from generated import rg_flow

    mpmath.mp.dps = 50
    err = {n: [] for n in ("d", "r", "dk_ds", "dP_ds", "dy_ds", "reg_norm", "factored_dk")}
    for _, s, k, P, y in traj:
        x = math.exp(-s)
        mp = [mpmath.mpf(v) for v in (s, k, P, y, x, tbar)]
        ms, mk, mP, my, mx, mT = mp

        def rel(g, r):
            return float(abs(mpmath.mpf(g) - r) / abs(r))

        err["d"].append(rel(rg_flow.reduced_kernel.py_func(k, P, y, x), lam["reduced_kernel"](mk, mP, my, mx)[0]))
        err["r"].append(rel(rg_flow.margins.py_func(s, k, P, y)[0], lam["margins"](ms, mk, mP, my)[0]))
        got = rg_flow.flow_rhs.py_func(k, P, y, x, tbar)
        ref = lam["flow_rhs"](mk, mP, my, mx, mT)
        for name, g, r in zip(("dk_ds", "dP_ds", "dy_ds"), got, ref):
            err[name].append(rel(g, r))
        got = rg_flow.regularized_rhs.py_func(s, k, P, y, tbar)
        ref = lam["regularized_rhs"](ms, mk, mP, my, mT)  # a unit vector (arc length)
        err["reg_norm"].append(float(max(abs(mpmath.mpf(g) - r) for g, r in zip(got, ref))))
        dd = k * x**4 - 2 * P * x**2 + y
        err["factored_dk"].append(rel(lam["factored_dk"](k, P, y, x, tbar, 1.0 / dd), lam["flow_rhs"](mk, mP, my, mx, mT)[0]))
    return {n: np.array(v) for n, v in err.items()}


# measured (max, median) of the relative error; bounds ~10x the max
CANCELLATION = {
    # stall regime: flows drawn to D_R = 0, k x^2 = P.  The coefficients of dk/ds in
    # powers of 1/d contain (k x^2 - P)^n; expanded they lost ~9 digits (dk_ds 1e-6,
    # reg_norm 4.9e-7 before derive switched to factored coefficients in Horner form).
    1e-3: dict(d=(1.3e-13, 1.6e-14), r=(1.5e-13, 2e-14), dk_ds=(1.7e-10, 3.5e-12), dP_ds=(2.8e-13, 3.6e-14),
               dy_ds=(2.7e-13, 3.2e-14), reg_norm=(1.7e-11, 1.5e-12), factored_dk=(1.7e-10, 4e-12)),
    # blow-up regime
    0.1: dict(d=(2.9e-14, 2.1e-15), r=(1.9e-14, 1.5e-15), dk_ds=(1.7e-13, 1.3e-14), dP_ds=(1.2e-13, 8.4e-15),
              dy_ds=(5.7e-14, 4.2e-15), reg_norm=(4e-15, 2.1e-16), factored_dk=(1.1e-13, 8.7e-15)),
}


@pytest.mark.parametrize("tbar", sorted(CANCELLATION))
def test_kernel_cancellation_along_near_critical_trajectories(mp_kernels, tbar):
    pc = critical_pressure(tbar, GAMMA, "dr", FAST).pc_ratio
    for dp in (-1e-6, 1e-6):
        summ, traj = run(tbar, GAMMA, pc + dp, FAST, record=4000)
        assert summ.status in ("end", "stopped", "singular") and len(traj) >= 40
        errs = _kernel_errors(mp_kernels, traj, tbar)
        for name, (mx, med) in CANCELLATION[tbar].items():
            e = errs[name]
            assert np.all(np.isfinite(e)), name
            assert e.max() <= 10 * mx, (tbar, dp, name, e.max())
            assert np.median(e) <= 10 * med, (tbar, dp, name, np.median(e))
    # the generated kernel is as accurate as the factored reference form, to ~1e-9 at worst
    assert errs["dk_ds"].max() <= 2 * errs["factored_dk"].max() + 1e-15
    assert errs["dk_ds"].max() < 1e-9


# ---------------------------------------------------------------------------------
# 5. barrier fits
# ---------------------------------------------------------------------------------


def _py(kernel):
    """The plain-Python body of a kernel, whether or not it was compiled."""
    return getattr(kernel, "py_func", kernel)


def test_barrier_fit_jumps_and_zero():
    barrier = pytest.importorskip("generated.barrier")
    f = _py(barrier.f_p_num)
    fc = _py(barrier.f_p_num_continuous)
    branches = _py(barrier.f_p_num_branches)
    b0, b1, b2, x0 = _py(barrier.f_p_num_breakpoints)()
    assert (b0, b1, b2) == (0.198, 0.418, 0.91)
    eps = 1e-12
    for i, b in enumerate((b0, b1, b2)):
        lo_branch, hi_branch = branches(b)[i], branches(b)[i + 1]
        jump = f(b + eps) - f(b)  # f is the lower branch at b (x > b selects the next)
        assert jump == pytest.approx(hi_branch - lo_branch, abs=1e-7)  # f3, f4 sum terms ~1e4
        assert 0 < abs(jump) < 0.1 * abs(lo_branch), (b, jump)  # the printed fits nearly meet
    for b in _py(barrier.f_p_num_continuous_breakpoints)()[:3]:
        assert abs(fc(b + eps) - fc(b)) < 1e-7  # slope * eps ~ 3e-9
    assert 0.99 < x0 < 1.0
    assert abs(branches(x0)[3]) < 1e-9
    assert f(x0) == 0.0 and f(1.0) == 0.0 and 0.0 < f(x0 - 1e-6) < 1e-3


def test_barrier_inverse_limits():
    activation = pytest.importorskip("shellbuckle.barrier.activation")
    barrier = pytest.importorskip("generated.barrier")
    x0 = _py(barrier.f_p_num_breakpoints)()[3]
    # Tbar -> 0: the target F_B/kT -> 0, so p_c(T)/p_c -> the zero x0 of f1
    r = activation.activation_pc(1e-12, 0.3, gamma=1e6)
    assert r.pc_ratio == pytest.approx(x0, abs=1e-9) and r.pc_ratio < x0
    # Tbar -> oo: f4 branch 2.455705 x^-2.815042 + 10.02792 = target, inverted in closed form
    for tbar in (1e6, 1e12):
        r = activation.activation_pc(tbar, 0.3, gamma=1e6)
        expect = (2.455705 / (r.target - 10.02792)) ** (1 / 2.815042)
        assert math.isfinite(r.pc_ratio) and r.pc_ratio == pytest.approx(expect, rel=1e-9), (tbar, r)


# ---------------------------------------------------------------------------------
# 6. root finders
# ---------------------------------------------------------------------------------


def test_root_finder_same_answer_from_different_brackets():
    tbar = 0.1
    runs = [
        critical_pressure(tbar, GAMMA, "dr", FAST),
        critical_pressure(tbar, GAMMA, "dr", FAST, bracket=(0.85, 0.92)),
        critical_pressure(tbar, GAMMA, "dr", FAST, bracket=(0.5, 1.0)),
        critical_pressure(tbar, GAMMA, "dr", FAST, hint=0.80),
        critical_pressure(tbar, GAMMA, "dr", FAST, hint=0.95),
        critical_pressure(tbar, GAMMA, "dr", FAST, hint=0.40),
    ]
    for r in runs:
        _finite_result(r)
        assert abs(r.pc_ratio - runs[0].pc_ratio) <= 2 * FAST.p_tol, [x.pc_ratio for x in runs]


@pytest.mark.parametrize("bracket", [(0.95, 1.0), (0.5, 0.6), (0.9, 0.85)])
def test_root_finder_flags_a_lost_bracket(bracket):
    with pytest.raises(BracketError, match="does not enclose"):
        critical_pressure(0.1, GAMMA, "dr", FAST, bracket=bracket)


# ---------------------------------------------------------------------------------
# 7. compiled vs NUMBA_DISABLE_JIT=1
# ---------------------------------------------------------------------------------

_JIT_SCRIPT = """
import json, sys
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, run
A = Accuracy(rtol=1e-6, atol=1e-8, p_tol=1e-5, scan_points=4, window_points=0)
out = {}
for tag, tbar, p in (("t01", 0.1, 0.85), ("t1e4", 1e-4, 0.98)):
    s, _ = run(tbar, 1e8, p, A)
    out[tag] = dict(k=s.k_end, P=s.P_end, y=s.y_end, min_r=s.min_r, nfev=s.nfev)
# Tbar = 1e-4: kappa_R stays > 0 on every flow of the search (see the xfail below)
c = critical_pressure(1e-4, 1e8, "dr", A, bracket=(0.97, 0.99), check_interval=False)
out["pc"] = dict(pc=c.pc_ratio, flows=c.flows, nfev=c.nfev)
print(json.dumps(out))
"""


def _run_script(script, jit):
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_DISABLE_JIT=jit)
    return subprocess.run([sys.executable, "-W", "ignore", "-c", script], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_compiled_and_pure_python_agree():
    outs = {}
    for jit in ("0", "1"):
        r = _run_script(_JIT_SCRIPT, jit)
        assert r.returncode == 0, r.stderr
        outs[jit] = json.loads(r.stdout.strip().splitlines()[-1])
    a, b = outs["0"], outs["1"]
    for tag in a:
        for key, va in a[tag].items():
            vb = b[tag][key]
            if key in ("nfev", "flows"):
                assert va == vb, (tag, key)  # the same steps were taken
            else:
                assert math.isfinite(va) and va == pytest.approx(vb, rel=1e-12, abs=1e-14), (tag, key)


def test_pure_python_margin_slopes_with_negative_kappa():
    """Was a bug: CSE hoisted math.sqrt(k*y) out of its k > 0 guard (NaN under numba,
    ValueError in pure Python once kappa_R < 0); derive now guards it with max(k, tiny)."""
    from generated import rg_flow

    # reached in pure Python by run(0.1, 1e8, 0.95, ...) once kappa_R < 0
    dr, dh, dkk = rg_flow.margin_slopes.py_func(0.0, -0.1, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0)
    assert dh == -1.0 and dkk == 1.0


# ---------------------------------------------------------------------------------
# 8. properties over the parameter space
# ---------------------------------------------------------------------------------

PROP = settings(max_examples=6, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
log_tbar = st.floats(min_value=-3.0, max_value=2.0)


@PROP
@given(log_tbar)
def test_kn_and_kappa_at_or_below_dr(lt):
    tbar = 10.0**lt
    dr = critical_pressure(tbar, GAMMA, "dr", FAST)
    kn = critical_pressure(tbar, GAMMA, "kn", FAST)
    kap = critical_pressure(tbar, GAMMA, "kappa", FAST, dr_result=dr)
    _finite_result(dr)
    _finite_result(kn)
    assert kn.pc_ratio <= dr.pc_ratio + FAST.p_tol  # the paper: D_R always above Kosmrlj-Nelson
    if kap.pc_ratio is not None:  # kappa_R = 0 lies between them (Tbar >~ 1e-4)
        assert kn.pc_ratio - 1e-6 <= kap.pc_ratio <= dr.pc_ratio + FAST.p_tol


@PROP
@given(log_tbar, st.floats(min_value=0.05, max_value=1.0))
def test_pc_non_increasing_in_tbar_outside_the_s_window(lt, dlog):
    t1, t2 = 10.0**lt, 10.0 ** (lt + dlog)
    if t1 < 0.01235 and t2 > 0.01225:
        t2 = 0.01225 if t1 < 0.01225 else t2  # keep the pair on one side of the S-window
        if t1 >= 0.01225:
            return
    p1 = critical_pressure(t1, GAMMA, "dr", FAST).pc_ratio
    p2 = critical_pressure(t2, GAMMA, "dr", FAST).pc_ratio
    assert p2 <= p1 + 1e-7, (t1, p1, t2, p2)


@PROP
@given(st.floats(min_value=-3.0, max_value=0.0), st.floats(min_value=6.0, max_value=12.0))
def test_universal_regime_independent_of_gamma(lt, lg):
    tbar = 10.0**lt
    a = critical_pressure(tbar, 10.0**lg, "dr", FAST)
    b = critical_pressure(tbar, 1e12, "dr", FAST)
    assert a.l_star_over_R0 < 0.25  # l* well inside R0 (0.19 at Tbar = 1, gamma = 1e6)
    assert abs(a.pc_ratio - b.pc_ratio) < 1e-7  # measured <= 2e-8 (the rtol noise)


@PROP
@given(st.floats(min_value=-3.0, max_value=3.0))
def test_independent_of_cutoff(lt):
    tbar = 10.0**lt
    a = critical_pressure(tbar, GAMMA, "dr", FAST)
    b = critical_pressure(tbar, GAMMA, "dr", Accuracy(rtol=1e-8, atol=1e-10, p_tol=1e-8, cutoff_factor=300.0))
    assert abs(a.pc_ratio - b.pc_ratio) < 3e-5  # measured <= 1e-5 (Tbar = 10, gamma = 1e3), 1.7e-6 at 1e3
