"""The `shellbuckle` command line.

    shellbuckle pc --tbar 1 --gamma 1e8 --criterion dr --json
    shellbuckle flow --tbar 1 --gamma 1e8 --p-ratio 0.7 --csv flow.csv
    shellbuckle curve --out curves/            (Figs. pcs, non-universal, lengthscale, pTJump)
    shellbuckle accuracy                       (work-precision table)
    shellbuckle bench [rg|sweep|shell3d]       (speed: against the lambdify + solve_ivp baseline, sweeps, 3D)
    shellbuckle run [SCENE.toml]               (the main job)
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys

from shellbuckle import __version__, errors, formats, params, validity
from shellbuckle.cli import boundary, options


def _accuracy_args(p):
    g = p.add_argument_group("accuracy")
    options.add_argument(g, "--rtol", default=1e-10, help="DOP853 relative tolerance")
    options.add_argument(g, "--atol", default=1e-12, help="DOP853 absolute tolerance")
    options.add_argument(g, "--dr-threshold", default=1e-3, help="D_R/m at which the D_R criterion fires")
    options.add_argument(g, "--p-tol", default=1e-10, help="tolerance of p_c/p_c(0)")
    options.add_argument(g, "--cutoff-factor", default=100.0, help="Lambda = factor * max(q_el, q_th)")
    g.add_argument("--dr-extrapolate", action="store_true",
                   help="D_R criterion: extrapolate the threshold to 0 (thresholds t and t/10)")
    g.add_argument("--dr-method", choices=("limit", "threshold", "extrapolate"), default="limit",
                   help="D_R criterion: threshold -> 0 limit with an error estimate (default), "
                        "the root at --dr-threshold, or the old two-threshold extrapolation")


def _accuracy(a):
    from shellbuckle.rg.flow import Accuracy

    return Accuracy(rtol=a.rtol, atol=a.atol, dr_threshold=a.dr_threshold, p_tol=a.p_tol,
                    cutoff_factor=a.cutoff_factor, dr_extrapolate=getattr(a, "dr_extrapolate", False),
                    dr_method=getattr(a, "dr_method", "limit"))


def _num(v, fmt):
    """A number for text output; never nan or inf (those print as 'n/a')."""
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    return format(v, fmt) if math.isfinite(v) else "n/a"


def print_json(obj, **kw) -> None:
    print(json.dumps(formats.json_safe(obj), allow_nan=False, **kw))


def model_line(keys: dict) -> str:
    """'model tension (tension=0.5; classical p_c/p_c(0) = 1.5)' of a record's model keys."""
    ps = ", ".join(f"{k}={v:g}" for k, v in keys.get("model_params", {}).items())
    return f"model {keys['model']} ({ps or 'no parameters'}; classical p_c/p_c(0) = {keys['classical_pc_ratio']:.10g})"


def cmd_pc(a) -> int:
    from shellbuckle.api import pc_record
    from shellbuckle.models import parse_sets

    rec = pc_record(
        a.criterion, a.tbar, a.gamma, nu=a.nu, ln_time_ratio=a.ln_time_ratio, accuracy=_accuracy(a),
        barrier_model=a.barrier_model, model=a.model, model_params=parse_sets(a.set),
    )
    rec.setdefault("model", "paper")
    rec.setdefault("model_params", {})
    code = validity.exit_code_of(rec["flags"], a.best_effort, rec["pc_ratio"] is not None)
    if a.json:
        print_json(rec, sort_keys=True)
    else:
        pc = rec["pc_ratio"]
        bad = [f for f in rec["flags"] if f in validity.UNTRUSTED_FLAGS]
        shown = "none" if pc is None else _num(pc, ".10f")
        if bad and pc is not None:
            shown += f"   (NOT TRUSTED: {', '.join(bad)})"
        print(f"criterion        {rec['criterion']}")
        print(f"Tbar, gamma      {_num(rec['tbar'], 'g')}, {_num(rec['gamma'], 'g')}")
        print(f"p_c(T)/p_c(0)    {shown}")
        for key in ("q_star_over_q_el", "l_star_over_l_el", "l_star_over_R0"):
            print(f"{key:<16s} {_num(rec[key], '.10g')}")
        print(f"{'converged':<16s} {rec['converged']}")
        print(f"{'flags':<16s} {', '.join(rec['flags']) or '-'}")
        for key in ("windows", "method", "pc_error_estimate", "pc_threshold", "flows", "nfev", "seconds", "note"):
            if key in rec and rec[key] not in ("", None, []):
                v = rec[key]
                fmt = ".10g" if key == "pc_threshold" else ".3g"
                print(f"{key:<16s} {_num(v, fmt) if isinstance(v, float) else formats.json_safe(v)}")
        if bad:
            print(f"validity         NOT TRUSTED ({', '.join(bad)}): exit code {code}"
                  + ("" if a.best_effort else "; --best-effort to accept it"))
    if code:
        bad = ", ".join(f for f in rec["flags"] if f in validity.UNTRUSTED_FLAGS)
        print(f"shellbuckle pc: the answer is not trusted ({bad}); exit {code}, --best-effort to accept it "
              "(docs/reference/errors.md)", file=sys.stderr)
    return code


