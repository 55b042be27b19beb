"""The error boundary of the command line: every exception becomes one line and a documented exit code."""

from __future__ import annotations

from shellbuckle import logs
from shellbuckle.errors import EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, classify


def report(exc: BaseException, command: str = "", debug: bool = False, stream=None) -> int:
    """Print one line for ``exc`` (the traceback too with debug) and return its exit code."""
    import sys
    import traceback

    stream = stream or sys.stderr
    code, kind, msg = classify(exc)
    msg = " ".join(str(msg).split())  # one line, whatever a library put into its message
    if debug:
        traceback.print_exception(type(exc), exc, exc.__traceback__, file=stream)
    where = getattr(exc, "prog", "") or (f"shellbuckle {command}" if command else "shellbuckle")
    if code == EXIT_INTERRUPTED:
        print(f"\n{where}: interrupted", file=stream)
    else:
        hint = " [rerun with --debug for the traceback]" if code == EXIT_INTERNAL and not debug else ""
        print(f"{where}: error ({kind}): {msg}{hint}", file=stream)
    return code


def run_boundary(command: str, fn, debug: bool = False) -> int:
    """fn() -> exit code, with every exception turned into a message and a documented exit code."""
    import sys

    logs.DEBUG["on"], logs.DEBUG["cli"] = debug, True
    try:
        code = fn()
        sys.stdout.flush()
        return int(code or 0)
    except SystemExit as exc:  # argparse: --help (0), usage errors (2)
        return exc.code if isinstance(exc.code, int) else (EXIT_INPUT if exc.code else 0)
    except BaseException as exc:  # noqa: BLE001 - the boundary: everything is classified
        return report(exc, command, debug)
    finally:
        logs.DEBUG["on"], logs.DEBUG["cli"] = False, False
