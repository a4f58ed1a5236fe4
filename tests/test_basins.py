"""Basins of attraction: against the closed form of the linear oscillator, the stable
points of a branch found by continuation, scipy runs restarted at every event, and the
properties every attractor must have on seeded random scenes."""

import math
import signal
import sys

import numpy as np
import pytest
import xarray as xr

import sweep
from baselines import scipy_forced
from helpers import read_terminal, run_on_terminal
from sweep._kernels.monodromy import strobe_map
from sweep.cli.commands import main
from sweep.motion.checks import model_record

#: Springs of 4 and 8 N/m about a clearance of 0.5 m, with friction: inside the jump
#: region at omega = 2.1 rad/s a large orbit that enters both springs and a family in
#: the gap are both stable.
BISTABLE = dict(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0)
#: A bilinear oscillator against a hard one-sided stop (stiffness ratio 100).
HARD_STOP = dict(m=1.0, k1=100.0, k2=1.0, l=0.0, c=0.1, ffmax=0.0, f0=1.0)
OMEGA = 2.1
GRID = {"x0": np.linspace(-2.0, 2.5, 25), "v0": np.linspace(-4.0, 4.0, 25)}


@pytest.fixture(scope="module")
def bistable():
    return sweep.basins(dict(BISTABLE, omega=OMEGA), GRID)


def _points(ds, i):
    order = int(ds.attractor_order[i])
    return np.array([ds.attractor_poincare_x.values[i, :order],
                     ds.attractor_poincare_v.values[i, :order]])


def test_a_linear_forced_oscillator_has_one_attractor_with_the_whole_plane():
    m, k, c, f0, w = 1.3, 5.0, 0.4, 0.8, 1.7
    ds = sweep.basins(dict(m=m, k1=k, k2=k, l=0.0, c=c, ffmax=0.0, f0=f0, omega=w),
                      {"x0": np.linspace(-3, 3, 9), "v0": np.linspace(-5, 5, 7)})
    assert ds.sizes["attractor"] == 1 and np.all(ds.basin.values == 0)
    assert float(ds.basin_fraction[0]) == 1.0 and float(ds.basin_fraction_stderr[0]) == 0.0
    # x = X cos(w t - phi) at phase 0: x = X cos(phi), v = X w sin(phi)
    amplitude = f0 / math.hypot(k - m * w * w, c * w)
    phi = math.atan2(c * w, k - m * w * w)
    assert float(ds.attractor_amplitude[0]) == pytest.approx(amplitude, rel=1e-9)
    assert _points(ds, 0)[:, 0] == pytest.approx(
        [amplitude * math.cos(phi), amplitude * w * math.sin(phi)], abs=1e-9)
    assert float(ds.attractor_lyapunov[0]) == pytest.approx(-c / (2 * m), rel=1e-9)
    assert ds.attractor_kind.item() == "orbit" and int(ds.attractor_stable[0]) == 1


def test_the_attractors_are_the_stable_orbits_of_the_branch(bistable):
    """The branch of orbits by continuation crosses omega = 2.1 rad/s on stable segments
    exactly as many times as there are attractors, and the orbit solved from each such
    crossing is an attractor's orbit to 1e-8."""
    branch = sweep.continuation(BISTABLE, 4.0, 0.5, step=0.0175)
    omega, stable = branch.omega.values, branch.stable.values == 1
    crossings = [i for i in range(omega.size - 1)
                 if (omega[i] - OMEGA) * (omega[i + 1] - OMEGA) <= 0 and stable[i]
                 and stable[i + 1]]
    assert bistable.sizes["attractor"] == len(crossings) == 2
    matched = set()
    for i in crossings:
        guess = (float(branch.orbit_x0[i]), float(branch.orbit_v0[i]))
        orbit = sweep.periodic_orbit(sweep.Params(**BISTABLE, omega=OMEGA), guess)
        z = np.array([float(orbit.orbit_x0), float(orbit.orbit_v0)])
        distance = [np.abs(_points(bistable, j)[:, 0] - z).max()
                    for j in range(bistable.sizes["attractor"])]
        assert min(distance) < 1e-8
        matched.add(int(np.argmin(distance)))
    assert matched == {0, 1}
    assert sorted(bistable.attractor_kind.values) == ["family", "orbit"]
    assert np.all(bistable.attractor_stable.values == 1)
    assert float(bistable.basin_fraction.sum()) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.slow
