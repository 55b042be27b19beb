"""Output values: CSV cells and JSON without nan/inf, and output files checked before any work."""

from __future__ import annotations

import math

from shellbuckle.errors import InputError, ResourceError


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


def csv_cell(v):
    """A CSV cell: floats by repr (exact), nan/inf as an empty cell, lists and dicts as JSON, others unchanged."""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    if isinstance(v, (list, tuple, dict)):
        import json

        return json.dumps(json_safe(v if isinstance(v, dict) else list(v)), sort_keys=True)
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
