"""Every kind of file the package writes passes the IOOS compliance checker's CF-1.8
test without errors or warnings."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import sweep
from sweep import Params
from sweep.io import write_netcdf
from sweep.maps import with_period_map

CHECKER = shutil.which("compliance-checker")


def _files():
    forced = Params(c=0.1, ffmax=0.3, f0=1.0, omega=1.7)
    yield "simulation", sweep.simulate(Params(ffmax=0.9), 3.0, t_end=5.0)
    yield "forced simulation", sweep.simulate(forced, 0.0, t_end=5.0)
    yield "events only", sweep.simulate(Params(c=0.3), 3.0, output="events")
    yield "steady state", sweep.steady_state(Params(c=0.2, f0=1.0, omega=1.5), poincare=4)
    yield "product sweep", with_period_map(sweep.run({"x0": np.linspace(1.5, 5, 8),
                                                      "l": [0.0, 1.0]}, {"c": 0.3}))
    yield "zip sweep", with_period_map(sweep.run({"x0": [1.5, 2.0, 3.0], "c": [0.1, 0.2, 0.3]},
                                                 mode="zip"))
    yield "streamed sweep", "streamed"
    yield "response", sweep.frequency_response({"omega": np.linspace(1.0, 3.0, 6),
                                                "l": [0.0, 0.5]},
                                               {"c": 0.2, "ffmax": 0.1, "f0": 1.0},
                                               poincare=4)
    yield "periodic orbit", sweep.periodic_orbit(forced, poincare=4)
    yield "branch", sweep.continuation({"c": 0.2, "ffmax": 0.1, "f0": 1.0, "l": 0.5}, 1.5, 2.5,
                                       step=0.1, axes={"k2": [4.0, 8.0]})


@pytest.mark.skipif(CHECKER is None, reason="compliance-checker is in the test extra")
@pytest.mark.parametrize("name, ds", list(_files()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_file_kind_is_cf_clean(tmp_path, name, ds):
    if isinstance(ds, str):  # written block by block by the sweep itself
        sweep.run({"x0": np.linspace(1.5, 5, 8), "l": [0.0, 1.0]}, {"c": 0.3},
                  output=tmp_path / "file.nc", period_map=True).close()
        path = tmp_path / "file.nc"
    else:
        path = write_netcdf(ds, tmp_path / "file.nc")
    report = tmp_path / "report.json"
    subprocess.run([CHECKER, "--test=cf:1.8", "--format=json", "-o", str(report),
                    str(path)], capture_output=True, text=True, timeout=300)
    result = json.loads(report.read_text())["cf:1.8"]
    problems = [msg for level in ("high_priorities", "medium_priorities")
                for check in result[level] for msg in check["msgs"]]
    assert (result["high_count"], result["medium_count"]) == (0, 0), problems
