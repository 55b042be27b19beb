"""The `models` command: list the built-in models and their parameters (shellbuckle.models)."""

from __future__ import annotations

import json

from shellbuckle.models import builtin_names, load


def cmd_models(a) -> int:
    rows = [load(n).describe() for n in builtin_names()]
    if a.json:
        print(json.dumps(rows, sort_keys=True))
        return 0
    for r in rows:
        print(f"{r['model']}")
        print(f"    D(q) = {r['kernel']}   routing {r['routing']}")
        if r["doc"]:
            print(f"    {r['doc']}")
        for n, p in r["parameters"].items():
            lo, hi = p["range"]
            print(f"    --set {n}=VALUE   default {p['default']:g}, range [{lo:g}, {hi:g}]: {p['doc']}")
        refused = sorted({v for v in r["solvers"].values() if v is not True})
        reach = [k for k, v in r["solvers"].items() if v is True]
        print(f"    solvers: {', '.join(reach)}" + (f"; refused by the others: {'; '.join(refused)}" if refused else ""))
    return 0


def add_cli(sub) -> None:
    p = sub.add_parser("models", help="list the built-in models and their parameters")
    p.add_argument("--json", action="store_true", help="print one JSON list")
    p.set_defaults(func=cmd_models)
