"""Cycle metrics as a Dataset: a thin wrapper around ``_kernels.metrics``
(``docs/numerical-methods.md``, "Cycle metrics")."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .._kernels.metrics import count_maxima, cycle_outputs
from .._names import PER_CYCLE, STATUSES, attrs


def cycle_dataset(log: np.ndarray, *, l: float, status: int, rest_time: float,
                  rest_position: float) -> xr.Dataset:
    """Per-cycle metrics of one run from its event log.

    Parameters
    ----------
    log : numpy.ndarray
        The driver's event log, shape (5, n_events): time [s], kind code, x [m],
        v [m/s] and direction (+1 marks a maximum among the turning points).
    l : float
        Clearance [m] (where spring 1 begins).
    status : int
        Kernel status code (a position in ``sweep._names.STATUSES``).
    rest_time, rest_position : float
        When [s] and where [m] the motion rests (NaN where undefined).

    Returns
    -------
    xarray.Dataset
        ``period``, ``amplitude``, ``x_max``, ``x_min``, and per spring the largest
        penetration and the impact speed, on dimension ``cycle`` (one entry per maximum,
        NaN where undefined) and the scalars ``n_cycles``, ``rest_time``,
        ``rest_position``, ``status``.
    """
    n = log.shape[1]
    out = np.empty((len(PER_CYCLE), count_maxima(log, n)))
    n_cycles, _ = cycle_outputs(log, n, l, out)
    data = {name: ("cycle", out[j], attrs(name)) for j, name in enumerate(PER_CYCLE)}
    data.update(
        n_cycles=((), np.int32(n_cycles), attrs("n_cycles")),
        rest_time=((), rest_time, attrs("rest_time")),
        rest_position=((), rest_position, attrs("rest_position")),
        status=((), STATUSES[status], attrs("status")),
    )
    coords = {"cycle": ("cycle", np.arange(out.shape[1], dtype=np.int32), attrs("cycle"))}
    return xr.Dataset(data, coords=coords)
