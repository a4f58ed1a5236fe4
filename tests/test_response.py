"""Frequency-response sweeps against closed forms and independent solutions.

References: the linear frequency-response function; Den Hartog's 1931 closed form for
Coulomb friction without stops (``docs/numerical-methods.md``); scipy solutions with their own
force law and stick rule (tests/baselines.scipy_forced) for subharmonic orbits.
"""

import math

import numpy as np
import pytest
import xarray as xr
from baselines import scipy_forced

from sweep import frequency_response
from sweep.cli import main
from sweep.io import read_netcdf


def test_linear_amplitude_is_the_frequency_response_function():
    m, k, c, f0 = 1.0, 4.0, 0.4, 1.0
    omega = np.array([0.5, 1.5, 1.9, 2.0, 2.1, 3.0, 5.0])
    ds = frequency_response({"omega": omega}, dict(m=m, k1=k, k2=k, l=0.0, c=c, ffmax=0.0,
                                                   f0=f0), x0=0.3, transient=10,
                            tolerance=1e-13, max_periods=5000)
    expected = f0 / np.sqrt((k - m * omega**2) ** 2 + (c * omega) ** 2)
    for direction in ("up", "down"):
        got = ds.amplitude.sel(direction=direction).values
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=0)
        np.testing.assert_array_equal(ds.period_ratio.sel(direction=direction), 1.0)
        np.testing.assert_array_equal(ds.stick_fraction.sel(direction=direction), 0.0)


def test_coulomb_friction_without_stops_is_den_hartogs_closed_form():
    m, k, f0, ffmax = 1.0, 4.0, 1.0, 0.3
    omega = np.array([1.3, 2.6, 3.5])  # r = 0.65, 1.3, 1.75: away from 1 and 1/(2n+1)
    ds = frequency_response({"omega": omega}, dict(m=m, k1=k, k2=k, l=0.0, c=0.0,
                                                   ffmax=ffmax, f0=f0), x0=0.3,
                            transient=10, tolerance=1e-12, max_periods=20000)
    up = ds.sel(direction="up")
    # Den Hartog's solution holds only for motion without stops: confirm it first
    np.testing.assert_array_equal(up.stick_fraction, 0.0)
    np.testing.assert_array_equal(up.turns_per_period, 2.0)
    np.testing.assert_array_equal(up.period_ratio, 1.0)
    r = omega / math.sqrt(k / m)
    v = 1 / (1 - r**2)
    u = np.sin(np.pi / r) / (r * (1 + np.cos(np.pi / r)))
    expected = f0 / k * np.sqrt(v**2 - (ffmax / f0) ** 2 * u**2)
    np.testing.assert_allclose(up.amplitude.values, expected, rtol=1e-10, atol=0)


@pytest.fixture(scope="module")
def clearance_sweep():
    omega = np.linspace(1.0, 3.0, 41)
    return frequency_response({"omega": omega, "l": [0.0, 0.5]},
                              dict(k1=4, k2=4, c=0.2, ffmax=0.1, f0=1.0), transient=10,
                              tolerance=1e-10)


def test_up_and_down_sweeps_agree_away_from_the_hysteresis_band(clearance_sweep):
    amp = clearance_sweep.amplitude.sel(l=0.5)
    gap = np.abs(amp.sel(direction="up") - amp.sel(direction="down"))
    omega = clearance_sweep.omega.values
    # the clearance softens the resonance: the up sweep stays on the upper branch up to
    # about 1.9 rad/s, the down sweep drops off it near 1.9 and back near 1.4
    band = gap.values > 1e-6
    assert band.any() and gap.max() > 1.0
    assert np.all(gap.values[(omega < 1.8) | (omega > 2.0)] < 1e-8)
    jump = omega[band]
    assert 1.8 <= jump.min() and jump.max() <= 2.0
    # without clearance (a linear spring with light friction) no jump
    lin = clearance_sweep.amplitude.sel(l=0.0)
    assert np.all(np.abs(lin.sel(direction="up") - lin.sel(direction="down")) < 1e-8)


