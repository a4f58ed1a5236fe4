"""How many motions coexist, and where chaos is, over two parameters
(``docs/forced-response.md``, "Attractors and their basins").

Every cell of a grid of parameters (omega and f0, or omega and l, ...) runs the same set
of starts (x0, v0) to their steady states in one parallel pass (the cells and starts
make one table of cases), groups each cell's runs into attractors and solves them by
shooting as ``sweep.basins`` does, and takes the largest Lyapunov exponent of the cell
from the attractors' Floquet multipliers and, for the starts that settled on no orbit,
from the exact tangent map over ``lyapunov`` periods run on from where they ended.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._kernels.tangent import largest_exponents
from .._names import BASINS_DEFAULTS, LYAPUNOV_DEFAULTS, MODEL_FIELDS, RESPONSE_DEFAULTS, attrs
from ..batch.cases import axis_coord, case_table, check_axes, check_forcing, fixed_params
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import before_kernels, whole_number
from .attractors import Grouper, Settled, solved
from .basins import STARTS_PER_BLOCK, check_starts, checked_group_tolerance, settle, \
    settled_of
from .response import check_settings

Progress = Callable[[int, int], None]


def attractor_map(params: Params | Mapping[str, float],
                  axes: Mapping[str, Sequence[float]],
                  starts: Mapping[str, Sequence[float]], *,
                  transient: int = RESPONSE_DEFAULTS["transient"],
                  tolerance: float = RESPONSE_DEFAULTS["tolerance"],
                  max_periods: int = RESPONSE_DEFAULTS["max_periods"],
                  max_order: int = RESPONSE_DEFAULTS["max_order"],
                  group_tolerance: float = BASINS_DEFAULTS["group_tolerance"],
                  lyapunov: int = LYAPUNOV_DEFAULTS["response"],
                  threads: int | None = None, progress: Progress | None = None,
                  scheduler: Any = None, chunk: int = STARTS_PER_BLOCK) -> xr.Dataset:
    """The number of coexisting attractors and the largest Lyapunov exponent over a grid
    of parameters, from the same starts in every cell.

    Parameters
    ----------
    params : Params or mapping
        The fixed parameters, f0 > 0 [N] and omega > 0 [rad/s] unless swept.
    axes : mapping
        The parameters of the map (for example ``{"omega": ..., "f0": ...}`` or
        ``{"omega": ..., "l": ...}``), every combination one cell; not x0 or v0.
    starts : mapping
        ``{"x0": values [m], "v0": values [m/s]}``: the starts of every cell, at forcing
        phase 0 (every combination).
    transient, tolerance, max_periods, max_order, group_tolerance
        As in ``sweep.basins``.
    lyapunov : int
        Forcing periods of the exponent of each start that settled on no orbit (>= 1).
    threads, progress, scheduler, chunk
        As in ``sweep.basins`` (progress counts the runs, cells times starts).

    Returns
    -------
    xarray.Dataset
        On the axes: ``attractors`` (int32, the attractors found from the starts: a
        lower bound, a small basin can hold none of them), ``orbits_of_order_1``
        (those of one forcing period), ``largest_lyapunov`` [1/s] (the largest of the
        attractors' exponents and of the unresolved starts': > 0 where some start is
        chaotic), ``unresolved_fraction``, ``amplitude_max`` and ``amplitude_min`` [m]
        (over the attractors) and ``highest_order``.  Global attribute
        ``kind = "attractors"``.
    """
    check_starts(starts)
    if not isinstance(axes, Mapping) or not axes or {"x0", "v0"} & set(axes):
        given = list(axes) if isinstance(axes, Mapping) else axes
        raise ValueError("axes must map the parameters of the map (omega, f0, l, ...; not "
                         f"x0 or v0) to values, got {given!r}")
    params = fixed_params(params, axes)
    settings, _ = check_settings(transient, tolerance, max_periods, max_order, 0)
    group_tolerance = checked_group_tolerance(group_tolerance)
    lyapunov = whole_number("lyapunov", lyapunov, 1, "forcing periods of the exponent")
    fixed = params.as_dict() | {"x0": 0.0, "v0": 0.0}
    checked = check_axes(dict(axes) | dict(starts), fixed, "grid")
    cases = case_table(fixed, checked, "grid")
    check_forcing(cases)
    f0 = cases[:, list(fixed).index("f0")]
    if np.any(f0 <= 0.0):
        raise ValueError("a map of attractors needs forcing: f0 must be > 0 [N] in every "
                         f"cell, got {f0[np.argmax(f0 <= 0.0)]:g}")
    chunk = whole_number("chunk", chunk, 1)
    out, strobe, state = settle(cases, settings, threads, progress, scheduler, chunk)
    settled = settled_of(out, strobe)
    exponents = np.full(cases.shape[0], np.nan)
    lost = np.flatnonzero(settled.order == 0)
    if lost.size:
        before_kernels(largest_exponents)
        for block in np.array_split(lost, -(-lost.size // chunk)):  # the unit of interruption
            found = np.empty(block.size)
            largest_exponents(cases[block], np.ascontiguousarray(state[:, block]), lyapunov,
                              found)
            exponents[block] = found
    n_starts = checked["x0"].size * checked["v0"].size
    cells = [_cell(cases[first], settled, exponents, first, n_starts, settings,
                   group_tolerance) for first in range(0, cases.shape[0], n_starts)]
    return _dataset(params, checked, list(axes), cells,
                    settings._asdict() | {"group_tolerance": group_tolerance,
                                          "lyapunov": lyapunov})


def _cell(row, settled: Settled, exponents, first, n_starts, settings, tolerance) -> dict:
    """The attractors of one cell (its runs first .. first + n_starts - 1; ``row`` its
    first case)."""
    p = Params(**{name: float(value) for name, value in zip(MODEL_FIELDS, row)})
    part = slice(first, first + n_starts)
    mine = settled.take(part)
    grouper = Grouper(p.l, p.omega, tolerance)
    grouper.add(mine)
    found, _ = solved(p, grouper, settings.max_order, curves=False)
    candidates = [a["lyapunov"] for a in found] + list(exponents[part][mine.order == 0])
    amplitudes = [a["amplitude"] for a in found]
    return {
        "attractors": len(found),
        "orbits_of_order_1": sum(a["order"] == 1 for a in found),
        "largest_lyapunov": max(candidates) if candidates else math.nan,
        "unresolved_fraction": float(np.mean(mine.order == 0)),
        "amplitude_max": max(amplitudes) if amplitudes else math.nan,
        "amplitude_min": min(amplitudes) if amplitudes else math.nan,
        "highest_order": max((a["order"] for a in found), default=0),
    }


#: The variables of a map of attractors and their dtypes.
_CELL_VARIABLES = {"attractors": np.int32, "orbits_of_order_1": np.int32,
                   "largest_lyapunov": float, "unresolved_fraction": float,
                   "amplitude_max": float, "amplitude_min": float, "highest_order": np.int32}


def _dataset(params, checked, dims, cells, settings) -> xr.Dataset:
    """The map on ``dims``; the starts of every cell as the coordinates x0 and v0 of
    dimensions of their own."""
    shape = [checked[name].size for name in dims]
    data = {name: (dims, np.array([c[name] for c in cells], dtype=dtype).reshape(shape),
                   attrs(name, "attractors"))
            for name, dtype in _CELL_VARIABLES.items()}
    coords = {name: axis_coord(name, values) for name, values in checked.items()}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs("attractors"))
    ds.attrs.update({k: v for k, v in params.as_dict().items() if k not in dims})
    ds.attrs.update(settings)
    ds.attrs.update(swept=" ".join(dims),
                    starts_per_cell=checked["x0"].size * checked["v0"].size)
    return ds
