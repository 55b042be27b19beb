"""The derived equations of a model as Markdown with LaTeX (docs/equations/<model>.md).

``python -m derive --equations [--model M]`` writes, for each model, what derive/rg.py
derived from its declaration: the kernel and couplings, the rescaling exponents and
zeta_f, the self energy, the rescaled flow (Eq. BetaFunctions, with the I's of Eq.
eq:Is), the unrescaled flow (Eq. BetaFunctionsR), the dimensionless flow and the
classical and Kosmrlj-Nelson-type thresholds.  For the paper's model it compares the
derivation with the printed forms (derive/printed.py, a transcription) term by term and
as whole expressions, and lists what agrees and what differs, with the numbers: that
list is the set of errata of docs/notes/errata.md that a derivation can detect.

Every equation is printed from ONE SymPy expression (:class:`Equation`): its LaTeX is
``sympy.latex`` of that expression, never pieces of LaTeX joined by hand (which is how
``2 \\zeta_f - 2\\,\\kappa`` for (2 zeta_f - 2) kappa once got into the file), and the line
after it holds the same expression in SymPy's text form, which tests parse back
(tests/test_derive_errors.py: the LaTeX is sympy's latex of the parsed text, and the
parsed text equals the derivation).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from . import loops, rg
from .build import ROOT
from .codegen import write_if_changed
from .model import ShellModel
from .printed import PRE_KAPPA, PRE_P

EQUATIONS_DIR = ROOT / "docs" / "equations"
D = loops.D0
SYMPY_PREFIX = "SymPy: `"


def tex(e) -> str:
    return sp.latex(e, order="lex")


def text(e) -> str:
    """SymPy's text form of ``e`` (parsed back by the tests)."""
    return sp.sstr(e, order="lex")


@dataclass(frozen=True)
class Equation:
    """lhs = rhs: ``lhs_tex`` and ``lhs`` name the left side (no operators), ``rhs`` is the expression."""

    lhs_tex: str
    lhs: str
    rhs: sp.Expr

    def lines(self, bullet: bool = False) -> list[str]:
        b = "- " if bullet else ""
        return [f"{b}${self.lhs_tex} = {tex(self.rhs)}$", "", f"  {SYMPY_PREFIX}{self.lhs} = {text(self.rhs)}`", ""]


def symbol_table(model: ShellModel) -> dict:
    """Name -> SymPy symbol of everything the equations of ``model`` contain (for parsing them back)."""
    from .model import R0, Lam, Y, kappa, kT, p, zeta_f

    syms = [kappa, Y, R0, kT, Lam, p, zeta_f, D, rg.DR, rg.kR, rg.YR, rg.pR, rg.q, rg.k, rg.y, rg.P, rg.x, rg.d,
            rg.Tbar, rg.U_DZ, sp.Symbol("q", positive=True)]
    syms += [c.symbol for c in model.couplings] + [pp.symbol for pp in model.parameters]
    syms += [rg.renormalized_symbol(c) for c in model.running]
    table = {}
    for s in syms:
        table.setdefault(str(s), s)
    return table


def inverse_powers(expr, var=D, fold_odd=True, shell=None) -> dict:
    """expr = sum_j A_j var^-j with var-free A_j; odd j >= 3 folded into j+1 with var = shell."""
    u = sp.Symbol("u_inv")
    poly = sp.Poly(sp.expand(sp.expand(expr).subs(var, 1 / u)), u)
    a = {m[0]: c for m, c in zip(poly.monoms(), poly.coeffs())}
    if fold_odd and shell is not None:
        for j in sorted(a, reverse=True):
            if j >= 3 and j % 2 == 1:
                a[j + 1] = sp.expand(a.get(j + 1, 0) + a.pop(j) * shell)
    return {j: sp.expand(c) for j, c in sorted(a.items())}


def beta_display(model: ShellModel, c) -> tuple[sp.Expr, dict]:
    """beta_C = e_C C + sum_j A_j/D^j as one expression (and the A_j)."""
    fl = rg.flow(model)
    A = inverse_powers(fl.loops[c.name], shell=rg.kernel_on_shell(model))
    return fl.exponents[c.name] * c.symbol + sum((a / D**j for j, a in A.items()), sp.S.Zero), A


# ---------------------------------------------------------------------------------- against the print


@dataclass(frozen=True)
class Row:
    """One comparison: ``scope`` is "term" (one coefficient of the split) or "sum" (a whole expression)."""

    label: str
    what: str
    scope: str
    agrees: bool
    difference: sp.Expr  # derived - printed, D or D_R replaced by their definitions (0 if it agrees)
    shown: sp.Expr | None = None  # the difference as shown, when written with D kept (e.g. -D^2 X)


