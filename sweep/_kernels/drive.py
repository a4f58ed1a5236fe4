"""The driver: one run from (x0, v0) to t_end, for either stepper.

``integrate(method, forcing, model, initial, grid, samples, limits, force)`` holds
everything about a run once: the start, the stick phase and its release under the
forcing (harmonic, f0 cos(omega t), or a sampled force, linear between its samples:
``sampled``), the transitions at events (``events.settle``), the event log, the event
bound, the end of the run and its status.  A stepper (``events.EXACT`` or
``events.RK4``) supplies only its small parts, in the spirit of scipy's ``OdeSolver``:

- how far one call of ``events.locate`` looks ahead (``_horizon``): the exact stepper
  from event to event (under forcing to t_end, where velocity zeros are bracketed, or
  to the next sample of a sampled force, where the ramp changes), rk4 to the next
  output sample;
- how it carries the state across a region (``events.propagate``) and finds the
  velocity zero (``events.locate``);
- how the output samples are produced: the exact stepper writes those between two
  events from the closed form (``_fill_segment``), rk4 writes the state at the end of
  each of its steps.

Output samples are at t_k = k dt for k < n_regular, plus t_end as a last sample when
dt does not divide t_end (``record.TimeGrid``).  Time is accumulated with a
compensated sum, so thousands of event times do not drift (``docs/numerical-methods.md``).
"""

import cmath
import math

import numpy as np
from numba import literally, njit

from . import sampled
from ..model import active_spring, region_of
from .events import (
    CREEP, CREEPING, CYCLE_LIMIT, END, ESCAPE, ESCAPED, EXACT, MOVING, NO_EVENT, RELEASE, RK4,
    START_TURN, STUCK, event_direction, is_turning_point, locate, propagate, release,
    settle, start,
)
from .record import FORCED_VIBRATION, FREE_VIBRATION, RunResult, is_free, sample_time
from .regions import (
    RAMP, UNFORCED, acceleration, acceleration_under, closed_form, decay, forced_part,
    make_region, step_map, unforced,
)

#: The force ramp of a region without a sampled force.
NO_RAMP = (0.0, 0.0)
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
def _next_index(t_stop, k, grid):
    """The first sample index >= k whose time is not before t_stop (n_out at most)."""
    n_out = grid.n_out
    if not t_stop <= grid.t_end:  # beyond the end, or inf
        return n_out
    j = max(k, min(int(t_stop / grid.dt), n_out))
    while j > k and not sample_time(j - 1, grid) < t_stop:
        j -= 1
    while j < n_out and sample_time(j, grid) < t_stop:
        j += 1
    return j


@njit(cache=True)
def _fill_stuck(x, k, t_stop, grid, samples):
    """The samples with t_k < t_stop of a stick at x (written when stored); returns the
    next sample index."""
    j = _next_index(t_stop, k, grid)
    xs, vs, acc = samples
    if xs.shape[0] > 0:
        xs[k:j] = x
        vs[k:j] = 0.0
        acc[k:j] = 0.0
    return j


@njit(cache=True)
def _fill_nan(k, samples):
    """NaN in the samples from index k: a run stopped before t_end has none there."""
    xs, vs, acc = samples
    xs[k:] = math.nan
    vs[k:] = math.nan
    acc[k:] = math.nan


