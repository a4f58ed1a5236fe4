"""Periodic steady states under harmonic forcing, period by period (stroboscopic map).

The forcing f0 cos(omega t) is periodic with T = 2 pi / omega, so each period is a run of
``drive.run_exact`` from the stroboscopic state (x, v) at phase 0: the phase never
drifts however many periods are run.  A steady state of order p is found when the state
at the end of a period repeats the one p periods earlier to a tolerance; its metrics are
taken over those p periods.
"""

import math

import numpy as np
from numba import njit, prange

from .drive import LOG_KIND, LOG_T, LOG_V, LOG_X, run_exact
from .events import RELEASE, START_STICK, STICK, TURN, event_bound

#: Outputs of one steady state, in order (names in ``sweep.response.STEADY_OUTPUTS``).
AMPLITUDE, X_MAX, X_MIN, PENETRATION_1, PENETRATION_2, PERIOD_RATIO, STICK_FRACTION, \
    TURNS, PERIODS_RUN = range(9)
N_STEADY = 9


@njit(cache=True)
def one_period(m, k1, k2, l, c, ffmax, f0, omega, x, v, period, bound):
    """One forcing period from (x, v) at phase 0: (x_end, v_end, x_max, x_min,
    time stuck [s], velocity zeros (turns and sticks))."""
    empty = np.empty(0)
    log, n_ev, _, _, _, _ = run_exact(m, k1, k2, l, c, ffmax, f0, omega, x, v, period,
                                      period, 2, empty, empty, empty, bound, 2**62)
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
def steady_state(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, transient, max_periods, tol,
                 max_order, out, strobe):
    """Run from (x0, v0) until a periodic steady state of order <= max_order is found.

    After ``transient`` periods, the stroboscopic state after period n is compared with
    the one after period n - p, p = 1 .. max_order: it repeats when |dx| <= tol A and
    |dv| <= tol omega A, A the half range of x over those p periods, and the orbit does
    not repeat with a divisor of p to within ``_SPREAD`` tol A.  ``out`` (length
    ``N_STEADY``) receives the metrics over the p periods (over the last max_order
    periods, and PERIOD_RATIO NaN, when none is found within ``max_periods``);
    ``strobe`` (shape (2, n)) n stroboscopic states x, v (the Poincare section) after
    the transient, oldest first: the p points of the orbit repeated when one is found.
    Returns (x, v, found): the final state, from which a continuation goes on.
    """
    period = 2.0 * math.pi / omega
    bound = event_bound(m, k1, k2, period, omega)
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
        x, v, high, low, st, nt = one_period(m, k1, k2, l, c, ffmax, f0, omega, x, v,
                                             period, bound)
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
    out[PERIODS_RUN] = n
    for i in range(n_strobe):
        if order > 0:  # the p points of the orbit, repeated
            j = (n - order + 1 + i % order) % size
            strobe[0, i], strobe[1, i] = xs[j], vs[j]
        else:
            strobe[0, i] = section[0, (n + 1 + i) % n_strobe]
            strobe[1, i] = section[1, (n + 1 + i) % n_strobe]
    return x, v, order > 0


@njit(cache=True, parallel=True)
def continue_chains(cases, omegas, f0s, x_state, v_state, transient, max_periods, tol,
                    max_order, out, strobe):
    """Continuation steps of every chain: the steady states at (omegas[j] [rad/s],
    f0s[j] [N]), j = 0, 1, ... in turn, each started from the last, for each row of
    ``cases`` (columns ``grid.CASE_COLUMNS``; NaN in omegas or f0s takes the row's
    value), from (x_state, v_state), which are updated to the states reached.
    out[j, i] and strobe[j, i] receive step j of chain i.  Chains are spread over the
    threads whole, so a slow step in one chain does not hold the others up."""
    for i in prange(cases.shape[0]):
        m, k1, k2, l, c, ffmax = (cases[i, 0], cases[i, 1], cases[i, 2], cases[i, 3],
                                  cases[i, 4], cases[i, 5])
        x, v = x_state[i], v_state[i]
        for j in range(omegas.shape[0]):
            f0 = cases[i, 6] if math.isnan(f0s[j]) else f0s[j]
            omega = cases[i, 7] if math.isnan(omegas[j]) else omegas[j]
            x, v, _ = steady_state(m, k1, k2, l, c, ffmax, f0, omega, x, v, transient,
                                   max_periods, tol, max_order, out[j, i], strobe[j, i])
        x_state[i] = x
        v_state[i] = v
