"""The `sweep` command: critical pressures over the grid of a TOML spec (shellbuckle.sweep.run_sweep), and the
`python -m shellbuckle.sweep` entry.

    shellbuckle sweep SPEC.toml --out results.csv [--resume] [--workers N]
                     [--scheduler tcp://HOST:PORT] [--chunk N] [--no-progress]
    python -m shellbuckle.sweep SPEC.toml --out results.csv ...
"""

from __future__ import annotations

import argparse
import sys

from shellbuckle import sweep
from shellbuckle.cli import boundary, options
from shellbuckle.sweep import run_sweep


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="sweep spec (TOML, see docs/reference/sweeps.md)")
    p.add_argument("--out", required=True, help="results file: CSV, or Parquet if it ends in .parquet (needs pyarrow)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep into the same --out")
    options.add_argument(p, "--workers", default=None, help="processes on this machine (default: all cores)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler tcp://HOST:PORT (needs shellbuckle[dask])")
    options.add_argument(p, "--chunk", default=None, help="points per task (default: from a calibration)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    options.add_model_args(p)
    p.epilog = "--model/--set replace the spec's model and model_params (--set alone updates its model_params)."


def _say(text: str) -> None:
    """The sweep's messages (calibration and ETA, dropped lines, a restarted pool, an interruption): stderr."""
    print(text, file=sys.stderr)


def cmd_sweep(a) -> int:
    """Errors propagate to the boundary (shellbuckle.cli.main or main below: boundary.report)."""
    spec = a.spec
    if a.model is not None or a.set:
        import tomllib

        from shellbuckle.sweep.simulation import load_any

        file_params = {}
        if a.model is None:  # --set alone: update the file's parameters (read again, validated by load_any)
            try:
                with open(a.spec, "rb") as fh:
                    file_params = tomllib.load(fh).get("model_params", {})
            except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
                file_params = {}  # load_any reports the file's problem by name
        spec = load_any(a.spec, options.model_overrides(a, file_params))
    rep = run_sweep(
        spec,
        a.out,
        resume=a.resume,
        workers=a.workers,
        scheduler=a.scheduler,
        chunk=a.chunk,
        progress=not a.no_progress,
        log=_say,
    )
    print(rep.summary(), file=sys.stderr)
    return 0


def add_cli(subparsers) -> None:
    """Register `sweep` on the subparsers of the shellbuckle command line."""
    p = subparsers.add_parser("sweep", help="critical pressures over a grid (TOML spec), resumable, parallel")
    _add_arguments(p)
    p.set_defaults(func=cmd_sweep)


def main(argv=None) -> int:
    ap = options.OneLineParser(prog="python -m shellbuckle.sweep", description=sweep.__doc__.split("\n")[0])
    _add_arguments(ap)
    options.apply_table(ap)
    argv, debug, _ = options.split_global_flags(list(sys.argv[1:] if argv is None else argv))
    return boundary.run_boundary("sweep", lambda: cmd_sweep(ap.parse_args(argv)), debug)