def test_starts_from_each_basin_end_on_their_attractor_under_scipy(bistable):
    """Three starts drawn at random from each basin, run by scipy restarted at every
    event for 150 forcing periods, end on the labelled orbit (a family: on one of its
    members, the same velocity at phase 0 and x within the family's shifts)."""
    rng = np.random.default_rng(7)
    period = 2.0 * math.pi / OMEGA
    labels = bistable.basin.values
    for a in range(bistable.sizes["attractor"]):
        cells = np.argwhere(labels == a)
        for i, j in cells[rng.choice(len(cells), 3, replace=False)]:
            z = (float(bistable.x0[i]), float(bistable.v0[j]))
            for _ in range(150):
                z = scipy_forced(**BISTABLE, omega=OMEGA, x0=z[0], v0=z[1], t_end=period)[1]
            x, v = _points(bistable, a)[:, 0]
            scale = float(bistable.attractor_amplitude[a])
            if bistable.attractor_kind.values[a] == "family":
                shift = BISTABLE["l"] - 2.0 * scale
                assert abs(z[1] - v) < 1e-6 * scale * OMEGA
                assert abs(z[0] - x) <= 0.5 * shift + 1e-9
            else:
                assert np.abs(np.array(z) - (x, v)).max() < 1e-6 * scale * OMEGA


@pytest.mark.parametrize("seed", range(6))
def test_every_attractor_is_a_distinct_stable_orbit_on_random_scenes(seed):
    """Asymmetric springs, a gap, friction on or off, a random frequency: each attractor
    is a fixed point of its stroboscopic map to 1e-9 of its amplitude, stable, with a
    negative exponent (0 for a family), no two are one orbit, and the fractions add up."""
    rng = np.random.default_rng(400 + seed)
    f0 = rng.uniform(0.5, 2.0)
    p = sweep.Params(m=rng.uniform(0.5, 2.0), k1=rng.uniform(1, 10), k2=rng.uniform(1, 10),
                     l=rng.uniform(0.0, 1.0), c=rng.uniform(0.1, 0.5),
                     ffmax=rng.choice([0.0, rng.uniform(0.02, 0.3) * f0]), f0=f0,
                     omega=rng.uniform(0.5, 4.0))
    ds = sweep.basins(p, {"x0": np.linspace(-2, 2, 11), "v0": np.linspace(-3, 3, 11)},
                      max_periods=600)
    model = model_record(p)
    for a in range(ds.sizes["attractor"]):
        z, order = _points(ds, a)[:, 0], int(ds.attractor_order[a])
        image = strobe_map(model, z[0], z[1], order)
        scale = max(float(ds.attractor_amplitude[a]), 1e-12)
        assert abs(image.x - z[0]) <= 1e-9 * scale and abs(image.v - z[1]) <= 1e-9 * scale * p.omega
        assert int(ds.attractor_stable[a]) == 1
        family = ds.attractor_kind.values[a] != "orbit"
        assert (float(ds.attractor_lyapunov[a]) == 0.0) if family else \
            float(ds.attractor_lyapunov[a]) < 0.0
        for b in range(a):
            if int(ds.attractor_order[b]) == order:
                other = _points(ds, b)
                assert not any(np.abs(np.roll(other, r, axis=1) - _points(ds, a)).max()
                               < 1e-6 * scale for r in range(order))
    total = float(ds.basin_fraction.sum() + ds.unresolved_fraction)
    assert total == pytest.approx(1.0, abs=1e-12)
    assert np.array_equal(np.unique(ds.basin.values[ds.basin.values >= 0]),
                          np.arange(ds.sizes["attractor"]))


BASINS_TOML = """
[params]
k1 = 4.0
k2 = 8.0
l = 0.5
c = 0.2
ffmax = 0.1
f0 = 1.0
omega = 2.1
[sweep]
x0 = {start = -2.0, stop = 2.5, num = 12}
v0 = {start = -4.0, stop = 4.0, num = 10}
"""


