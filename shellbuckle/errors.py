"""Errors at the boundary of shellbuckle: one taxonomy, exit codes, and ONE table of parameter ranges.

Taxonomy (docs/errors.md):

    InputError      bad input: a parameter outside its range, a bad file name,
                    a malformed spec                                   exit 2
    NumericalError  a numerical failure: no root, no convergence, a solver that
                    broke down                                         exit 3
    ResourceError   I/O and cluster: a read-only or full disk, a lock held by another
                    sweep, a Dask scheduler that died                  exit 4
    (answer outside validity: printed with its flags)                  exit 5
    (interrupted by Ctrl-C)                                            exit 130
    (anything else: a bug in shellbuckle, please report it)            exit 1

``classify(exc)`` maps any exception (also numpy's, scipy's, OSError, Dask's) onto
this taxonomy; ``shellbuckle.cli.main`` calls it for every subcommand, including
those registered later through ``add_cli``.

Parameter ranges: ``RANGES`` maps a parameter name (the Python API's keyword, e.g.
``tbar``, ``p_ratio``) to a :class:`Range`.  The command line (``add_argument``),
the Python API (``check``) and the help text (``Range.text``) all read this one
table.  Another module extends it with ``register(Range(...))`` at import time.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import math
from dataclasses import dataclass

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


# --------------------------------------------------------------------------- the table of ranges


@dataclass(frozen=True)
class Range:
    """The allowed values of one parameter: lo..hi (None: unbounded), open or closed ends, float or int."""

    name: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    doc: str = ""

    def text(self) -> str:
        """'(0, 1e+06]', 'integer in [1, 1024]', ..."""
        lo = "-oo" if self.lo is None else f"{self.lo:g}"  # not "inf": never printed as if a number
        hi = "+oo" if self.hi is None else f"{self.hi:g}"
        left = "(" if (self.lo_open or self.lo is None) else "["
        right = ")" if (self.hi_open or self.hi is None) else "]"
        s = f"{left}{lo}, {hi}{right}"
        return f"{s} (whole numbers)" if self.integer else s

    def contains(self, v) -> bool:
        if not isinstance(v, int) and not math.isfinite(v):  # exact integers (seeds) may exceed any float
            return False
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        return not (self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)))

    def check(self, value, where: str | None = None, shown: str | None = None):
        """The value as float (int if integer), or InputError naming the field, the value and the range."""
        where = where or self.name
        shown = _short(shown_value(value) if shown is None else shown)
        if isinstance(value, bool) or value is None:
            raise InputError(f"{where} = {shown}: must be a {'whole ' if self.integer else ''}number in {self.text()}")
        exact = self.integer and hasattr(value, "__index__")  # float() would round integers above 2**53 (seeds)
        try:
            v = value.__index__() if exact else float(value)
        except OverflowError:  # an integer beyond the largest float (1.8e308): outside any range
            raise InputError(f"{where} = {shown} is outside the allowed range {self.text()}") from None
        except (TypeError, ValueError):
            raise InputError(f"{where} = {shown} is not a number; allowed: {self.text()}") from None
        if self.integer and not exact:
            if not math.isfinite(v) or v != int(v):
                raise InputError(f"{where} = {shown} is not a whole number; allowed: {self.text()}")
            v = int(v)
        if not self.contains(v):
            extra = f" ({self.doc})" if self.doc else ""
            raise InputError(f"{where} = {shown} is outside the allowed range {self.text()}{extra}")
        return v

    def argtype(self, flag: str):
        """An argparse ``type=`` converter for the option ``flag`` (a message names flag, value, range)."""

        def conv(s):
            if not isinstance(s, str):  # argparse hands over a list for "--flag=--"
                raise argparse.ArgumentTypeError(f"{flag} needs a value; allowed: {self.text()}")
            try:
                v = int(s) if self.integer else float(s)
            except ValueError:
                try:
                    f = float(s)
                except ValueError:
                    f = None
                if self.integer and f is not None and math.isfinite(f) and f == int(f):
                    v = int(f)
                else:
                    raise argparse.ArgumentTypeError(
                        f"{flag} = {s!r} is not a {'whole ' if self.integer else ''}number; allowed: {self.text()}"
                    ) from None
            try:
                return self.check(v, flag, shown=s)
            except InputError as exc:
                raise argparse.ArgumentTypeError(str(exc)) from None

        conv.__name__ = self.name  # argparse names the type in some messages
        conv.range = self  # the command-line fuzz test finds every ranged option through this
        return conv


def shown_value(v) -> str:
    """repr(v) for a message, bounded in depth and length (a list nested 5000 deep has no repr)."""
    import reprlib

    r = reprlib.Repr()
    r.maxlevel, r.maxstring, r.maxother, r.maxlong = 4, 40, 40, 40
    return r.repr(v)


def _short(s: str, n: int = 40) -> str:
    """A value as shown in a message: at most n characters (a 400-digit integer is not repeated whole)."""
    s = str(s)
    return s if len(s) <= n else f"{s[:n - 12]}... ({len(s)} characters)"


GAMMA_MIN = math.pi**4  # l_el = pi R0 gamma^-1/4 < R0: shallow-shell theory applies

RANGES: dict[str, Range] = {}


def register(*ranges: Range) -> None:
    """Add parameters to the table (another module may call this at import time).

    A name registered twice must have the same range (one table, no two truths)."""
    for r in ranges:
        old = RANGES.get(r.name)
        if old is not None and old != r:
            raise ValueError(f"range of {r.name!r} registered twice, differently: {old} and {r}")
        RANGES[r.name] = r


register(
    # the shell and the conditions
    Range("tbar", 0.0, 1e6, doc="Tbar = kB T sqrt(gamma)/kappa"),
    Range("gamma", GAMMA_MIN, 1e16, lo_open=True, doc="Foeppl-von Karman number; > pi^4 for a shallow shell"),
    Range("nu", -1.0, 1.0, lo_open=True, hi_open=True, doc="Poisson ratio"),
    Range("ln_time_ratio", 0.0, 1e4, doc="ln(t_exp/tau)"),
    Range("p_ratio", -10.0, 10.0, doc="bare pressure p/p_c(0)"),
    Range("barrier_p_ratio", 0.0, 1.05, lo_open=True, hi_open=True,
          doc="p/p_c of the barrier: a barrier exists below the discrete shell's own buckling pressure, "
              "1.044 p_c at gamma = 1e3, 1.000 at gamma = 1e6 (docs/barrier.md)"),
    Range("barrier_gamma", GAMMA_MIN, 1e10, lo_open=True,
          doc="gamma of the simulated barrier (~14 elements per elastic length: 1.4e4 at 1e10)"),
    Range("barrier_nodes", 50, 20_000, integer=True, doc="elements of the coarse barrier mesh"),
    Range("fit_p_ratio", 0.0, 10.0, lo_open=True,
          doc="p/p_c(0) of a barrier fit: at p = 0 there is no barrier to cross (F_B infinite); 0 above p_c"),
    # accuracy (shellbuckle.rg.flow.Accuracy reads these)
    # rtol, atol: the loosest values at which p_c stays within ~2e-7 of the default's (dr, kn, kappa at
    # Tbar = 0.005 ... 100); cutoff_factor: p_c - p_c(Lambda -> oo) ~ -0.115/cutoff_factor^2 (Tbar 1 ... 100),
    # 1.3e-4 at 30 (docs/errors.md "Where the limits come from")
    Range("rtol", 1e-15, 1e-6, doc="DOP853 relative tolerance (looser: p_c off by > 1e-7)"),
    Range("atol", 1e-300, 1e-8, doc="DOP853 absolute tolerance (looser: p_c off by > 1e-7)"),
    Range("sign_rtol", 1e-15, 1e-1, doc="rtol of a sign-only flow or an error study (Accuracy.beyond_honoured)"),
    Range("sign_atol", 1e-300, 1.0, doc="atol of a sign-only flow or an error study (Accuracy.beyond_honoured)"),
    Range("dr_threshold", 1e-12, 0.5, doc="D_R/m at which the D_R criterion fires"),
    Range("cutoff_factor", 30.0, 1e6, doc="Lambda/max(q_el, q_th) (p_c off by ~0.115/factor^2: 1.3e-4 at 30)"),
    Range("p_tol", 1e-15, 1e-1, doc="absolute tolerance of p_c/p_c(0)"),
    Range("max_steps", 10, 100_000_000, integer=True, doc="steps of one flow"),
    Range("scan_points", 3, 100_000, integer=True, doc="coarse scan of the pressure"),
    Range("stall_ds", 1e-12, 1.0, doc="stall length in s = -ln q"),
    Range("window_width", 0.0, 1.0, doc="width of the window scan in p/p_c(0)"),
    Range("window_points", 0, 100_000, integer=True, doc="points of the window scan (0: off)"),
    Range("dr_limit_tol", 1e-12, 1e-1, doc="requested accuracy of the threshold -> 0 D_R limit"),
    Range("dr_limit_floor", 1e-12, 1e-2, doc="smallest min D_R/m used in the limit fit"),
    # stiff_rtol: at 1e-9 (Tbar = 0.005) the limit switched method and p_c moved by 2.2e-4 with an estimate of 1.7e-6
    Range("stiff_rtol", 1e-15, 1e-10, doc="relative tolerance of the stiff (Rodas4) flows (looser: p_c off by > 1e-4)"),
    Range("scan_rtol", 0.0, 0.1, doc="rtol of the sign-only flows (0: every flow at rtol)"),
    Range("scan_safety", 1.0, 1e12, doc="a loose margin is trusted where |margin| > scan_safety * scan_rtol"),
    # work sizes
    Range("points", 2, 100_000, integer=True, doc="Tbar values of a curve"),
    Range("processes", 1, 1024, integer=True, doc="worker processes"),
    Range("workers", 1, 1024, integer=True, doc="worker processes"),
    Range("chunk", 1, 1_000_000, integer=True, doc="points per task"),
    Range("grid_points", 1, 1_000_000, integer=True, doc="points of a sweep grid (the product of its axes)"),
)


def check(name: str, value, where: str | None = None):
    """Check ``value`` against the range of parameter ``name`` (InputError if outside)."""
    return RANGES[name].check(value, where)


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


def check_output_file(path, what: str) -> None:
    """Before any work: ``path`` can be a new or existing file (its directory exists and is writable)."""
    import os

    d = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError(f"{what} {path}: is a directory; give a file name, e.g. {os.path.join(path, 'out.csv')}")
    if not os.path.isdir(d):
        raise InputError(f"{what} {path}: the directory {d} does not exist")
    if not os.access(d, os.W_OK):
        raise ResourceError(f"{what} {path}: the directory {d} is not writable (check the permissions)")


def ranges_table() -> str:
    """The table as text (docs/errors.md; `shellbuckle ranges`)."""
    w = max(len(n) for n in RANGES)
    return "\n".join(f"{n:<{w}s}  {r.text():<28s}  {r.doc}" for n, r in sorted(RANGES.items()))


def csv_cell(v):
    """A CSV cell: floats by repr (exact), nan/inf as an empty cell, lists as JSON, others unchanged."""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    if isinstance(v, (list, tuple)):
        import json

        return json.dumps(json_safe(list(v)))
    return v


def json_safe(v):
    """v with every nan and inf (also nested in dicts, lists) replaced by None: never print them as numbers."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    return v


