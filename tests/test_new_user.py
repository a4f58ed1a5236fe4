"""A new user's first steps off the README's examples: plots of any sweep, errors that
help, outputs that say what they assumed."""

import json
import signal
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import sweep  # noqa: E402
from sweep import Params, plot  # noqa: E402
from sweep.cli import main  # noqa: E402
from sweep.io import write_netcdf  # noqa: E402
from sweep.batch.period_map import with_period_map  # noqa: E402
from helpers import run_command  # noqa: E402


def sweep_cli(*args, cwd=None):
    return run_command("sweep", *args, cwd=cwd)


def identify_cli(*args):
    return run_command("identify", *args)


def flat(title):
    """A title as one line (titles wrap to the figure's width)."""
    return " ".join(title.split())


def one_line(res, code=2):
    lines = res.stderr.strip().splitlines()
    assert res.returncode == code and len(lines) == 1, res.stderr
    return lines[0]


@pytest.fixture(scope="module")
def cases_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cases") / "cases.nc"
    ds = sweep.run({"x0": [2.0, 2.5, 3.0, 3.5], "c": [0.05, 0.1, 0.2, 0.3]}, mode="zip",
                   t_end=40.0)
    return write_netcdf(with_period_map(ds), path)


@pytest.fixture(scope="module")
def three_axes(tmp_path_factory):
    path = tmp_path_factory.mktemp("grid") / "grid.nc"
    ds = sweep.run({"x0": np.linspace(1.5, 5, 12), "l": [0.0, 0.5, 1.5], "c": [0.05, 0.3]},
                   t_end=40.0)
    return write_netcdf(with_period_map(ds), path)


@pytest.fixture(scope="module")
def response_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("frf") / "frf.nc"
    ds = sweep.frequency_response({"omega": np.linspace(1.0, 3.0, 8), "l": [0.0, 0.5, 1.0]},
                                  {"c": 0.2, "ffmax": 0.1, "f0": 1.0}, transient=5,
                                  max_periods=200, poincare=4)
    return write_netcdf(ds, path)


# ---------------------------------------------------------------- plots of any sweep
@pytest.mark.parametrize("flags", [[], ["--along", "c"], ["--against", "c"],
                                   ["--against", "x0", "--along", "c"]])
@pytest.mark.slow
def test_a_list_of_cases_plots(tmp_path, cases_file, flags):
    out = tmp_path / "cases.png"
    res = sweep_cli("plot", str(cases_file), "-o", str(out), *flags)
    assert res.returncode == 0, res.stderr
    assert out.stat().st_size > 10_000


@pytest.mark.slow
def test_a_grid_plots_along_x0_which_its_map_pools(tmp_path, three_axes):
    out = tmp_path / "x0.png"
    res = sweep_cli("plot", str(three_axes), "--along", "x0", "-o", str(out))
    assert res.returncode == 0, res.stderr


def test_unshown_axes_are_chosen_by_sel_and_named_in_the_title(three_axes):
    with sweep.io.open_file(three_axes) as ds:
        ds.load()
    title = flat(plot.period_amplitude(ds, along="l").get_title())
    assert "c = 0.05 N s/m (first of 2; --sel c=VALUE picks another)" in title
    title = flat(plot.period_amplitude(ds, along="l", sel={"c": 0.29}).get_title())
    assert "c = 0.3 N s/m (nearest to 0.29)" in title
    with pytest.raises(ValueError, match="--sel q: not a dimension"):
        plot.period_amplitude(ds, along="l", sel={"q": 1.0})
    plt.close("all")


def test_response_plots_take_along_and_sel(response_file):
    with sweep.io.open_file(response_file) as ds:
        ds.load()
    ax = plot.bifurcation(ds, along="l")
    # one colour per clearance, one marker per direction (up and down told apart)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "l = 0 m", "l = 0.5 m", "l = 1 m", "omega up", "omega down"]
    markers = {line.get_marker() for line in ax.get_lines() if line.get_xdata().size}
    assert markers == {"^", "v"}
    assert "l = 0.5 m" in flat(plot.bifurcation(ds, sel={"l": 0.5}).get_title())
    assert "l = 1 m" in flat(plot.resonance_curves(ds, sel={"l": 1.0}).get_title())
    # the continued axis and strobe stay; the clearance not drawn is said
    assert "l = 0 m (first of 3" in flat(plot.bifurcation(ds).get_title())
    plt.close("all")