@njit(cache=True)
def _fill_segment(r, x0, v0, t0, t_stop, k, grid, samples):
    """Write the samples with t_k < t_stop of the segment entered at (x0, v0) at time
    t0 (a compensated pair), for the exact stepper.

    Each run of samples starts from the closed form at its own time and continues by
    the exact step map for at most ``_REANCHOR`` samples, so the recursion's rounding
    never accumulates past that.  Under f0 cos(omega t) the step adds the forcing's
    share of one step (``regions.forced_part``), turned by omega dt from step to step;
    under a force ramp every sample is the closed form (a sampled force's segment holds
    few samples).  Returns the next sample index.
    """
    xs, vs, acc = samples
    n_out = xs.shape[0]
    t0_hi, t0_lo = t0
    if k >= n_out or not sample_time(k, grid) < t_stop:
        return k
    forced = not unforced(r) and r.forced != UNFORCED
    ramp = forced and r.forced == RAMP
    dt, n_regular = grid.dt, grid.n_regular
    shift, d11, d12, d21, d22, b1, b2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if not ramp:
        shift, d11, d12, d21, d22, b1, b2 = step_map(r, dt)
    # under f0 cos(omega t): the forcing's share of one step, its turn per step and the
    # forcing over the mass, each as a complex amplitude of e^{i omega tau}
    share_x, share_v, turn, drive = 0j, 0j, 1.0 + 0j, 0j
    if forced and not ramp:
        share_x, share_v = forced_part(r, dt, decay(r, dt))
        turn = cmath.exp(1j * r.omega * dt)
        drive = r.f0_per_m * cmath.exp(1j * r.phase)
    while k < n_out:
        t_k = sample_time(k, grid)
        if not t_k < t_stop:
            break
        tau = (t_k - t0_hi) - t0_lo
        # a sample at the entry (every sample of a force sampled with the output) is
        # the entry state itself
        x, v = (x0, v0) if tau == 0.0 else closed_form(r, x0, v0, tau)
        xs[k] = x
        vs[k] = v
        acc[k] = acceleration(r, x, v, tau)
        k += 1
        if ramp:
            continue
        u = x - shift
        z = cmath.exp(1j * r.omega * tau) if forced else 1.0 + 0j
        stop = min(n_regular, k + _REANCHOR)
        while k < stop and k * dt < t_stop:
            f_x, f_v, f_a = 0.0, 0.0, 0.0
            if forced:
                f_x, f_v = (z * share_x).real, (z * share_v).real
                z *= turn
                f_a = (drive * z).real
            # the forcing's share joins the constant term, off the recursion's chain of
            # dependent operations (free vibration: + 0, and no slower)
            u, v = u + (d11 * u + d12 * v + (b1 + f_x)), v + (d21 * u + d22 * v + (b2 + f_v))
            if abs(v) < _TINY:
                v = 0.0
            x = u + shift
            xs[k] = x
            vs[k] = v
            acc[k] = acceleration_under(r, x, v, f_a)
            k += 1
    return k


@njit(cache=True)
def _phase(forcing, model, t):
    """omega t [rad] at the compensated time t, reduced to [0, 2 pi) before the low part
    is added (0 without forcing, so that free vibration pays nothing for it)."""
    if forcing == FREE_VIBRATION or model.f0 == 0.0:
        return 0.0
    return (model.omega * t[0]) % (2.0 * math.pi) + model.omega * t[1]


@njit(cache=True)
def _region(forcing, model, x, s, t, ramp):
    """The region at x moving in direction s at time t under the force ramp ``ramp``
    ((0, 0): none), and its constants."""
    region = region_of(x, s, model.l)
    k, xo = active_spring(region, model.k1, model.k2, model.l)
    return region, make_region(forcing, model, k, xo, s, _phase(forcing, model, t), ramp)


@njit(cache=True)
def _horizon(method, model, t, k, grid, t_limit):
    """How far [s] from time t one call of ``locate`` looks ahead: to the next output
    sample for rk4; for the exact stepper to the next event (to t_limit under forcing:
    t_end, or the next sample of a sampled force; velocity zeros are bracketed on
    sub-intervals up to it)."""
    if method == RK4:
        return (sample_time(k, grid) - t[0]) - t[1]
    if t_limit < math.inf:
        return (t_limit - t[0]) - t[1]
    return math.inf


@njit(cache=True)
def _external(model, force, seg, t):
    """The external force [N] at time t (a compensated pair) in a forced run."""
    if force.shape[1] > 0:
        return sampled.value(force, seg, t[0] + t[1])
    if model.f0 > 0.0:
        return model.f0 * math.cos(_phase(FORCED_VIBRATION, model, t))
    return 0.0


@njit(cache=True)
def _segment_end(grid, force, seg, forced, has_samples):
    """The time [s] where the forcing ahead changes its form: the next sample of a
    sampled force (segment ``seg``), t_end under harmonic forcing, never (inf) without
    forcing."""
    if has_samples:
        return min(grid.t_end, force[0, seg + 1])
    return grid.t_end if forced else math.inf


# How a stick phase ends (``_stick_phase``).
_RELEASED = 0  # before t_end: the run goes on
_FOR_GOOD = 1  # never: no forcing, or |Fs| + f0 <= ffmax
_PAST_END = 2  # after t_end


@njit(cache=True)
def _stick_phase(forcing, model, stick, k, seg, grid, samples, force):
    """A stick at x begun at time t (``stick`` = (x, t), t a compensated pair), to its
    end: its samples from index k written, then (outcome, release time as a compensated
    pair, direction the mass slides off in, next sample index, segment of a sampled
    force at the release)."""
    x, t = stick
    t_rel, direction, outcome = (math.inf, 0.0), 0.0, _FOR_GOOD
    if forcing == FREE_VIBRATION:
        pass  # a stick is for good
    elif force.shape[1] > 0:
        t_when, direction, seg = sampled.release(model, x, force, seg, t[0] + t[1])
        # the samples cover the run: no release before their end is none before t_end
        t_rel, outcome = (t_when, 0.0), (_PAST_END if t_when > grid.t_end else _RELEASED)
    elif model.f0 > 0.0:
        wait, slide = release(model, x, _phase(forcing, model, t))
        if wait < math.inf:
            t_rel, direction = _two_sum(t[0], t[1], wait / model.omega), slide
            outcome = _PAST_END if t_rel[0] > grid.t_end else _RELEASED
    k = _fill_stuck(x, k, t_rel[0], grid, samples)
    return outcome, t_rel, direction, k, seg


