"""Branches of periodic orbits by pseudo-arclength continuation, against closed forms,
brute-force steady states (stable orbits only) and scipy.

References: the linear frequency-response function and its monodromy; Den Hartog's
closed form (no stops); ``sweep.frequency_response`` at tolerance 1e-13, an
independent method (running the motion until it repeats) valid for stable orbits only;
scipy solutions with their own event logic (``tests/baselines.scipy_forced``) for an
unstable orbit.
"""

import math

import numpy as np
import pytest
from baselines import scipy_forced
from test_orbits import den_hartog

import sweep

#: A bilinear clearance oscillator with a hysteresis band (k1 != k2).
HYSTERESIS = dict(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0)
#: The frequency-response benchmark's oscillator at l = 0.5 (symmetric springs).
SYMMETRIC = dict(m=1.0, k1=4.0, k2=4.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0)
#: One stiff stop (period doubling near omega = 2.8).
ONE_STOP = dict(m=1.0, k1=25.0, k2=1.0, l=0.0, c=0.05, ffmax=0.0, f0=1.0)


def points(branch):
    """The branch's points (NaN padding dropped) as a Dataset on ``point``."""
    return branch.isel(point=slice(0, int(branch.points)))


def specials(branch, name):
    return np.array([name in s.split() for s in branch.special.values])


@pytest.fixture(scope="module")
def hysteresis():
    branch = points(sweep.continuation(HYSTERESIS, 1.7, 2.4, step=0.02))
    grid = np.round(np.arange(1.7, 2.4001, 0.02), 10)
    brute = sweep.frequency_response({"omega": grid}, HYSTERESIS | {"omega": 1.7},
                                     tolerance=1e-13, max_periods=20000)
    return branch, grid, brute


@pytest.mark.parametrize("c", [0.1, 3.0])
def test_linear_branch_is_the_frequency_response(c):
    m, k, f0 = 1.0, 1.0, 1.0
    branch = points(sweep.continuation(dict(m=m, k1=k, k2=k, l=0.0, c=c, ffmax=0.0, f0=f0),
                                       0.5, 4.0, step=0.0175))
    assert str(branch.branch_end.values) == "stop"
    omega = branch.omega.values
    assert omega[0] == 0.5 and omega[-1] == pytest.approx(4.0, rel=1e-12)
    assert np.all(np.diff(omega) > 0) and np.max(np.diff(omega)) <= 0.0175 * (1 + 1e-12)
    np.testing.assert_allclose(branch.amplitude, f0 / np.hypot(k - m * omega**2, c * omega),
                               rtol=1e-10)
    period = 2 * np.pi / omega
    mu = branch.multiplier_real.values + 1j * branch.multiplier_imag.values
    g = c / (2 * m)
    if g * g < k / m:
        np.testing.assert_allclose(np.abs(mu), np.exp(-g * period)[:, None] * [1, 1],
                                   rtol=1e-10)
    else:
        rate = math.sqrt(g * g - k / m)
        np.testing.assert_array_equal(mu.imag, 0.0)
        np.testing.assert_allclose(mu.real, np.stack([np.exp((-g + rate) * period),
                                                      np.exp((-g - rate) * period)], 1),
                                   rtol=1e-10)
    assert np.all(branch.stable == 1) and not branch.special.values.any()


def test_stable_points_equal_brute_force_steady_states(hysteresis):
    branch, _, _ = hysteresis
    moduli = np.hypot(branch.multiplier_real, branch.multiplier_imag).max("multiplier")
    keep = np.flatnonzero(((moduli < 0.99) & (branch.family == 0)).values)
    assert keep.size > 30
    for i in keep:
        # the motion run to its steady state from a perturbed start (near a fold the
        # basin is too small for a sweep's previous state to be in it)
        params = sweep.Params(**HYSTERESIS, omega=float(branch.omega[i]))
        a = float(branch.amplitude[i])
        brute = sweep.steady_state(params, float(branch.orbit_x0[i]) + 1e-4 * a,
                                   float(branch.orbit_v0[i]), tolerance=1e-13,
                                   max_periods=20000)
        assert float(brute.steady_period_ratio) == 1
        for name in ("amplitude", "x_max", "x_min"):
            assert float(brute[f"steady_{name}"]) == pytest.approx(
                float(branch[name][i]), rel=1e-9, abs=1e-9 * a), (i, name)