def test_many_lines_get_a_colour_bar_instead_of_a_legend():
    ds = sweep.run({"x0": np.linspace(1.5, 5, 10), "l": np.linspace(0, 2, 12)}, t_end=30.0)
    ax = plot.period_amplitude(ds, along="l")
    assert len(ax.figure.axes) == 2  # the plot and its colour bar
    assert ax.get_legend() is None or len(ax.get_legend().get_texts()) <= 1
    few = plot.period_amplitude(ds.isel(l=[0, 5, 11]), along="l")
    assert len(few.figure.axes) == 1 and len(few.get_legend().get_texts()) == 3
    plt.close("all")


def test_uneven_values_are_drawn_at_their_values(three_axes):
    with sweep.io.open_file(three_axes) as ds:
        ds.load()
    ax = plot.period_image(ds, along="l")
    np.testing.assert_allclose(ax.get_yticks(), [0.0, 0.5, 1.5])
    mesh = ax.collections[0]
    assert mesh.get_coordinates()[:, 0, 1].max() > 1.5  # the last row sits above 1.5
    plt.close("all")


def test_a_narrow_log_period_axis_labels_several_ticks():
    ds = sweep.run({"x0": np.linspace(1.5, 5, 40), "l": [1.0]}, {"c": 0.0})
    ax = plot.period_amplitude(ds)
    ax.figure.canvas.draw()
    low, high = ax.get_ylim()
    shown = [t for t in ax.get_yticklabels() if t.get_text() and low <= t.get_position()[1] <= high]
    assert len(shown) >= 3
    plt.close("all")


def test_the_eq8_legend_appears_only_where_eq8_is_drawn():
    damped = sweep.run({"x0": np.linspace(1.5, 5, 20), "l": [0.5, 1.0]}, {"c": 0.3})
    ax = plot.period_amplitude(damped, along="l")
    assert ax.get_legend().get_title().get_text() == ""
    assert "c = 0.3 N s/m" in flat(ax.get_title())
    undamped = sweep.run({"x0": np.linspace(1.5, 5, 20), "l": [0.5, 1.0]}, {"c": 0.0})
    ax = plot.period_amplitude(undamped, along="l")
    legend = ax.get_legend().get_title().get_text()
    # said in words: the line is the undamped closed form
    assert legend == "solid: sweep; dashed: closed form, no damping (paper's eq. 8)", legend
    plt.close("all")


@pytest.mark.parametrize("draw", ["time_history", "trajectories", "spectrum"])
@pytest.mark.slow
def test_long_titles_wrap_inside_the_figure(draw):
    ds = sweep.simulate(Params(c=0.1, ffmax=0.3, f0=1.0, omega=1.7), 0.0, t_end=20.0)
    fig = getattr(plot, draw)(ds)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    titles = [ax.title for ax in fig.axes if ax.get_title()] + (
        [fig._suptitle] if fig._suptitle is not None else [])
    assert titles
    width = fig.bbox.width
    for text in titles:
        box = text.get_window_extent(renderer)
        assert box.x0 >= -1 and box.x1 <= width + 1, text.get_text()
    plt.close("all")


def test_on_a_periodic_orbit_the_letters_do_not_overlap():
    ds = sweep.simulate(Params(), 3.0, t_end=30.0)  # case A: eight cycles on one orbit
    fig = plot.trajectories(ds)
    for ax in fig.axes:
        if ax.name == "3d":
            continue
        letters = [t for t in ax.texts if len(t.get_text()) == 1]
        assert len(letters) >= 4  # the first cycle's events (v-a: A on B, D on E)
        span = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())])
        points = np.array([t.xy for t in letters])
        for i in range(len(points)):
            for j in range(i):
                assert np.any(np.abs(points[i] - points[j]) >= 0.02 * span), (
                    letters[i].get_text(), letters[j].get_text())
    plt.close("all")


def test_the_plot_module_is_an_attribute_of_the_package():
    assert sweep.plot is plot


@pytest.mark.parametrize("package", ["sweep", "identify"])
def test_tab_completion_offers_the_public_names_only(package):
    # dir() is what an interactive shell completes from: not numpy or the submodules
    # behind the public functions
    module = __import__(package)
    assert dir(module) == sorted(module.__all__)
    for name in module.__all__:
        assert hasattr(module, name)


