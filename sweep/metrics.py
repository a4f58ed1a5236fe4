"""Cycle metrics as a Dataset: a thin wrapper around ``_kernels.metrics`` (GUIDE 3)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ._kernels.metrics import count_maxima, cycle_metrics
from ._names import STATUSES

#: CF attributes of the cycle metrics, shared by simulations and sweeps.
CYCLE_ATTRS = {
    "period": {"units": "s", "long_name": "time from maximum i to maximum i+1"},
    "amplitude": {"units": "m", "long_name": "(x_max - following x_min) / 2"},
    "x_max": {"units": "m", "long_name": "maximum i of x (a turning point)"},
    "x_min": {"units": "m", "long_name": "first minimum of x after maximum i"},
    "n_cycles": {"units": "1", "long_name": "number of complete cycles"},
    "rest_time": {"units": "s", "long_name": "time the motion stops for good"},
    "rest_position": {"units": "m", "long_name": "position of rest, or the limit of a creep"},
    "status": {"units": "1", "long_name": "outcome of the run",
               "flag_meanings": " ".join(STATUSES)},
}


def cycle_dataset(ev_t, ev_kind, ev_x, ev_v, ev_dir, *, status: int, rest_time: float,
                  rest_position: float) -> xr.Dataset:
    """Per-cycle metrics of one run from its located events.

    Parameters
    ----------
    ev_t, ev_kind, ev_x, ev_v, ev_dir : numpy.ndarray
        The event log of a driver kernel: time [s], kind code, x [m], v [m/s] and
        direction (+1 marks a maximum among the turning points).
    status : int
        Kernel status code (``sweep._names.STATUSES``).
    rest_time, rest_position : float
        When [s] and where [m] the motion rests (NaN where undefined).

    Returns
    -------
    xarray.Dataset
        ``period``, ``amplitude``, ``x_max``, ``x_min`` on dimension ``cycle`` (one entry
        per maximum, NaN where undefined) and the scalars ``n_cycles``,
        ``rest_time``, ``rest_position``, ``status``.
    """
    n = len(ev_t)
    n_slots = count_maxima(ev_kind, ev_dir, n)
    out = {name: np.empty(n_slots) for name in ("period", "amplitude", "x_max", "x_min")}
    n_cycles = cycle_metrics(ev_t, ev_kind, ev_x, ev_dir, n, out["period"],
                             out["amplitude"], out["x_max"], out["x_min"])
    data = {name: ("cycle", values, CYCLE_ATTRS[name]) for name, values in out.items()}
    data.update(
        n_cycles=((), n_cycles, CYCLE_ATTRS["n_cycles"]),
        rest_time=((), rest_time, CYCLE_ATTRS["rest_time"]),
        rest_position=((), rest_position, CYCLE_ATTRS["rest_position"]),
        status=((), STATUSES[status], CYCLE_ATTRS["status"]),
    )
    coords = {"cycle": ("cycle", np.arange(n_slots),
                        {"units": "1", "long_name": "cycle index (counts the maxima)"})}
    return xr.Dataset(data, coords=coords)
