"""The `bench` command: `shellbuckle bench [rg|sweep|shell3d|sampler]` runs one bench of shellbuckle/bench/ and prints it.

    shellbuckle bench [rg]      speed of the RG flow and p_c against the lambdify + solve_ivp baseline (ratios)
    shellbuckle bench sweep     sweep throughput per backend (serial, processes, Dask LocalCluster)
    shellbuckle bench shell3d   one constrained minimisation of the 3D shell, ours against the old path
    shellbuckle bench sampler   the Langevin sampler against this machine's limit and OpenMM (if installed)
"""

from __future__ import annotations

import json
import os

from shellbuckle.cli import options
from shellbuckle.errors import UsageError

# the options of each bench (dest -> bench): an option of another bench is an input error
OWNER = {
    "points": "rg", "processes": "rg", "no_startup": "rg", "no_progress": "rg",
    "tbar_num": "sweep", "gamma_num": "sweep", "criterion": "sweep", "default_accuracy": "sweep",
    "workers": "sweep", "compile_check": "sweep", "prange": "sweep",
    "frequencies": "shell3d", "evolver": "shell3d", "dr2": "shell3d", "saddle": "shell3d",
    "sampler_vertices": "sampler", "sampler_steps": "sampler",
}


def add_cli(sub):
    """Add the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="speed: rg (default; against the lambdify + solve_ivp baseline, ratios), "
                                      "sweep (throughput per backend), shell3d (3D minimisation, ours vs old), "
                                      "sampler (ours vs the hardware limit and OpenMM)")
    p.add_argument("which", nargs="?", choices=("rg", "sweep", "shell3d", "sampler"), default="rg",
                   help="the bench (default rg)")
    p.add_argument("--json", action="store_true", help="rg, shell3d, sampler: print the rows as JSON")
    g = p.add_argument_group("rg")
    options.add_argument(g, "--points", default=200, help="Tbar values of the Fig. pcs curve")
    options.add_argument(g, "--processes", default=2, help="worker processes")
    g.add_argument("--no-startup", action="store_true", help="skip the whole-process start-up cases")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    g = p.add_argument_group("sweep")
    g.add_argument("--tbar-num", type=options.bounded_int("--tbar-num"), default=16, help="Tbar values of the grid")
    g.add_argument("--gamma-num", type=options.bounded_int("--gamma-num"), default=12, help="gamma values of the grid")
    g.add_argument("--criterion", default="kn", help="criterion of the grid")
    g.add_argument("--default-accuracy", action="store_true", help="Accuracy() instead of rtol=1e-8, atol=1e-10")
    options.add_argument(g, "--workers", default=None, help="processes / Dask workers (default: all cores)")
    g.add_argument("--compile-check", action="store_true", help="also time a first point with an empty numba cache")
    g.add_argument("--prange", action="store_true", help="also compare numba prange threads with processes")
    g = p.add_argument_group("shell3d")
    g.add_argument("--frequencies", default="16,24,32", help="icosahedral frequencies n (V = 10 n^2 + 2)")
    g.add_argument("--evolver", default="", help="Evolver refinements R, comma separated (e.g. 4 -> 3074 V)")
    g.add_argument("--dr2", default="", help="ico frequencies for the Delta R^2-constrained case, e.g. 12,24")
    g.add_argument("--saddle", default="", help="ico frequencies for the gamma = 1e5 saddle case, e.g. 33 (10892 V)")
    g = p.add_argument_group("sampler")
    g.add_argument("--sampler-vertices", type=options.bounded_int("--sampler-vertices", 200_000), default=1962,
                   help="vertices of the icosahedral mesh (default 1962: resolved at gamma = 1e5)")
    g.add_argument("--sampler-steps", type=options.bounded_int("--sampler-steps", 10**7), default=400,
                   help="BAOAB steps per timed block (best of 3)")
    p.set_defaults(func=lambda a: cmd_bench(a, p))
    return p


def cmd_bench(a, parser) -> int:
    for dest, which in OWNER.items():
        if which != a.which and getattr(a, dest) != parser.get_default(dest):
            flag = "--" + dest.replace("_", "-")
            raise UsageError(f"{flag} is an option of `shellbuckle bench {which}`, not of `bench {a.which}`",
                             "shellbuckle bench")
    if a.which == "sweep" and a.json:
        raise UsageError("--json is an option of `bench rg` and `bench shell3d`, not of `bench sweep`",
                         "shellbuckle bench")
    return {"rg": _rg, "sweep": _sweep, "shell3d": _shell3d, "sampler": _sampler}[a.which](a)


def _sampler(a) -> int:
    from shellbuckle.bench import sampler as bs

    if a.sampler_vertices < 12 or a.sampler_steps < 1:
        raise UsageError(f"--sampler-vertices = {a.sampler_vertices}, --sampler-steps = {a.sampler_steps}: need at "
                         "least 12 vertices and 1 step", "shellbuckle bench")
    out = bs.run_bench(a.sampler_vertices, a.sampler_steps, note=lambda line: print(line, flush=True))
    _sampler_summary(out)
    if a.json:
        print(json.dumps(out))
    return 0


def _rg(a) -> int:
    from shellbuckle.bench.rg import fmt_seconds, run_bench

    rows = run_bench(curve_points=a.points, processes=a.processes, startup=not a.no_startup,
                     progress=not a.no_progress)
    if a.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'case':<62s} {'ours':>10s} {'baseline':>10s} {'ratio':>8s} {'target':>10s}  notes")
    for r in rows:
        if r["target"] is None:
            tgt, flag = "(variant)", ""
        else:
            tgt = fmt_seconds(r["target"]) if r["target_kind"] == "time" else f">= {r['target']:.0f}x"
            flag = "ok" if r["met"] else "MISSED"
        print(f"{r['case']:<62s} {fmt_seconds(r['ours_s']):>10s} {fmt_seconds(r['baseline_s']):>10s} "
              f"{r['ratio']:7.1f}x {tgt:>10s} {flag:>6s}  {r['notes']}")
    return 0


def _sweep(a) -> int:
    from shellbuckle import sweep
    from shellbuckle.bench import sweep as sb
    from shellbuckle.sweep.backends import default_workers

    workers = a.workers or default_workers()
    spec = sb.bench_spec(a.tbar_num, a.gamma_num, a.criterion, a.default_accuracy)
    n = len(sweep.load_spec(spec).points())
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"bench_sweep: {n} points, criterion {a.criterion}, {workers} cores, load average {load:.2f}", flush=True)
    out = sb.run_backends(spec, workers, note=lambda line: print(line, flush=True))
    results, mismatches = out["results"], out["mismatches"]
    base = results[0][1].points_per_second
    print()
    print(
        f"{'backend':<30s} {'points/s':>9s} {'speed-up':>8s} {'tasks':>6s} {'chunk':>6s} {'compute/task':>13s} "
        f"{'overhead/task':>14s} {'no-op task':>11s} {'fresh worker':>13s} {'cpu/compute':>11s} {'cpu/point':>10s}"
    )
    for name, rep in results:
        rt = "" if rep.roundtrip_seconds is None else f"{1e3 * rep.roundtrip_seconds:.2f} ms"
        fw = f"{max(rep.worker_first_point_seconds):.2f} s" if rep.worker_first_point_seconds else ""
        print(
            f"{name:<30s} {rep.points_per_second:9.1f} {rep.points_per_second / base:7.2f}x {rep.tasks:6d} "
            f"{rep.chunk:6d} {1e3 * rep.compute_per_task:10.1f} ms {1e3 * rep.overhead_per_task:11.1f} ms "
            f"{rt:>11s} {fw:>13s} {rep.cpu_seconds / max(rep.compute_seconds, 1e-12):11.2f} "
            f"{1e3 * rep.cpu_seconds / max(1, rep.computed - rep.calibration_points):7.1f} ms"
        )
    print()
    print(
        "points/s: whole run_sweep wall time (calibration, rows written with fsync, final sort) over the points; "
        "overhead/task = (parallel wall x workers - compute) / tasks; fresh worker = import + first point in a "
        "spawned worker, kernels loaded from numba's on-disk cache; cpu/compute < 1: the workers waited for a core "
        "(other processes on the machine); cpu/point: CPU time of the computing workers per point (calibration "
        "points excluded), which does not depend on the load"
    )
    if hasattr(os, "getloadavg"):
        print(f"load average at the end {os.getloadavg()[0]:.2f} (above {workers}: other processes share the cores)")
    if mismatches:
        print(f"MISMATCH: {', '.join(mismatches)} differ from the serial rows")
    else:
        print("all backends wrote the same rows as the serial run (floats compared by repr)")
    if a.compile_check:
        print(
            f"first point in a new interpreter: {sb.first_point_seconds(False):.2f} s with numba's cache, "
            f"{sb.first_point_seconds(True):.2f} s with an empty cache (compiling)"
        )
    if a.prange:
        for name, v in sb.prange_vs_processes(workers=workers):
            print(f"  {name:<40s} {v:10.2f}")
    return 1 if mismatches else 0


def _ints(text: str, flag: str) -> list[int]:
    """A comma-separated list of whole numbers ('' -> none)."""
    try:
        return [int(s) for s in text.split(",") if s]
    except ValueError:
        raise UsageError(f"{flag} = {text!r}: comma-separated whole numbers expected, e.g. 16,24", "shellbuckle bench") from None


def _shell3d(a) -> int:
    """The 3D-shell bench: each case prints its row as it finishes (one line per mesh, flushed)."""
    from shellbuckle.bench import shell3d as b3

    freqs, refinements = _ints(a.frequencies, "--frequencies"), _ints(a.evolver, "--evolver")
    dr2, saddle = _ints(a.dr2, "--dr2"), _ints(a.saddle, "--saddle")
    rows, se_rows, dr2_rows, saddle_rows = [], [], [], []
    if freqs:
        print(f"one constrained minimisation, gamma = {b3.GAMMA:g}, nu = {b3.NU}, p/p_c = {b3.P_RATIO}, "
              f"zeta = {b3.ZETA} R0 (ico mesh, from the compressed sphere)")
        print(f"{'V':>7} {'ours s':>8} {'old s':>8} {'ratio':>6} {'target':>7} {'Newton':>6} {'old':>4} "
              f"{'|dE| old-ours':>13} {'sphere s':>8} {'setup s':>7}")
    for n in freqs:
        m = b3.mn.oriented(b3.icosphere(n))
        r = b3.constrained_case(m)
        rows.append(r)
        tgt = f"{b3.TARGET_10K:.0f} s" if r["n_vertices"] >= 9000 else "-"
        print(f"{r['n_vertices']:>7} {r['ours_seconds']:8.2f} {r['old_seconds']:8.2f} {r['ratio']:6.2f} {tgt:>7} "
              f"{r['newton_iterations']:>6} {r['old_iterations']:>4} {r['energy_difference']:13.1e} "
              f"{r['sphere_seconds']:8.2f} {r['setup_seconds']:7.2f}", flush=True)
    for R in refinements:
        r = b3.evolver_case(R)
        se_rows.append(r)
        print(f"Evolver refined cube R = {R}, V = {r['n_vertices']}: Evolver {r['evolver_seconds']:.2f} s, "
              f"F(zeta) = {r['evolver_F_zeta']:.6e}; ours {r['ours_total_seconds']:.2f} s (sphere + constrained), "
              f"F(zeta) = {r['ours_F_zeta']:.6e}; ours/Evolver - 1 = {r['relative_difference']:+.2e}; "
              f"time ratio Evolver/ours = {r['evolver_seconds'] / r['ours_total_seconds']:.2f}", flush=True)
    if dr2:
        print(f"Delta R^2-constrained minima, gamma = {b3.DR2_GAMMA:g}, p/p_c = {b3.DR2_P_RATIO}, targets "
              f"{'/'.join(str(f) for f in b3.DR2_FRACTIONS)} v_B (rising branch, K indefinite): PARDISO LDL^T (ours) "
              "vs CHOLMOD/SuperLU (old)")
        print(f"{'V':>7} {'ours s':>8} {'old s':>8} {'ratio':>6} {'Newton':>6} {'old':>4} {'max|dx|':>9} "
              f"{'max rel dF':>10} {'factor ours':>11} {'old':>7} {'ratio':>6} {'n_-(K)':>6}")
    for n in dr2:
        r = b3.dr2_case(n)
        dr2_rows.append(r)
        print(f"{r['n_vertices']:>7} {r['pardiso']['seconds']:8.2f} {r['superlu']['seconds']:8.2f} {r['ratio']:6.2f} "
              f"{r['pardiso']['newton_iterations']:>6} {r['superlu']['newton_iterations']:>4} "
              f"{r['max_state_difference']:9.1e} {r['max_relative_F_difference']:10.1e} "
              f"{r['pardiso']['factor_seconds']:10.3f}s {r['superlu']['factor_seconds']:6.3f}s "
              f"{r['factor_ratio']:6.2f} {r['pardiso']['n_negative_K']!s:>6}", flush=True)
    saddle_rows = _saddle_rows(b3, saddle)
    if a.json:
        print(json.dumps({"constrained": rows, "evolver": se_rows, "dr2": dr2_rows, "saddle": saddle_rows}))
    return 0


def _sampler_summary(out: dict) -> None:
    """The table: each kernel's time per vertex-step, over the scalar and the SIMD limit; vertex-steps/s."""
    lim = out["limits"]
    for k in ("scalar", "simd"):
        r = lim[k]
        print(f"limit per vertex-step, {k:>6s}: {1e9 * r['seconds']:6.1f} ns = max(flops {1e9 * r['flops_s']:.1f}, "
              f"div/sqrt {1e9 * r['divsqrt_s']:.1f}, memory {1e9 * r['memory_s']:.1f} ns)")
    print(f"{'case':<24s} {'ns/vertex-step':>15s} {'M v-steps/s':>12s} {'/scalar limit':>14s} {'/SIMD limit':>12s}")
    rows = [(k, v) for k, v in out["ours_seconds"].items()] + [("fast+self-avoid/1", out["self_avoid_seconds"]),
                                                               ("simd+self-avoid/1", out["self_avoid_simd_seconds"])]
    rows.append(("2 replicas (fast)", 2.0 / out["replicas_vertex_steps_per_s"]))
    rows.append(("2 replicas (simd)", 2.0 / out["replicas_simd_vertex_steps_per_s"]))
    for p in out["peer"]:
        rows.append((f"OpenMM CPU/{p['threads']}", 1.0 / p["vertex_steps_per_s"]))
    for name, sec in rows:
        print(f"{name:<24s} {1e9 * sec:15.1f} {1e-6 / sec:12.2f} {sec / lim['scalar']['seconds']:13.2f}x "
              f"{sec / lim['simd']['seconds']:11.2f}x")
    print("(2 replicas: seconds per vertex-step per core; the ratios are per core)")


