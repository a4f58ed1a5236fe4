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

from numba import njit, vectorize

#: Parameter names in the paper's order, with units and long names (CF attributes).
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "m": ("kg", "mass"),
    "k1": ("N/m", "stiffness of spring 1 (x > l)"),
    "k2": ("N/m", "stiffness of spring 2 (x < 0)"),
    "l": ("m", "clearance"),
    "c": ("N s/m", "viscous damping coefficient"),
    "ffmax": ("N", "largest dry friction force"),
    "f0": ("N", "forcing amplitude"),
    "omega": ("rad/s", "forcing angular frequency"),
}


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

    m: float = 1.0
    k1: float = 4.0
    k2: float = 4.0
    l: float = 1.0
    c: float = 0.0
    ffmax: float = 0.0
    f0: float = 0.0
    omega: float = 0.0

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
                    f"{name} must be >= 0 [{PARAMETER_INFO[name][0]}], "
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


@vectorize(["float64(float64, float64, float64, float64)"], cache=True)
def spring_force(x, k1, k2, l):
    """Fs(x) [N], paper eqs. 2-4 (a ufunc: scalars in kernels, arrays elsewhere)."""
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


@vectorize(["boolean(float64, float64)"], cache=True)
def sticks(force, ffmax):
    """The stick rule at v = 0: True when |force| <= ffmax (eq. 9, with <=)."""
    return abs(force) <= ffmax


@njit(cache=True)
def slide_direction(force):
    """Direction (+1 or -1) in which the mass slides off when it does not stick."""
    return 1.0 if force > 0.0 else -1.0
