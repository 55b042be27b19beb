"""The `curve` command: the CSV data and PNG plots of the paper's figures (shellbuckle/figures.py)."""

from __future__ import annotations

from pathlib import Path

from shellbuckle.cli import options
from shellbuckle.figures import figure_data, plot
from shellbuckle.rg.flow import Accuracy


def cmd_curve(a) -> int:
    acc = Accuracy(p_tol=a.p_tol, rtol=a.rtol)
    model, model_params = options.model_choice(a)
    data = figure_data(Path(a.out), points=a.points, processes=a.processes, accuracy=acc, log=print,
                       progress=not a.no_progress, model=model, model_params=model_params)
    print(f"wrote CSV files to {a.out}/")
    if not a.no_plot:
        try:
            files = plot(data, Path(a.out))
            print("wrote " + ", ".join(str(f) for f in files))
        except ImportError:
            print("matplotlib not installed: pip install 'shellbuckle[plot]' for PNG plots")
    return 0


def add_cli(sub):
    p = sub.add_parser("curve", help="data and plots of Figs. pcs, non-universal, lengthscale, pTJump")
    p.add_argument("--out", default="curves", help="output folder (default: curves/)")

    options.add_argument(p, "--points", default=200, help="Tbar values of Fig. pcs (1e-4..1e4)")
    options.add_argument(p, "--processes", default=None, help="worker processes (default: 2 or the CPU count)")
    options.add_argument(p, "--p-tol", default=1e-8, help="tolerance of p_c/p_c(0)")
    options.add_argument(p, "--rtol", default=1e-10, help="DOP853 relative tolerance")
    p.add_argument("--no-plot", action="store_true")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    options.add_model_args(p)
    p.set_defaults(func=cmd_curve)
