"""Tables of docs/simulation.md from the study journals (docs/data/sim_*.jsonl) and the theory (sim_theory.json).

    python tools/simulation_tables.py
"""

import json
import math
from pathlib import Path

import numpy as np

from shellbuckle.simulate.study import load_journal

D = Path(__file__).resolve().parent.parent / "docs" / "data"


def stats(v):
    v = np.array([x for x in v if x is not None], float)
    if v.size == 0:
        return "—"
    if v.size == 1:
        return f"{v[0]:.3f} (1 run)"
    return f"{v.mean():.3f} ± {v.std(ddof=1) / math.sqrt(v.size):.3f}"


ramps = [r for r in load_journal(D / "sim_ramps.jsonl").values() if r["status"] == "ok"]
theory = {(t["gamma"], t["tbar"]): t for t in json.loads((D / "sim_theory.json").read_text())}
# one run per (gamma, tbar, rate, seed): a rerun with the onset recorded replaces the first run
# (same seed, same trajectory: the collapse pressures agree to 1e-8)
best = {}
for r in ramps:
    s = r["spec"]
    key = (s["gamma"], s["tbar"], s["rate"], s["seed"])
    if key not in best or s.get("onset"):
        best[key] = r
groups = {}
for (g, tb, rate, _), r in sorted(best.items()):
    groups.setdefault((g, tb, rate), []).append(r)
print("| γ | V | Tbar | rate | runs | collapse (5 % drop) | onset (3σ band) | ε_mesh | notes |")
print("|---|---|---|---|---|---|---|---|---|")
for (g, tb, rate), rs in sorted(groups.items()):
    res = [r["result"] for r in rs]
    notes = sorted({x["note"].split(":")[0] for x in res if x["note"]})
    a = res[0]["mean_edge"]
    eps = math.sqrt(tb * g**-1.5 / a**2)
    print(f"| {g:g} | {res[0]['n_vertices']} | {tb:g} | {rate:g} | {len(res)} | "
          f"{stats([x['p_ratio_mesh'] for x in res])} | {stats([x.get('p_onset_ratio_mesh') for x in res])} | "
          f"{eps:.2f} | {'; '.join(notes)} |")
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
