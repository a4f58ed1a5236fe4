"""The oscillator: its parameters, the force law and the stick rule (paper eqs. 1-6, 9).

This module is the single source of truth for the physics.  The jitted functions below
are used by every stepper, by the sweep kernel and by the identification.

    m a = Fs(x) + Fd(v) + Ff(v) + f0 cos(omega t)
    Fs  = -k1 (x - l) for x > l;  -k2 x for x < 0;  0 in the gap 0 <= x <= l
    Fd  = -c v
    Ff  = -ffmax sgn(v) while sliding

Stick rule (eq. 9, made exact): at v = 0 the mass sticks when |Fs + f0 cos(omega t)| <=
ffmax and otherwise slides off in the direction of that force; a stick ends when it
exceeds ffmax (never without forcing).  ``sgn(0)`` never decides the friction.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np
from numba import njit

from ._names import PARAMETER_DEFAULTS, PARAMETERS, TURNING_POINTS
from .signals import hold_signals_while_compiling

hold_signals_while_compiling()

#: Units of the parameters of ``Params``: name -> units.
UNITS: dict[str, str] = {name: units for name, (units, _) in PARAMETERS.items()}


@dataclass(frozen=True)
class Params:
    """Parameters of the oscillator with clearance, viscous damping and dry friction.

    Parameters
    ----------
    m : float
        Mass [kg], > 0.
    k1 : float
        Stiffness of spring 1, acting for x > l [N/m], >= 0 (0: no spring on that side).
    k2 : float
        Stiffness of spring 2, acting for x < 0 [N/m], >= 0.
    l : float
        Clearance, the width of the gap [0, l] [m], >= 0.
    c : float
        Viscous damping coefficient [N s/m], >= 0.
    ffmax : float
        Largest dry (Coulomb) friction force [N], >= 0.
    f0 : float
        Amplitude of the harmonic forcing f0 cos(omega t) [N], >= 0 (0: free vibration).
    omega : float
        Angular frequency of the forcing [rad/s], >= 0; > 0 when f0 > 0.

    The defaults are the paper's first case (m = 1, k1 = k2 = 4, l = 1, c = ffmax = 0).
    Instances are immutable and validated on creation; an invalid value raises
    ``ValueError`` naming the parameter and the allowed range.
    """

    m: float = PARAMETER_DEFAULTS["m"]
    k1: float = PARAMETER_DEFAULTS["k1"]
    k2: float = PARAMETER_DEFAULTS["k2"]
    l: float = PARAMETER_DEFAULTS["l"]
    c: float = PARAMETER_DEFAULTS["c"]
    ffmax: float = PARAMETER_DEFAULTS["ffmax"]
    f0: float = PARAMETER_DEFAULTS["f0"]
    omega: float = PARAMETER_DEFAULTS["omega"]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            try:
                if isinstance(value, (bool, str, bytes)):
                    raise TypeError
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{f.name} must be a real number, got {value!r}") from None
            if not math.isfinite(value):
                raise ValueError(f"{f.name} must be finite, got {value}")
            object.__setattr__(self, f.name, value)
        if self.m <= 0.0:
            raise ValueError(f"m must be > 0 [kg], got {self.m}")
        for name in ("k1", "k2", "l", "c", "ffmax", "f0", "omega"):
            if getattr(self, name) < 0.0:
                raise ValueError(
                    f"{name} must be >= 0 [{PARAMETERS[name][0]}], "
                    f"got {getattr(self, name)}"
                )
        if self.f0 > 0.0 and self.omega == 0.0:
            raise ValueError(
                f"omega must be > 0 [rad/s] when f0 > 0 (f0 = {self.f0}): the forcing is "
                "f0 cos(omega t); a constant force is not harmonic forcing"
            )

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain dict, in the paper's order."""
        return asdict(self)

    def largest_rate(self) -> float:
        """Largest |eigenvalue| of the linear system over all regions [1/s].

        It is set by the stiffest spring or by c/m, whichever is larger, and bounds the
        step of explicit steppers.
        """
        # Eigenvalues: -c/m in the gap; |lambda| = sqrt(k/m) in an under-damped spring;
        # g + sqrt(g^2 - k/m) < 2 g = c/m in an over-damped one.
        return max(self.c / self.m, math.sqrt(max(self.k1, self.k2) / self.m))


# ---------------------------------------------------------------- the force law (jitted)

#: Regions of the x axis.  The gap does not exist when l == 0.
GAP = 0
SPRING1 = 1
SPRING2 = 2


@njit(cache=True)
def region_of(x, s, l):
    """Region the motion is in at x when moving in direction s (+1 up, -1 down).

    On an edge exactly, the region is the one ahead in the direction of motion, so a
    region is never decided by the sign of a quantity that is zero.
    """
    if x > l or (x == l and s > 0.0):
        return SPRING1
    if x < 0.0 or (x == 0.0 and s < 0.0):
        return SPRING2
    return GAP


