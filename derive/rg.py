"""The compiled flow's kernels (rg_flow.py of a model folder) and a model's plain-Python data (model.py, classical.py).

derive/beta.py derives the flow (beta functions, rescaling, the dimensionless form),
derive/thresholds.py where D_R touches zero; this module turns them into KernelSpecs and
re-exports their names (derive.rg.flow, derive.rg.Tbar, ... are the flow's public face).
"""

from __future__ import annotations

import sympy as sp

from .beta import (  # noqa: F401 - re-exported
    DR,
    YR,
    D,
    DimensionlessFlow,
    Flow,
    P,
    Tbar,
    UnrescaledFlow,
    b,
    check_vertex_consistency,
    classical,
    collect_in_d,
    d,
    dimensionless,
    dimensionless_substitution,
    flow,
    horner_factored,
    k,
    kernel_on_shell,
    kR,
    parameter_symbols,
    pR,
    q,
    renormalized_symbol,
    rescaling,
    s,
    state_symbol,
    unrescaled,
    vertex_consistency,
    x,
    y,
)
from .model import Q_EL, R0, ModelError, ShellModel, Y, kappa, kT, zeta_f  # noqa: F401 - zeta_f re-exported
from .thresholds import (  # noqa: F401 - re-exported
    NEWTON_STEPS,
    U_DZ,
    DoubleZeroU,
    NewtonStep,
    check_newton,
    classical_pc_ratio,
    double_zero_newton,
    eps,
    kn_threshold,
    newton_specs,
    regularization_scale,
    step_args,
)


def _at_s(e):
    """e(x) at x = exp(-s) (the compiled flow's variable)."""
    return e.subs(x, sp.exp(-s))


def state_of(model: ShellModel) -> tuple:
    """The flow's state: (s, k, P, y) and the extra running couplings' states (derive.model.ShellModel.states)."""
    return (s, k, P, y) + tuple(state_symbol(c) for c in model.extra_running)


def state_context(model: ShellModel) -> dict:
    """What the flow templates need to size the state: n (its length with s) and the extra states' names
    (the templates list indices with derive.codegen's Jinja global idx)."""
    return {"n": len(state_of(model)), "extras": [c.state for c in model.extra_running]}


def _flows(model: ShellModel, dl: DimensionlessFlow) -> list:
    """d/ds of (k, P, y, extras...) in the order of the state."""
    return [dl.flows[c.state] for c in (model.coupling("kappa"), model.pressure, model.coupling("Y"))] + [
        dl.flows[c.state] for c in model.extra_running]


def _regularized(model: ShellModel, dl: DimensionlessFlow, m):
    """(r^n, [G_k, G_P, G_y, ...], sqrt(r^2n + |G|^2)): the flow in arc length, finite at D_R = 0."""
    # Regularized flow in arc length tau of the curve (s, k, P, y, ...):
    # ds/dtau = 1/N, dX/dtau = F_X/N, N = sqrt(1 + |F|^2).  With r = d/m and
    # G_X = r^n F_X (a polynomial in d over m^n) this is G_X / sqrt(r^2n + |G|^2):
    # finite at D_R = 0, which the curve crosses at finite k (see docs/notes/numerics/).
    # n = 6 for the paper's flows (D_R^-6 at most); an extra coupling at q^6 needs 8.
    flows = _flows(model, dl)
    power = 6
    while any(_singular_beyond(e, power) for e in flows):
        power += 2
        if power > 16:
            raise ModelError(model.name, "the flow is at most D_R^-16 singular (the regularized form is finite)",
                             "a term more singular than D_R^-16")
    reg = [horner_factored(sp.expand(e * d**power), d) / m**power for e in flows]
    rn = (d / m) ** power
    den = sp.sqrt(rn**2 + sum(g**2 for g in reg))
    return rn, reg, den


def _singular_beyond(e, power) -> bool:
    """Does e d^power keep a negative power of d?"""
    poly = sp.expand(e * d**power)
    return any(sp.fraction(sp.together(t))[1].has(d) for t in sp.Add.make_args(poly))


