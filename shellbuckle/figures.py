"""Data (CSV) and plots (PNG, with the plot extra) of the paper's Figs. pcs, non-universal, lengthscale, pTJump.

The `curve` command (shellbuckle/cli/figures.py) writes them.

Curves are computed by continuation in Tbar (each p_c seeds the bracket of the
next) in contiguous chunks, one chunk per process.
"""

from __future__ import annotations

import csv
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

import numpy as np

from shellbuckle import errors, formats, params, validity
from shellbuckle.api import pc_point
from shellbuckle.rg.criteria import critical_pressure
from shellbuckle.rg.flow import Accuracy, boundary_x, renormalized_flow

FIELDS = ("tbar", "gamma", "criterion", "pc_ratio", "q_star_over_q_el", "l_star_over_l_el", "l_star_over_R0",
          "boundary", "non_interval", "flows", "nfev", "converged", "flags", "trusted", "note")
MODEL_FIELDS = ("model", "model_params", "classical_pc_ratio")  # only in the rows of a model's curves


def _chunk(args):
    tbars, gamma, criteria, acc, check_interval, model = args
    rows = []
    hints = {c: None for c in criteria}
    for t in tbars:
        dr = None
        for c in criteria:
            kw = {}
            if c == "kappa" and dr is not None:
                kw["dr_result"] = dr
            # the one path of `shellbuckle pc` (api.pc_point): the same record, flags and trusted
            r, full = pc_point(c, float(t), gamma, accuracy=acc, hint=hints[c], check_interval=check_interval,
                               **model, **kw)
            if c == "dr":
                dr = r
            if full["pc_ratio"] is not None:
                hints[c] = full["pc_ratio"]
            rows.append({k: full[k] for k in FIELDS + MODEL_FIELDS if k in full})
    return rows


