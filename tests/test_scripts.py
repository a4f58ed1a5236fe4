"""The scripts in scripts/ run and write what they say."""

import numpy as np
import pytest

from helpers import run_script
from sweep.io import open_file

pytestmark = pytest.mark.slow  # every script runs whole


def test_paper_cases_script_writes_three_files(tmp_path, monkeypatch):
    run_script(monkeypatch, "paper_cases.py", tmp_path)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["case_A.nc", "case_B.nc", "case_C.nc"]
    with open_file(tmp_path / "case_C.nc") as ds:
        assert ds.attrs["ffmax"] == 0.9 and ds.status.item() == "stuck"
        assert np.isfinite(ds.x.values).all()


def test_paper_maps_script_writes_maps_and_pictures(tmp_path, monkeypatch):
    import matplotlib.image as mpimg

    run_script(monkeypatch, "paper_maps.py", tmp_path)
    for name in ("clearance", "damping", "friction"):
        with open_file(tmp_path / f"map_{name}.nc") as ds:
            assert ds.attrs["kind"] == "sweep" and "map_period" in ds
        img = mpimg.imread(tmp_path / f"map_{name}.png")
        assert img.shape[0] > 200 and img[..., :3].std() > 0.05  # not blank


def test_work_precision_quick_version_writes_its_report(tmp_path, monkeypatch):
    import matplotlib.image as mpimg

    spec = run_script(monkeypatch, "work_precision.py", as_main=False)
    spec["main"](["--quick", "--out", str(tmp_path), "--cap", "2", "--repeats", "1"])
    report = (tmp_path / "work-precision.md").read_text()
    assert "## C (ffmax = 0.9)" in report and "| exact | dt=0.01 |" in report
    assert "hit the 2 s cap" in report  # np.sign friction without events: recorded
    row = next(line for line in report.splitlines() if line.startswith("| exact |"))
    assert float(row.split("|")[3]) < 1e-12  # the exact stepper's turning-point error
    img = mpimg.imread(tmp_path / "work-precision.png")
    assert img[..., :3].std() > 0.05


def test_forced_figures_script_draws_resonance_curves_and_a_bifurcation_diagram(tmp_path,
                                                                               monkeypatch):
    import matplotlib.image as mpimg

    spec = run_script(monkeypatch, "forced_figures.py", as_main=False)
    spec["main"](str(tmp_path))
    with open_file(tmp_path / "response_one_stop.nc") as ds:
        ratio = ds.period_ratio.values
        # the one-stop oscillator's diagram holds subharmonics and unsettled windows
        assert {1.0, 2.0, 4.0} <= set(ratio[np.isfinite(ratio)]) and np.isnan(ratio).any()
    for name in ("resonance", "one_stop", "symmetric_stops"):
        img = mpimg.imread(tmp_path / f"response_{name}.png")
        assert img.shape[0] > 200 and img[..., :3].std() > 0.05
