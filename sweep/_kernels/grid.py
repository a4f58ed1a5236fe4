"""The sweep kernel: many cases in parallel, keeping only per-case and per-cycle summaries.

Each case runs the same driver as ``simulate`` with no samples stored (the exact stepper
then goes from event to event), stops at the cycle limit, and is summarised by the same
metric kernels.  Cases are independent, so the result of a case does not depend on the
number of threads or on how cases are cut into chunks.
"""

import numpy as np
from numba import njit, prange

from .drive import run_exact, run_rk4
from .events import RK4, event_bound
from .metrics import cycle_metrics, spring_metrics

#: Columns of the case table, in order.
CASE_COLUMNS = ("m", "k1", "k2", "l", "c", "ffmax", "f0", "omega", "x0", "v0")
#: Number of per-cycle outputs (``sweep.metrics.PER_CYCLE``).
N_PER_CYCLE = 8


@njit(cache=True, parallel=True)
def run_cases(cases, t_end, dt, n_regular, n_out, method, max_cycles, per_cycle, n_cycles,
              rest_time, rest_position, status, event_limit_hit):
    """Run every row of ``cases`` (columns ``CASE_COLUMNS``) and fill the summaries.

    per_cycle has shape (N_PER_CYCLE, n_cases, max_cycles); the others one value per
    case.  Cycles are counted up to ``max_cycles`` complete ones.
    """
    empty = np.empty(0)
    for i in prange(cases.shape[0]):
        m, k1, k2, l, c, ffmax = (cases[i, 0], cases[i, 1], cases[i, 2], cases[i, 3],
                                  cases[i, 4], cases[i, 5])
        f0, omega, x0, v0 = cases[i, 6], cases[i, 7], cases[i, 8], cases[i, 9]
        bound = event_bound(m, k1, k2, t_end, omega)
        if method == RK4:
            out = run_rk4(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, t_end, dt, n_regular,
                          n_out, empty, empty, empty, bound, max_cycles)
        else:
            out = run_exact(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, t_end, dt,
                            n_regular, empty, empty, empty, bound, max_cycles)
        log, n_ev, st, r_t, r_x, hit = out
        ev_t, ev_kind, ev_x, ev_v, ev_dir = log[0], log[1], log[2], log[3], log[4]
        n_cycles[i] = cycle_metrics(ev_t, ev_kind, ev_x, ev_dir, n_ev, per_cycle[0, i],
                                    per_cycle[1, i], per_cycle[2, i], per_cycle[3, i])
        spring_metrics(ev_kind, ev_x, ev_v, ev_dir, n_ev, l, per_cycle[4, i],
                       per_cycle[5, i], per_cycle[6, i], per_cycle[7, i])
        rest_time[i] = r_t
        rest_position[i] = r_x
        status[i] = st
        event_limit_hit[i] = hit