def cmd_flow(a) -> int:
    from shellbuckle.api import flow

    model, model_params = options.model_choice(a)
    tr = flow(a.tbar, a.gamma, a.p_ratio, _accuracy(a), stop_at_buckling=not a.through, model=model,
              params=model_params)
    rows = list(zip(tr.x, tr.k, tr.P, tr.y, tr.d))
    header = "q_over_q_el,kappa_R_over_kappa,p_R_over_p_c,Y_R_over_Y,D_R_over_Y_R0m2"
    lines = [header] + [",".join(formats.csv_cell(float(v)) for v in r) for r in rows]
    if tr.model:  # a model's flow names it (a comment line, before the header; the paper's CSV is unchanged)
        lines.insert(0, "# " + model_line(tr.model))
    empty = sum(1 for r in rows if not all(math.isfinite(float(v)) for v in r))
    st = tr.summary.status
    if a.csv:
        with errors.naming(a.csv, "--csv"), open(a.csv, "w") as fh:
            fh.write("\n".join(lines) + "\n")
        print(f"wrote {len(lines) - 1} points to {a.csv}; status {st}, {tr.summary.nfev} evaluations")
    else:
        print("\n".join(lines))
    if a.plot:
        from shellbuckle import plots

        f = plots.save(plots.flow_figure(tr, a.tbar, a.gamma, name="shellbuckle flow", extra=f"p/p_c(0) = {a.p_ratio:g}"),
                       a.plot, a.format)
        print(f"wrote {f}", file=sys.stderr if not a.csv else sys.stdout)
    if empty:
        print(f"shellbuckle flow: note: {empty} rows have empty cells where the flow is not finite (status {st})",
              file=sys.stderr)
    if st in ("max_steps", "failed"):
        print(f"shellbuckle flow: the flow ended with status {st!r} (not converged)"
              + ("" if a.best_effort else "; --best-effort to accept it"), file=sys.stderr)
        return errors.EXIT_OK if a.best_effort else errors.EXIT_NUMERICAL
    return errors.EXIT_OK


def cmd_ranges(a) -> int:
    """The table of allowed parameter ranges and the exit codes."""
    print(params.ranges_table())
    print()
    for code, what in sorted(errors.EXIT_CODES.items()):
        print(f"exit {code:<4d} {what}")
    return 0


GLOBAL_FLAGS = options.GLOBAL_FLAGS


