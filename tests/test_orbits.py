"""Periodic orbits by shooting against closed forms, finite differences and scipy.

References: the linear frequency-response function and the linear monodromy (whose
eigenvalues are exp(lambda T)); det DP = exp(-c T / m) times the product of a+ / a- over
the sliding reversals (Liouville's formula with the saltation matrices), computed here
from the orbit's events; central differences of the stroboscopic map computed by
``sweep.simulate``; Den Hartog's closed form; scipy solutions with their own event logic
(``tests/baselines.scipy_forced``).
"""

import math

import numpy as np
import pytest
from baselines import scipy_forced

import sweep
from sweep._kernels.monodromy import strobe_map
from sweep.motion.checks import model_record
from sweep.forced.orbits import NoConvergence, solve_orbit


def forced(**kw):
    base = dict(m=1.0, k1=1.0, k2=1.0, l=1.0, c=0.1, ffmax=0.0, f0=1.0, omega=1.0)
    return sweep.Params(**(base | kw))


def stroboscopic(params, x0, v0, order=1):
    """P^order(x0, v0) by an ordinary simulation (not the monodromy kernel)."""
    t_end = order * 2 * math.pi / params.omega
    ds = sweep.simulate(params, x0, v0, t_end=t_end, dt=t_end / 4)
    return np.array([float(ds.x[-1]), float(ds.v[-1])])


@pytest.mark.parametrize("omega", [0.4, 0.9, 1.0, 1.3, 3.0])
def test_linear_orbit_is_the_frequency_response_and_its_multipliers_decay(omega):
    m, k, c, f0 = 1.0, 1.0, 0.1, 1.0
    params = forced(l=0.0, c=c, omega=omega)
    ds = sweep.periodic_orbit(params)
    amplitude = f0 / math.hypot(k - m * omega**2, c * omega)
    lag = math.atan2(c * omega, k - m * omega**2)  # x = X cos(omega t - lag)
    assert float(ds.steady_amplitude) == pytest.approx(amplitude, rel=1e-10)
    assert float(ds.orbit_x0) == pytest.approx(amplitude * math.cos(lag), abs=1e-10 * amplitude)
    assert float(ds.orbit_v0) == pytest.approx(amplitude * omega * math.sin(lag),
                                               abs=1e-10 * amplitude * omega)
    period = 2 * math.pi / omega
    mu = ds.multiplier_real.values + 1j * ds.multiplier_imag.values
    np.testing.assert_allclose(np.abs(mu), math.exp(-c * period / (2 * m)), rtol=1e-10)
    # the eigenvalues of the linear flow -g +- i b, times T
    b = math.sqrt(k / m - (c / (2 * m)) ** 2)
    expected = np.exp((-c / (2 * m) + 1j * b) * period)
    np.testing.assert_allclose(np.sort_complex(mu), np.sort_complex([expected, expected.conj()]),
                               rtol=1e-10)
    assert int(ds.stable) == 1 and int(ds.family) == 0


def test_over_damped_linear_multipliers_are_real_exponentials():
    m, k, c, omega = 1.0, 1.0, 3.0, 1.2
    ds = sweep.periodic_orbit(forced(l=0.0, c=c, omega=omega))
    g = c / (2 * m)
    rate = math.sqrt(g * g - k / m)
    period = 2 * math.pi / omega
    np.testing.assert_array_equal(ds.multiplier_imag.values, 0.0)
    np.testing.assert_allclose(ds.multiplier_real.values,
                               [math.exp((-g + rate) * period), math.exp((-g - rate) * period)],
                               rtol=1e-10)


def reversal_factor(params, ds):
    """The product of a+ / a- over the sliding reversals of the simulated orbit, from its
    events (the force law written out here)."""
    kinds = ds.event_kind.values
    product = 1.0
    for t, kind, x in zip(ds.event_time.values, kinds, ds.event_x.values):
        if kind != "turn":
            continue
        fs = -params.k1 * (x - params.l) if x > params.l else (-params.k2 * x if x < 0 else 0.0)
        drive = fs + params.f0 * math.cos(params.omega * t)
        s_after = math.copysign(1.0, drive)
        product *= (drive - s_after * params.ffmax) / (drive + s_after * params.ffmax)
    return product


ORBITS = {
    "contacts": forced(k1=4.0, k2=2.0, l=0.5, c=0.2, ffmax=0.1, omega=1.2),
    "stick_and_release": forced(c=0.1, ffmax=0.6, omega=0.3),
    "friction_no_stick": forced(c=0.1, ffmax=0.3, omega=0.5),
    "one_stop": forced(k1=25.0, k2=1.0, l=0.0, c=0.05, omega=2.0),
}