def _difference(derived, printed_expr, sub) -> sp.Expr:
    diff = sp.together(sp.expand(derived - printed_expr))
    num, _ = sp.fraction(diff)
    if sp.expand(num.subs(sub)) == 0:
        return sp.S.Zero
    return sp.factor(sp.together(diff.subs(sub)))


def coefficients(poly_expr) -> dict:
    """{monomial: rational coefficient} of an expanded sum of monomials."""
    out: dict = {}
    for t in sp.Add.make_args(sp.expand(poly_expr)):
        coeff, mono = t.as_coeff_Mul()
        out[mono] = out.get(mono, 0) + coeff
    return {m: c for m, c in out.items() if c != 0}


def kappa_split(model: ShellModel, printed) -> dict:
    """The split of beta_kappa's loop into 1/D, 11/12, I_kappa1, I_kappa2: derived (A_j / prefactor) and printed."""
    _, A = beta_display(model, model.coupling("kappa"))
    derived = {"D1": A.get(1, 0), "const": sp.expand(A.get(2, 0) / PRE_KAPPA),
               "I1": sp.expand(A.get(4, 0) / PRE_KAPPA), "I2": sp.expand(A.get(6, 0) / PRE_KAPPA)}
    shown = {"D1": printed.BETA_KAPPA_D1, "const": printed.BETA_KAPPA_CONST,
             "I1": sp.expand(printed.I_kappa1_corrected()), "I2": sp.expand(printed.I_kappa2())}
    return {"derived": derived, "printed": shown, "other_powers": sorted(set(A) - {1, 2, 4, 6})}


def compare_printed(model: ShellModel, printed) -> list[Row]:
    """Derived against printed, term by term (each coefficient of the split into D^-j) and as whole
    expressions (D and D_R substituted).  The split is not unique (A_4/D^4 + A_6/D^6 keeps its value
    when X D^2 moves from A_6 to A_4), so a term may differ where the sum agrees."""
    fl, un = rg.flow(model), rg.unrescaled(model)
    shell = rg.kernel_on_shell(model)
    sD, sDR = {D: shell}, {rg.DR: un.D_R}
    rows: list[Row] = []

    def row(label, what, scope, derived, printed_expr, sub, shown=None):
        diff = _difference(derived, printed_expr, sub)
        rows.append(Row(label, what, scope, diff == 0, diff, None if diff == 0 else shown))

    ks = kappa_split(model, printed)
    dv, pv = ks["derived"], ks["printed"]
    row("BetaFunctions", "β_κ: the 1/D term, 3 k_BT Y Λ²/(16π)", "term", dv["D1"], pv["D1"], {})
    row("BetaFunctions", "β_κ: the constant 11/12 beside I_κ1/D²", "term", dv["const"], pv["const"], {})
    dI1 = sp.expand(dv["I1"] - pv["I1"])
    row("eq:Ikappa1", "I_κ1 with erratum 1 applied (Λ² in its first term), coefficient by coefficient", "term",
        dv["I1"], pv["I1"], {})
    dI2 = sp.expand(dv["I2"] - pv["I2"])
    compensates = dI1 != 0 and sp.expand(dI2 + shell**2 * dI1) == 0
    row("eq:Is", "I_κ2, coefficient by coefficient", "term", dv["I2"], pv["I2"], {},
        shown=-(D**2) * sp.factor(dI1) if compensates else None)
    row("eq:Ikappa1", "β_κ whole, with I_κ1 as printed", "sum",
        fl.loops["kappa"], printed.beta_kappa_loop(printed.I_kappa1_printed()), sD)
    row("eq:Ikappa1, eq:Is", "β_κ whole, with I_κ1 corrected (erratum 1) and I_κ2 as printed", "sum",
        fl.loops["kappa"], printed.beta_kappa_loop(printed.I_kappa1_corrected()), sD)
    Ap = inverse_powers(fl.loops["p"], shell=shell)
    row("BetaFunctions", "β_p: the constant 1 beside I_p/D²", "term", sp.expand(Ap.get(2, 0) / PRE_P),
        printed.BETA_P_CONST, {})
    row("eq:Is", "I_p, coefficient by coefficient", "term", sp.expand(Ap.get(4, 0) / PRE_P), printed.I_p(), {})
    row("BetaFunctions", "β_p whole", "sum", fl.loops["p"], printed.beta_p_loop(), sD)
    row("BetaFunctions", "β_Y whole", "sum", fl.loops["Y"], printed.beta_Y_loop(), sD)
    for name, printed_e in printed.RESCALING.items():
        row("BetaFunctions", f"rescaling exponent of {name}", "term", fl.exponents[name],
            sp.sympify(printed_e, locals={"zeta_f": rg.zeta_f}), {})
    row("beta_kappaR", "−q dκ_R/dq whole", "sum", un.flows["kappa"], printed.kappaR_flow_printed(), sDR)
    row("BetaFunctionsR", "−q dY_R/dq whole", "sum", un.flows["Y"], printed.YR_flow(), sDR)
    row("BetaFunctionsR", "−q dp_R/dq whole (printed with p′ on the left: erratum 3, notation)", "sum",
        un.flows["p"], printed.pR_flow(), sDR)
    return rows