def _saddle_rows(b3, freqs) -> list[dict]:
    """The --saddle case: ours (the default graded mesh, direct solver) against old (uniform ico n, preconditioned CG),
    and the direct solver on the uniform mesh, in one run; one block per n."""
    rows = []
    for n in freqs:
        r = b3.saddle_case(n)
        rows.append(r)
        print(f"index-1 saddle, gamma = {r['gamma']:g}, p/p_c = {r['p_ratio']}, from the axisymmetric start "
              f"(axisymmetric F_B = {r['F_B_axisym']:.6e})")
        print(f"{'path':<34s} {'V':>6} {'edges/l':>7} {'its':>4} {'seconds':>8} {'F_B/axisym':>10} {'sphere s':>8}")
        for key, name in (("ours", "ours: graded, direct LDL^T"), ("direct_uniform", "uniform, direct LDL^T"),
                          ("old", "old: uniform, preconditioned CG")):
            o = r[key]
            mesh = f"n={o['frequency']}" + (f" a={o['grading']:g}" if o["grading"] else "")
            print(f"{name + ' (' + mesh + ')':<34s} {o['n_vertices']:>6} {o['edges_per_elastic_length']:7.2f} "
                  f"{o['iterations']:>4} {o['seconds']:8.2f} {o['ratio_to_axisym']:10.5f} {o['sphere_seconds']:8.2f}"
                  + ("" if o["is_saddle"] else "  (not an index-1 saddle)"))
        print(f"ratio old / ours = {r['ratio']:.2f}; solver alone (same uniform mesh) old / direct = "
              f"{r['solver_ratio']:.2f}, |dF_B|/F_B = {r['F_B_relative_difference']:.1e}", flush=True)
    return rows
