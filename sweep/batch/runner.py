"""Parameter sweeps: thousands of cases in parallel into an xarray Dataset
(``docs/design.md``, "The flow of a sweep")."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._kernels.batch import run_cases
from .._kernels.events import EXACT
from .._names import DEFAULT_MAX_CYCLES, INPUTS, PER_CYCLE, RUN_DEFAULTS, RUN_SUMMARY, STATUSES, \
    attrs, units_summary
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import METHODS, before_kernels, check_time_grid, finite_float, \
    whole_number
from .blocks import Progress, SweepSettings, run_local
from .cases import CaseTable, axis_coord, check_axes, check_forcing, fixed_params, worst_case

#: Cases per block of a Dask task.
DEFAULT_CHUNK = 2048


def run(axes: Mapping[str, Sequence[float]], params: Params | Mapping[str, float] | None = None,
        *, x0: float = RUN_DEFAULTS["x0"], v0: float = RUN_DEFAULTS["v0"],
        t_end: float = RUN_DEFAULTS["t_end"], dt: float = RUN_DEFAULTS["dt"],
        method: str = RUN_DEFAULTS["method"], max_cycles: int = DEFAULT_MAX_CYCLES,
        mode: str = "grid",
        threads: int | None = None, chunk: int | None = None,
        progress: Progress | None = None, scheduler: Any = None,
        output: str | os.PathLike | None = None, compression: bool | str = True,
        period_map: bool = False) -> xr.Dataset:
    """Sweep the oscillator over a grid (or a list) of cases; keep cycle summaries only.

    Parameters
    ----------
    axes : mapping of str to 1-D array
        Swept inputs, any of m [kg], k1, k2 [N/m], l [m], c [N s/m], ffmax [N],
        f0 [N], omega [rad/s], x0 [m], v0 [m/s], in the order the Dataset's
        dimensions take.
    params : Params or mapping, optional
        Fixed parameters (the paper's first case where not given).
    x0, v0 : float
        Fixed initial state [m], [m/s] where not swept.
    t_end, dt : float
        End time and step [s].  The ``exact`` stepper goes from event to event (its
        error does not depend on dt); ``rk4`` takes fixed steps of dt.
    method : {"exact", "rk4"}
    max_cycles : int
        Cycle limit: a case stops counting after this many complete cycles.
    mode : {"grid", "zip"}
        ``grid``: the full product of the axes, one dimension per axis, in order;
        ``zip``: the axes are equal-length lists of cases, one dimension ``case``.
    threads : int, optional
        Threads of the parallel kernel (all cores by default).  Results do not depend
        on it.
    chunk : int, optional
        Cases per block (progress reports, interruption, Dask tasks); by default about
        0.25 s of work locally and ``DEFAULT_CHUNK`` cases on Dask.
    progress : callable(done, total), optional
        Called after each block.
    scheduler : str or dask.distributed.Client, optional
        Run the blocks on Dask: a scheduler address, ``"local"`` for a LocalCluster on
        loopback, or a Client.  The Dataset is identical to the local run.
    output : path, optional
        Write the sweep into this netCDF file block by block as the blocks finish (so
        that memory does not grow with the cases; atomically: under a temporary name
        until complete) and return it opened lazily from the file.  The file is the one
        ``sweep.io.write_netcdf`` makes of the same sweep run in memory.
    compression : bool or {"zstd", "zlib", "none"}
        With ``output``: compression of the NaN-padded per-cycle variables (True: zstd at
        level 1, the default; ``"zlib"`` for readers whose HDF5 lacks the zstd filter;
        False: none).
    period_map : bool
        Add the amplitude-period map (``map_period`` on ``map_amplitude``,
        ``sweep.period_map``), in memory or, with ``output``, built from the blocks as
        they arrive.  A list of cases (``mode="zip"``) has none.

    Returns
    -------
    xarray.Dataset
        Per-cycle ``period`` [s], ``amplitude``, ``x_max``, ``x_min``, per-spring
        ``penetration_1``, ``penetration_2`` [m] and ``impact_speed_1``,
        ``impact_speed_2`` [m/s] on (swept dims..., ``cycle``), NaN-padded; per case
        ``n_cycles``, ``rest_time``, ``rest_position``, ``status``; attributes for the
        fixed parameters and the run settings (``docs/design.md``, "File kinds").
    """
    params = fixed_params(params, axes)
    fixed = params.as_dict() | {"x0": finite_float("x0", x0, "m"),
                                "v0": finite_float("v0", v0, "m/s")}
    whole_number("max_cycles", max_cycles, 1)
    if chunk is not None:
        whole_number("chunk", chunk, 1)
    checked = check_axes(axes, fixed, mode)
    cases = CaseTable(fixed, checked, mode)
    check_forcing(cases)
    grid = check_time_grid(worst_case(cases), t_end, dt, method)
    settings = SweepSettings(grid, METHODS[method][0], int(max_cycles))
    layout = _layout(checked, fixed, mode, settings, method)
    writer = None
    if output is not None:
        from .streamed import SweepWriter, compression_of

        writer = SweepWriter(output, layout, compression=compression_of(compression),
                             period_map=period_map)
    try:
        if scheduler is None:
            before_kernels(run_cases)
            results = run_local(cases, settings, threads_=threads, chunk=chunk,
                                progress=progress, sink=writer and writer.write)
        else:
            from .distributed import run_dask

            results = run_dask(cases, settings, scheduler, chunk=chunk or DEFAULT_CHUNK,
                               progress=progress, sink=writer and writer.write)
        if writer is not None:
            from ..io.netcdf import open_file

            return open_file(writer.finish())
    except BaseException:
        if writer is not None:
            writer.abandon()
        raise
    ds = _dataset(results, layout)
    if period_map:
        from .period_map import with_period_map

        ds = with_period_map(ds)
    return ds


def _layout(axes, fixed, mode, settings, method):
    """What a sweep's Dataset (or file) is made of besides its values: (dims, shape,
    coordinates {name: (dim, values, attrs)}, global attributes)."""
    grid, code, max_cycles = settings
    if mode == "zip":
        dims = ["case"]
        shape = [len(next(iter(axes.values())))]
        coords = {"case": ("case", np.arange(shape[0], dtype=np.int32), attrs("case"))}
        coords |= {name: axis_coord(name, values, "case") for name, values in axes.items()}
    else:
        dims = list(axes)
        shape = [len(v) for v in axes.values()]
        coords = {name: axis_coord(name, values) for name, values in axes.items()}
    coords["cycle"] = ("cycle", None, attrs("cycle"))
    meta = global_attrs("sweep") | {name: value for name, value in fixed.items()
                                    if name not in axes}
    meta |= dict(
        t_end=grid.t_end, dt=grid.dt, method=method, max_cycles=max_cycles, mode=mode,
        swept=" ".join(axes),
        stepping=("event to event (exact closed forms; no samples, error independent of dt)"
                  if code == EXACT else "fixed steps of dt with located events"),
        units_of_parameters=units_summary(INPUTS),
    )
    return dims, shape, coords, meta


def _dataset(results, layout) -> xr.Dataset:
    dims, shape, coords, meta = layout
    per_cycle = results["per_cycle"]
    n_slots = per_cycle.shape[2]
    per_cycle = per_cycle.reshape(len(PER_CYCLE), *shape, n_slots)
    coords = dict(coords, cycle=("cycle", np.arange(n_slots, dtype=np.int32),
                                 coords["cycle"][2]))
    data = {name: ((*dims, "cycle"), per_cycle[j], attrs(name))
            for j, name in enumerate(PER_CYCLE)}
    for name in RUN_SUMMARY:
        values = results[name].reshape(shape)
        if name == "status":
            values = np.array(STATUSES, dtype=object)[values]
        data[name] = (dims, values, attrs(name))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(meta)
    return ds
