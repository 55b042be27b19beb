"""The `run` command: compute scenes (shellbuckle.scenes) and print their tables or one JSON document."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from shellbuckle import errors
from shellbuckle import scenes as _scenes
from shellbuckle.cli import boundary, options
from shellbuckle.scenes import SceneWarning, load_scene, report, run_scene


def _with_model(sc, a):
    """The scene with the command line's --model/--set (options.model_overrides), checked as a scene file's are."""
    ov = options.model_overrides(a, sc.model_params)
    if not ov:
        return sc
    import dataclasses

    from shellbuckle.models import checked

    model, params = checked(ov.get("model", sc.model), ov["model_params"])
    return dataclasses.replace(sc, model=model, model_params=params)


def cmd_run(a) -> int:
    """Errors propagate to the boundary (shellbuckle.cli.main, boundary.run_boundary): one line, exit 2/3/4."""
    scenes = [load_scene(p) for p in a.scenes] if a.scenes else _scenes.default_scenes()
    scenes = [_with_model(sc, a) for sc in scenes]
    results = []
    for sc in scenes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SceneWarning)  # reported in the result, printed below
            results.append(run_scene(sc))
    for r in results:
        for w in r.warnings:
            print(f"shellbuckle run: warning: {r.name}: {w}", file=sys.stderr)
    if a.json:
        from shellbuckle import __version__

        doc = {"shellbuckle": __version__, "scenes": [r.to_dict() for r in results]}
        print(json.dumps(doc, indent=1, allow_nan=False))
    else:
        print("\n\n".join(r.table() for r in results))
    if getattr(a, "plot", None):
        from shellbuckle.scenes.figures import write_scene_figures

        for f in write_scene_figures(scenes, results, a.plot, a.format):
            print(f"wrote {f}", file=sys.stderr)
    # the exit code of the rows' flags (validity.exit_code_of): 3 before 5, --best-effort 0 for answers given
    best = bool(getattr(a, "best_effort", False))
    code = min([c for c in (r.exit_code(best) for r in results) if c] or [errors.EXIT_OK])
    for line in report.run_messages(results, code, best):
        print(line, file=sys.stderr)
    return code


def add_cli(subparsers) -> None:
    """Register `shellbuckle run [SCENE.toml ...] [--json]`."""
    p = subparsers.add_parser("run", help="compute scenes (TOML); without arguments the built-in example scenes")
    p.add_argument("scenes", nargs="*", metavar="SCENE.toml", help="scene files (default: the built-in scenes)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.add_argument("--plot", metavar="DIR", help="write figures per scene into DIR (shellbuckle[plot]; docs/reference/api.md)")
    p.add_argument("--format", choices=("png", "svg"), default=None, help="figure format (default png)")
    options.add_model_args(p)
    p.epilog = "--model/--set replace each scene's model and model_params (--set alone updates its model_params)."
    p.set_defaults(func=cmd_run)


def main(argv=None) -> int:
    """`python -m shellbuckle.scenes [SCENE.toml ...]`: the run command through the same error boundary."""
    ap = argparse.ArgumentParser(prog="python -m shellbuckle.scenes")
    add_cli(ap.add_subparsers(dest="command", required=True))
    argv, debug, best_effort = options.split_global_flags(list(sys.argv[1:] if argv is None else argv))

    def run():
        a = ap.parse_args(["run"] + argv)
        a.best_effort = best_effort
        return a.func(a)

    return boundary.run_boundary("run", run, debug)

