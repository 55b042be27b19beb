"""Tier 1 (exact symbolic) and tier 3 (limits, dimensions) tests of derive/.

The derived forms are compared with the paper's printed ones (tests/paper_forms.py)
as whole rational functions: both sides are brought to one fraction and the
numerator, with the shell kernel D substituted, must expand to zero.
"""

import paper_forms as paper
import pytest
import sympy as sp

from derive import loops, rg
from derive.model import DIMENSIONS, R0, Lam, Y, kappa, kT, p, paper_model, zeta_f
from derive.series import Ser

MODEL = paper_model()
D = loops.D0


def same(a, b, subs_D=True) -> bool:
    """a == b as rational functions (D replaced by its definition, Eq. eq:D)."""
    num, _ = sp.fraction(sp.together(sp.expand(a - b)))
    if subs_D:
        num = num.subs(D, paper.D_shell())
    return sp.expand(num) == 0


@pytest.fixture(scope="module")
def flow():
    return rg.flow(MODEL)


# ---------------------------------------------------------------- contraction
def test_contractions_enumerated_and_excluded():
    se = loops.self_energy(MODEL)
    c = [x for x in se.contractions if x.diagram == "c"]
    dg = [x for x in se.contractions if x.diagram == "d-g"]
    assert len(c) == 6 and sum(x.excluded for x in c) == 2  # same-bracket pairs put q = 0 into P^T
    assert len(dg) == 18 and not any(x.excluded for x in dg)


@pytest.mark.parametrize("which", ["c", "dg"])
def test_wick_contraction_gives_printed_integrands(which):
    """Eqs. (diagconc) and (diagcond-g): same delta D(q) to O(q^4) after the shell integral."""
    se = loops.self_energy(MODEL)
    order = loops.ORDER
    kpq2 = loops._vec(1, sp.Rational(1, 2), order)
    kmq2 = loops._vec(1, -sp.Rational(1, 2), order)
    qv = loops._vec(0, 1, order)

    def G(v):
        return loops.propagator(MODEL, v, order) * kT

    from derive.model import bracket

    fn = paper.diagconc_integrand if which == "c" else paper.diagcondg_integrand
    printed = loops.shell(fn(G, bracket, None, qv, kpq2, kmq2))
    derived = se.c if which == "c" else se.dg
    for n in range(order + 1):
        assert same(printed[n], derived[n]), f"q^{n} coefficient of diagram {which}"


def test_odd_powers_vanish():
    se = loops.self_energy(MODEL)
    assert sp.expand(se.total[1]) == 0 and sp.expand(se.total[3]) == 0


# ---------------------------------------------------------------- beta functions
def test_beta_kappa_matches_print_with_corrected_Ikappa1(flow):
    assert same(flow.loop_kappa, paper.beta_kappa_loop(paper.I_kappa1_corrected()))


def test_erratum_Ikappa1_printed_form_fails(flow):
    """Erratum 1: the printed first term 3 p'Y'/R0' of Eq. (eq:Ikappa1) lacks Lambda^2."""
    assert not same(flow.loop_kappa, paper.beta_kappa_loop(paper.I_kappa1_printed()))


def test_beta_Y_and_beta_p_match_print(flow):
    assert same(flow.loop_Y, paper.beta_Y_loop())
    assert same(flow.loop_p, paper.beta_p_loop())


def test_rescaling_exponents_and_zeta(flow):
    for name, printed in paper.RESCALING.items():
        assert sp.expand(flow.exponents[name] - sp.sympify(printed, locals={"zeta_f": zeta_f})) == 0
    assert flow.zeta == 1
    assert flow.beta_R == -R0


def test_vertex_consistency_fixes_zeta():
    """2-, 3- and 4-point renormalizations of Y agree (Eqs. diagconh, diagconi)."""
    v = rg.vertex_consistency(MODEL)
    assert sp.expand(v["2pt"] - v["3pt"]) == 0 and sp.expand(v["2pt"] - v["4pt"]) == 0
    ex = rg.rescaling(MODEL)
    assert sp.solve(sp.Eq(ex[("2pt", Y)], ex[("3pt", Y)]), zeta_f) == [1]
    assert sp.solve(sp.Eq(ex[("2pt", Y)], ex[("4pt", Y)]), zeta_f) == [1]


