"""Periodic steady states under harmonic forcing, period by period (stroboscopic map).

The forcing f0 cos(omega t) is periodic with T = 2 pi / omega, so each period is a run of
the exact stepper (``drive.integrate``) from the stroboscopic state (x, v) at phase 0:
the phase never drifts however many periods are run.  A steady state of order p is found
when the state at the end of a period repeats the one p periods earlier to a tolerance;
its metrics are taken over those p periods.
"""

import math

import numpy as np
from numba import njit, prange

from .._names import STEADY_OUTPUTS
from .drive import LOG_KIND, LOG_T, LOG_V, LOG_X, integrate
from .events import EXACT, RELEASE, START_STICK, STICK, TURN, event_bound
from .record import FORCED_VIBRATION, TimeGrid, model_of, with_forcing
from .sampled import no_force
from .tangent import largest_exponent

#: Outputs of one steady state: positions in ``sweep._names.STEADY_OUTPUTS``.
AMPLITUDE = tuple(STEADY_OUTPUTS).index("amplitude")
X_MAX = tuple(STEADY_OUTPUTS).index("x_max")
X_MIN = tuple(STEADY_OUTPUTS).index("x_min")
PENETRATION_1 = tuple(STEADY_OUTPUTS).index("penetration_1")
PENETRATION_2 = tuple(STEADY_OUTPUTS).index("penetration_2")
PERIOD_RATIO = tuple(STEADY_OUTPUTS).index("period_ratio")
STICK_FRACTION = tuple(STEADY_OUTPUTS).index("stick_fraction")
TURNS = tuple(STEADY_OUTPUTS).index("turns_per_period")
PERIODS_RUN = tuple(STEADY_OUTPUTS).index("periods_run")


@njit(cache=True)
def one_period(model, x, v, period, bound):
    """One forcing period from (x, v) at phase 0: (x_end, v_end, x_max, x_min,
    time stuck [s], velocity zeros (turns and sticks))."""
    empty = np.empty(0)
    ran = integrate(EXACT, FORCED_VIBRATION, model, (x, v), TimeGrid(period, period, 2, 2),
                    (empty, empty, empty), (bound, 2**62), no_force())
    log, n_ev = ran.log, ran.n_events
    x_max, x_min = -math.inf, math.inf
    stuck_time, stick_from = 0.0, math.nan
    turns = 0
    for i in range(n_ev):
        xi = log[LOG_X, i]
        x_max = max(x_max, xi)
        x_min = min(x_min, xi)
        kind = int(log[LOG_KIND, i])
        if kind == TURN or kind == STICK:
            turns += 1
        if kind == STICK or kind == START_STICK:
            stick_from = log[LOG_T, i]
        elif kind == RELEASE:
            stuck_time += log[LOG_T, i] - stick_from
            stick_from = math.nan
    if not math.isnan(stick_from):
        stuck_time += period - stick_from
    return log[LOG_X, n_ev - 1], log[LOG_V, n_ev - 1], x_max, x_min, stuck_time, turns


@njit(cache=True)
def _fill_outputs(out, per_period, n, window, order, period, l):
    """``out`` from ``per_period`` = (extremes high and low, stuck time, turns) of the last
    ``window`` periods (ring buffers indexed by period number modulo their length) up to
    period n; order 0: no orbit found, and every output but the periods run is NaN
    (numbers of an unsettled motion are no steady state's)."""
    highs, lows, stuck, turns = per_period
    size = highs.shape[0]
    high, low, st, nt = -math.inf, math.inf, 0.0, 0.0
    for p in range(window):
        i = (n - p) % size
        high = max(high, highs[i])
        low = min(low, lows[i])
        st += stuck[i]
        nt += turns[i]
    out[AMPLITUDE] = 0.5 * (high - low)
    out[X_MAX] = high
    out[X_MIN] = low
    out[PENETRATION_1] = max(high - l, 0.0)
    out[PENETRATION_2] = max(-low, 0.0)
    out[PERIOD_RATIO] = order if order > 0 else math.nan
    out[STICK_FRACTION] = st / (window * period) if window > 0 else math.nan
    out[TURNS] = nt / window if window > 0 else math.nan
    if order == 0:
        out[:] = math.nan
    out[PERIODS_RUN] = n


@njit(cache=True)
def orbit_outputs(model, x, v, order, out, strobe):
    """The outputs of ``steady_state`` for a periodic orbit of ``order`` forcing periods
    through (x, v) at phase 0, known to be one: its metrics over those periods into
    ``out`` and its stroboscopic points, repeated, into ``strobe``."""
    period = 2.0 * math.pi / model.omega
    bound = event_bound(model, period)
    highs = np.empty(order)
    lows = np.empty(order)
    stuck = np.empty(order)
    turns = np.empty(order)
    xs = np.empty(order)
    vs = np.empty(order)
    for n in range(order):
        xs[n], vs[n] = x, v
        x, v, highs[n], lows[n], stuck[n], turns[n] = one_period(model, x, v, period, bound)
    _fill_outputs(out, (highs, lows, stuck, turns), order - 1, order, order, period,
                  model.l)
    out[PERIODS_RUN] = order
    for i in range(strobe.shape[1]):
        strobe[0, i], strobe[1, i] = xs[i % order], vs[i % order]


#: A candidate orbit of order p that repeats with a divisor d of p to within this many
#: tolerances is a transient spiralling slowly into the orbit of order d (it nearly
#: repeats after p periods), not a subharmonic of order p: the run goes on.
_SPREAD = 1e3