def _margins(model: ShellModel, dl: DimensionlessFlow, m, params):
    """(margins r, h, k at x = exp(-s), their slopes along (ds, dk, dP, dy), those symbols, extra specs):
    for kernels of degree > 2 in q^2 the double zero enters through the Newton kernels (the extra specs)."""
    kn = kn_threshold(model)
    # the guard k > 0 must survive CSE: inside the branch use max(k, tiny) so that a
    # hoisted sqrt(k y) is never evaluated at k < 0 (NaN in numba, ValueError in Python)
    kn_safe = kn.subs(k, sp.Max(k, sp.Float(1e-300)))
    h_margin = sp.Piecewise((kn_safe, k > 0), (0, True)) - P
    r_margin = dl.d / m
    state = state_of(model)
    dstate = tuple(sp.Symbol("d" + str(v), real=True) for v in state)
    margins = (_at_s(r_margin), h_margin, k)
    # u_dz is stationary (envelope theorem): the slope of h holds it fixed
    slopes = [sum(sp.diff(mg, v) * dv for v, dv in zip(state, dstate)) for mg in margins]
    extra = []
    if model.degree > 4:
        uf = DoubleZeroU(sp.Max(k, sp.Float(1e-300)), y, *params)
        margins = tuple(mg.xreplace({U_DZ: uf}) for mg in margins)
        slopes = [sl.xreplace({U_DZ: uf}) for sl in slopes]
        extra.extend(newton_specs(model, dl))
    return margins, slopes, dstate, extra


def kernel_specs(model: ShellModel):
    """The kernels of a model's rg_flow.py: d, the flow, the flow in arc length, the margins and their slopes."""
    from .codegen import KernelSpec

    dl = dimensionless(model)
    params = parameter_symbols(model)
    m = regularization_scale(dl)
    flows = [collect_in_d(e) for e in _flows(model, dl)]
    rn, reg, den = _regularized(model, dl, m)
    dsub = {d: dl.d}
    margins, slopes, dstate, extra = _margins(model, dl, m, params)
    state = state_of(model)
    X = _at_s
    dd_ds = (sum(sp.diff(dl.d, v) * f for v, f in zip(state[1:], _flows(model, dl))) - x * sp.diff(dl.d, x)).subs(dsub)
    names = ["d" + str(v) for v in state]
    specs = [
        KernelSpec(
            "reduced_kernel",
            (k, P, y, x) + params,
            (("d", dl.d),),
            "d = D_R / (Y/R0^2) = k x^4 - 2 P x^2 + y (Eq. eq:DRq, dimensionless).",
            "eq:DRq",
        ),
        KernelSpec(
            "flow_rhs",
            state[1:] + (x, Tbar) + params,
            tuple((f"{n}_ds", f.subs(dsub)) for n, f in zip(names[1:], flows)),
            "Dimensionless unrescaled flow (Eq. BetaFunctionsR): d/ds of k = kappa_R/kappa,\n"
            "P = p_R/p_c, y = Y_R/Y at x = q/q_el, s = -ln x; depends on Tbar only.",
            "BetaFunctionsR",
        ),
        KernelSpec(
            "regularized_rhs",
            state + (Tbar,) + params,
            ((f"{names[0]}_dtau", X((rn / den).subs(dsub))),)
            + tuple((f"{n}_dtau", X((g / den).subs(dsub))) for n, g in zip(names[1:], reg)),
            f"The flow parametrized by the arc length tau of the curve ({', '.join(map(str, state))}):\n"
            "same trajectories as flow_rhs, finite at D_R = 0, which the curve crosses.",
            "BetaFunctionsR",
        ),
        KernelSpec(
            "margins",
            state + params,
            (("r", margins[0]), ("h", margins[1]), ("kk", margins[2]), ("mag", X(sp.sqrt(m**2 - 1)))),
            "Buckling margins: r = d/m (D_R criterion), h = sqrt(k y) - P (Kosmrlj-Nelson),\n"
            "k (kappa_R = 0).  Each is positive while its criterion is not met.  mag is the\n"
            "size of the terms of d (m without its floor), which shrinks when the moduli collapse.",
            "eq:bc0",
        ),
        KernelSpec(
            "margin_slopes",
            state + tuple(dstate) + params,
            (("dr", slopes[0]), ("dh", slopes[1]), ("dkk", slopes[2])),
            f"Rates of change of the margins along a tangent ({', '.join(names)}).",
            "eq:bc0",
        ),
        KernelSpec(
            "dd_ds",
            state[1:] + (x, Tbar) + params,
            (("dd_ds", dd_ds),),
            "d/ds of d = D_R/(Y/R0^2) along the flow; q dD_R/dq = -(Y/R0^2) dd/ds (Eq. eq:bc0).",
            "eq:bc0",
        ),
    ]
    if model.extra_running:
        specs.append(KernelSpec(
            "extra_initial", params,
            tuple((f"{c.state}0", sp.sympify(c.value) / c.unit) for c in model.extra_running),
            "Initial values of the extra states at the cutoff: the bare value over the unit of each extra running\n"
            "coupling (" + ", ".join(f"{c.state} = {c.name}_R/({c.unit})" for c in model.extra_running) + ").",
            "BetaFunctionsR", cse=False))
    return _code_parameters(model, extra + specs)


