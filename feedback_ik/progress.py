"""A terminal progress bar for long runs: shown on a TTY after about a second, silent elsewhere."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Draw ``[#####.....]  45 %  4501/10001 steps  2.1 s`` on one terminal line.

    Nothing is written unless ``stream`` is a terminal and the run has lasted at least
    ``delay`` seconds, so short runs, pipes, files and CI logs stay clean.

    Args:
        total: The number of steps.
        label: What is counted.
        stream: Where to draw; standard error by default.
        delay: Seconds before the bar first appears [s].
        width: Characters of the bar itself.
    """

    def __init__(
        self, total: int, label: str = "steps", stream: TextIO | None = None, delay: float = 1.0, width: int = 30
    ) -> None:
        self.total, self.label, self.delay, self.width = max(int(total), 1), label, delay, width
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self.drawn = False

    def update(self, done: int) -> None:
        """Redraw for ``done`` steps (cheap when the bar is off or not yet due)."""
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        if elapsed < self.delay:
            return
        fraction = min(max(done / self.total, 0.0), 1.0)
        filled = round(fraction * self.width)
        self.stream.write(
            f"\r[{'#' * filled}{'.' * (self.width - filled)}] {100 * fraction:5.1f} %  "
            f"{done}/{self.total} {self.label}  {elapsed:.1f} s"
        )
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """Finish the line if anything was drawn."""
        if self.drawn:
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()
