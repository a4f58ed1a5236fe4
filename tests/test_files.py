"""Every kind of file reads right with plain ``xarray.open_dataset``: histories on a float
time axis ``t`` that selects by seconds, flags as small integers without NaN, no
number where no result exists, one dtype for every string; and the readers of this
package read files whose time axis was written against an epoch, as older files are."""

import math

import numpy as np
import pytest
import xarray as xr

import identify
import sweep.cli
import sweep
from sweep import Params
from sweep.io import open_file, write_netcdf
from test_cf import FILES, write_kind

HISTORIES = ("simulation", "forced simulation", "steady state", "periodic orbit")


@pytest.mark.parametrize("name", HISTORIES)
def test_a_history_reads_in_float_seconds_and_selects_by_them(tmp_path, name):
    path = write_kind(name, tmp_path / "run.nc")
    with xr.open_dataset(path) as ds:
        assert ds.t.dtype == np.float64 and "time" not in ds.variables
        assert ds.t.attrs == {"units": "s", "long_name": "time from the start"}
        dt = float(ds.attrs["dt"])
        t = float(ds.t[len(ds.t) // 2])
        # a float selects the sample, exactly and to the nearest
        assert float(ds.sel(t=t).t) == t
        assert float(ds.sel(t=t + 0.3 * dt, method="nearest").t) == t
        # the seconds are the grid k dt, as a CSV written from them would hold
        steps = np.diff(ds.t.values[:-1])
        np.testing.assert_allclose(steps, dt, rtol=1e-9)


@pytest.mark.parametrize("name", list(FILES))
def test_every_string_reads_back_as_one_dtype_and_no_flag_as_a_float(tmp_path, name):
    path = write_kind(name, tmp_path / "f.nc")
    with xr.open_dataset(path) as ds:
        strings = [v for v in ds.variables if ds[v].dtype.kind in "OUS"]
        assert all(ds[v].dtype == object for v in strings), {v: ds[v].dtype for v in strings}
        for flag in ("stable", "family", "newton_iterations", "event_limit_hit"):
            if flag in ds:
                assert ds[flag].dtype.kind == "i", (flag, ds[flag].dtype)
        if name == "zip sweep" or "sweep" in name:
            assert ds.status.dtype == object


@pytest.mark.parametrize("name", list(FILES))
def test_xarray_labels_every_axis_on_one_line_and_words_without_units(tmp_path, name):
    """xarray's own plots label an axis "long name [units]", wrapped past 30 characters
    (a default figure then cuts the second line): every coordinate's label fits one line,
    and no string or index carries units (a title would read "direction = down [1]")."""
    from xarray.plot.utils import label_from_attrs

    path = write_kind(name, tmp_path / "f.nc")
    with xr.open_dataset(path) as ds:
        for coord in ds.coords:
            assert "\n" not in label_from_attrs(ds[coord]), (coord, ds[coord].attrs)
        for var in ds.variables:
            if ds[var].dtype.kind in "OUS" or var in ("cycle", "event", "case", "point",
                                                      "curve", "multiplier", "exponent"):
                assert "units" not in ds[var].attrs, (var, ds[var].attrs)


def test_branch_flags_are_integers_padded_by_their_own_value(tmp_path):
    path = write_kind("branch", tmp_path / "b.nc")
    with xr.open_dataset(path) as ds:
        for flag in ("stable", "family"):
            values = ds[flag].values
            assert values.dtype == np.int8
            assert list(ds[flag].attrs["flag_values"]) == [-1, 0, 1]
            for b, n in enumerate(ds.points.values):  # -1 exactly past each branch's end
                assert set(values[b, :n]) <= {0, 1} and (values[b, n:] == -1).all()
        assert ds.newton_iterations.dtype == np.int32


def test_a_response_step_without_a_steady_state_holds_no_numbers(tmp_path):
    # max_periods too short to settle: no steady state anywhere
    ds = sweep.frequency_response({"omega": [0.5, 1.0]}, {"l": 1.0, "f0": 1.0, "c": 0.02},
                                  transient=2, max_periods=4)
    path = write_netcdf(ds, tmp_path / "r.nc")
    with xr.open_dataset(path) as read:
        assert np.isnan(read.period_ratio).all()
        for name in ("amplitude", "x_max", "x_min", "penetration_1", "penetration_2",
                     "stick_fraction", "turns_per_period"):
            assert np.isnan(read[name]).all(), name
        assert (read.periods_run == 4).all()


def test_a_steady_state_file_names_its_start_and_its_orbit_and_has_no_empty_cycles(tmp_path):
    params = Params(c=0.2, f0=1.0, omega=1.5)
    ds = sweep.steady_state(params, 0.3, -0.1)
    path = write_netcdf(ds, tmp_path / "s.nc")
    with xr.open_dataset(path) as read:
        assert "cycle" not in read.dims and "n_cycles" not in read and "status" not in read
        assert (read.attrs["start_x0"], read.attrs["start_v0"]) == (0.3, -0.1)
        assert "x0" not in read.attrs and "steady_x0" not in read.attrs
        # the orbit's state is where its written period starts
        assert float(read.orbit_x0) == read.x.values[0]
        assert float(read.orbit_v0) == read.v.values[0]
        assert math.isfinite(float(read.steady_amplitude))


def _as_older_file(path, old):
    """The file at ``path`` rewritten as older files of this package are: its time axis
    named ``time`` in seconds since 1970-01-01, written as CF dates."""
    with xr.open_dataset(path) as ds:
        ds = ds.load().rename({"t": "time"})
    ds["time"].attrs = {"units": "seconds since 1970-01-01 00:00:00",
                        "long_name": "time since the start of the run",
                        "standard_name": "time", "calendar": "proleptic_gregorian"}
    ds.to_netcdf(old, encoding={"time": {"_FillValue": None}})
    return ds


def test_the_readers_read_a_history_written_against_an_epoch(tmp_path):
    from sweep.plot import time_history

    new = write_kind("simulation", tmp_path / "new.nc")
    old = tmp_path / "old.nc"
    _as_older_file(new, old)
    with open_file(new) as a, open_file(old) as b:
        xr.testing.assert_identical(a.load(), b.load())
        assert "t" in b.dims and b.t.dtype == np.float64
        time_history(b)
    # identify reads it in seconds from its first sample
    record_new, record_old = identify.load(new), identify.load(old)
    np.testing.assert_array_equal(record_new.t, record_old.t)
    assert sweep.cli.main(["plot", str(old), "-o", str(tmp_path / "old.png")]) == 0


def test_identify_reads_a_logger_time_axis_against_an_epoch_from_its_first_sample(tmp_path):
    new = write_kind("simulation", tmp_path / "new.nc")
    with xr.open_dataset(new) as ds:
        ds = ds.load()
    # a logger's axis: seconds since midnight of its day, starting at 10:00
    start = 36000.0
    logged = ds.assign_coords(t=ds.t.values + start).rename({"t": "time"})
    logged["time"].attrs = {"units": "seconds since 2026-12-18 00:00:00"}
    path = tmp_path / "logged.nc"
    logged.to_netcdf(path)
    record = identify.load(path, time="time")
    np.testing.assert_allclose(record.t, ds.t.values, rtol=0, atol=1e-9)