@pytest.mark.parametrize("name", ORBITS)
def test_det_dp_is_the_damping_times_the_reversal_factors(name):
    params = ORBITS[name]
    ds = sweep.periodic_orbit(params)
    orbit = solve_orbit(model_record(params), (float(ds.orbit_x0), float(ds.orbit_v0)))
    period = 2 * math.pi / params.omega
    if float(ds.steady_stick_fraction) > 0:
        assert orbit.image.det == 0.0
        assert np.min(np.abs(orbit.multipliers)) == 0.0
        return
    expected = math.exp(-params.c * period / params.m) * reversal_factor(params, ds)
    assert orbit.image.det == pytest.approx(expected, rel=1e-12)
    assert np.linalg.det(orbit.image.jac) == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("name", ["contacts", "stick_and_release", "one_stop"])
def test_the_exact_jacobian_equals_central_differences_of_the_map(name):
    params = ORBITS[name]
    ds = sweep.periodic_orbit(params)
    z = np.array([float(ds.orbit_x0), float(ds.orbit_v0)])
    orbit = solve_orbit(model_record(params), z)
    if name == "contacts":
        assert float(ds.steady_penetration_1) > 0.01 and float(ds.steady_penetration_2) > 0.01
    if name == "stick_and_release":
        assert 0.1 < float(ds.steady_stick_fraction) < 0.9
        assert "release" in set(ds.event_kind.values)
    scale = np.array([1.0, params.omega]) * float(ds.steady_amplitude)
    h = 1e-6 * scale
    for j in range(2):
        e = np.zeros(2)
        e[j] = h[j]
        column = (stroboscopic(params, *(z + e)) - stroboscopic(params, *(z - e))) / (2 * h[j])
        # relative to the size of DP in the units of the state (x, v / omega)
        size = np.max(np.abs(orbit.image.jac * scale[:, None] / scale[None, :]))
        np.testing.assert_allclose(column * scale[j] / scale,
                                   orbit.image.jac[:, j] * scale[j] / scale,
                                   rtol=0, atol=1e-6 * size)


def test_an_orbit_that_sticks_has_a_multiplier_exactly_zero():
    ds = sweep.periodic_orbit(ORBITS["stick_and_release"])
    assert float(ds.steady_stick_fraction) > 0
    assert ds.multiplier_real.values[1] == 0.0 and ds.multiplier_imag.values[1] == 0.0
    # and its state repeats under an ordinary simulation
    z = np.array([float(ds.orbit_x0), float(ds.orbit_v0)])
    np.testing.assert_allclose(stroboscopic(ORBITS["stick_and_release"], *z), z,
                               atol=1e-12 * float(ds.steady_amplitude))


def test_an_orbit_in_the_gap_is_the_centred_member_of_a_family():
    params = forced(k1=1.0, k2=1.0, l=1.0, c=0.05, ffmax=0.2, omega=2.5)
    ds = sweep.periodic_orbit(params)
    assert int(ds.family) == 1
    x_max, x_min = float(ds.steady_x_max), float(ds.steady_x_min)
    assert 0.5 * (x_max + x_min) == pytest.approx(0.5, abs=1e-12)
    half = 0.5 * (1.0 - (x_max - x_min))
    assert float(ds.family_shift_max) == pytest.approx(half, rel=1e-12)
    assert float(ds.family_shift_min) == pytest.approx(-half, rel=1e-12)
    mu = ds.multiplier_real.values
    assert mu[0] == 1.0 and 0 < mu[1] < 1 and int(ds.stable) == 1
    # shifted inside the range it is still an orbit; past it, not
    z = np.array([float(ds.orbit_x0), float(ds.orbit_v0)])
    for shift in (0.99 * half, -0.99 * half):
        moved = z + [shift, 0.0]
        np.testing.assert_allclose(stroboscopic(params, *moved), moved, atol=1e-12)
    moved = z + [1.2 * half, 0.0]
    assert np.max(np.abs(stroboscopic(params, *moved) - moved)) > 1e-6
    # the amplitude is the brute-force steady state's (shift-invariant)
    brute = sweep.steady_state(params, 0.0, 0.0, tolerance=1e-13, max_periods=20000)
    assert float(ds.steady_amplitude) == pytest.approx(float(brute.steady_amplitude), rel=1e-9)