@pytest.mark.slow
def test_a_video_format_without_its_writer_is_refused_before_rendering(tmp_path):
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is installed here")
    run = tmp_path / "run.nc"
    assert main(["simulate", "--t-end", "5", "-o", str(run)]) == 0
    t0 = time.perf_counter()
    line = one_line(sweep_cli("plot", str(run), "--kind", "animation", "-o",
                              str(tmp_path / "a.mp4")))
    assert "needs ffmpeg" in line and "install" in line and ".gif" in line
    assert time.perf_counter() - t0 < 60 and not (tmp_path / "a.mp4").exists()


# ---------------------------------------------------------------- errors that help
def test_a_response_without_forcing_is_refused(tmp_path):
    line = one_line(sweep_cli("response", "--f0", "0", "-o", str(tmp_path / "r.nc")))
    assert "needs forcing: f0 must be > 0" in line
    assert not (tmp_path / "r.nc").exists()
    with pytest.raises(ValueError, match="needs forcing"):
        sweep.frequency_response({"omega": [1.0, 2.0]}, {"f0": 0.0})
    with pytest.raises(ValueError, match=r"f0\[0\] = 0: f0 must be > 0"):
        sweep.frequency_response({"f0": [0.0, 1.0]}, {"omega": 2.0})


def test_a_parameter_both_fixed_and_swept_is_refused(tmp_path):
    cfg = tmp_path / "both.toml"
    cfg.write_text("[params]\nc = 0.3\n[sweep]\nx0 = [2.0, 3.0]\nc = [0.1, 0.2]\n")
    line = one_line(sweep_cli("map", str(cfg), "-o", str(tmp_path / "m.nc")))
    assert "c is set in both [params] and [sweep]" in line


def test_negative_numbers_in_any_notation_are_option_values(tmp_path):
    out = tmp_path / "v.nc"
    assert main(["simulate", "--v0", "-1e-2", "--x0", "-.5", "--t-end", "1", "-o",
                 str(out)]) == 0
    with sweep.io.open_file(out) as ds:
        assert ds.attrs["v0"] == -1e-2 and ds.attrs["x0"] == -0.5


@pytest.mark.slow
def test_threads_above_the_cores_are_capped_with_a_note(tmp_path):
    res = sweep_cli("map", "--threads", "64", "--quiet", "-o", str(tmp_path / "m.nc"))
    assert res.returncode == 0, res.stderr
    assert "note: threads = 64 is more than the" in res.stderr
    with pytest.warns(RuntimeWarning, match="threads = 64"):
        sweep.run({"x0": [2.0, 3.0]}, threads=64)


@pytest.mark.parametrize("delay", [0.5, 6.0])
@pytest.mark.slow
def test_ctrl_c_on_a_local_cluster_ends_in_one_line(tmp_path, delay):
    pytest.importorskip("dask.distributed")
    cfg = tmp_path / "long.toml"
    cfg.write_text("[sweep]\nx0 = {start = 1.5, stop = 5.0, num = 2000}\n"
                   "[run]\nt_end = 100.0\ndt = 1e-4\nmethod = 'rk4'\n")
    out = tmp_path / "long.nc"
    proc = subprocess.Popen([sys.executable, "-m", "sweep.cli", "map", str(cfg), "-o",
                             str(out), "--local-cluster", "--quiet"],
                            stderr=subprocess.PIPE, text=True)
    time.sleep(delay)  # while Python and the cluster start, then while it computes
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and err == "sweep map: interrupted\n", err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


@pytest.mark.slow
def test_the_response_progress_counts_what_the_summary_counts(tmp_path):
    seen = []
    ds = sweep.frequency_response({"omega": np.linspace(1, 3, 11), "l": [0.0, 0.5]},
                                  {"c": 0.2, "f0": 1.0}, transient=5, max_periods=100,
                                  progress=lambda d, n: seen.append((d, n)))
    assert seen[-1] == (ds.period_ratio.size, ds.period_ratio.size) == (44, 44)
    res = sweep_cli("response", "--quiet", "-o", str(tmp_path / "r.nc"), "--max-periods", "50")
    assert res.returncode == 0 and "of 720 steady states sought" in res.stderr, res.stderr


