"""The corrector of the pseudo-arclength continuation, jitted (``sweep.forced.arclength``
holds the method and its documentation; this is its inner loop, so that a point of a
branch costs a few runs of the map and no Python per iteration).

A point is u = (x / L, v / (L omega_0), p / step) with ``scale`` = (L, L omega_0, step);
``which`` names the continued parameter (``OMEGA`` or ``F0``).
"""

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .monodromy import strobe_map
from .record import StrobeImage, with_forcing

OMEGA = 0
F0 = 1
#: Relative step of the central difference dH/dp.
DIFFERENCE = 1e-6


@njit(cache=True)
def with_parameter(model, which, p):
    """``model`` with omega (``which`` = OMEGA) or f0 (F0) set to p."""
    if which == OMEGA:
        return with_forcing(model, model.f0, p)
    return with_forcing(model, p, model.omega)


@njit(cache=True)
def image_at(model, which, u, scale, order):
    """``strobe_map`` at the scaled point u, and the omega there."""
    at = with_parameter(model, which, u[2] * scale[2])
    return strobe_map(at, u[0] * scale[0], u[1] * scale[1], order), at.omega


@njit(cache=True)
def shooting_error(dx, dv, x_max, x_min, omega):
    """How far P(z) is from z: max(|dx|, |dv| / omega) over the amplitude (x_max - x_min)
    / 2 (absolute for a point orbit)."""
    amplitude = 0.5 * (x_max - x_min)
    if not amplitude > 0.0:
        amplitude = 1.0
    return max(abs(dx), abs(dv) / omega) / amplitude


@njit(cache=True)
def clear_of_springs(l, k1, k2, x_max, x_min):
    """Whether motion between x_min and x_max [m] meets no spring (a spring of stiffness
    0 is no spring)."""
    return (x_min > 0.0 or k2 == 0.0) and (x_max < l or k1 == 0.0)


@njit(cache=True)
def error_of(u, scale, image, omega):
    """``shooting_error`` of the image of the scaled point u."""
    return shooting_error(image.x - u[0] * scale[0], image.v - u[1] * scale[1], image.x_max,
                          image.x_min, omega)


@njit(cache=True, nogil=True)
def dh_dp(model, which, u, scale, order):
    """dH/dp by a central difference, scaled as u (rows x / L, v / (L omega_0))."""
    p = u[2] * scale[2]
    dp = DIFFERENCE * max(abs(p), scale[2])
    x0, v0 = u[0] * scale[0], u[1] * scale[1]
    up = strobe_map(with_parameter(model, which, p + dp), x0, v0, order)
    down = strobe_map(with_parameter(model, which, p - dp), x0, v0, order)
    out = np.empty(2)
    out[0] = (up.x - down.x) / (2.0 * dp) * scale[2] / scale[0]
    out[1] = (up.v - down.v) / (2.0 * dp) * scale[2] / scale[1]
    return out


@njit(cache=True)
def family_middle(l, k1, k2, x_max, x_min):
    """Where the middle of a family member's range goes [m]: the middle of the gap
    between two springs; with one spring, the member whose nearest point lies l / 2
    from it (every shift away from it is an orbit too, so the family never ends)."""
    if k1 > 0.0 and k2 == 0.0:
        return 0.5 * l - 0.5 * (x_max - x_min)
    if k2 > 0.0 and k1 == 0.0:
        return 0.5 * l + 0.5 * (x_max - x_min)
    return 0.5 * l


@njit(cache=True)
def centring_shift(l, k1, k2, x_max, x_min):
    """The shift in x [m] that puts a family member's middle where ``family_middle``
    says."""
    return family_middle(l, k1, k2, x_max, x_min) - 0.5 * (x_max + x_min)


@njit(cache=True)
def centred(model, which, u, scale, order, image):
    """The member of a family centred in the gap: (u, its image, omega).  A member clear
    of the springs maps shifted members to shifted images, so its image is shifted
    rather than computed again."""
    x_max, x_min = image.x_max, image.x_min
    shift = centring_shift(model.l, model.k1, model.k2, x_max, x_min)
    w = u.copy()
    w[0] += shift / scale[0]
    if clear_of_springs(model.l, model.k1, model.k2, x_max, x_min) and clear_of_springs(
            model.l, model.k1, model.k2, x_max + shift, x_min + shift):
        omega = with_parameter(model, which, u[2] * scale[2]).omega
        return w, StrobeImage(image.x + shift, image.v, image.jac, image.det, x_max + shift,
                              x_min + shift, image.reversals, image.sticks,
                              image.margin), omega
    new, omega = image_at(model, which, w, scale, order)
    return w, new, omega


