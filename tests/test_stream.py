"""Sweeps streamed into their file block by block make the file that the same sweep run
in memory and written makes (dimensions, variables, attributes, values); the map is
built from the blocks; the file is atomic (nothing under its name when interrupted or
killed) and a stale temporary file of another run is left alone."""

import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest
import xarray as xr

import sweep
from sweep.io import write_netcdf
from sweep._names import PER_CYCLE
from sweep.batch.period_map import PAIR_BUDGET, MapBuilder
from sweep.batch.streamed import ChunkStager, chunk_shape


def _read(path):
    """A file as plain xarray reads it, without the attribute that records the command."""
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    assert ds.attrs.pop("history")
    return ds


def _same_file(tmp_path, axes, params=None, **kwargs):
    """The streamed file and the in-memory sweep written, read back alike."""
    in_memory = sweep.run(axes, params, period_map=True, **kwargs)
    write_netcdf(in_memory, tmp_path / "memory.nc")
    sweep.run(axes, params, period_map=True, output=tmp_path / "stream.nc",
              **kwargs).close()
    a, b = _read(tmp_path / "memory.nc"), _read(tmp_path / "stream.nc")
    xr.testing.assert_identical(a, b)
    for name in a.variables:  # identical compares values: the dtypes too
        assert a[name].dtype == b[name].dtype, name
    return in_memory, b


@pytest.mark.parametrize("compression", [True, False, "zlib"])
def test_a_streamed_grid_is_the_in_memory_file(tmp_path, compression):
    axes = {"x0": np.linspace(1.5, 5, 25), "l": [0.0, 0.5, 1.0], "c": [0.05, 0.3]}
    in_memory, streamed = _same_file(tmp_path, axes, {"ffmax": 0.05}, chunk=17,
                                     compression=compression)
    # the cycle axis holds the slots some case used, never max_cycles of NaN
    assert streamed.sizes["cycle"] == in_memory.sizes["cycle"] < 100
    assert np.isfinite(streamed.amplitude.isel(cycle=-1)).any()
    assert "map_period" in streamed and streamed.status.dtype == object
    with netCDF4.Dataset(tmp_path / "stream.nc") as nc:
        filters = nc["period"].filters()
        want = {True: "zstd", "zlib": "zlib", False: None}[compression]
        assert [k for k in ("zstd", "zlib") if filters[k]] == ([want] if want else [])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["memory.nc", "stream.nc"]


def test_a_streamed_list_of_cases_is_the_in_memory_file(tmp_path):
    axes = {"x0": np.linspace(1.5, 5, 40), "c": np.linspace(0.05, 0.3, 40)}
    _, streamed = _same_file(tmp_path, axes, mode="zip", chunk=9)
    assert "map_period" not in streamed and streamed.sizes["case"] == 40


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.slow
def test_streamed_grids_on_random_scenes_are_the_in_memory_files(tmp_path, seed):
    # axes in any order (x0 first, last or absent), asymmetric springs, friction on
    # and off, undamped cases that reach the cycle limit, blocks of any size
    rng = np.random.default_rng(seed)
    pool = {"x0": np.sort(rng.uniform(0.5, 4.0, rng.integers(3, 30))),
            "k2": rng.uniform(0.5, 12.0, rng.integers(1, 4)),
            "c": np.r_[0.0, rng.uniform(0.0, 0.4, rng.integers(0, 3))],
            "ffmax": np.r_[0.0, rng.uniform(0.0, 0.3, rng.integers(0, 2))],
            "l": rng.uniform(0.0, 1.5, rng.integers(1, 3))}
    names = list(rng.permutation(list(pool)))[:rng.integers(2, 5)]
    axes = {name: pool[name] for name in names}
    params = {"k1": float(rng.uniform(0.5, 12.0)), "m": float(rng.uniform(0.5, 2.0))}
    max_cycles = int(rng.integers(3, 40))
    _same_file(tmp_path, axes, params, chunk=int(rng.integers(1, 60)),
               max_cycles=max_cycles, t_end=float(rng.uniform(5.0, 40.0)))


@pytest.mark.parametrize("shape", [(3, 4, 5), (7,), (2, 1, 9, 3), (5, 3000), (3, 2, 5000)])
def test_the_chunks_are_runs_of_rows_and_blocks_in_any_order_complete_each_once(shape):
    chunks = chunk_shape(shape, target=40)
    stager = ChunkStager(shape, chunks)
    n = int(np.prod(shape))
    assert stager.bounds[0] == 0 and stager.bounds[-1] == n
    rng = np.random.default_rng(len(shape))
    cuts = np.unique(np.r_[0, rng.integers(0, n, 12), n])
    blocks = list(zip(cuts[:-1], cuts[1:]))
    rng.shuffle(blocks)
    seen = np.zeros(shape, int)
    rows = np.arange(n, dtype=float).reshape(shape)
    for start, stop in blocks:
        width = int(rng.integers(0, 4))
        part = {"n_cycles": np.arange(start, stop),
                "per_cycle": np.broadcast_to(np.arange(start, stop, dtype=float)[None, :, None],
                                             (8, stop - start, width)).copy()}
        for index, extents, per_cycle, summaries in stager.add(int(start), part):
            seen[index] += 1
            # every row lands where the grid has it
            np.testing.assert_array_equal(summaries["n_cycles"].reshape(extents),
                                          rows[index])
            if per_cycle.shape[2]:
                got = per_cycle[0].reshape(*extents, -1)
                finite = np.isfinite(got)
                np.testing.assert_array_equal(
                    got[finite], np.broadcast_to(rows[index][..., None], got.shape)[finite])
    assert (seen == 1).all() and not stager.pending


