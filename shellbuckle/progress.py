"""Progress of long commands: units done/total, rate and ETA on stderr.

On a terminal the bar is drawn by tqdm (redrawn in place).  Into a file or a
pipe, plain lines are written, at most every ``log_interval`` seconds, so that
logs of batch jobs stay readable (no carriage returns).  Before the first unit
is done the ETA comes from a calibration (``seconds_per_unit``, e.g. the sweep's
timed first points); afterwards from the rate since the start (units done before
the start, e.g. resumed sweep points, are excluded).  ``enabled=False``
(``--no-progress``) draws nothing.

    with track(total=len(jobs), label="p_c", enabled=not a.no_progress) as bar:
        for job in jobs:
            ...
            bar.update()
"""

from __future__ import annotations

import contextlib
import sys
import time


def format_duration(seconds: float) -> str:
    """Seconds as H:MM:SS (or M:SS under an hour); '?' when unknown."""
    if seconds is None or not (seconds >= 0.0) or seconds == float("inf"):
        return "?"
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of ``total`` units of work, of which ``done`` were finished before we started.

    The rate counts only the work done since the start (resumed points are
    excluded), so the ETA is that of the remaining work.
    """

    def __init__(
        self,
        total: int,
        done: int = 0,
        stream=None,
        enabled: bool = True,
        width: int = 28,
        min_interval: float = 0.2,
        log_interval: float = 10.0,
        label: str = "points",
        seconds_per_unit: float | None = None,
        use_tqdm: bool | None = None,
    ):
        self.total = int(total)
        self.done = int(done)
        self.start_done = self.done
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self.label = label
        self.seconds_per_unit = seconds_per_unit
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.min_interval = min_interval if self.tty else log_interval
        self.t0 = time.perf_counter()
        self._last = -float("inf")
        self._drawn = None  # the count shown last
        self._bar = None
        if enabled and (self.tty if use_tqdm is None else use_tqdm):
            self._bar = _tqdm_bar(self)

    def rate(self) -> float:
        """Units per second since the start."""
        dt = time.perf_counter() - self.t0
        n = self.done - self.start_done
        return n / dt if dt > 0 and n > 0 else 0.0

    def eta(self) -> float:
        r = self.rate()
        if r > 0:
            return (self.total - self.done) / r
        if self.seconds_per_unit is not None:
            return (self.total - self.done) * self.seconds_per_unit
        return float("inf")

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = round(frac * self.width)
        bar = "#" * fill + "." * (self.width - fill)
        return (
            f"[{bar}] {self.done}/{self.total} {self.label} {100 * frac:5.1f}%  "
            f"{self.rate():.1f}/s  ETA {format_duration(self.eta())}"
        )

    def update(self, n: int = 1, force: bool = False) -> None:
        self.done += n
        if not self.enabled:
            return
        if self._bar is not None:
            if self.done - n == self.start_done:  # the measured rate takes over from the calibration
                self._bar.set_postfix_str("", refresh=False)
            self._bar.update(n)
            return
        now = time.perf_counter()
        if force or now - self._last >= self.min_interval or self.done >= self.total:
            self._last = now
            self._draw()

    def set_label(self, text: str) -> None:
        """What is being worked on now (shown in front of the bar; plain lines show it at the next line)."""
        if self._bar is not None:
            self._bar.set_description_str(text, refresh=False)
        else:
            self.label_now = text

    def write(self, text: str, log=print) -> None:
        """Print a message (through ``log``) without tearing the bar."""
        if self._bar is not None:
            self._bar.clear()
            log(text)
            self._bar.refresh()
        else:
            log(text)

    def _draw(self) -> None:
        line = self.line()
        now_label = getattr(self, "label_now", "")
        if now_label:
            line += f"  ({now_label})"
        if self.tty:
            self.stream.write("\r" + line + "\x1b[K")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self._drawn = self.done

    def close(self) -> None:
        """Draw the final state and end the line."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            return
        if self._drawn != self.done:
            self._draw()
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _tqdm_bar(p: Progress):
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is a core dependency; without it the plain bar is drawn in place
        return None
    import shutil

    # tqdm hides a bar when it reads a terminal size < 1 (a pty without a size): take the stdlib's fallback (80x24)
    size = shutil.get_terminal_size()
    bar = tqdm(total=p.total, initial=p.done, file=p.stream, unit=p.label, mininterval=p.min_interval,
               ncols=max(size.columns, 40), nrows=max(size.lines, 2), smoothing=0.1, leave=True, disable=False)
    if p.seconds_per_unit is not None:
        bar.set_postfix_str(f"calibrated ETA {format_duration(p.eta())}", refresh=True)
    return bar


@contextlib.contextmanager
def track(total: int, label: str = "steps", enabled: bool = True, stream=None, seconds_per_unit=None, **kw):
    """A :class:`Progress` as a context manager (closed at the end, also on errors)."""
    p = Progress(total, stream=stream, enabled=enabled, label=label, seconds_per_unit=seconds_per_unit, **kw)
    try:
        yield p
    finally:
        p.close()
