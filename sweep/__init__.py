"""Simulation of an oscillator with clearance, viscous damping and dry friction.

Public API: :class:`Params`, :func:`simulate` (one run), :func:`run` (a sweep),
:func:`period_map` (amplitude-period map of a sweep), :func:`steady_state` (a forced
run to its periodic steady state), :func:`frequency_response` (forced steady states,
omega swept up and down), :func:`periodic_orbit` (a forced periodic orbit by shooting,
with its Floquet multipliers), :func:`continuation` (a branch of such orbits through
folds, with its special points), :func:`bifurcation_curve` (a special point of a branch
followed in a second parameter), :func:`lyapunov` (both Lyapunov exponents of a forced
run from the exact tangent map), :func:`basins` (the attractor each start settles on,
and the basin fractions), :func:`attractor_map` (coexisting attractors and chaos over
two parameters), :data:`METHODS` (the steppers), ``sweep.plot``
(pictures from Datasets) and ``sweep.io`` (reading and writing files).

The folders are the layers (``docs/design.md``, "Layers"): ``model`` and ``_kernels``
at the bottom, then ``io``, ``motion`` (one run), ``batch`` (many runs), ``forced``
(steady states, orbits, branches, curves), ``plot`` and ``cli``.

Each name is imported on first use, so that ``import sweep`` (and the ``sweep``
command's ``--help``) loads neither numba nor xarray nor matplotlib until they are
needed.
"""

from ._lazy import lazy_exports
from ._version import __version__

#: Public names and the modules that define them.
_EXPORTS = {
    "METHODS": "motion.checks", "Params": "model", "frequency_response": "forced.response",
    "period_map": "batch.period_map", "run": "batch.runner", "simulate": "motion.simulation",
    "steady_state": "forced.response", "periodic_orbit": "forced.orbits",
    "continuation": "forced.branches", "bifurcation_curve": "forced.bifurcation",
    "lyapunov": "forced.lyapunov", "basins": "forced.basins",
    "attractor_map": "forced.attractor_map", "plot": None,
    "io": None,
}

__all__ = ["__version__", *_EXPORTS]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, eager=("__version__",))
