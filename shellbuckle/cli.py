"""The `shellbuckle` command line.

    shellbuckle pc --tbar 1 --gamma 1e8 --criterion dr --json
    shellbuckle flow --tbar 1 --gamma 1e8 --p-ratio 0.7 --csv flow.csv
    shellbuckle curve --out curves/            (Figs. pcs, non-universal, lengthscale, pTJump)
    shellbuckle accuracy                       (work-precision table)
    shellbuckle bench                          (speed against the lambdify + solve_ivp baseline)
    shellbuckle run [SCENE.toml]               (the main job)
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys

from . import __version__


def _positive_float(name):
    def conv(s):
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"--{name} = {s!r} is not a number") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"--{name} = {s!r} must be finite")
        return v

    return conv


def _accuracy_args(p):
    g = p.add_argument_group("accuracy")
    g.add_argument("--rtol", type=float, default=1e-10, help="DOP853 relative tolerance (default 1e-10)")
    g.add_argument("--atol", type=float, default=1e-12, help="DOP853 absolute tolerance (default 1e-12)")
    g.add_argument("--dr-threshold", type=float, default=1e-3, help="D_R/m at which the D_R criterion fires")
    g.add_argument("--p-tol", type=float, default=1e-10, help="tolerance of p_c/p_c(0) (default 1e-10)")
    g.add_argument("--cutoff-factor", type=float, default=100.0, help="Lambda = factor * max(q_el, q_th)")
    g.add_argument("--dr-extrapolate", action="store_true",
                   help="D_R criterion: extrapolate the threshold to 0 (thresholds t and t/10)")


def _accuracy(a):
    from shellbuckle.rg.flow import Accuracy

    return Accuracy(rtol=a.rtol, atol=a.atol, dr_threshold=a.dr_threshold, p_tol=a.p_tol,
                    cutoff_factor=a.cutoff_factor, dr_extrapolate=getattr(a, "dr_extrapolate", False))


def cmd_pc(a) -> int:
    from shellbuckle.api import pc_record

    rec = pc_record(
        a.criterion, a.tbar, a.gamma, nu=a.nu, ln_time_ratio=a.ln_time_ratio, accuracy=_accuracy(a),
        barrier_model=a.barrier_model,
    )
    if a.json:
        print(json.dumps(rec, sort_keys=True))
    else:
        pc = rec["pc_ratio"]
        print(f"criterion        {rec['criterion']}")
        print(f"Tbar, gamma      {rec['tbar']:g}, {rec['gamma']:g}")
        print(f"p_c(T)/p_c(0)    {pc if pc is None else f'{pc:.10f}'}")
        for key in ("q_star_over_q_el", "l_star_over_l_el", "l_star_over_R0", "boundary"):
            print(f"{key:<16s} {rec[key]}")
        for key in ("non_interval", "windows", "flows", "nfev", "seconds", "note"):
            if key in rec and rec[key] not in ("", None):
                print(f"{key:<16s} {rec[key]}")
    return 0 if rec["pc_ratio"] is not None else 2


def cmd_flow(a) -> int:
    from shellbuckle.rg.flow import renormalized_flow

    tr = renormalized_flow(a.tbar, a.gamma, a.p_ratio, _accuracy(a), stop_at_buckling=not a.through)
    rows = zip(tr.x, tr.k, tr.P, tr.y, tr.d)
    header = "q_over_q_el,kappa_R_over_kappa,p_R_over_p_c,Y_R_over_Y,D_R_over_Y_R0m2"
    lines = [header] + [",".join(repr(float(v)) for v in r) for r in rows]
    if a.csv:
        with open(a.csv, "w") as fh:
            fh.write("\n".join(lines) + "\n")
        print(f"wrote {len(lines) - 1} points to {a.csv}; status {tr.summary.status}, {tr.summary.nfev} evaluations")
    else:
        print("\n".join(lines))
    return 0


def _sub(name, module):
    """Subcommands living in other modules register themselves through add_cli."""
    try:
        mod = importlib.import_module(f"shellbuckle.{module}")
    except ImportError:
        return None
    return getattr(mod, "add_cli", None)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="shellbuckle", description="Buckling of thermally fluctuating spherical shells")
    ap.add_argument("--version", action="version", version=f"shellbuckle {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("pc", help="critical pressure p_c(T)/p_c(0) under a criterion")
    p.add_argument("--tbar", type=_positive_float("tbar"), required=True, help="Tbar = kB T sqrt(gamma)/kappa")
    p.add_argument("--gamma", type=_positive_float("gamma"), default=1e8, help="Foeppl-von Karman number")
    p.add_argument(
        "--criterion", default="dr",
        choices=["dr", "kn", "kappa", "activation", "combined-dr", "combined-kn"],
    )
    p.add_argument("--nu", type=_positive_float("nu"), default=1.0 / 3.0, help="Poisson ratio (activation)")
    p.add_argument("--ln-time-ratio", type=_positive_float("ln-time-ratio"), default=1.0, help="ln(t_exp/tau)")
    p.add_argument("--barrier-model", default="num", choices=["num", "app", "pogorelov"])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _accuracy_args(p)
    p.set_defaults(func=cmd_pc)

    p = sub.add_parser("flow", help="one renormalized flow kappa_R, p_R, Y_R, D_R over q (CSV)")
    p.add_argument("--tbar", type=_positive_float("tbar"), required=True)
    p.add_argument("--gamma", type=_positive_float("gamma"), default=1e8)
    p.add_argument("--p-ratio", type=_positive_float("p-ratio"), required=True, help="bare p/p_c(0)")
    p.add_argument("--csv", help="write CSV here (default: stdout)")
    p.add_argument("--through", action="store_true", help="do not stop where D_R reaches the threshold")
    _accuracy_args(p)
    p.set_defaults(func=cmd_flow)

    for name, module in (
        ("curve", "figures"),
        ("accuracy", "rg.accuracy"),
        ("bench", "bench"),
        ("run", "scenes"),
        ("barrier", "barrier.axisym"),
        ("shapes", "shell3d.shapes"),
        ("sweep", "sweep"),
    ):
        add = _sub(name, module)
        if add is not None:
            add(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    try:
        return a.func(a)
    except (ValueError, FileNotFoundError) as exc:
        print(f"shellbuckle {a.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
