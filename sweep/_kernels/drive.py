"""The two drivers: ``run_exact`` (closed forms, event to event) and ``run_rk4``.

Both take plain floats and preallocated output arrays, record the located events in a
growing log, and share ``events.locate`` / ``events.settle`` / ``events.release`` for
everything about events, sticking and the release from a stick under forcing
f0 cos(omega t) (f0 = 0: free vibration, where a stick is final).  Output samples are at t_k = k dt for k < n_regular, plus t_end as a last
sample when dt does not divide t_end.  Time is accumulated with a compensated sum, so
thousands of event times do not drift (NUMERICS.md).
"""

import math

import numpy as np
from numba import njit

from ..model import active_spring, region_of
from .events import (
    CREEP, CREEPING, CYCLE_LIMIT, END, ESCAPE, ESCAPED, EXACT, MOVING, NO_EVENT, RELEASE, RK4,
    START_TURN, STUCK, event_direction, is_turning_point, locate, release, settle, start,
)
from .regions import UNFORCED, acceleration, closed_form, make_region, step_map

#: Samples advanced by the step map between two evaluations of the closed form.
_REANCHOR = 256
#: A velocity below this is flushed to zero for the arithmetic of later samples: a
#: viscous creep decays into subnormal numbers, which are tens of times slower.
_TINY = 1e-300


@njit(cache=True)
def _two_sum(hi, lo, a):
    """(hi, lo) + a as a new compensated pair."""
    s = hi + a
    bp = s - hi
    err = (hi - (s - bp)) + (a - bp)
    lo = lo + err
    new_hi = s + lo
    return new_hi, lo - (new_hi - s)


#: Rows of the event log: time [s], kind code, x [m], v [m/s], direction.
LOG_T, LOG_KIND, LOG_X, LOG_V, LOG_DIR = range(5)


@njit(cache=True)
def new_log(capacity):
    """Empty event log: one (5, capacity) array, rows ``LOG_*``.  One array rather than
    five: every call that passes the log costs reference counting per array."""
    return np.empty((5, max(capacity, 4)))


@njit(cache=True)
def _push(log, n, t, kind, x, v, direction):
    """Append one event, doubling the log when full; returns the log."""
    if n == log.shape[1]:
        grown = new_log(2 * n)
        grown[:, :n] = log
        log = grown
    log[LOG_T, n] = t
    log[LOG_KIND, n] = kind
    log[LOG_X, n] = x
    log[LOG_V, n] = v
    log[LOG_DIR, n] = direction
    return log


@njit(cache=True)
def _sample_time(k, n_regular, dt, t_end):
    return k * dt if k < n_regular else t_end


@njit(cache=True)
def _fill_stuck(x, k, t_stop, n_regular, dt, t_end, xs, vs, acc):
    """Write the samples with t_k < t_stop of a stick at x; returns the next index."""
    while k < xs.shape[0] and _sample_time(k, n_regular, dt, t_end) < t_stop:
        xs[k] = x
        vs[k] = 0.0
        acc[k] = 0.0
        k += 1
    return k


@njit(cache=True)
def _fill_segment(r, x0, v0, t0_hi, t0_lo, t_stop, k, n_regular, dt, t_end, xs, vs, acc):
    """Write the samples with t_k < t_stop of the segment entered at (x0, v0), t0.

    Each run of samples starts from the closed form at its own time and continues by
    the exact step map for at most ``_REANCHOR`` samples, so the recursion's rounding
    never accumulates past that (with forcing every sample is the closed form).
    Returns the next sample index.
    """
    n_out = xs.shape[0]
    if k >= n_out or not _sample_time(k, n_regular, dt, t_end) < t_stop:
        return k
    forced = r.forced != UNFORCED
    shift, d11, d12, d21, d22, b1, b2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if not forced:  # with forcing every sample is the closed form
        shift, d11, d12, d21, d22, b1, b2 = step_map(r, dt)
    while k < n_out:
        t_k = _sample_time(k, n_regular, dt, t_end)
        if not t_k < t_stop:
            break
        tau = (t_k - t0_hi) - t0_lo
        x, v = closed_form(r, x0, v0, tau)
        xs[k] = x
        vs[k] = v
        acc[k] = acceleration(r, x, v, tau)
        k += 1
        if forced:
            continue
        u = x - shift
        stop = min(n_regular, k + _REANCHOR)
        while k < stop and k * dt < t_stop:
            u, v = u + (d11 * u + d12 * v + b1), v + (d21 * u + d22 * v + b2)
            if abs(v) < _TINY:
                v = 0.0
            x = u + shift
            xs[k] = x
            vs[k] = v
            acc[k] = acceleration(r, x, v, 0.0)
            k += 1
    return k


@njit(cache=True)
def _phase(omega, t_hi, t_lo):
    """omega t [rad] reduced to [0, 2 pi) before the low part is added (omega = 0: 0, so
    that free vibration pays nothing for it)."""
    if omega == 0.0:
        return 0.0
    return (omega * t_hi) % (2.0 * math.pi) + omega * t_lo