__all__ = [
    "EXIT_CODES",
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NUMERICAL",
    "EXIT_OK",
    "EXIT_OUTSIDE_VALIDITY",
    "EXIT_RESOURCE",
    "RANGES",
    "InputError",
    "NumericalError",
    "Range",
    "ResourceError",
    "ShellbuckleError",
    "add_argument",
    "check",
    "classify",
    "json_safe",
    "ranges_table",
    "register",
]


# --------------------------------------------------------------------------- validity of an answer
# lives in shellbuckle.validity (the one table of flags and the per-kind functions)


# --------------------------------------------------------------------------- the boundary

GLOBAL_FLAGS = {
    "--debug": "show the traceback of an error (else one line naming the field or file, the value and what to do)",
    "--best-effort": "print a non-converged or out-of-validity answer with its flags and exit 0",
}


class UsageError(InputError):
    """A command line argparse refused: printed as one line with a pointer to --help (exit 2);
    ``prog`` is the (sub)command whose parser refused it."""

    def __init__(self, message: str, prog: str = ""):
        super().__init__(message)
        self.prog = prog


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


DEBUG = {"on": False, "cli": False}  # set by run_boundary; libraries' tracebacks (Dask's logging) only with --debug


def quiet_library_logging(prefixes=("distributed", "tornado", "asyncio")) -> None:
    """On the command line, unless --debug: silence the logging of Dask and its event loop (it prints
    tracebacks of a lost scheduler on stderr; the boundary prints one line instead).  The Python API
    leaves logging alone."""
    import logging

    if DEBUG["on"] or not DEBUG["cli"]:
        return
    names = [n for n in list(logging.root.manager.loggerDict) if n.split(".")[0] in prefixes]
    for n in set(names) | set(prefixes):
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)


def run_boundary(command: str, fn, debug: bool = False) -> int:
    """fn() -> exit code, with every exception turned into a message and a documented exit code."""
    import sys

    DEBUG["on"], DEBUG["cli"] = debug, True
    try:
        code = fn()
        sys.stdout.flush()
        return int(code or 0)
    except SystemExit as exc:  # argparse: --help (0), usage errors (2)
        return exc.code if isinstance(exc.code, int) else (EXIT_INPUT if exc.code else 0)
    except BaseException as exc:  # noqa: BLE001 - the boundary: everything is classified
        return report(exc, command, debug)
    finally:
        DEBUG["on"], DEBUG["cli"] = False, False
