"""`sweep simulate` and the netCDF it writes: real files through netCDF4."""

import math

import numpy as np
import pytest
import xarray as xr

from sweep import Params, __version__, simulate
from sweep.cli import main
from sweep.io import open_file, read_netcdf, write_netcdf
from helpers import measures, run_command


def run_cli(*args):
    return run_command("sweep", *args)


def test_version():
    out = run_cli("--version")
    assert out.returncode == 0 and __version__ in out.stdout


def test_bare_simulate_writes_the_papers_first_case(tmp_path):
    path = tmp_path / "run.nc"
    assert main(["simulate", "-o", str(path)]) == 0
    ds = open_file(path)
    assert ds.attrs["kind"] == "simulation" and ds.attrs["source"].startswith("gapvib")
    for name in ("m", "k1", "k2", "l", "c", "ffmax", "x0", "v0", "t_end", "dt"):
        assert name in ds.attrs
    assert (ds.attrs["k1"], ds.attrs["l"], ds.attrs["x0"], ds.attrs["t_end"]) == (4, 1, 3, 30)
    assert ds.attrs["method"] == "exact" and ds.attrs["dt"] == 1e-3
    assert ds.sizes["t"] == 30001
    for name in list(ds.data_vars) + list(ds.coords):
        assert "long_name" in ds[name].attrs, name
        assert ("units" in ds[name].attrs) == measures(ds[name]), name
    np.testing.assert_allclose(ds.period.values[:8], math.pi + 0.5, rtol=1e-12)
    assert ds.event_kind.values[0] == "start_turn"
    ds.close()


def test_round_trip_is_whole(tmp_path):
    ds = simulate(Params(ffmax=0.9), 3.0)
    path = write_netcdf(ds, tmp_path / "c.nc")
    back = read_netcdf(path).load()
    assert back.attrs.pop("history").startswith("20")  # when and by what it was written
    xr.testing.assert_identical(back, ds)


def test_flags_reach_the_model(tmp_path):
    path = tmp_path / "b.nc"
    code = main(["simulate", "--c", "0.3", "--x0", "2.5", "--t-end", "10", "--dt", "0.01",
                 "--method", "rk4", "-o", str(path)])
    assert code == 0
    ds = open_file(path)
    assert ds.attrs["c"] == 0.3 and ds.attrs["method"] == "rk4" and ds.sizes["t"] == 1001
    assert ds.x.values[0] == 2.5
    ds.close()


@pytest.mark.parametrize("args,needle", [
    (["--k1", "-4"], "k1 must be >= 0"),
    (["--m", "0"], "m must be > 0"),
    (["--c", "nan"], "c must be finite"),
    (["--ffmax", "inf"], "ffmax must be finite"),
    (["--x0", "inf"], "x0 must be a finite number"),
    (["--dt", "0"], "dt must be > 0"),
    (["--dt", "-1"], "dt must be > 0"),
    (["--t-end", "-1"], "t_end must be >= 0"),
    (["--t-end", "1", "--dt", "2"], "dt must be <= t_end"),
    (["--method", "rk4", "--dt", "1.5"], "rk4 stability bound"),
    (["--method", "euler"], "invalid choice: 'euler'"),
    (["--k1", "stiff"], "invalid float value: 'stiff'"),
    (["--t-end", "3.5e6"], "3.5e+09 samples"),
    (["--x0", "1e300", "--k1", "1e300"], "leaves double precision"),
    (["--x0", "1e200", "--k1", "1e200", "--events-only"], "leaves double precision"),
])
@pytest.mark.slow
def test_bad_input_is_one_line_exit_2_and_no_file(tmp_path, args, needle):
    path = tmp_path / "bad.nc"
    out = run_cli("simulate", *args, "-o", str(path))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert "Traceback" not in out.stderr
    assert not path.exists() and list(tmp_path.iterdir()) == []


def test_a_run_too_long_to_store_can_give_its_events_only(tmp_path):
    path = tmp_path / "long.nc"
    code = main(["simulate", "--x0", "1.000001", "--t-end", "3.5e6", "--events-only",
                 "-o", str(path)])
    assert code == 0
    ds = open_file(path)
    assert "t" not in ds.dims and ds.sizes["event"] == 21
    assert int(ds.n_cycles) == 3
    # graze: period ~ 1e6 + pi, eq. 8 with vmax = 2e-6
    np.testing.assert_allclose(ds.period.values[:3], math.pi + 2 / 2e-6, rtol=1e-9)
    ds.close()


@pytest.mark.parametrize("bad,message", [
    (dict(x0=math.nan), "x0 must be a finite number"),
    (dict(v0="fast"), "v0 must be a finite number"),
    (dict(method="euler"), "method must be one of"),
    (dict(output="movie"), "output must be one of"),
])
def test_simulate_api_refuses_bad_arguments(bad, message):
    kwargs = dict(x0=3.0) | bad
    with pytest.raises(ValueError, match=message):
        simulate(Params(), **kwargs)


def test_write_is_atomic_on_failure(tmp_path, monkeypatch):
    ds = simulate(Params(), 3.0, t_end=1.0)
    target = tmp_path / "run.nc"

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(KeyboardInterrupt):
        write_netcdf(ds, target)
    assert list(tmp_path.iterdir()) == []


def test_read_refuses_foreign_files(tmp_path):
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"x": ("t", np.zeros(3))}).to_netcdf(foreign)
    with pytest.raises(ValueError, match="was not written by gapvib"):
        read_netcdf(foreign)
    text = tmp_path / "text.nc"
    text.write_text("not netcdf")
    with pytest.raises(ValueError, match="not a readable netCDF file"):
        read_netcdf(text)


def test_last_sample_is_t_end_when_dt_does_not_divide_it():
    ds = simulate(Params(), 3.0, t_end=1.0, dt=0.3)
    np.testing.assert_allclose(ds.t.values, [0, 0.3, 0.6, 0.9, 1.0], rtol=0, atol=1e-15)
    # and the sample there is the exact state at t_end
    full = simulate(Params(), 3.0, t_end=1.0, dt=0.1)
    assert ds.x.values[-1] == pytest.approx(full.x.values[-1], abs=1e-14)


def test_written_files_get_the_usual_permissions(tmp_path):
    import os
    import stat

    path = write_netcdf(simulate(Params(), 3.0, t_end=1.0), tmp_path / "run.nc")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o666 & ~umask


@pytest.mark.parametrize("ffmax, t_end", [(0.2, 10.0), (0.6, 30.0), (0.0, 7.3)])
def test_the_summary_line_says_what_the_cycle_axis_holds(tmp_path, capsys, ffmax, t_end):
    out = tmp_path / "run.nc"
    assert main(["simulate", "--c", "0.1", "--ffmax", str(ffmax), "--x0", "3", "--t-end",
                 str(t_end), "-o", str(out)]) == 0
    line = capsys.readouterr().err.strip().splitlines()[-1]
    with open_file(out) as ds:
        complete = int(np.isfinite(ds.period.values).sum())
        slots = ds.sizes["cycle"]
        assert int(ds.n_cycles) == complete
    assert f"{complete} cycles" in line, line
    if slots != complete:
        assert f"{slots} maxima on the cycle axis" in line, line
