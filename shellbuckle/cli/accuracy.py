"""The `accuracy` command: the work-precision tables of shellbuckle/rg/accuracy.py, printed (and plotted), and
with --sampler the thermal sampler's table (shellbuckle/simulate/cost.py: seeds -> standard error of p_c -> CPU)."""

from __future__ import annotations

from shellbuckle.rg.accuracy import RTOLS, threshold_study, touching_work_precision, work_precision


def print_touching(rows, log=print):
    r0 = rows[0]
    radau = r0["radau"]
    log(f"D_R critical pressure in the touching regime, Tbar = {r0['tbar']:g}: reference {r0['reference']:.8f} "
        f"(limit, stiff rtol 1e-13, floor 1e-6, estimate {r0['reference_estimate']:.1e})"
        + (f"; Radau reference {radau[0]} +- {radau[1]:.0e}" if radau else ""))
    log(f"{'setting':<30s} {'p_c/p_c(0)':>12s} {'|error|':>9s} {'estimate':>9s} {'time':>9s} {'RHS evals':>10s}")
    for r in rows:
        est = "-" if r["error_estimate"] is None else f"{r['error_estimate']:.1e}"
        log(f"{r['setting']:<30s} {r['pc_ratio']:12.8f} {r['error']:9.1e} {est:>9s} {r['seconds'] * 1e3:7.1f}ms "
            f"{r['nfev']:10d}" + ("" if r["converged"] else "  (not converged)"))


def print_tables(wp, th, log=print):
    log("Work-precision of p_c(T)/p_c(0) at Tbar = %g, gamma = %g (reference rtol = 1e-13)"
        % (wp[0]["tbar"], wp[0]["gamma"]))
    log(f"{'criterion':<9s} {'rtol':>7s} {'p_c/p_c(0)':>16s} {'|error|':>9s} {'time':>9s} {'RHS evals':>10s}")
    for r in wp:
        err = "-" if r["error"] is None else f"{r['error']:.1e}"
        pc = "-" if r["pc_ratio"] is None else f"{r['pc_ratio']:.12f}"
        log(f"{r['criterion']:<9s} {r['rtol']:7.0e} {pc:>16s} {err:>9s} {r['seconds'] * 1e3:7.2f}ms {r['nfev']:10d}")
    seen = set()
    for r in wp:
        if r["criterion"] not in seen:
            seen.add(r["criterion"])
            ref_err = "-" if r["reference_error"] is None else f"{r['reference_error']:.1e}"
            log(f"  reference {r['criterion']}: {r['reference']}, |p(1e-13) - p(1e-12)| = {ref_err}")
    log("")
    log("D_R criterion against its threshold r = D_R/m (p_c is the limit threshold -> 0)")
    log(f"{'Tbar':>8s} {'threshold':>9s} {'p_c/p_c(0)':>14s} {'time':>9s} {'RHS evals':>10s}")
    for r in th:
        pc = "-" if r["pc_ratio"] is None else f"{r['pc_ratio']:14.10f}"
        log(f"{r['tbar']:8.0e} {r['dr_threshold']:9.0e} {pc:>14s} {r['seconds'] * 1e3:7.1f}ms {r['nfev']:10d}"
            + ("" if r["converged"] else "  (some flows hit max_steps)"))