def _coefficient_table(name: str, derived, printed_expr) -> list[str]:
    d, p = coefficients(derived), coefficients(printed_expr)
    monos = sorted(set(d) | set(p), key=lambda m: tex(m))
    out = [f"| monomial of {name} | derived | printed | agrees |", "|---|---|---|---|"]
    for m in monos:
        a, b = d.get(m, sp.S.Zero), p.get(m, sp.S.Zero)
        out.append(f"| ${tex(m)}$ | ${tex(a)}$ | ${tex(b)}$ | {'yes' if a == b else '**no**'} |")
    return out + [""]


def printed_section(model: ShellModel, printed) -> list[str]:
    rows = compare_printed(model, printed)
    L = ["## Against the printed forms", "",
         "Derived minus printed. A *term* row compares one coefficient of the split of a β-function into "
         "powers of 1/D (Λ, κ, p, Y, R0 as symbols); a *sum* row compares the whole expression as a function "
         "(D and D_R replaced by their definitions). A difference in a sum is an erratum (docs/notes/errata.md); a "
         "difference in a term alone is a different but equivalent split (the split is not unique).", "",
         "| equation | quantity | compared | agrees | derived − printed |", "|---|---|---|---|---|"]
    for r in rows:
        shown = r.shown if r.shown is not None else r.difference
        L.append(f"| {r.label} | {r.what} | {r.scope} | {'yes' if r.agrees else '**no**'} | "
                 f"{'' if r.agrees else '$' + tex(shown) + '$'} |")
    L.append("")
    ks = kappa_split(model, printed)
    dv, pv = ks["derived"], ks["printed"]
    dI1 = sp.expand(dv["I1"] - pv["I1"])
    dI2 = sp.expand(dv["I2"] - pv["I2"])
    shell = rg.kernel_on_shell(model)
    if dI1 != 0 and sp.expand(dI2 + shell**2 * dI1) == 0:
        X = sp.factor(dI1)
        L += ["### The split of β_κ: derived and printed", "",
              "The derivation puts the loop part of β_κ as A_1/D + A_2/D² + A_4/D⁴ + A_6/D⁶ (odd powers D⁻³, D⁻⁵ "
              "folded into the next even one with D = D(Λ)), and I_κ1 = A_4/P_κ, I_κ2 = A_6/P_κ with "
              f"P_κ = ${tex(PRE_KAPPA)}$. Its I_κ1 and I_κ2 differ from the printed ones (erratum 1 applied) by "
              "ΔI = derived − printed:",
              ""]
        L += Equation("\\Delta I_{\\kappa 1}", "Delta_I_kappa1", X).lines()
        L += Equation("\\Delta I_{\\kappa 2}", "Delta_I_kappa2", -(D**2) * X).lines()
        L += ["so ΔI_κ1/D⁴ + ΔI_κ2/D⁶ = 0: β_κ itself is the same function (the sum row above), and the split differs "
              "term by term (checked: ΔI_κ2 + D(Λ)² ΔI_κ1 expands to 0). Coefficient by coefficient:", ""]
        L += _coefficient_table("I_κ1", dv["I1"], pv["I1"])
        L += _coefficient_table("I_κ2", dv["I2"], pv["I2"])
    return L


# ---------------------------------------------------------------------------------- the document


