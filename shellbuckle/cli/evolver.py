"""`python -m shellbuckle.cli.evolver`: the Surface Evolver barrier beside the axisymmetric one, or its p_c scan.

The solver is shellbuckle/barrier/evolver.py; this module parses the command line and prints.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shellbuckle.barrier.evolver import EvolverNotFound, compare, evolver_critical_pressure, render_datafile


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m shellbuckle.cli.evolver",
                                 description="Surface Evolver single-dimple barrier vs the axisymmetric solver")
    ap.add_argument("--gamma", type=float, default=1e4)
    ap.add_argument("--nu", type=float, default=0.3)
    ap.add_argument("--p-ratio", type=float, default=0.5)
    ap.add_argument("--refinements", type=int, default=3,
                    help="cube refinements: 3 -> 770, 4 -> 3074, 5 -> 12290 vertices")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--pole", choices=["corner", "face"], default="corner")
    ap.add_argument("--h0", choices=["discrete", "uniform"], default="discrete")
    ap.add_argument("--pc-scan", nargs=3, type=float, metavar=("START", "STOP", "STEP"),
                    help="instead: scan p/p_c from START to STOP for the Evolver critical pressure p_c,SE")
    ap.add_argument("--write", metavar="DIR", help="only render shell.fe into DIR and exit")
    ap.add_argument("--json", metavar="FILE", help="write the full result as JSON")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    a = ap.parse_args(argv)
    if a.write:
        text, meta = render_datafile(a.gamma, a.nu, a.p_ratio, a.refinements, a.steps, pole=a.pole, h0=a.h0)
        Path(a.write).mkdir(parents=True, exist_ok=True)
        (Path(a.write) / "shell.fe").write_text(text)
        (Path(a.write) / "run.cmd").write_text("run_barrier()\nquit\n")
        print(json.dumps(meta))
        return 0
    try:
        if a.pc_scan:
            x0, x1, dx = a.pc_scan
            res = evolver_critical_pressure(a.gamma, a.nu, a.refinements, x0, x1, dx, timeout=a.timeout)
            for row in res["scan"]:
                print(f"p/p_c = {row[0]:.3f}  F = {row[1]:.10g}  V = {row[2]:.6f}  mean radius = {row[3]:.6f}")
            print(f"p_c,SE/p_c = {res['p_c_SE_over_p_c']} (first scan point with mean radius < 0.9; "
                  f"volume 2 % below the spherical trend: {res['p_c_SE_volume_over_p_c']}), "
                  f"{res['n_vertices']} vertices, {res['seconds']:.1f} s")
        else:
            res = compare(a.gamma, a.nu, a.p_ratio, a.refinements, a.steps, a.timeout, a.pole, a.h0, out=print,
                          progress=not a.no_progress)
    except EvolverNotFound as e:
        print(f"error: {e}")
        return 2
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
