"""Closed-form motion inside one region (``docs/numerical-methods.md``, "One region").

In a region the active spring (k, xo) and the sliding direction s are fixed, so

    m x'' + c x' + k x = k xo - s ffmax

is linear with constant coefficients (plus f0 cos(omega t) with forcing: see
``closed_form``).  With k > 0 and y = x - xq, xq = xo - s ffmax / k
(the friction-shifted centre), g = c / 2m, w2 = k / m:

    y(t) = C(t) y0 + S(t) (v0 + g y0)
    v(t) = C(t) v0 - S(t) (w2 y0 + g v0)

where C = e^{-gt} cos(bt), S = e^{-gt} sin(bt) / b when under-damped (b^2 = w2 - g^2 > 0),
C = e^{-gt}, S = t e^{-gt} when critical, and the hyperbolic analogues when over-damped,
written with e^{-(g -+ mu) t} so that nothing overflows or cancels.  With k = 0 (the gap,
or a side without spring) the motion is an exponential (c > 0) or a parabola (c = 0).
"""

import cmath
import math
from collections import namedtuple

import numpy as np
from numba import errors, njit, types
from numba.extending import overload

from ..model import region_force
from .record import FREE_VIBRATION

FREE = 0  # no spring: exponential or parabola
UNDER = 1
CRITICAL = 2
OVER = 3

# How a region's forced motion is written (``closed_form``).
UNFORCED = 0
DUHAMEL = 1  # under-damped: Duhamel's integral as divided differences, exact at resonance
PARTICULAR = 2  # free, or damped past g^2 = 3 w2 / 4: particular solution plus free motion
RAMP = 3  # a force linear in time (one segment of a sampled force)

Region = namedtuple(
    "Region",
    ["regime", "s", "m", "c", "ffmax", "k", "xo", "xq", "g", "w2", "root", "lam1",
     "terminal_velocity", "a0", "forced", "f0_per_m", "omega", "phase", "forced_amplitude",
     "eigenvalue", "ramp_start", "ramp_slope"],
)
Region.__doc__ = """Constants of the motion in one region.

regime : FREE, UNDER, CRITICAL or OVER.
s : sliding direction, +1 or -1.
k, xo, xq : active stiffness [N/m], its origin [m] and the friction-shifted centre [m]
    (k > 0 only; k = xo = xq = 0 in a free region).
g, w2, root : c/2m [1/s], k/m [1/s^2], and b or mu [1/s] (the damped frequency or rate).
lam1 : the slow decay rate g - mu = w2 / (g + mu) when over-damped [1/s].
terminal_velocity, a0 : -s ffmax / c [m/s] (c > 0) and the acceleration -s ffmax / m
    [m/s^2] (c = 0) in a free region.
forced : UNFORCED, DUHAMEL or PARTICULAR.
f0_per_m, omega, phase : f0 / m [m/s^2], omega [rad/s] and the forcing's phase omega t0 at
    entry [rad]: the region's time t runs from its entry, the force is f0 cos(phase +
    omega t).
forced_amplitude : complex: f0_per_m e^{i phase} (DUHAMEL, and free with c = 0), of the
    particular y (spring) or v (free, c > 0) otherwise.
eigenvalue : -g + i b (DUHAMEL).
ramp_start, ramp_slope : a force linear in time over the mass (RAMP): (ramp_start +
    ramp_slope t) [m/s^2], t from entry.
"""

#: The region of a free run (``record.FREE_VIBRATION``): the same fields, ``forced``
#: always UNFORCED.  Region helpers take a region and no code, so the record's type is
#: how the driver's forcing code reaches them (``unforced``).
FreeRegion = namedtuple("FreeRegion", Region._fields)
FreeRegion.__doc__ = "Constants of the motion in one region of an oscillator no force drives."


def unforced(r):
    """Whether region record ``r`` is a ``FreeRegion``: a constant at compile time, so
    that the forcing branches it guards fold away from free vibration's code.  Kernels
    only: its one implementation is the overload below, chosen by the record's type."""
    raise NotImplementedError("unforced is compiled into the kernels, not called")


@overload(unforced)
def _unforced(r):
    free = isinstance(r, types.BaseNamedTuple) and r.instance_class is FreeRegion
    return lambda r: free


def _region_record(forcing, fields):
    """A ``Region`` of the given fields, a ``FreeRegion`` for the forcing code
    FREE_VIBRATION.  Kernels only: its one implementation is the overload below."""
    raise NotImplementedError("_region_record is compiled into the kernels, not called")


@overload(_region_record, prefer_literal=True)
def _region_record_typed(forcing, fields):
    if not isinstance(forcing, types.IntegerLiteral):
        raise errors.TypingError("the forcing code of a region must be a constant")
    cls = FreeRegion if forcing.literal_value == FREE_VIBRATION else Region
    return lambda forcing, fields: cls(*fields)


