"""A small text progress bar with a time estimate, written to stderr.

No dependency: a line such as::

    registration [##########----------]  500/1000  50%  41.2 trials/s  0:12 elapsed  ETA 0:12

redrawn in place on a terminal (carriage return, at most ten times a second) and written as a
plain line every few seconds when the stream is not a terminal (a log file, CI), so logs do not
fill with redraws. The estimate counts only the trials run in this invocation: trials already
finished in an earlier, resumed run are shown as done but do not inflate the rate.

``ETA = remaining / rate`` with ``rate = finished_this_run / elapsed``.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from scenarios.errors import ScenarioInputError

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``h:mm:ss`` (or ``m:ss`` under an hour) for a duration in seconds; ``?`` when unknown."""
    if not (seconds >= 0) or seconds == float("inf"):
        return "?"
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class Progress:
    """Progress of ``total`` units of work of which ``already_done`` were done before.

    Args:
        total: number of units in all (trials).
        label: a short word printed first.
        already_done: units finished before this run (resumed trials).
        stream: where to write (default ``sys.stderr``); nothing is written when ``None``
            is passed explicitly through ``enabled=False``.
        enabled: write anything at all.
        width: characters of the bar.
        min_interval_s: least time between redraws on a terminal.
        log_interval_s: least time between lines when the stream is not a terminal.
        unit: the unit's name in the rate (``trials``).
    """

    def __init__(
        self,
        total: int,
        *,
        label: str = "",
        already_done: int = 0,
        stream: TextIO | None = None,
        enabled: bool = True,
        width: int = 24,
        min_interval_s: float = 0.1,
        log_interval_s: float = 5.0,
        unit: str = "trials",
    ) -> None:
        if total < 0:
            raise ScenarioInputError(f"total must be >= 0, got {total}")
        if not 0 <= already_done <= total:
            raise ScenarioInputError(
                f"already_done must be in [0, total={total}], got {already_done}"
            )
        self.total = int(total)
        self.label = label
        self.already_done = int(already_done)
        self.done = int(already_done)
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.width = width
        self.min_interval_s = min_interval_s
        self.log_interval_s = log_interval_s
        self.unit = unit
        self.start = time.perf_counter()
        self._last_draw = -float("inf")
        try:
            self._tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self._tty = False

    # ----------------------------------------------------------------- numbers
    @property
    def elapsed_s(self) -> float:
        """Seconds since this run started."""
        return time.perf_counter() - self.start

    @property
    def rate(self) -> float:
        """Units per second finished in this run (0 before the first one)."""
        ran = self.done - self.already_done
        elapsed = self.elapsed_s
        return ran / elapsed if ran > 0 and elapsed > 0 else 0.0

    @property
    def eta_s(self) -> float:
        """Estimated seconds to finish (``inf`` before the first unit of this run)."""
        remaining = self.total - self.done
        if remaining <= 0:
            return 0.0
        rate = self.rate
        return remaining / rate if rate > 0 else float("inf")

    def line(self) -> str:
        """The progress line as text (without carriage return or newline)."""
        frac = self.done / self.total if self.total else 1.0
        filled = round(frac * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        digits = len(str(self.total))
        parts = [
            f"{self.label} [{bar}] {self.done:>{digits}d}/{self.total}",
            f"{100 * frac:3.0f}%",
            f"{self.rate:6.1f} {self.unit}/s",
            f"{format_duration(self.elapsed_s)} elapsed",
            f"ETA {format_duration(self.eta_s)}",
        ]
        if self.already_done:
            parts.append(f"({self.already_done} resumed)")
        return "  ".join(parts).lstrip()

    # ----------------------------------------------------------------- drawing
    def update(self, n: int = 1) -> None:
        """Count ``n`` more finished units and redraw if it is time to."""
        self.done = min(self.total, self.done + n)
        self._draw(force=self.done >= self.total)

    def _draw(self, *, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        interval = self.min_interval_s if self._tty else self.log_interval_s
        if not force and now - self._last_draw < interval:
            return
        self._last_draw = now
        self._drawn_done = self.done
        if self._tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def message(self, text: str) -> None:
        """Write ``text`` on a line of its own (above the bar on a terminal), then the bar."""
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r\x1b[K" + text + "\n")
            self.stream.flush()
            self._draw(force=True)
        else:
            self.stream.write(text + "\n")
            self.stream.flush()

    def start_drawing(self) -> None:
        """Start the clock (the workers are up) and draw the initial state."""
        self.start = time.perf_counter()
        self._draw(force=True)

    def close(self) -> None:
        """Draw the final state and end the line."""
        if not self.enabled:
            return
        if getattr(self, "_drawn_done", None) != self.done:
            self._draw(force=True)
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()