# ---------------------------------------------------------------- identify
@pytest.fixture(scope="module")
def records(tmp_path_factory):
    folder = tmp_path_factory.mktemp("records")
    run = folder / "run.nc"
    assert main(["simulate", "--m", "2", "--k1", "9", "--c", "0.1", "--ffmax", "0.2",
                 "-o", str(run)]) == 0
    with sweep.io.open_file(run) as ds:
        csv = folder / "data.csv"
        np.savetxt(csv, np.column_stack([ds.t, ds.x, ds.a]), delimiter=",",
                   header="t,x,a", comments="")
    return run, csv


@pytest.mark.slow
def test_a_csv_without_a_mass_is_refused(tmp_path, records):
    _, csv = records
    line = one_line(identify_cli(str(csv), "-o", str(tmp_path / "f.json")))
    assert "the mass is needed: give --m" in line
    assert not (tmp_path / "f.json").exists()


@pytest.mark.slow
def test_the_mass_used_is_printed_and_written(tmp_path, records):
    run, csv = records
    out = tmp_path / "f.json"
    res = identify_cli(str(run), "-o", str(out), "--intervals", "wald")
    assert res.returncode == 0, res.stderr
    assert "mass m = 2 kg (the attribute m of" in res.stdout
    fit = json.loads(out.read_text())
    assert fit["m"] == 2.0 and fit["m_source"].startswith("the attribute m")
    assert fit["k1"]["value"] == pytest.approx(9.0, rel=1e-6)
    res = identify_cli(str(csv), "--m", "2", "-o", str(out), "--intervals", "wald")
    assert "mass m = 2 kg (given by --m)" in res.stdout
    assert json.loads(out.read_text())["m_source"] == "given by --m"


def test_the_table_shows_the_output_error_with_the_equation_error_beside(tmp_path,
                                                                         records):
    run, _ = records
    with sweep.io.open_file(run) as ds:  # measured: 1 % noise on x and a
        rng = np.random.default_rng(4)
        x, a = (ds[n].values + 0.01 * ds[n].std().item() * rng.standard_normal(ds.t.size)
                for n in ("x", "a"))
        noisy = tmp_path / "noisy.csv"
        np.savetxt(noisy, np.column_stack([ds.t, x, a]), delimiter=",", header="t,x,a",
                   comments="")
    out = tmp_path / "f.json"
    res = identify_cli(str(noisy), "--m", "2", "-o", str(out))
    assert res.returncode == 0, res.stderr
    header = next(line for line in res.stdout.splitlines() if line.startswith("parameter"))
    assert "output error" in header and "equation error" in header
    fit = json.loads(out.read_text())
    assert fit["estimator"] == "output error"
    row = next(line for line in res.stdout.splitlines() if line.startswith("k1 "))
    assert float(row.split()[1]) == pytest.approx(fit["k1"]["value"], rel=1e-5)
    assert float(row.split()[-1]) == pytest.approx(fit["equation_error"]["k1"]["value"],
                                                   rel=1e-5)
    res = identify_cli(str(noisy), "--m", "2", "-o", str(out), "--equation-error")
    header = next(line for line in res.stdout.splitlines() if line.startswith("parameter"))
    assert "equation error" in header and "output error" not in header
    assert json.loads(out.read_text())["estimator"] == "equation error"


def test_identify_on_a_sweep_file_says_what_it_needs(tmp_path):
    path = tmp_path / "map.nc"
    write_netcdf(sweep.run({"x0": [2.0, 3.0]}), path)
    line = one_line(identify_cli(str(path), "-o", str(tmp_path / "f.json")))
    assert "is a sweep file" in line and "time, x and a" in line


@pytest.mark.slow
def test_the_gallery_shows_every_plot_kind(tmp_path, monkeypatch):
    from helpers import run_script
    from sweep.cli.parser import PLOT_KINDS

    spec = run_script(monkeypatch, "gallery.py", as_main=False)
    page = spec["main"](tmp_path)
    text = page.read_text()
    commands = [line.strip() for line in text.splitlines() if line.startswith("    sweep")]
    for kind in (k for file_kind in ("simulation", "sweep", "response", "branch")
                 for k in PLOT_KINDS[file_kind]):
        assert any(f"--kind {kind}" in c for c in commands) or kind in (
            "history", "map", "resonance", "branch"), kind  # the defaults
    import matplotlib.image as mpimg

    for picture, _, _ in spec["PICTURES"]:
        if picture.endswith(".png"):
            img = mpimg.imread(tmp_path / picture)
            assert img.shape[0] > 300 and img[..., :3].std() > 0.05, picture
