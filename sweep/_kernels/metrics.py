"""Cycle metrics from located events (GUIDE section 3), on plain arrays.

The turning points are the events START_TURN, TURN and STICK; a turning point is a
maximum when the motion arrived moving up (``events.event_direction`` > 0).  Cycle i
runs from maximum i to maximum i + 1: period[i] is their time difference, x_max[i] the
maximum, x_min[i] the first minimum after it, amplitude[i] = (x_max[i] - x_min[i]) / 2.
"""

import math

from numba import njit

from .events import CROSS_0_DOWN, CROSS_0_UP, CROSS_L_UP, is_turning_point


@njit(cache=True)
def count_maxima(ev_kind, ev_dir, n_events):
    """Number of maxima among the first ``n_events`` events."""
    n = 0
    for i in range(n_events):
        if is_turning_point(ev_kind[i]) and ev_dir[i] > 0:
            n += 1
    return n


@njit(cache=True)
def cycle_metrics(ev_t, ev_kind, ev_x, ev_dir, n_events, period, amplitude, x_max, x_min):
    """Fill per-cycle period [s], amplitude [m], x_max [m] and x_min [m].

    The output arrays have one entry per maximum (at most their length is used) and
    are NaN where a quantity does not exist: the period of the last maximum, the
    amplitude of a maximum with no minimum after it.  Returns the number of complete
    cycles (maxima with a following maximum).
    """
    n_slots = period.shape[0]
    for i in range(n_slots):
        period[i] = math.nan
        amplitude[i] = math.nan
        x_max[i] = math.nan
        x_min[i] = math.nan
    n_max = 0
    t_last = 0.0
    wants_min = False
    for i in range(n_events):
        if not is_turning_point(ev_kind[i]):
            continue
        if ev_dir[i] > 0:
            if n_max > 0 and n_max - 1 < n_slots:
                period[n_max - 1] = ev_t[i] - t_last
            if n_max < n_slots:
                x_max[n_max] = ev_x[i]
            n_max += 1
            t_last = ev_t[i]
            wants_min = True
        elif wants_min:
            if n_max - 1 < n_slots:
                x_min[n_max - 1] = ev_x[i]
                amplitude[n_max - 1] = 0.5 * (x_max[n_max - 1] - ev_x[i])
            wants_min = False
    return max(n_max - 1, 0)


@njit(cache=True)
def spring_metrics(ev_kind, ev_x, ev_v, ev_dir, n_events, l, penetration_1, penetration_2,
                   impact_speed_1, impact_speed_2):
    """Fill, per cycle, the largest penetration [m] into each spring and the speed [m/s]
    at the first entry into it (the impact speed that wears a bearing).

    Cycle i spans maximum i up to maximum i + 1 (or the end of the run).  Penetrations
    are largest at turning points: x - l into spring 1, -x into spring 2.  An entry into
    spring 1 is a crossing of x = l upwards (x = 0 when l = 0), into spring 2 a crossing
    of x = 0 downwards.  NaN where a cycle has no such turning point or entry.
    """
    n_slots = penetration_1.shape[0]
    for i in range(n_slots):
        penetration_1[i] = math.nan
        penetration_2[i] = math.nan
        impact_speed_1[i] = math.nan
        impact_speed_2[i] = math.nan
    cycle = -1
    for i in range(n_events):
        kind = ev_kind[i]
        turning = is_turning_point(kind)
        if turning and ev_dir[i] > 0:
            cycle += 1
        if cycle < 0 or cycle >= n_slots:
            continue
        if turning:
            if ev_x[i] > l and not ev_x[i] - l <= penetration_1[cycle]:
                penetration_1[cycle] = ev_x[i] - l
            elif ev_x[i] < 0.0 and not -ev_x[i] <= penetration_2[cycle]:
                penetration_2[cycle] = -ev_x[i]
        elif kind == CROSS_L_UP or (kind == CROSS_0_UP and l == 0.0):
            if math.isnan(impact_speed_1[cycle]):
                impact_speed_1[cycle] = abs(ev_v[i])
        elif kind == CROSS_0_DOWN:
            if math.isnan(impact_speed_2[cycle]):
                impact_speed_2[cycle] = abs(ev_v[i])
