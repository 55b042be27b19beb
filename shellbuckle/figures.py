"""Data (CSV) and plots (PNG, with the plot extra) of the paper's Figs. pcs,
non-universal, lengthscale and pTJump: `shellbuckle curve`.

Curves are computed by continuation in Tbar (each p_c seeds the bracket of the
next) in contiguous chunks, one chunk per process.
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from shellbuckle import errors
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, boundary_x, renormalized_flow

FIELDS = ("tbar", "gamma", "criterion", "pc_ratio", "q_star_over_q_el", "l_star_over_l_el", "l_star_over_R0",
          "boundary", "non_interval", "flows", "nfev", "converged", "flags", "trusted", "note")


def _chunk(args):
    tbars, gamma, criteria, acc, check_interval = args
    rows = []
    hints = {c: None for c in criteria}
    for t in tbars:
        dr = None
        for c in criteria:
            kw = {}
            if c == "kappa" and dr is not None:
                kw["dr_result"] = dr
            r = critical_pressure(float(t), gamma, c, acc, hint=hints[c], check_interval=check_interval, **kw)
            if c == "dr":
                dr = r
            if r.pc_ratio is not None:
                hints[c] = r.pc_ratio
            rec = {k: getattr(r, k) for k in FIELDS if hasattr(r, k)}
            rows.append(errors.validity(rec, acc.cutoff_factor))  # converged, flags, trusted
    return rows


def pc_curve(tbars, gamma=1e8, criteria=("dr", "kn", "kappa"), accuracy=Accuracy(), processes=None,
             check_interval=False):
    """p_c(T)/p_c(0) over tbars for each criterion: a list of row dicts (FIELDS)."""
    tbars = np.asarray(tbars, dtype=float)
    gamma = errors.check("gamma", gamma)
    for t in tbars:
        errors.check("tbar", float(t))
    if processes is not None:
        processes = errors.check("processes", processes)
    crit = list(criteria)
    if "kappa" in crit and "dr" in crit:  # kappa reuses the D_R result as its upper bracket
        crit = ["dr"] + [c for c in crit if c != "dr"]
    processes = processes or min(os.cpu_count() or 1, 2)
    chunks = [c for c in np.array_split(tbars, processes) if c.size]
    args = [(c, gamma, crit, accuracy, check_interval) for c in chunks]
    if processes == 1:
        parts = [_chunk(a) for a in args]
    else:
        with ProcessPoolExecutor(processes) as ex:
            parts = list(ex.map(_chunk, args))
    return [row for part in parts for row in part]


def fbarr_curve(tbars, gamma=1e8, nu=1.0 / 3.0, accuracy=Accuracy(p_tol=1e-8)):
    """Fig. Fbarr: renormalization only (D_R), activation only (Eq. bcT2) and both
    (Eq. bcT3, q* from D_R and from KN), nu = 1/3 as in the paper's figure."""
    from shellbuckle.barrier.activation import activation_pc
    from shellbuckle.barrier.combined import combined_pc

    rows = []
    for t in tbars:
        t = float(t)
        rg = {c: critical_pressure(t, gamma, c, accuracy, check_interval=False) for c in ("dr", "kn")}
        row = {"tbar": t, "renormalization_dr": rg["dr"].pc_ratio, "renormalization_kn": rg["kn"].pc_ratio,
               "activation": activation_pc(t, nu).pc_ratio}
        for c in ("dr", "kn"):
            row[f"combined_{c}"] = combined_pc(t, gamma, c, nu, accuracy=accuracy, rg_result=rg[c]).pc_ratio
        rows.append(row)
    return rows


def _cell(v):
    """CSV text: floats by repr, nan/inf as an empty cell (never printed as a number), lists as JSON."""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    if isinstance(v, (list, tuple)):
        return json.dumps(errors.json_safe(list(v)))
    return v


def _write_csv(path: Path, rows, fields=None):
    fields = fields or list(rows[0].keys())
    with errors.naming(path), open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(v) for k, v in r.items() if k in fields})


