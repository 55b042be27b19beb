"""The `barrier` command: single-dimple energy barrier F_B, axisymmetric (shellbuckle.barrier.axisym) or 3D
(shellbuckle.shell3d.records: constrained minima or the index-1 saddle); every record through validity.barrier."""

from __future__ import annotations

import json

from shellbuckle.barrier.axisym import BarrierResult, barrier


def _plot(res: BarrierResult, path: str, fmt: str | None = None):
    from shellbuckle.plots import barrier_figure, save

    return save(barrier_figure(res), path, fmt)


def add_cli(subparsers):
    """Add the ``barrier`` subcommand to an argparse subparsers object."""
    sp = subparsers.add_parser("barrier", help="single-dimple energy barrier F_B of the axisymmetric shell")
    from shellbuckle.cli import options

    options.add_argument(sp, "--gamma", "barrier_gamma", required=True, help="Foeppl-von Karman number Y R0^2/kappa")
    options.add_argument(sp, "--nu", default=0.3, help="Poisson ratio")
    options.add_argument(sp, "--p-ratio", "barrier_p_ratio", required=True,
                        help="p/p_c with p_c = 4 sqrt(Y kappa)/R0^2")
    options.add_argument(sp, "--nodes", "barrier_nodes", default=None,
                        help="elements of the coarse mesh (fine: twice; default ~14 per elastic length)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--plot", metavar="FILE", default=None, help="write F(zeta) and the barrier shape")
    sp.add_argument("--method", choices=["axisym", "mesh", "saddle"], default="axisym",
                    help="axisym: meridian solver; mesh: 3D pole-distance-constrained minima; saddle: 3D transition "
                         "state (shellbuckle.shell3d); 3D answers also run two coarser meshes for the error estimate")
    sp.add_argument("--mesh", choices=["ico", "cube"], default="ico", help="3D mesh: icosahedral or refined cube")
    from shellbuckle.shell3d import ranges  # noqa: F401  (registers shape_vertices)

    options.add_argument(sp, "--vertices", "shape_vertices", default=None,
                        help="3D mesh: about this many vertices (10 n^2+2 / 12 n^2+2), uniform; default for the saddle at "
                             "gamma >= 1e5 the mesh graded towards the dimple with 3.6 edges per elastic length gamma^(-1/4) "
                             "there (5762 V at gamma 1e5, F_B ~2 %% low), below 1e5 the smallest resolved uniform "
                             "mesh (1.5 edges); fewer than 1.5 edges are flagged under_resolved")
    sp.add_argument("--format", choices=("png", "svg"), default=None, help="figure format (default: from the suffix)")
    sp.add_argument("--export", metavar="FILE", default=None,
                    help="3D methods: write the answer's shape (the saddle, or the constrained state of largest F) "
                         "for ParaView; the format from the suffix (.vtk, .vtu, .ply, ...; needs meshio: "
                         "pip install 'shellbuckle[export]')")
    sp.add_argument("--model", default=None,
                    help="built-in model name or generated model folder (default paper): its surface energy is added "
                         "to the shell (every method) and --p-ratio is p/p_c(model), its classical p_c")
    sp.add_argument("--set", action="append", metavar="PARAM=VALUE", help="a model parameter (repeatable)")
    sp.set_defaults(func=_cli_barrier)
    return sp


def _print_json(rec: dict) -> None:
    from shellbuckle.formats import json_safe

    print(json.dumps(json_safe(rec), indent=2, allow_nan=False))


def _num(v, fmt: str) -> str:
    return "null" if v is None else format(v, fmt)


def _report_untrusted(rec: dict, code: int, best_effort: bool, text: bool) -> None:
    """The untrusted flags: a line of the text output, and (exit code != 0) one on stderr."""
    import sys

    from shellbuckle import validity

    bad = validity.untrusted(rec["flags"])
    if bad and text:
        print(f"validity         NOT TRUSTED ({', '.join(bad)}): exit code {code}"
              + ("" if best_effort else "; --best-effort to accept it"))
    if code:
        print(f"shellbuckle barrier: the answer is not trusted ({', '.join(bad)}); exit {code}, --best-effort to "
              "accept it (docs/reference/errors.md)", file=sys.stderr)


def _model_of(args):
    """(model, resolved parameters) of --model/--set, (None, None) for neither."""
    from shellbuckle.models import load, parse_sets

    name, sets = getattr(args, "model", None), parse_sets(getattr(args, "set", None))
    if name is None and not sets:
        return None, None
    params = load(name).resolve(sets)
    return name or "paper", params


