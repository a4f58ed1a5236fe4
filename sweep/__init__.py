"""Simulation of an oscillator with clearance, viscous damping and dry friction.

Public API: :class:`Params`, :func:`simulate` (one run), :func:`run` (a sweep),
:func:`period_map` (amplitude-period map of a sweep), :func:`steady_state` (a forced
run to its periodic steady state), :func:`frequency_response` (forced steady states,
omega swept up and down), :func:`periodic_orbit` (a forced periodic orbit by shooting,
with its Floquet multipliers), :func:`continuation` (a branch of such orbits through
folds, with its special points), :func:`bifurcation_curve` (a special point of a branch
followed in a second parameter), :data:`METHODS` (the steppers), ``sweep.plot``
(pictures from Datasets) and ``sweep.io`` (reading and writing files).

Each name is imported on first use, so that ``import sweep`` (and the ``sweep``
command's ``--help``) loads neither numba nor xarray nor matplotlib until they are
needed.
"""

import importlib

from ._version import __version__

#: Public names and the modules that define them.
_EXPORTS = {
    "METHODS": "common", "Params": "model", "frequency_response": "response",
    "period_map": "maps", "run": "grid", "simulate": "simulation",
    "steady_state": "response", "periodic_orbit": "orbits",
    "continuation": "branches", "bifurcation_curve": "bifurcation", "plot": None,
    "io": None,
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'sweep' has no attribute {name!r}")
    module = importlib.import_module(f".{_EXPORTS[name] or name}", __name__)
    value = module if _EXPORTS[name] is None else getattr(module, name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
