"""A dependency-free progress bar for long surveys, on stderr.

On a terminal it redraws one line in place (at most ten times a second)::

    survey  312/1152 [#######...............]  27%  4.1/s  0:01:16 elapsed  0:03:25 left  failed 2

Elsewhere (a log file, CI, a batch job) it prints a plain line every ``interval`` seconds
(default 30) and at the end, so logs stay short. The total may still grow while the bar runs
(``open_total``): tissues whose edges are not yet listed; it then shows ``312/1152+`` and no
time left.

Why not a library: ``rich.progress`` (installed with meshio) writes nothing to a stream that
is not a terminal until the run ends, so a batch job's log would stay silent for hours; it
also costs more to import and per update than this bar (``benchmarks/bench_progress.py``).
tqdm would be a new dependency for the same bar.
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float | None) -> str:
    """``H:MM:SS`` (``?`` for unknown)."""
    if seconds is None or seconds != seconds or seconds == float("inf"):
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    """Counts finished transitions and shows rate, elapsed time and time left.

    Parameters
    ----------
    total : int
        Transitions to compute in this run (not counting those already stored).
    desc : str
        Label at the start of the line.
    stream : file, optional
        Where to write (default ``sys.stderr``).
    enabled : bool
        ``False`` makes every method a no-op except the counting.
    interval : float
        Seconds between lines when the stream is not a terminal.
    tty : bool, optional
        Force terminal (``True``) or log (``False``) behaviour; default asks the stream.
    """

    def __init__(
        self,
        total: int = 0,
        *,
        desc: str = "survey",
        stream: TextIO | None = None,
        enabled: bool = True,
        interval: float = 30.0,
        tty: bool | None = None,
    ):
        self.total = int(total)
        self.done = 0
        self.failed = 0
        self.flagged = 0
        self.open_total = False
        self.desc = desc
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.interval = float(interval)
        if tty is None:
            isatty = getattr(self.stream, "isatty", None)
            tty = bool(isatty and isatty())
        self.tty = tty
        self.start = time.monotonic()
        self._last = float("-inf")
        self._closed = False
        self._width = 0

    # -- counting ------------------------------------------------------------------------------

    def add_total(self, n: int) -> None:
        """More transitions became known (a tissue's edges were listed)."""
        self.total += int(n)
        self._maybe_render()

    def update(self, n: int = 1, *, failed: int = 0, flagged: int = 0) -> None:
        """``n`` more transitions finished, of which ``failed`` failed, ``flagged`` flagged."""
        self.done += int(n)
        self.failed += int(failed)
        self.flagged += int(flagged)
        self._maybe_render()

    @property
    def elapsed(self) -> float:
        """Seconds since the start (monotonic clock)."""
        return time.monotonic() - self.start

    @property
    def rate(self) -> float | None:
        """Transitions per second so far (``None`` before the first)."""
        el = self.elapsed
        return self.done / el if self.done and el > 0 else None

    @property
    def remaining_seconds(self) -> float | None:
        """Estimated seconds to go at the rate so far (``None`` before the first transition
        or when the total is open)."""
        rate = self.rate
        if self.open_total or not rate:
            return None
        return max(0, self.total - self.done) / rate

    # -- display -------------------------------------------------------------------------------

    def line(self, bar_width: int | None = None) -> str:
        """The status line (without carriage return or newline)."""
        total = f"{self.total}{'+' if self.open_total else ''}"
        parts = [f"{self.desc} {self.done:>{len(str(self.total))}}/{total}"]
        frac = self.done / self.total if self.total else 0.0
        if bar_width:
            filled = int(round(bar_width * min(frac, 1.0)))
            parts.append("[" + "#" * filled + "." * (bar_width - filled) + "]")
        parts.append(f"{100 * frac:3.0f}%")
        rate = self.rate
        if rate is None:
            parts.append("-/s")
        elif rate >= 1:
            parts.append(f"{rate:.1f}/s")
        else:
            parts.append(f"{60 * rate:.1f}/min")
        parts.append(f"{format_duration(self.elapsed)} elapsed")
        parts.append(f"{format_duration(self.remaining_seconds)} left")
        if self.failed:
            parts.append(f"failed {self.failed}")
        if self.flagged:
            parts.append(f"flagged {self.flagged}")
        return "  ".join(parts)

    def _maybe_render(self, force: bool = False) -> None:
        if not self.enabled or self._closed:
            return
        now = time.monotonic()
        min_gap = 0.1 if self.tty else self.interval
        if not force and now - self._last < min_gap:
            return
        self._last = now
        if self.tty:
            cols = shutil.get_terminal_size((100, 20)).columns
            text = self.line(bar_width=0)
            bar = max(0, min(30, cols - len(text) - 4))
            text = self.line(bar_width=bar if bar >= 10 else None)[: cols - 1]
            pad = " " * max(0, self._width - len(text))
            self._width = len(text)
            self.stream.write("\r" + text + pad)
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def render(self) -> None:
        """Draw now, whatever the time since the last draw."""
        self._maybe_render(force=True)

    def close(self) -> None:
        """Final draw; ends the terminal line."""
        if self._closed:
            return
        if self.enabled and (self.done or self.total):
            self._maybe_render(force=True)
            if self.tty:
                self.stream.write("\n")
                self.stream.flush()
        self._width = 0
        self._closed = True

    def message(self, text: str) -> None:
        """Print a line of text without breaking the bar."""
        if not self.enabled:
            return
        if self.tty and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self._width = 0
        self.stream.write(text + "\n")
        self.stream.flush()
        if self.tty and not self._closed:
            self._maybe_render(force=True)
