"""The commands a step off the examples: files that are empty or only a header, unknown
flags, a pipe closed early, notices of compiling, options with their defaults, and
pictures whose titles and ticks read (the 3-D panel's labels are checked by eye in
``docs/gallery.md``: mplot3d gives no tick label extents outside its own draw)."""

import os
import subprocess
import sys
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import sweep  # noqa: E402
from identify.cli import main as identify_main  # noqa: E402
from sweep.cli import main as sweep_main  # noqa: E402


def one_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A CSV record of a damped run with friction, as np.savetxt writes it with a header."""
    folder = tmp_path_factory.mktemp("record")
    ds = sweep.simulate(sweep.Params(c=0.1, ffmax=0.2), 3.0, t_end=10.0)
    path = folder / "run.csv"
    np.savetxt(path, np.column_stack([ds.t, ds.x, ds.a]), delimiter=",", header="t,x,a")
    return path


class _no_warning:
    """Fails when anything is warned inside (numpy's 'input contained no data')."""

    def __enter__(self):
        self._catch = warnings.catch_warnings(record=True)
        self.seen = self._catch.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc):
        self._catch.__exit__(*exc)
        assert not self.seen, [str(w.message) for w in self.seen]


@pytest.mark.parametrize("text, needle", [
    ("", "is empty"),
    ("t,x,a\n", "has a header (t, x, a) but no rows"),
    ("# t,x,a\n", "has a header (t, x, a) but no rows"),
    ("t,x,a\n0,1\n", "has 2 values per row for 3 columns in its header"),
    ("t,x,a\n0,1,x\n", "has a value that is not a number"),
])
def test_a_csv_without_rows_is_one_line_and_exit_2(tmp_path, capsys, text, needle):
    path = tmp_path / "data.csv"
    path.write_text(text)
    out = tmp_path / "fit.json"
    with _no_warning():
        assert identify_main([str(path), "--m", "1", "-o", str(out)]) == 2
    assert needle in one_line(capsys)
    assert not out.exists()


def test_a_header_that_savetxt_writes_is_read(record, tmp_path, capsys):
    assert record.read_text().startswith("# t,x,a")
    out = tmp_path / "fit.json"
    assert identify_main([str(record), "--m", "1", "--intervals", "wald", "-o", str(out)]) == 0
    assert out.exists() and "k1" in capsys.readouterr().out


@pytest.mark.slow
def test_a_closed_pipe_ends_quietly_and_every_file_is_written(record, tmp_path):
    out, picture = tmp_path / "fit.json", tmp_path / "fit.png"
    command = [sys.executable, "-m", "identify.cli", str(record), "--m", "1", "--intervals",
               "wald", "-o", str(out), "--plot", str(picture)]
    reader = subprocess.Popen(["head", "-n", "1"], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE)
    res = subprocess.run(command, stdout=reader.stdin, stderr=subprocess.PIPE, text=True,
                         timeout=600)
    reader.stdin.close()
    reader.wait(timeout=60)
    assert res.returncode in (0, 141), res.stderr
    assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr
    assert out.exists() and picture.exists()


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "--cc", "0.3"], "sweep simulate: error: unrecognized arguments: --cc 0.3 "
                                  "(did you mean --c?)"),
    (["map", "--quite"], "sweep map: error: unrecognized arguments: --quite (did you mean "
                         "--quiet?)"),
    (["response", "--omega-strat", "1"], "(did you mean --omega-start?)"),
])
def test_an_unknown_flag_names_its_command_and_the_nearest_flag(tmp_path, capsys, argv,
                                                                 needle):
    with pytest.raises(SystemExit) as exit_:
        sweep_main([*argv, "-o", str(tmp_path / "x.nc")])
    assert exit_.value.code == 2
    assert needle in one_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_identify_help_shows_every_default(capsys):
    with pytest.raises(SystemExit):
        identify_main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "bootstrap refits (default 100)" in text
    assert "seed of the bootstrap's noise (default 0)" in text


