"""Event location and the transitions at events, shared by every stepper.

A stepper differs only in how it carries the state across a region (``propagate``:
the closed form, or one classical Runge-Kutta 4 step) and in how it finds the
velocity zero (closed form, or a bracketed root of the propagated velocity).  All the
rest is here, once: which edge lies ahead, locating a crossing on [0, t_v] (x is
monotonic before the next velocity zero, so a graze cannot be stepped over), the stick
rule at a velocity zero, the region ahead after a crossing, the start of a run.
"""

import math

import numpy as np
from numba import njit

from .._names import EVENT_KINDS, STATUSES, TURNING_POINTS
from ..model import SPRING1, SPRING2, slide_direction, spring_force, sticks
from .regions import (
    FREE, UNFORCED, acceleration, closed_form, limit_position, time_scale, unforced,
    velocity_zero_time,
)

# Steppers.
EXACT = 0
RK4 = 1

# Event kinds: positions in ``sweep._names.EVENT_KINDS``.
START = EVENT_KINDS.index("start")
START_TURN = EVENT_KINDS.index("start_turn")
START_STICK = EVENT_KINDS.index("start_stick")
TURN = EVENT_KINDS.index("turn")
STICK = EVENT_KINDS.index("stick")
CROSS_L_UP = EVENT_KINDS.index("cross_l_up")
CROSS_L_DOWN = EVENT_KINDS.index("cross_l_down")
CROSS_0_UP = EVENT_KINDS.index("cross_0_up")
CROSS_0_DOWN = EVENT_KINDS.index("cross_0_down")
END = EVENT_KINDS.index("end")
RELEASE = EVENT_KINDS.index("release")  # a stick ends: |Fs + f0 cos(omega t)| > ffmax
# Outcomes of ``locate`` that are not recorded as events.
NO_EVENT = len(EVENT_KINDS)  # the horizon came first
CREEP = NO_EVENT + 1  # no event ever: the motion tends to a finite limit
ESCAPE = NO_EVENT + 2  # no event ever: |x| grows without bound
#: Whether each code above is a turning point of the cycle metrics (the outcomes past
#: the event kinds are none).
_TURNING = np.array([name in TURNING_POINTS for name in EVENT_KINDS]
                    + [False] * (ESCAPE + 1 - len(EVENT_KINDS)))

# Status of a run: positions in ``sweep._names.STATUSES``.
ESCAPED = STATUSES.index("escaped")
STUCK = STATUSES.index("stuck")
CREEPING = STATUSES.index("creeping")
CYCLE_LIMIT = STATUSES.index("cycle_limit")
MOVING = STATUSES.index("moving")

_MAX_ROOT_ITERATIONS = 200
#: The low end of a bracket that starts at a region's entry (``find_root``).
_ENTRY = (0.0, math.nan)
_EPS = 2.220446049250313e-16


@njit(cache=True)
def event_bound(model, t_end):
    """Most events a run of ``model`` from 0 to t_end [s] may log before it is stopped
    and flagged.

    A half-cycle lasts at least a quarter of the shortest natural period (or of the
    forcing period) and holds at most four events (two edge crossings, a turn or a
    stick, a release), so chatter cannot run away.
    """
    k_max = max(model.k1, model.k2)
    half_cycles = t_end * model.omega / (0.5 * math.pi)
    if k_max > 0.0:
        half_cycles += t_end / (0.5 * math.pi * math.sqrt(model.m / k_max))
    return int(min(4.0 * half_cycles + 64.0, 4.0e18))


@njit(cache=True)
def rk4_step(r, x, v, h):
    """One classical RK4 step of length h [s] of the region's equation of motion, from
    the region's entry (its time 0)."""
    a1 = acceleration(r, x, v, 0.0)
    x2 = x + 0.5 * h * v
    v2 = v + 0.5 * h * a1
    a2 = acceleration(r, x2, v2, 0.5 * h)
    x3 = x + 0.5 * h * v2
    v3 = v + 0.5 * h * a2
    a3 = acceleration(r, x3, v3, 0.5 * h)
    x4 = x + h * v3
    v4 = v + h * a3
    a4 = acceleration(r, x4, v4, h)
    return (x + h * (v + 2.0 * v2 + 2.0 * v3 + v4) / 6.0,
            v + h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0)


@njit(cache=True)
def propagate(method, r, x0, v0, t):
    """State t [s] after (x0, v0) inside region r, by the stepper ``method``."""
    if method == EXACT:
        return closed_form(r, x0, v0, t)
    return rk4_step(r, x0, v0, t)