def _code_parameters(model: ShellModel, specs):
    """Parameters appear as param_<name> in the compiled module (no clash with the integrator's locals)."""
    from .codegen import KernelSpec

    rename = {pp.symbol: sp.Symbol("param_" + pp.name, real=True) for pp in model.parameters}
    if not rename:
        return specs
    return [KernelSpec(sp_.name, tuple(rename.get(a, a) for a in sp_.args),
                       tuple((n, e.xreplace(rename)) for n, e in sp_.outputs), sp_.doc, sp_.equation, sp_.cse)
            for sp_ in specs]


def model_info_specs(model: ShellModel):
    """Plain-Python formulas of a model for the solver side (generated/models/<slug>/model.py)."""
    from .codegen import KernelSpec

    params = parameter_symbols(model)
    dl = dimensionless(model)
    kn = kn_threshold(model)
    tiny = sp.Float(1e-300)
    specs = []
    if model.degree > 4:
        specs.extend(newton_specs(model, dl))
        uf = DoubleZeroU(sp.Max(k, tiny), y, *params)
        kn_safe = kn.subs(k, sp.Max(k, tiny)).xreplace({U_DZ: uf})
        x_star = sp.sqrt(DoubleZeroU(1, 1, *params))
        pc_cl = kn.subs({k: 1, y: 1}).xreplace({U_DZ: DoubleZeroU(1, 1, *params)})
    else:
        kn_safe = kn.subs(k, sp.Max(k, tiny))
        x_star = sp.simplify(classical(model)["q_el"] / Q_EL)
        pc_cl = classical_pc_ratio(model)
    kn_guarded = sp.Piecewise((kn_safe, k > 0), (0, True))
    specs += [
        KernelSpec("classical_pc_ratio", params, (("pc_ratio", pc_cl),),
                   "p_c/p_c(0) at T = 0: the smallest p at which the bare D(q) has a double zero.", "eq:pcb",
                   cse=False),
        KernelSpec("classical_q_ratio", params, (("q_ratio", x_star),),
                   "q/q_el at the classical double zero (q_el = (Y/(kappa R0^2))^(1/4)).", "eq:lel", cse=False),
        KernelSpec("kn_pressure", (k, y) + params, (("P_kn", kn_guarded),),
                   "p_c,R/p_c(0): double zero of D_R with kappa_R = kappa k, Y_R = Y y (Kosmrlj-Nelson type).",
                   "bcT3"),
        KernelSpec("kn_ratio", (k, P, y) + params, (("ratio", P / kn_guarded),),
                   "p_R/p_c,R (the argument of f_p in the combined criterion, Eq. bcT3).", "bcT3"),
    ]
    return specs


