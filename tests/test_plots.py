"""Every picture and plot command writes a readable, non-blank image (Agg backend)."""


import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from sweep import Params, plot, run, simulate  # noqa: E402
from sweep.io import open_file, write_netcdf  # noqa: E402
from sweep.batch.period_map import with_period_map  # noqa: E402
from helpers import SCRIPTS, run_command, run_script  # noqa: E402



def assert_image(path, min_height=200):
    img = mpimg.imread(path)
    assert img.shape[0] >= min_height
    assert img[..., :3].std() > 0.05, "blank image"


@pytest.fixture(scope="module")
def case_c():
    return simulate(Params(ffmax=0.9), 3.0, t_end=10.0)


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    ds = with_period_map(run({"x0": np.linspace(1.5, 5, 30), "c": [0.0, 0.3]}, t_end=30.0))
    return write_netcdf(ds, tmp_path_factory.mktemp("maps") / "map.nc")


@pytest.mark.parametrize("draw", ["time_history", "trajectories", "spectrum"])
@pytest.mark.slow
def test_figures_of_a_run(tmp_path, case_c, draw):
    fig = getattr(plot, draw)(case_c)
    fig.savefig(tmp_path / "f.png")
    plt.close(fig)
    assert_image(tmp_path / "f.png")


def test_time_history_letters_the_events(case_c):
    fig = plot.time_history(case_c)
    letters = [t.get_text() for t in fig.axes[0].texts]
    assert letters[:4] == ["S", "A", "B", "C"]
    not_end = int((case_c.event_kind.values != "end").sum())  # 'end' gets no letter
    assert len(letters) == min(not_end, plot.histories.LETTERED)
    plt.close(fig)


def test_3d_trajectory_has_three_labelled_axes(tmp_path, case_c):
    ax = plot.trajectory_3d(case_c, surface=True)
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "dx/dt [m/s]"
    assert ax.get_zlabel() == "d²x/dt² [m/s²]"
    # the x-v projection lies on a floor below the trajectory
    projection = ax.lines[0].get_data_3d()
    assert np.ptp(projection[2]) == 0 and projection[2][0] < case_c.a.min()
    ax.figure.savefig(tmp_path / "3d.png")
    plt.close(ax.figure)
    assert_image(tmp_path / "3d.png")


def test_x_a_shades_the_spring_energies(case_c):
    ax = plot.x_a_with_energy(case_c)
    labels = [t.get_text() for t in ax.texts if t.get_text().startswith("E_S")]
    # E_S1 = k1 (3 - l)^2 / 2 = 8 J at the start; E_S2 from the first minimum
    x_min = case_c.event_x.values[list(case_c.event_kind.values).index("turn")]
    assert labels == ["E_S1 = 8 J", f"E_S2 = {0.5 * 4 * x_min**2:.3g} J"]
    plt.close(ax.figure)


@pytest.mark.slow
def test_animation_gif(tmp_path, case_c):
    from PIL import Image

    path = plot.animate(case_c, tmp_path / "a.gif", frames=12)
    with Image.open(path) as im:
        assert im.n_frames == 12 and im.size[0] > 300


@pytest.mark.parametrize("draw", ["period_amplitude", "period_image"])
def test_maps(tmp_path, sweep_file, draw):
    with open_file(sweep_file) as ds:
        ax = getattr(plot, draw)(ds, along="c")
    ax.figure.savefig(tmp_path / "m.png")
    plt.close(ax.figure)
    assert_image(tmp_path / "m.png")


def run_cli(*args):
    return run_command("sweep", *args)


@pytest.mark.parametrize("kind,suffix", [("history", "png"), ("trajectories", "png"),
                                         ("3d", "png"), ("spectrum", "png"),
                                         ("animation", "gif")])
@pytest.mark.slow
def test_sweep_plot_on_a_run(tmp_path, case_c, kind, suffix):
    data = write_netcdf(case_c, tmp_path / "run.nc")
    out = tmp_path / f"fig.{suffix}"
    res = run_cli("plot", str(data), "--kind", kind, "-o", str(out), "--frames", "15")
    assert res.returncode == 0, res.stderr
    assert_image(out)


@pytest.mark.parametrize("kind", ["map", "map-image"])
@pytest.mark.slow
def test_sweep_plot_on_a_sweep(tmp_path, sweep_file, kind):
    out = tmp_path / "map.png"
    res = run_cli("plot", str(sweep_file), "--kind", kind, "-o", str(out))
    assert res.returncode == 0, res.stderr
    assert_image(out)


@pytest.mark.slow
def test_sweep_plot_refuses_what_is_not_ours(tmp_path, sweep_file):
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"x": ("t", np.zeros(3))}).to_netcdf(foreign)
    for args, needle in (([str(foreign)], "was not written by gapvib"),
                         ([str(tmp_path / "none.nc")], "no such file"),
                         ([str(sweep_file), "--kind", "history"], "does not apply")):
        out = tmp_path / "x.png"
        res = run_cli("plot", *args, "-o", str(out))
        assert res.returncode == 2 and needle in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1 and not out.exists()


@pytest.mark.slow
def test_paper_figures_script(tmp_path, monkeypatch):
    run_script(monkeypatch, "paper_figures.py", tmp_path)
    for n in range(2, 8):
        assert_image(tmp_path / f"fig{n}.png")


@pytest.mark.slow
def test_walkthrough_runs_to_the_end(tmp_path, monkeypatch):
    run_script(monkeypatch, "walkthrough.py", tmp_path)
    for name in ("case_c_history.png", "case_c_trajectories.png", "map.png", "fit.png"):
        assert_image(tmp_path / name)
    assert (tmp_path / "map.nc").is_file()


@pytest.mark.slow
def test_walkthrough_runs_as_a_notebook_in_a_jupyter_kernel(tmp_path, monkeypatch):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    notebook = jupytext.read(SCRIPTS / "walkthrough.py")
    assert sum(cell.cell_type == "code" for cell in notebook.cells) >= 4
    monkeypatch.setenv("WALKTHROUGH_OUT", str(tmp_path))
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code"
               for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    printed = "".join(o.get("text", "") for o in outputs if o.get("name") == "stdout")
    assert "stuck at t =" in printed and "95 % interval" in printed
    for name in ("case_c_history.png", "case_c_trajectories.png", "map.png", "fit.png"):
        assert_image(tmp_path / name)
