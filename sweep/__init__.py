"""Simulation of an oscillator with clearance, viscous damping and dry friction.

Public API: :class:`Params`, :func:`simulate`, :data:`METHODS`.
"""

from ._version import __version__
from .common import METHODS
from .model import Params
from .simulate import simulate

__all__ = ["METHODS", "Params", "__version__", "simulate"]
