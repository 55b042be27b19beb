"""Tables of docs/notes/simulation/ from the study journals (docs/data/sim_*.jsonl) and the theory (sim_theory.json).

    python research/simulation_tables.py
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

from shellbuckle.simulate.grid import load_journal

D = Path(__file__).resolve().parent.parent / "docs" / "data"


def stats(v):
    v = np.array([x for x in v if x is not None], float)
    if v.size == 0:
        return "—"
    if v.size == 1:
        return f"{v[0]:.3f} (1 run)"
    return f"{v.mean():.3f} ± {v.std(ddof=1) / math.sqrt(v.size):.3f}"


def ramp_groups(journal):
    """{(gamma, V, tbar, rate): [results]} of a ramps journal, one run per (gamma, V, tbar, rate, seed)."""
    ramps = [r for r in load_journal(journal).values() if r["status"] == "ok" and r["spec"]["kind"] == "ramps"]
    # a rerun with the onset recorded replaces the first run (same seed, same trajectory: the collapse
    # pressures agree to 1e-8)
    best = {}
    for r in ramps:
        s = r["spec"]
        key = (s["gamma"], s["n_vertices"], s["tbar"], s["rate"], s["seed"])
        if key not in best or s.get("onset"):
            best[key] = r
    groups = {}
    for (g, nv, tb, rate, _), r in sorted(best.items()):
        groups.setdefault((g, nv, tb, rate), []).append(_renormalised(r["result"], g, nv))
    return groups


_STORE = json.loads((D / "sim_mesh_pc0.json").read_text()) if (D / "sim_mesh_pc0.json").exists() else {}


def _renormalised(res, gamma, nv):
    """Over the mesh p_c(0) of docs/data/sim_mesh_pc0.json where it holds this mesh and kernel (the store is
    the final value: a ramp may have been run with an earlier, less converged root; p/p_c(0) is unchanged)."""
    key = f"{gamma:g} {nv} {1.0 / 3.0!r} {res.get('kernel_hash')}"
    if key not in _STORE or res.get("pc0_mesh_ratio") is None:
        return res
    ratio = _STORE[key]["ratio"]
    out = dict(res, pc0_mesh_ratio=ratio)
    for a, b in (("p_ratio", "p_ratio_mesh"), ("p_onset_ratio", "p_onset_ratio_mesh")):
        if res.get(a) is not None:
            out[b] = res[a] / ratio
    return out


def print_ramps(groups):
    print("| γ | V | Tbar | rate | runs | collapse (5 % drop) | onset (3σ band) | ε_mesh | p_c,mesh(0)/p_c(0) | notes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (g, nv, tb, rate), res in sorted(groups.items()):
        notes = sorted({x["note"].split(":")[0] for x in res if x["note"]})
        a = res[0].get("mean_edge")
        eps = f"{math.sqrt(tb * g**-1.5 / a**2):.2f}" if a else "—"
        pc0m = next((f"{x['pc0_mesh_ratio']:.4f}" for x in res if x.get("pc0_mesh_ratio")), "—")
        drop, onset = [x["p_ratio_mesh"] for x in res], [x.get("p_onset_ratio_mesh") for x in res]
        if all(x.get("pc0_mesh_ratio") is None for x in res):  # run without the mesh's p_c(0) (gamma = 1e5)
            drop, onset = [x["p_ratio"] for x in res], [x.get("p_onset_ratio") for x in res]
            notes.append("over the continuum p_c(0)")
        print(f"| {g:g} | {nv} | {tb:g} | {rate:g} | {len(res)} | "
              f"{stats(drop)} | {stats(onset)} | "
              f"{eps} | {pc0m} | {'; '.join(notes)} |")


theory = {(t["gamma"], t["tbar"]): t for t in json.loads((D / "sim_theory.json").read_text())}
PS = "--ps" in sys.argv  # the session-3 journals (current kernels) instead of the first ones
if PS:
    old, new = ramp_groups(D / "sim_ramps.jsonl"), ramp_groups(D / "sim_ramps_ps.jsonl")
    print_ramps(new)
    print()
    print("| γ | V | Tbar | rate | first kernel (SVK, d016c8b): drop / onset | current kernel: drop / onset | "
          "new − old (onset) |")
    print("|---|---|---|---|---|---|---|")
    for key in sorted(set(old) | set(new)):
        o, n = old.get(key, []), new.get(key, [])
        if not n:
            continue

        def both(rs):
            return f"{stats([x['p_ratio_mesh'] for x in rs])} / {stats([x.get('p_onset_ratio_mesh') for x in rs])}" \
                if rs else "—"
        on = [x.get("p_onset_ratio_mesh") for x in o if x.get("p_onset_ratio_mesh") is not None]
        nn = [x.get("p_onset_ratio_mesh") for x in n if x.get("p_onset_ratio_mesh") is not None]
        if len(on) > 1 and len(nn) > 1:
            d = np.mean(nn) - np.mean(on)
            e = math.hypot(np.std(on, ddof=1) / math.sqrt(len(on)), np.std(nn, ddof=1) / math.sqrt(len(nn)))
            diff = f"{d:+.3f} ± {e:.3f} ({abs(d) / e:.1f}σ)"
        else:
            diff = "—"
        g, nv, tb, rate = key
        print(f"| {g:g} | {nv} | {tb:g} | {rate:g} | {both(o)} | {both(n)} | {diff} |")
    print()
    print("Mesh convergence (γ = 1e3, Tbar = 1, rate 2e-4; meshes of equal total mass):")
    print()
    print("| V | edge/l_el | seeds | p_c,mesh(0)/p_c(0) | onset/p_c,mesh(0) | onset/p_c(0) | 5 % drop/p_c,mesh(0) | "
          "thermal shift 1 − onset/p_c,mesh(0) |")
    print("|---|---|---|---|---|---|---|---|")
    for (g, nv, tb, rate), res in sorted(new.items()):
        if (g, tb, rate) != (1e3, 1.0, 2e-4):
            continue
        on = np.array([x["p_onset_ratio_mesh"] for x in res if x.get("p_onset_ratio_mesh") is not None])
        oc = np.array([x["p_onset_ratio"] for x in res if x.get("p_onset_ratio") is not None])
        se = on.std(ddof=1) / math.sqrt(on.size) if on.size > 1 else math.nan
        print(f"| {nv} | {res[0]['mean_edge'] / (math.pi * g**-0.25):.3f} | {on.size} | {res[0]['pc0_mesh_ratio']:.4f} | "
              f"{stats(on)} | {stats(oc)} | {stats([x['p_ratio_mesh'] for x in res])} | {1 - on.mean():.3f} ± {se:.3f} |")
else:
    print_ramps(ramp_groups(D / "sim_ramps.jsonl"))
print()
print("| γ | Tbar | D_R | KN | activation ln=1 / 5 | combined bare ln=1 / 5 | combined renorm. ln=1 / 5 |")
print("|---|---|---|---|---|---|---|")
for (g, tb), t in sorted(theory.items()):
    def f(k, t=t):
        return "—" if t.get(k) is None else f"{t[k]:.3f}"
    print(f"| {g:g} | {tb:g} | {f('dr')} | {f('kn')} | {f('activation_L1')} / {f('activation_L5')} | "
          f"{f('combined_dr_bare_L1')} / {f('combined_dr_bare_L5')} | "
          f"{f('combined_dr_renormalized_L1')} / {f('combined_dr_renormalized_L5')} |")
waits = [r for r in load_journal(D / "sim_waits.jsonl").values() if r["status"] == "ok"] \
    if (D / "sim_waits.jsonl").exists() else []
if waits:
    print()
    print("| γ | Tbar | p/p_c,mesh(0) | waiting times (censored at t = 2000) | exponential MLE of the mean "
          "(censored runs count 2000) | std/mean of the collapsed |")
    print("|---|---|---|---|---|---|")
    wg = {}
    for r in waits:
        s = r["spec"]
        wg.setdefault((s["gamma"], s["tbar"], s["p_ratio_mesh"]), []).append(r["result"]["waiting_time"])
    for (g, tb, pm), ts in sorted(wg.items()):
        done = [t for t in ts if t is not None]
        shown = ", ".join("> 2000" if t is None else f"{t:.0f}" for t in sorted(ts, key=lambda t: 1e9 if t is None else t))
        cens = len(ts) - len(done)
        mle = (sum(done) + 2000.0 * cens) / len(done) if done else math.inf
        err = mle / math.sqrt(len(done)) if done else math.nan
        cv = np.std(done, ddof=1) / np.mean(done) if len(done) > 1 else math.nan
        print(f"| {g:g} | {tb:g} | {pm:g} | {shown} | {mle:.0f} ± {err:.0f} | {cv:.2f} |")

if PS and (D / "sim_spectra_ps.jsonl").exists():
    from shellbuckle.simulate.compare import fit_moduli, mesh_cutoff_x, rg_spectrum

    spec_groups = {}
    for r in load_journal(D / "sim_spectra_ps.jsonl").values():
        if r["status"] == "ok" and "flm2" in r["result"] and not r["result"]["collapsed"]:
            s = r["spec"]
            spec_groups.setdefault((s["gamma"], s["n_vertices"], s["tbar"], s["p_ratio"]), []).append(r["result"])
    for (g, nv, tb, pr), res in sorted(spec_groups.items()):
        ls = np.array(res[0]["l"])
        ratio = np.array([np.array(x["flm2_harmonic"]) / np.array(x["flm2"]) for x in res])  # D_sim / D_harm
        n = ratio.shape[0]
        m, e = ratio.mean(0), ratio.std(0, ddof=1) / math.sqrt(n)
        blk = np.mean([np.array(x["flm2_err"]) / np.array(x["flm2"]) for x in res], axis=0) * m / math.sqrt(n)
        # with 3-4 seeds the spread over seeds is itself uncertain by ~40 %: quote the larger of the two
        e_seed, e = e, np.maximum(e, blk)
        rg = rg_spectrum(tb, g, pr, ls)
        rgm = rg_spectrum(tb, g, pr, ls, x_max=mesh_cutoff_x(res[0]["mean_edge"], g))
        print()
        print(f"Tbar = {tb:g}, p = {pr:g} p_c(0), gamma = {g:g}, V = {nv}, {n} seeds × {res[0]['samples']} samples "
              f"(mean over seeds; error: the larger of the standard error over seeds and the block error of the mean)")
        print()
        print("| l | " + " | ".join(str(v) for v in ls) + " |")
        print("|---" * (len(ls) + 1) + "|")
        print("| simulation D/D_harm | " + " | ".join(f"{a:.3f}({round(1000 * b)})" for a, b in zip(m, e)) + " |")
        print("| error over seeds / block error | " + " | ".join(f"{a:.3f} / {b:.3f}" for a, b in zip(e_seed, blk))
              + " |")
        print("| one-loop RG D_R(T)/D_R(0) | " + " | ".join("—" if not np.isfinite(v) else f"{v:.3f}"
                                                        for v in rg["ratio"]) + " |")
        print("| RG, cutoff at the mesh | " + " | ".join("—" if not np.isfinite(v) else f"{v:.3f}"
                                                     for v in rgm["ratio"]) + " |")
        print("| (sim − RG)/σ | " + " | ".join("—" if not np.isfinite(v) else f"{(a - v) / b:+.1f}"
                                              for a, b, v in zip(m, e, rg["ratio"])) + " |")
        kT, R0 = res[0]["kT"], res[0]["R0"]
        dD = np.array([kT / R0**2 * (1 / np.array(x["flm2"]) - 1 / np.array(x["flm2_harmonic"])) for x in res])
        coef, err, chi = fit_moduli(ls, dD.mean(0), dD.std(0, ddof=1) / math.sqrt(n) * e / e_seed, res[0]["nu"], R0)
        pc0 = 4.0 * g**-0.5
        print()
        print(f"Fit of constant shifts over l = {ls[0]}..{ls[-1]}: kappa_R/kappa = {1 + coef[0] * g:.3f} ± "
              f"{err[0] * g:.3f}, Y_R/Y = {1 + coef[1]:.3f} ± {err[1]:.3f}, (p_R − p)/p_c(0) = "
              f"{coef[2] / pc0:.3f} ± {err[2] / pc0:.3f} (chi²/dof = {chi:.2f}).")