@njit(cache=True)
def active_spring(region, k1, k2, l):
    """Stiffness [N/m] and origin [m] of the spring active in a region (0, 0 in the gap)."""
    if region == SPRING1:
        return k1, l
    if region == SPRING2:
        return k2, 0.0
    return 0.0, 0.0


@njit(cache=True)
def spring_force(x, k1, k2, l):
    """Fs(x) [N] at one x [m], paper eqs. 2-4 (``spring_forces`` for arrays)."""
    if x > l:
        return -k1 * (x - l)
    if x < 0.0:
        return -k2 * x
    return 0.0


@njit(cache=True)
def region_force(x, v, s, k, xo, c, ffmax):
    """Net force [N] with the spring (k, xo) held active and sliding direction s.

    This is Fs + Fd + Ff of eqs. 1-6 written for one region: steppers integrate it
    (its smooth extension past the region's edges is what event location needs).
    """
    return -k * (x - xo) - c * v - s * ffmax


@njit(cache=True)
def sticks(force, ffmax):
    """The stick rule at v = 0: True when |force| <= ffmax (eq. 9, with <=); one force
    [N] (``stick_mask`` for arrays)."""
    return abs(force) <= ffmax


# The same two laws on whole arrays, by a jitted loop over the functions above (plain
# jitted functions compile on first use, from the cache once it exists: nothing compiles
# when the package is imported).
@njit(cache=True)
def _spring_force_loop(x, k1, k2, l, out):
    for i in range(x.size):
        out[i] = spring_force(x[i], k1, k2, l)


@njit(cache=True)
def _sticks_loop(force, ffmax, out):
    for i in range(force.size):
        out[i] = sticks(force[i], ffmax)


def spring_forces(x, k1, k2, l):
    """Fs(x) [N] for an array (or a number) of x [m]."""
    x = np.asarray(x, dtype=float)
    out = np.empty(x.size)
    _spring_force_loop(np.ascontiguousarray(x).ravel(), float(k1), float(k2), float(l), out)
    return out.reshape(x.shape)


def stick_mask(force, ffmax):
    """The stick rule for an array of forces [N]: where |force| <= ffmax."""
    force = np.asarray(force, dtype=float)
    out = np.empty(force.size, dtype=np.bool_)
    _sticks_loop(np.ascontiguousarray(force).ravel(), float(ffmax), out)
    return out.reshape(force.shape)


@njit(cache=True)
def slide_direction(force):
    """Direction (+1 or -1) in which the mass slides off when it does not stick."""
    return 1.0 if force > 0.0 else -1.0


# ---------------------------------------------------------- the same law on whole arrays
def net_force(x, v, k1, k2, l, c, ffmax, f=0.0):
    """Fs(x) + Fd(v) + Ff(v) + f [N] on arrays while sliding (paper eqs. 1-6).

    Where v = 0 the friction term is 0 here: at a velocity zero the stick rule
    (``sticks``), not the sign of v, decides the friction force, and callers that
    predict motion apply it there.
    """
    v = np.asarray(v, float)
    return spring_forces(x, k1, k2, l) - c * v - ffmax * np.sign(v) + f


def potential_energy(x, k1, k2, l):
    """Energy [J] stored in the springs at x [m]: k1 (x - l)^2 / 2 above l, k2 x^2 / 2
    below 0, none in the gap."""
    x = np.asarray(x, float)
    return (np.where(x > l, 0.5 * k1 * (x - l) ** 2, 0.0)
            + np.where(x < 0.0, 0.5 * k2 * x * x, 0.0))


def energy(params: Params, x, v):
    """Kinetic plus spring energy [J] at (x [m], v [m/s])."""
    return 0.5 * params.m * np.asarray(v, float) ** 2 + potential_energy(
        x, params.k1, params.k2, params.l)


def undamped_period(amplitude, m, k1, k2, l):
    """The paper's eq. 8: the period [s] of the undamped, frictionless motion of
    amplitude (x_max - x_min) / 2 [m], T = pi sqrt(m/k1) + pi sqrt(m/k2) + 2 l / vmax.

    Energy conservation between the turning points gives k1 (x_max - l)^2 = k2 x_min^2
    and vmax = sqrt(k1 / m) (x_max - l).  NaN where the amplitude does not reach both
    springs (amplitude <= l / 2) or a spring is missing.
    """
    amplitude = np.asarray(amplitude, float)
    if not (k1 > 0.0 and k2 > 0.0):
        return np.full(amplitude.shape, np.nan)
    r = math.sqrt(k1 / k2)
    reach = (2.0 * amplitude - l) / (1.0 + r)  # x_max - l
    with np.errstate(divide="ignore", invalid="ignore"):
        period = (math.pi * math.sqrt(m / k1) + math.pi * math.sqrt(m / k2)
                  + 2.0 * l / (math.sqrt(k1 / m) * reach))
    return np.where(reach > 0.0, period, np.nan)


def is_turning_point(event_kind):
    """Which events are turning points of the cycle metrics (the start when the mass
    moves off from rest, every velocity zero, every stick), by kind name."""
    return np.isin(np.asarray(event_kind), TURNING_POINTS)