def equations(model: ShellModel) -> list[tuple[str, list[Equation]]]:
    """The derived equations of ``model`` by section (what markdown() prints, and the tests parse)."""
    fl, un, dl = rg.flow(model), rg.unrescaled(model), rg.dimensionless(model)
    q = sp.Symbol("q", positive=True)
    out = [("Declaration", [Equation("D(q)", "D(q)", model.kernel(q**2))])]
    from .model import R0

    def sym(n):  # the symbol of a coupling name (R0 for the radius)
        return next((c.symbol for c in model.couplings if c.name == n), R0 if n == "R0" else sp.Symbol(n))

    out.append(("Rescaling", [Equation(f"e_{{{tex(sym(n))}}}", f"e_{n}", e) for n, e in fl.exponents.items()]))
    v = rg.vertex_consistency(model)
    vc = model.vertex_coupling
    out.append(("Vertex", [Equation(f"\\left.\\delta {vc}/{vc}\\right|_{{\\mathrm{{{n}}}}}", f"dY_over_Y_{n}", v[n])
                           for n in ("2pt", "3pt", "4pt")]))
    se = loops.self_energy(model)
    out.append(("Self energy", [Equation(f"c_{{{n}}}", f"c_{n}", sp.collect(c, D))
                                for n, c in enumerate(se.total) if n % 2 == 0]))
    betas = []
    for c in model.running:
        e, A = beta_display(model, c)
        betas.append(Equation(f"\\beta_{{{tex(c.symbol)}}}", f"beta_{c.name}", e))
        if c.name == "kappa" and 4 in A and 6 in A:
            betas += [Equation("I_{\\kappa 1}", "I_kappa1", sp.expand(A[4] / PRE_KAPPA)),
                      Equation("I_{\\kappa 2}", "I_kappa2", sp.expand(A[6] / PRE_KAPPA))]
        if c.name == "p" and 4 in A:
            betas.append(Equation("I_{p}", "I_p", sp.expand(A[4] / PRE_P)))
    out.append(("Rescaled flow", betas))
    unr = [Equation("D_{R}", "D_R", un.D_R)]
    unr += [Equation(f"-q\\,\\frac{{d{tex(rg.renormalized_symbol(c))}}}{{dq}}", f"minus_q_d{c.name}_R_dq",
                     sp.collect(un.flows[c.name], rg.DR)) for c in model.running]
    out.append(("Unrescaled flow", unr))
    dim = [Equation("d", "d", dl.d)]
    dim += [Equation(f"\\frac{{d{st}}}{{ds}}", f"d{st}_ds", rg.collect_in_d(e)) for st, e in dl.flows.items()]
    out.append(("Dimensionless flow", dim))
    out.append(("Thresholds", [Equation("P_{\\mathrm{KN}}", "P_KN", rg.kn_threshold(model)),
                               Equation("p_{c}/p_{c}(0)", "pc_ratio_classical", rg.classical_pc_ratio(model))]))
    return out


