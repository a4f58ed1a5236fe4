"""Simulation of an oscillator with clearance, viscous damping and dry friction.

Public API: :class:`Params`, :func:`simulate` (one run), :func:`run` (a sweep),
:func:`period_map` (amplitude-period map of a sweep), :func:`steady_state` (a forced
run to its periodic steady state), :func:`frequency_response` (forced steady states,
omega swept up and down), :data:`METHODS` (the steppers).
"""

from ._version import __version__
from .common import METHODS
from .grid import run
from .maps import period_map
from .model import Params
from .response import frequency_response, steady_state
from .simulate import simulate

__all__ = ["METHODS", "Params", "__version__", "frequency_response", "period_map", "run",
           "simulate", "steady_state"]
