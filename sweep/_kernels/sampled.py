"""A force given as samples (t_j, f_j), linear between them: its value and slope, the
segment holding a time, and the release from a stick under it.

``force`` is one (2, n) array, row 0 the times [s] (strictly increasing), row 1 the
force [N]; n = 0 means no sampled force.  Each segment [t_j, t_{j+1}] of it is a ramp,
under which every region keeps a closed form (``regions.RAMP``).
"""

import math

import numpy as np
from numba import njit

from ..model import spring_force


@njit(cache=True)
def no_force():
    """The empty (2, 0) array: no sampled force."""
    return np.empty((2, 0))


@njit(cache=True)
def segment_of(force, t, seg):
    """Index j >= seg of the segment with t_j <= t < t_{j+1} (the last one at or past
    the last sample)."""
    last = force.shape[1] - 2
    while seg < last and force[0, seg + 1] <= t:
        seg += 1
    return seg


@njit(cache=True)
def ramp(force, seg, t):
    """(f(t) [N], slope [N/s]) of segment seg at time t [s]."""
    t0, t1 = force[0, seg], force[0, seg + 1]
    f0, f1 = force[1, seg], force[1, seg + 1]
    slope = (f1 - f0) / (t1 - t0)
    return f0 + slope * (t - t0), slope


@njit(cache=True)
def value(force, seg, t):
    """f(t) [N] on segment seg (0 without a sampled force)."""
    if force.shape[1] == 0:
        return 0.0
    return ramp(force, seg, t)[0]


@njit(cache=True)
def release(model, x, force, seg, t):
    """When a stick at x begun at time t [s] in segment seg ends under the sampled
    force: (release time [s], direction, its segment), or (inf, 0, last segment).

    The stick lasts while |Fs(x) + f(t)| <= ffmax.  On each segment f is linear, so the
    first time Fs + f passes ffmax (upward) or -ffmax (downward) is a linear root.
    """
    fs = spring_force(x, model.k1, model.k2, model.l)
    ffmax = model.ffmax
    n_seg = force.shape[1] - 1
    start = t
    for j in range(seg, n_seg):
        t_a = max(start, force[0, j])
        t_b = force[0, j + 1]
        f_a, slope = ramp(force, j, t_a)
        f_b = force[1, j + 1]
        if fs + f_a > ffmax:
            return t_a, 1.0, j
        if fs + f_a < -ffmax:
            return t_a, -1.0, j
        if fs + f_b > ffmax and slope > 0.0:
            return min(t_a + (ffmax - fs - f_a) / slope, t_b), 1.0, j
        if fs + f_b < -ffmax and slope < 0.0:
            return min(t_a + (-ffmax - fs - f_a) / slope, t_b), -1.0, j
    return math.inf, 0.0, n_seg - 1
