"""Sampler spectra at known kappa, Y for the closed-loop test of `shellbuckle infer spectrum` (issue 24).

Runs `shellbuckle simulate` (642-vertex icosphere, p = 0) for gamma = 1e3, 1e4 and Tbar = 1, 10, SEEDS seeds
each (the first with --harmonic: the mesh's exact harmonic spectrum), and writes one CSV per point to
tests/data/infer/sim_g<gamma>_t<tbar>.csv in the format `shellbuckle infer spectrum` reads: the header carries
kT, R0, pressure, nu and the truth (kappa, Y) in the sampler's units (lengths R0, energies Y R0^2, so Y = 1,
kappa = 1/gamma, kT = Tbar gamma^-3/2); columns l, u2 = <f_lm^2> averaged over m and seeds, u2_err = the
larger of the standard error over seeds and the block error of the mean over seeds (the study's rule,
docs/notes/simulation/results.md), u2_harmonic = the mesh's harmonic theory at T -> 0 scaled to this kT.

    PYTHONPATH=. nice -n 10 python research/infer_spectra.py [--seeds 3] [--steps 40000] [--out tests/data/infer]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

from shellbuckle.simulate.spectrum import sphere_kernel

POINTS = [(1e3, 1.0), (1e3, 10.0), (1e4, 1.0), (1e4, 10.0)]


def run_point(gamma, tbar, seeds, steps, l_max, tmp):
    import h5py

    rows, harm, info = [], None, {}
    for seed in range(seeds):
        out = os.path.join(tmp, f"g{gamma:g}_t{tbar:g}_s{seed}.h5")
        cmd = [sys.executable, "-m", "shellbuckle", "simulate", "--gamma", f"{gamma:g}", "--tbar", f"{tbar:g}",
               "--n-vertices", "642", "--steps", str(steps), "--seed", str(seed + 1), "--l-max", str(l_max),
               "--burn-in", str(steps // 100), "--out", out, "--no-progress"] + (["--harmonic"] if seed == 0 else [])
        t0 = time.time()
        r = subprocess.run(cmd, capture_output=True, text=True)
        summary = json.loads(r.stdout.strip().splitlines()[-1])
        print(f"gamma {gamma:g} Tbar {tbar:g} seed {seed + 1}: exit {r.returncode}, {time.time() - t0:.0f} s, "
              f"flags {summary.get('flags')}", file=sys.stderr)
        with h5py.File(out) as h:
            s = h["spectrum"]
            rows.append((s["l"][()], s["flm2"][()], s["flm2_err"][()]))
            if seed == 0:
                harm = s["flm2_harmonic"][()]
                info = {"kT": float(h.attrs["kT"]), **json.loads(h.attrs["system"])}
    ls = rows[0][0]
    m = np.array([r[1] for r in rows])
    e = np.array([r[2] for r in rows])
    mean = m.mean(axis=0)
    se_seeds = m.std(axis=0, ddof=1) / np.sqrt(seeds)
    se_block = np.sqrt((e**2).sum(axis=0)) / seeds
    return ls, mean, np.maximum(se_seeds, se_block), harm, info


def write_csv(path, gamma, tbar, seeds, steps, ls, mean, err, harm, info):
    kappa = 1.0 / gamma
    lines = [
        f"# sampler spectrum (research/infer_spectra.py): gamma = {gamma:g}, Tbar = {tbar:g}, 642-vertex icosphere, "
        f"p = 0, {seeds} seeds x {steps} steps (1 % burn-in), sample every 10 steps",
        "# units: lengths R0, energies Y R0^2 (the sampler's); truth kappa = 1/gamma, Y = 1",
        f"# truth_kappa = {kappa!r}",
        "# truth_Y = 1.0",
        f"# kT = {info['kT']!r}",
        "# R0 = 1.0",
        "# pressure = 0.0",
        f"# nu = {info['nu']!r}",
        "# column response: u2_harmonic / <f_lm^2> of the continuum sphere kernel at the truth: the mesh's transfer",
        "# function at T -> 0 (shellbuckle/infer/spectrum_fit.py multiplies the model by it)",
        "l,u2,u2_err,u2_harmonic,response",
    ]
    resp = np.asarray(harm) / (info["kT"] / sphere_kernel(ls, kappa, 1.0, info["nu"], 0.0, 1.0))
    lines += [f"{int(l)},{float(a)!r},{float(b)!r},{float(c)!r},{float(r)!r}"
              for l, a, b, c, r in zip(ls, mean, err, harm, resp)]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def rewrite(out):
    """Rewrite each CSV of ``out`` from its columns l, u2, u2_err, u2_harmonic and header (adds ``response``)."""
    import glob
    import re

    for path in sorted(glob.glob(os.path.join(out, "sim_g*_t*.csv"))):
        head = open(path).read().splitlines()[0]
        g, t, seeds, steps = re.search(r"gamma = (\S+), Tbar = (\S+),.*?(\d+) seeds x (\d+) steps", head).groups()
        vals = {k: float(v) for k, v in re.findall(r"^# (\w+) = (\S+)$", open(path).read(), re.M)}
        arr = np.loadtxt(path, delimiter=",", comments="#", skiprows=1 + sum(1 for x in open(path) if x[0] == "#"))
        write_csv(path, float(g), float(t), int(seeds), int(steps), arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3],
                  {"kT": vals["kT"], "nu": vals["nu"]})
        print(f"rewrote {path}", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=40000)
    ap.add_argument("--l-max", type=int, default=14)
    ap.add_argument("--out", default="tests/data/infer")
    ap.add_argument("--tmp", default="/tmp/infer_spectra")
    ap.add_argument("--rewrite", action="store_true", help="rewrite the CSVs in --out from their own columns "
                    "(the response column) without simulating")
    a = ap.parse_args()
    if a.rewrite:
        return rewrite(a.out)
    os.makedirs(a.out, exist_ok=True)
    os.makedirs(a.tmp, exist_ok=True)
    for gamma, tbar in POINTS:
        ls, mean, err, harm, info = run_point(gamma, tbar, a.seeds, a.steps, a.l_max, a.tmp)
        path = os.path.join(a.out, f"sim_g{gamma:g}_t{tbar:g}.csv")
        write_csv(path, gamma, tbar, a.seeds, a.steps, ls, mean, err, harm, info)
        print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
