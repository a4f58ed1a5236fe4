"""`sweep map`: TOML sweep files, overrides, progress, bad input, interruption."""

import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from helpers import read_terminal, run_command, run_on_terminal
from sweep.io import config
from sweep.cli import main
from sweep.io import open_file


def run_cli(*args, cwd=None):
    return run_command("sweep", *args, cwd=cwd)


SMALL = """
[params]
c = 0.3
[sweep]
x0 = {start = 1.5, stop = 5.0, num = 12}
l = [0.0, 1.0]
[run]
t_end = 30.0
dt = 1e-3
method = "exact"
max_cycles = 20
"""


@pytest.mark.slow
def test_map_from_a_toml_file(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "map.nc"
    res = run_cli("map", str(cfg), "-o", str(out))
    assert res.returncode == 0, res.stderr
    assert "cases/s" not in res.stderr  # no progress bar when stderr is not a terminal
    proc, terminal = run_on_terminal([sys.executable, "-m", "sweep.cli", "map", str(cfg),
                                      "-o", str(out)])
    shown = read_terminal(terminal)
    assert proc.wait(timeout=600) == 0
    assert "cases/s" in shown and "24/24" in shown and "sweep map" in shown  # the bar
    with open_file(out) as ds:
        assert ds.attrs["kind"] == "sweep" and ds.attrs["c"] == 0.3
        assert list(ds.period.dims) == ["x0", "l", "cycle"]
        assert ds.sizes["x0"] == 12 and ds.attrs["max_cycles"] == 20
        assert "map_period" in ds and ds.map_period.dims == ("map_amplitude", "l")
        assert np.isfinite(ds.map_period.values).any()


@pytest.mark.slow
def test_flags_override_the_file_and_quiet_is_quiet(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "map.nc"
    res = run_cli("map", str(cfg), "--c", "0.1", "--t-end", "12", "--method", "rk4",
                  "--dt", "0.01", "--quiet", "-o", str(out))
    assert res.returncode == 0, res.stderr
    assert "cases/s" not in res.stderr
    with open_file(out) as ds:
        assert ds.attrs["c"] == 0.1 and ds.attrs["t_end"] == 12 and ds.attrs["method"] == "rk4"
        assert ds.attrs["stepping"].startswith("fixed steps")


def test_cases_table_gives_a_case_dimension(tmp_path):
    cfg = tmp_path / "cases.toml"
    cfg.write_text("[cases]\nx0 = [3.0, 2.5]\nffmax = [0.0, 0.9]\n[run]\nt_end = 30.0\n")
    out = tmp_path / "cases.nc"
    assert main(["map", str(cfg), "--quiet", "-o", str(out)]) == 0
    with open_file(out) as ds:
        assert ds.period.dims == ("case", "cycle")
        assert ds.period.values[0, 0] == pytest.approx(math.pi + 0.5, rel=1e-12)
        assert list(ds.status.values) == ["moving", "stuck"]


@pytest.mark.slow
def test_bare_map_runs_the_built_in_default(tmp_path):
    res = run_cli("map", "-o", "map.nc", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with open_file(tmp_path / "map.nc") as ds:
        assert ds.sizes["x0"] == 200 and list(ds.l.values) == [0.0, 0.5, 1.0, 2.0]


@pytest.mark.parametrize("text,needle", [
    ("[sweep\nx0 = [1]", "is not valid TOML"),
    ("[sweep]\nq = [1.0]", "unknown parameter [sweep] q"),
    ("[sweep]\nx0 = []", "[sweep] x0 is empty"),
    ("[sweep]\nx0 = ['a']", "[sweep] x0[0] must be a number"),
    ("[sweep]\nx0 = {start = 1, stop = 2}", "must be a list or {start, stop, num}"),
    ("[sweep]\nl = [1.0, -1.0]", "l[1] = -1: l must be >= 0"),
    ("[params]\nk1 = -4\n[sweep]\nx0 = [1.0]", "k1 must be >= 0"),
    ("[sweep]\nx0 = [1.0]\n[run]\nspeed = 3", "unknown key [run] speed"),
    ("[sweep]\nx0 = [1.0]\n[run]\ndt = 0", "dt must be > 0"),
    ("[params]\nc = 1", "give exactly one of [sweep]"),
    ("[sweep]\nx0 = [1.0]\n[cases]\nx0 = [1.0]", "give exactly one of [sweep]"),
    ("[plot]\nx = 1\n[sweep]\nx0 = [1.0]", "unknown table [plot]"),
    ("[sweep]\nx0 = [1.0]\n[run]\nmethod = 'euler'", "method must be one of"),
    ("[sweep]\nx0 = [1.0]\n[run]\nmax_cycles = 0", "max_cycles must be a whole number"),
])
@pytest.mark.slow
def test_bad_sweep_files_one_line_exit_2_no_file(tmp_path, text, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = tmp_path / "out.nc"
    res = run_cli("map", str(cfg), "--quiet", "-o", str(out))
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_missing_sweep_file(tmp_path):
    res = run_cli("map", str(tmp_path / "none.toml"), "-o", str(tmp_path / "o.nc"))
    assert res.returncode == 2 and "cannot read sweep file" in res.stderr


def test_default_definition_parses():
    d = config.load(None)
    assert list(d.axes) == ["x0", "l"] and d.params == {"c": 0.3}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.slow
def test_an_interrupted_sweep_leaves_no_file(tmp_path, sig):
    # long enough to be interrupted: rk4 at a small dt, about 0.1 s a case
    cfg = tmp_path / "long.toml"
    cfg.write_text("[sweep]\nx0 = {start = 1.5, stop = 5.0, num = 2000}\n"
                   "[run]\nt_end = 100.0\ndt = 1e-4\nmethod = 'rk4'\n")
    out = tmp_path / "long.nc"
    proc, terminal = run_on_terminal([sys.executable, "-m", "sweep.cli", "map", str(cfg),
                                      "-o", str(out), "--threads", "1"])
    # wait for the progress bar: the sweep is under way
    assert "0/2000" in read_terminal(terminal, until="0/2000", timeout=120)
    time.sleep(1.0)
    proc.send_signal(sig)
    err = read_terminal(terminal, timeout=120)
    assert proc.wait(timeout=120) != 0
    assert "interrupted" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


@pytest.mark.slow
def test_map_on_a_local_cluster_equals_the_local_run(tmp_path):
    pytest.importorskip("dask.distributed")
    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL)
    local, dask = tmp_path / "local.nc", tmp_path / "dask.nc"
    assert main(["map", str(cfg), "--quiet", "-o", str(local)]) == 0
    res = run_cli("map", str(cfg), "--quiet", "--local-cluster", "-o", str(dask))
    assert res.returncode == 0, res.stderr
    with open_file(local) as a, open_file(dask) as b:
        # the same but for the history, which records each command
        assert "--local-cluster" in b.attrs.pop("history")
        assert "--local-cluster" not in a.attrs.pop("history")
        xr.testing.assert_identical(a.load(), b.load())


@pytest.mark.parametrize("command", ["map", "response"])
def test_a_local_cluster_without_dask_is_one_line_that_says_how_to_get_it(tmp_path, command):
    # Dask made unimportable, as in the README's first install (no extras)
    code = ("import sys; sys.modules['dask'] = None; "
            "from sweep.cli.commands import command; command()")
    res = subprocess.run([sys.executable, "-c", code, command, "-o", "out.nc",
                          "--local-cluster"], capture_output=True, text=True, cwd=tmp_path,
                         timeout=300)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert "needs Dask" in lines[0] and "pip install '.[dask]'" in lines[0], lines
    assert not list(tmp_path.iterdir())


def test_a_selection_on_a_map_draws_that_slice_or_says_what_can_be_selected(tmp_path,
                                                                             capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SMALL)
    path = tmp_path / "map.nc"
    assert main(["map", str(cfg), "--quiet", "-o", str(path)]) == 0
    png = tmp_path / "l1.png"
    assert main(["plot", str(path), "--sel", "l=1", "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000
    capsys.readouterr()
    for args, needle in (
            (["--kind", "map-image", "--sel", "l=1"], "--sel picks one value of every"),
            (["--along", "l", "--sel", "l=1"], "--sel l picks one value of l"),
            (["--sel", "c=0.3"], "not a dimension of this picture's data")):
        assert main(["plot", str(path), *args, "-o", str(tmp_path / "x.png")]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], lines
    assert not (tmp_path / "x.png").exists()