def test_sweep_basins_writes_its_file_and_its_picture(tmp_path, capsys):
    config, out, png = tmp_path / "b.toml", tmp_path / "b.nc", tmp_path / "b.png"
    config.write_text(BASINS_TOML)
    assert main(["basins", str(config), "-o", str(out), "--quiet"]) == 0
    assert "2 attractors (orbit of order 1" in capsys.readouterr().err
    with sweep.io.open_file(out) as ds:
        assert ds.attrs["kind"] == "basins" and ds.basin.dims == ("x0", "v0")
        assert ds.basin.shape == (12, 10) and ds.sizes["attractor"] == 2
    assert main(["plot", str(out), "-o", str(png)]) == 0
    assert png.stat().st_size > 20_000
    capsys.readouterr()
    config.write_text(BASINS_TOML.replace("[sweep]", "[sweep]\nl = [0.5]"))
    assert main(["basins", str(config), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds exactly x0 and v0" in err and len(err.splitlines()) == 1


def test_bad_basins_input_is_refused():
    forced = dict(BISTABLE, omega=OMEGA)
    with pytest.raises(ValueError, match="exactly x0 .* and v0"):
        sweep.basins(forced, {"x0": [0.0]})
    with pytest.raises(ValueError, match="basins need forcing"):
        sweep.basins(dict(forced, f0=0.0), GRID)
    with pytest.raises(ValueError, match="group_tolerance must be in"):
        sweep.basins(forced, GRID, group_tolerance=0.0)
    with pytest.raises(ValueError, match="v0"):
        sweep.basins(forced, {"x0": [0.0], "v0": [math.nan]})


@pytest.mark.slow
def test_a_map_of_attractors_counts_two_motions_between_the_fold_curves():
    """Over (omega, f0) the number of coexisting orbits of one forcing period changes
    where ``bifurcation_curve`` puts the folds of the branch: two between the curve's
    arms (below the cusp), one outside, for every cell farther than 0.07 rad/s from an
    arm; where every start settled, the largest exponent is that of the attractors
    (negative, or 0 for the family in the gap)."""
    branch = sweep.continuation(BISTABLE, 4.0, 0.5, step=0.0175)
    fold = next(i for i, s in enumerate(branch.special.values)
                if "fold" in s and float(branch.omega[i]) > 2.0)
    curve = sweep.bifurcation_curve(branch, fold, "f0", 0.3, 2.0)
    cusp = int(np.argmax(curve.f0.values))
    arms = [(curve.f0.values[:cusp + 1], curve.omega.values[:cusp + 1]),
            (curve.f0.values[cusp:][::-1], curve.omega.values[cusp:][::-1])]
    omega, f0 = np.linspace(1.6, 2.5, 19), np.array([0.6, 0.9, 1.2, 1.5, 1.8])
    params = {k: v for k, v in BISTABLE.items() if k != "f0"}
    ds = sweep.attractor_map(params, {"omega": omega, "f0": f0},
                             {"x0": [-1.5, -0.5, 0.0, 0.25, 0.5, 1.0, 2.0],
                              "v0": [-3.0, -1.0, 0.0, 1.0, 3.0]})
    assert ds.orbits_of_order_1.dims == ("omega", "f0")
    checked = 0
    for j, force in enumerate(f0):
        if force < curve.f0.values[cusp]:
            low, high = sorted(np.interp(force, f, w) for f, w in arms)
        else:
            low = high = math.inf  # above the cusp: no jump
        for i, w in enumerate(omega):
            count = int(ds.orbits_of_order_1[i, j])
            if low + 0.07 < w < high - 0.07:
                assert count == 2, (w, force)
                checked += 1
            elif w < low - 0.07 or w > high + 0.07:
                assert count == 1, (w, force)
                checked += 1
    assert checked >= 70
    settled = ds.unresolved_fraction.values == 0.0
    assert np.all(ds.largest_lyapunov.values[settled] <= 0.0)
    # where some starts settle on nothing the exponent says why: at omega = 2.45 rad/s,
    # f0 = 1.5 N a chaotic motion (an exponent near 0.05 1/s) coexists with the family
    assert float(ds.largest_lyapunov.sel(omega=2.45, f0=1.5)) > 0.02


def test_a_map_of_attractors_is_a_file_and_a_picture_with_its_fold_curve(tmp_path):
    from sweep.io import write_netcdf

    branch = sweep.continuation(BISTABLE, 4.0, 0.5, step=0.0175)
    fold = next(i for i, s in enumerate(branch.special.values)
                if "fold" in s and float(branch.omega[i]) > 2.0)
    write_netcdf(sweep.bifurcation_curve(branch, fold, "f0", 0.5, 1.2), tmp_path / "c.nc")
    params = {k: v for k, v in BISTABLE.items() if k != "f0"}
    ds = sweep.attractor_map(params, {"omega": np.linspace(1.8, 2.3, 6), "f0": [0.8, 1.0]},
                             {"x0": [-1.0, 0.25, 1.0], "v0": [0.0, 3.0]})
    write_netcdf(ds, tmp_path / "m.nc")
    with sweep.io.open_file(tmp_path / "m.nc") as back:
        assert back.attrs["kind"] == "attractors" and back.attrs["starts_per_cell"] == 6
        np.testing.assert_array_equal(back.attractors.values, ds.attractors.values)
    png = tmp_path / "m.png"
    assert main(["plot", str(tmp_path / "m.nc"), "--over", str(tmp_path / "c.nc"),
                 "-o", str(png)]) == 0
    assert png.stat().st_size > 20_000
    with pytest.raises(ValueError, match="exactly x0"):
        sweep.attractor_map(params, {"omega": [2.0], "f0": [1.0]}, {"x0": [0.0]})
    with pytest.raises(ValueError, match="not x0 or v0"):
        sweep.attractor_map(params, {"x0": [2.0]}, {"x0": [0.0], "v0": [0.0]})
    with pytest.raises(ValueError, match="needs forcing"):
        sweep.attractor_map(params, {"omega": [2.0], "f0": [0.0]}, {"x0": [0.0], "v0": [0.0]})


@pytest.mark.slow
def test_a_map_of_attractors_loses_the_period_one_orbit_across_the_period_doubling():
    """Against a hard stop the period-1 orbit doubles where ``bifurcation_curve`` puts
    the branch's period doubling in (omega, c): below the curve it is an attractor of
    every cell of the map, above it none is of one forcing period."""
    stop = {k: v for k, v in HARD_STOP.items() if k != "omega"}
    branch = sweep.continuation(stop, 1.5, 3.5, step=0.01)
    doubling = [i for i, s in enumerate(branch.special.values) if s == "period_doubling"]
    assert len(doubling) == 1
    curve = sweep.bifurcation_curve(branch, doubling[0], "c", 0.05, 0.3)
    c = np.array([0.1, 0.15, 0.2, 0.25])
    omega = np.linspace(2.3, 2.8, 11)
    ds = sweep.attractor_map({k: v for k, v in stop.items() if k != "c"},
                             {"omega": omega, "c": c},
                             {"x0": [-0.5, 0.0, 0.2], "v0": [-1.0, 0.0, 1.0]})
    checked = 0
    for j, damping in enumerate(c):
        at = np.interp(damping, curve.c.values, curve.omega.values)
        for i, w in enumerate(omega):
            if abs(w - at) > 0.03:
                assert int(ds.orbits_of_order_1[i, j]) == (1 if w < at else 0), (w, damping)
                checked += 1
    assert checked >= 40  # all but the cells at 2.55 rad/s, 0.013 rad/s from the curve


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_sweep_basins_ends_in_one_line_and_leaves_no_file(tmp_path, sig):
    config = tmp_path / "big.toml"
    config.write_text(BASINS_TOML.replace("num = 12", "num = 300").replace("num = 10",
                                                                         "num = 300"))
    out = tmp_path / "big.nc"
    proc, terminal = run_on_terminal([sys.executable, "-m", "sweep.cli", "basins",
                                      str(config), "-o", str(out), "--threads", "1"])
    assert "/90000" in read_terminal(terminal, until="/90000", timeout=120)
    proc.send_signal(sig)
    err = read_terminal(terminal, timeout=120)
    assert proc.wait(timeout=120) == 128 + sig
    assert "interrupted" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.toml"]


@pytest.mark.parametrize("chaotic", [False, True])
def test_basins_written_as_they_go_read_back_as_the_ones_in_memory(tmp_path, chaotic):
    """``output=``: the file, opened, is the Dataset of the run in memory (the history
    aside), however the starts are cut into blocks; against the hard stop at 2.8 rad/s
    (chaos) no start settles on an orbit of order <= 2, and the file has no attractor."""
    params = dict(HARD_STOP, omega=2.8) if chaotic else dict(BISTABLE, omega=OMEGA)
    starts = {"x0": np.linspace(-2.0, 2.5, 13), "v0": np.linspace(-4.0, 4.0, 9)}
    kwargs = dict(max_order=2, max_periods=300) if chaotic else {}
    memory = sweep.basins(params, starts, **kwargs)
    for chunk in (256, 7):
        path = tmp_path / f"b{chunk}.nc"
        with sweep.basins(params, starts, chunk=chunk, output=path, **kwargs) as written:
            written.load()
            assert written.attrs.pop("history")
            xr.testing.assert_identical(memory, written)
    assert sweep.basins(params, starts, chunk=7, **kwargs).identical(memory)
    assert (memory.sizes["attractor"] == 0) == chaotic