def test_kn_form_equivalent():
    """Kosmrlj-Nelson's 1 instead of 11/12 is compensated by I_kappa1 -> I_kappa1 - D^2/12."""
    ours = paper.beta_kappa_loop(paper.I_kappa1_corrected())
    I1_kn = paper.I_kappa1_corrected() - D**2 / 12
    kn = 3 * kT * Y * Lam**2 / (16 * sp.pi * D) - 3 * kT * Y**2 * Lam**2 / (8 * sp.pi * R0**2 * D**2) * (
        1 + I1_kn / D**2 + paper.I_kappa2() / D**4
    )
    assert same(ours, kn, subs_D=False)


# ---------------------------------------------------------------- unrescaled flow
def test_unrescaled_flow_matches_print():
    un = rg.unrescaled(MODEL)

    def same_R(a, b):
        num, _ = sp.fraction(sp.together(sp.expand(a - b)))
        return sp.expand(num.subs(rg.DR, un.D_R)) == 0

    assert same_R(un.Y, paper.YR_flow())
    assert same_R(un.p, paper.pR_flow())
    assert same_R(un.kappa, paper.kappaR_flow_corrected())


def test_erratum_kappaR_flow_Y_power():
    """Erratum 2: Eq. (beta_kappaR) prints Y_R where the derivation gives Y_R^2."""
    un = rg.unrescaled(MODEL)
    num, _ = sp.fraction(sp.together(sp.expand(un.kappa - paper.kappaR_flow_printed())))
    assert sp.expand(num.subs(rg.DR, un.D_R)) != 0


def test_dimensionless_flow_depends_only_on_tbar():
    dl = rg.dimensionless(MODEL)
    for e in (dl.k, dl.P, dl.y):
        assert e.free_symbols <= {rg.k, rg.P, rg.y, rg.x, rg.d, rg.Tbar}
    assert sp.expand(dl.d - (rg.k * rg.x**4 - 2 * rg.P * rg.x**2 + rg.y)) == 0


# ---------------------------------------------------------------- dimensions
E, L = sp.symbols("E L", positive=True)


def dimension(expr):
    """(energy, length) exponents of expr, or None if it is not homogeneous."""
    scale = {s: s * E**a * L**b for s, (a, b) in DIMENSIONS.items()}
    scale[D] = D * E * L**-4
    scale[rg.DR] = rg.DR * E * L**-4
    scale[rg.kR], scale[rg.YR], scale[rg.pR], scale[rg.q] = rg.kR * E, rg.YR * E / L**2, rg.pR * E / L**3, rg.q / L
    ratio = sp.powsimp(sp.expand_power_base(sp.cancel(expr.subs(scale, simultaneous=True) / expr), force=True))
    if ratio.free_symbols - {E, L}:
        return None
    a = sp.Poly(ratio * E**20 * L**40, E, L)
    if len(a.terms()) != 1:
        return None
    (ea, la), _ = a.terms()[0]
    return (ea - 20, la - 40)


def test_dimensions_of_every_derived_expression(flow):
    assert dimension(flow.loop_kappa) == (1, 0)
    assert dimension(flow.loop_Y) == (1, -2)
    assert dimension(flow.loop_p) == (1, -3)
    un = rg.unrescaled(MODEL)
    assert dimension(un.kappa) == (1, 0) and dimension(un.Y) == (1, -2) and dimension(un.p) == (1, -3)
    for name, e in rg.classical().items():
        if name in ("p_c",):
            assert dimension(e) == (1, -3)
        elif name == "q_el":
            assert dimension(e) == (0, -1)
        elif name in ("l_el", "l_th"):
            assert dimension(e) == (0, 1)
        elif name in ("gamma", "Tbar"):
            assert dimension(e) == (0, 0)


