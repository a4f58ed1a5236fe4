"""A basins file written as the starts finish (``sweep.basins(..., output=PATH)``).

The labels and periods of each block of starts go to the file as the block is grouped;
when every start is in, the labels are rewritten to the attractors' final numbers
(shooting may merge two groups into one attractor), and the variables on ``attractor``
are added.  Read back, the file equals the Dataset of the same basins run in memory.
Like a streamed sweep, it is made under a temporary name and renamed when complete.
"""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

from ..io.netcdf import discard, history_attr, netcdf_encoding, publish, temporary_path
from .attractors import relabel

#: Rows of the start grid relabelled at a time at the end.
RELABEL_ROWS = 256


class BasinsWriter:
    """The file of a basins run: ``layout`` is the Dataset of the variables on the starts
    (values unused), ``file_attrs`` the global attributes."""

    def __init__(self, path, layout: xr.Dataset, file_attrs: dict):
        self.path = Path(path)
        self.tmp = temporary_path(self.path)
        self.dims = list(layout.basin.dims)
        self.shape = layout.basin.shape
        self.nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        try:
            for dim, size in zip(self.dims, self.shape):
                self.nc.createDimension(dim, size)
                var = self.nc.createVariable(dim, "f8", (dim,))
                var[:] = layout[dim].values
                var.setncatts(layout[dim].attrs)
            basin = self.nc.createVariable("basin", "i4", self.dims)
            basin.setncatts(layout.basin.attrs)
            periods = self.nc.createVariable("periods_run", "f8", self.dims,
                                             fill_value=np.nan)
            periods.setncatts(layout.periods_run.attrs)
            self.nc.setncatts(file_attrs | {"history": history_attr()})
        except BaseException:
            self.abandon()
            raise

    def add(self, first: int, labels: np.ndarray, periods: np.ndarray) -> None:
        """The provisional labels and periods of the starts first, first + 1, ...
        (row-major over the grid)."""
        width = self.shape[1]
        done = 0
        while done < labels.size:
            row, column = divmod(first + done, width)
            take = min(width - column, labels.size - done)
            self.nc["basin"][row, column:column + take] = labels[done:done + take]
            self.nc["periods_run"][row, column:column + take] = periods[done:done + take]
            done += take

    def finish(self, final: np.ndarray, attractors: xr.Dataset) -> Path:
        """Relabel the starts by ``final`` (provisional -> final label), add the
        variables on ``attractor``, close the file and give it its name."""
        basin = self.nc["basin"]
        for row in range(0, self.shape[0], RELABEL_ROWS):
            basin[row:row + RELABEL_ROWS] = relabel(np.asarray(basin[row:row + RELABEL_ROWS]),
                                                    final)
        self.nc.close()
        attractors.to_netcdf(self.tmp, mode="a", engine="netcdf4", format="NETCDF4",
                             encoding=netcdf_encoding(attractors))
        publish(self.tmp, self.path)
        return self.path

    def abandon(self) -> None:
        """Close and remove the temporary file (an interrupted run leaves nothing)."""
        discard(getattr(self, "nc", None), self.tmp)
