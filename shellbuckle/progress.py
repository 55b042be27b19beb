"""A small progress bar for long sweeps: points done/total, rate and ETA on stderr.

No dependency beyond the standard library.  On a terminal the bar redraws itself
in place (carriage return); into a file or pipe it writes a plain line at most
every ``log_interval`` seconds, so logs of batch jobs stay readable.
"""

from __future__ import annotations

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
    ):
        self.total = int(total)
        self.done = int(done)
        self.start_done = self.done
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self.label = label
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.min_interval = min_interval if self.tty else log_interval
        self.t0 = time.perf_counter()
        self._last = -float("inf")
        self._drawn = None  # the count shown last

    def rate(self) -> float:
        """Units per second since the start."""
        dt = time.perf_counter() - self.t0
        n = self.done - self.start_done
        return n / dt if dt > 0 and n > 0 else 0.0

    def eta(self) -> float:
        r = self.rate()
        return (self.total - self.done) / r if r > 0 else float("inf")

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
        now = time.perf_counter()
        if force or now - self._last >= self.min_interval or self.done >= self.total:
            self._last = now
            self._draw()

    def _draw(self) -> None:
        if self.tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()
        self._drawn = self.done

    def close(self) -> None:
        """Draw the final state and end the line."""
        if not self.enabled:
            return
        if self._drawn != self.done:
            self._draw()
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
