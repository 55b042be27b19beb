"""The sweep's files: the append-only CSV journal of sealed rows (flush + fsync, atomic rewrites), the lock that
keeps two sweeps off one output, and Parquet I/O."""

from __future__ import annotations

import csv
import errno
import os
from pathlib import Path

from shellbuckle import errors
from shellbuckle.sweep.rows import COLUMNS, HEADER, cell, check_line, encode, seal, typed_column
from shellbuckle.sweep.spec import OutputMismatch, SweepError


class ResultsFile:
    """Append-only CSV journal of sealed rows; rewritten only atomically (temp file + os.replace)."""

    def __init__(self, path: Path, header: str = HEADER):
        self.path = Path(path)
        self.header = header  # the header of a critical-pressure sweep, or of a simulation sweep

    def _atomic_write(self, text: str) -> None:
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            with errors.naming(self.path), open(tmp, "w", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
        except BaseException:
            _unlink_quietly(tmp)  # no temporary file left behind (ENOSPC, Ctrl-C)
            raise
        _fsync_dir(self.path.parent)

    def create(self) -> None:
        self._atomic_write(self.header)

    def load(self) -> tuple[dict, int]:
        """Intact rows by point id, and how many torn, corrupt or duplicate lines were dropped."""
        with open(self.path, "rb") as fh:
            raw = fh.read()
        lines = []
        for b in raw.splitlines(keepends=True):  # a line with a bad byte is a damaged line: dropped below
            try:
                lines.append(b.decode("utf-8"))
            except UnicodeDecodeError:
                lines.append(None)
        if not lines or lines[0] != self.header:
            got = (lines[0] or "(not UTF-8)").rstrip("\n") if lines else "(empty file)"
            raise OutputMismatch(
                f"{self.path}: the header is not that of a sweep output of this version; "
                f"expected {self.header.rstrip()!r}, found {got!r}"
            )
        rows, dropped = {}, 0
        for line in lines[1:]:
            body = None if line is None else check_line(line)
            if body is None:
                dropped += 1
                continue
            pid = body.split(",", 1)[0]
            if pid in rows:
                dropped += 1
                continue
            rows[pid] = body
        return rows, dropped

    def rewrite(self, bodies) -> None:
        self._atomic_write(self.header + "".join(seal(b) for b in bodies))

    def write_sealed(self, lines) -> None:
        """The file as the header and these complete (sealed) lines, atomically."""
        self._atomic_write(self.header + "".join(lines))

    def append(self, lines: list[str]) -> None:
        with errors.naming(self.path), open(self.path, "a", newline="") as fh:
            fh.write("".join(lines))
            fh.flush()
            os.fsync(fh.fileno())


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - not possible on every platform
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


LOCK_FDS: set = set()  # lock files open in this process (a forked worker closes its copies)
_LOCKED_PATHS: set = set()


def _unlink_quietly(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


class Lock:
    """An exclusive lock next to the output, so that two sweeps never write one file."""

    def __init__(self, path: Path):
        self.path = path.with_name(f".{path.name}.lock")
        self.fh = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on Windows
            return self
        # a POSIX record lock (lockf) belongs to this process only: forked workers do not hold it
        # (flock locks are shared with every fork), and it goes when this process dies
        key = os.path.realpath(self.path)
        if key in _LOCKED_PATHS:  # lockf does not exclude this process itself
            raise SweepError(f"{self.path}: another sweep in this process is writing this output")
        try:  # O_NOFOLLOW: a symlink at the lock's name is refused, its target never touched (no O_TRUNC)
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            if exc.errno == errno.ELOOP or os.path.islink(self.path):
                raise OutputMismatch(
                    f"{self.path}: the lock file of this output is a symbolic link; remove it (it is not a lock a "
                    "sweep made) and rerun"
                ) from None
            raise
        import stat

        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise OutputMismatch(f"{self.path}: the lock file of this output is not a regular file; remove it")
        self.fh = os.fdopen(fd, "w")  # non-inheritable across exec (PEP 446)
        try:
            fcntl.lockf(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.close()
            raise SweepError(
                f"{self.path}: another sweep is writing this output (a running process holds the lock); "
                "wait for it, or choose another --out"
            ) from None
        LOCK_FDS.add(self.fh.fileno())
        _LOCKED_PATHS.add(key)
        self._key = key
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            LOCK_FDS.discard(self.fh.fileno())
            _LOCKED_PATHS.discard(getattr(self, "_key", None))
            self.fh.close()
            try:
                os.unlink(self.path)
            except OSError:
                pass


def require_pyarrow():
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise SweepError(
            "Parquet output (--out ending in .parquet) needs pyarrow, which is not installed: "
            "`pip install pyarrow`, or write CSV (any other suffix)"
        ) from None


def write_parquet(bodies: list[str], path: Path) -> None:
    """The sorted rows as a Parquet file with typed columns (atomically)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = [next(csv.reader([b])) for b in bodies]
    cols = {name: typed_column(name, [r[j] for r in rows]) for j, name in enumerate(COLUMNS[:-1])}
    table = pa.table(cols)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        _unlink_quietly(tmp)
        raise


def parquet_bodies(path: Path) -> list[str]:
    """Rows of a finished Parquet sweep as CSV bodies (to resume or extend it)."""
    import pyarrow.parquet as pq

    return [encode([cell(r.get(c)) for c in COLUMNS[:-1]]) for r in pq.read_table(path).to_pylist()]
