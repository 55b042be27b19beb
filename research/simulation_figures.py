"""Figures of the simulation study (docs/figures/sim_*.png) from the journals, by shellbuckle.simulate.plots.

    PYTHONPATH=. python research/simulation_figures.py --spectra docs/data/sim_spectra.jsonl \
        --ramps docs/data/sim_ramps.jsonl --theory docs/data/sim_theory.json --out docs/figures
"""

import argparse
import json
import sys
from pathlib import Path

from shellbuckle.simulate import plots


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python research/simulation_figures.py")
    ap.add_argument("--spectra")
    ap.add_argument("--ramps")
    ap.add_argument("--theory")
    ap.add_argument("--out", default="docs/figures")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.spectra:
        _save(plots.spectra_figure(plots.journal(a.spectra)), out / "sim_spectrum_vs_rg.png")
    if a.ramps and a.theory:
        theory = json.loads(Path(a.theory).read_text())
        _save(plots.pc_figure(plots.journal(a.ramps), theory), out / "sim_pc_vs_theory.png")
    return 0


def _save(fig, path):
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