@njit(cache=True)
def _solve3(a, b):
    """a x = b for a 3 x 3 a, by Gaussian elimination with partial pivoting (a singular
    matrix gives non-finite x)."""
    m = a.copy()
    y = b.copy()
    for col in range(3):
        pivot = col
        for row in range(col + 1, 3):
            if abs(m[row, col]) > abs(m[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(3):
                m[col, k], m[pivot, k] = m[pivot, k], m[col, k]
            y[col], y[pivot] = y[pivot], y[col]
        for row in range(col + 1, 3):
            f = m[row, col] / m[col, col]
            for k in range(col, 3):
                m[row, k] -= f * m[col, k]
            y[row] -= f * y[col]
    x = np.empty(3)
    for row in range(2, -1, -1):
        total = y[row]
        for k in range(row + 1, 3):
            total -= m[row, k] * x[k]
        x[row] = total / m[row, row]
    return x


@njit(cache=True)
def _residuals(model, which, u, scale, order, predicted, tangent, family):
    image, omega = image_at(model, which, u, scale, order)
    if family:
        u, image, omega = centred(model, which, u, scale, order, image)
    f = np.empty(3)
    f[0] = (image.x - u[0] * scale[0]) / scale[0]
    f[1] = (image.v - u[1] * scale[1]) / scale[1]
    f[2] = tangent[0] * (u[0] - predicted[0]) + tangent[1] * (u[1] - predicted[1]) \
        + tangent[2] * (u[2] - predicted[2])
    return u, image, omega, f


@njit(cache=True)
def _norm(f, family):
    if family:
        return math.sqrt(f[1] * f[1] + f[2] * f[2])
    return math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])


#: How the corrector iterates: its tolerance, Newton iterations at most, the first
#: ``chord`` of them with the dH/dp it is given, and halvings of a step at most while
#: the residual does not fall.
CorrectorSettings = namedtuple("CorrectorSettings", ("tolerance", "iterations", "chord",
                                                     "halvings"))


@njit(cache=True, nogil=True)
def correct(model, which, order, start, scale, settings, family):
    """Newton on H(u) = 0, tangent . (u - predicted) = 0 from ``predicted`` (a family on
    (v, p) with x centred), ``start`` = (predicted, tangent, (dH/dp, 0)) as rows of a
    3 x 3 array and ``settings`` a ``CorrectorSettings``: the first ``chord`` steps with
    the given dH/dp, later ones with a new one; each step halved up to ``halvings``
    times while the residual does not fall.  Returns (converged, u,
    iterations used, the map's image at u)."""
    predicted, tangent, h = start[0], start[1], start[2, :2].copy()
    tolerance, iterations = settings.tolerance, settings.iterations
    chord, halvings = settings.chord, settings.halvings
    u, image, omega, f = _residuals(model, which, predicted.copy(), scale, order,
                                    predicted, tangent, family)
    for it in range(iterations):
        if not (math.isfinite(f[0]) and math.isfinite(f[1]) and math.isfinite(f[2])):
            return False, u, it, image
        if error_of(u, scale, image, omega) <= tolerance and abs(f[2]) <= 1e-9:
            return True, u, it, image
        if it >= chord:
            h = dh_dp(model, which, u, scale, order)
        jac = image.jac
        a = np.empty((3, 3))
        a[0, 0] = jac[0, 0] - 1.0
        a[0, 1] = jac[0, 1] * scale[1] / scale[0]
        a[1, 0] = jac[1, 0] * scale[0] / scale[1]
        a[1, 1] = jac[1, 1] - 1.0
        a[0, 2] = h[0]
        a[1, 2] = h[1]
        a[2, 0], a[2, 1], a[2, 2] = tangent[0], tangent[1], tangent[2]
        du = np.zeros(3)
        if family:  # the rows of v and the arclength on (v, p)
            det = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
            du[1] = (-f[1] * a[2, 2] + f[2] * a[1, 2]) / det
            du[2] = (-f[2] * a[1, 1] + f[1] * a[2, 1]) / det
        else:
            du = _solve3(a, -f)
        norm = _norm(f, family)
        trial = _residuals(model, which, u + du, scale, order, predicted, tangent, family)
        for _ in range(halvings):
            if _norm(trial[3], family) < norm:
                break
            du *= 0.5
            trial = _residuals(model, which, u + du, scale, order, predicted, tangent,
                               family)
        u, image, omega, f = trial
    return False, u, iterations, image