def test_penetrations_are_those_of_an_independent_solution_of_the_orbit(clearance_sweep):
    # from each stroboscopic state of a period-1 orbit, one forcing period of the scipy
    # solution (its own event logic) visits the same turning points: its extremes give
    # the penetrations past the gap [0, 0.5] and the amplitude
    ds = clearance_sweep.sel(l=0.5, direction="up")
    orbits = np.flatnonzero(ds.period_ratio.values == 1.0)
    assert orbits.size > 20
    args = dict(m=1.0, k1=4.0, k2=4.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0)
    for i in orbits[::4]:
        omega = float(ds.omega[i])
        x0, v0 = float(ds.poincare_x[i, -1]), float(ds.poincare_v[i, -1])
        events, _ = scipy_forced(*args.values(), omega, x0, v0, 2 * math.pi / omega)
        turns = [x0] + [x for _, kind, x in events if kind in ("turn", "stick")]
        high, low = max(turns), min(turns)
        assert float(ds.penetration_1[i]) == pytest.approx(max(high - 0.5, 0.0), abs=1e-8)
        assert float(ds.penetration_2[i]) == pytest.approx(max(-low, 0.0), abs=1e-8)
        assert float(ds.amplitude[i]) == pytest.approx((high - low) / 2, abs=1e-8)


def test_a_subharmonic_orbit_is_kept_and_confirmed_by_scipy():
    # one stop (a bilinear spring, k1 / k2 = 25, light damping): period doubling
    p = dict(m=1.0, k1=25.0, k2=1.0, l=0.0, c=0.05, ffmax=0.0, f0=1.0)
    ds = frequency_response({"omega": [2.0, 2.7, 2.8]}, p, transient=50, max_periods=3000,
                            poincare=8, tolerance=1e-12)
    up = ds.sel(direction="up")
    assert list(up.period_ratio.values) == [1.0, 4.0, 2.0]
    x2 = up.poincare_x.sel(omega=2.8).values
    v2 = up.poincare_v.sel(omega=2.8).values
    assert abs(x2[0] - x2[1]) > 0.5 and x2[0] == x2[2]
    # the Poincare points lie on a period-2 orbit of an independent solution
    period = 2 * math.pi / 2.8
    args = [p[n] for n in ("m", "k1", "k2", "l", "c", "ffmax", "f0")] + [2.8]
    _, one = scipy_forced(*args, x2[0], v2[0], period)
    _, two = scipy_forced(*args, x2[0], v2[0], 2 * period)
    # to the steady-state tolerance (1e-12 of an amplitude of about 1 m) and scipy's
    assert one == pytest.approx((x2[1], v2[1]), abs=1e-9)
    assert two == pytest.approx((x2[0], v2[0]), abs=1e-9)
    assert len(set(np.round(up.poincare_x.sel(omega=2.0).values, 12))) == 1
    assert len(set(np.round(up.poincare_x.sel(omega=2.7).values, 9))) == 4


def test_results_do_not_depend_on_threads(clearance_sweep):
    omega = clearance_sweep.omega.values[::4]
    kwargs = dict(params=dict(k1=4, k2=4, c=0.2, ffmax=0.1, f0=1.0), transient=10,
                  tolerance=1e-10, lyapunov=20)
    one = frequency_response({"omega": omega, "l": [0.0, 0.5]}, threads=1, **kwargs)
    two = frequency_response({"omega": omega, "l": [0.0, 0.5]}, threads=2, **kwargs)
    xr.testing.assert_identical(one, two)


@pytest.mark.parametrize("axes, params, match", [
    ({"l": [0.5], "omega": [1.0]}, {"f0": 1.0}, "first swept axis .* must be omega"),
    ({"omega": [1.0, 0.0]}, {"f0": 1.0}, r"omega\[1\] = 0: omega must be > 0"),
    ({"omega": [2.0, 1.0]}, {"f0": 1.0}, "omega must increase"),
    ({"omega": [1.0]}, {"f0": -1.0}, "f0 must be >= 0"),
    ({"omega": [1.0], "f0": [1.0, -2.0]}, {}, r"f0\[1\] = -2"),
])
def test_bad_response_input_is_refused(axes, params, match):
    with pytest.raises(ValueError, match=match):
        frequency_response(axes, params)


