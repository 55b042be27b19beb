"""What libraries may log on the command line (Dask's tracebacks only with --debug)."""

from __future__ import annotations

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