def _sub(name, module):
    """Subcommands living in other modules register themselves through add_cli."""
    try:
        mod = importlib.import_module(f"shellbuckle.{module}")
    except ImportError:
        return None
    return getattr(mod, "add_cli", None)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``command`` (a subcommand name) only the modules that command
    needs are imported (start-up: `pc --criterion activation` must not load numba)."""
    ap = options.OneLineParser(
        prog="shellbuckle", description="Buckling of thermally fluctuating spherical shells",
        epilog="exit codes: " + "; ".join(f"{c} {w.split(':')[0]}" for c, w in sorted(errors.EXIT_CODES.items()))
        + " (docs/reference/errors.md; `shellbuckle ranges` lists every parameter's allowed range)",
    )
    ap.add_argument("--version", action="version", version=f"shellbuckle {__version__}")
    for flag, what in GLOBAL_FLAGS.items():  # handled by main() anywhere on the line
        ap.add_argument(flag, action="store_true", help=what + " (also after the subcommand)")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("pc", help="critical pressure p_c(T)/p_c(0) under a criterion")
    options.add_argument(p, "--tbar", required=True, help="Tbar = kB T sqrt(gamma)/kappa")
    options.add_argument(p, "--gamma", default=1e8, help="Foeppl-von Karman number")
    p.add_argument(
        "--criterion", default="dr",
        choices=list(params.ALL_CRITERIA),
    )
    options.add_argument(p, "--nu", default=1.0 / 3.0, help="Poisson ratio (activation)")
    options.add_argument(p, "--ln-time-ratio", default=1.0, help="ln(t_exp/tau)")
    p.add_argument("--barrier-model", default="num", choices=list(params.FIT_MODELS))
    p.add_argument("--json", action="store_true", help="print one JSON object")
    options.add_model_args(p)
    _accuracy_args(p)
    p.set_defaults(func=cmd_pc)

    p = sub.add_parser("flow", help="one renormalized flow kappa_R, p_R, Y_R, D_R over q (CSV)")
    options.add_argument(p, "--tbar", required=True, help="Tbar = kB T sqrt(gamma)/kappa")
    options.add_argument(p, "--gamma", default=1e8, help="Foeppl-von Karman number")
    options.add_argument(p, "--p-ratio", required=True, help="bare p/p_c(0)")
    p.add_argument("--csv", help="write CSV here (default: stdout)")
    p.add_argument("--through", action="store_true", help="do not stop where D_R reaches the threshold")
    p.add_argument("--plot", metavar="FILE", help="write a figure (PNG, or SVG by suffix or --format; shellbuckle[plot])")
    p.add_argument("--format", choices=("png", "svg"), default=None, help="figure format (default: from the suffix)")
    options.add_model_args(p)
    _accuracy_args(p)
    p.set_defaults(func=cmd_flow)

    p = sub.add_parser("ranges", help="the allowed range of every parameter, and the exit codes")
    p.set_defaults(func=cmd_ranges)

    modules = (
        ("curve", "cli.figures"),
        ("accuracy", "cli.accuracy"),
        ("bench", "cli.bench"),
        ("run", "cli.scenes"),
        ("barrier", "cli.barrier"),
        ("combined-delta", "cli.combined"),
        ("shapes", "cli.shapes"),
        ("sweep", "cli.sweep"),
        ("models", "cli.models"),
        ("simulate", "cli.simulate"),
        ("infer", "cli.infer"),
    )
    known = {"pc", "flow"} | {n for n, _ in modules}
    for name, module in modules:
        if command in known and command != name:
            continue  # another known subcommand: do not import this one's module (start-up)
        add = _sub(name, module)
        if add is not None:
            add(sub)
    for p in sub.choices.values():  # the one table of ranges, also for options declared as plain float/int
        options.apply_table(p)
    return ap


OUTPUT_FILES = {"flow": ("csv", "plot"), "barrier": ("plot",), "infer": ("plot",)}  # checked before the work starts


def _check_parsed(ap, a) -> None:
    """Every ranged option once more after parsing (argparse skips the type of "--flag=--"), and the
    output files of OUTPUT_FILES before any work."""
    for dest in OUTPUT_FILES.get(a.command, ()):
        if getattr(a, dest, None):
            formats.check_output_file(getattr(a, dest), "--" + dest)
    sub = next(x for x in ap._actions if isinstance(x, argparse._SubParsersAction)).choices.get(a.command)
    for act in sub._actions if sub is not None else ():
        r = getattr(act.type, "range", None)
        v = getattr(a, act.dest, None)
        if r is not None and v is not None:
            r.check(v, act.option_strings[-1] if act.option_strings else act.dest,
                    shown=repr(v) if not isinstance(v, list) else "(no value)")


def main(argv=None) -> int:
    """Run one command; every failure becomes one line on stderr and a documented exit code (docs/reference/errors.md).

    Catches everything for every subcommand, also those registered through add_cli."""
    argv = list(sys.argv[1:] if argv is None else argv)
    argv, debug, best_effort = options.split_global_flags(argv)
    command = next((x for x in argv if not x.startswith("-")), "")

    def run():
        ap = build_parser(command or None)
        a = ap.parse_args(argv)
        a.debug, a.best_effort = debug, best_effort
        _check_parsed(ap, a)
        return a.func(a)

    return boundary.run_boundary(command, run, debug)


if __name__ == "__main__":
    sys.exit(main())
