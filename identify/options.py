"""The choices a fit offers, light to import (the command's parser reads them before
numpy and scipy load): the interval methods, the bootstrap's default size and the units
a record's columns may be in, each with its factor to SI."""

from __future__ import annotations

#: Interval methods of ``identify.fit``.
INTERVALS = ("bootstrap", "wald")
#: Refits of the parametric bootstrap by default.
DEFAULT_BOOT = 100
#: Units of each signal and their factors to SI (s, m, m/s^2).  Velocity follows the units
#: of x and time; a force is in N.
UNITS = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0},
    "x": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254},
    "a": {"m/s2": 1.0, "g": 9.80665, "cm/s2": 1e-2, "mm/s2": 1e-3},
}
#: The flag of the command and the keyword of ``identify.fit`` that set each unit.
UNIT_FLAGS = {"time": ("--time-unit", "time_unit"), "x": ("--x-unit", "x_unit"),
              "a": ("--a-unit", "a_unit")}


def unit_factor(signal: str, unit: str) -> float:
    """The factor that takes ``signal`` in ``unit`` to SI; ValueError names the units
    known."""
    try:
        return UNITS[signal][unit]
    except KeyError:
        flag, keyword = UNIT_FLAGS[signal]
        raise ValueError(f"{keyword} (or {flag}) must be one of "
                         f"{', '.join(UNITS[signal])}, got {unit!r}") from None
