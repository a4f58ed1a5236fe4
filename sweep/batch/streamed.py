"""A sweep written into its netCDF file block by block, as the blocks finish, so that
memory does not grow with the number of cases (``sweep.run(..., output=PATH)``).

The file is the one ``io.write_netcdf`` makes of the same sweep run in memory (the same
dimensions, variables, attributes and values): ``cycle`` is an unlimited dimension that
grows to the slots some case used, and the amplitude-period map is built from the blocks
as they arrive (``maps.MapBuilder``).  The writing runs in a thread of its own while
the kernel, which holds no lock, computes the next blocks; it writes whole chunks only
(blocks are staged until a chunk is complete), so HDF5 never reads back or compresses a
chunk twice.

The file is made under a temporary name in the target folder and renamed when complete:
an interrupted sweep leaves no file under the output name, and a stale temporary file
of a killed run is never touched (each run has its own).
"""

from __future__ import annotations

import os
import queue
import threading
from pathlib import Path

import netCDF4
import numpy as np

from .._names import COMPRESSION_NAMES, DEFAULT_COMPRESSION, PER_CYCLE, RUN_SUMMARY, STATUSES, attrs
from ..io.netcdf import discard, history_attr, publish, temporary_path
from .period_map import MapBuilder, write_map

#: netCDF types of the per-case summaries.  The status is a character array (xarray
#: reads it back as strings): variable-length strings would pile up in HDF5's heap, one
#: per case, until the file is closed.
_SUMMARY_TYPES = {"n_cycles": "i4", "rest_time": "f8", "rest_position": "f8",
                  "status": "S1", "event_limit_hit": "i1"}
#: Characters of the longest status, and the name of their dimension.
STATUS_CHARS = max(len(s) for s in STATUSES)
STATUS_DIM = f"string{STATUS_CHARS}"
#: Each status code as its row of characters.
_STATUS_ROWS = netCDF4.stringtochar(np.array(STATUSES, dtype=f"S{STATUS_CHARS}"))

#: Cases per chunk of the file's variables: about one block of the sweep.
CHUNK_CASES = 4096
#: Cycle slots per chunk of the per-cycle variables (``cycle`` grows in these steps on
#: disk; a chunk past a block's last used slot is never written and reads as NaN).
CHUNK_CYCLES = 8
#: HDF5's chunk cache per variable [bytes]: whole chunks are written, so it needs to
#: hold only the chunks of one write.
CHUNK_CACHE = 4 * 1024**2
#: Blocks waiting for the writer thread at most: bounds the memory they take.
QUEUED_BLOCKS = 2

#: Compression of the per-cycle variables, by name: netCDF4's arguments.  zstd at level
#: 1 after HDF5's byte shuffle was measured as the best trade: files as small as zlib's
#: at a third of its time (``docs/benchmarks.md``, "Streamed sweeps"); zlib is for
#: readers whose HDF5 has no zstd filter.
COMPRESSIONS = {
    "zstd": {"compression": "zstd", "complevel": 1, "shuffle": True},
    "zlib": {"compression": "zlib", "complevel": 1, "shuffle": False},
    "none": {},
}
assert tuple(COMPRESSIONS) == COMPRESSION_NAMES


def compression_of(value) -> str:
    """The compression's name from ``True`` / ``False`` / ``None`` or a name, or
    ValueError naming the choices."""
    if value is True:
        return DEFAULT_COMPRESSION
    if value is False or value is None:
        return "none"
    if value not in COMPRESSIONS:
        raise ValueError(f"compression must be one of {tuple(COMPRESSIONS)} (or True / "
                         f"False), got {value!r}")
    return value


