"""The printed report (lmfit-like), the JSON record and the figure (data, both fits, residuals) of a fit."""

from __future__ import annotations

import numpy as np

from shellbuckle.infer import fit as _fit


def _pm(v, e):
    rel = f" ({100 * e / abs(v):.2g} %)" if v else ""
    return f"{v:.6g} +/- {e:.2g}{rel}"


def text(r, other=None) -> str:
    """The report of FitResult r; ``other``: the fit under the other theory, shown for comparison."""
    n = len(r.data.get("u2", r.data.get("p_c", [])))
    out = [f"[[Fit]] {r.kind}, {'theory' if r.kind == 'spectrum' else 'criterion'} {r.theory}",
           f"    points {n}, parameters {len(r.names)}, degrees of freedom {r.dof}",
           f"    chi-square {r.chi2:.6g}, reduced {r.chi2 / max(r.dof, 1):.4g}, p-value {r.pvalue:.3g} "
           f"(a fit is flagged no_fit below {_fit.P_THRESHOLD:g})",
           "    errors: the data's errors as known standard deviations (covariance not rescaled by chi^2)",
           "[[Estimates]]"]
    w = max(len(x) for x in r.names)
    for k in r.names:
        out.append(f"    {k:<{w}s} = {_pm(r.estimates[k], r.errors[k])} {r.units.get(k, '')}")
    out.append("[[Correlations]]")
    for i in range(len(r.names)):
        for j in range(i + 1, len(r.names)):
            out.append(f"    C({r.names[i]}, {r.names[j]}) = {r.correlation[i, j]:+.4f}")
    out.append("[[Directions]] (eigenvectors of the Fisher matrix, smallest eigenvalue first; sd along each)")
    for d in r.directions:
        comb = " ".join(f"{c:+.3f} {co}" for c, co in zip(d["vector"].values(), d["coordinates"]))
        out.append(f"    {comb}: sd {d['sd']:.3g}" + ("   UNIDENTIFIED" if d["unidentified"] else ""))
    p = r.posterior
    if p:
        extra = f" (seed {p['seed']}, {p['walkers']} walkers x {p['steps']} steps, acceptance " \
                f"{p['acceptance']:.2f})" if p["method"] == "emcee" else " (Gaussian in ln of the moduli)"
        out.append(f"[[Posterior]] {p['method']}{extra}: median [16 %, 84 %]")
        for k in r.names:
            out.append(f"    {k:<{w}s} {p[k]['median']:.6g} [{p[k]['lo']:.6g}, {p[k]['hi']:.6g}]")
    if other is not None:
        out.append(f"[[Compare]] {other.theory}: chi-square {other.chi2:.6g}, p-value {other.pvalue:.3g}")
        for k in r.names:
            ratio = other.estimates[k] / r.estimates[k] - 1 if r.estimates[k] else float("nan")
            out.append(f"    {k:<{w}s} = {_pm(other.estimates[k], other.errors[k])}   ({other.theory}/{r.theory} - 1 "
                       f"= {ratio:+.4f})")
    out.append(f"[[Jacobian]] {r.jacobian}")
    for note in r.notes:
        out.append(f"note: {note}")
    out.append("flags: " + (", ".join(f"{f} ({_fit.FLAGS[f][1]})" for f in r.flags) if r.flags else "none"))
    return "\n".join(out)


def record(r, other=None) -> dict:
    rec = r.as_dict()
    rec["exit_code"] = _fit.exit_code(r.flags)
    if other is not None:
        rec["compare"] = {k: other.as_dict()[k] for k in ("theory", "estimates", "errors", "chi2", "dof", "pvalue",
                                                           "flags")}
    return rec


def figure(r, other=None, title: str = ""):
    """Data with errors, the fit(s) at the data, and the normalised residuals (a matplotlib Figure)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 6.0))
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    if r.kind == "spectrum":
        x, y, e, xl, yl = r.data["l"], r.data["u2"], r.data["u2_err"], "mode l", "<f_lm^2>"
        ax.set_yscale("log")
    else:
        x, y, e = r.data["R0"], r.data["p_c"], r.data["p_c_err"]
        if np.ptp(x) == 0:
            x = r.data["kT"]
            xl = "kB T"
        else:
            xl = "R0"
        yl = "p_c"
    x, y, e = (np.asarray(v, float) for v in (x, y, e))
    order = np.argsort(x)
    ax.errorbar(x, y, yerr=e, fmt="o", ms=3, color="k", label="data")
    for res, style in ((r, "-"), (other, "--")):
        if res is None or len(res.fitted) != len(y):  # the other fit on other points is not drawn
            continue
        lab = f"{res.theory} (chi2/dof = {res.chi2:.3g}/{res.dof})"
        ax.plot(x[order], np.asarray(res.fitted)[order], style, label=lab)
        axr.plot(x, (np.asarray(res.fitted) - y) / e, "o" if style == "-" else "s", ms=3, label=res.theory)
    axr.axhline(0.0, color="0.5", lw=0.8)
    ax.set_ylabel(yl)
    axr.set_ylabel("(fit - data)/error")
    axr.set_xlabel(xl)
    ax.legend(fontsize=8)
    ax.set_title(title or f"shellbuckle infer {r.kind}", fontsize=9)
    fig.tight_layout()
    return fig