def pc_curve(tbars, gamma=1e8, criteria=params.RG_CRITERIA, accuracy=Accuracy(), processes=None,
             check_interval=False, progress=None, model=None, model_params=None):
    """p_c(T)/p_c(0) over tbars for each criterion: a list of row dicts (FIELDS, and MODEL_FIELDS with a model).

    progress: a shellbuckle.progress.Progress, advanced by one per critical pressure as chunks finish;
    model, model_params: a built-in model or generated folder and its parameters (api.pc_point's)."""
    tbars = np.asarray(tbars, dtype=float)
    gamma = params.check("gamma", gamma)
    for t in tbars:
        params.check("tbar", float(t))
    if processes is not None:
        processes = params.check("processes", processes)
    crit = list(criteria)
    if "kappa" in crit and "dr" in crit:  # kappa reuses the D_R result as its upper bracket
        crit = ["dr"] + [c for c in crit if c != "dr"]
    processes = processes or min(os.cpu_count() or 1, 2)
    # interleaved, not contiguous: the touching regime (low Tbar) costs ~2x the rest, so
    # contiguous halves left one worker idle half the time (Fig. pcs 5.4 s -> ~3.8 s on 2
    # cores); each chunk stays ordered in Tbar, so the p_c hints still come from a neighbour
    n = max(1, min(processes, tbars.size))
    chunks = [tbars[i::n] for i in range(n)]
    chosen = {} if model is None and not model_params else {"model": model, "model_params": model_params}
    args = [(c, gamma, crit, accuracy, check_interval, chosen) for c in chunks]
    if processes == 1:
        parts = []
        for a in args:
            parts.append(_chunk(a))
            if progress is not None:
                progress.update(len(parts[-1]))
    else:
        with ProcessPoolExecutor(processes) as ex:
            futures = [ex.submit(_chunk, a) for a in args]
            for f in as_completed(futures):
                if progress is not None:
                    progress.update(len(f.result()))
            parts = [f.result() for f in futures]
    # back into Tbar order: chunk i holds tbars[i::n], len(crit) rows per Tbar
    k = len(crit)
    ordered = [None] * (tbars.size * k)
    for i, part in enumerate(parts):
        for j in range(len(part) // k):
            ordered[(i + j * n) * k:(i + j * n + 1) * k] = part[j * k:(j + 1) * k]
    return ordered


def fbarr_curve(tbars, gamma=1e8, nu=1.0 / 3.0, accuracy=Accuracy(p_tol=1e-8), progress=None, model=None,
                model_params=None):
    """Fig. Fbarr: renormalization only (D_R), activation only (Eq. bcT2) and both
    (Eq. bcT3, q* from D_R and from KN), nu = 1/3 as in the paper's figure."""
    rows = []
    for t in tbars:
        t = float(t)
        # the one path of `shellbuckle pc` (api.pc_point): each column's flags are those of its record
        m = {} if model is None and not model_params else {"model": model, "model_params": model_params}
        rg = {c: pc_point(c, t, gamma, accuracy=accuracy, check_interval=False, **m) for c in ("dr", "kn")}
        recs = {"renormalization_dr": rg["dr"][1], "renormalization_kn": rg["kn"][1],
                "activation": pc_point("activation", t, gamma, nu=nu, **m)[1]}
        for c in ("dr", "kn"):
            recs[f"combined_{c}"] = pc_point(f"combined-{c}", t, gamma, nu=nu, accuracy=accuracy,
                                             rg_result=rg[c][0], **m)[1]
        row = {"tbar": t, **{k: r["pc_ratio"] for k, r in recs.items()}}
        row.update({k: recs["renormalization_dr"][k] for k in MODEL_FIELDS if k in recs["renormalization_dr"]})
        row["untrusted"] = "; ".join(f"{k}: {' '.join(validity.untrusted(r['flags']))}"
                                     for k, r in recs.items() if not r["trusted"])
        rows.append(row)
        if progress is not None:
            progress.update(4)  # 2 renormalization + 2 combined critical pressures
    return rows


PTJUMP_TBARS = (0.01, 0.011)  # the paper's Fig. pTJump(b): below and above the jump of l*
PTJUMP_DP = 1e-6  # p = p_c -+ PTJUMP_DP


def pTJump_profiles(accuracy=Accuracy(p_tol=1e-8), tbars=PTJUMP_TBARS, gamma=1e8, dp=PTJUMP_DP, kernels=None) -> list:
    """D_R(l) just below (stopped at the threshold) and just above p_c (integrated through) at each Tbar.

    The flow is discontinuous in p at p_c where l* jumps: below p_c D_R has its
    minimum near l_el; just above it a second minimum near 1.4 l_el dives below
    zero at Tbar = 0.011 but not at 0.01 (docs/reference/figures.md, Fig. lengthscale).
    p_c is that of the D_R criterion at its finite threshold (accuracy.dr_threshold,
    as the paper's figure): in the threshold -> 0 limit D_R nearly touches 0 at l_el
    below p_c, where the non-stiff flow drawn here is not accurate (docs/notes/numerics/).
    """
    accuracy = replace(accuracy, dr_method="threshold")
    prof = []
    for t in tbars:
        pc = critical_pressure(t, gamma, "dr", accuracy, kernels=kernels).pc_ratio
        for side, p, through in (("below", pc - dp, False), ("above", pc + dp, True)):
            tr = renormalized_flow(t, gamma, p, accuracy, stop_at_buckling=not through, kernels=kernels)
            for x, d in zip(tr.x, tr.d):
                prof.append({"tbar": t, "p_ratio": p, "side": side, "ell_over_R0": float(boundary_x(gamma) / x),
                             "D_R": float(d)})
    return prof


def _write_csv(path: Path, rows, fields=None):
    fields = fields or list(rows[0].keys())
    with errors.naming(path), open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: formats.csv_cell(v) for k, v in r.items() if k in fields})


