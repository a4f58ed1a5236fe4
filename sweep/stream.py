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
from pathlib import Path

import netCDF4
import numpy as np

from ._names import PER_CYCLE, RUN_SUMMARY, STATUSES
from .io import history_attr, publish, temporary_path

#: netCDF types of the per-case summaries.  The status is a character array (xarray
#: reads it back as strings): variable-length strings would pile up in HDF5's heap, one
#: per case, until the file is closed.
_SUMMARY_TYPES = {"n_cycles": "i4", "rest_time": "f8", "rest_position": "f8",
                  "status": "S1", "event_limit_hit": "i1"}
#: Characters of the longest status.
_STATUS_CHARS = max(len(s) for s in STATUSES)


#: Cases per chunk of the file's variables: about one block of the sweep, so that a block
#: writes whole chunks and HDF5 keeps few of them in its cache.
CHUNK_CASES = 4096
#: HDF5's chunk cache per variable [bytes]: bounds the memory a streamed file takes.
CHUNK_CACHE = 4 * 1024**2


def chunk_shape(shape: tuple[int, ...], target: int = CHUNK_CASES) -> tuple[int, ...]:
    """Chunks of about ``target`` cases that follow the C order of the grid (the last
    axes whole, a run of the axis before them)."""
    chunk, left = [], target
    for n in reversed(shape):
        size = max(1, min(n, left))
        chunk.append(size)
        left = max(1, left // n) if size == n else 1
    return tuple(reversed(chunk))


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
        self.tmp = temporary_path(self.path)
        self.dims, self.shape, self.used = dims, tuple(shape), 0
        self.nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        try:
            for dim, size in zip(dims, shape):
                self.nc.createDimension(dim, size)
            self.nc.createDimension("cycle", max_cycles)
            self.nc.createDimension(f"string{_STATUS_CHARS}", _STATUS_CHARS)
            for name, (dim, values, var_attrs) in coords.items():
                values = np.asarray(values if name != "cycle" else
                                    np.arange(max_cycles, dtype=np.int32))
                var = self.nc.createVariable(name, values.dtype, (dim,))
                var[:] = values
                var.setncatts(var_attrs)
            extra = [n for n in coords if n not in dims and n != "cycle"]
            chunks = chunk_shape(self.shape)
            for name in PER_CYCLE:
                self._variable(name, "f8", (*dims, "cycle"), extra, zlib=compression,
                               chunks=(*chunks, max_cycles))
            for name, kind in _SUMMARY_TYPES.items():
                if name == "status":
                    self._variable(name, kind, (*dims, f"string{_STATUS_CHARS}"), extra,
                                   chunks=(*chunks, _STATUS_CHARS))
                    self.nc[name].setncattr("_Encoding", "utf-8")
                    self.nc[name].set_auto_chartostring(False)
                else:
                    self._variable(name, kind, tuple(dims), extra, chunks=chunks)
            self.nc.setncatts(attrs | {"history": history_attr()})
        except BaseException:
            self.abandon()
            raise

    def _variable(self, name, kind, dims, extra, zlib=False, chunks=None):
        from ._names import attrs

        fill = np.nan if kind == "f8" else None
        var = self.nc.createVariable(name, kind, dims, fill_value=fill, zlib=zlib,
                                     complevel=1, chunksizes=chunks)
        var.set_var_chunk_cache(size=CHUNK_CACHE)
        var.setncatts(attrs(name) | ({"coordinates": " ".join(extra)} if extra else {}))

    def write(self, start: int, part: dict) -> None:
        """Write the summaries of the block of rows from ``start`` (``blocks.compute_chunk``)."""
        per_cycle = part["per_cycle"]
        width = per_cycle.shape[2]
        self.used = max(self.used, width)
        status = np.array(STATUSES, dtype=f"S{_STATUS_CHARS}")[part["status"]]
        for index, lo, hi in slabs(start, start + per_cycle.shape[1], self.shape):
            squeeze = tuple(len(range(*i.indices(n))) for i, n in zip(index, self.shape)
                            if isinstance(i, slice))
            for j, name in enumerate(PER_CYCLE):
                self.nc[name][index + (slice(0, width),)] = per_cycle[j, lo:hi].reshape(
                    *squeeze, width)
            for name in RUN_SUMMARY:
                if name == "status":
                    chars = netCDF4.stringtochar(status[lo:hi])
                    self.nc[name][index + (slice(None),)] = chars.reshape(
                        *squeeze, _STATUS_CHARS)
                else:
                    self.nc[name][index] = part[name][lo:hi].reshape(squeeze)

    def finish(self, period_map: bool = False) -> Path:
        """Close the file (with the amplitude-period map computed from it, in blocks, when
        asked) and give it its name."""
        try:
            self.nc.setncattr("cycle_slots_used", np.int32(self.used))
            self.nc.close()
            if period_map:
                from .maps import append_period_map

                append_period_map(self.tmp)
            publish(self.tmp, self.path)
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