def _cli_barrier(args) -> int:
    from shellbuckle import validity

    best_effort = bool(getattr(args, "best_effort", False))
    model, model_params = _model_of(args)
    if getattr(args, "method", "axisym") != "axisym":
        from shellbuckle.errors import InputError
        from shellbuckle.shell3d.records import barrier_record

        if args.plot:
            raise InputError(f"--plot = {args.plot!r}: the figure is drawn for --method axisym only, not {args.method}")
        if args.export:
            from shellbuckle.shell3d.export import check_path

            check_path(args.export, "--export")
        states = {} if args.export else None
        rec = barrier_record(args.method, args.gamma, args.nu, args.p_ratio, args.mesh, args.vertices,
                             model=model, model_params=model_params, states=states)
        if args.export and states.get("x") is not None:
            from shellbuckle.shell3d.export import write_state

            write_state(args.export, states["mesh"], states["x"])
            import sys

            print(f"wrote {args.export}", file=sys.stderr if args.json else sys.stdout)  # JSON stays parseable
        code = validity.exit_code_of(rec["flags"], best_effort, rec["F_B_over_YR2"] is not None)
        if args.json:
            _print_json(rec)
        else:
            F, err = rec["F_B_over_YR2"], rec["error_estimate"]
            shown = _num(F, ".6e") + ("" if err is None else f" +- {err:.1e}")
            print(f"F_B/(Y R0^2)     {shown}   ({rec['method']}, {rec['mesh']} mesh, {rec['n_vertices']} vertices, "
                  f"{rec['n_dimples']} dimple(s), {rec['n_negative']} negative eigenvalue(s))")
            print(f"axisymmetric     {rec['F_B_axisym']:.6e} +- {rec['F_B_axisym_error']:.1e}   ratio "
                  f"{_num(rec['ratio_to_axisym'], '.4f')}")
            graded = (f" at the dimple, mesh graded towards it (a = {rec['grading']:g})" if rec.get("grading")
                      else "")
            print(f"resolution       {rec['edges_per_elastic_length']:.2f} edges per elastic length{graded} "
                  f"({'resolved' if rec['resolved'] else 'UNDER-RESOLVED'}; needs >= 1.5)")
            seq = ", ".join(f"{s['n_vertices']} V: {_num(s['F_B_over_YR2'], '.6e')}"
                            + ("" if s["accepted"] else " (not accepted)") for s in rec["sequence"])
            print(f"mesh sequence    {seq}")
            print(f"observed order   {_num(rec['observed_order'], '.3f')} "
                  f"({'confirms' if rec['order_confirmed'] else 'does not confirm'} the expected 2)")
            if rec["F_B_richardson"] is not None:
                print(f"Richardson limit {rec['F_B_richardson']:.6e} +- {rec['F_B_richardson_error']:.1e}")
            print(f"converged        {rec['converged']}")
            if "model" in rec:
                shown = ", ".join(f"{k}={v:g}" for k, v in rec["model_params"].items()) or "no parameters"
                print(f"model            {rec['model']} ({shown}); p_c(model)/p_c(0) = {rec['p_c_model_over_p_c']:.6g}")
            print(f"flags            {', '.join(rec['flags']) or '-'}")
            print(f"seconds          {rec['seconds']:.1f}")
        _report_untrusted(rec, code, best_effort, not args.json)
        return code
    if getattr(args, "export", None):
        from shellbuckle.errors import InputError

        raise InputError(f"--export = {args.export!r}: shapes are exported for --method mesh|saddle, not axisym")
    res = barrier(args.gamma, args.nu, args.p_ratio, n_nodes=args.nodes, model=model, model_params=model_params)
    if args.plot:
        _plot(res, args.plot, getattr(args, "format", None))
    rec = validity.barrier({**res.to_json(), "method": "axisym", "mesh": "meridian", "n_vertices": res.n_elements + 1,
                            "n_dimples": 1, "n_negative": None})
    code = validity.exit_code_of(rec["flags"], best_effort, rec["F_B_over_YR2"] is not None)
    if args.json:
        _print_json(rec)
    else:
        F, err = rec["F_B_over_YR2"], rec.get("error_estimate")
        print(f"F_B/(Y R0^2) = {_num(F, '.6e')} +- {_num(err, '.1e')}   "
              f"(F_B gamma^1.5 = {_num(None if F is None else F * res.gamma**1.5, '.5f')})")
        print(f"zeta_B/R0    = {res.zeta_B_over_R0:.6e}")
        print(f"{res.n_elements} elements, {res.newton_iterations} Newton iterations, {res.seconds:.2f} s")
        if res.model is not None:
            shown = ", ".join(f"{k}={v:g}" for k, v in res.model_params.items()) or "no parameters"
            print(f"model        = {res.model} ({shown}); p_c(model)/p_c(0) = {res.p_c_model_over_p_c:.6g}")
        if rec["flags"]:
            print(f"flags        = {', '.join(rec['flags'])}")
    _report_untrusted(rec, code, best_effort, not args.json)
    return code


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m shellbuckle.cli.barrier")
    add_cli(ap.add_subparsers(dest="cmd", required=True))
    a = ap.parse_args(argv)
    return a.func(a)


if __name__ == "__main__":
    raise SystemExit(main())