def figure_data(out: Path, points=200, gammas=(1e4, 1e6, 1e8, 1e10, 1e12), accuracy=Accuracy(p_tol=1e-8),
                processes=None, log=None, progress: bool = False, model=None, model_params=None) -> dict:
    """Compute and write the CSV files; returns {name: rows} (and "model": its keys, with a model).

    log: called with one line per figure (time and count; default: none).
    progress: a bar on stderr counting critical pressures (tqdm on a terminal, plain lines otherwise).
    model, model_params: every curve is the model's (its rows carry MODEL_FIELDS; model.json names it)."""
    from shellbuckle import models
    from shellbuckle.progress import Progress

    kernels, keys = models.bind(model, model_params)
    m = {"model": model, "model_params": model_params} if keys else {}

    log = log or (lambda m: None)
    out = Path(out)
    points = params.check("points", points)
    if out.exists() and not out.is_dir():
        raise errors.InputError(f"--out {out}: is a file; give a directory for the CSV and PNG files")
    out.mkdir(parents=True, exist_ok=True)
    data = {}
    tb = np.logspace(-4, 4, points)
    tb2 = np.logspace(-4, 4, max(points // 4, 10))
    tb3 = np.linspace(0.01225, 0.01236, 23)
    tb4 = np.logspace(-2, 4, max(points // 6, 12))
    total = 3 * len(tb) + len(gammas) * len(tb2) + len(tb3) + len(PTJUMP_TBARS) + 4 * len(tb4)
    bar = Progress(total, enabled=progress, label="p_c")
    say = log if not progress else (lambda m: bar.write(m, log))
    t0 = time.perf_counter()
    bar.set_label("Fig. pcs")
    data["pcs"] = pc_curve(tb, 1e8, params.RG_CRITERIA, accuracy, processes, progress=bar, **m)
    say(f"pcs: {len(data['pcs'])} critical pressures in {time.perf_counter() - t0:.1f} s")
    t1 = time.perf_counter()
    rows = []
    for g in gammas:
        bar.set_label(f"Fig. non-universal, gamma = {g:g}")
        for r in pc_curve(tb2, g, ("dr",), accuracy, processes, progress=bar, **m):
            r["l_el_over_R0"] = boundary_x(g)
            rows.append(r)
    data["non_universal"] = rows
    say(f"non-universal/lengthscale: {len(rows)} critical pressures in {time.perf_counter() - t1:.1f} s")
    t2 = time.perf_counter()
    bar.set_label("Fig. pTJump")
    data["pTJump_a"] = pc_curve(tb3, 1e8, ("dr",), replace(accuracy, scan_points=48), processes, check_interval=True,
                                progress=bar, **m)
    data["pTJump_b"] = pTJump_profiles(accuracy, kernels=kernels)
    bar.update(len(PTJUMP_TBARS))
    say(f"pTJump: {len(data['pTJump_a'])} + {2 * len(PTJUMP_TBARS)} flows in {time.perf_counter() - t2:.1f} s")
    t3 = time.perf_counter()
    bar.set_label("Fig. Fbarr")
    data["Fbarr"] = fbarr_curve(tb4, accuracy=accuracy, progress=bar, **m)
    bar.close()
    log(f"Fbarr: {len(data['Fbarr'])} rows in {time.perf_counter() - t3:.1f} s")
    _write_csv(out / "Fbarr.csv", data["Fbarr"])
    fields = list(FIELDS) + (list(MODEL_FIELDS) if keys else [])
    _write_csv(out / "pcs.csv", data["pcs"], fields)
    _write_csv(out / "non_universal.csv", data["non_universal"], fields + ["l_el_over_R0"])
    _write_csv(out / "pTJump_a.csv", data["pTJump_a"], fields)
    _write_csv(out / "pTJump_b.csv", data["pTJump_b"])
    if keys:
        import json

        data["model"] = keys
        with errors.naming(out / "model.json"), open(out / "model.json", "w") as fh:
            json.dump(formats.json_safe(keys), fh, indent=1, sort_keys=True)
    return data


def pTJump_b_axes(ax, rows, gamma=1e8):
    """Fig. pTJump(b) on ax: D_R(l) on a symlog axis over l/R0 around l_el, below (solid) and above (dashed) p_c,
    so that both minima (near l_el, and near 1.4 l_el where D_R falls below 0 above the jump) are visible."""
    lel = boundary_x(gamma)
    for i, t in enumerate(sorted({r["tbar"] for r in rows})):
        for side, ls in (("below", "-"), ("above", "--")):
            pr = [r for r in rows if r["tbar"] == t and r.get("side", "below") == side]
            pr = [r for r in pr if 0.4 * lel <= r["ell_over_R0"] <= 4 * lel]
            if pr:
                ax.plot([r["ell_over_R0"] for r in pr], [r["D_R"] for r in pr], color=("C3", "C9")[i % 2], ls=ls,
                        label=f"Tbar = {t}, p = p_c {'-' if side == 'below' else '+'} 1e-6")
    ax.axvline(lel, color="k", lw=0.6, ls="--")
    ax.axvline(1.4 * lel, color="k", lw=0.6, ls=":")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xscale("log")
    ticks = [0.5 * lel, lel, 1.4 * lel, 2 * lel, 4 * lel]
    ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
    ax.set_xticks([], minor=True)
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set(xlabel="l/R0   (-- l_el, : 1.4 l_el)", ylabel="D_R R0^2/Y (symlog, linear below 1e-3)",
           title="Fig. pTJump(b): the two minima of D_R")
    ax.legend(fontsize=7)


def _of(data: dict) -> str:
    """', model NAME (k=v)' for a model's figures; '' for the paper's."""
    keys = data.get("model")
    if not keys:
        return ""
    ps = ", ".join(f"{k}={v:g}" for k, v in keys["model_params"].items())
    return f", model {keys['model']}" + (f" ({ps})" if ps else "")


def plot(data: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shellbuckle.plots import caption

    out = Path(out)
    files = []
    style = {"dr": ("C3", "-", "D_R(q*) = 0"), "kn": ("C0", "--", "p_R = p_c,R (KN)"),
             "kappa": ("C2", ":", "kappa_R = 0")}
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for c, (col, ls, lab) in style.items():
        rows = [r for r in data["pcs"] if r["criterion"] == c and r["pc_ratio"] is not None]
        ax.semilogx([r["tbar"] for r in rows], [r["pc_ratio"] for r in rows], color=col, ls=ls, label=lab)
    ax.axhline(0, color="k", lw=0.5)
    ax.set(xlabel="Tbar = kB T sqrt(gamma)/kappa", ylabel="p_c(T)/p_c(0)", title="Fig. pcs (gamma = 1e8)" + _of(data))
    ax.legend(fontsize=8)
    fig.tight_layout()
    caption(fig, f"Fig. pcs: gamma = 1e8, Tbar = 1e-4..1e4 ({len(data['pcs']) // 3} values), shellbuckle curve")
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
    a1.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. non-universal (D_R)" + _of(data))
    a2.set(xlabel="Tbar", ylabel="l*/R0", title="Fig. lengthscale (-- l_el, : 1.4 l_el)")
    a1.legend(fontsize=7)
    fig2.tight_layout()
    caption(fig2, "Figs. non-universal and lengthscale: D_R criterion, gamma = 1e4..1e12, Tbar = 1e-4..1e4")
    files.append(out / "nonuniversal_lengthscale.png")
    fig2.savefig(files[-1], dpi=130)
    fig3, (b1, b2) = plt.subplots(1, 2, figsize=(9, 3.6))
    rows = data["pTJump_a"]
    b1.plot([r["tbar"] for r in rows], [r["pc_ratio"] for r in rows], "o-", ms=3)
    b1.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. pTJump(a)" + _of(data))
    b1.xaxis.set_major_locator(plt.MaxNLocator(4))  # five-digit Tbar labels overlap otherwise
    pTJump_b_axes(b2, data["pTJump_b"])
    fig3.tight_layout()
    caption(fig3, "Fig. pTJump: D_R criterion, gamma = 1e8; (a) Tbar = 0.01225..0.01236, (b) Tbar = "
                  + ", ".join(f"{t:g}" for t in sorted({r['tbar'] for r in data['pTJump_b']})))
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
        ax4.set(xlabel="Tbar", ylabel="p_c(T)/p_c(0)", title="Fig. Fbarr (gamma = 1e8)" + _of(data))
        ax4.legend(fontsize=7)
        fig4.tight_layout()
        caption(fig4, "Fig. Fbarr: gamma = 1e8, nu = 1/3, ln(t_exp/tau) = 1, Tbar = 1e-2..1e4")
        files.append(out / "Fbarr.png")
        fig4.savefig(files[-1], dpi=130)
    plt.close("all")
    return files


__all__ = ["figure_data", "pc_curve", "plot"]