def test_two_folds_bound_the_jumps_of_the_brute_force_sweeps(hysteresis):
    branch, grid, brute = hysteresis
    folds = branch.omega.values[specials(branch, "fold")]
    assert folds.size == 2
    up = brute.amplitude.sel(direction="up").values
    down = brute.amplitude.sel(direction="down").values
    band = np.flatnonzero(np.abs(up - down) > 1e-6 * up)
    assert band.size > 3 and np.all(np.diff(band) == 1)
    # the up sweep stays on the upper branch to grid[band[-1]] and jumps before the next
    assert grid[band[-1]] < folds.max() < grid[band[-1] + 1]
    # the down sweep stays on the lower branch to grid[band[0]] and jumps before the next
    assert grid[band[0] - 1] < folds.min() < grid[band[0]]
    # a fold is where a multiplier is 1 and the branch turns back
    mu = branch.multiplier_real.values[specials(branch, "fold")]
    np.testing.assert_allclose(np.max(mu, axis=1), 1.0, atol=1e-6)


def test_the_middle_orbit_is_unstable_and_confirmed_by_scipy(hysteresis):
    branch, _, sweeps = hysteresis
    omega = 2.06
    fold_at = np.flatnonzero(specials(branch, "fold"))
    middle = branch.isel(point=slice(fold_at[0], fold_at[1] + 1))
    near = int(np.argmin(np.abs(middle.omega.values - omega)))
    guess = (float(middle.orbit_x0[near]), float(middle.orbit_v0[near]))
    params = sweep.Params(**HYSTERESIS, omega=omega)
    orbit = sweep.periodic_orbit(params, guess=guess)
    assert int(orbit.stable) == 0
    mu = float(orbit.multiplier_real[0])
    assert mu > 1 and float(orbit.multiplier_imag[0]) == 0.0
    # three orbits at this frequency: the middle one between the sweeps' two
    low, high = sorted(sweeps.amplitude.sel(omega=omega).values)
    assert low * (1 + 1e-3) < float(orbit.steady_amplitude) < high * (1 - 1e-3)
    # scipy, with its own event logic, returns to the state after one period
    z = np.array([float(orbit.orbit_x0), float(orbit.orbit_v0)])
    period = 2 * math.pi / omega
    args = (1.0, 4.0, 8.0, 0.5, 0.2, 0.1, 1.0, omega)
    _, end = scipy_forced(*args, *z, period)
    np.testing.assert_allclose(end, z, atol=1e-8)
    # a perturbation along the unstable direction grows by mu per period
    values, vectors = np.linalg.eig(_jacobian(params, z))
    e = np.real(vectors[:, np.argmax(np.abs(values))])
    amplitude = float(orbit.steady_amplitude)
    state = z + 1e-9 * amplitude * e / np.linalg.norm(e)
    deviations = [np.linalg.norm(state - z)]
    while deviations[-1] < 1e-4 * amplitude:
        _, state = scipy_forced(*args, *state, period)
        state = np.array(state)
        deviations.append(np.linalg.norm(state - z))
    ratios = np.array(deviations[1:]) / np.array(deviations[:-1])
    inside = np.array(deviations[1:]) < 1e-4 * amplitude
    assert inside.sum() >= 3
    np.testing.assert_allclose(ratios[inside], mu, rtol=0.01)


def _jacobian(params, z):
    from sweep._kernels.monodromy import strobe_map
    from sweep.motion.checks import model_record

    return strobe_map(model_record(params), z[0], z[1], 1)[2]


