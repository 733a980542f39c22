"""A text progress bar for long command-line runs, written to standard error."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Progress over ``total`` equal tasks, with the estimated time left.

    Args:
        total: Number of tasks (for example, controllers to simulate).
        stream: Where to draw; standard error by default.
        width: Bar width in characters.
    """

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30):
        self.total = max(total, 1)
        self.stream = stream or sys.stderr
        self.width = width
        self._start = time.monotonic()
        self._done = 0
        self._last_draw = 0.0

    def update(self, label: str, fraction: float) -> None:
        """Report that the current task ``label`` is ``fraction`` done."""
        overall = (self._done + min(max(fraction, 0.0), 1.0)) / self.total
        now = time.monotonic()
        if now - self._last_draw < 0.2:
            return
        self._last_draw = now
        elapsed = now - self._start
        eta = elapsed * (1.0 - overall) / overall if overall > 0 else float("nan")
        filled = int(round(self.width * overall))
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r[{bar}] {100 * overall:5.1f}% {label:<8s} {eta:6.1f} s left")
        self.stream.flush()

    def task_done(self, label: str) -> None:
        """Mark the current task finished."""
        self._done += 1
        self._last_draw = 0.0
        self.update(label, 0.0)
        if self._done >= self.total:
            self.stream.write("\n")
            self.stream.flush()