@njit(cache=True)
def _region(x, s, m, k1, k2, l, c, ffmax, f0, omega, phase):
    region = region_of(x, s, l)
    k, xo = active_spring(region, k1, k2, l)
    return region, make_region(k, xo, s, m, c, ffmax, f0, omega, phase)


@njit(cache=True)
def _begin(x0, v0, f0, k1, k2, l, ffmax):
    """A new event log holding the start: (log, n_events, n_maxima, s, stuck)."""
    kind, s, stuck = start(x0, v0, f0, k1, k2, l, ffmax)
    log = _push(new_log(64), 0, 0.0, kind, x0, v0, event_direction(kind, s, s))
    return log, 1, (1 if (kind == START_TURN and s < 0.0) else 0), s, stuck


@njit(cache=True)
def _record(log, n_ev, n_max, kind, t, x, v, s, f_ext, k1, k2, l, ffmax):
    """Apply and log an event found by ``locate`` (f_ext [N]: the forcing then):
    (log, n_events, n_maxima, v, s, stuck) after it."""
    kind, v, s_new, stuck = settle(kind, x, v, s, f_ext, k1, k2, l, ffmax)
    log = _push(log, n_ev, t, kind, x, v, s)
    if is_turning_point(kind) and s > 0.0:
        n_max += 1
    return log, n_ev + 1, n_max, v, s_new, stuck


# How a stick phase ends (``_stick``).
_RELEASED = 0  # before t_end: the run goes on
_FOR_GOOD = 1  # never: no forcing, or |Fs| + f0 <= ffmax
_PAST_END = 2  # after t_end
_AT_LIMIT = 3  # before t_end, but the event bound is reached


@njit(cache=True)
def _stick(x, t_hi, t_lo, k, log, n_ev, k1, k2, l, ffmax, f0, omega, n_regular, dt, t_end,
           xs, vs, acc, at_limit):
    """A stick at x begun at t (compensated pair): writes its samples from index k and,
    when it ends before t_end, logs the release.  Returns (next index, outcome, t_hi,
    t_lo, s, log, n_events): on release the release time and the direction the mass
    slides off in, otherwise t unchanged and s = 0."""
    t_rel, t_rel_lo, direction, outcome = math.inf, 0.0, 0.0, _FOR_GOOD
    if f0 > 0.0:
        wait, direction = release(x, _phase(omega, t_hi, t_lo), k1, k2, l, ffmax, f0)
        if wait < math.inf:
            t_rel, t_rel_lo = _two_sum(t_hi, t_lo, wait / omega)
            outcome = _PAST_END if t_rel > t_end else (_AT_LIMIT if at_limit else _RELEASED)
    k = _fill_stuck(x, k, t_rel, n_regular, dt, t_end, xs, vs, acc)
    if outcome != _RELEASED:
        return k, outcome, t_hi, t_lo, 0.0, log, n_ev
    log = _push(log, n_ev, t_rel, RELEASE, x, 0.0, direction)
    return k, outcome, t_rel, t_rel_lo, direction, log, n_ev + 1


@njit(cache=True)
def run_exact(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, t_end, dt, n_regular, xs, vs, acc,
              max_events, max_maxima):
    """Closed-form run from (x0, v0) to t_end [s], event to event, under the forcing
    f0 cos(omega t) [N, rad/s] (f0 = 0: free vibration).

    Samples are written into xs, vs, acc (length 0: events only).  The run stops early
    when ``max_events`` events are logged or ``max_maxima`` maxima are passed.
    Returns (log, n_events, status, rest_time, rest_position, event_limit_hit).
    """
    forced = f0 > 0.0
    w = omega if forced else 0.0
    log, n_ev, n_max, s, stuck = _begin(x0, v0, f0, k1, k2, l, ffmax)
    x, v = x0, v0
    t_hi, t_lo = 0.0, 0.0
    k = 0
    status, rest_t, rest_x, limit_hit = MOVING, math.nan, math.nan, False
    while True:
        if stuck:
            k, outcome, t_hi, t_lo, s, log, n_ev = _stick(
                x, t_hi, t_lo, k, log, n_ev, k1, k2, l, ffmax, f0, omega, n_regular, dt,
                t_end, xs, vs, acc, n_ev >= max_events)
            if outcome == _FOR_GOOD:
                status, rest_t, rest_x = STUCK, t_hi + t_lo, x
                break
            if outcome != _RELEASED:
                limit_hit = outcome == _AT_LIMIT
                log = _push(log, n_ev, t_end, END, x, 0.0, 0.0)
                n_ev += 1
                break
            stuck = False
        horizon = (t_end - t_hi) - t_lo if forced else math.inf
        region, r = _region(x, s, m, k1, k2, l, c, ffmax, f0, omega,
                            _phase(w, t_hi, t_lo))
        tau, kind, x_e, v_e = locate(EXACT, r, region, l, x, v, horizon)
        te_hi, te_lo = _two_sum(t_hi, t_lo, tau)
        if (kind == NO_EVENT or tau == math.inf or te_hi > t_end
                or n_ev >= max_events):
            _fill_segment(r, x, v, t_hi, t_lo, math.inf, k, n_regular, dt, t_end, xs,
                          vs, acc)
            if tau == math.inf:
                status = CREEPING if kind == CREEP else ESCAPED
                rest_x = x_e if kind == CREEP else math.nan
            limit_hit = n_ev >= max_events and te_hi <= t_end and kind != NO_EVENT
            x_end, v_end = closed_form(r, x, v, (t_end - t_hi) - t_lo)
            log = _push(log, n_ev, t_end, END, x_end, v_end, s)
            n_ev += 1
            break
        k = _fill_segment(r, x, v, t_hi, t_lo, te_hi, k, n_regular, dt, t_end, xs, vs,
                          acc)
        f_ext = f0 * math.cos(_phase(omega, te_hi, te_lo)) if forced else 0.0
        log, n_ev, n_max, v, s, stuck = _record(log, n_ev, n_max, kind, te_hi, x_e, v_e,
                                                s, f_ext, k1, k2, l, ffmax)
        x = x_e
        t_hi, t_lo = te_hi, te_lo
        if n_max > max_maxima:
            status = CYCLE_LIMIT
            break
    return log, n_ev, status, rest_t, rest_x, limit_hit


