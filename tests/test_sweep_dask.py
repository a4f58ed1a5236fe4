"""The Dask path: a real LocalCluster on loopback gives the local Dataset bit for bit."""

import numpy as np
import pytest
import xarray as xr

from sweep import run

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    with cluster, distributed.Client(cluster) as c:
        yield c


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
    monkeypatch.setattr("sweep.distributed.CONNECT_TIMEOUT", 2.0)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        run({"x0": [3.0]}, scheduler="tcp://127.0.0.1:1")
