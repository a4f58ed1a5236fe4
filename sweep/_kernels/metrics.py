"""Cycle metrics from the event log (``docs/numerical-methods.md``, "Cycle metrics"), on plain
arrays.

The turning points are the events START_TURN, TURN and STICK; a turning point is a
maximum when the motion arrived moving up (``events.event_direction`` > 0).  Cycle i
runs from maximum i to maximum i + 1: period[i] is their time difference, x_max[i] the
maximum, x_min[i] the first minimum after it, amplitude[i] = (x_max[i] - x_min[i]) / 2.
``cycle_outputs`` reads the driver's event log (rows ``drive.LOG_*``) once and fills
the rows of an output block in the order of ``sweep._names.PER_CYCLE``.
"""

import math

from numba import njit

from .._names import PER_CYCLE
from .drive import LOG_DIR, LOG_KIND, LOG_T, LOG_V, LOG_X
from .events import CROSS_0_DOWN, CROSS_0_UP, CROSS_L_UP, is_turning_point

# Rows of the output block: positions in ``sweep._names.PER_CYCLE``.
(PERIOD, AMPLITUDE, X_MAX, X_MIN, PENETRATION_1, PENETRATION_2, IMPACT_SPEED_1,
 IMPACT_SPEED_2) = (tuple(PER_CYCLE).index(name) for name in (
     "period", "amplitude", "x_max", "x_min", "penetration_1", "penetration_2",
     "impact_speed_1", "impact_speed_2"))


@njit(cache=True)
def count_maxima(log, n_events):
    """Number of maxima among the first ``n_events`` events of the log."""
    n = 0
    for i in range(n_events):
        if is_turning_point(int(log[LOG_KIND, i])) and log[LOG_DIR, i] > 0:
            n += 1
    return n


@njit(cache=True)
def cycle_outputs(log, n_events, l, out):
    """Fill the per-cycle outputs of a run (rows of ``out``, shape (8, slots), in
    ``PER_CYCLE`` order) from its event log, in one pass; returns (complete cycles,
    slots used).

    One slot per maximum, at most ``slots``; cycle i spans maximum i up to maximum i + 1
    (or the end of the run).  period [s] and x_max, x_min, amplitude [m] as in the
    module docstring; per spring the largest penetration [m] (at turning points: x - l
    into spring 1, -x into spring 2) and the speed [m/s] at the first entry in the cycle
    (a crossing of x = l upwards, of x = 0 when l = 0, into spring 1; of x = 0 downwards
    into spring 2): the impact speed that wears a bearing.  NaN where a quantity does
    not exist.  Slots past the used ones are not touched.
    """
    n_slots = out.shape[1]
    n_max = 0
    t_last = 0.0
    wants_min = False
    for i in range(n_events):
        kind = int(log[LOG_KIND, i])
        x = log[LOG_X, i]
        cycle = n_max - 1
        if is_turning_point(kind):
            if log[LOG_DIR, i] > 0:  # a maximum opens the next cycle
                if 0 <= cycle < n_slots:
                    out[PERIOD, cycle] = log[LOG_T, i] - t_last
                cycle = n_max
                n_max += 1
                t_last = log[LOG_T, i]
                wants_min = True
                if cycle < n_slots:
                    out[:, cycle] = math.nan
                    out[X_MAX, cycle] = x
            elif wants_min:
                wants_min = False
                if 0 <= cycle < n_slots:
                    out[X_MIN, cycle] = x
                    out[AMPLITUDE, cycle] = 0.5 * (out[X_MAX, cycle] - x)
            if 0 <= cycle < n_slots:
                if x > l and not x - l <= out[PENETRATION_1, cycle]:
                    out[PENETRATION_1, cycle] = x - l
                elif x < 0.0 and not -x <= out[PENETRATION_2, cycle]:
                    out[PENETRATION_2, cycle] = -x
        elif 0 <= cycle < n_slots:
            if kind == CROSS_L_UP or (kind == CROSS_0_UP and l == 0.0):
                if math.isnan(out[IMPACT_SPEED_1, cycle]):
                    out[IMPACT_SPEED_1, cycle] = abs(log[LOG_V, i])
            elif kind == CROSS_0_DOWN:
                if math.isnan(out[IMPACT_SPEED_2, cycle]):
                    out[IMPACT_SPEED_2, cycle] = abs(log[LOG_V, i])
    return max(n_max - 1, 0), min(n_max, n_slots)