@njit(cache=True)
def find_root(method, r, x0, v0, velocity, target, low, high):
    """Time in a bracket where x (or v, when ``velocity``) equals ``target``, and the
    state there: (t, x, v).

    ``low`` and ``high`` are the bracket's ends as (t, f) pairs, f = x - target (or v -
    target) there; the caller guarantees a sign change (or f = 0 at ``high``).  A NaN f
    at ``low`` means t = 0, f = x0 (or v0) - target.  The iteration starts from the
    secant and takes Newton steps (the derivative of x is v, that of v is a) kept
    inside the bracket, falling back to bisection, so it converges whatever the
    conditioning (a graze is a double root).
    """
    lo, f_lo = low
    hi, f_hi = high
    if math.isnan(f_lo):
        f_lo = (v0 if velocity else x0) - target
    if f_lo == 0.0:
        if lo == 0.0:
            return 0.0, x0, v0
        x, v = propagate(method, r, x0, v0, lo)
        return lo, x, v
    t = lo + (hi - lo) * f_lo / (f_lo - f_hi) if f_lo != f_hi else 0.5 * (lo + hi)
    if not (lo < t < hi):
        t = 0.5 * (lo + hi)
    x, v = x0, v0
    for _ in range(_MAX_ROOT_ITERATIONS):
        x, v = propagate(method, r, x0, v0, t)
        f = (v if velocity else x) - target
        if f == 0.0:
            return t, x, v
        if (f < 0.0) == (f_lo < 0.0):
            lo = t
        else:
            hi = t
        df = acceleration(r, x, v, t) if velocity else v
        if df != 0.0 and abs(f / df) <= 2.0 * _EPS * abs(t):
            return t, x, v  # the Newton step is below the resolution of t
        t_new = t - f / df if df != 0.0 else lo - 1.0
        if not (lo < t_new < hi):
            t_new = 0.5 * (lo + hi)
        if hi - lo <= 4.0 * _EPS * hi:
            x, v = propagate(method, r, x0, v0, t_new)
            return t_new, x, v
        t = t_new
    return t, x, v


@njit(cache=True)
def _velocity_minimum(method, r, x0, v0, lo, hi):
    """Where s v is least in [lo, hi], given s a < 0 at lo and > 0 at hi, or the first
    point found with s v <= 0: (t, s v there).  Bisection on the sign of a, to full
    precision: a graze of depth e is seen only within sqrt(e) of the minimum."""
    s = r.s
    t, f = lo, math.inf
    for _ in range(_MAX_ROOT_ITERATIONS):
        t = 0.5 * (lo + hi)
        if not (lo < t < hi):
            break
        x, v = propagate(method, r, x0, v0, t)
        f = s * v
        if f <= 0.0:
            return t, f
        if s * acceleration(r, x, v, t) < 0.0:
            lo = t
        else:
            hi = t
    return t, f


@njit(cache=True)
def search_step(r):
    """Length [s] of the sub-intervals on which a forced velocity zero is bracketed:
    pi / 4 over the fastest rate of the forcing (omega), the spring (sqrt(k/m)) and the
    damping (c/m)."""
    rate = max(r.omega, math.sqrt(r.w2), 2.0 * r.g)
    if rate == 0.0:
        # a force ramp in an undamped gap: v is a quadratic in t, whose zeros the
        # sign-change and minimum tests of one interval find
        return math.inf
    return 0.25 * math.pi / rate