def markdown(model: ShellModel, printed=None) -> str:
    fl = rg.flow(model)
    eqs = dict(equations(model))
    L = [f"# Equations of the model `{model.name}` (derived)", ""]
    L += ["Written by `python -m derive --equations` from the declaration in derive/ (do not edit).",
          "Symbols: D = D(Λ) is the kernel on the shell, D_R = D_R(q); x = q/q_el, s = −ln x; "
          "k = κ_R/κ, P = p_R/p_c(0), y = Y_R/Y, d = D_R/(Y/R0²), "
          "T̄ = k_BT √γ/κ (Eqs. eq:barT, eq:DRq). Every equation is followed by the same expression in "
          "SymPy's text form (`sympy.sympify` reads it back).", ""]
    if model.doc:
        L += [model.doc, ""]
    L += ["## Declaration", ""] + eqs["Declaration"][0].lines()
    L += ["| coupling | power of q | runs | state / value |", "|---|---|---|---|"]
    for c in model.couplings:
        L.append(f"| ${tex(c.symbol)}$ | {c.degree} | {('yes' if c.feeds_back else 'yes, does not feed back') if c.runs else 'fixed'} | "
                 f"{'$' + c.state + '$' if c.runs else '$' + tex(c.value) + '$'} |")
    L += ["", f"Routing: {model.routing} (internal lines "
          f"{'k ± q/2' if model.routing == 'symmetric' else 'k and k + q'}); "
          f"frozen internal projector: {model.freeze_internal_projector}; "
          f"small-q expansion to O(q^{model.order}).", ""]
    if model.parameters:
        L += ["Parameters: " + "; ".join(f"`{pp.name}` ({pp.doc}, default {pp.default:g}, range "
                                         f"[{pp.lo:g}, {pp.hi:g}])" for pp in model.parameters), ""]
    L += ["## Rescaling (Eq. BetaFunctions)", "",
          f"ζ_f = {fl.zeta} (equal rescaling of the 2-, 3- and 4-point terms of {model.vertex_coupling}). "
          "A coupling C rescales as C′ = C b^{e_C}:", ""]
    for e in eqs["Rescaling"]:
        L += e.lines(bullet=True)
    L += [f"δ{model.vertex_coupling}/{model.vertex_coupling} per ds from the 2-, 3- and 4-point functions "
          "(checked equal):", ""]
    for e in eqs["Vertex"]:
        L += e.lines(bullet=True)
    L += ["## Self energy δD(q)/ds = Σ c_n qⁿ", ""]
    for e in eqs["Self energy"]:
        L += e.lines(bullet=True)
    if fl.discarded:
        L += ["Coefficients with no running coupling (truncated): " + ", ".join(f"q^{n}" for n in fl.discarded), ""]
    L += ["## Rescaled flow, fluctuation parts (Eqs. BetaFunctions, eq:Is)", "",
          "β_C = e_C C + Σ_j A_j D^−j with D-free A_j (odd j ≥ 3 folded into j + 1 with D = D(Λ)); "
          f"I_κ1 = A_4/P_κ and I_κ2 = A_6/P_κ of β_κ with P_κ = ${tex(PRE_KAPPA)}$, I_p = A_4/P_p of β_p with "
          f"P_p = ${tex(PRE_P)}$ (the paper's normalization, Eq. eq:Is). The split among the A_j is not unique "
          "(docs/notes/errata.md).", ""]
    for e in eqs["Rescaled flow"]:
        L += e.lines(bullet=e.lhs.startswith("I_"))
    L += ["## Unrescaled flow (Eq. BetaFunctionsR)", ""]
    for e in eqs["Unrescaled flow"]:
        L += e.lines()
    L += ["## Dimensionless flow", ""]
    for e in eqs["Dimensionless flow"]:
        L += e.lines()
    L += ["## Thresholds", "",
          "Kosmrlj–Nelson type (double zero of D_R), p_c,R/p_c(0)"
          + (", with u_dz = x*² the root of the stationarity condition (Newton's method)" if model.degree > 4 else "")
          + ", and the classical (T = 0) critical pressure:", ""]
    for e in eqs["Thresholds"]:
        L += e.lines(bullet=True)
    L += surface_section(model)
    if printed is not None:
        L += printed_section(model, printed)
    return "\n".join(L)


def surface_section(model: ShellModel) -> list[str]:
    """## Closed-surface energy: each coupling's density (derive/surface.py), its second-order kernel, or why not."""
    from .surface import SHELL, second_order, surface_report

    report = surface_report(model)
    L = ["## Closed-surface energy (derive/surface.py)", "",
         "How each coupling enters the energy of the finite, closed shell (the axisymmetric and triangulated "
         "shells, the simulation and the model's Pogorelov barrier): a density per reference area in "
         "a = dA/dA0 − 1, v = (dV − dV0)/dA0, ρ = r − R0, expanded to second order about the sphere for a mode "
         "f = ε cos(q x) (D_s(q) = 4⟨w⟩₂/ε²) and checked against the declared kernel term up to terms of lower "
         "degree in q (they vanish in the shallow limit q R0 ≫ 1).", "",
         "| coupling | surface energy density | D_s(q) at second order | status |", "|---|---|---|---|"]
    for c in model.couplings:
        if c.surface == SHELL:
            L.append(f"| ${tex(c.symbol)}$ | the shell's own (Eq. eq:Fdim) | — | in every solver |")
        elif c.surface is None:
            L.append(f"| ${tex(c.symbol)}$ | none declared | — | refused by the closed-surface solvers: "
                     f"{report[c.name]} |")
        else:
            w = sp.sympify(c.surface)
            L.append(f"| ${tex(c.symbol)}$ | ${tex(w)}$ (`{text(w)}`) | ${tex(second_order(w).kernel)}$ | "
                     "reproduces its kernel term |")
    return L + [""]


def write_equations(model: ShellModel | None = None, out: Path | None = None, check: bool = False,
                    verbose: bool = True) -> int:
    from . import printed as printed_forms
    from .models import BUILTIN, slug

    out = Path(out) if out is not None else EQUATIONS_DIR
    models = [model] if model is not None else [fn() for fn in BUILTIN.values()]
    stale = 0
    for m in models:
        name = slug(m.name)
        text_ = markdown(m, printed_forms if m.name == "paper" else None) + "\n"
        path = out / f"{name}.md"
        if check:
            if not path.exists() or path.read_text() != text_:
                print(f"STALE: {path}")
                stale = 1
        else:
            written = write_if_changed(path, text_)
            if verbose:
                print(f"{'wrote' if written else 'unchanged'} {path}")
    return stale
