"""argparse glue: options checked through the one table of ranges, one-line usage errors, global flags."""

from __future__ import annotations

import argparse

from shellbuckle.errors import UsageError
from shellbuckle.params import RANGES, _short


def add_argument(parser, flag: str, name: str | None = None, help: str = "", **kw):
    """``parser.add_argument(flag, type=<range check>, help=help + allowed range)``.

    name: the key in RANGES (default: the flag without dashes, '-' -> '_')."""
    name = name or flag.lstrip("-").replace("-", "_")
    r = RANGES[name]
    default = kw.get("default")
    shown = f"{help}; " if help else ""
    shown += f"allowed {r.text()}"
    if default is not None and "required" not in kw:
        shown += f", default {default:g}" if isinstance(default, float) else f", default {default}"
    return parser.add_argument(flag, type=r.argtype(flag), help=shown, **kw)


def apply_table(parser) -> None:
    """Give every plain ``type=float``/``type=int`` option whose name is in RANGES (``--tbar``, ``--points``,
    ``--processes``, ...) the table's check and its range in ``--help``: also the options of subcommands
    that other modules register through add_cli, with no change there."""
    for act in parser._actions:
        if act.type is int and act.option_strings and not (act.dest in RANGES and RANGES[act.dest].integer):
            act.type = bounded_int(act.option_strings[-1])  # no range known: at least no 1e400
            continue
        if act.type not in (float, int) or act.dest not in RANGES or not act.option_strings:
            continue
        r = RANGES[act.dest]
        if r.integer != (act.type is int):
            continue
        act.type = r.argtype(act.option_strings[-1])
        shown = f"allowed {r.text()}"
        if act.default is not None and act.default is not argparse.SUPPRESS:
            shown += f", default {act.default:g}" if isinstance(act.default, float) else f", default {act.default}"
        act.help = f"{act.help}; {shown}" if act.help else shown


GLOBAL_FLAGS = {
    "--debug": "show the traceback of an error (else one line naming the field or file, the value and what to do)",
    "--best-effort": "print a non-converged or out-of-validity answer with its flags and exit 0",
}


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose rejections are one line (``shellbuckle CMD: error (bad input): ...
    (see `shellbuckle CMD --help`)``, exit 2) instead of the usage block; its subparsers are of this
    class too (argparse makes them of the parent's class)."""

    def error(self, message):
        raise UsageError(f"{message} (see `{self.prog} --help`)", self.prog)

    def parse_args(self, args=None, namespace=None):
        a, rest = self.parse_known_args(args, namespace)
        if rest:  # named by the subcommand they were given to, not by the top parser
            sub = getattr(a, "command", None)
            prog = f"{self.prog} {sub}" if sub else self.prog
            raise UsageError(f"unrecognized arguments: {' '.join(rest)} (see `{prog} --help`)", prog)
        return a


def bounded_int(flag: str, limit: int = 2**63 - 1):
    """An argparse ``type=`` for an integer option outside the table: an integer of at most ``limit`` in
    magnitude (a 400-digit integer overflows every float and int64 downstream), named by ``flag``."""

    def conv(s):
        try:
            v = int(s)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{flag} = {_short(s)!r} is not a whole number") from None
        if abs(v) > limit:
            raise argparse.ArgumentTypeError(f"{flag} = {_short(s)} is too large (at most {limit} in magnitude)")
        return v

    conv.__name__ = "int"
    conv.bounded = limit
    return conv


def split_global_flags(argv):
    """(argv without --debug/--best-effort, debug, best_effort): accepted anywhere before a '--'."""
    rest, seen = [], set()
    for i, x in enumerate(argv):
        if x == "--":
            rest += argv[i:]
            break
        if x in GLOBAL_FLAGS:
            seen.add(x)
        else:
            rest.append(x)
    return rest, "--debug" in seen, "--best-effort" in seen


def add_model_args(parser) -> None:
    """--model NAME|DIR and --set PARAM=VALUE (repeatable): the model every RG solver of the command uses."""
    parser.add_argument("--model", default=None,
                        help="built-in model name or generated model folder (default paper; `shellbuckle models`)")
    parser.add_argument("--set", action="append", metavar="PARAM=VALUE", help="a model parameter (repeatable)")


def model_choice(a) -> tuple:
    """(model, params) of the parsed --model/--set."""
    from shellbuckle.models import parse_sets

    return a.model, parse_sets(a.set)


def model_overrides(a, file_params: dict | None = None) -> dict:
    """The keys --model/--set replace in a spec or scene file ({} if neither is given): --model replaces the
    file's model and its parameters (--set gives the new ones); --set alone updates the file's parameters."""
    model, sets = model_choice(a)
    if model is None and not sets:
        return {}
    if model is not None:
        return {"model": model, "model_params": sets}
    return {"model_params": {**(file_params or {}), **sets}}