@njit(cache=True)
def forced_velocity_zero(method, r, x0, v0, horizon):
    """Time [s] of the first velocity zero in (0, horizon] of a forced region, or inf,
    and when there is none the state (x [m], v [m/s]) at the horizon, which the caller
    needs next (NaN otherwise).

    On each sub-interval (``search_step``) a sign change of s v brackets the zero; with
    none, a minimum of s v inside (a changes sign from - to +) is located and, when s v
    is <= 0 there, brackets it.  Entered at v0 = 0 (a turn or a release) the zero at t =
    0 is skipped: s v grows from it.
    """
    s = r.s
    step = search_step(r)
    t_a, f_a = 0.0, s * v0
    a_a = s * acceleration(r, x0, v0, 0.0)
    if f_a == 0.0:
        # s was chosen by the force at this velocity zero: s a >= 0, up to rounding at a
        # release on the threshold (where a = 0)
        a_a = max(a_a, 0.0)
    x_b, v_b = x0, v0
    while t_a < horizon:
        t_b = min(t_a + step, horizon)
        x_b, v_b = propagate(method, r, x0, v0, t_b)
        f_b = s * v_b
        if f_b <= 0.0 and f_a == 0.0:
            # just after entry at a velocity zero: shrink to where s v > 0 first
            t_c = t_b
            for _ in range(1100):
                t_c *= 0.5
                x_c, v_c = propagate(method, r, x0, v0, t_c)
                if s * v_c > 0.0:
                    return find_root(method, r, x0, v0, True, 0.0, (t_c, v_c),
                                     (t_b, v_b))[0], math.nan, math.nan
            return t_b, math.nan, math.nan
        if f_b <= 0.0:
            return (find_root(method, r, x0, v0, True, 0.0, (t_a, s * f_a), (t_b, v_b))[0],
                    math.nan, math.nan)
        a_b = s * acceleration(r, x_b, v_b, t_b)
        if a_a < 0.0 < a_b:
            t_m, f_m = _velocity_minimum(method, r, x0, v0, t_a, t_b)
            if f_m <= 0.0:  # f_a > 0 here: at entry a_a >= 0
                return (find_root(method, r, x0, v0, True, 0.0, (t_a, s * f_a),
                                  (t_m, s * f_m))[0], math.nan, math.nan)
        t_a, f_a, a_a = t_b, f_b, a_b
    return math.inf, x_b, v_b


@njit(cache=True)
def edge_ahead(region, s, l):
    """The gap edge ahead of the motion (position [m]) and whether there is one."""
    if region == SPRING1:
        return l, s < 0.0
    if region == SPRING2:
        return 0.0, s > 0.0
    return (l if s > 0.0 else 0.0), True


@njit(cache=True)
def crossing_kind(edge, s):
    """Event kind of crossing ``edge`` in direction s (with l = 0 the edge is x = 0)."""
    if edge == 0.0:
        return CROSS_0_UP if s > 0.0 else CROSS_0_DOWN
    return CROSS_L_UP if s > 0.0 else CROSS_L_DOWN


@njit(cache=True)
def _crossing_bracket_end(method, r, x0, v0, edge):
    """A finite time by which a region without velocity zero has passed ``edge``, and x
    there."""
    s = r.s
    t = time_scale(r)
    x = x0
    for _ in range(2100):
        x, _ = propagate(method, r, x0, v0, t)
        if s * (x - edge) > 0.0:
            return t, x
        t *= 2.0
    return math.inf, x


@njit(cache=True)
def locate(method, r, region, l, x0, v0, horizon):
    """The next event after entering region r at (x0, v0), within ``horizon`` [s].

    Returns (tau, kind, x, v): the time after entry [s], the event kind (a crossing,
    TURN, NO_EVENT when the horizon comes first, CREEP or ESCAPE when no event ever
    comes), and the state there (the limit position for CREEP).  The velocity zero is
    found first; the edge ahead is sought only on [0, min(t_v, horizon)], where x is
    monotonic, so a boundary touched and left inside one step is never missed.
    """
    s = r.s
    x_h, v_h = math.nan, math.nan
    have_h = False
    if not unforced(r) and r.forced != UNFORCED:
        t_v, x_h, v_h = forced_velocity_zero(method, r, x0, v0, horizon)
        have_h = t_v == math.inf
    elif method == EXACT:
        t_v = velocity_zero_time(r, x0, v0)
    else:
        t_v = math.inf
        if horizon < math.inf:
            x_h, v_h = propagate(method, r, x0, v0, horizon)
            have_h = True
            if s * v0 > 0.0 and s * v_h <= 0.0:
                t_v = find_root(method, r, x0, v0, True, 0.0, _ENTRY,
                                (horizon, v_h))[0]
    t_hi = min(t_v, horizon)
    x_hi = math.nan
    if t_hi < math.inf:
        if t_hi == horizon and have_h:
            x_hi = x_h
        else:
            x_hi, _ = propagate(method, r, x0, v0, t_hi)
    edge, has_edge = edge_ahead(region, s, l)
    if has_edge:
        if t_hi < math.inf:
            # reaching the edge exactly at the horizon is a crossing; at a velocity zero
            # it is a turn on the edge
            crosses = s * (x_hi - edge) > 0.0 or (x_hi == edge and t_hi < t_v)
        else:
            crosses = s * (limit_position(r, x0, v0) - edge) > 0.0
            if crosses:
                t_hi, x_hi = _crossing_bracket_end(method, r, x0, v0, edge)
        if crosses:
            if (r.regime == FREE and r.c == 0.0 and r.ffmax == 0.0
                    and (unforced(r) or r.forced == UNFORCED)):
                tau = (edge - x0) / v0  # uniform motion: exact
                v_e = v0
            else:
                tau, _, v_e = find_root(method, r, x0, v0, False, edge, _ENTRY,
                                        (t_hi, x_hi - edge))
            return tau, crossing_kind(edge, s), edge, v_e
    if t_v < math.inf and t_v <= horizon:
        return t_v, TURN, x_hi, 0.0
    if horizon < math.inf:
        if not have_h:
            x_h, v_h = propagate(method, r, x0, v0, horizon)
        return horizon, NO_EVENT, x_h, v_h
    limit = limit_position(r, x0, v0)
    if math.isinf(limit):
        return math.inf, ESCAPE, limit, v0
    return math.inf, CREEP, limit, 0.0