def test_dimensional_analysis_flags_printed_Ikappa1():
    assert dimension(paper.I_kappa1_printed()) is None  # mixes E^2 L^-6 and E^2 L^-8
    assert dimension(paper.I_kappa1_corrected()) == (2, -8)
    assert dimension(paper.I_kappa2()) == (4, -16)
    assert dimension(paper.I_p()) == (2, -8)


# ---------------------------------------------------------------- limits
def test_flat_plate_limit_eta_four_fifths(flow):
    """R0 -> infinity at p = 0: one-loop flat membrane, g = kT Y/(kappa^2 Lambda^2), eta = 4/5."""
    bk = sp.limit(flow.beta_kappa.subs({p: 0, zeta_f: 1, D: paper.D_shell()}).subs(p, 0), R0, sp.oo)
    bY = sp.limit(flow.beta_Y.subs({p: 0, zeta_f: 1, D: paper.D_shell()}), R0, sp.oo)
    g = sp.Symbol("g", positive=True)
    sub = {kT: g * kappa**2 * Lam**2 / Y}
    dg = sp.expand((bY / Y - 2 * bk / kappa).subs(sub) * g)  # d ln g/ds = dlnY - 2 dln kappa
    fixed = [r for r in sp.solve(dg, g) if r != 0]
    assert len(fixed) == 1 and sp.simplify(fixed[0] - 64 * sp.pi / 15) == 0
    eta = sp.simplify((bk / kappa).subs(sub).subs(g, fixed[0]))
    assert eta == sp.Rational(4, 5)


def test_zero_temperature_nothing_flows(flow):
    for e in (flow.loop_kappa, flow.loop_p, flow.loop_Y):
        assert e.subs(kT, 0) == 0
    dl = rg.dimensionless(MODEL)
    for e in (dl.k, dl.P, dl.y):
        assert sp.expand(e.subs(rg.Tbar, 0)) == 0


def test_classical_pc_and_qel_from_kernel():
    cl = rg.classical()
    assert sp.simplify(cl["p_c"] - 4 * sp.sqrt(Y * kappa) / R0**2) == 0  # Eq. (eq:pcb)
    assert sp.simplify(cl["l_el"] - sp.pi * R0 * cl["gamma"] ** sp.Rational(-1, 4)) == 0  # Eq. (eq:lel)
    # l_el^2/l_th^2 = 3 Tbar/(16 pi)   (Eq. eq:barT's "~ l_el^2/l_th^2")
    assert sp.simplify(cl["l_el"] ** 2 / cl["l_th"] ** 2 - 3 * cl["Tbar"] / (16 * sp.pi)) == 0


def test_singular_structure_on_DR_zero():
    """On D_R = 0 the leading D_R^-6 coefficient of dk/ds is -(3 Tbar/32pi) x^14 (kx^2-2P)^2 (kx^2-P)^4."""
    dl = rg.dimensionless(MODEL)
    k, P, y, x, d, T = rg.k, rg.P, rg.y, rg.x, rg.d, rg.Tbar
    inv = sp.Symbol("u")
    poly = sp.Poly(sp.expand(sp.expand(dl.k).subs(d, 1 / inv)), inv)
    assert poly.degree() == 6
    lead = sp.expand(poly.coeff_monomial(inv**6).subs(y, 2 * P * x**2 - k * x**4))
    target = -3 * T * x**14 * (k * x**2 - 2 * P) ** 2 * (k * x**2 - P) ** 4 / (32 * sp.pi)
    assert sp.expand(lead - target) == 0


def test_series_inverse_and_compose():
    e = sp.Symbol("e")
    a = Ser.from_coeffs([2, 3, 5], 4)
    prod = a * a.inverse()
    assert prod.c[0] == 1 and all(sp.expand(c) == 0 for c in prod.c[1:])
    f = a.compose(lambda z: z**3, 2)
    direct = sp.series((2 + 3 * e + 5 * e**2) ** 3, e, 0, 5).removeO()
    assert all(sp.expand(f.c[n] - direct.coeff(e, n)) == 0 for n in range(5))