@njit(cache=True)
def _at_event(model, kind, state, f_ext, n_max):
    """The transition at an event of ``kind`` reached at ``state`` (x [m], v [m/s],
    sliding direction s) under the external force f_ext [N], with n_max maxima passed
    before it: (kind to log, velocity after, direction after, whether the mass sticks,
    maxima passed after).  No array is passed: this runs at every event."""
    x, v, s = state
    kind, v, s_new, stuck = settle(model, kind, x, v, s, f_ext)
    if is_turning_point(kind) and s > 0.0:
        n_max += 1
    return kind, v, s_new, stuck, n_max


@njit(cache=True)
def _final_status(method, kind, r, region, l, x, v, x_limit):
    """The status of a free run that ends moving, and the limit of a creep ([m]; NaN
    otherwise): whether the region it ends in ever ends (``kind``: the last outcome of
    the exact stepper's ``locate``; rk4 stopped at a sample and asks again)."""
    if method == RK4:
        _, kind, x_limit, _ = locate(EXACT, r, region, l, x, v, math.inf)
    if kind == CREEP:
        return CREEPING, x_limit
    if kind == ESCAPE:
        return ESCAPED, math.nan
    return MOVING, math.nan


@njit(cache=True)
def integrate(method, forcing, model, initial, grid, samples, limits, force):
    """One run of ``model`` (a ``record.Model``) from ``initial`` = (x0 [m], v0 [m/s]) at
    t = 0 to grid.t_end [s] by the stepper ``method`` (``events.EXACT`` or
    ``events.RK4``), under the sampled force ``force`` ((2, n): times [s] covering
    [0, t_end] and force [N], linear between; n = 0: none, the model's harmonic forcing
    if any; the exact stepper only).  ``forcing`` is ``record.FREE_VIBRATION`` for a
    run that ``record.is_free`` calls free, ``FORCED_VIBRATION`` for any run.

    ``samples`` is (xs, vs, acc), each of length grid.n_out, or three empty arrays for
    events only.  ``limits`` is (max_events, max_maxima): the run stops when the event
    log is full (``event_limit_hit``; an ``end`` event at the stop, samples after it
    NaN) or when more than max_maxima maxima are passed (status cycle_limit).
    Returns a ``record.RunResult``.

    The loop holds the decisions; the stick phase (``_stick_phase``), the transition at
    an event (``_at_event``), the exact stepper's samples (``_fill_segment``) and the
    final status (``_final_status``) are parts of their own.
    """
    # compiled once per stepper and forcing code (callers pass constants: ``DRIVERS``):
    # every function they reach is compiled with them as constants, and the branches of
    # the other codes fold away
    literally(method)
    literally(forcing)
    x0, v0 = initial
    max_events, max_maxima = limits
    xs, vs, acc = samples
    store = xs.shape[0] > 0
    has_samples = forcing == FORCED_VIBRATION and force.shape[1] > 0
    forced = forcing == FORCED_VIBRATION and not is_free(model.f0, force.shape[1])
    seg = sampled.segment_of(force, 0.0, 0) if has_samples else 0
    t_limit = _segment_end(grid, force, seg, forced, has_samples)
    kind, s, stuck = start(model, x0, v0,
                           _external(model, force, seg, (0.0, 0.0)) if forced else 0.0)
    log = _push(new_log(64), 0, 0.0, kind, x0, v0, event_direction(kind, s, s))
    n_ev = 1
    n_max = 1 if (kind == START_TURN and s < 0.0) else 0
    x, v = x0, v0
    t = (0.0, 0.0)
    t_stop, x_end, v_end, x_limit = grid.t_end, x0, v0, math.nan
    status, rest_t, rest_x, limit_hit = MOVING, math.nan, math.nan, False
    # the force array is passed on only where there is one: passing an array costs
    # reference counting at every event
    ramp = sampled.ramp(force, seg, 0.0) if has_samples else NO_RAMP
    region, r = _region(forcing, model, x, s, t, ramp)
    k = 0
    if method == RK4 and not stuck:  # rk4 writes the state at the start of each step
        if store:
            xs[0], vs[0], acc[0] = x0, v0, acceleration(r, x0, v0, 0.0)
        k = 1
    rebuild_region = False
    while True:
        if stuck:
            outcome, t_rel, direction, k, seg = _stick_phase(forcing, model, (x, t), k,
                                                             seg, grid, samples, force)
            t_limit = _segment_end(grid, force, seg, forced, has_samples)
            if outcome == _FOR_GOOD:
                status, rest_t, rest_x = STUCK, t[0] + t[1], x
                break
            limit_hit = outcome == _RELEASED and n_ev >= max_events
            if outcome == _PAST_END or limit_hit:
                t_stop = t_rel[0] if limit_hit else grid.t_end
                x_end, v_end, s = x, 0.0, 0.0
                break
            log = _push(log, n_ev, t_rel[0], RELEASE, x, 0.0, direction)
            n_ev += 1
            t, s, stuck, rebuild_region = t_rel, direction, False, True
        if method == RK4 and k >= grid.n_out:
            x_end, v_end = x, v  # the last sample, at t_end
            break
        if rebuild_region or forced:  # a region changes only at events (and its phase in time)
            ramp = sampled.ramp(force, seg, t[0] + t[1]) if has_samples else NO_RAMP
            region, r = _region(forcing, model, x, s, t, ramp)
            rebuild_region = False
        tau, kind, x_e, v_e = locate(method, r, region, model.l, x, v,
                                     _horizon(method, model, t, k, grid, t_limit))
        if kind == NO_EVENT and method == RK4:  # a step of rk4 ends on sample k
            x, v = x_e, (v_e if abs(v_e) >= _TINY else 0.0)
            t = (sample_time(k, grid), 0.0)
            if store:  # inline: a call that takes the arrays would cost at every step
                xs[k], vs[k], acc[k] = x, v, acceleration(r, x, v, tau)
            k += 1
            continue
        t_e = _two_sum(t[0], t[1], tau)
        if kind == NO_EVENT and t_limit < grid.t_end:
            # the next sample of the force: the same motion goes on under a new ramp
            k = _fill_segment(r, x, v, t, t_limit, k, grid, samples)
            x, v, t = x_e, v_e, (t_limit, 0.0)
            seg += 1
            t_limit = _segment_end(grid, force, seg, forced, has_samples)
            continue
        if kind == NO_EVENT or tau == math.inf or t_e[0] > grid.t_end:
            if method == EXACT:
                k = _fill_segment(r, x, v, t, math.inf, k, grid, samples)
            x_end, v_end = propagate(method, r, x, v, (grid.t_end - t[0]) - t[1])
            x_limit = x_e
            break
        if method == EXACT and store:  # a sweep passes no arrays on at each event
            k = _fill_segment(r, x, v, t, t_e[0], k, grid, samples)
        if n_ev >= max_events:
            limit_hit = True
            t_stop, x_end, v_end = t_e[0], x_e, v_e
            break
        if has_samples:
            seg = sampled.segment_of(force, t_e[0], seg)
            t_limit = _segment_end(grid, force, seg, forced, has_samples)
        f_ext = _external(model, force, seg, t_e) if forced else 0.0
        kind, v, s_new, stuck, n_max = _at_event(model, kind, (x_e, v_e, s), f_ext, n_max)
        log = _push(log, n_ev, t_e[0], kind, x_e, v, s)
        n_ev += 1
        x, s, t, rebuild_region = x_e, s_new, t_e, True
        if n_max > max_maxima:
            status = CYCLE_LIMIT
            break
    if status == MOVING:
        if not forced and not limit_hit:
            status, rest_x = _final_status(method, kind, r, region, model.l, x, v, x_limit)
        if limit_hit and store:
            _fill_nan(k, samples)
        log = _push(log, n_ev, t_stop, END, x_end, v_end, s)
        n_ev += 1
    return RunResult(log, n_ev, status, rest_t, rest_x, limit_hit)


def _entry(method, forcing, name):
    """``integrate`` with the stepper and forcing codes fixed, jitted under ``name``: an
    entry point from Python.  numba dispatches a literal argument from Python slowly
    (about 3 ms a call); a code captured here is a constant, hence a literal."""
    def entry(model, x0, v0, grid, samples, limits, force):
        return integrate(method, forcing, model, (x0, v0), grid, samples, limits, force)
    # numba's cache files are named after the function: one set per pair of codes
    entry.__name__ = entry.__qualname__ = name
    return njit(cache=True)(entry)


#: The entry point from Python of each (stepper, forcing) pair of codes.
DRIVERS = {(method, forcing): _entry(method, forcing, f"integrate_{stepper}_{kind}")
           for method, stepper in ((EXACT, "exact"), (RK4, "rk4"))
           for forcing, kind in ((FORCED_VIBRATION, "forced"), (FREE_VIBRATION, "free"))}
