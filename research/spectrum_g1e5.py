"""The spectrum at the paper's gamma = 1e5, Tbar = 10 against one loop (issue 23, "Results").

    PYTHONPATH=$PWD python research/spectrum_g1e5.py run --out docs/data/sim_spectrum_g1e5.jsonl [--seeds 4]
    PYTHONPATH=$PWD python research/spectrum_g1e5.py table --journal docs/data/sim_spectrum_g1e5.jsonl

run: shellbuckle.simulate.grid.spectrum_point at gamma = 1e5, Tbar = 10, p = 0, V = 2562 (2.3 edges per l_el), the
shell's total mass of the 642-vertex runs (grid.mass_scaled: mass 0.25, dt 0.1), 60 000 steps after 4000 of burn-in
(the simulated time of the gamma = 1e3 runs), l <= 20, one line of JSON per seed.
table: per l, the renormalisation factor r(l) = D_sim/D_harm (mean over seeds ± standard error of the seed mean)
against one loop's D_R(q_l, T)/D_R(q_l, 0) (shellbuckle.simulate.compare.rg_spectrum; with the flow's cutoff at the
mesh, compare.mesh_cutoff_x, as a second column), and the deviation in σ.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

GAMMA, TBAR, NV, STEPS, BURN, LMAX = 1e5, 10.0, 2562, 60_000, 4000, 20


def run(out: Path, seeds: int) -> None:
    from shellbuckle.simulate.grid import mass_scaled, spectrum_point

    done = set()
    if out.exists():
        done = {json.loads(line)["seed"] for line in out.read_text().splitlines() if line.strip()}
    for seed in range(1, seeds + 1):
        if seed in done:
            continue
        spec = {"kind": "spectra", "gamma": GAMMA, "n_vertices": NV, "tbar": TBAR, "p_ratio": 0.0, "seed": seed,
                "steps": STEPS, "burn_in": BURN, "l_max": LMAX, **mass_scaled(NV)}
        spec.pop("equilibration_steps", None)
        res = spectrum_point(spec)
        with out.open("a") as fh:
            fh.write(json.dumps({"seed": seed, "spec": spec, **res}) + "\n")
        print(f"seed {seed}: {res.get('seconds', 0):.0f} s, collapsed {res.get('collapsed')}", flush=True)


def table(journal: Path) -> None:
    from shellbuckle.simulate.compare import mesh_cutoff_x, rg_spectrum

    rows = [json.loads(line) for line in journal.read_text().splitlines() if line.strip()]
    rows = [r for r in rows if "flm2" in r and not r["collapsed"]]
    ls = np.array(rows[0]["l"])
    r = np.array([np.array(x["flm2_harmonic"]) / np.array(x["flm2"]) for x in rows])  # D_sim/D_harm per seed
    mean, sem = r.mean(axis=0), r.std(axis=0, ddof=1) / np.sqrt(len(rows))
    rg = rg_spectrum(TBAR, GAMMA, 0.0, ls)
    rgm = rg_spectrum(TBAR, GAMMA, 0.0, ls, x_max=mesh_cutoff_x(rows[0]["mean_edge"], GAMMA))
    secs = sum(x["seconds"] for x in rows)
    print(f"gamma = {GAMMA:g}, Tbar = {TBAR:g}, p = 0, V = {rows[0]['n_vertices']}, mean edge {rows[0]['mean_edge']:.4f} "
          f"R0, {len(rows)} seeds, {secs:.0f} s of sampling; r = D_sim/D_harm ± s.e. of the seed mean")
    print("| l | r (simulation) | one loop | (σ) | one loop, cutoff at the mesh | (σ) |")
    print("|---|---|---|---|---|---|")
    for i, ell in enumerate(ls):
        a, b = rg["ratio"][i], rgm["ratio"][i]
        fa = "—" if not np.isfinite(a) else f"{a:.3f} | {(mean[i] - a) / sem[i]:+.1f}"
        fb = "—" if not np.isfinite(b) else f"{b:.3f} | {(mean[i] - b) / sem[i]:+.1f}"
        if not np.isfinite(a):
            fa = "— | —"
        if not np.isfinite(b):
            fb = "— | —"
        print(f"| {int(ell)} | {mean[i]:.3f} ± {sem[i]:.3f} | {fa} | {fb} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("run", "table"))
    ap.add_argument("--out", type=Path, default=Path("docs/data/sim_spectrum_g1e5.jsonl"))
    ap.add_argument("--journal", type=Path, default=Path("docs/data/sim_spectrum_g1e5.jsonl"))
    ap.add_argument("--seeds", type=int, default=4)
    a = ap.parse_args(argv)
    if a.what == "run":
        run(a.out, a.seeds)
    else:
        table(a.journal)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
