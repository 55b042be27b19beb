"""The text of a scene's result: format_table (the table `shellbuckle run` prints); nothing here prints."""

from __future__ import annotations

import math

from shellbuckle import errors, validity


def _g(v, fmt=".4g", none="-"):
    if v is None:
        return none
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"  # never print nan or inf as a number
    return format(v, fmt)


def format_table(res) -> str:
    """A readable summary of one scene's result (a SceneResult): its parameters, one table per kind of row that
    it computed, the cost, the validity, its assumptions and warnings."""
    wants = set(res.outputs)
    out = _parameter_lines(res)
    if res.critical_pressures:
        out += _pc_lines(res.critical_pressures, wants)
    if res.barriers:
        out += _barrier_lines(res.barriers, wants)
    if res.flows:
        out += _flow_lines(res.flows)
    out += _cost_lines(res.cost) + _validity_lines(res)
    out += [f"   assumption      {a}" for a in res.assumptions]
    out += [f"   warning         {w}" for w in res.warnings]
    return "\n".join(out)


def _parameter_lines(res) -> list:
    """The scene's name, file, shell, Tbar and gamma, p_c(0) and l_el, ln(t_exp/tau)."""
    p = res.parameters
    out = [f"== {res.name}" + (f": {res.description}" if res.description else "") + " =="]
    if res.source:
        out.append(f"   scene file      {res.source}")
    if p["kappa_J"] is not None:
        line = f"   shell           kappa = {_g(p['kappa_J'])} J"
        if p["kappa_over_kT"] is not None:
            line += f" ({_g(p['kappa_over_kT'])} kT)"
        line += f", Y = {_g(p['Y_N_per_m'])} N/m, R0 = {_g(p['R0_m'])} m, nu = {_g(p['nu'])}"
        if p["E_Pa"] is not None:
            line += f"   [E = {_g(p['E_Pa'])} Pa, h = {_g(p['h_m'])} m]"
        out.append(line)
    else:
        out.append(f"   shell           dimensionless, nu = {_g(p['nu'])}")
    line = f"   Tbar, gamma     Tbar = {_g(p['tbar'])}, gamma = {_g(p['gamma'])}"
    if p["temperature_K"] is not None:
        line += f"   (T = {_g(p['temperature_K'])} K"
        if p["tbar_scaling_kTR0_over_Eh4"] is not None:
            line += f"; scaling kT R0/(E h^4) = {_g(p['tbar_scaling_kTR0_over_Eh4'])}"
        line += ")"
    out.append(line)
    if p["pc0_Pa"] is not None:
        out.append(f"   p_c(0), l_el    p_c(0) = {_g(p['pc0_Pa'])} Pa, l_el = {_g(p['l_el_m'])} m "
                   f"(l_el/R0 = {_g(p['l_el_over_R0'])})")
    out.append(f"   ln(t_exp/tau)   {_g(p['ln_time_ratio'])}")
    return out


def _pc_lines(entries, wants: set) -> list:
    cols = ["effect", "criterion", "p_c [Pa]", "p_c/p_c(0)"]
    if "q_star" in wants:
        cols += ["q*/q_el", "q* [1/m]"]
    if "l_star" in wants:
        cols += ["l*/l_el", "l* [m]", "l*/R0"]
    cols += ["flows", "seconds", "flags/note"]
    rows = []
    for e in entries:
        r = [e.effect, e.criterion + (f" ({e.barrier_model})" if e.effect == "combination" else ""),
             _g(e.pc_Pa), _g(e.pc_ratio, ".6f")]
        if "q_star" in wants:
            r += [_g(e.q_star_over_q_el), _g(e.q_star_per_m)]
        if "l_star" in wants:
            r += [_g(e.l_star_over_l_el), _g(e.l_star_m), _g(e.l_star_over_R0)]
        r += [str(e.flows), f"{e.seconds:.2f}", _flags_note(e)]
        rows.append(r)
    return ["   critical pressures"] + _columns(cols, rows)