@pytest.mark.parametrize("order", ["in order", "shuffled"])
def test_the_map_from_spilled_pairs_equals_the_map_from_pairs_kept(tmp_path, order):
    # past its budget the builder writes the pairs to scratch files by groups of
    # combinations; blocks may come in any order (Dask): one map either way
    axes = {"x0": np.linspace(1.5, 5, 30), "l": [0.5, 1.0], "c": [0.0, 0.1, 0.2]}
    ds = sweep.run(axes, {"ffmax": 0.05}, chunk=7)
    expected = sweep.period_map(ds)
    dims, shape = list(axes), [len(v) for v in axes.values()]
    coords = {name: (name, np.asarray(v), dict(ds[name].attrs)) for name, v in axes.items()}
    per_cycle = np.stack([ds[name].values.reshape(-1, ds.sizes["cycle"])
                          for name in PER_CYCLE])
    starts = list(range(0, per_cycle.shape[1], 11))
    if order == "shuffled":
        np.random.default_rng(3).shuffle(starts)
    for budget in (PAIR_BUDGET, 1):
        builder = MapBuilder(dims, shape, coords, scratch=tmp_path, budget=budget)
        for start in starts:
            builder.add(start, per_cycle[:, start:start + 11])
        assert (builder.spilled is not None) == (budget == 1)
        xr.testing.assert_identical(builder.result(), expected)
    # the scratch files have no names: nothing is left in the folder
    assert list(tmp_path.iterdir()) == []


def test_a_streamed_sweep_whose_pairs_spill_is_the_in_memory_file(tmp_path, monkeypatch):
    monkeypatch.setattr(MapBuilder.__init__, "__defaults__", (None, 1))  # a one-byte budget
    axes = {"x0": np.linspace(1.5, 5, 30), "l": [0.5, 1.0], "c": [0.0, 0.2]}
    _same_file(tmp_path, axes, chunk=13)


@pytest.mark.parametrize("budget", [PAIR_BUDGET, 1])
def test_a_streamed_grid_where_no_cycle_has_a_period_is_the_in_memory_file(tmp_path,
                                                                          monkeypatch,
                                                                          budget):
    # too short a run for any case to come back to a maximum: a map of NaN on no axis
    monkeypatch.setattr(MapBuilder.__init__, "__defaults__", (None, budget))
    _, streamed = _same_file(tmp_path, {"x0": [2.0, 3.0], "c": [0.0, 0.1]}, t_end=0.5)
    assert streamed.sizes["map_amplitude"] == 0


def test_the_map_in_memory_is_the_map_of_the_sweep():
    axes = {"x0": np.linspace(1.5, 5, 30), "c": [0.0, 0.2]}
    ds = sweep.run(axes, period_map=True)
    xr.testing.assert_identical(ds.map_period, sweep.period_map(sweep.run(axes)))
    cases = {"x0": [2.0, 3.0], "c": [0.0, 0.2]}
    assert "map_period" not in sweep.run(cases, mode="zip", period_map=True)


def test_a_bad_compression_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="compression must be one of"):
        sweep.run({"x0": [2.0]}, output=tmp_path / "a.nc", compression="lz77")
    assert list(tmp_path.iterdir()) == []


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


@pytest.mark.slow
def test_sigterm_ends_a_million_case_map_within_a_second(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("[params]\nffmax = 0.01\n[sweep]\n"
                   "x0 = {start = 1.5, stop = 5.0, num = 1000}\n"
                   "c = {start = 0.0, stop = 0.2, num = 1000}\n[run]\nt_end = 200.0\n")
    small = tmp_path / "small.toml"
    small.write_text("[sweep]\nx0 = [2.0, 3.0]\n")
    command = [sys.executable, "-m", "sweep.cli", "map", "--quiet"]
    # the kernels compiled and cached first: the interrupt lands in the sweep
    subprocess.run([*command, str(small), "-o", str(tmp_path / "small.nc")], check=True,
                   capture_output=True, timeout=900)
    out = tmp_path / "big.nc"
    proc = subprocess.Popen([*command, str(big), "-o", str(out)], stderr=subprocess.PIPE,
                            text=True)
    # the sweep has begun when its file is started (on a loaded machine the imports
    # alone can take seconds); two seconds later the kernel is running
    deadline = time.perf_counter() + 120.0
    while not list(tmp_path.glob(".big.nc.*.part")) and time.perf_counter() < deadline:
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    time.sleep(2.0)
    assert proc.poll() is None, proc.stderr.read()  # still running two seconds in
    proc.send_signal(signal.SIGTERM)
    sent = time.perf_counter()
    proc.wait(timeout=30)
    assert time.perf_counter() - sent < 1.0
    assert proc.returncode == 143 and "interrupted" in proc.stderr.read()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.toml", "small.nc",
                                                          "small.toml"]


@pytest.mark.parametrize("seed", range(4))
def test_the_maps_interpolant_is_scipys_pchip(seed):
    # the map's own PCHIP (no scipy.interpolate at start-up) against scipy's, on
    # random, monotone and oscillating data with ties of slope and 2 to 40 points
    from scipy.interpolate import PchipInterpolator

    from sweep.batch.period_map import pchip

    rng = np.random.default_rng(seed)
    for k in range(60):
        x = np.unique(rng.uniform(0.0, 10.0, rng.integers(2, 40)))
        if x.size < 2:
            continue
        y = [rng.normal(size=x.size), np.cumsum(rng.uniform(0.0, 1.0, x.size)),
             np.sin(x), np.round(rng.normal(size=x.size))][k % 4]
        at = np.linspace(-1.0, 11.0, 400)
        expected = PchipInterpolator(x, y, extrapolate=False)(at)
        got = pchip(x, y, at)
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)
