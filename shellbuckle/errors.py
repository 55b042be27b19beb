"""The error taxonomy of shellbuckle and its exit codes (types only; docs/reference/errors.md).

    InputError      bad input: a parameter outside its range, a bad file name,
                    a malformed spec                                   exit 2
    NumericalError  a numerical failure: no root, no convergence, a solver that
                    broke down                                         exit 3
    ResourceError   I/O and cluster: a read-only or full disk, a lock held by another
                    sweep, a Dask scheduler that died                  exit 4
    (answer outside validity: printed with its flags)                  exit 5
    (interrupted by Ctrl-C)                                            exit 130
    (anything else: a bug in shellbuckle, please report it)            exit 1

``classify(exc)`` maps any exception (also numpy's, scipy's, OSError, Dask's) onto this taxonomy; the
command line's boundary (``shellbuckle.cli.boundary``) calls it for every subcommand.  The table of
parameter ranges is ``shellbuckle.params``; the argparse glue is ``shellbuckle.cli.options``.
"""

from __future__ import annotations

import contextlib
import errno

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_NUMERICAL = 3
EXIT_RESOURCE = 4
EXIT_OUTSIDE_VALIDITY = 5
EXIT_INTERRUPTED = 130

EXIT_CODES = {
    EXIT_OK: "success: every answer printed is converged and inside the validity of its model",
    EXIT_INTERNAL: "internal error (a bug in shellbuckle): please report it with the output of --debug",
    EXIT_INPUT: "bad input: a parameter outside its allowed range, a missing or wrong file, a malformed spec",
    EXIT_NUMERICAL: "numerical failure: no root found, not converged, a solver broke down (--best-effort: "
                    "print the best answer and exit 0)",
    EXIT_RESOURCE: "I/O or cluster failure: cannot read or write a file (permissions, disk full), "
                   "a lock held by another process, a Dask scheduler or worker that died",
    EXIT_OUTSIDE_VALIDITY: "an answer was computed but lies outside the validity of its model "
                           "(flags say which); --best-effort exits 0",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGINT); a sweep saved its finished rows",
}


class ShellbuckleError(Exception):
    """Base of the taxonomy; ``exit_code`` is what the command line returns."""

    exit_code = EXIT_INTERNAL
    kind = "error"


class InputError(ShellbuckleError, ValueError):
    """Bad input; the message names the field, the value and what is allowed."""

    exit_code = EXIT_INPUT
    kind = "bad input"


class NumericalError(ShellbuckleError, RuntimeError):
    """A numerical failure (no convergence, no root, a solver breakdown)."""

    exit_code = EXIT_NUMERICAL
    kind = "numerical failure"


class ResourceError(ShellbuckleError, RuntimeError):
    """An I/O or cluster failure; the message names the file or the scheduler and what to do."""

    exit_code = EXIT_RESOURCE
    kind = "I/O or cluster failure"


# --------------------------------------------------------------------------- classification

_INPUT_ERRNOS = {errno.ENOENT, errno.EISDIR, errno.ENOTDIR, errno.ENAMETOOLONG, errno.ELOOP, errno.EEXIST}


def _os_message(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else ""
    what = exc.strerror or str(exc)
    hint = {
        errno.ENOENT: "check the path",
        errno.EISDIR: "give a file name, not a directory",
        errno.ENOTDIR: "a component of the path is not a directory",
        errno.EEXIST: "a file of that name is in the way",
        errno.EACCES: "check the permissions, or write somewhere else",
        errno.EPERM: "check the permissions, or write somewhere else",
        errno.EROFS: "the file system is read-only: write somewhere else",
        errno.ENOSPC: "the disk is full: free space and rerun (a sweep: with --resume)",
        errno.EDQUOT: "the disk quota is exhausted: free space and rerun (a sweep: with --resume)",
    }.get(exc.errno, "")
    s = f"{name}: {what}" if name else what
    return f"{s} ({hint})" if hint else s


def _is_dask_failure(exc: BaseException) -> bool:
    mod = type(exc).__module__ or ""
    name = type(exc).__name__
    return mod.startswith(("distributed", "dask", "tornado")) or name in (
        "FutureCancelledError", "CancelledError", "CommClosedError", "KilledWorker", "StreamClosedError",
    )


def classify(exc: BaseException) -> tuple[int, str, str]:
    """(exit code, kind, one-line message) of any exception."""
    if isinstance(exc, ShellbuckleError):
        return exc.exit_code, exc.kind, str(exc)
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "interrupted", "interrupted"
    if _is_dask_failure(exc):
        return EXIT_RESOURCE, ResourceError.kind, (
            f"the Dask cluster failed ({type(exc).__name__}: {exc}); check the scheduler and its workers, "
            "then rerun (a sweep: with --resume)"
        )
    if isinstance(exc, OSError) and exc.errno is not None:
        code = EXIT_INPUT if exc.errno in _INPUT_ERRNOS else EXIT_RESOURCE
        return code, (InputError.kind if code == EXIT_INPUT else ResourceError.kind), _os_message(exc)
    if isinstance(exc, (OSError, EOFError)):
        return EXIT_RESOURCE, ResourceError.kind, f"{type(exc).__name__}: {exc}"
    if isinstance(exc, MemoryError):
        return EXIT_RESOURCE, ResourceError.kind, "out of memory: choose a smaller problem"
    numerical: tuple = (ArithmeticError, RuntimeError)
    try:
        from numpy.linalg import LinAlgError  # a ValueError, but a numerical failure

        numerical += (LinAlgError,)
    except ImportError:  # pragma: no cover
        pass
    if isinstance(exc, numerical):
        return EXIT_NUMERICAL, NumericalError.kind, (
            f"{type(exc).__name__}: {exc} (the computation did not succeed at these parameters: try other "
            "tolerances or a point away from the edge of the allowed ranges; --debug for the traceback)"
        )
    if isinstance(exc, (ValueError, UnicodeError)):
        return EXIT_INPUT, InputError.kind, str(exc)
    return EXIT_INTERNAL, "internal error", f"{type(exc).__name__}: {exc} (a bug: rerun with --debug and report it)"


@contextlib.contextmanager
def naming(path, what: str = ""):
    """An OSError raised inside (a write to a full disk has no file name) names ``path`` (and ``what``)."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None:
            exc.filename = f"{what} {path}" if what else str(path)
        raise


class UsageError(InputError):
    """A command line argparse refused: printed as one line with a pointer to --help (exit 2);
    ``prog`` is the (sub)command whose parser refused it."""

    def __init__(self, message: str, prog: str = ""):
        super().__init__(message)
        self.prog = prog


__all__ = [
    "EXIT_CODES",
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NUMERICAL",
    "EXIT_OK",
    "EXIT_OUTSIDE_VALIDITY",
    "EXIT_RESOURCE",
    "InputError",
    "NumericalError",
    "ResourceError",
    "ShellbuckleError",
    "UsageError",
    "classify",
    "naming",
]
