"""Worked example of `shellbuckle infer` for a red blood cell in physical units (issue 24, docs/infer.md).

Truth: the built-in scene red_blood_cell_flicker.toml (kappa = 4e-20 J, Y = 24 uN/m, R0 = 3.9 um, 310 K,
Tbar = 10.2, gamma = 9126; p = 0, as the
scene's 0.12 Pa lies above the thermal p_c).  A flicker spectrum l = 3..20 is drawn from the renormalized theory at
the truth with 2 % seeded Gaussian errors and written in nm^2 (tests/data/infer/rbc_flicker.csv); then both
theories are fitted and printed, with p_c of the fitted moduli against the scene's.

Then buckling_example: p_c (kn) of cells with the scene red_blood_cell's moduli at radii 3-10 um, fitted back.

    PYTHONPATH=. python research/infer_rbc.py [--out tests/data/infer/rbc_flicker.csv] [--seed 1]
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import shellbuckle as sb
from generated import classical as cl
from shellbuckle.infer import report
from shellbuckle.infer.spectrum_model import SpectrumModel

SCENE = os.path.join(os.path.dirname(__file__), "..", "shellbuckle", "scenes", "data", "red_blood_cell_flicker.toml")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="tests/data/infer/rbc_flicker.csv")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rel-err", type=float, default=0.02)
    a = ap.parse_args()
    s = sb.Scene.from_toml(SCENE)
    # p = 0: the scene's 0.12 Pa lies above its thermal p_c (kn: 0.40 p_c(0) = 0.10 Pa), the cell would be buckled
    sh, T, p = s.shell, s.conditions.temperature, 0.0
    kT = 1.380649e-23 * T
    ell = np.arange(3, 21, dtype=float)
    m = SpectrumModel(kT, sh.R0, p, sh.nu, theory="renormalized")
    u2 = m.u2(ell, {"kappa": sh.kappa, "Y": sh.Y})
    err = a.rel_err * u2
    obs = u2 + err * np.random.default_rng(a.seed).standard_normal(u2.size)
    lines = [f"# synthetic flicker spectrum of the scene red_blood_cell_flicker (research/infer_rbc.py, seed {a.seed}):",
             f"# renormalized theory at the truth, {100 * a.rel_err:g} % Gaussian errors",
             f"# truth_kappa = {sh.kappa!r} J", f"# truth_Y = {sh.Y!r} N/m",
             f"# temperature = {T!r} K", f"# R0 = {sh.R0 * 1e6!r} um", f"# pressure = {p!r} Pa", f"# nu = {sh.nu!r}",
             "l,u2 [nm^2],u2_err [nm^2]"]
    lines += [f"{int(li)},{float(o) * 1e18!r},{float(e) * 1e18!r}" for li, o, e in zip(ell, obs, err)]
    with open(a.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(f"wrote {a.out}: Tbar = {s.tbar:.4g}, gamma = {s.gamma:.5g}, p/p_c(0) = "
          f"{p / cl.classical_pc(sh.kappa, sh.Y, sh.R0):.4g}")
    ren = sb.infer.spectrum(a.out, theory="renormalized")
    bare = sb.infer.spectrum(a.out, theory="bare")
    print(report.text(ren, bare))
    for r in (ren, bare):
        k, Y = r.estimates["kappa"], r.estimates["Y"]
        tbar = cl.tbar_of(kT, Y, sh.R0, k)
        gamma = cl.foppl_von_karman(Y, sh.R0, k)
        pc = sb.critical_pressure(tbar, gamma, "kn").pc_ratio * cl.classical_pc(k, Y, sh.R0)
        print(f"{r.theory:>12s}: kappa/truth = {k / sh.kappa:.4f} +/- {r.errors['kappa'] / sh.kappa:.4f}, "
              f"Y/truth = {Y / sh.Y:.4f} +/- {r.errors['Y'] / sh.Y:.4f}, Tbar = {tbar:.4g}, p_c(kn) = {pc:.4g} Pa, "
              f"chi2/dof = {r.chi2:.1f}/{r.dof}, p-value = {r.pvalue:.2g}, flags {r.flags}")
    pc_true = sb.critical_pressure(s.tbar, s.gamma, "kn").pc_ratio * cl.classical_pc(sh.kappa, sh.Y, sh.R0)
    print(f"       truth: Tbar = {s.tbar:.4g}, p_c(kn) = {pc_true:.4g} Pa")
    buckling_example()


def buckling_example(seed: int = 4):
    """Buckling pressures (kn) of cells with the scene red_blood_cell's moduli (kappa = 2e-19 J, Y = 24 uN/m,
    310 K) at radii 3-10 um, 2 % seeded errors, fitted back (starting from the scan)."""
    from shellbuckle.infer import buckling_fit as B

    s = sb.Scene.from_toml(SCENE.replace("_flicker", ""))
    kT = 1.380649e-23 * s.conditions.temperature
    R0 = np.array([3.0, 4.0, 5.5, 7.5, 10.0]) * 1e-6
    pc = B.BucklingModel("kn", s.shell.nu, 1.0).p_c(R0, np.full(R0.size, kT), {"kappa": s.shell.kappa, "Y": s.shell.Y})
    err = 0.02 * pc
    obs = pc + err * np.random.default_rng(seed).standard_normal(R0.size)
    path = "/tmp/infer_rbc_buckling.csv"
    with open(path, "w") as fh:
        fh.write(f"# temperature = {s.conditions.temperature!r} K\n# nu = {s.shell.nu!r}\n"
                 "R0 [um],p_c [Pa],p_c_err [Pa]\n")
        fh.write("".join(f"{float(r) * 1e6!r},{float(o)!r},{float(e)!r}\n" for r, o, e in zip(R0, obs, err)))
    r = sb.infer.buckling(path, criterion="kn")
    print(report.text(r))
    for k, t in (("kappa", s.shell.kappa), ("Y", s.shell.Y)):
        print(f"{k}: estimate/truth = {r.estimates[k] / t:.4f} +/- {r.errors[k] / t:.4f}")


if __name__ == "__main__":
    main()
