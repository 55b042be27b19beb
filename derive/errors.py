"""Errors at the boundary of ``python -m derive``: the exit codes and one line on stderr.

The same taxonomy as ``shellbuckle`` (shellbuckle/errors.py, docs/reference/errors.md), defined
here because data flows one way (derive/ never imports shellbuckle/);
tests/test_derive_errors.py checks that the codes are equal.

    InputError      a model file that does not exist, does not parse, raises, or
                    declares a model derive refuses (ModelError)        exit 2
    NumericalError  a numerical check of a derivation that did not succeed  exit 3
    ResourceError   cannot write the output (permissions, a full disk)    exit 4
    (interrupted)                                                          exit 130
    (anything else, and a built-in model failing an identity: a bug)       exit 1

``python -m derive --check`` exits 1 when generated files are stale or hand-edited
(the repository is out of step with derive/, which CI must catch).
"""

from __future__ import annotations

import errno

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_NUMERICAL = 3
EXIT_RESOURCE = 4
EXIT_OUTSIDE_VALIDITY = 5  # not used by derive (it computes no answers); kept equal to shellbuckle's
EXIT_INTERRUPTED = 130

EXIT_CODES = {
    EXIT_OK: "success: every module written (or, with --check, up to date)",
    EXIT_INTERNAL: "internal error (a bug in derive/, or a built-in model failing an identity); with --check: "
                   "generated files stale or edited by hand (run python -m derive)",
    EXIT_INPUT: "bad input: a model file that does not exist, does not parse, raises, or declares a model that "
                "derive refuses (the message names the file or model and what is wrong)",
    EXIT_NUMERICAL: "numerical failure: a numerical check of the derivation did not succeed",
    EXIT_RESOURCE: "I/O failure: cannot write the output (permissions, a read-only or full disk)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
}


class DeriveError(Exception):
    """Base of the taxonomy; ``exit_code`` is what ``python -m derive`` returns."""

    exit_code = EXIT_INTERNAL
    kind = "error"


class InputError(DeriveError, ValueError):
    """Bad input: the message names the file or model, what is wrong and what is allowed."""

    exit_code = EXIT_INPUT
    kind = "bad input"


class NumericalError(DeriveError, RuntimeError):
    exit_code = EXIT_NUMERICAL
    kind = "numerical failure"


class ResourceError(DeriveError, RuntimeError):
    exit_code = EXIT_RESOURCE
    kind = "I/O failure"


class InternalError(DeriveError, RuntimeError):
    """A failure that is derive's fault, not the user's (e.g. a built-in model refused)."""

    exit_code = EXIT_INTERNAL
    kind = "internal error"


_INPUT_ERRNOS = {errno.ENOENT, errno.EISDIR, errno.ENOTDIR, errno.ENAMETOOLONG, errno.ELOOP, errno.EEXIST}


def classify(exc: BaseException) -> tuple[int, str, str]:
    """(exit code, kind, message) of any exception, as shellbuckle.errors.classify does."""
    if isinstance(exc, DeriveError):
        return exc.exit_code, exc.kind, str(exc)
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "interrupted", "interrupted"
    if isinstance(exc, OSError):
        name = f"{exc.filename}: " if exc.filename is not None else ""
        what = f"{name}{exc.strerror or exc}"
        if exc.errno in _INPUT_ERRNOS:
            return EXIT_INPUT, InputError.kind, what
        return EXIT_RESOURCE, ResourceError.kind, what
    if isinstance(exc, MemoryError):
        return EXIT_RESOURCE, ResourceError.kind, "out of memory"
    if isinstance(exc, ValueError):  # ModelError is a ValueError (an InputError): a refused model
        return EXIT_INPUT, InputError.kind, str(exc)
    if isinstance(exc, (ArithmeticError, RuntimeError)):
        return EXIT_NUMERICAL, NumericalError.kind, f"{type(exc).__name__}: {exc}"
    return EXIT_INTERNAL, InternalError.kind, f"{type(exc).__name__}: {exc} (a bug: rerun with --debug and report it)"


def report(exc: BaseException, prog: str = "python -m derive", debug: bool = False, stream=None) -> int:
    """One line for ``exc`` on stderr (the traceback before it with ``debug``); return its exit code."""
    import sys
    import traceback

    stream = stream or sys.stderr
    code, kind, msg = classify(exc)
    msg = " ".join(str(msg).split())
    if debug:
        traceback.print_exception(type(exc), exc, exc.__traceback__, file=stream)
    if code == EXIT_INTERRUPTED:
        print(f"\n{prog}: interrupted", file=stream)
    else:
        hint = " [rerun with --debug for the traceback]" if code == EXIT_INTERNAL and not debug else ""
        print(f"{prog}: error ({kind}): {msg}{hint}", file=stream)
    return code


def run_boundary(fn, debug: bool = False, prog: str = "python -m derive") -> int:
    """fn() -> exit code, every exception turned into one line and a documented exit code."""
    import sys

    try:
        code = fn()
        sys.stdout.flush()
        return int(code or 0)
    except SystemExit as exc:  # --help
        if isinstance(exc.code, int) or exc.code is None:
            return int(exc.code or 0)
        return report(InputError(str(exc.code)), prog, debug)
    except BaseException as exc:  # noqa: BLE001 - the boundary: everything is classified
        return report(exc, prog, debug)
