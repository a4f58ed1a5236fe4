"""Sweeps streamed into their file block by block equal the in-memory ones; the file is
atomic (nothing under its name when interrupted) and a stale temporary file of another
run is left alone."""

import numpy as np
import pytest
import xarray as xr

import sweep
from sweep.maps import with_period_map
from sweep.stream import slabs


def _comparable(streamed, in_memory):
    """The streamed file as the in-memory result: its cycle slots cut to the same
    length, the attributes only a file has set aside."""
    streamed = streamed.load()
    assert streamed.attrs.pop("cycle_slots_used") == in_memory.sizes["cycle"]
    assert streamed.attrs.pop("history")
    return streamed.isel(cycle=slice(0, in_memory.sizes["cycle"]))


@pytest.mark.parametrize("shape, start, stop", [((3, 4, 5), 0, 60), ((3, 4, 5), 7, 33),
                                                ((3, 4, 5), 13, 14), ((7,), 2, 6),
                                                ((2, 1, 9, 3), 5, 50)])
def test_slabs_cover_a_block_of_rows_once_each(shape, start, stop):
    seen = np.zeros(shape, int)
    rows = []
    for index, lo, hi in slabs(start, stop, shape):
        seen[index] += 1
        rows.append((lo, hi))
    assert (seen.ravel()[start:stop] == 1).all() and seen.sum() == stop - start
    assert rows[0][0] == 0 and rows[-1][1] == stop - start  # in order, contiguous
    assert all(a[1] == b[0] for a, b in zip(rows, rows[1:]))


@pytest.mark.parametrize("compression", [True, False])
def test_a_streamed_grid_equals_the_in_memory_one(tmp_path, compression):
    axes = {"x0": np.linspace(1.5, 5, 25), "l": [0.0, 0.5, 1.0], "c": [0.05, 0.3]}
    in_memory = with_period_map(sweep.run(axes, {"ffmax": 0.05}, chunk=17))
    path = tmp_path / "grid.nc"
    streamed = sweep.run(axes, {"ffmax": 0.05}, chunk=17, output=path, period_map=True,
                         compression=compression)
    assert streamed.period.encoding["source"] == str(path)  # opened from the file
    xr.testing.assert_identical(_comparable(streamed, in_memory), in_memory)
    assert streamed.period.encoding.get("zlib", False) == compression
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.nc"]


def test_a_streamed_list_of_cases_equals_the_in_memory_one(tmp_path):
    axes = {"x0": np.linspace(1.5, 5, 40), "c": np.linspace(0.05, 0.3, 40)}
    in_memory = sweep.run(axes, mode="zip", chunk=9)
    streamed = sweep.run(axes, mode="zip", chunk=9, output=tmp_path / "cases.nc")
    xr.testing.assert_identical(_comparable(streamed, in_memory), in_memory)


def test_an_interrupted_streamed_sweep_leaves_no_file(tmp_path):
    def interrupt(done, total):
        if done > 0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run({"x0": np.linspace(1.5, 5, 200)}, chunk=10, progress=interrupt,
                  output=tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_a_stale_temporary_file_is_left_alone(tmp_path):
    stale = tmp_path / ".out.nc.abc123.part"  # as a killed run leaves it
    stale.write_bytes(b"half a file")
    ds = sweep.run({"x0": [2.0, 3.0]}, output=tmp_path / "out.nc")
    assert stale.read_bytes() == b"half a file"
    assert ds.sizes["x0"] == 2 and sorted(p.name for p in tmp_path.iterdir()) == [
        ".out.nc.abc123.part", "out.nc"]


def test_the_period_map_is_computed_one_slice_at_a_time(tmp_path):
    # the same map from the lazily opened file as from memory
    axes = {"x0": np.linspace(1.5, 5, 30), "l": [0.5, 1.0]}
    in_memory = sweep.run(axes)
    streamed = sweep.run(axes, output=tmp_path / "m.nc")
    xr.testing.assert_identical(sweep.period_map(streamed), sweep.period_map(in_memory))