@njit(cache=True)
def make_region(forcing, model, k, xo, s, phase, ramp):
    """Region constants of ``model`` (a ``record.Model`` in a run of the constant code
    ``forcing``, ``record.FREE_VIBRATION`` or ``FORCED_VIBRATION``) with the spring
    (k [N/m], origin xo [m]) active, sliding direction s and the forcing
    f0 cos(phase + omega t) [N] from the region's entry (phase [rad]; f0 = 0: unforced),
    or, without f0, the force ramp[0] + ramp[1] t [N, N/s] (one segment of a sampled
    force; (0, 0): none)."""
    m, c, ffmax, f0, omega = model.m, model.c, model.ffmax, model.f0, model.omega
    g = 0.5 * c / m
    vt = -s * ffmax / c if c > 0.0 else 0.0
    a0 = -s * ffmax / m
    w2, xq, root, lam1 = 0.0, 0.0, 0.0, 0.0
    if k == 0.0:
        regime, xo = FREE, 0.0
    else:
        w2 = k / m
        xq = xo - s * ffmax / k
        b2 = w2 - g * g
        if b2 > 0.0:
            regime, root = UNDER, math.sqrt(b2)
        elif b2 == 0.0:
            regime, lam1 = CRITICAL, g
        else:
            regime, root = OVER, math.sqrt(-b2)
            lam1 = w2 / (g + root)
    forced, pc, lam = UNFORCED, 0j, 0j
    if forcing == FREE_VIBRATION:  # a constant: what follows folds away in free runs
        pass
    elif f0 == 0.0 and (ramp[0] != 0.0 or ramp[1] != 0.0):
        forced = RAMP
    elif f0 != 0.0:
        force = (f0 / m) * cmath.exp(1j * phase)
        iw = 1j * omega
        if regime == UNDER and g * g <= 0.75 * w2:
            # The particular solution alone is singular at resonance (c = 0, omega = b).
            forced, pc, lam = DUHAMEL, force, complex(-g, root)
        elif regime == FREE:
            forced = PARTICULAR
            pc = force / (2.0 * g + iw) if c > 0.0 else force
        else:
            # |w2 - omega^2 + 2 i g omega| >= w2 here: no resonance, no cancellation.
            forced, pc = PARTICULAR, force / (w2 - omega * omega + 2.0 * g * iw)
    return _region_record(forcing, (regime, s, m, c, ffmax, k, xo, xq, g, w2, root, lam1,
                                    vt, a0, forced, f0 / m, omega, phase, pc, lam,
                                    ramp[0] / m, ramp[1] / m))


@njit(cache=True)
def _cs(r, t):
    """C(t) and S(t) of the module docstring, without overflow or cancellation."""
    if r.regime == UNDER:
        e = math.exp(-r.g * t)
        bt = r.root * t
        return e * math.cos(bt), e * math.sin(bt) / r.root
    if r.regime == CRITICAL:
        e = math.exp(-r.g * t)
        return e, t * e
    e1 = math.exp(-r.lam1 * t)
    return (0.5 * (e1 + math.exp(-(r.g + r.root) * t)),
            -e1 * math.expm1(-2.0 * r.root * t) / (2.0 * r.root))


@njit(cache=True)
def _c_minus_1(r, t):
    """C(t) - 1 without cancellation (for the step map of small steps)."""
    if r.regime == UNDER:
        bt = r.root * t
        half = math.sin(0.5 * bt)
        return math.expm1(-r.g * t) * math.cos(bt) - 2.0 * half * half
    if r.regime == CRITICAL:
        return math.expm1(-r.g * t)
    return 0.5 * (math.expm1(-r.lam1 * t) + math.expm1(-(r.g + r.root) * t))


@njit(cache=True)
def _phi(z, order):
    """phi_k(z) = (e^z - sum_{j<k} z^j / j!) / z^k for k = order in 1..3, real or
    complex z, by the series sum_n z^n / (n + k)! near 0 where the formula cancels."""
    if abs(z) >= 0.5 * order:
        head = np.exp(z) - 1.0
        if order == 1:
            return head / z
        head = head - z
        if order == 2:
            return head / (z * z)
        return (head - 0.5 * z * z) / (z * z * z)
    term = z * 0.0 + (1.0 if order == 1 else (0.5 if order == 2 else 1.0 / 6.0))
    total = term
    for n in range(order + 1, order + 22):
        term = term * z / n
        total += term
    return total


@njit(cache=True)
def _divided_exp(a, b, t):
    """(e^{a t} - e^{b t}) / (a - b), continuous as a -> b (Re b <= 0 < overflow)."""
    z = (a - b) * t
    if abs(z) < 1.0:
        return cmath.exp(b * t) * t * _phi(z, 1)
    return (cmath.exp(a * t) - cmath.exp(b * t)) / (a - b)


