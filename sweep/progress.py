"""A progress line on stderr: units of work (cases, steps) done, total, rate, time left."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Callable ``(done, total)`` that redraws one line at most every ``interval`` s."""

    def __init__(self, label: str = "sweep", stream: TextIO | None = None,
                 interval: float = 0.2, width: int = 24, unit: str = "cases") -> None:
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.width = width
        self.start = time.perf_counter()
        self._last = -float("inf")
        self._first = None  # (time, done) of the first report with work done

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if 0 < done < total and now - self._last < self.interval:
            return
        self._last = now
        if self._first is None and done > 0:
            self._first = (now, done)
        t1, d1 = self._first or (self.start, 0)
        # the rate since the first block: that one includes compiling the kernel
        if now > t1 and done > d1:
            rate = (done - d1) / (now - t1)
        else:
            rate = done / max(now - self.start, 1e-9)
        left = (total - done) / rate if rate > 0 else float("inf")
        filled = int(self.width * done / max(total, 1))
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total} {self.unit}  "
                          f"{rate:,.0f} {self.unit}/s  {left:5.1f} s left ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
