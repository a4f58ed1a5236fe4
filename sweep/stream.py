"""A sweep written into its netCDF file block by block, as the blocks finish, so that
memory does not grow with the number of cases (``sweep.run(..., output=PATH)``).

The file is made under a temporary name in the target folder and renamed when complete:
an interrupted sweep leaves no file under the output name, and a stale temporary file
of a killed run is never touched (each run has its own).  Its variables, attributes and
encodings are those ``io.write_netcdf`` gives the in-memory sweep, except that the
``cycle`` dimension has ``max_cycles`` slots (the attribute ``cycle_slots_used`` says how
many hold a value).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import netCDF4
import numpy as np

from ._names import PER_CYCLE, RUN_SUMMARY, STATUSES
from .io import history_attr

#: netCDF types of the per-case summaries.
_SUMMARY_TYPES = {"n_cycles": "i4", "rest_time": "f8", "rest_position": "f8",
                  "status": str, "event_limit_hit": "i1"}


def slabs(start: int, stop: int, shape: tuple[int, ...]):
    """Rows start..stop of a C-order grid of ``shape`` as rectangular pieces:
    (index tuple, first row in the block, last row + 1)."""
    strides = [int(np.prod(shape[j + 1:])) for j in range(len(shape))]
    pos = start
    while pos < stop:
        idx = np.unravel_index(pos, shape)
        left = stop - pos
        for j in range(len(shape)):
            if all(i == 0 for i in idx[j + 1:]) and strides[j] <= left:
                break
        count = min(shape[j] - int(idx[j]), left // strides[j])
        index = tuple(int(i) for i in idx[:j]) + (slice(int(idx[j]), int(idx[j]) + count),) \
            + (slice(None),) * (len(shape) - j - 1)
        n = count * strides[j]
        yield index, pos - start, pos - start + n
        pos += n


class SweepWriter:
    """Write a sweep's blocks into ``path`` (``write``), then ``finish`` it."""

    def __init__(self, path, layout, max_cycles: int, *, compression: bool = True):
        dims, shape, coords, attrs = layout
        self.path = Path(path)
        folder = self.path.resolve().parent
        if not folder.is_dir():
            raise ValueError(f"output folder {str(folder)!r} does not exist")
        fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part",
                                        dir=folder)
        os.close(fd)
        self.dims, self.shape, self.used = dims, tuple(shape), 0
        self.nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        try:
            for dim, size in zip(dims, shape):
                self.nc.createDimension(dim, size)
            self.nc.createDimension("cycle", max_cycles)
            for name, (dim, values, var_attrs) in coords.items():
                values = np.asarray(values if name != "cycle" else
                                    np.arange(max_cycles, dtype=np.int32))
                var = self.nc.createVariable(name, values.dtype, (dim,))
                var[:] = values
                var.setncatts(var_attrs)
            extra = [n for n in coords if n not in dims and n != "cycle"]
            for name in PER_CYCLE:
                self._variable(name, "f8", (*dims, "cycle"), extra, zlib=compression)
            for name, kind in _SUMMARY_TYPES.items():
                self._variable(name, kind, tuple(dims), extra)
            self.nc.setncatts(attrs | {"history": history_attr()})
        except BaseException:
            self.abandon()
            raise

    def _variable(self, name, kind, dims, extra, zlib=False):
        from ._names import attrs

        fill = np.nan if kind == "f8" else None
        var = self.nc.createVariable(name, kind, dims, fill_value=fill, zlib=zlib,
                                     complevel=1)
        var.setncatts(attrs(name) | ({"coordinates": " ".join(extra)} if extra else {}))

    def write(self, start: int, part: dict) -> None:
        """Write the summaries of the block of rows from ``start`` (``blocks.compute_chunk``)."""
        per_cycle = part["per_cycle"]
        width = per_cycle.shape[2]
        self.used = max(self.used, width)
        status = np.array(STATUSES, dtype=object)[part["status"]]
        for index, lo, hi in slabs(start, start + per_cycle.shape[1], self.shape):
            squeeze = tuple(len(range(*i.indices(n))) for i, n in zip(index, self.shape)
                            if isinstance(i, slice))
            for j, name in enumerate(PER_CYCLE):
                self.nc[name][index + (slice(0, width),)] = per_cycle[j, lo:hi].reshape(
                    *squeeze, width)
            for name in RUN_SUMMARY:
                values = status if name == "status" else part[name]
                self.nc[name][index] = values[lo:hi].reshape(squeeze)

    def finish(self, period_map: bool = False) -> Path:
        """Close the file (with the amplitude-period map computed from it, in blocks, when
        asked) and give it its name."""
        try:
            self.nc.setncattr("cycle_slots_used", np.int32(self.used))
            self.nc.close()
            if period_map:
                from .maps import append_period_map

                append_period_map(self.tmp)
            os.chmod(self.tmp, 0o666 & ~_umask())
            os.replace(self.tmp, self.path)
        except BaseException:
            self.abandon()
            raise
        return self.path

    def abandon(self) -> None:
        """Remove the temporary file (an interrupted or failed sweep leaves nothing)."""
        try:
            if self.nc.isopen():
                self.nc.close()
        except (AttributeError, RuntimeError):
            pass
        if os.path.exists(self.tmp):
            os.remove(self.tmp)


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current