def plot(wp, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    for crit in sorted({r["criterion"] for r in wp}):
        rs = [r for r in wp if r["criterion"] == crit and r["error"]]
        a.loglog([r["seconds"] for r in rs], [max(r["error"], 1e-16) for r in rs], "o-", label=crit)
        b.loglog([r["nfev"] for r in rs], [max(r["error"], 1e-16) for r in rs], "o-", label=crit)
    a.set(xlabel="wall time per p_c [s]", ylabel="|p_c error| / p_c(0)", title="work-precision (time)")
    b.set(xlabel="RHS evaluations per p_c", title="work-precision (evaluations)")
    a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def print_sampler(t: dict, log=print) -> None:
    """The sampler table of simulate.cost.sampler_table: per rate, seeds -> standard error of p_c -> CPU time."""
    log(f"Thermal criterion (collapse ramps) at gamma = {t['gamma']:g}, {t['n_vertices']} vertices, Tbar = "
        f"{t['tbar']:g}: the standard error of p_c/p_c(0) over n seeds against CPU time")
    log(f"measured: {t['seeds']} ramps per rate on this machine (one core); SE = s/sqrt(n) with s the seeds' sample "
        "std, CPU = n x the measured CPU per ramp; rows above the measured seeds are extrapolated (*)")
    for r in t["rates"]:
        log(f"rate {r['rate']:g} p_c(0)/time: {r['steps_per_ramp']:.0f} steps and {r['cpu_per_ramp']:.2f} s CPU per "
            f"ramp; p_c/p_c(0) = {r['mean']:.4f}, s = {r['std']:.4f} (+- {100 * r['std_rel_uncertainty']:.0f} %), "
            f"{r['answered']}/{r['ramps']} ramps collapsed")
        log(f"  {'seeds':>6s} {'SE(p_c)/p_c(0)':>15s} {'CPU':>10s}")
        for row in r["rows"]:
            log(f"  {row['seeds']:6d} {row['se']:15.4f} {row['cpu_seconds']:9.1f}s" + ("" if row["measured"] else " *"))
    if len(t["rates"]) > 1:
        m = [r["mean"] for r in t["rates"]]
        log(f"ramp-rate bias: p_c(rate {t['rates'][0]['rate']:g}) - p_c(rate {t['rates'][-1]['rate']:g}) = "
            f"{m[0] - m[-1]:+.4f} p_c(0) (a slower ramp lowers p_c where collapse is activated: a bias no number of "
            "seeds removes)")


def cmd_sampler(a) -> int:
    from shellbuckle import errors, params
    from shellbuckle.progress import Progress
    from shellbuckle.simulate.cost import sampler_table

    rates = tuple(params.check("p_rate", r, "--sampler-rates") for r in a.sampler_rates)
    if any(r <= 0.0 for r in rates):
        raise errors.InputError(f"--sampler-rates = {' '.join(map(repr, a.sampler_rates))}: ramp rates must be > 0")
    if a.sampler_seeds < 2:
        raise errors.InputError(f"--sampler-seeds = {a.sampler_seeds}: the spread of p_c needs at least 2 seeds")
    with Progress(len(rates) * a.sampler_seeds, label="ramps", enabled=not a.no_progress) as bar:
        t = sampler_table(a.sampler_gamma, a.sampler_vertices, a.sampler_tbar, rates, a.sampler_seeds, progress=bar)
    print_sampler(t)
    return 0


def cmd_accuracy(a) -> int:
    if getattr(a, "sampler", False):
        return cmd_sampler(a)
    from shellbuckle import models
    from shellbuckle.cli import options
    from shellbuckle.progress import Progress

    if a.saddle:
        return _saddle(a)
    kernels, keys = models.bind(*options.model_choice(a))
    if keys:
        from shellbuckle.cli import model_line

        print(model_line(keys))
    with Progress(3 * (2 + len(RTOLS)) + 9, label="settings", enabled=not a.no_progress) as bar:
        bar.set_label("work-precision")
        wp = work_precision(a.tbar, a.gamma, progress=bar, kernels=kernels)
        bar.set_label("D_R threshold study")
        th = threshold_study(progress=bar, kernels=kernels)
    print_tables(wp, th)
    print("")
    print_touching(touching_work_precision(kernels=kernels))
    if a.plot:
        try:
            plot(wp, a.plot)
            print(f"wrote {a.plot}")
        except ImportError:
            print("matplotlib not installed: pip install 'shellbuckle[plot]'")
    return 0


def _saddle(a) -> int:
    """`accuracy --saddle`: the 3D saddle's table (shellbuckle.shell3d.saddle_accuracy) instead of the RG tables."""
    from shellbuckle.errors import InputError
    from shellbuckle.progress import Progress
    from shellbuckle.shell3d.saddle_accuracy import MESHES_1E5, print_saddle_table, saddle_table

    if getattr(a, "model", None) or getattr(a, "set", None):
        raise InputError("--saddle: the 3D saddle table is computed for the paper's shell only, not with --model/--set")
    with Progress(len(MESHES_1E5), label="saddles", enabled=not a.no_progress) as bar:
        t = saddle_table(a.saddle_gamma, a.saddle_p_ratio, progress=bar)
    print_saddle_table(t)
    return 0


def add_cli(sub):
    from shellbuckle.cli import options

    p = sub.add_parser("accuracy", help="work-precision table: error against time and RHS evaluations")
    options.add_argument(p, "--tbar", default=1.0, help="Tbar = kB T sqrt(gamma)/kappa")
    options.add_argument(p, "--gamma", default=1e8, help="Foeppl-von Karman number")
    p.add_argument("--plot", help="write a work-precision PNG here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--saddle", action="store_true",
                   help="instead: the 3D saddle's table, vertices -> error against the axisymmetric barrier -> seconds "
                        "(six searches, minutes)")
    from shellbuckle.shell3d import ranges  # noqa: F401  (registers shape_p_ratio)

    options.add_argument(p, "--saddle-gamma", "barrier_gamma", default=1e5, help="--saddle: gamma")
    options.add_argument(p, "--saddle-p-ratio", "shape_p_ratio", default=0.6, help="--saddle: p/p_c")
    options.add_model_args(p)
    add_sampler_args(p)
    p.set_defaults(func=cmd_accuracy)


def add_sampler_args(p) -> None:
    """--sampler and its settings (cheap defaults: 642 vertices at gamma 1e3, 4 seeds at two rates, ~30 s)."""
    from shellbuckle.cli import options
    from shellbuckle.simulate import ranges  # noqa: F401  (registers the sim_* ranges)

    g = p.add_argument_group("sampler table (--sampler: instead of the flow's tables)")
    g.add_argument("--sampler", action="store_true", help="the thermal sampler's table: seeds -> standard error "
                   "of p_c -> CPU time, from measured ramps")
    options.add_argument(g, "--sampler-gamma", "sim_gamma", "gamma of the sampler table", default=1e3)
    options.add_argument(g, "--sampler-vertices", "sim_vertices", "vertices of its mesh", default=642)
    options.add_argument(g, "--sampler-tbar", "tbar", "its Tbar", default=10.0)
    options.add_argument(g, "--sampler-seeds", "seed", "ramps per rate (>= 2)", default=4)
    g.add_argument("--sampler-rates", type=float, nargs="+", default=[2e-3, 1e-3],
                   help="ramp rates d(p/p_c(0))/dt (default 2e-3 1e-3)")