@njit(cache=True)
def at_velocity_zero(model, x, f_ext):
    """The stick rule at a velocity zero at x under the external force f_ext [N]:
    (stuck, direction the mass slides off)."""
    force = spring_force(x, model.k1, model.k2, model.l) + f_ext
    if sticks(force, model.ffmax):
        return True, 0.0
    return False, slide_direction(force)


@njit(cache=True)
def start(model, x0, v0, f_ext):
    """Event kind, sliding direction and stuck flag at t = 0, under the external force
    f_ext [N] then."""
    if v0 != 0.0:
        return START, (1.0 if v0 > 0.0 else -1.0), False
    stuck, s = at_velocity_zero(model, x0, f_ext)
    if stuck:
        return START_STICK, 0.0, True
    return START_TURN, s, False


@njit(cache=True)
def settle(model, kind, x, v, s, f_ext):
    """Apply an event found by ``locate`` under the external force f_ext [N]:
    (recorded kind, v, new direction, stuck)."""
    if kind == TURN:
        stuck, s_new = at_velocity_zero(model, x, f_ext)
        return (STICK if stuck else TURN), 0.0, s_new, stuck
    return kind, v, s, False


#: Phase [rad] within which a release just ahead counts as immediate (the stick was
#: decided at the threshold to within rounding).
_PHASE_RESOLUTION = 1e-12


@njit(cache=True)
def release(model, x, phase):
    """When a stick at x, begun at forcing phase ``phase`` [rad], ends: (phase advance
    [rad] to the release, direction), or (inf, 0) when it never does.

    The stick lasts while |Fs(x) + f0 cos(theta)| <= ffmax; it ends at the first theta
    >= phase where f0 cos(theta) enters (ffmax - Fs, f0] (upward) or [-f0, -ffmax - Fs)
    (downward), found in closed form by arccos.
    """
    ffmax, f0 = model.ffmax, model.f0
    fs = spring_force(x, model.k1, model.k2, model.l)
    two_pi = 2.0 * math.pi
    theta = phase % two_pi
    best, direction = math.inf, 0.0
    cu = (ffmax - fs) / f0 if f0 > 0.0 else math.inf
    if cu < 1.0:  # cos(theta) > cu on (-alpha, alpha): entered at -alpha
        alpha = math.acos(max(cu, -1.0))
        wait = (-alpha - theta) % two_pi
        if two_pi - wait < _PHASE_RESOLUTION:
            wait = 0.0
        best, direction = wait, 1.0
    cd = (-ffmax - fs) / f0 if f0 > 0.0 else -math.inf
    if cd > -1.0:  # cos(theta) < cd on (alpha, 2 pi - alpha): entered at alpha
        alpha = math.acos(min(cd, 1.0))
        wait = (alpha - theta) % two_pi
        if two_pi - wait < _PHASE_RESOLUTION:
            wait = 0.0
        if wait < best:
            best, direction = wait, -1.0
    return best, direction


@njit(cache=True)
def event_direction(kind, s_before, s_after):
    """Direction recorded with an event: +1 marks a maximum among the turning points.

    For a turn or a stick it is the direction of arrival; for the start at a turning
    point, minus the direction it leaves in; otherwise the direction of motion.
    """
    if kind == START_TURN:
        return -s_after
    if kind == START_STICK:
        return 0.0
    return s_before


@njit(cache=True)
def is_turning_point(kind):
    """Whether an event kind is a turning point of the cycle metrics
    (``sweep._names.TURNING_POINTS``)."""
    return _TURNING[kind]
