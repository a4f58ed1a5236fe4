"""The sweep kernel: many cases in parallel, keeping only per-case and per-cycle summaries.

Each case runs the same driver as ``simulate`` with no samples stored (the exact stepper
then goes from event to event), stops at the cycle limit, and is summarised by the same
metric kernels.  Cases are independent, so the result of a case does not depend on the
number of threads or on how cases are cut into chunks.
"""

import math

import numpy as np
from numba import njit, prange

from .._names import RUN_SUMMARY
from .drive import integrate
from .events import EXACT, RK4, event_bound
from .metrics import cycle_outputs
from .record import F0, FORCED_VIBRATION, FREE_VIBRATION, L, X0, V0, is_free, model_of
from .sampled import no_force

# Rows of the per-case summary: positions in ``sweep._names.RUN_SUMMARY``.
N_CYCLES, REST_TIME, REST_POSITION, STATUS, EVENT_LIMIT_HIT = (
    tuple(RUN_SUMMARY).index(name) for name in
    ("n_cycles", "rest_time", "rest_position", "status", "event_limit_hit"))


@njit(cache=True)
def _run_case(method, forcing, row, grid, max_cycles, samples, none):
    """One case of the sweep: the driver on the row's model from its start, with the
    empty ``samples`` and no sampled force (``forcing``: a constant code)."""
    model = model_of(row)
    limits = (event_bound(model, grid.t_end), max_cycles)
    if method == RK4:  # the stepper as a constant: one specialised driver each
        return integrate(RK4, forcing, model, (row[X0], row[V0]), grid, samples, limits, none)
    return integrate(EXACT, forcing, model, (row[X0], row[V0]), grid, samples, limits, none)


@njit(cache=True, parallel=True, nogil=True)
def run_cases(cases, grid, method, max_cycles, work, summary):
    """Run every row of ``cases`` (columns ``sweep._names.CASE_COLUMNS``) on the time
    grid ``grid`` by the stepper ``method``, fill the summaries and return the per-cycle
    outputs, shape (len(PER_CYCLE), n_cases, slots): one slot per maximum, as many as
    the case with the most has (at most ``max_cycles``), NaN where a case has none.

    ``work`` is a buffer of at least (len(PER_CYCLE), n_cases, max_cycles) the metrics
    are written into first (reused between calls, only the slots a case uses are
    touched); ``summary`` has shape (len(RUN_SUMMARY), n_cases): the number of cycles,
    rest time [s], rest position [m], status code and event-limit flag of each case, as
    floats (one array: numba's parallel loops do not write through a tuple of arrays).
    Cycles are counted up to ``max_cycles`` complete ones.  The kernel holds no lock
    (``nogil``): a streamed sweep's writer thread runs while it computes.
    """
    empty = np.empty(0)
    samples, none = (empty, empty, empty), no_force()
    n = cases.shape[0]
    filled = np.empty(n, np.int64)
    for i in prange(n):
        row = cases[i]
        if is_free(row[F0], 0):
            out = _run_case(method, FREE_VIBRATION, row, grid, max_cycles, samples, none)
        else:
            out = _run_case(method, FORCED_VIBRATION, row, grid, max_cycles, samples, none)
        summary[N_CYCLES, i], filled[i] = cycle_outputs(out.log, out.n_events, row[L],
                                                        work[:, i])
        summary[REST_TIME, i] = out.rest_time
        summary[REST_POSITION, i] = out.rest_position
        summary[STATUS, i] = out.status
        summary[EVENT_LIMIT_HIT, i] = 1.0 if out.event_limit_hit else 0.0
    used = 0
    for i in range(n):
        used = max(used, filled[i])
    # the copy out of the buffer, NaN past each case's slots, in parallel and in one
    # pass: the buffer is read once and no slot is written twice
    per_cycle = np.empty((work.shape[0], n, used))
    for i in prange(n):
        for j in range(work.shape[0]):
            for slot in range(filled[i]):
                per_cycle[j, i, slot] = work[j, i, slot]
            for slot in range(filled[i], used):
                per_cycle[j, i, slot] = math.nan
    return per_cycle