# ----------------------------------------------------------------------------------
# Classical and conversion formulas for the Python side: generated/classical.py
# ----------------------------------------------------------------------------------

E_mod, h_th, nu_p, gam = sp.symbols("E h nu gamma", positive=True)


def classical_specs():
    """Scalars the solvers and scenes use, derived here and nowhere else.

    Thin isotropic shell (Sec. I): kappa = E h^3/(12(1 - nu^2)), Y = E h.
    """
    from .codegen import KernelSpec

    cl = classical()
    kap_mat = E_mod * h_th**3 / (12 * (1 - nu_p**2))
    Y_mat = E_mod * h_th
    to_gamma = {Y: gam * kappa / R0**2}  # express in gamma where a ratio depends on it only
    kT_of_T = {kT: Tbar * kappa**sp.Rational(3, 2) / (sp.sqrt(Y) * R0)}
    thermal_x = sp.simplify((cl["l_el"] / cl["l_th"]).subs(kT_of_T))
    boundary_x = sp.simplify((sp.pi / (R0 * cl["q_el"])).subs(to_gamma))
    qel_R0 = sp.simplify((R0 * cl["q_el"]).subs(to_gamma))
    tbar_R = sp.simplify(cl["Tbar"].subs({kappa: kappa * k, Y: Y * y}, simultaneous=True) / cl["Tbar"])
    energy_unit = sp.simplify((Y * R0**2 / kT).subs(kT_of_T).subs(to_gamma))
    ratio_kn = P / kn_threshold(__import__("derive.model", fromlist=["paper_model"]).paper_model())
    for name, e in (("thermal_x", thermal_x), ("boundary_x", boundary_x), ("qel_R0", qel_R0),
                    ("energy_unit", energy_unit)):
        if e.free_symbols - {Tbar, gam}:
            raise ValueError(f"{name} = {e} depends on more than Tbar or gamma")
    specs = [
        ("kappa_from_material", (E_mod, h_th, nu_p), kap_mat, "Bending rigidity of a thin isotropic shell [J].", "eq:pcb"),
        ("Y_from_material", (E_mod, h_th), Y_mat, "2D Young modulus E h [N/m].", "eq:pcb"),
        ("foppl_von_karman", (Y, R0, kappa), cl["gamma"], "gamma = Y R0^2/kappa.", "eq:FvK"),
        ("tbar_of", (kT, Y, R0, kappa), cl["Tbar"], "Tbar = kB T sqrt(gamma)/kappa.", "eq:barT"),
        ("classical_pc", (kappa, Y, R0), cl["p_c"], "p_c(0) = 4 sqrt(kappa Y)/R0^2 [Pa].", "eq:pcb"),
        ("elastic_length", (kappa, Y, R0), cl["l_el"], "l_el = pi (kappa R0^2/Y)^(1/4) [m].", "eq:lel"),
        ("thermal_length", (kappa, kT, Y), cl["l_th"], "l_th = sqrt(16 pi^3 kappa^2/(3 kT Y)) [m].", "Sec. II.B"),
        ("thermal_x", (Tbar,), thermal_x, "q_th/q_el = l_el/l_th as a function of Tbar.", "eq:barT"),
        ("boundary_x", (gam,), boundary_x, "(pi/R0)/q_el = l_el/R0 as a function of gamma.", "eq:lel"),
        ("qel_R0", (gam,), qel_R0, "q_el R0 = gamma^(1/4).", "eq:lel"),
        ("YR2_over_kT", (gam, Tbar), energy_unit, "Y R0^2/kT (the energy unit of Eq. eq:Fdim over kT).", "eq:Fdim"),
        ("tbar_ratio_renormalized", (k, y), tbar_R, "Tbar_R/Tbar with kappa -> kappa_R, Y -> Y_R.", "bcT3"),
        ("kn_ratio", (k, P, y), ratio_kn, "p_R/p_c,R = P/sqrt(k y) (Kosmrlj-Nelson ratio).", "bcT3"),
    ]
    return [KernelSpec(n, a, ((n, e),), d, eq, cse=False) for n, a, e, d, eq in specs]
