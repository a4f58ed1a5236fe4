"""Progress of long work as a tqdm bar: a line on a terminal, a widget in a notebook."""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm.auto import tqdm


class ProgressBar:
    """Callable ``(done, total)`` that drives a tqdm bar (the ``progress`` argument of
    ``sweep.run`` and ``sweep.frequency_response``).

    Parameters
    ----------
    label : str
        Text before the bar.
    unit : str
        What is counted (cases, steps).
    stream : file, optional
        Where a terminal bar is drawn (standard error by default).
    disable : bool or None
        True: silent; None: silent unless ``stream`` is a terminal (the command line's
        choice); False (default): always drawn.
    """

    def __init__(self, label: str = "sweep", unit: str = "cases",
                 stream: TextIO | None = None, disable: bool | None = False) -> None:
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.disable = disable
        self._bar = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            self._bar = tqdm(total=total, desc=self.label, unit=f" {self.unit}",
                             file=self.stream, disable=self.disable, dynamic_ncols=True,
                             mininterval=0.2)
        self._bar.total = total
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        """End the bar (its line stays on a terminal)."""
        if self._bar is not None:
            self._bar.close()