def test_family_points_are_centred_and_their_amplitude_is_brute_forces(hysteresis):
    branch, _, _ = hysteresis
    family = branch.isel(point=np.flatnonzero(branch.family.values == 1))
    assert family.sizes["point"] > 5
    l = HYSTERESIS["l"]
    np.testing.assert_allclose(family.x_max + family.x_min, l, atol=1e-12)
    np.testing.assert_allclose(family.family_shift_max, 0.5 * (l - 2 * family.amplitude),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(family.family_shift_min, -family.family_shift_max)
    ends = branch.special.values[specials(branch, "family_end")]
    assert list(ends) == ["grazing_1 grazing_2 family_end"]
    end = branch.isel(point=np.flatnonzero(specials(branch, "family_end")))
    np.testing.assert_allclose(2 * end.amplitude, l, rtol=1e-10)
    # near the family's end a sweep's previous state, off centre, can touch a spring and
    # be kicked onto a coexisting orbit with contacts: compare away from it
    omega = np.sort(family.omega.values[family.omega.values > 2.0])[::3]
    brute = sweep.frequency_response({"omega": omega}, HYSTERESIS | {"omega": omega[0]},
                                     tolerance=1e-13, max_periods=20000)
    got = family.amplitude.values[np.isin(family.omega.values, omega)]
    order = np.argsort(family.omega.values[np.isin(family.omega.values, omega)])
    # the down sweep follows the lower branch, where the family is, to the lower fold
    np.testing.assert_allclose(got[order], brute.amplitude.sel(direction="down"), rtol=1e-9)


def test_symmetric_springs_break_symmetry_at_branch_points():
    branch = points(sweep.continuation(SYMMETRIC, 1.2, 0.8, step=0.0175))
    at = np.flatnonzero(specials(branch, "branch_point"))
    assert at.size >= 1
    before = branch.isel(point=slice(0, at[0] + 1))
    # the branch it was found on is symmetric: x -> l - x with a half-period shift
    np.testing.assert_allclose(before.penetration_1, before.penetration_2, rtol=1e-7)
    # at a pitchfork a multiplier is 1 and the branch does not turn back
    assert np.max(branch.multiplier_real.values[at[0]]) == pytest.approx(1.0, abs=1e-5)
    other = points(sweep.continuation(SYMMETRIC, 0.8, 1.2, step=0.0175,
                                      from_point=(branch, int(at[0]))))
    assert other.special.values[0] == "branch_point"
    assert int(other.points) > 3
    difference = np.abs(other.penetration_1 - other.penetration_2).values
    assert np.max(difference) > 1e-2
    # and its points are orbits: the map returns each to itself
    for i in (1, int(other.points) // 2, int(other.points) - 1):
        params = sweep.Params(**SYMMETRIC, omega=float(other.omega[i]))
        z = np.array([float(other.orbit_x0[i]), float(other.orbit_v0[i])])
        ds = sweep.simulate(params, *z, t_end=2 * np.pi / params.omega, dt=0.01)
        np.testing.assert_allclose([float(ds.x[-1]), float(ds.v[-1])], z, atol=1e-11)


def test_period_doubling_and_the_period_two_branch_from_it():
    branch = points(sweep.continuation(ONE_STOP, 2.0, 3.0, step=0.02))
    at = np.flatnonzero(specials(branch, "period_doubling"))
    assert at.size >= 1
    w_pd = float(branch.omega[at[0]])
    assert np.min(branch.multiplier_real.values[at[0]]) == pytest.approx(-1.0, abs=1e-6)
    grid = np.round(np.arange(2.0, 3.0001, 0.02), 10)
    brute = sweep.frequency_response({"omega": grid}, ONE_STOP | {"omega": 2.0},
                                     tolerance=1e-12, max_periods=20000, max_order=4)
    ratio = brute.period_ratio.sel(direction="up").values
    first_two = grid[np.flatnonzero(ratio == 2)[0]]
    last_one = grid[(ratio == 1) & (grid < first_two)].max()
    assert last_one < w_pd < first_two
    doubled = points(sweep.continuation(ONE_STOP, 2.0, 3.0, step=0.02,
                                        from_point=(branch, int(at[0]))))
    assert int(doubled.attrs["order"]) == 2 and int(doubled.points) > 3
    moduli = np.hypot(doubled.multiplier_real, doubled.multiplier_imag).max("multiplier")
    stable = doubled.isel(point=np.flatnonzero(moduli.values < 0.99))
    assert stable.sizes["point"] > 0
    for i in range(0, stable.sizes["point"], max(1, stable.sizes["point"] // 3)):
        params = sweep.Params(**ONE_STOP, omega=float(stable.omega[i]))
        steady = sweep.steady_state(params, float(stable.orbit_x0[i]) + 1e-3,
                                    float(stable.orbit_v0[i]), tolerance=1e-13,
                                    max_periods=20000, max_order=4)
        assert float(steady.steady_period_ratio) == 2
        assert float(steady.steady_amplitude) == pytest.approx(float(stable.amplitude[i]),
                                                               rel=1e-9)


def test_coulomb_friction_branch_is_den_hartogs():
    branch = points(sweep.continuation(dict(m=1.0, k1=1.0, k2=1.0, l=0.0, c=0.0, ffmax=0.5,
                                            f0=1.0), 1.1, 4.0, step=0.03))
    assert str(branch.branch_end.values) == "stop"
    # Den Hartog's solution is for motion without stops: it has none here
    np.testing.assert_array_equal(branch.stick_fraction, 0.0)
    expected = [den_hartog(r, 0.5) for r in branch.omega.values]
    np.testing.assert_allclose(branch.amplitude, expected, rtol=1e-8)


def test_continued_in_f0():
    # linear: the amplitude is proportional to f0
    line = points(sweep.continuation(dict(m=1.0, k1=1.0, k2=1.0, l=0.0, c=0.1, ffmax=0.0,
                                          omega=1.3), 0.5, 3.0, parameter="f0", step=0.05))
    f0 = line.f0.values
    assert f0[0] == 0.5 and f0[-1] == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(line.amplitude, f0 / math.hypot(1 - 1.3**2, 0.1 * 1.3),
                               rtol=1e-10)
    # with a clearance: two folds in f0, bounding the jumps of a brute-force f0 sweep
    params = {k: v for k, v in HYSTERESIS.items() if k != "f0"} | {"omega": 2.05}
    branch = points(sweep.continuation(params, 0.3, 2.0, parameter="f0", step=0.02))
    folds = np.sort(branch.f0.values[specials(branch, "fold")])
    assert folds.size == 2
    grid = np.round(np.arange(0.3, 2.0001, 0.02), 10)
    brute = sweep.frequency_response({"f0": grid}, params, tolerance=1e-12,
                                     max_periods=20000)
    up = brute.amplitude.sel(direction="up").values
    down = brute.amplitude.sel(direction="down").values
    band = np.flatnonzero(np.abs(up - down) > 1e-6 * up)
    assert band.size > 3 and np.all(np.diff(band) == 1)
    assert grid[band[-1]] < folds[1] < grid[band[-1] + 1]
    assert grid[band[0] - 1] < folds[0] < grid[band[0]]


def test_several_branches_in_parallel_equal_one_at_a_time():
    together = sweep.continuation(HYSTERESIS, 2.3, 2.0, step=0.03,
                                  axes={"c": [0.2, 0.3]}, threads=2)
    assert together.sizes["c"] == 2 and together.omega.dims == ("c", "point")
    for c in (0.2, 0.3):
        alone = sweep.continuation(HYSTERESIS | {"c": c}, 2.3, 2.0, step=0.03)
        n = int(alone.points)
        got = together.sel(c=c)
        assert int(got.points) == n
        np.testing.assert_array_equal(got.amplitude.values[:n], alone.amplitude.values[:n])
        assert np.all(np.isnan(got.amplitude.values[n:]))
        assert np.all(got.stable.values[n:] == -1)


def test_max_points_is_said():
    branch = sweep.continuation(HYSTERESIS, 1.7, 2.4, step=0.02, max_points=5)
    assert int(branch.points) == 5 and str(branch.branch_end.values) == "max_points"


@pytest.mark.parametrize("kwargs, message", [
    (dict(params=HYSTERESIS | {"f0": 0.0}, start=1.0, stop=2.0), "needs forcing"),
    (dict(params=HYSTERESIS, start=1.0, stop=1.0), "start and stop must differ"),
    (dict(params=HYSTERESIS, start=1.0, stop=2.0, parameter="c"), "parameter must be one of"),
    (dict(params=HYSTERESIS, start=1.0, stop=2.0, axes={"omega": [1, 2]}),
     "omega is the continued parameter"),
    (dict(params=HYSTERESIS, start=1.0, stop=2.0, guess=(1.0,)), "guess must be two"),
    (dict(params=HYSTERESIS, start=-1.0, stop=2.0), "must be > 0"),
    (dict(params=HYSTERESIS, start=1.0, stop=2.0, step=0.0), "step must be > 0"),
])
def test_bad_continuation_input_is_one_line(kwargs, message):
    with pytest.raises(ValueError, match=message) as info:
        sweep.continuation(**kwargs)
    assert "\n" not in str(info.value)


def test_from_point_must_be_a_switching_point_in_range(hysteresis):
    branch, _, _ = hysteresis
    with pytest.raises(ValueError, match="from_point index must be"):
        sweep.continuation(HYSTERESIS, 1.7, 2.4, from_point=(branch, 10**6))
    with pytest.raises(ValueError, match="must be a period_doubling or branch_point"):
        sweep.continuation(HYSTERESIS, 1.7, 2.4, from_point=(branch, 1))


# ------------------------------------------------------------------ the command line
from sweep.cli import main  # noqa: E402
from sweep.io import read_netcdf  # noqa: E402

TOML = """
[params]
k1 = 4.0
k2 = 8.0
l = 0.5
c = 0.2
ffmax = 0.1
f0 = 1.0

[continuation]
parameter = "omega"
start = 2.3
stop = 1.8
step = 0.02

[run]
tolerance = 1e-12
"""


def test_sweep_continue_writes_the_branch_of_the_api(tmp_path, capsys):
    config = tmp_path / "branch.toml"
    config.write_text(TOML)
    out = tmp_path / "branch.nc"
    assert main(["continue", str(config), "-o", str(out)]) == 0
    assert "special points" in capsys.readouterr().err
    with read_netcdf(out) as ds:
        assert ds.attrs["kind"] == "branch" and ds.attrs["parameter"] == "omega"
        expected = sweep.continuation(HYSTERESIS, 2.3, 1.8, step=0.02)
        n = int(expected.points)
        np.testing.assert_array_equal(ds.amplitude.values[:n], expected.amplitude.values[:n])
        assert list(ds.special.values[:n]) == list(expected.special.values[:n])
        assert int(ds.stable.values[0]) in (0, 1)
    for extra in ([], ["--kind", "multipliers"]):
        picture = tmp_path / f"branch{len(extra)}.png"
        assert main(["plot", str(out), "-o", str(picture), *extra]) == 0
        assert picture.stat().st_size > 10_000


def test_plot_over_a_brute_force_response(tmp_path):
    branch = tmp_path / "branch.nc"
    response = tmp_path / "response.nc"
    from sweep.io import write_netcdf

    write_netcdf(sweep.continuation(HYSTERESIS, 1.8, 2.3, step=0.05), branch)
    write_netcdf(sweep.frequency_response({"omega": np.linspace(1.8, 2.3, 12)},
                                          HYSTERESIS | {"omega": 1.8}), response)
    picture = tmp_path / "over.png"
    assert main(["plot", str(branch), "--over", str(response), "-o", str(picture)]) == 0
    assert picture.stat().st_size > 10_000
    assert main(["plot", str(response), "--over", str(branch), "-o", str(picture)]) == 2


def test_switching_branches_from_a_file(tmp_path):
    from sweep.io import write_netcdf

    first = tmp_path / "one.nc"
    branch = sweep.continuation(ONE_STOP, 2.0, 3.0, step=0.02)
    write_netcdf(branch, first)
    index = int(np.flatnonzero(specials(points(branch), "period_doubling"))[0])
    config = tmp_path / "two.toml"
    config.write_text(TOML.replace("k2 = 8.0", "k2 = 1.0").replace("k1 = 4.0", "k1 = 25.0")
                      .replace("l = 0.5", "l = 0.0").replace("c = 0.2", "c = 0.05")
                      .replace("ffmax = 0.1", "ffmax = 0.0")
                      .replace("start = 2.3\nstop = 1.8", "start = 2.0\nstop = 3.0")
                      .replace('parameter = "omega"',
                               f'parameter = "omega"\nfrom_file = "{first}"\n'
                               f"from_point = {index}"))
    out = tmp_path / "two.nc"
    assert main(["continue", str(config), "-o", str(out)]) == 0
    with read_netcdf(out) as ds:
        assert int(ds.attrs["order"]) == 2 and ds.special.values[0] == "period_doubling"


@pytest.mark.parametrize("edit, message", [
    (("f0 = 1.0", "f0 = 0.0"), "needs forcing"),
    (("stop = 1.8", "stop = 2.3"), "start and stop must differ"),
    (('parameter = "omega"', 'parameter = "c"'), "parameter must be one of"),
    (("f0 = 1.0", "f0 = 1.0\nomega = 2.0"), "omega is the continued parameter"),
    (("[run]", "[sweep]\nomega = [1.0, 2.0]\n[run]"), "omega is the continued parameter"),
    (("[run]", "[sweep]\nc = [0.1]\n[run]"), "c is set in both"),
    (("step = 0.02", "step = 0.02\nspeed = 3"), "unknown key \\[continuation\\] speed"),
    (("step = 0.02", 'step = 0.02\nfrom_file = "x.nc"'), "go together"),
])
def test_bad_continue_input_is_one_line_exit_2_and_no_file(tmp_path, capsys, edit, message):
    config = tmp_path / "bad.toml"
    config.write_text(TOML.replace(*edit))
    out = tmp_path / "branch.nc"
    assert main(["continue", str(config), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error:" in err
    assert re_search(message, err)
    assert not out.exists() and not list(tmp_path.glob("*.part"))


def test_from_point_out_of_range_on_the_command_line(tmp_path, capsys):
    from sweep.io import write_netcdf

    first = tmp_path / "one.nc"
    write_netcdf(sweep.continuation(HYSTERESIS, 2.3, 2.1, step=0.05), first)
    config = tmp_path / "bad.toml"
    config.write_text(TOML.replace('parameter = "omega"', f'parameter = "omega"\nfrom_file = '
                                   f'"{first}"\nfrom_point = 999'))
    out = tmp_path / "two.nc"
    assert main(["continue", str(config), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "from_point index must be" in err and err.count("\n") == 1
    assert not out.exists()


def re_search(pattern, text):
    import re

    return re.search(pattern, text) is not None


def test_pictures_keep_every_marker_in_sight():
    """Two special points at one point of a branch are drawn one inside the other, the
    later smaller and on top; on the multipliers' plane only the multiplier a special
    point is about is ringed, so that the zeros a stick phase puts at the origin stay in
    sight, and are counted in the legend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ds = sweep.continuation(HYSTERESIS, 2.3, 1.8, step=0.05).load()
    special = ds.special.values.astype(object)
    special[3], special[4] = "family_end grazing_2", "fold"
    ds["special"] = (ds.special.dims, special)
    ax = sweep.plot.branch(ds)
    at = [line for line in ax.lines if line.get_marker() in ("P", "v")
          and np.allclose(line.get_xdata(), ds.omega.values[3])]
    (end,), (graze,) = ([line for line in at if line.get_marker() == m] for m in "Pv")
    assert graze.get_zorder() > end.get_zorder()
    assert graze.get_markersize() < end.get_markersize()
    plt.close("all")
    real, imag = ds.multiplier_real.values.copy(), ds.multiplier_imag.values.copy()
    real[4, 1] = imag[4, 1] = 0.0  # the second multiplier of a stick phase
    ds["multiplier_real"] = (ds.multiplier_real.dims, real)
    ds["multiplier_imag"] = (ds.multiplier_imag.dims, imag)
    ax = sweep.plot.multipliers(ds)
    rings = [c for c in ax.collections if len(c.get_offsets()) and
             not np.any(c.get_facecolor()[:, 3])]
    ringed = np.concatenate([c.get_offsets() for c in rings])
    assert not np.any(np.all(ringed == 0.0, axis=1)), ringed
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "0 (a stick phase): 1 point" in labels, labels
    plt.close("all")
