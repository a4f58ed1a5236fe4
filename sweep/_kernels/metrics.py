"""Cycle metrics from the event log (``docs/numerics.md``, "Cycle metrics"), on plain
arrays.

The turning points are the events START_TURN, TURN and STICK; a turning point is a
maximum when the motion arrived moving up (``events.event_direction`` > 0).  Cycle i
runs from maximum i to maximum i + 1: period[i] is their time difference, x_max[i] the
maximum, x_min[i] the first minimum after it, amplitude[i] = (x_max[i] - x_min[i]) / 2.
Both kernels read the driver's event log (rows ``drive.LOG_*``) and fill rows of an
output block in the order of ``sweep._names.PER_CYCLE``.
"""

import math

from numba import njit

from .drive import LOG_DIR, LOG_KIND, LOG_T, LOG_V, LOG_X
from .events import CROSS_0_DOWN, CROSS_0_UP, CROSS_L_UP, is_turning_point

# Rows of the cycle-shape block (``cycle_metrics``) and the per-spring block
# (``spring_metrics``), in ``PER_CYCLE`` order.
PERIOD, AMPLITUDE, X_MAX, X_MIN = range(4)
PENETRATION_1, PENETRATION_2, IMPACT_SPEED_1, IMPACT_SPEED_2 = range(4)


@njit(cache=True)
def count_maxima(log, n_events):
    """Number of maxima among the first ``n_events`` events of the log."""
    n = 0
    for i in range(n_events):
        if is_turning_point(int(log[LOG_KIND, i])) and log[LOG_DIR, i] > 0:
            n += 1
    return n


@njit(cache=True)
def cycle_metrics(log, n_events, out):
    """Fill per-cycle period [s], amplitude [m], x_max [m] and x_min [m] (rows of
    ``out``, shape (4, slots)).

    One slot per maximum (at most ``slots`` are used), NaN where a quantity does not
    exist: the period of the last maximum, the amplitude of a maximum with no minimum
    after it.  Returns the number of complete cycles (maxima with a following maximum).
    """
    out[:] = math.nan
    n_slots = out.shape[1]
    n_max = 0
    t_last = 0.0
    wants_min = False
    for i in range(n_events):
        if not is_turning_point(int(log[LOG_KIND, i])):
            continue
        t, x = log[LOG_T, i], log[LOG_X, i]
        if log[LOG_DIR, i] > 0:
            if n_max > 0 and n_max - 1 < n_slots:
                out[PERIOD, n_max - 1] = t - t_last
            if n_max < n_slots:
                out[X_MAX, n_max] = x
            n_max += 1
            t_last = t
            wants_min = True
        elif wants_min:
            if n_max - 1 < n_slots:
                out[X_MIN, n_max - 1] = x
                out[AMPLITUDE, n_max - 1] = 0.5 * (out[X_MAX, n_max - 1] - x)
            wants_min = False
    return max(n_max - 1, 0)


@njit(cache=True)
def spring_metrics(log, n_events, l, out):
    """Fill, per cycle, the largest penetration [m] into each spring and the speed [m/s]
    at the first entry into it (rows of ``out``, shape (4, slots)): the impact speed
    that wears a bearing.

    Cycle i spans maximum i up to maximum i + 1 (or the end of the run).  Penetrations
    are largest at turning points: x - l into spring 1, -x into spring 2.  An entry into
    spring 1 is a crossing of x = l upwards (x = 0 when l = 0), into spring 2 a crossing
    of x = 0 downwards.  NaN where a cycle has no such turning point or entry.
    """
    out[:] = math.nan
    n_slots = out.shape[1]
    cycle = -1
    for i in range(n_events):
        kind = int(log[LOG_KIND, i])
        x = log[LOG_X, i]
        turning = is_turning_point(kind)
        if turning and log[LOG_DIR, i] > 0:
            cycle += 1
        if cycle < 0 or cycle >= n_slots:
            continue
        if turning:
            if x > l and not x - l <= out[PENETRATION_1, cycle]:
                out[PENETRATION_1, cycle] = x - l
            elif x < 0.0 and not -x <= out[PENETRATION_2, cycle]:
                out[PENETRATION_2, cycle] = -x
        elif kind == CROSS_L_UP or (kind == CROSS_0_UP and l == 0.0):
            if math.isnan(out[IMPACT_SPEED_1, cycle]):
                out[IMPACT_SPEED_1, cycle] = abs(log[LOG_V, i])
        elif kind == CROSS_0_DOWN:
            if math.isnan(out[IMPACT_SPEED_2, cycle]):
                out[IMPACT_SPEED_2, cycle] = abs(log[LOG_V, i])