def _barrier_lines(entries, wants: set) -> list:
    cols = ["model", "p [Pa]", "p/p_c(0)"]
    if "barrier" in wants:
        cols += ["F_B/(Y R0^2)", "F_B/kT", "F_B [J]"]
    if "kramers_time" in wants:
        cols += ["t_B/tau", "t_B [s]", "t_B <= t_exp"]
    rows = []
    for b in entries:
        r = [b.model, _g(b.pressure_Pa), _g(b.p_ratio)]
        if "barrier" in wants:
            r += [_g(b.F_B_over_YR0sq), _g(b.F_B_over_kT), _g(b.F_B_J)]
        if "kramers_time" in wants:
            tr = _g(b.kramers_time_ratio) if b.kramers_time_ratio not in (None, math.inf) else (
                f"e^{b.ln_kramers_time_ratio:.4g}" if b.ln_kramers_time_ratio is not None else "-")
            r += [tr, _g(b.kramers_time_s), _g(b.buckles_within_t_exp)]
        r.append(_flags_note(b))
        rows.append(r)
    return ["   barrier at the scene pressure(s)"] + _columns(cols + ["flags/note"], rows)


def _flow_lines(entries) -> list:
    cols = ["p/p_c(0)", "status", "buckled", "q_end/q_el", "kappa_R/kappa", "Y_R/Y", "p_R/p_c(0)", "min D_R/m",
            "flags"]
    rows = [[_g(f.p_ratio), f.status, _g(f.buckled), _g(f.q_end_over_q_el), _g(f.kappa_R_over_kappa),
             _g(f.Y_R_over_Y), _g(f.p_R_over_pc0), _g(f.min_DR_margin), _flags_note(f)] for f in entries]
    return ["   renormalized flow at the scene pressure(s) (values at the end of the flow)"] + _columns(cols, rows)


def _cost_lines(c) -> list:
    return [f"   cost            {c.flows} flows, {c.rhs_evaluations} RHS evaluations, {c.barrier_evaluations} barrier "
            f"evaluations, {c.activation_solves} activation solves, {c.simulated_barriers} simulated barriers, "
            f"{c.saddle_barriers} saddle searches ({c.saddle_seconds:.1f} s), "
            f"{c.simulated_steps} simulated steps, {c.seconds:.2f} s"]


def _validity_lines(res) -> list:
    """NOT TRUSTED with the rows and their untrusted flags, each flag explained once; or that all are trusted."""
    bad = res.untrusted()
    if not bad:
        return ["   validity        every answer is trusted (no untrusted flag)"]
    out = ["   validity        NOT TRUSTED: " + "; ".join(f"{lbl} ({', '.join(f)})" for lbl, f in bad)]
    for f in sorted({f for _, fl in bad for f in fl}):
        doc = validity.FLAGS[f].doc
        if f == "paper_component":
            doc += f" (here: the model {res.parameters['model']!r})"
        out.append(f"     {f}: {doc}")
    return out


def run_messages(results, code: int, best_effort: bool) -> list:
    """The lines `shellbuckle run` writes to stderr after the scenes: the rows not trusted, by the exit code they
    ask for (3 not converged or no answer, 5 outside validity), and the exit code."""
    kinds = {errors.EXIT_NUMERICAL: "not converged or no answer", errors.EXIT_OUTSIDE_VALIDITY: "outside validity"}
    out = []
    for k, what in kinds.items():
        rows = [f"{r.name}: {lbl} ({', '.join(f)})" for r in results for lbl, f in r.untrusted()
                if validity.exit_code_of(f) == k]
        if rows:
            out.append(f"shellbuckle run: {what}: {'; '.join(rows)}")
    if any(r.untrusted() for r in results):
        out.append(f"shellbuckle run: answers not trusted; exit {code}"
                   + ("" if best_effort else ", --best-effort to accept them") + " (docs/reference/errors.md)")
    return out


def _flags_note(e) -> str:
    """The flags/note cell: NOT TRUSTED first (with the untrusted flags), then the informative ones, the note."""
    bad = validity.untrusted(e.flags)
    info = [f for f in e.flags if f not in bad]
    return ", ".join(filter(None, [f"NOT TRUSTED ({', '.join(bad)})" if bad else "", ", ".join(info),
                                   getattr(e, "note", "")]))


def _columns(cols, rows, indent="     "):
    n = max(len(cols), *(len(r) for r in rows))
    cols = cols + [""] * (n - len(cols))
    widths = [max(len(str(x[i])) if i < len(x) else 0 for x in [cols] + rows) for i in range(n)]

    def fmt(r):
        return indent + "  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip()

    return [fmt(cols)] + [fmt(r) for r in rows]
