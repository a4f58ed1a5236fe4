"""Cycle metrics as a Dataset: a thin wrapper around ``_kernels.metrics`` (GUIDE 3)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ._kernels.metrics import count_maxima, cycle_metrics, spring_metrics
from ._names import STATUSES

#: CF attributes of the cycle metrics, shared by simulations and sweeps.
CYCLE_ATTRS = {
    "period": {"units": "s", "long_name": "time from maximum i to maximum i+1"},
    "amplitude": {"units": "m", "long_name": "(x_max - following x_min) / 2"},
    "x_max": {"units": "m", "long_name": "maximum i of x (a turning point)"},
    "x_min": {"units": "m", "long_name": "first minimum of x after maximum i"},
    "penetration_1": {"units": "m", "long_name": "largest penetration into spring 1 in the cycle"},
    "penetration_2": {"units": "m", "long_name": "largest penetration into spring 2 in the cycle"},
    "impact_speed_1": {"units": "m/s", "long_name": "speed at the first entry into spring 1 in the cycle"},
    "impact_speed_2": {"units": "m/s", "long_name": "speed at the first entry into spring 2 in the cycle"},
    "n_cycles": {"units": "1", "long_name": "number of complete cycles"},
    "rest_time": {"units": "s", "long_name": "time the motion stops for good"},
    "rest_position": {"units": "m", "long_name": "position of rest, or the limit of a creep"},
    "status": {"units": "1", "long_name": "outcome of the run",
               "flag_meanings": " ".join(STATUSES)},
}


#: Per-cycle variables, in the order the kernels fill them.
PER_CYCLE = ("period", "amplitude", "x_max", "x_min", "penetration_1", "penetration_2",
             "impact_speed_1", "impact_speed_2")


def cycle_dataset(ev_t, ev_kind, ev_x, ev_v, ev_dir, *, l: float, status: int,
                  rest_time: float, rest_position: float) -> xr.Dataset:
    """Per-cycle metrics of one run from its located events.

    Parameters
    ----------
    ev_t, ev_kind, ev_x, ev_v, ev_dir : numpy.ndarray
        The event log of a driver kernel: time [s], kind code, x [m], v [m/s] and
        direction (+1 marks a maximum among the turning points).
    l : float
        Clearance [m] (where spring 1 begins).
    status : int
        Kernel status code (``sweep._names.STATUSES``).
    rest_time, rest_position : float
        When [s] and where [m] the motion rests (NaN where undefined).

    Returns
    -------
    xarray.Dataset
        ``period``, ``amplitude``, ``x_max``, ``x_min``, and per spring the largest
        penetration and the impact speed, on dimension ``cycle`` (one entry per maximum,
        NaN where undefined) and the scalars ``n_cycles``,
        ``rest_time``, ``rest_position``, ``status``.
    """
    n = len(ev_t)
    n_slots = count_maxima(ev_kind, ev_dir, n)
    out = {name: np.empty(n_slots) for name in PER_CYCLE}
    n_cycles = cycle_metrics(ev_t, ev_kind, ev_x, ev_dir, n, *(out[k] for k in PER_CYCLE[:4]))
    spring_metrics(ev_kind, ev_x, ev_v, ev_dir, n, l, *(out[k] for k in PER_CYCLE[4:]))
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