@njit(cache=True)
def run_rk4(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, t_end, dt, n_regular, n_out, xs, vs,
            acc, max_events, max_maxima):
    """Classical RK4 with located events on the output grid; as ``run_exact``.

    Every step ends on the next output time (n_out of them) or on an event, whichever
    is first; an event is located on the RK4 polynomial of its step and the step
    restarts from it.
    """
    forced = f0 > 0.0
    w = omega if forced else 0.0
    store = xs.shape[0] > 0
    log, n_ev, n_max, s, stuck = _begin(x0, v0, f0, k1, k2, l, ffmax)
    x, v = x0, v0
    t_hi, t_lo = 0.0, 0.0
    region, r = _region(x, s, m, k1, k2, l, c, ffmax, f0, omega, 0.0)
    if store:
        xs[0] = x0
        vs[0] = v0
        acc[0] = 0.0 if stuck else acceleration(r, x0, v0, 0.0)
    k = 1
    status, rest_t, rest_x, limit_hit = MOVING, math.nan, math.nan, False
    while k < n_out:
        if stuck:
            k, outcome, t_hi, t_lo, s, log, n_ev = _stick(
                x, t_hi, t_lo, k, log, n_ev, k1, k2, l, ffmax, f0, omega, n_regular, dt,
                t_end, xs, vs, acc, n_ev >= max_events)
            if outcome == _FOR_GOOD:
                status, rest_t, rest_x = STUCK, t_hi + t_lo, x
                break
            if outcome != _RELEASED:
                limit_hit = outcome == _AT_LIMIT
                v = 0.0
                break
            stuck = False
            while k < n_out and _sample_time(k, n_regular, dt, t_end) < t_hi:
                k += 1  # samples during the stick (events only: nothing to write)
            region, r = _region(x, s, m, k1, k2, l, c, ffmax, f0, omega,
                                _phase(w, t_hi, t_lo))
            if k >= n_out:
                break
        elif forced:
            region, r = _region(x, s, m, k1, k2, l, c, ffmax, f0, omega,
                                _phase(w, t_hi, t_lo))
        t_k = _sample_time(k, n_regular, dt, t_end)
        tau, kind, x_e, v_e = locate(RK4, r, region, l, x, v, (t_k - t_hi) - t_lo)
        if kind == NO_EVENT:
            x, v = x_e, (v_e if abs(v_e) >= _TINY else 0.0)
            t_hi, t_lo = t_k, 0.0
            if store:
                xs[k] = x
                vs[k] = v
                acc[k] = acceleration(r, x, v, tau)
            k += 1
            continue
        if n_ev >= max_events:
            limit_hit = True
            break
        t_hi, t_lo = _two_sum(t_hi, t_lo, tau)
        f_ext = f0 * math.cos(_phase(omega, t_hi, t_lo)) if forced else 0.0
        log, n_ev, n_max, v, s, stuck = _record(log, n_ev, n_max, kind, t_hi, x_e, v_e,
                                                s, f_ext, k1, k2, l, ffmax)
        x = x_e
        # the region changes only at events: recomputed here, not at every step
        region, r = _region(x, s, m, k1, k2, l, c, ffmax, f0, omega,
                            _phase(w, t_hi, t_lo))
        if n_max > max_maxima:
            status = CYCLE_LIMIT
            break
    if stuck and status != STUCK and not forced:  # stuck from the start, t_end = 0
        status, rest_t, rest_x = STUCK, 0.0, x0
    if status == MOVING and not limit_hit:
        if not forced:
            # What the model says of the last region: a coast that never ends?
            _, final, limit, _ = locate(EXACT, r, region, l, x, v, math.inf)
            if final == CREEP:
                status, rest_x = CREEPING, limit
            elif final == ESCAPE:
                status = ESCAPED
        log = _push(log, n_ev, t_end, END, x, v, s)
        n_ev += 1
    return log, n_ev, status, rest_t, rest_x, limit_hit
