"""The per-model table of docs/notes/models.md ("Every solver, per built-in model"): p_c under each criterion, the
barrier at three pressures (the model's Pogorelov form and its axisymmetric shell), the activation p_c.

    PYTHONPATH=$PWD python research/models_table.py [--substrate]  # prints Markdown (about 1-2 min)

--substrate adds the substrate's dimple onset (axisym.dimple_onset, default mesh and twice it) and its barrier near
and above the onset (about 1 min more).

Accuracy: RG p_c to p_tol = 1e-8 (default Accuracy); Pogorelov barriers to ~1e-14 relative of the model's
leading-order form (the model's ridge is the paper's: an approximation, see the axisymmetric column);
axisymmetric barriers with the Richardson estimate |F_2n - F_n|/3 of the mesh error.
"""

from __future__ import annotations

import sys

import shellbuckle as sb
from shellbuckle import api, errors, models
from shellbuckle.barrier import axisym, model_pogorelov

MODELS = (("paper", {}), ("tension", {"tension": 0.5}), ("substrate", {"K": 1.0}), ("kappa6", {"kappa6": 0.1}),
          ("running-kappa6", {}))
TBAR, GAMMA, NU = 1.0, 1e5, 1.0 / 3.0
P_RATIOS = (0.5, 0.7, 0.9)  # p/p_c(model)
AXI_GAMMA, AXI_NU = 1e4, 0.3


def _cell(v, fmt=".6f"):
    return "—" if v is None else format(v, fmt)


def pc_rows():
    crit = ("dr", "kn", "kappa", "activation", "combined-dr", "combined-kn")
    print(f"p_c/p_c(0) at T̄ = {TBAR:g}, γ = {GAMMA:g}, ν = 1/3, ln(t/τ) = 1; activation and combined with the "
          "model's Pogorelov barrier (`--barrier-model pogorelov`); `*` untrusted (flags in the record)")
    print()
    print("| model | classical | " + " | ".join(crit) + " |")
    print("|---|---|" + "---|" * len(crit))
    for name, params in MODELS:
        m = None if name == "paper" else name
        cells = []
        for c in crit:
            try:
                rec = api.pc_record(c, TBAR, GAMMA, nu=NU, barrier_model="pogorelov", model=m,
                                       model_params=params)
                cells.append(_cell(rec["pc_ratio"]) + ("" if rec["trusted"] else "*"))
            except errors.InputError as exc:
                cells.append("refused: " + str(exc).split(":")[0][:40])
        classical = models.load(name).classical_pc_ratio(params)
        print(f"| {name} {params or ''} | {classical:.6f} | " + " | ".join(cells) + " |")
    print()


def barrier_rows():
    print(f"F_B/(Y R0²) at p/p_c(model), γ = {AXI_GAMMA:g}, ν = {AXI_NU}: the model's Pogorelov form (paper ridge) "
          "and its axisymmetric shell (± the mesh error |F_2n - F_n|/3); `—` no barrier (no dimple state)")
    print()
    print("| model | method | " + " | ".join(f"p/p_c = {p}" for p in P_RATIOS) + " |")
    print("|---|---|" + "---|" * len(P_RATIOS))
    for name, params in MODELS:
        sm = None if name == "paper" else name
        for method, gamma, nu in (("pogorelov", AXI_GAMMA, AXI_NU), ("simulate", AXI_GAMMA, AXI_NU)):
            cells = []
            for p in P_RATIOS:
                try:
                    b = sb.barrier(p, gamma, nu, model=method, shell_model=sm, model_params=params or None)
                    v = _cell(b.F_B_over_YR0sq, ".4e")
                    if b.error_estimate is not None:
                        v += f" ± {b.error_estimate:.1e}"
                    cells.append(v + ("" if b.trusted else "*"))
                except axisym.NoDimpleState:
                    cells.append("— (no dimple state)")
                except Exception as exc:  # noqa: BLE001 - a row of a table: say what failed
                    cells.append(f"{type(exc).__name__}: {str(exc)[:50]}")
            print(f"| {name} | {method} | " + " | ".join(cells) + " |")
    print()


SUB = {"K": 1.0}
SUB_GAMMAS = (1e3, 1e4, 1e5)
SUB_P = (0.85, 0.9, 0.95)  # the onset lies at 0.84-0.88


def substrate_rows():
    """The substrate's dimple onset at two meshes (Richardson value and |Δ|/3) and its barrier above it."""
    print(f"Substrate K = 1, ν = {AXI_NU}: dimple onset p_on/p_c(model) (the force minimum touches zero; below it "
          "no dimple state and no barrier)")
    print()
    print("| γ | n | p_on (n) | p_on (2n) | Richardson | ± | ζ_on/R0 | s |")
    print("|---|---|---|---|---|---|---|---|")
    for g in SUB_GAMMAS:
        n = axisym.default_elements(g)
        a, b = (axisym.dimple_onset(g, AXI_NU, "substrate", SUB, bracket=(0.6, 0.97), n_nodes=m) for m in (n, 2 * n))
        ya, yb = a["p_on_over_p_c_model"], b["p_on_over_p_c_model"]
        print(f"| {g:g} | {n} | {ya:.5f} | {yb:.5f} | {yb + (yb - ya) / 3:.5f} | {abs(yb - ya) / 3:.1e} | "
              f"{b['zeta_on']:.4f} | {a['seconds'] + b['seconds']:.1f} |")
    mb = model_pogorelov.bind("substrate", SUB)
    lo, hi = 0.5, 1.5  # Pogorelov: the first x = p/p_c(0) with a finite h_max
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if model_pogorelov.h_max(mb, mid, AXI_NU) == float("inf") else (lo, mid)
    print(f"\nPogorelov (paper ridge): p_on = {hi:.6f} p_c(0) = {hi / mb.classical_pc_ratio:.6f} p_c(model)\n")
    print("| γ | p/p_c(model) | F_B/(Y R0²) axisym | ± | ζ_B/R0 | Pogorelov (paper ridge) | axisym/Pogorelov |")
    print("|---|---|---|---|---|---|---|")
    for g in SUB_GAMMAS[:2]:
        for y in SUB_P:
            pg = model_pogorelov.barrier(mb, y * mb.classical_pc_ratio, g, AXI_NU)
            try:
                r = axisym.barrier(g, AXI_NU, y, model="substrate", model_params=SUB)
            except axisym.NoDimpleState:
                print(f"| {g:g} | {y} | — (no dimple state) | | | {pg:.4e} | |")
                continue
            print(f"| {g:g} | {y} | {r.F_B_over_YR2:.5e} | {r.error_estimate:.1e} | {r.zeta_B_over_R0:.4f} | "
                  f"{pg:.4e} | {r.F_B_over_YR2 / pg:.3f} |")
    print()


if __name__ == "__main__":
    pc_rows()
    barrier_rows()
    if "--substrate" in sys.argv:
        substrate_rows()
    sys.exit(0)
