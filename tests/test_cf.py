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

CHECKER = shutil.which("compliance-checker")


#: Every kind of file, by a name: how to make it (called in the test, not at collection).
FILES = {
    "simulation": lambda: sweep.simulate(Params(ffmax=0.9), 3.0, t_end=5.0),
    "forced simulation": lambda: sweep.simulate(FORCED, 0.0, t_end=5.0),
    "events only": lambda: sweep.simulate(Params(c=0.3), 3.0, output="events"),
    "steady state": lambda: sweep.steady_state(Params(c=0.2, f0=1.0, omega=1.5), poincare=4),
    "product sweep": lambda: sweep.run({"x0": np.linspace(1.5, 5, 8), "l": [0.0, 1.0]},
                                       {"c": 0.3}, period_map=True),
    "zip sweep": lambda: sweep.run({"x0": [1.5, 2.0, 3.0], "c": [0.1, 0.2, 0.3]},
                                   mode="zip"),
    "streamed sweep": "streamed",
    "response": lambda: sweep.frequency_response(
        {"omega": np.linspace(1.0, 3.0, 6), "l": [0.0, 0.5]},
        {"c": 0.2, "ffmax": 0.1, "f0": 1.0}, poincare=4, lyapunov=10),
    "lyapunov": lambda: sweep.lyapunov(FORCED, periods=40, transient=10),
    "basins": lambda: sweep.basins({"k2": 8.0, "l": 0.5, "c": 0.2, "ffmax": 0.1, "f0": 1.0,
                                    "omega": 2.1},
                                   {"x0": np.linspace(-2, 2, 5), "v0": [-1.0, 0.0, 1.0]}),
    "attractors": lambda: sweep.attractor_map(
        {"k2": 8.0, "l": 0.5, "c": 0.2, "ffmax": 0.1}, {"omega": [2.0, 2.1], "f0": [0.8, 1.0]},
        {"x0": [-1.0, 0.25], "v0": [0.0, 2.0]}),
    "periodic orbit": lambda: sweep.periodic_orbit(FORCED, poincare=4),
    "branch": lambda: sweep.continuation({"c": 0.2, "ffmax": 0.1, "f0": 1.0, "l": 0.5}, 1.5,
                                         2.5, step=0.1, axes={"k2": [4.0, 8.0]}),
    "curve": lambda: _curve(),
    "curves, several": lambda: _curves(),
}
FORCED = Params(c=0.1, ffmax=0.3, f0=1.0, omega=1.7)


def _fold_branch():
    clearance = dict(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.0, f0=1.0)
    return sweep.continuation(clearance, 1.5, 2.6, step=0.02)


def _curve():
    branch = _fold_branch()
    fold = [i for i, s in enumerate(branch.special.values) if "fold" in s][0]
    return sweep.bifurcation_curve(branch, fold, "f0", 0.5, 1.2)


def _curves():
    from sweep.forced.bifurcation import curves_file, special_points

    branch = _fold_branch()
    return curves_file([sweep.bifurcation_curve(branch, i, "f0", 0.5, 1.2)
                        for i in special_points(branch, "fold")])


def write_kind(name, path):
    """Write the file of kind ``name`` to ``path``."""
    make = FILES[name]
    if make == "streamed":  # written block by block by the sweep itself
        sweep.run({"x0": np.linspace(1.5, 5, 8), "l": [0.0, 1.0]}, {"c": 0.3},
                  output=path, period_map=True).close()
        return path
    return write_netcdf(make(), path)


@pytest.mark.skipif(CHECKER is None, reason="compliance-checker is in the test extra")
@pytest.mark.parametrize("name", list(FILES))
@pytest.mark.slow
def test_every_file_kind_is_cf_clean(tmp_path, name):
    path = write_kind(name, tmp_path / "file.nc")
    report = tmp_path / "report.json"
    subprocess.run([CHECKER, "--test=cf:1.8", "--format=json", "-o", str(report),
                    str(path)], capture_output=True, text=True, timeout=300)
    result = json.loads(report.read_text())["cf:1.8"]
    problems = [msg for level in ("high_priorities", "medium_priorities")
                for check in result[level] for msg in check["msgs"]]
    warnings = [msg for check in result["low_priorities"] for msg in check["msgs"]]
    assert (result["high_count"], result["medium_count"]) == (0, 0), problems
    assert result["low_count"] == 0, warnings