def chunk_shape(shape: tuple[int, ...], target: int = CHUNK_CASES) -> tuple[int, ...]:
    """Chunks of about ``target`` cases that follow the C order of the grid (the last
    axes whole, a run of the axis before them, one index of the axes before that), so
    that every chunk is a run of consecutive rows of the case table."""
    chunk, left = [], target
    for n in reversed(shape):
        size = max(1, min(n, left))
        chunk.append(size)
        left = max(1, left // n) if size == n else 1
    return tuple(reversed(chunk))


class ChunkStager:
    """Collects blocks of rows (in any order) until they complete chunks of the grid.

    Every chunk of ``chunk_shape`` is a run of rows ``bounds[k]`` to ``bounds[k + 1]``;
    ``add`` returns the chunks a block completes, each as (its index into the file's
    variables, its shape, its per-cycle outputs (len(PER_CYCLE), rows, slots) NaN past a
    piece's slots, its summaries)."""

    def __init__(self, shape: tuple[int, ...], chunks: tuple[int, ...]):
        self.shape, self.chunks = shape, chunks
        self.grid = tuple(-(-n // c) for n, c in zip(shape, chunks))
        extents = [np.minimum(c, n - np.arange(g) * c)
                   for n, c, g in zip(shape, chunks, self.grid)]
        rows = np.ones(1, np.int64)
        for e in extents:
            rows = np.multiply.outer(rows, e).ravel()
        self.bounds = np.concatenate(([0], np.cumsum(rows)))
        self.pending: dict[int, list] = {}
        self.filled: dict[int, int] = {}

    def add(self, start: int, part: dict) -> list:
        stop = start + len(part["n_cycles"])
        first = int(np.searchsorted(self.bounds, start, side="right")) - 1
        last = int(np.searchsorted(self.bounds, stop, side="left"))
        done = []
        for k in range(first, last):
            lo, hi = max(start, self.bounds[k]), min(stop, self.bounds[k + 1])
            rows = slice(lo - start, hi - start)
            piece = {name: value[rows] for name, value in part.items() if name != "per_cycle"}
            piece["per_cycle"] = part["per_cycle"][:, rows]
            self.pending.setdefault(k, []).append((lo - self.bounds[k], piece))
            self.filled[k] = self.filled.get(k, 0) + (hi - lo)
            if self.filled[k] == self.bounds[k + 1] - self.bounds[k]:
                del self.filled[k]
                done.append(self._assemble(k, self.pending.pop(k)))
        return done

    def _assemble(self, k: int, pieces: list):
        corner = np.unravel_index(k, self.grid)
        index = tuple(slice(int(g) * c, min((int(g) + 1) * c, n))
                      for g, c, n in zip(corner, self.chunks, self.shape))
        extents = tuple(s.stop - s.start for s in index)
        pieces.sort(key=lambda item: item[0])
        if len(pieces) == 1:
            return index, extents, pieces[0][1]["per_cycle"], pieces[0][1]
        width = max(p["per_cycle"].shape[2] for _, p in pieces)
        per_cycle = np.empty((len(PER_CYCLE), int(np.prod(extents)), width))
        for offset, p in pieces:
            block = p["per_cycle"]
            rows = slice(offset, offset + block.shape[1])
            per_cycle[:, rows, :block.shape[2]] = block
            per_cycle[:, rows, block.shape[2]:] = np.nan
        summaries = {name: np.concatenate([p[name] for _, p in pieces])
                     for name in pieces[0][1] if name != "per_cycle"}
        return index, extents, per_cycle, summaries


class SweepWriter:
    """Write a sweep's blocks into ``path`` (``write``, from any order of blocks), then
    ``finish`` it (or ``abandon`` it: nothing is left).

    Parameters
    ----------
    path : path
        The file to make.
    layout : tuple
        (dims, shape, coordinates, global attributes) of the sweep (``grid._layout``).
    compression : str
        A key of ``COMPRESSIONS`` for the per-cycle variables.
    period_map : bool
        Add the amplitude-period map (a grid with an axis other than ``case``).
    """

    def __init__(self, path, layout, *, compression: str = DEFAULT_COMPRESSION,
                 period_map: bool = False):
        dims, shape, coords, global_attrs = layout
        self.path = Path(path)
        self.dims, self.shape, self.used = dims, tuple(shape), 0
        chunks = chunk_shape(self.shape)
        self.stager = ChunkStager(self.shape, chunks)
        self.failure: BaseException | None = None
        self.stopping = False
        self.tmp = temporary_path(self.path)
        self.map = (MapBuilder(dims, shape, coords, scratch=Path(self.tmp).parent)
                    if period_map and "case" not in dims else None)
        self.nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        try:
            for dim, size in zip(dims, shape):
                self.nc.createDimension(dim, size)
            self.nc.createDimension("cycle", None)
            self.nc.createDimension(STATUS_DIM, STATUS_CHARS)
            for name, (dim, values, var_attrs) in coords.items():
                var = self.nc.createVariable(name, "i4" if name == "cycle" else
                                             np.asarray(values).dtype, (dim,))
                if name != "cycle":  # the slots used are known when the sweep ends
                    var[:] = np.asarray(values)
                var.setncatts(var_attrs)
            extra = [n for n in coords if n not in dims and n != "cycle"]
            for name in PER_CYCLE:
                self._variable(name, "f8", (*dims, "cycle"), extra,
                               (*chunks, CHUNK_CYCLES), COMPRESSIONS[compression])
            for name, kind in _SUMMARY_TYPES.items():
                if name == "status":
                    self._variable(name, kind, (*dims, STATUS_DIM), extra,
                                   (*chunks, STATUS_CHARS), {})
                    self.nc[name].setncattr("_Encoding", "utf-8")
                    self.nc[name].set_auto_chartostring(False)
                else:
                    self._variable(name, kind, tuple(dims), extra, chunks, {})
            self.nc.setncatts(global_attrs | {"history": history_attr()})
        except BaseException:
            self.nc.close()
            os.remove(self.tmp)
            raise
        self.queue: queue.Queue = queue.Queue(maxsize=QUEUED_BLOCKS)
        self.thread = threading.Thread(target=self._drain, name="sweep-writer", daemon=True)
        self.thread.start()

    def _variable(self, name, kind, dims, extra, chunks, compression):
        fill = np.nan if kind == "f8" else None
        var = self.nc.createVariable(name, kind, dims, fill_value=fill, chunksizes=chunks,
                                     **compression)
        var.set_var_chunk_cache(size=CHUNK_CACHE)
        var.setncatts(attrs(name) | ({"coordinates": " ".join(extra)} if extra else {}))

    def write(self, start: int, part: dict) -> None:
        """Hand the block of rows from ``start`` (``blocks.compute_chunk``'s summaries) to
        the writer thread; waits while ``QUEUED_BLOCKS`` are waiting already."""
        if self.failure is not None:
            raise self.failure
        self.queue.put((start, part))

    def _drain(self) -> None:
        while True:
            item = self.queue.get()
            if item is None:
                return
            if self.stopping or self.failure is not None:
                continue
            try:
                self._take(*item)
            except BaseException as err:  # noqa: BLE001 - raised again in the caller
                self.failure = err

    def _take(self, start: int, part: dict) -> None:
        self.used = max(self.used, part["per_cycle"].shape[2])
        if self.map is not None:
            self.map.add(start, part["per_cycle"])
        for index, extents, per_cycle, summaries in self.stager.add(start, part):
            width = per_cycle.shape[2]
            if width:
                for j, name in enumerate(PER_CYCLE):
                    self.nc[name][index + (slice(0, width),)] = per_cycle[j].reshape(
                        *extents, width)
            for name in RUN_SUMMARY:
                if name == "status":
                    chars = _STATUS_ROWS[summaries[name]]
                    self.nc[name][index + (slice(None),)] = chars.reshape(
                        *extents, STATUS_CHARS)
                else:
                    self.nc[name][index] = summaries[name].reshape(extents)

    def finish(self) -> Path:
        """Wait for the writer, write the cycle axis (and the map), close the file and
        give it its name."""
        try:
            self.queue.put(None)
            self.thread.join()
            if self.failure is not None:
                raise self.failure
            if self.stager.pending:
                raise RuntimeError("the sweep ended with rows missing from its file")
            # at least one slot, as in memory
            self.nc["cycle"][:] = np.arange(max(1, self.used), dtype=np.int32)
            if self.map is not None:
                write_map(self.nc, self.map.result())
            self.nc.close()
            publish(self.tmp, self.path)
        except BaseException:
            self.abandon()
            raise
        return self.path

    def abandon(self) -> None:
        """Stop the writer and remove the temporary file (an interrupted or failed sweep
        leaves nothing)."""
        self.stopping = True
        if self.thread.is_alive():
            while True:  # make room for the stop mark: the blocks waiting are dropped
                try:
                    self.queue.get_nowait()
                except queue.Empty:
                    break
            self.queue.put(None)
            self.thread.join()
        if self.map is not None:
            self.map.close()
        discard(self.nc, self.tmp)