@njit(cache=True)
def decay(r, t):
    """What the free motion t [s] after entry is made of: C(t) and S(t) with a spring
    (``_cs``), e^{-t c/m} - 1 and 0 in a free region."""
    if r.regime != FREE:
        return _cs(r, t)
    return (math.expm1(-t / (r.m / r.c)) if r.c > 0.0 else 0.0), 0.0


@njit(cache=True)
def _about_centre(r, y0, v0, terms):
    """(y [m], v [m/s]) of the free motion of a region with a spring about its centre,
    entered at y0 from the centre with velocity v0 (``terms``: C(t), S(t))."""
    cc, ss = terms
    return cc * y0 + ss * (v0 + r.g * y0), cc * v0 - ss * (r.w2 * y0 + r.g * v0)


@njit(cache=True)
def _free_motion(r, x0, v0, t, terms):
    """The closed form of an unforced region, given its ``terms``: ``decay(r, t)``."""
    if r.regime == FREE:
        if r.c > 0.0:
            e = terms[0]
            tau_c = r.m / r.c
            vt = r.terminal_velocity
            return x0 + vt * t - (v0 - vt) * tau_c * e, v0 + (v0 - vt) * e
        return x0 + (v0 + 0.5 * r.a0 * t) * t, v0 + r.a0 * t
    y, v = _about_centre(r, x0 - r.xq, v0, terms)
    return r.xq + y, v


@njit(cache=True)
def forced_part(r, t, terms):
    """What the forcing f0 cos(phase + omega t) (``r.forced`` DUHAMEL or PARTICULAR) adds
    to the unforced motion t [s] after entry, whatever the entry state (the system is
    linear): complex numbers (x part [m], v part [m/s]) whose real parts are it
    (``terms``: ``decay(r, t)``).

    A step of the forcing's phase by omega h multiplies both by e^{i omega h}, which is
    how the samples of a forced region are stepped (``drive._fill_segment``).  DUHAMEL
    is (f0/m) e^{i phase} J, J = int_0^t S(t - u) e^{i omega u} du = (E(lam) - E(conj
    lam)) / (2 i b) with E(z) = (e^{i omega t} - e^{z t}) / (i omega - z): each E a
    divided difference, finite at i omega = lam.  PARTICULAR is the particular solution
    P e^{i omega t} less the free motion from its value at entry.
    """
    iw = 1j * r.omega
    pc = r.forced_amplitude
    if r.regime == FREE:
        iwt = iw * t
        if r.c > 0.0:
            e = terms[0]
            return pc * (r.m / r.c * e + t * _phi(iwt, 1)), pc * (cmath.exp(iwt) - 1.0 - e)
        return pc * t * t * _phi(iwt, 2), pc * t * _phi(iwt, 1)
    cc, ss = terms
    if r.forced == PARTICULAR:
        lag = cmath.exp(iw * t) - cc
        return pc * (lag - ss * (iw + r.g)), pc * (iw * lag + ss * (r.w2 + r.g * iw))
    lam_c = r.eigenvalue.conjugate()
    e1 = _divided_exp(iw, r.eigenvalue, t)
    e2 = _divided_exp(iw, lam_c, t)
    scale = pc / (2j * r.root)
    return scale * (e1 - e2), scale * (r.eigenvalue * e1 - lam_c * e2)


@njit(cache=True)
def _ramp_closed_form(r, x0, v0, t):
    """closed_form under the force m (r0 + r1 t), r0 = ramp_start, r1 = ramp_slope.

    Free region: v' = -2 g v + b0 + b1 t with b0 = a0 + r0, b1 = r1, solved by the phi
    functions (exact for c = 0 too).  With a spring: the particular solution A + B t
    (w2 B = r1, w2 A + 2 g B = r0) plus the free motion about it.
    """
    if r.regime == FREE:
        z = -2.0 * r.g * t
        b0, b1 = r.a0 + r.ramp_start, r.ramp_slope
        p1, p2 = _phi(z, 1), _phi(z, 2)
        x = x0 + t * (v0 * p1 + t * (b0 * p2 + t * b1 * _phi(z, 3)))
        return x, v0 * math.exp(z) + t * (b0 * p1 + t * b1 * p2)
    slope = r.ramp_slope / r.w2
    offset = (r.ramp_start - 2.0 * r.g * slope) / r.w2
    y, w = _about_centre(r, x0 - r.xq - offset, v0 - slope, _cs(r, t))
    return r.xq + offset + slope * t + y, slope + w


