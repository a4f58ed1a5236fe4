"""The sweep kernel: many cases in parallel, keeping only per-case and per-cycle summaries.

Each case runs the same driver as ``simulate`` with no samples stored (the exact stepper
then goes from event to event), stops at the cycle limit, and is summarised by the same
metric kernels.  Cases are independent, so the result of a case does not depend on the
number of threads or on how cases are cut into chunks.
"""

import numpy as np
from numba import njit, prange

from .._names import N_CYCLE_SHAPE, RUN_SUMMARY
from .drive import run
from .events import EXACT, RK4, event_bound
from .metrics import cycle_metrics, spring_metrics
from .record import X0, V0, model_of
from .sampled import no_force

# Rows of the per-case summary: positions in ``sweep._names.RUN_SUMMARY``.
N_CYCLES, REST_TIME, REST_POSITION, STATUS, EVENT_LIMIT_HIT = (
    tuple(RUN_SUMMARY).index(name) for name in
    ("n_cycles", "rest_time", "rest_position", "status", "event_limit_hit"))


@njit(cache=True, parallel=True)
def run_cases(cases, grid, method, max_cycles, per_cycle, summary):
    """Run every row of ``cases`` (columns ``sweep._names.CASE_COLUMNS``) on the time
    grid ``grid`` by the stepper ``method`` and fill the summaries.

    per_cycle has shape (len(PER_CYCLE), n_cases, max_cycles), ``summary``
    (len(RUN_SUMMARY), n_cases): the number of cycles, rest time [s], rest position [m],
    status code and event-limit flag of each case, as floats (one array: numba's
    parallel loops do not write through a tuple of arrays).  Cycles are counted up to
    ``max_cycles`` complete ones.
    """
    empty = np.empty(0)
    none = no_force()
    for i in prange(cases.shape[0]):
        model = model_of(cases[i])
        limits = (event_bound(model, grid.t_end), max_cycles)
        samples = (empty, empty, empty)
        if method == RK4:  # the stepper as a constant: one specialised driver each
            out = run(RK4, model, cases[i, X0], cases[i, V0], grid, samples, limits, none)
        else:
            out = run(EXACT, model, cases[i, X0], cases[i, V0], grid, samples, limits, none)
        log, n_ev, st, r_t, r_x, hit = out
        summary[N_CYCLES, i] = cycle_metrics(log, n_ev, per_cycle[:N_CYCLE_SHAPE, i])
        spring_metrics(log, n_ev, model.l, per_cycle[N_CYCLE_SHAPE:, i])
        summary[REST_TIME, i] = r_t
        summary[REST_POSITION, i] = r_x
        summary[STATUS, i] = st
        summary[EVENT_LIMIT_HIT, i] = 1.0 if hit else 0.0
