"""What accuracy costs for the 3D saddle: vertices -> error against the axisymmetric barrier -> seconds.

``saddle_table(gamma, p_ratio, meshes)`` runs the index-1 saddle search (records.saddle_barrier, the default direct
solver) from the axisymmetric start on every mesh of ``meshes`` ((frequency, grading) pairs of the icosahedral mesh)
and, for every three meshes of one grading, the observed order and the Richardson limit (records.sequence_estimate).
Each row: the mesh, its vertices and edges per elastic length (at the fine pole of a graded mesh), F_B, its error
against the axisymmetric barrier (shellbuckle.barrier.axisym, itself uncertain by F_B_axisym_error) and the wall time
of the search plus the compressed sphere (the axisymmetric barrier, computed once, is not in it).  Printed by
`shellbuckle accuracy --saddle` (shellbuckle/cli/accuracy.py).
"""

from __future__ import annotations

import time

from . import records as rc

# the two sequences of docs/notes/shapes/ at gamma 1e5: the earlier default (uniform, 10892 V and its 0.8 n, 0.64 n)
# and the graded default (a = -0.7, 5762 V and its sequence)
MESHES_1E5 = ((21, 0.0), (26, 0.0), (33, 0.0), (15, -0.7), (19, -0.7), (24, -0.7))


def saddle_table(gamma: float = 1e5, p_ratio: float = 0.6, meshes=MESHES_1E5, nu: float = 0.3,
                 progress=None) -> dict:
    """{"axisym": (F_B, error), "rows": [...], "sequences": [...]} (module docstring)."""
    from shellbuckle.barrier.axisym import barrier as axisym_barrier

    ax = axisym_barrier(gamma, nu, p_ratio)
    rows = []
    for n, a in meshes:
        t0 = time.perf_counter()
        r = rc.saddle_barrier(gamma, nu, p_ratio, "ico", n, axisym=ax, grading=a, maxit=80)
        ok = bool(r["is_saddle"] and r["F_B_over_YR2"] > 0)
        rows.append({"frequency": n, "grading": a, "n_vertices": r["n_vertices"],
                     "edges_per_elastic_length": r["edges_per_elastic_length"], "F_B": r["F_B_over_YR2"],
                     "accepted": ok, "relative_error": r["F_B_over_YR2"] / ax.F_B_over_YR2 - 1.0,
                     "iterations": r["newton_iterations"], "seconds": time.perf_counter() - t0})
        if progress is not None:
            progress.update(1)
    seqs = []
    for a in sorted({a for _, a in meshes}, reverse=True):
        rs = sorted((r for r in rows if r["grading"] == a and r["accepted"]), key=lambda r: -r["frequency"])
        if len(rs) >= 3:
            rs = rs[:3]
            est = rc.sequence_estimate([1.0 / r["edges_per_elastic_length"] for r in rs], [r["F_B"] for r in rs])
            lim = est["F_B_richardson"]
            seqs.append({"grading": a, "frequencies": [r["frequency"] for r in rs],
                         "n_vertices": [r["n_vertices"] for r in rs], **est,
                         "limit_relative_error": None if lim is None else lim / ax.F_B_over_YR2 - 1.0,
                         "seconds": sum(r["seconds"] for r in rs)})
    return {"gamma": gamma, "p_ratio": p_ratio, "nu": nu, "F_B_axisym": ax.F_B_over_YR2,
            "F_B_axisym_error": ax.error_estimate, "rows": rows, "sequences": seqs}


def print_saddle_table(t: dict, log=print) -> None:
    log(f"3D saddle (index 1, ico mesh) at gamma = {t['gamma']:g}, nu = {t['nu']}, p/p_c = {t['p_ratio']}: against "
        f"the axisymmetric barrier {t['F_B_axisym']:.6e} +- {t['F_B_axisym_error']:.1e}")
    log(f"{'mesh':<16s} {'vertices':>8s} {'edges/l':>7s} {'F_B/(Y R0^2)':>13s} {'error':>8s} {'its':>4s} {'time':>8s}")
    for r in t["rows"]:
        mesh = f"n={r['frequency']}" + (f" a={r['grading']:g}" if r["grading"] else " uniform")
        log(f"{mesh:<16s} {r['n_vertices']:8d} {r['edges_per_elastic_length']:7.2f} {r['F_B']:13.6e} "
            f"{100 * r['relative_error']:+7.2f}% {r['iterations']:4d} {r['seconds']:7.1f}s"
            + ("" if r["accepted"] else "  (not an index-1 saddle)"))
    for s in t["sequences"]:
        name = "uniform" if not s["grading"] else f"graded a={s['grading']:g}"
        if s["F_B_richardson"] is None:
            log(f"three meshes, {name} ({'/'.join(map(str, s['n_vertices']))} V): observed order "
                f"{s['observed_order']}, not confirmed: no limit")
            continue
        log(f"three meshes, {name} ({'/'.join(map(str, s['n_vertices']))} V): observed order "
            f"{s['observed_order']:.3f}, Richardson limit {s['F_B_richardson']:.6e} +- {s['F_B_richardson_error']:.1e} "
            f"({100 * s['limit_relative_error']:+.3f}% against axisym), {s['seconds']:.1f}s")