@njit(cache=True)
def closed_form(r, x0, v0, t):
    """State (x [m], v [m/s]) a time t [s] after entering the region at (x0, v0)."""
    if not unforced(r) and r.forced == RAMP:
        return _ramp_closed_form(r, x0, v0, t)
    terms = decay(r, t)
    x, v = _free_motion(r, x0, v0, t, terms)
    if not unforced(r) and r.forced != UNFORCED:
        px, pv = forced_part(r, t, terms)
        return x + px.real, v + pv.real
    return x, v


@njit(cache=True)
def step_map(r, h):
    """The exact step of length h [s] as u' = u + D u + b, with u = (x - shift, v).

    Returns (shift, d11, d12, d21, d22, b1, b2).  D = M - I is formed from expm1 and
    sin so that applying it for millions of steps keeps the closed form's accuracy
    (``docs/numerical-methods.md``, "One region": M z + b itself loses accuracy over many
    steps).
    """
    terms = decay(r, h)
    if r.regime == FREE:
        if r.c > 0.0:
            tau_c = r.m / r.c
            e = terms[0]
            # x' - x = vt h - (v - vt) tau_c e,  v' - v = (v - vt) e
            vt = r.terminal_velocity
            return 0.0, 0.0, -tau_c * e, 0.0, e, vt * h + vt * tau_c * e, -vt * e
        return 0.0, 0.0, h, 0.0, 0.0, 0.5 * r.a0 * h * h, r.a0 * h
    ss = terms[1]
    c_m1 = _c_minus_1(r, h)
    return (r.xq, c_m1 + r.g * ss, ss, -r.w2 * ss, c_m1 - r.g * ss, 0.0, 0.0)


@njit(cache=True)
def forcing(r, t):
    """The forcing over the mass, f0 cos(phase + omega t) / m or ramp_start + ramp_slope t
    [m/s^2], t [s] after entry."""
    if unforced(r) or r.forced == UNFORCED:
        return 0.0
    if r.forced == RAMP:
        return r.ramp_start + r.ramp_slope * t
    return r.f0_per_m * math.cos(r.phase + r.omega * t)


@njit(cache=True)
def acceleration(r, x, v, t):
    """a [m/s^2] in the region t [s] after entry, from the model's force law with the
    region's spring (and the forcing)."""
    return acceleration_under(r, x, v, forcing(r, t))


@njit(cache=True)
def acceleration_under(r, x, v, f_per_m):
    """a [m/s^2] from the model's force law with the region's spring, under a forcing
    of f_per_m [m/s^2] (the force over the mass)."""
    return region_force(x, v, r.s, r.k, r.xo, r.c, r.ffmax) / r.m + f_per_m


@njit(cache=True)
def velocity_zero_time(r, x0, v0):
    """Time [s] of the first velocity zero after entry, or inf when there is none
    (unforced regions; ``events.forced_velocity_zero`` brackets it with forcing).

    v0 = 0 means the region was entered at a turning point (the motion leaves in
    direction s): the next zero is then sought, never the one at t = 0.
    """
    s = r.s
    if r.regime == FREE:
        if r.ffmax == 0.0 or v0 == 0.0:
            return math.inf
        speed = abs(v0)
        if r.c > 0.0:
            return (r.m / r.c) * math.log1p(speed * r.c / r.ffmax)
        return speed * r.m / r.ffmax
    y0 = x0 - r.xq
    if r.regime == UNDER:
        if v0 == 0.0:
            return math.pi / r.root
        p = (r.w2 * y0 + r.g * v0) / r.root
        # v ~ v0 cos(bt) - p sin(bt): its first zero in (0, pi/b)
        return math.atan2(s * v0, s * p) / r.root
    if v0 == 0.0:
        return math.inf
    if r.regime == CRITICAL:
        denom = r.g * (v0 + r.g * y0)
        t = v0 / denom if denom != 0.0 else math.inf
        return t if t > 0.0 else math.inf
    # over-damped: e^{2 mu t} = 1 + q, q = 2 mu v0 / (lam1 (v0 + lam2 y0))
    lam2 = r.g + r.root
    denom = r.lam1 * (v0 + lam2 * y0)
    if denom == 0.0:
        return math.inf
    q = 2.0 * r.root * v0 / denom
    if q <= 0.0:
        return math.inf
    return math.log1p(q) / (2.0 * r.root)


@njit(cache=True)
def limit_position(r, x0, v0):
    """Where x tends when the region has no velocity zero ahead [m] (+-inf: escapes)."""
    if r.regime == FREE:
        if r.c > 0.0:
            return x0 + v0 * r.m / r.c
        if v0 == 0.0:
            return x0
        return math.inf if v0 > 0.0 else -math.inf
    return r.xq


@njit(cache=True)
def time_scale(r):
    """A time [s] over which the region's motion changes appreciably."""
    if r.regime == FREE:
        return r.m / r.c if r.c > 0.0 else 1.0
    if r.regime == UNDER:
        return 1.0 / r.root
    return 1.0 / r.lam1
