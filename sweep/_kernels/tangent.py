"""Growth of the tangent space along a forced run: Lyapunov exponents from the exact
tangent map (``docs/numerical-methods.md``, "Lyapunov exponents").

Each forcing period is one application of the stroboscopic map and its exact Jacobian
J (``monodromy.strobe_map``, saltation of every event included).  Benettin's QR
renormalisation in two dimensions needs only the leading unit vector q: w = J q gives
r11 = |w| and the new q = w / r11; r22 is the component of J q_perp along the new
q_perp, so log r11 + log |r22| = log |det J| up to rounding.  The exponents do not depend
on the norm, but how fast a finite run converges does: in (x, v / nu), nu the natural
frequency, a lightly damped linear oscillator's tangent map is nearly a scaled rotation,
and log r11 barely fluctuates from period to period.  r22 is taken from the
matrix, not from det J, so that the sum of the exponents checks the tangent matrices
against Liouville's formula instead of restating it.  A period with a stick maps the
plane onto a line (v is pinned while stuck): its r22 is 0 exactly.
"""

import math

import numpy as np
from numba import njit

from .monodromy import strobe_map
from .record import model_of


@njit(cache=True)
def tangent_frequency(model):
    """The frequency nu [rad/s] of the tangent coordinates (x, v / nu): the natural
    frequency of the stiffer spring, or omega without springs."""
    k = max(model.k1, model.k2)
    return math.sqrt(k / model.m) if k > 0.0 else model.omega


@njit(cache=True)
def largest_exponent(model, x, v, q, logs):
    """The largest Lyapunov exponent [1/s] over ``logs.shape[1]`` forcing periods from
    (x [m], v [m/s]), the tangent vector ``q`` carried in and out (NaN when a period hit
    its event bound)."""
    _, _, _, ok = tangent_growth(model, x, v, q, logs, tangent_frequency(model))
    if not ok:
        return math.nan
    return logs[0].sum() * model.omega / (2.0 * math.pi * logs.shape[1])


@njit(cache=True)
def largest_exponents(cases, state, periods, out):
    """out[i] = the largest exponent [1/s] over ``periods`` forcing periods from the state
    state[:, i] of the model of cases[i] (rows in ``sweep._names.CASE_COLUMNS``).  One
    thread: it runs only the starts that settled on nothing, and a parallel loop costs
    more to compile than it saves there."""
    for i in range(cases.shape[0]):
        q = np.array([1.0, 0.0])
        out[i] = largest_exponent(model_of(cases[i]), state[0, i], state[1, i], q,
                                  np.empty((2, periods)))


@njit(cache=True, nogil=True)
def tangent_growth(model, x, v, q, logs, nu):
    """Run ``logs.shape[1]`` forcing periods from (x [m], v [m/s]) at phase 0, carrying
    the unit tangent vector ``q`` (length 2, updated in place) of the coordinates
    (x, v / nu), nu [rad/s] a frequency of the motion.

    logs[0, n] and logs[1, n] receive log r11 and log |r22| of period n (-inf where the
    tangent space collapsed: r22 after a stick, r11 when J q = 0).  Returns (x, v,
    periods with a stick, ok); ok is False when a period hit its event bound (the
    remaining logs are NaN).
    """
    stuck_periods = 0
    for n in range(logs.shape[1]):
        image = strobe_map(model, x, v, 1)
        if math.isnan(image.x):
            logs[:, n:] = math.nan
            return x, v, stuck_periods, False
        jac = image.jac.copy()
        jac[0, 1] *= nu
        jac[1, 0] /= nu
        w0 = jac[0, 0] * q[0] + jac[0, 1] * q[1]
        w1 = jac[1, 0] * q[0] + jac[1, 1] * q[1]
        # J applied to q_perp = (-q1, q0), projected on the new q_perp
        u0 = -jac[0, 0] * q[1] + jac[0, 1] * q[0]
        u1 = -jac[1, 0] * q[1] + jac[1, 1] * q[0]
        r11 = math.hypot(w0, w1)
        if r11 > 0.0:
            q[0], q[1] = w0 / r11, w1 / r11
            logs[0, n] = math.log(r11)
        else:
            logs[0, n] = -math.inf
        if image.det == 0.0 or r11 == 0.0:
            stuck_periods += image.det == 0.0
            logs[1, n] = -math.inf
        else:
            logs[1, n] = math.log(abs(-q[1] * u0 + q[0] * u1))
        x, v = image.x, image.v
    return x, v, stuck_periods, True