def test_a_grazing_start_still_finds_the_family():
    # the warm-up settles on a member touching spring 2: Newton alone approaches the
    # family only linearly
    ds = sweep.periodic_orbit(forced(k1=4.0, k2=1.0, l=1.0, c=0.1, ffmax=0.1, omega=1.5))
    assert int(ds.family) == 1
    assert float(ds.steady_penetration_2) == 0.0 and float(ds.newton_residual) <= 1e-12


def test_stable_orbits_equal_brute_force_steady_states():
    for params in (ORBITS["contacts"], ORBITS["friction_no_stick"], ORBITS["one_stop"]):
        ds = sweep.periodic_orbit(params)
        assert int(ds.stable) == 1
        brute = sweep.steady_state(params, 0.0, 0.0, tolerance=1e-13, max_periods=20000)
        for name in ("amplitude", "x_max", "x_min", "stick_fraction"):
            assert float(ds[f"steady_{name}"]) == pytest.approx(
                float(brute[f"steady_{name}"]), rel=1e-9, abs=1e-12)


def test_period_two_orbit_of_the_one_stop_oscillator():
    params = forced(k1=25.0, k2=1.0, l=0.0, c=0.05, omega=2.8)
    one = sweep.periodic_orbit(params)
    assert int(one.stable) == 0 and one.multiplier_real.values[0] < -1  # it has doubled
    two = sweep.periodic_orbit(params, order=2)
    assert int(two.stable) == 1 and float(two.steady_period_ratio) == 2
    brute = sweep.steady_state(params, 0.0, 0.0, tolerance=1e-13, max_periods=20000)
    assert float(brute.steady_period_ratio) == 2
    assert float(two.steady_amplitude) == pytest.approx(float(brute.steady_amplitude),
                                                        rel=1e-9)
    # P maps one point of the period-2 orbit onto the other (scipy, its own events)
    z = np.array([float(two.orbit_x0), float(two.orbit_v0)])
    _, (x1, v1) = scipy_forced(1.0, 25.0, 1.0, 0.0, 0.05, 0.0, 1.0, 2.8, *z, 2 * math.pi / 2.8)
    points = np.stack([two.steady_poincare_x.values[:2], two.steady_poincare_v.values[:2]])
    np.testing.assert_allclose([x1, v1], points[:, 1], atol=1e-8)


def den_hartog(r, friction_ratio):
    """Den Hartog's amplitude over f0 / k for Coulomb friction without stops."""
    v = 1.0 / (1.0 - r * r)
    u = math.sin(math.pi / r) / (r * (1.0 + math.cos(math.pi / r)))
    return math.sqrt(v * v - (friction_ratio * u) ** 2)


@pytest.mark.parametrize("r", [1.1, 1.5, 2.0, 3.0, 4.0])
def test_coulomb_friction_orbit_is_den_hartogs(r):
    params = forced(k1=1.0, k2=1.0, l=0.0, c=0.0, ffmax=0.5, omega=r)
    ds = sweep.periodic_orbit(params)
    assert float(ds.steady_stick_fraction) == 0.0 and float(ds.steady_turns_per_period) == 2
    assert float(ds.steady_amplitude) == pytest.approx(den_hartog(r, 0.5), rel=1e-8)


def test_newton_that_does_not_converge_says_so():
    params = ORBITS["contacts"]
    with pytest.raises(NoConvergence, match="did not converge.*after 1 iterations"):
        sweep.periodic_orbit(params, guess=(3.0, 0.0), max_iterations=1)


@pytest.mark.parametrize("kwargs, message", [
    (dict(params=forced(f0=0.0)), "needs forcing: f0 > 0"),
    (dict(params=forced(f0=0.0, omega=0.0)), "needs forcing"),
    (dict(params=forced(), guess=(1.0, 2.0, 3.0)), "guess must be two finite numbers"),
    (dict(params=forced(), guess="x"), "guess must be"),
    (dict(params=forced(), order=0), "order must be a whole number >= 1"),
    (dict(params=forced(), tolerance=-1.0), "tolerance must be > 0"),
])
def test_bad_orbit_input_is_one_line(kwargs, message):
    with pytest.raises(ValueError, match=message) as info:
        sweep.periodic_orbit(**kwargs)
    assert "\n" not in str(info.value)


def test_strobe_map_is_the_simulated_map():
    params = ORBITS["contacts"]
    z = (0.3, -0.2)
    got = strobe_map(model_record(params), *z, 2)[:2]
    np.testing.assert_allclose(got, stroboscopic(params, *z, order=2), rtol=0, atol=1e-13)
