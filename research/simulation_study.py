"""Run a simulation grid of shellbuckle.simulate.grid into its journal (docs/data/sim_*.jsonl; resumable).

    PYTHONPATH=. python research/simulation_study.py ramps   --out docs/data/sim_ramps.jsonl [--workers 2]
    PYTHONPATH=. python research/simulation_study.py spectra --out docs/data/sim_spectra.jsonl
    (kinds: the keys of grid.GRIDS; ps-*: the session-3 grids on the current kernels)
"""

import argparse
import sys

from shellbuckle.simulate import grid


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python research/simulation_study.py")
    ap.add_argument("kind", choices=sorted(grid.GRIDS), help="the grid (ps-*: session 3, current kernels)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--no-resume", action="store_true")
    a = ap.parse_args(argv)
    pts = grid.GRIDS[a.kind]()
    grid.run_grid(pts, a.out, a.workers, resume=not a.no_resume)
    return 0


if __name__ == "__main__":
    sys.exit(main())
