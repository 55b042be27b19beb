"""The row format of a sweep output: columns, cells, CRC-sealed CSV lines, and the rendering of a record as a row.

Every row carries the inputs of its point, the accuracy setting, the flattened record of ``api.pc_record``,
a status and a stable point id, and ends with a CRC-32 of the row (``seal``/``check_line``): a torn or altered
line fails its CRC.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import zlib

from shellbuckle.api import CONTRACT_KEYS
from shellbuckle.rg.flow import Accuracy

ACCURACY_FIELDS = tuple(f.name for f in dataclasses.fields(Accuracy))


INPUT_COLUMNS = ("point_id", "index", "criterion", "tbar", "gamma", "nu", "ln_time_ratio", "barrier_model") + tuple(
    f"accuracy.{f}" for f in ACCURACY_FIELDS
)
RECORD_COLUMNS = tuple(k for k in CONTRACT_KEYS if k not in INPUT_COLUMNS) + (
    "non_interval",
    "windows",
    "flows",
    "nfev",
    "seconds",
    "converged",
    "flags",
    "trusted",
    "pc_error_estimate",
    "method",
    "note",
)
COLUMNS = INPUT_COLUMNS + ("status",) + RECORD_COLUMNS + ("extra", "row_crc")
# differ between two runs of the same point: wall time, and the CRC that covers it
VOLATILE_COLUMNS = ("seconds", "row_crc")
INT_COLUMNS = ("index", "accuracy.max_steps", "accuracy.scan_points", "flows", "nfev")
BOOL_COLUMNS = ("boundary", "non_interval", "converged", "trusted")
STR_COLUMNS = (
    "point_id", "criterion", "barrier_model", "status", "windows", "flags", "method", "note", "extra", "row_crc"
)
HEADER = ",".join(COLUMNS) + "\n"


def _one_line(s: str) -> str:
    return " ".join(s.split()) if ("\n" in s or "\r" in s) else s


def cell(v) -> str:
    """A value as CSV text: floats by repr (round-trips exactly), lists and dicts as JSON, None as ''."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return _one_line(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(_plain(v), sort_keys=True)
    try:  # numpy scalars
        import numpy as np

        if isinstance(v, np.bool_):
            return cell(bool(v))
        if isinstance(v, np.integer):
            return str(int(v))
        if isinstance(v, np.floating):
            return repr(float(v))
        if isinstance(v, np.ndarray):
            return json.dumps(_plain(v.tolist()))
    except ImportError:  # pragma: no cover
        pass
    return _one_line(str(v))


def _plain(v):
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        return v.item()
    return v


def _flatten(rec: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in rec.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def encode(cells: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(cells)
    return buf.getvalue()


def seal(body: str) -> str:
    """A complete line: the CSV body, its CRC-32 as the last field, and the newline."""
    return f"{body},{zlib.crc32(body.encode()):08x}\n"


def check_line(line: str) -> str | None:
    """The body of a complete, intact line, else None (torn or corrupted)."""
    if not line.endswith("\n"):
        return None
    body, sep, crc = line[:-1].rpartition(",")
    if not sep or len(crc) != 8 or f"{zlib.crc32(body.encode()):08x}" != crc:
        return None
    return body


def render_row(point, spec_cells: tuple, rec: dict | None, status: str) -> str:
    """One sealed output line for a point (a spec.Point; spec_cells: barrier model and accuracy cells)."""
    cells = {
        "point_id": point.point_id,
        "index": str(point.index),
        "criterion": point.criterion,
        "tbar": cell(point.tbar),
        "gamma": cell(point.gamma),
        "nu": cell(point.nu),
        "ln_time_ratio": cell(point.ln_time_ratio),
        "barrier_model": spec_cells[0],
    }
    for f, c in zip(ACCURACY_FIELDS, spec_cells[1]):
        cells[f"accuracy.{f}"] = c
    cells["status"] = _one_line(status)
    extra = {}
    for k, v in _flatten(rec or {}).items():
        if k in INPUT_COLUMNS:
            if cell(v) != cells[k]:  # the record disagrees with its input: keep both
                extra[f"record.{k}"] = _plain(v)
        elif k in RECORD_COLUMNS:
            cells[k] = cell(v)
        else:
            extra[k] = _plain(v)
    cells["extra"] = json.dumps(extra, sort_keys=True) if extra else ""
    return seal(encode([cells.get(c, "") for c in COLUMNS[:-1]]))


def reindex(body: str, index: int) -> str:
    cells = next(csv.reader([body]))
    cells[1] = str(index)
    return seal(encode(cells))


def typed_column(name: str, cells: list[str]):
    conv = {c: int for c in INT_COLUMNS}.get(name)
    if name in BOOL_COLUMNS:
        conv = {"True": True, "False": False}.__getitem__
    elif conv is None and name not in STR_COLUMNS:
        conv = float
    if conv is None:
        return cells
    try:
        return [conv(c) if c != "" else None for c in cells]
    except (ValueError, KeyError):
        return cells  # a record put something unexpected here: keep the text
