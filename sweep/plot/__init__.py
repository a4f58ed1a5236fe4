"""Pictures from Datasets, one module per kind of file.  Each function takes a Dataset
and an optional Axes (or Figure) and returns it; nothing is computed here beyond what a
picture needs.

- simulation files (``histories``): ``time_history``, ``trajectories`` (with its parts
  ``phase_plane``, ``trajectory_3d``, ``x_a_with_energy``), ``spectrum``, ``animate``;
- sweep files (``sweeps``): ``period_amplitude``, ``period_image``;
- frequency-response files (``responses``): ``resonance_curves``, ``bifurcation``;
- branch files (``branches``): ``branch``, ``multipliers``;
- curve files (``loci``): ``curves``;
- basins files and maps of attractors (``basins``): ``basin_map``, ``attractor_count``.

What every picture shares (a new Axes, the slice shown, colours, titles) is in
``axes``.  Each name is imported on first use, so that importing this package does not
load matplotlib.
"""

from .._lazy import lazy_exports

#: Public names and the modules that define them.
_EXPORTS = {
    "time_history": "histories", "trajectories": "histories", "phase_plane": "histories",
    "trajectory_3d": "histories", "x_a_with_energy": "histories", "spectrum": "histories",
    "animate": "histories", "period_amplitude": "sweeps", "period_image": "sweeps",
    "resonance_curves": "responses", "bifurcation": "responses", "branch": "branches",
    "multipliers": "branches", "curves": "loci", "basin_map": "basins",
    "attractor_count": "basins",
}

__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