def figure_data(out: Path, points=200, gammas=(1e4, 1e6, 1e8, 1e10, 1e12), accuracy=Accuracy(p_tol=1e-8),
                processes=None, log=print) -> dict:
    """Compute and write the CSV files; returns {name: rows}."""
    out = Path(out)
    points = errors.check("points", points)
    if out.exists() and not out.is_dir():
        raise errors.InputError(f"--out {out}: is a file; give a directory for the CSV and PNG files")
    out.mkdir(parents=True, exist_ok=True)
    data = {}
    t0 = time.perf_counter()
    tb = np.logspace(-4, 4, points)
    data["pcs"] = pc_curve(tb, 1e8, ("dr", "kn", "kappa"), accuracy, processes)
    log(f"pcs: {len(data['pcs'])} critical pressures in {time.perf_counter() - t0:.1f} s")
    t1 = time.perf_counter()
    tb2 = np.logspace(-4, 4, max(points // 4, 10))
    rows = []
    for g in gammas:
        for r in pc_curve(tb2, g, ("dr",), accuracy, processes):
            r["l_el_over_R0"] = boundary_x(g)
            rows.append(r)
    data["non_universal"] = rows
    log(f"non-universal/lengthscale: {len(rows)} critical pressures in {time.perf_counter() - t1:.1f} s")
    t2 = time.perf_counter()
    tb3 = np.linspace(0.01225, 0.01236, 23)
    data["pTJump_a"] = pc_curve(tb3, 1e8, ("dr",), replace(accuracy, scan_points=48), processes, check_interval=True)
    prof = []
    for t in (0.01, 0.011):
        pc = critical_pressure(t, 1e8, "dr", accuracy).pc_ratio
        tr = renormalized_flow(t, 1e8, pc - 1e-6, accuracy)
        for x, d in zip(tr.x, tr.d):
            prof.append({"tbar": t, "p_ratio": pc - 1e-6, "ell_over_R0": boundary_x(1e8) / x, "D_R": d})
    data["pTJump_b"] = prof
    log(f"pTJump: {len(data['pTJump_a'])} + 2 flows in {time.perf_counter() - t2:.1f} s")
    t3 = time.perf_counter()
    data["Fbarr"] = fbarr_curve(np.logspace(-2, 4, max(points // 6, 12)), accuracy=accuracy)
    log(f"Fbarr: {len(data['Fbarr'])} rows in {time.perf_counter() - t3:.1f} s")
    _write_csv(out / "Fbarr.csv", data["Fbarr"])
    _write_csv(out / "pcs.csv", data["pcs"], list(FIELDS))
    _write_csv(out / "non_universal.csv", data["non_universal"], list(FIELDS) + ["l_el_over_R0"])
    _write_csv(out / "pTJump_a.csv", data["pTJump_a"], list(FIELDS))
    _write_csv(out / "pTJump_b.csv", data["pTJump_b"])
    return data


def plot(data: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    files = []
    style = {"dr": ("C3", "-", "D_R(q*) = 0"), "kn": ("C0", "--", "p_R = p_c,R (KN)"), "kappa": ("C2", ":", "kappa_R = 0")}
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for c, (col, ls, lab) in style.items():
        rows = [r for r in data["pcs"] if r["criterion"] == c and r["pc_ratio"] is not None]
        ax.semilogx([r["tbar"] for r in rows], [r["pc_ratio"] for r in rows], color=col, ls=ls, label=lab)
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel="Tbar = kB T sqrt(gamma)/kappa", ylabel="p_c(T)/p_c(0)", title="Fig. pcs (gamma = 1e8)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.append(out / "pcs.png")
    fig.savefig(files[-1], dpi=130)
    fig2, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for g in sorted({r["gamma"] for r in data["non_universal"]}):
        rows = [r for r in data["non_universal"] if r["gamma"] == g and r["pc_ratio"] is not None]
        t = [r["tbar"] for r in rows]
        a1.semilogx(t, [r["pc_ratio"] for r in rows], label=f"gamma = {g:.0e}")
        (ln,) = a2.loglog(t, [r["l_star_over_R0"] for r in rows], label=f"gamma = {g:.0e}")
        lel = rows[0]["l_el_over_R0"]
        a2.axhline(lel, color=ln.get_color(), ls="--", lw=0.7)
        a2.axhline(1.4 * lel, color=ln.get_color(), ls=":", lw=0.7)
    a1.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. non-universal (D_R)")
    a2.set(xlabel="Tbar", ylabel="l*/R0", title="Fig. lengthscale (-- l_el, : 1.4 l_el)")
    a1.legend(fontsize=7)
    fig2.tight_layout()
    files.append(out / "nonuniversal_lengthscale.png")
    fig2.savefig(files[-1], dpi=130)
    fig3, (b1, b2) = plt.subplots(1, 2, figsize=(9, 3.6))
    rows = data["pTJump_a"]
    b1.plot([r["tbar"] for r in rows], [r["pc_ratio"] for r in rows], "o-", ms=3)
    b1.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. pTJump(a)")
    for t in (0.01, 0.011):
        pr = [r for r in data["pTJump_b"] if r["tbar"] == t]
        b2.semilogx([r["ell_over_R0"] for r in pr], [r["D_R"] for r in pr], label=f"Tbar = {t}")
    b2.set(xlabel="l/R0", ylabel="D_R R0^2/Y", ylim=(-0.05, 1.0), title="Fig. pTJump(b), p = p_c - 1e-6")
    b2.legend(fontsize=8)
    fig3.tight_layout()
    files.append(out / "pTJump.png")
    fig3.savefig(files[-1], dpi=130)
    if "Fbarr" in data:
        fig4, ax4 = plt.subplots(figsize=(5, 3.6))
        rows = data["Fbarr"]
        t = [r["tbar"] for r in rows]
        for key, col, ls, lab in (
            ("renormalization_dr", "C3", "--", "renormalization only (D_R)"),
            ("activation", "C2", ":", "activation only (nu = 1/3)"),
            ("combined_dr", "C0", "-", "activation + renormalization (q* from D_R)"),
            ("combined_kn", "C9", "-.", "activation + renormalization (q* from KN)"),
        ):
            ax4.semilogx(t, [r[key] for r in rows], color=col, ls=ls, label=lab)
        ax4.axhline(0, color="k", lw=0.5)
        ax4.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. Fbarr (gamma = 1e8)")
        ax4.legend(fontsize=7)
        fig4.tight_layout()
        files.append(out / "Fbarr.png")
        fig4.savefig(files[-1], dpi=130)
    plt.close("all")
    return files


def cmd_curve(a) -> int:
    acc = Accuracy(p_tol=a.p_tol, rtol=a.rtol)
    data = figure_data(Path(a.out), points=a.points, processes=a.processes, accuracy=acc)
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
    from shellbuckle import errors

    errors.add_argument(p, "--points", default=200, help="Tbar values of Fig. pcs (1e-4..1e4)")
    errors.add_argument(p, "--processes", default=None, help="worker processes (default: 2 or the CPU count)")
    errors.add_argument(p, "--p-tol", default=1e-8, help="tolerance of p_c/p_c(0)")
    errors.add_argument(p, "--rtol", default=1e-10, help="DOP853 relative tolerance")
    p.add_argument("--no-plot", action="store_true")
    p.set_defaults(func=cmd_curve)


__all__ = ["figure_data", "pc_curve", "plot"]
