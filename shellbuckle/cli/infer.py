"""The `infer` command: moduli from measurements (issue 24; shellbuckle.infer).

    shellbuckle infer spectrum FILE [--theory renormalized|bare] [--model paper|tension] [--json] [--plot F]
    shellbuckle infer buckling FILE [--criterion kn|dr|activation|combined-dr|combined-kn] [--material]

Both fit under the chosen theory and, for comparison, the other one (spectrum: bare against renormalized;
buckling: the criterion at T against the classical p_c(0) is not a fit, so only the criterion is fitted).
Exit 0 for a trusted fit, 2 for bad input (a missing column, a negative variance, units that do not fit,
too few points), 5 for a flagged fit (no_fit: the chi^2 p-value is below shellbuckle.infer.P_THRESHOLD;
solver_untrusted); --best-effort exits 0 with the flags printed.
"""

from __future__ import annotations

import sys

from shellbuckle.cli import options
from shellbuckle.errors import InputError


def _sets(text: str | None, what: str) -> dict:
    """'kappa=1e-19,Y=2e-5' -> {name: float}."""
    out = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        name, eq, val = part.partition("=")
        try:
            out[name.strip()] = float(val)
        except ValueError:
            raise InputError(f"{what} {part!r}: must be NAME=NUMBER[,NAME=NUMBER]") from None
        if not eq:
            raise InputError(f"{what} {part!r}: must be NAME=NUMBER")
    return out


def _bounds(text: str | None) -> dict:
    out = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        name, _, rng = part.partition("=")
        lo, colon, hi = rng.partition(":")
        try:
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise InputError(f"--bounds {part!r}: must be NAME=LO:HI (e.g. kappa=1e-20:1e-18)") from None
        if not colon:
            raise InputError(f"--bounds {part!r}: must be NAME=LO:HI")
    return out


def _finish(a, main, other, title) -> int:
    from shellbuckle.cli import print_json
    from shellbuckle.infer import fit, report

    code = fit.exit_code(main.flags, a.best_effort)
    if a.plot:
        from shellbuckle import plots

        f = plots.save(report.figure(main, other, title), a.plot, a.format)
        print(f"wrote {f}", file=sys.stderr)
    if a.json:
        print_json(report.record(main, other), sort_keys=True)
    else:
        print(report.text(main, other))
    if fit.exit_code(main.flags):
        print(f"shellbuckle infer {a.kind}: the fit is flagged ({', '.join(main.flags)}); exit "
              f"{fit.exit_code(main.flags)}" + (", accepted by --best-effort" if a.best_effort else
                                                ", --best-effort to accept it"), file=sys.stderr)
    return code


def cmd_spectrum(a) -> int:
    from shellbuckle.infer import spectrum_fit as sp

    conditions = {k: getattr(a, k) for k in ("kT", "temperature", "R0", "pressure", "nu") if getattr(a, k) is not None}
    d = sp.read(a.file, lmin=a.lmin, lmax=a.lmax, **conditions)
    other_theory = "bare" if a.theory == "renormalized" else "renormalized"
    kw = dict(model=a.model, kernel=a.kernel, start=_sets(a.start, "--start"), bounds=_bounds(a.bounds))
    main = sp.spectrum(d, theory=a.theory, posterior=a.posterior, seed=a.seed, **kw)
    other = sp.spectrum(sp.read(a.file, lmin=a.lmin, lmax=a.lmax, **conditions), theory=other_theory, **kw)
    return _finish(a, main, other, f"shellbuckle infer spectrum {a.file}")


def cmd_buckling(a) -> int:
    from shellbuckle.infer import buckling_fit as bk

    conditions = {k: getattr(a, k) for k in ("R0", "temperature", "kT", "nu", "ln_time_ratio")
                  if getattr(a, k) is not None}
    model, params = options.model_choice(a)
    main = bk.buckling(a.file, criterion=a.criterion, material=a.material, start=_sets(a.start, "--start") or None,
                       bounds=_bounds(a.bounds), posterior=a.posterior, seed=a.seed, shell_model=model,
                       model_params=params, **conditions)
    return _finish(a, main, None, f"shellbuckle infer buckling {a.file} ({a.criterion})")


def _common(p) -> None:
    p.add_argument("file", help="the measurement CSV (format: shellbuckle/infer/data.py)")
    p.add_argument("--start", help="starting values NAME=VALUE[,NAME=VALUE] (default: a linear fit or a scan)")
    p.add_argument("--bounds", help="bounds NAME=LO:HI[,...] (default: moduli > 0)")
    p.add_argument("--posterior", choices=("laplace", "emcee"), default="laplace",
                   help="Laplace (Gaussian at the optimum, default) or emcee (shellbuckle[infer])")
    p.add_argument("--seed", type=int, default=0, help="seed of the emcee posterior")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE", help="write a figure: data, both fits, residuals (shellbuckle[plot])")
    p.add_argument("--format", choices=("png", "svg"), default=None, help="figure format (default: from the suffix)")


def add_cli(sub) -> None:
    p = sub.add_parser("infer", help="moduli kappa, Y (sigma) from a fluctuation spectrum or buckling pressures")
    inner = p.add_subparsers(dest="kind", required=True)
    s = inner.add_parser("spectrum", help="fit kappa, Y (and sigma) to <f_lm^2>(l)")
    _common(s)
    s.add_argument("--theory", choices=("renormalized", "bare"), default="renormalized")
    s.add_argument("--model", choices=("paper", "tension"), default="paper", help="tension: also fit sigma")
    s.add_argument("--kernel", choices=("sphere", "shallow"), default="sphere",
                   help="the sphere's thin-shell kernel (default) or the shallow-shell kernel of the RG")
    for name, what in (("kT", "kB T (number in the file's units, or with a unit: '4.3e-21 J')"),
                       ("temperature", "temperature with a unit ('310 K')"), ("R0", "radius"),
                       ("pressure", "bare pressure (default 0)"), ("nu", "Poisson ratio (sphere kernel)")):
        s.add_argument("--" + name.replace("_", "-"), dest=name, help=what + "; overrides the file's header")
    s.add_argument("--lmin", type=int, default=None, help="smallest mode fitted (renormalized: >= 3)")
    s.add_argument("--lmax", type=int, default=None, help="largest mode fitted")
    s.set_defaults(func=cmd_spectrum)
    b = inner.add_parser("buckling", help="fit kappa, Y (or E, h) to buckling pressures p_c(R0, T)")
    _common(b)
    b.add_argument("--criterion", choices=("dr", "kn", "activation", "combined-dr", "combined-kn"), default="kn")
    b.add_argument("--material", action="store_true", help="fit E and h (kappa = E h^3/(12(1-nu^2)), Y = E h)")
    for name, what in (("R0", "radius (if not a column)"), ("temperature", "temperature (if not a column)"),
                       ("kT", "kB T (if not a column)"), ("nu", "Poisson ratio"),
                       ("ln_time_ratio", "ln(t_exp/tau) (activation, combined)")):
        b.add_argument("--" + name.replace("_", "-"), dest=name, help=what + "; overrides the file's header")
    options.add_model_args(b)
    b.set_defaults(func=cmd_buckling)
