"""Figures of the simulation study (matplotlib, the extra ``plot``): spectrum against the RG, p_c(T) against theory.

The functions return figures; research/simulation_figures.py writes docs/figures/sim_*.png from the journals.
"""

from __future__ import annotations

import numpy as np


def journal(path):
    """The records of a study journal whose status is ok."""
    from shellbuckle.simulate.grid import load_journal

    return [r for r in load_journal(path).values() if r["status"] == "ok"]


def spectra_figure(records):
    """<f_lm^2> of the spectrum journal against the RG (a matplotlib figure; the caller saves and closes it)."""
    records = [r for r in records if "flm2" in r["result"]]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shellbuckle.simulate.compare import rg_spectrum

    n = len(records)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, rec in zip(axes[0], sorted(records, key=lambda r: (r["spec"]["gamma"], r["spec"]["tbar"], r["spec"]["p_ratio"]))):
        sp, r = rec["spec"], rec["result"]
        l = np.array(r["l"])
        f2, e2, h2 = map(np.array, (r["flm2"], r["flm2_err"], r["flm2_harmonic"]))
        ratio = h2 / f2
        ax.errorbar(l, ratio, yerr=ratio * e2 / f2, fmt="o", ms=3, label="simulation D/D_harm")
        rg = rg_spectrum(sp["tbar"], sp["gamma"], sp["p_ratio"], l)
        ax.plot(l, rg["ratio"], "-", label="one-loop RG D_R(T)/D_R(0)")
        ax.axhline(1.0, color="0.6", lw=0.8)
        ax.set_xlabel("l")
        ax.set_title(f"Tbar={sp['tbar']:g}, p/p_c(0)={sp['p_ratio']:g}, gamma={sp['gamma']:g}", fontsize=9)
    axes[0][0].set_ylabel("renormalisation factor of D(l)")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def ramp_table(records):
    """{(gamma, tbar, rate): (mean p/p_c,mesh(0), standard error, n)} over seeds.

    The collapse onset where it was recorded, else the 5 % volume drop; one run per seed
    (a rerun with the onset replaces the first run)."""
    best = {}
    for rec in records:
        s = rec["spec"]
        key = (s["gamma"], s["tbar"], s["rate"], s["seed"])
        if key not in best or s.get("onset"):
            best[key] = rec
    groups = {}
    for rec in best.values():
        s, r = rec["spec"], rec["result"]
        v = r.get("p_onset_ratio_mesh") if r.get("p_onset_ratio_mesh") is not None else r.get("p_ratio_mesh")
        if v is None:
            continue
        groups.setdefault((s["gamma"], s["tbar"], s["rate"]), []).append(v)
    out = {}
    for k, v in sorted(groups.items()):
        v = np.array(v)
        out[k] = (float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan"), v.size)
    return out


def pc_figure(records, theory):
    """Simulated onsets of the ramp journal against the theory's p_c(T) curves (a matplotlib figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tab = ramp_table(records)
    gammas = sorted({k[0] for k in tab} | {t["gamma"] for t in theory})
    fig, axes = plt.subplots(1, len(gammas), figsize=(5 * len(gammas), 3.8), squeeze=False)
    for ax, g in zip(axes[0], gammas):
        th = sorted([t for t in theory if t["gamma"] == g], key=lambda t: t["tbar"])
        T = [t["tbar"] for t in th]
        for key, lab, st in (("dr", "D_R = 0", "-"), ("kn", "KN", "--"), ("activation_L5", "activation (ln=5)", ":"),
                             ("combined_dr_bare_L5", "combined, bare Tbar (ln=5)", "-."),
                             ("combined_dr_renormalized_L5", "combined, renorm. Tbar (ln=5)", (0, (5, 1, 1, 1)))):
            ax.plot(T, [t.get(key) if t.get(key) is not None else np.nan for t in th], linestyle=st, marker=".",
                    label=lab)
        for (gg, tb, rate), (m, e, n) in tab.items():  # noqa: B007
            if gg != g:
                continue
            ax.errorbar([tb * (1.08 if rate > 3e-4 else 1.0)], [m], yerr=[e], fmt="o" if rate < 3e-4 else "s",
                        color="k" if rate < 3e-4 else "0.5", ms=4, capsize=2)
        ax.set_xscale("log")
        ax.set_xlabel("Tbar")
        ax.set_ylabel("p_c(T)/p_c(0)")
        ax.set_title(f"gamma = {g:g}; points: simulated onset / p_c,mesh(0) (o slow, s fast "
                     "ramps)", fontsize=8)
        ax.axhline(0.0, color="0.7", lw=0.8)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    return fig
