"""The stroboscopic map of the forced motion and its exact Jacobian (``docs/numerical-methods.md``,
"Periodic orbits and their stability").

``strobe_map`` runs the exact stepper (``drive.integrate``) from (x0, v0) at forcing phase 0 over
a whole number of forcing periods and walks its event log: each region contributes the
state-transition matrix of its linear motion over the time spent in it (I plus the D of
``regions.step_map``), each event its saltation matrix (identity at an edge crossing and
at a release, diag(1, a+ / a-) at a velocity reversal while sliding, diag(1, 0) at stick
entry), each stick the matrix [[1, 0], [0, 0]] (x held, v pinned).  Their product in time
order is DP.  Its determinant is accumulated as the product of the factors' determinants,
so an orbit that sticks has det DP = 0 exactly.
"""

import math

import numpy as np
from numba import njit

from ..model import active_spring, region_of, spring_force
from .drive import LOG_DIR, LOG_KIND, LOG_T, LOG_V, LOG_X, integrate
from .events import (
    EXACT, END, RELEASE, START, START_STICK, START_TURN, STICK, TURN, event_bound,
)
from .record import FORCED_VIBRATION, StrobeImage, TimeGrid
from .regions import make_region, step_map
from .sampled import no_force


@njit(cache=True)
def _transition(model, x, s, tau):
    """State-transition matrix (a11, a12, a21, a22) over tau [s] of the region at x moving
    in direction s, and its determinant exp(-c tau / m)."""
    k, xo = active_spring(region_of(x, s, model.l), model.k1, model.k2, model.l)
    r = make_region(FORCED_VIBRATION, model, k, xo, s, 0.0, (0.0, 0.0))
    _, d11, d12, d21, d22, _, _ = step_map(r, tau)
    return 1.0 + d11, d12, d21, 1.0 + d22, math.exp(-model.c * tau / model.m)


@njit(cache=True)
def _drive(model, x, t):
    """Spring and external force [N] at x [m], time t [s]: what the stick rule weighs."""
    return spring_force(x, model.k1, model.k2, model.l) + model.f0 * math.cos(model.omega * t)


@njit(cache=True, nogil=True)
def strobe_map(model, x0, v0, periods):
    """The state ``periods`` forcing periods after (x0 [m], v0 [m/s]) at phase 0, and the
    Jacobian of that map.

    Returns a ``record.StrobeImage`` (x, v, jac, det, x_max, x_min, reversals, sticks,
    margin): jac (2, 2) is
    d(x, v) / d(x0, v0), det its determinant from the factors (0 exactly with a stick),
    x_max and x_min the extremes of x [m] over the run, the counts of sliding reversals
    and stick entries, and the stick margin: the least |Fs + f0 cos(omega t)| - ffmax
    [N] over the velocity zeros (<= 0 when the orbit sticks; it changes sign where
    sticking sets in).  A run cut short by its event bound returns x = v = NaN.
    """
    t_end = periods * 2.0 * math.pi / model.omega
    empty = np.empty(0)
    bound = event_bound(model, t_end)
    ran = integrate(EXACT, FORCED_VIBRATION, model, (x0, v0), TimeGrid(t_end, t_end, 2, 2),
                    (empty, empty, empty), (bound, 2**62), no_force())
    log, n_ev = ran.log, ran.n_events
    jac = np.eye(2)
    det = 1.0
    x_max, x_min = -math.inf, math.inf
    reversals, sticks = 0, 0
    margin = math.inf
    kind0 = int(log[LOG_KIND, 0])
    stuck = kind0 == START_STICK
    s = 1.0 if v0 > 0.0 else -1.0
    if kind0 == START_TURN:
        s = -log[LOG_DIR, 0]
    if stuck:  # a perturbed v0 slides and sticks again at a distance O(v0^2)
        jac[1, 0] = 0.0
        jac[1, 1] = 0.0
        det = 0.0
    for i in range(n_ev):
        kind = int(log[LOG_KIND, i])
        x = log[LOG_X, i]
        t = log[LOG_T, i]
        x_max = max(x_max, x)
        x_min = min(x_min, x)
        if i > 0:
            tau = t - log[LOG_T, i - 1]
            if stuck:
                jac[1, 0] = 0.0
                jac[1, 1] = 0.0
            else:
                a11, a12, a21, a22, d = _transition(model, log[LOG_X, i - 1], s, tau)
                j00, j01, j10, j11 = jac[0, 0], jac[0, 1], jac[1, 0], jac[1, 1]
                jac[0, 0] = a11 * j00 + a12 * j10
                jac[0, 1] = a11 * j01 + a12 * j11
                jac[1, 0] = a21 * j00 + a22 * j10
                jac[1, 1] = a21 * j01 + a22 * j11
                det *= d
        if kind == TURN or kind == STICK:
            drive = _drive(model, x, t)
            margin = min(margin, abs(drive) - model.ffmax)
        if kind == TURN:
            # a+ / a-: the friction force flips with the direction of sliding
            s_after = -log[LOG_DIR, i]
            ratio = (drive - s_after * model.ffmax) / (drive + s_after * model.ffmax)
            jac[1, 0] *= ratio
            jac[1, 1] *= ratio
            det *= ratio
            s = s_after
            reversals += 1
        elif kind == STICK:
            jac[1, 0] = 0.0
            jac[1, 1] = 0.0
            det = 0.0
            stuck = True
            sticks += 1
        elif kind == RELEASE:
            stuck = False
            s = log[LOG_DIR, i]
        elif kind != START and kind != START_TURN and kind != START_STICK and kind != END:
            s = log[LOG_DIR, i]  # an edge crossing: the same direction on
    if ran.event_limit_hit:
        return StrobeImage(math.nan, math.nan, jac, det, x_max, x_min, reversals, sticks,
                           margin)
    return StrobeImage(log[LOG_X, n_ev - 1], log[LOG_V, n_ev - 1], jac, det, x_max, x_min,
                       reversals, sticks, margin)