@njit(cache=True)
def _reduces(xs, vs, n, p, size, radius, omega):
    """Whether the last p + 1 stroboscopic states repeat with a proper divisor d of p to
    within ``radius`` (x [m]; v [m/s] scaled by omega)."""
    for d in range(1, p):
        if p % d:
            continue
        close = True
        for q in range(p - d + 1):
            i, k = (n - q) % size, (n - q - d) % size
            if abs(xs[i] - xs[k]) > radius or abs(vs[i] - vs[k]) > omega * radius:
                close = False
                break
        if close:
            return True
    return False


@njit(cache=True)
def steady_state(model, x0, v0, settings, out, strobe):
    """Run ``model`` from (x0, v0) until a periodic steady state of order <= max_order is
    found; ``settings`` is a ``record.SteadySettings``.

    After ``transient`` periods, the stroboscopic state after period n is compared with
    the one after period n - p, p = 1 .. max_order: it repeats when |dx| <= tol A and
    |dv| <= tol omega A, A the half range of x over those p periods, and the orbit does
    not repeat with a divisor of p to within ``_SPREAD`` tol A.  ``out`` (length
    ``len(STEADY_OUTPUTS)``) receives the metrics over the p periods (NaN but the
    periods run when none is found within ``max_periods``);
    ``strobe`` (shape (2, n)) n stroboscopic states x, v (the Poincare section) after
    the transient, oldest first: the p points of the orbit repeated when one is found.
    Returns (x, v, found): the final state, from which a continuation goes on.
    """
    transient, max_periods = settings.transient, settings.max_periods
    tol, max_order = settings.tolerance, settings.max_order
    omega = model.omega
    l = model.l
    period = 2.0 * math.pi / omega
    bound = event_bound(model, period)
    size = max_order + 1
    xs = np.empty(size)
    vs = np.empty(size)
    highs = np.empty(size)
    lows = np.empty(size)
    stuck = np.empty(size)
    turns = np.empty(size)
    n_strobe = strobe.shape[1]
    section = np.full((2, max(n_strobe, 1)), math.nan)
    x, v = x0, v0
    xs[0], vs[0] = x, v
    order = 0
    n = 0
    while n < max_periods and order == 0:
        x, v, high, low, st, nt = one_period(model, x, v, period, bound)
        n += 1
        j = n % size
        xs[j], vs[j], highs[j], lows[j], stuck[j], turns[j] = x, v, high, low, st, nt
        if n_strobe > 0 and n >= transient:
            section[0, n % n_strobe] = x
            section[1, n % n_strobe] = v
        if n < transient:
            continue
        high, low = -math.inf, math.inf
        for p in range(1, min(max_order, n - transient) + 1):
            i = (n - p + 1) % size
            high = max(high, highs[i])
            low = min(low, lows[i])
            scale = 0.5 * (high - low)
            back = (n - p) % size
            if (abs(x - xs[back]) <= tol * scale
                    and abs(v - vs[back]) <= tol * omega * scale
                    and not _reduces(xs, vs, n, p, size, _SPREAD * tol * scale, omega)):
                order = p
                break
    window = order if order > 0 else min(max_order, n)
    _fill_outputs(out, (highs, lows, stuck, turns), n, window, order, period, l)
    for i in range(n_strobe):
        if order > 0:  # the p points of the orbit, repeated
            j = (n - order + 1 + i % order) % size
            strobe[0, i], strobe[1, i] = xs[j], vs[j]
        else:
            strobe[0, i] = section[0, (n + 1 + i) % n_strobe]
            strobe[1, i] = section[1, (n + 1 + i) % n_strobe]
    return x, v, order > 0


@njit(cache=True)
def _step_model(model, f0, omega):
    """The model with the forcing of one continuation step (NaN: the model's own)."""
    return with_forcing(model, model.f0 if math.isnan(f0) else f0,
                        model.omega if math.isnan(omega) else omega)


@njit(cache=True, parallel=True)
def continue_chains(cases, steps, state, settings, out, strobe, lyapunov):
    """Continuation steps of every chain: the steady states at (steps[0, j] = omega
    [rad/s], steps[1, j] = f0 [N]), j = 0, 1, ... in turn, each started from the last,
    for each row of ``cases`` (columns ``sweep._names.CASE_COLUMNS``; NaN in ``steps``
    takes the row's value), from the states ``state`` (shape (2, chains): x, v), which
    are updated to the states reached.  ``settings`` as in ``steady_state``.
    out[j, i] and strobe[j, i] receive step j of chain i.  ``lyapunov`` is (n, tangent,
    largest): with n > 0, largest[j, i] receives the largest Lyapunov exponent [1/s]
    over n periods run on from step j's state (the chain goes on from that state, not
    from the end of these periods), its unit tangent vector carried along the chain in
    ``tangent`` (shape (2, chains)).  Chains are spread over the threads whole, so a
    slow step in one chain does not hold the others up."""
    n_tangent, tangent, largest = lyapunov
    for i in prange(cases.shape[0]):
        model = model_of(cases[i])
        x, v = state[0, i], state[1, i]
        q = tangent[:, i].copy()
        logs = np.empty((2, n_tangent))
        for j in range(steps.shape[1]):
            step = _step_model(model, steps[1, j], steps[0, j])
            x, v, _ = steady_state(step, x, v, settings, out[j, i], strobe[j, i])
            if n_tangent > 0:
                largest[j, i] = largest_exponent(step, x, v, q, logs)
        state[0, i] = x
        state[1, i] = v
        tangent[0, i] = q[0]
        tangent[1, i] = q[1]