RESPONSE_TOML = """
[params]
f0 = 1.0
c = 0.2
ffmax = 0.1
[sweep]
omega = {start = 1.0, stop = 3.0, num = 9}
l = [0.0, 0.5]
[run]
transient = 10
tolerance = 1e-8
"""


@pytest.mark.slow
def test_sweep_response_writes_a_response_file_and_its_pictures(tmp_path, capsys):
    config = tmp_path / "frf.toml"
    config.write_text(RESPONSE_TOML)
    out = tmp_path / "frf.nc"
    assert main(["response", str(config), "-o", str(out), "--quiet"]) == 0
    with read_netcdf(out) as ds:
        assert ds.attrs["kind"] == "response"
        assert dict(ds.sizes) == {"omega": 9, "l": 2, "direction": 2, "strobe": 32}
        for name in ("amplitude", "penetration_1", "period_ratio", "stick_fraction"):
            assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
        np.testing.assert_array_equal(ds.direction.values, ["up", "down"])
    for kind in ("resonance", "bifurcation"):
        png = tmp_path / f"{kind}.png"
        assert main(["plot", str(out), "--kind", kind, "-o", str(png)]) == 0
        assert png.stat().st_size > 10_000
    assert main(["plot", str(out), "--kind", "history", "-o", str(tmp_path / "h.png")]) == 2
    assert "does not apply to a file of kind 'response'" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--f0", "-1", "--omega", "2"], "f0 must be >= 0"),
    (["simulate", "--f0", "1", "--omega", "0"], "omega must be > 0 [rad/s] when f0 > 0"),
    (["simulate", "--f0", "1", "--omega", "-3"], "omega must be >= 0"),
    (["response", "--f0", "-1"], "f0 must be >= 0 [N], got -1.0"),
    (["response", "--omega", "2"], "unrecognized arguments: --omega"),
])
def test_bad_forcing_on_the_command_line_is_one_line_and_exit_2(argv, message, tmp_path,
                                                                 capsys):
    out = tmp_path / "x.nc"
    try:
        status = main([*argv, "-o", str(out)])
    except SystemExit as exit_:  # argparse's own errors
        status = exit_.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_response_file_must_sweep_omega_first(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text("[params]\nf0 = 1.0\n[sweep]\nl = [0.5]\nomega = [1.0]\n")
    assert main(["response", str(config), "-o", str(tmp_path / "o.nc")]) == 2
    assert "first axis of [sweep] must be omega" in capsys.readouterr().err


def test_simulate_takes_the_forcing_flags(tmp_path):
    out = tmp_path / "forced.nc"
    assert main(["simulate", "--f0", "1.5", "--omega", "1.3", "--l", "0", "--c", "0.2",
                 "--t-end", "5", "-o", str(out)]) == 0
    with read_netcdf(out) as ds:
        assert ds.attrs["f0"] == 1.5 and ds.attrs["omega"] == 1.3
        t, x, v = ds.t.values, ds.x.values, ds.v.values
        np.testing.assert_allclose(ds.a.values, -4 * x - 0.2 * v + 1.5 * np.cos(1.3 * t),
                                   atol=1e-12)


def test_forcing_can_be_swept_in_an_ordinary_sweep():
    from sweep import Params, run, simulate

    ds = run({"omega": [1.0, 2.5], "f0": [0.5, 1.0]}, dict(c=0.3, ffmax=0.1), x0=3.0,
             t_end=20.0)
    assert ds.amplitude.dims[:2] == ("omega", "f0")
    one = simulate(Params(c=0.3, ffmax=0.1, f0=1.0, omega=2.5), 3.0, 0.0, 20.0,
                   output="events")
    n = int(one.n_cycles)
    np.testing.assert_array_equal(ds.period.sel(omega=2.5, f0=1.0).values[:n],
                                  one.period.values[:n])
    with pytest.raises(ValueError, match="omega must be > 0 .* where f0 > 0"):
        run({"omega": [0.0, 1.0]}, dict(f0=1.0, omega=1.0))


def test_continuation_in_f0_scales_the_orbit_without_gap_or_friction(tmp_path):
    # l = 0 and ffmax = 0: the bilinear oscillator is positively homogeneous, so every
    # orbit (its Poincare points included) scales with f0 and its order does not change;
    # at omega = 2.5 rad/s its attractor is a single orbit of order 3
    p = dict(m=1.0, k1=25.0, k2=1.0, l=0.0, c=0.05, ffmax=0.0, omega=2.5)
    f0 = np.array([0.25, 0.5, 1.0, 2.0])
    ds = frequency_response({"f0": f0}, p, transient=50, max_periods=3000, poincare=3,
                            tolerance=1e-11)
    assert ds.attrs["continued"] == "f0" and ds.amplitude.dims == ("f0", "direction")
    np.testing.assert_array_equal(ds.period_ratio, 3.0)
    # the same three points, whichever of them the sampling starts from
    scaled = np.sort(ds.poincare_x.sel(direction="up").values, axis=1) / f0[:, None]
    assert np.ptp(scaled[-1]) > 0.5
    np.testing.assert_allclose(scaled, np.broadcast_to(scaled[-1], scaled.shape),
                               rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(ds.amplitude.sel(direction="up") / f0,
                               float(ds.amplitude.sel(direction="up")[-1]) / f0[-1],
                               rtol=1e-8)
    from sweep import plot

    ax = plot.bifurcation(ds)
    assert ax.get_xlabel() == "f0 [N]"
    with pytest.raises(ValueError, match="omega must be > 0"):
        frequency_response({"f0": f0}, dict(p, omega=0.0))


def test_a_sweep_file_may_set_f0_and_sweep_omega(tmp_path):
    config = tmp_path / "forced_map.toml"
    config.write_text("[params]\nf0 = 1.0\nc = 0.3\n[sweep]\nomega = [1.0, 2.5]\n"
                      "[run]\nt_end = 10.0\n")
    out = tmp_path / "forced_map.nc"
    assert main(["map", str(config), "-o", str(out), "--quiet"]) == 0
    with read_netcdf(out) as ds:
        assert ds.attrs["f0"] == 1.0 and list(ds.omega.values) == [1.0, 2.5]


def test_steady_state_writes_one_period_of_the_orbit(tmp_path):
    from sweep import Params, steady_state

    p = Params(k1=25.0, k2=1.0, l=0.0, c=0.05, f0=1.0, omega=2.8)
    ds = steady_state(p, transient=50, max_periods=3000, tolerance=1e-12)
    assert ds.attrs["steady_found"] == 1 and float(ds.steady_period_ratio) == 2.0
    # one response period of a periodic orbit: it ends where it starts, to the
    # tolerance times the amplitude (about 1 m here)
    assert ds.t.values[-1] == pytest.approx(2 * 2 * math.pi / 2.8)
    assert ds.x.values[-1] == pytest.approx(ds.x.values[0], abs=1e-10)
    assert ds.v.values[-1] == pytest.approx(ds.v.values[0], abs=1e-10)
    extremes = ds.event_x.values
    assert float(ds.steady_amplitude) == pytest.approx(
        (extremes.max() - extremes.min()) / 2, rel=1e-10)
    out = tmp_path / "orbit.nc"
    assert main(["simulate", "--k1", "25", "--k2", "1", "--l", "0", "--c", "0.05", "--f0",
                 "1", "--omega", "2.8", "--x0", "0", "--steady-state", "--transient", "50",
                 "--max-periods", "3000", "-o", str(out)]) == 0
    assert main(["plot", str(out), "--kind", "trajectories", "-o",
                 str(tmp_path / "orbit.png")]) == 0
    with pytest.raises(ValueError, match="needs forcing"):
        steady_state(Params())
