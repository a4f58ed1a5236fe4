"""Blocks of cases through the parallel sweep kernel: the unit of work of a local run
and of a Dask task alike."""

from __future__ import annotations

import contextlib
import time
import warnings
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numba
import numpy as np

from .._kernels.batch import run_cases
from .._kernels.record import TimeGrid
from .._names import PER_CYCLE, RUN_SUMMARY
from ..motion.checks import whole_number

#: Locally, blocks adapt to about ``CHUNK_SECONDS`` of work each (the unit of progress
#: reports and of interruption).
CHUNK_SECONDS = 0.25
_FIRST_CHUNK = 16
_MAX_CHUNK = 4096  # bounds the reused per-cycle work buffer (and its page faults)
#: dtypes of the per-case summaries, in ``RUN_SUMMARY`` order.
SUMMARY_DTYPES = {"n_cycles": np.int32, "rest_time": np.float64,
                  "rest_position": np.float64, "status": np.int8,
                  "event_limit_hit": np.int8}
assert tuple(SUMMARY_DTYPES) == tuple(RUN_SUMMARY)

Progress = Callable[[int, int], None]


class SweepSettings(NamedTuple):
    """How every case of a sweep runs: the time grid, the stepper's code
    (``sweep.METHODS``) and the complete cycles counted at most."""

    grid: TimeGrid
    method: int
    max_cycles: int


def compute_chunk(cases: np.ndarray, settings: SweepSettings,
                  work: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Run a block of cases through the parallel kernel; returns its summaries.

    ``settings`` is a ``SweepSettings``.  The per-cycle outputs are
    filled in ``work`` (reused between blocks, so its pages are touched once) and
    returned trimmed to the cycles this block has: memory grows with cases times the
    cycles they have, never with the cycle limit or the steps.
    """
    grid, method, max_cycles = settings
    n = cases.shape[0]
    if work is None or work.shape[1] < n or work.shape[2] != max_cycles:
        work = np.empty((len(PER_CYCLE), n, max_cycles))
    summary = np.empty((len(RUN_SUMMARY), n))
    per_cycle = run_cases(cases, grid, method, max_cycles, work[:, :n], summary)
    out = {name: summary[j].astype(dtype) for j, (name, dtype) in
           enumerate(SUMMARY_DTYPES.items())}
    out["per_cycle"] = per_cycle
    return out


def concatenate(parts: Sequence[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Join blocks in order, padding their per-cycle outputs with NaN to a common width."""
    width = max(1, max(p["per_cycle"].shape[2] for p in parts))
    joined = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]
              if key != "per_cycle"}
    if len(parts) == 1 and parts[0]["per_cycle"].shape[2] == width:
        joined["per_cycle"] = parts[0]["per_cycle"]
        return joined
    # each value is written once: the blocks, then NaN only past each block's width
    per_cycle = np.empty((len(PER_CYCLE), len(joined["n_cycles"]), width))
    start = 0
    for p in parts:
        block = p["per_cycle"]
        stop = start + block.shape[1]
        per_cycle[:, start:stop, : block.shape[2]] = block
        per_cycle[:, start:stop, block.shape[2]:] = np.nan
        start = stop
    joined["per_cycle"] = per_cycle
    return joined


@contextlib.contextmanager
def threads(n: int | None):
    """numba's thread count set to n inside the block (all cores when None; more than
    the cores is capped at the cores, with a warning)."""
    if n is None:
        yield
        return
    cores = numba.config.NUMBA_NUM_THREADS
    whole_number("threads", n, 1)
    if n > cores:
        warnings.warn(f"threads = {n} is more than the {cores} cores numba can use here: "
                      f"running on {cores}", RuntimeWarning, stacklevel=3)
        n = cores
    previous = numba.get_num_threads()
    numba.set_num_threads(int(n))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def run_local(cases, settings, *, threads_: int | None = None, chunk: int | None = None,
              progress: Progress | None = None, sink=None):
    """All cases (a ``cases.CaseTable``, or an array of rows) in this process, block by
    block (interruptible between blocks).

    With ``chunk`` None, a block holds about ``CHUNK_SECONDS`` of work: the first is
    small, the next ones are sized from the measured rate.  Each block's summaries go
    to ``sink(first row, summaries)`` when given (and nothing is kept: None is
    returned), else they are joined and returned.
    """
    parts = []
    table = as_table(cases)
    n = table.n
    with threads(threads_):
        size = _FIRST_CHUNK * numba.get_num_threads() if chunk is None else chunk
        # one buffer for every block: blocks never exceed it (adaptive ones stop at
        # _MAX_CHUNK); only the part a block uses is ever touched
        largest = size if chunk is not None else max(size, _MAX_CHUNK)
        work = np.empty((len(PER_CYCLE), min(n, largest), settings.max_cycles))
        start = 0
        if progress is not None:
            progress(0, n)
        while start < n:
            t0 = time.perf_counter()
            part = compute_chunk(table.rows(start, start + size), settings, work)
            if sink is None:
                parts.append(part)
            else:
                sink(start, part)
            start += size
            if progress is not None:
                progress(min(start, n), n)
            if chunk is None:
                rate = size / max(time.perf_counter() - t0, 1e-6)
                # never shrink: the first block's time includes compiling the kernel
                size = int(min(max(rate * CHUNK_SECONDS, size), 4 * size, _MAX_CHUNK))
    return None if sink is not None else concatenate(parts)


class _Rows:
    """An array of rows seen as a table (``rows(start, stop)``, ``n``)."""

    def __init__(self, cases: np.ndarray):
        self.cases, self.n = cases, cases.shape[0]

    def rows(self, start: int, stop: int) -> np.ndarray:
        return self.cases[start:stop]


def as_table(cases):
    """A ``cases.CaseTable`` as it is, an array of rows wrapped to look like one."""
    return cases if hasattr(cases, "rows") else _Rows(cases)