@pytest.mark.slow
def test_the_compile_notice_comes_only_when_compiling_and_after_the_checks(tmp_path):
    # numba's cache pointed at an empty folder: everything compiles
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    command = [sys.executable, "-m", "sweep.cli", "simulate"]
    for bad in (["--c", "-1"], ["--force", str(tmp_path / "none.csv"), "--method", "rk4"]):
        res = subprocess.run([*command, *bad, "-o", str(tmp_path / "x.nc")], env=env,
                             capture_output=True, text=True, timeout=600)
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1, res.stderr
        assert "compiling" not in res.stderr
    force = tmp_path / "f.csv"
    force.write_text("t,f\n0,0\n40,1\n")
    res = subprocess.run([*command, "--force", str(force), "--method", "rk4", "-o",
                          str(tmp_path / "x.nc")], env=env, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 2 and "needs the exact stepper" in res.stderr
    assert "compiling" not in res.stderr
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("*.nbi"))
    res = subprocess.run([*command, "--t-end", "1", "-o", str(tmp_path / "x.nc")], env=env,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0 and "compiling the numba kernels" in res.stderr
    res = subprocess.run([*command, "--t-end", "1", "-o", str(tmp_path / "x.nc")], env=env,
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0 and "compiling" not in res.stderr


def test_sweep_response_takes_its_omega_axis_from_flags(tmp_path):
    out = tmp_path / "frf.nc"
    assert sweep_main(["response", "--omega-start", "1.5", "--omega-stop", "2.5",
                       "--omega-num", "3", "--quiet", "-o", str(out)]) == 0
    with sweep.io.open_file(out) as ds:
        np.testing.assert_array_equal(ds.omega.values, [1.5, 2.0, 2.5])
        assert ds.sizes["l"] == 3  # the built-in definition's other axis kept


@pytest.mark.slow
def test_sweep_continue_is_quiet_with_quiet_and_draws_a_bar_on_a_terminal(tmp_path):
    from helpers import read_terminal, run_on_terminal

    out = tmp_path / "b.nc"
    res = subprocess.run([sys.executable, "-m", "sweep.cli", "continue", "--stop", "3.5",
                          "--quiet", "-o", str(out)], capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0 and res.stderr.strip().startswith("wrote")
    proc, terminal = run_on_terminal([sys.executable, "-m", "sweep.cli", "continue",
                                      "--stop", "3.5", "-o", str(out)])
    text = read_terminal(terminal, timeout=600)
    assert proc.wait(timeout=600) == 0
    assert "sweep continue" in text and "1000/1000" in text


def test_sweep_io_is_reachable_after_import_sweep():
    code = "import sweep; print(sweep.io.open_file.__name__)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "open_file", res.stderr


def test_a_colour_map_of_a_list_of_cases_points_to_the_map(tmp_path, capsys):
    path = tmp_path / "cases.nc"
    sweep.run({"x0": [2.0, 3.0], "c": [0.1, 0.2]}, mode="zip", output=path).close()
    assert sweep_main(["plot", str(path), "--kind", "map-image", "-o",
                       str(tmp_path / "m.png")]) == 2
    assert "--kind map draws its per-cycle pairs" in one_line(capsys)


def test_titles_break_between_settings_never_inside_one():
    from sweep.plot.axes import wrap

    fig, ax = plt.subplots(figsize=(3.0, 3.0))
    text = ("Heading\nm = 1 kg, k1 = 4 N/m, k2 = 4 N/m, l = 1 m, c = 0.2 N s/m, "
            "ffmax = 0.1 N, v0 = 0 m/s")
    lines = wrap(text, ax, 9).split("\n")
    assert len(lines) > 3  # a narrow axes: several lines
    for line in lines[1:]:
        for item in line.strip().strip(",").split(", "):
            assert item.count("=") == 1 and not item.endswith("="), lines
    plt.close(fig)


def test_a_title_never_breaks_inside_parentheses():
    from sweep.plot.axes import wrap

    fig, ax = plt.subplots(figsize=(3.0, 3.0))
    text = "Period over amplitude and l (white: not covered by the sweep's runs)"
    lines = wrap(text, ax, 9).split("\n")
    assert len(lines) > 1
    assert all(line.count("(") == line.count(")") for line in lines), lines
    plt.close(fig)


def test_a_period_map_labels_a_tick_near_every_line():
    ds = sweep.run({"x0": np.linspace(1.5, 5, 30), "l": [0.0, 0.5, 1.0, 2.0]}, {"c": 0.0})
    ax = sweep.plot.period_amplitude(ds, along="l")
    ax.figure.canvas.draw()
    low, high = ax.get_ylim()
    ticks = np.array([t.get_position()[1] for t in ax.get_yticklabels()
                      if t.get_text() and low <= t.get_position()[1] <= high])
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), float)
        y = y[np.isfinite(y)]
        if y.size:  # the line's median within 15 % of a labelled tick (l = 0: pi s, "3")
            assert np.min(np.abs(np.log(ticks / np.median(y)))) < np.log(1.15)
    plt.close("all")


def test_over_names_the_slice_of_the_response_it_drew():
    params = {"k1": 4.0, "k2": 4.0, "c": 0.2, "ffmax": 0.1, "f0": 1.0}
    branch = sweep.continuation(params | {"l": 0.5}, 3.0, 2.0, step=0.1)
    response = sweep.frequency_response({"omega": np.linspace(2.0, 3.0, 5),
                                         "l": [0.0, 0.45, 1.0]}, params, max_periods=200)
    ax = sweep.plot.branch(branch, over=response)
    assert "brute force at l = 0.45 m" in " ".join(ax.get_title().split())
    plt.close("all")


@pytest.mark.slow
def test_identify_says_when_it_compiles_and_only_after_the_checks(tmp_path):
    # numba's cache pointed at an empty folder: the first fit compiles everything
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), OPENBLAS_NUM_THREADS="1")
    t = np.arange(5000) * 2e-3
    rng = np.random.default_rng(1)
    x = 2.0 * np.cos(2.0 * t) * np.exp(-0.1 * t) + 0.01 * rng.standard_normal(t.size)
    a = -4.0 * x + 0.04 * rng.standard_normal(t.size)
    record = tmp_path / "r.csv"
    np.savetxt(record, np.column_stack([t, x, a]), delimiter=",", header="t,x,a",
               comments="")
    command = [sys.executable, "-c", "from identify.cli import command; command()",
               str(record), "-o", str(tmp_path / "fit.json")]
    res = subprocess.run(command, env=env, capture_output=True, text=True, timeout=900)
    assert res.returncode == 2 and "compiling" not in res.stderr  # no mass: refused first
    res = subprocess.run([*command, "--m", "1"], env=env, capture_output=True, text=True,
                         timeout=900)
    assert res.returncode == 0, res.stderr
    assert res.stderr.splitlines()[0].startswith("identify: compiling the numba kernels")
    res = subprocess.run([*command, "--m", "1"], env=env, capture_output=True, text=True,
                         timeout=900)
    assert res.returncode == 0 and "compiling" not in res.stderr
