"""The derived equations of a model as Markdown with LaTeX (docs/equations/<model>.md).

``python -m derive --equations [--model M]`` writes, for each model, what derive/rg.py
derived from its declaration: the kernel and couplings, the rescaling exponents and
zeta_f, the self energy, the rescaled flow (Eq. BetaFunctions, with the I's of Eq.
eq:Is), the unrescaled flow (Eq. BetaFunctionsR), the dimensionless flow and the
classical and Kosmrlj-Nelson-type thresholds.  Given the paper's printed forms (for
the paper's model: tests/paper_forms.py, a transcription), it lists for each labelled
equation whether the derivation agrees with the print, and the difference where not:
that list is the set of errata of docs/errata.md that a derivation can detect.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import sympy as sp

from . import loops, rg
from .build import ROOT
from .codegen import write_if_changed
from .model import Lam, R0, ShellModel, Y, kT

EQUATIONS_DIR = ROOT / "docs" / "equations"
PRINTED_FORMS = ROOT / "tests" / "paper_forms.py"
D = loops.D0
PRE_KAPPA = -3 * kT * Y**2 * Lam**2 / (8 * sp.pi * R0**2)  # the paper's normalization of I_kappa1, I_kappa2
PRE_P = 3 * kT * Y**2 * Lam**4 / (4 * sp.pi * R0**3)  # ... and of I_p (Eq. eq:Is)


def tex(e) -> str:
    return sp.latex(e, order="lex")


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


def _load_printed(path: Path):
    spec = importlib.util.spec_from_file_location("printed_forms", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def compare_printed(model: ShellModel, printed) -> list[tuple[str, str, bool, str]]:
    """[(equation, quantity, agrees, LaTeX of derived - printed)], as functions (D, D_R substituted)."""
    fl, un = rg.flow(model), rg.unrescaled(model)
    shell = rg.kernel_on_shell(model)
    rows = []

    def row(label, what, derived, printed_expr, sub):
        diff = sp.together(sp.expand(derived - printed_expr))
        num, _ = sp.fraction(diff)
        ok = sp.expand(num.subs(sub)) == 0
        rows.append((label, what, ok, "" if ok else tex(sp.factor(sp.together(diff.subs(sub))))))

    sD = {D: shell}
    sDR = {rg.DR: un.D_R}
    row("eq:Ikappa1", "I_kappa1 (in beta_kappa, other terms as printed)",
        fl.loops["kappa"], printed.beta_kappa_loop(printed.I_kappa1_printed()), sD)
    row("eq:Is", "I_kappa2 (beta_kappa with the corrected I_kappa1)",
        fl.loops["kappa"], printed.beta_kappa_loop(printed.I_kappa1_corrected()), sD)
    Ap = inverse_powers(fl.loops["p"], shell=shell)
    row("eq:Is", "I_p (literal coefficient)", Ap.get(4, 0) / PRE_P, printed.I_p(), {})
    row("BetaFunctions", "beta_p", fl.loops["p"], printed.beta_p_loop(), sD)
    row("BetaFunctions", "beta_Y", fl.loops["Y"], printed.beta_Y_loop(), sD)
    for name, printed_e in printed.RESCALING.items():
        row("BetaFunctions", f"rescaling exponent of {name}", fl.exponents[name],
            sp.sympify(printed_e, locals={"zeta_f": rg.zeta_f}), {})
    row("beta_kappaR", "-q d kappa_R/dq", un.flows["kappa"], printed.kappaR_flow_printed(), sDR)
    row("BetaFunctionsR", "-q d Y_R/dq", un.flows["Y"], printed.YR_flow(), sDR)
    row("BetaFunctionsR", "-q d p_R/dq (printed with p' on the left: erratum 3, notation)",
        un.flows["p"], printed.pR_flow(), sDR)
    return rows


def markdown(model: ShellModel, printed=None) -> str:
    fl, un, dl = rg.flow(model), rg.unrescaled(model), rg.dimensionless(model)
    shell = rg.kernel_on_shell(model)
    q = sp.Symbol("q", positive=True)
    L = [f"# Equations of the model `{model.name}` (derived)", ""]
    L += ["Written by `python -m derive --equations` from the declaration in derive/ (do not edit).",
          "Symbols: D = D(Λ) is the kernel on the shell, D_R = D_R(q); x = q/q_el, s = −ln x; "
          "k = κ_R/κ, P = p_R/p_c(0), y = Y_R/Y, d = D_R/(Y/R0²), "
          "T̄ = k_BT √γ/κ (Eqs. eq:barT, eq:DRq).", ""]
    if model.doc:
        L += [model.doc, ""]
    L += ["## Declaration", "", f"$$D(q) = {tex(model.kernel(q**2))}$$", "",
          "| coupling | power of q | runs | state / value |", "|---|---|---|---|"]
    for c in model.couplings:
        L.append(f"| ${tex(c.symbol)}$ | {c.degree} | {'yes' if c.runs else 'fixed'} | "
                 f"{'$' + c.state + '$' if c.runs else '$' + tex(c.value) + '$'} |")
    L += ["", f"Routing: {model.routing} (internal lines "
          f"{'k ± q/2' if model.routing == 'symmetric' else 'k and k + q'}); "
          f"frozen internal projector: {model.freeze_internal_projector}; "
          f"small-q expansion to O(q^{model.order}).", ""]
    if model.parameters:
        L += ["Parameters: " + "; ".join(f"`{pp.name}` ({pp.doc}, default {pp.default:g}, range "
                                         f"[{pp.lo:g}, {pp.hi:g}])" for pp in model.parameters), ""]
    L += ["## Rescaling (Eq. BetaFunctions)", "",
          f"ζ_f = {fl.zeta} (equal rescaling of the 2-, 3- and 4-point terms of {model.vertex_coupling}).", ""]
    L += [f"- e_{{{n}}} = ${tex(e)}$" for n, e in fl.exponents.items()]
    v = rg.vertex_consistency(model)
    L += ["", f"δ{model.vertex_coupling}/{model.vertex_coupling} per ds: 2-point ${tex(v['2pt'])}$, "
          f"3-point ${tex(v['3pt'])}$, 4-point ${tex(v['4pt'])}$ (checked equal).", ""]
    se = loops.self_energy(model)
    L += ["## Self energy δD(q)/ds = Σ c_n qⁿ", ""]
    L += [f"- c_{n} = ${tex(sp.collect(c, D))}$" for n, c in enumerate(se.total) if n % 2 == 0]
    if fl.discarded:
        L += ["", "Coefficients with no running coupling (truncated): "
              + ", ".join(f"q^{n}" for n in fl.discarded)]
    L += ["", "## Rescaled flow, fluctuation parts (Eqs. BetaFunctions, eq:Is)", "",
          "Each loop part as Σ_j A_j D^−j with D-free A_j (odd j ≥ 3 folded into j + 1 with D = D(Λ)). "
          "The split among the A_j is not unique (docs/errata.md); the comparison below is made on whole "
          "expressions.", ""]
    for c in model.running:
        A = inverse_powers(fl.loops[c.name], shell=shell)
        L.append(f"β_{c.name} = ${tex(fl.exponents[c.name])}\\,{tex(c.symbol)} + "
                 + " + ".join(f"\\frac{{{tex(a)}}}{{D^{{{j}}}}}" for j, a in A.items()) + "$")
        L.append("")
        if c.name == "kappa" and 4 in A and 6 in A:
            L += [f"- I_κ1 = A_4/({tex(PRE_KAPPA)}) = ${tex(sp.expand(A[4] / PRE_KAPPA))}$",
                  f"- I_κ2 = A_6/({tex(PRE_KAPPA)}) = ${tex(sp.expand(A[6] / PRE_KAPPA))}$", ""]
        if c.name == "p" and 4 in A:
            L += [f"- I_p = A_4/({tex(PRE_P)}) = ${tex(sp.expand(A[4] / PRE_P))}$", ""]
    L += ["## Unrescaled flow (Eq. BetaFunctionsR)", "", f"$D_R = {tex(un.D_R)}$", ""]
    for c in model.running:
        L += [f"−q d{c.name}_R/dq = ${tex(sp.collect(un.flows[c.name], rg.DR))}$", ""]
    L += ["## Dimensionless flow", "", f"$d = {tex(dl.d)}$", ""]
    for st, e in dl.flows.items():
        L += [f"d{st}/ds = ${tex(rg.collect_in_d(e))}$", ""]
    L += ["## Thresholds", ""]
    kn = rg.kn_threshold(model)
    L += [f"- Kosmrlj–Nelson type (double zero of D_R): p_c,R/p_c(0) = ${tex(kn)}$"
          + (" with u_dz = x*² the root of the stationarity condition (Newton's method)" if model.degree > 4 else ""),
          f"- classical (T = 0): p_c/p_c(0) = ${tex(rg.classical_pc_ratio(model))}$", ""]
    if printed is not None:
        L += ["## Against the printed forms", "",
              "Derived minus printed, as functions (D and D_R replaced by their definitions). "
              "A difference is an erratum (docs/errata.md).", "",
              "| equation | quantity | agrees | derived − printed |", "|---|---|---|---|"]
        for label, what, ok, d in compare_printed(model, printed):
            L.append(f"| {label} | {what} | {'yes' if ok else '**no**'} | {'' if ok else '$' + d + '$'} |")
        L.append("")
    return "\n".join(L)


def write_equations(model: ShellModel | None = None, out: Path | None = None, check: bool = False,
                    verbose: bool = True) -> int:
    from .models import BUILTIN, slug

    out = Path(out) if out is not None else EQUATIONS_DIR
    models = [model] if model is not None else [fn() for fn in BUILTIN.values()]
    stale = 0
    for m in models:
        name = slug(m.name)
        printed = _load_printed(PRINTED_FORMS) if m.name == "paper" and PRINTED_FORMS.exists() else None
        text = markdown(m, printed) + "\n"
        path = out / f"{name}.md"
        if check:
            if not path.exists() or path.read_text() != text:
                print(f"STALE: {path}")
                stale = 1
        else:
            written = write_if_changed(path, text)
            if verbose:
                print(f"{'wrote' if written else 'unchanged'} {path}")
    return stale
