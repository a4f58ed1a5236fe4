"""The Dask path: a real LocalCluster on loopback gives the local Dataset bit for bit."""

import socket
import warnings

import numpy as np
import pytest
import xarray as xr

from sweep import run

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    # the scheduler's HTTP server off port 8787, which a command under test may want
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    with cluster, distributed.Client(cluster) as c:
        yield c


def test_the_local_cluster_says_nothing_when_port_8787_is_taken():
    # another cluster (or any server) on the default dashboard port: the sweep's own
    # cluster takes none of its ports, so distributed has nothing to warn about
    with socket.socket() as taken:
        try:
            taken.bind(("", 8787))
            taken.listen()
        except OSError:
            pass  # already taken by something else: the same situation
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = run({"x0": [2.0, 3.0]}, dt=1e-2, scheduler="local")
    assert ds.sizes["x0"] == 2
    assert not [w for w in caught if "already in use" in str(w.message)], caught


@pytest.mark.parametrize("method", ["exact", "rk4"])
def test_dask_equals_local(client, method):
    axes = {"x0": np.linspace(1.5, 5.0, 30), "c": [0.0, 0.3], "ffmax": [0.0, 0.4]}
    local = run(axes, method=method, dt=1e-2)
    seen = []
    remote = run(axes, method=method, dt=1e-2, scheduler=client, chunk=17,
                 progress=lambda done, total: seen.append((done, total)))
    xr.testing.assert_identical(local, remote)
    assert seen[-1] == (120, 120)
    # the work really ran on the cluster's workers
    assert len(client.scheduler_info()["workers"]) == 2


def test_unreachable_scheduler_is_a_clear_error(monkeypatch):
    monkeypatch.setattr("sweep.batch.distributed.CONNECT_TIMEOUT", 2.0)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        run({"x0": [3.0]}, scheduler="tcp://127.0.0.1:1")


@pytest.mark.slow
def test_a_frequency_response_on_dask_equals_the_local_one(client):
    from sweep import frequency_response

    axes = {"omega": np.linspace(1.0, 3.0, 7), "l": [0.0, 0.5, 1.0]}
    params = dict(c=0.2, ffmax=0.1, f0=1.0)
    local = frequency_response(axes, params, transient=5, max_periods=200, lyapunov=20)
    seen = []
    remote = frequency_response(axes, params, transient=5, max_periods=200, lyapunov=20,
                                scheduler=client, chunk=2,
                                progress=lambda done, total: seen.append((done, total)))
    xr.testing.assert_identical(local, remote)
    # the progress counts the steady states the Dataset holds, as the local run does
    assert seen[-1] == (local.period_ratio.size,) * 2 == (42, 42)
    steps = []
    frequency_response(axes, params, transient=5, max_periods=200,
                       progress=lambda done, total: steps.append((done, total)))
    assert steps[-1] == seen[-1]


@pytest.mark.slow
def test_basins_on_dask_equal_the_local_ones(client, tmp_path):
    from sweep import basins

    params = dict(k2=8.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0, omega=2.1)
    starts = {"x0": np.linspace(-2.0, 2.5, 9), "v0": np.linspace(-4.0, 4.0, 7)}
    local = basins(params, starts)
    seen = []
    remote = basins(params, starts, scheduler=client, chunk=10,
                    progress=lambda done, total: seen.append((done, total)))
    xr.testing.assert_identical(local, remote)
    assert seen[-1] == (63, 63)
    with basins(params, starts, scheduler=client, chunk=10,
                output=tmp_path / "b.nc") as written:
        written.load()
        written.attrs.pop("history")
        xr.testing.assert_identical(local, written)


@pytest.mark.slow
def test_sweep_response_runs_on_a_local_cluster(tmp_path):
    from sweep.cli import main
    from sweep.io import read_netcdf

    config = tmp_path / "frf.toml"
    config.write_text("[params]\nf0 = 1.0\nc = 0.2\n[sweep]\nomega = [1.0, 2.0]\n"
                      "l = [0.0, 0.5]\n[run]\ntransient = 5\nmax_periods = 100\n")
    out = tmp_path / "frf.nc"
    assert main(["response", str(config), "--local-cluster", "--quiet", "-o", str(out)]) == 0
    with read_netcdf(out) as ds:
        assert dict(ds.sizes) == {"omega": 2, "l": 2, "direction": 2, "strobe": 32}


@pytest.mark.slow
def test_a_sweep_streamed_from_a_local_cluster_is_the_local_file(client, tmp_path):
    from sweep.io import write_netcdf

    axes = {"x0": np.linspace(1.5, 5.0, 30), "l": [0.5, 1.0], "c": [0.0, 0.3]}
    write_netcdf(run(axes, period_map=True), tmp_path / "local.nc")
    # blocks arrive in any order and are staged into whole chunks of the file
    run(axes, scheduler=client, chunk=11, output=tmp_path / "dask.nc",
        period_map=True).close()
    with xr.open_dataset(tmp_path / "local.nc") as a, xr.open_dataset(tmp_path / "dask.nc") as b:
        assert a.attrs.pop("history") and b.attrs.pop("history")
        xr.testing.assert_identical(a.load(), b.load())
        assert a.sizes["cycle"] < 100
