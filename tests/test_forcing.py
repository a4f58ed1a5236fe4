"""Harmonic forcing f0 cos(omega t): closed forms, event location, stick release, rk4.

References: scipy DOP853 at rtol 1e-13 on one region; the resonant closed form
t sin(omega t) / (2 omega) of the undamped oscillator; an independent event-restarting
scipy solution with its own stick rule and Brent-located releases (tests/baselines.py).
"""

import math

import numpy as np
import pytest
from baselines import _release, scipy_forced
from helpers import region
from scipy.integrate import solve_ivp

from sweep import Params, simulate
from sweep._kernels.drive import _fill_segment
from sweep._kernels.events import EXACT, forced_velocity_zero
from sweep._kernels.record import TimeGrid
from sweep._kernels.regions import (
    CRITICAL, DUHAMEL, FREE, OVER, PARTICULAR, UNDER, closed_form,
)

X0, V0 = 0.4, -0.3


def _scipy_region(k, xo, s, m, c, ffmax, f0, omega, phase, t):
    def rhs(tt, z):
        return [z[1], (-k * (z[0] - xo) - c * z[1] - s * ffmax
                       + f0 * math.cos(phase + omega * tt)) / m]

    times = np.atleast_1d(t)
    sol = solve_ivp(rhs, (0, times[-1]), [X0, V0], method="DOP853", rtol=1e-13,
                    atol=1e-14, t_eval=times)
    return sol.y[:, -1] if np.ndim(t) == 0 else sol.y


FORCED_REGIONS = [
    ((4.0, 1.0, 1.0, 1.0, 0.3, 0.2, 1.5, 1.3, 0.7), UNDER, DUHAMEL),
    ((4.0, 1.0, 1.0, 1.0, 0.0, 0.2, 1.5, 2.0, 0.7), UNDER, DUHAMEL),  # at resonance
    ((4.0, 1.0, 1.0, 1.0, 3.9, 0.2, 1.5, 1.3, 2.0), UNDER, PARTICULAR),  # near critical
    ((4.0, 1.0, -1.0, 1.0, 4.0, 0.2, 1.5, 1.3, 0.7), CRITICAL, PARTICULAR),
    ((4.0, 1.0, 1.0, 1.0, 5.0, 0.2, 1.5, 1.3, 2.0), OVER, PARTICULAR),
    ((0.0, 0.0, 1.0, 1.0, 0.5, 0.2, 1.5, 1.3, 0.3), FREE, PARTICULAR),
    ((0.0, 0.0, -1.0, 1.0, 0.0, 0.2, 1.5, 1.3, 0.3), FREE, PARTICULAR),
    ((4.0, 0.0, 1.0, 2.0, 0.1, 0.3, 2.0, 1.4142135, 0.1), UNDER, DUHAMEL),
]


@pytest.mark.parametrize("args, regime, forced", FORCED_REGIONS)
def test_forced_closed_form_matches_a_tight_scipy_solution(args, regime, forced):
    r = region(*args)
    assert (r.regime, r.forced) == (regime, forced)
    for t in (0.01, 0.7, 3.0, 11.0):
        x, v = closed_form(r, X0, V0, t)
        x_ref, v_ref = _scipy_region(*args, t)
        assert x == pytest.approx(x_ref, abs=1e-11)
        assert v == pytest.approx(v_ref, abs=1e-11)


@pytest.mark.parametrize("args, regime, forced", FORCED_REGIONS)
def test_forced_samples_stepped_between_closed_forms_keep_its_accuracy(args, regime,
                                                                      forced):
    # the samples of a forced region: the closed form every _REANCHOR samples, the exact
    # step with the forcing's share between; against scipy at every sample of 3 s and
    # against the closed form at each sample of a 200 s stretch (the step's rounding
    # must not grow with the number of steps)
    r = region(*args)
    dt, t0 = 1e-3, (0.37, 1e-17)
    for t_end, reference in ((3.0, "scipy"), (200.0, "closed form")):
        n = int(round(t_end / dt)) + 1
        grid = TimeGrid(t_end, dt, n, n)
        start = int(math.ceil(t0[0] / dt))
        samples = (np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan))
        assert _fill_segment(r, X0, V0, t0, math.inf, start, grid, samples) == n
        xs, vs, acc = (s[start:] for s in samples)
        tau = np.arange(start, n) * dt - t0[0]
        if reference == "scipy":
            x_ref, v_ref = _scipy_region(*args, tau)
            tol = 1e-11
        else:
            x_ref, v_ref = np.array([closed_form(r, X0, V0, t) for t in tau]).T
            tol = 1e-13 * max(1.0, np.max(np.abs(x_ref)), np.max(np.abs(v_ref)))
        np.testing.assert_allclose(xs, x_ref, rtol=0, atol=tol)
        np.testing.assert_allclose(vs, v_ref, rtol=0, atol=tol)
        k, xo, s, m, c, ffmax, f0, omega, phase = args
        a_ref = (-k * (xs - xo) - c * vs - s * ffmax + f0 * np.cos(phase + omega * tau)) / m
        np.testing.assert_allclose(acc, a_ref, rtol=0, atol=1e-12 * max(1.0, *abs(a_ref)))


def test_undamped_resonance_is_exact_and_the_limit_of_nearby_frequencies():
    w, force, phase, y0, v0 = 2.0, 1.0, 0.3, 0.5, -0.2
    r = region(4.0, 1.0, 1.0, 1.0, 0.0, 0.0, force, w, phase)
    for t in (0.5, 5.0, 50.0):
        # y'' + w^2 y = F cos(w t + phase): y_p = F t sin(w t + phase) / (2 w)
        y = (y0 * math.cos(w * t) + (v0 - force * math.sin(phase) / (2 * w)) / w
             * math.sin(w * t) + force * t * math.sin(w * t + phase) / (2 * w))
        x, _ = closed_form(r, 1.0 + y0, v0, t)
        assert x - 1.0 == pytest.approx(y, abs=1e-12 * max(1.0, t))
    x_res, v_res = closed_form(r, 1.5, -0.2, 10.0)
    errors = []
    for detune in (1e-3, 1e-5, 1e-7):
        near = region(4.0, 1.0, 1.0, 1.0, 0.0, 0.0, force, w * (1 + detune), phase)
        x, v = closed_form(near, 1.5, -0.2, 10.0)
        errors.append(max(abs(x - x_res), abs(v - v_res)))
    # continuous through resonance: the difference shrinks in proportion to the detuning
    assert errors[2] / 1e-7 == pytest.approx(errors[1] / 1e-5, rel=0.02)
    assert errors[1] / 1e-5 == pytest.approx(errors[0] / 1e-3, rel=0.05)


def test_a_velocity_zero_grazed_between_sub_interval_ends_is_found():
    # free region, c = ffmax = 0: v = v0 + (f0 / m w) (sin(phase + w t) - sin(phase)),
    # whose minimum v0 - (f0 / m w)(1 + sin phase) is set just below or above zero
    m, f0, w, phase = 1.0, 1.0, 1.0, 0.3
    r = region(0.0, 0.0, 1.0, m, 0.0, 0.0, f0, w, phase)
    reach = (f0 / (m * w)) * (1 + math.sin(phase))
    eps = 1e-9
    t_v, x_h, v_h = forced_velocity_zero(EXACT, r, 0.0, reach * (1 - eps), 2 * math.pi / w)
    assert math.isnan(x_h) and math.isnan(v_h)
    # first zero: sin(theta) = sin(phase) - v0 m w / f0 = -(1 - eps (1 + sin phase))
    theta = math.pi + math.asin(1 - eps * (1 + math.sin(phase)))
    assert t_v == pytest.approx((theta - phase) / w, abs=1e-8)
    t_v, x_h, v_h = forced_velocity_zero(EXACT, r, 0.0, reach * (1 + eps), 2 * math.pi / w)
    assert t_v == math.inf
    # no zero: the state at the horizon T = 2 pi / w, from v = v0 + (f0 / m w)(sin(phase +
    # w t) - sin phase): x = (v0 - f0 sin(phase) / m w) T
    period = 2 * math.pi / w
    v0 = reach * (1 + eps)
    assert x_h == pytest.approx((v0 - f0 * math.sin(phase) / (m * w)) * period, rel=1e-12)
    assert v_h == pytest.approx(reach * (1 + eps), rel=1e-12)


CASES = {
    "gap, viscous, forced": (dict(m=1, k1=4, k2=4, l=0.5, c=0.1, ffmax=0.3, f0=1.0,
                                  omega=1.7), 0.0),
    "gap, dry friction, sticks": (dict(m=1, k1=4, k2=4, l=0.5, c=0.0, ffmax=0.7, f0=1.0,
                                       omega=0.5), 0.2),
    "bilinear, no gap": (dict(m=1, k1=40, k2=4, l=0.0, c=0.05, ffmax=0.0, f0=1.0,
                              omega=2.5), 0.2),
}


@pytest.mark.parametrize("name", CASES)
def test_forced_runs_match_an_independent_scipy_solution_whatever_dt(name):
    p, x0 = CASES[name]
    events, (x_end, v_end) = scipy_forced(*p.values(), x0, 0.0, 40.0)
    for method, dt in (("exact", 0.5), ("exact", 1e-3), ("rk4", 1e-3)):
        ds = simulate(Params(**p), x0, 0.0, 40.0, dt, method=method, output="events")
        t_ours = ds.event_time.values[1:-1]
        assert len(t_ours) == len(events), (method, dt)
        tol = 1e-9 if method == "exact" else 1e-7
        np.testing.assert_allclose(t_ours, [e[0] for e in events], atol=tol, rtol=0)
        assert ds.event_x.values[-1] == pytest.approx(x_end, abs=tol)
        assert ds.event_v.values[-1] == pytest.approx(v_end, abs=tol)


def test_stick_releases_are_brent_roots_of_the_force_balance():
    p, x0 = CASES["gap, dry friction, sticks"]
    ds = simulate(Params(**p), x0, 0.0, 60.0, 1e-2, output="events")
    kinds, times, xs = ds.event_kind.values, ds.event_time.values, ds.event_x.values
    releases = np.flatnonzero(kinds == "release")
    assert releases.size >= 5
    for i in releases:
        assert kinds[i - 1] in ("stick", "start_stick") and xs[i] == xs[i - 1]
        t_ref, _ = _release(xs[i], times[i - 1], p["k1"], p["k2"], p["l"], p["ffmax"],
                            lambda t: p["f0"] * math.cos(p["omega"] * t), 1e3,
                            2 * math.pi / p["omega"] / 256)
        assert times[i] == pytest.approx(t_ref, abs=1e-12)


def test_a_stick_that_forcing_cannot_break_is_final():
    ds = simulate(Params(k1=4, k2=4, l=1.0, ffmax=1.0, f0=0.5, omega=3.0), 0.5, 0.0, 20.0,
                  0.1)
    assert ds.status.item() == "stuck" and ds.rest_time.item() == 0.0
    np.testing.assert_array_equal(ds.x.values, 0.5)


def test_the_recorded_acceleration_includes_the_forcing():
    p = Params(k1=4, k2=4, l=0.0, c=0.2, f0=1.5, omega=1.3)
    ds = simulate(p, 0.3, 0.0, 10.0, 1e-3)
    t, x, v = ds.t.values, ds.x.values, ds.v.values
    expected = (-4 * x - 0.2 * v + 1.5 * np.cos(1.3 * t)) / 1.0
    np.testing.assert_allclose(ds.a.values, expected, atol=1e-12)


def test_a_long_forced_run_keeps_the_phase():
    # linear, damped: after 5000 s only the steady state X cos(omega t - delta) is left
    m, k, c, f0, w = 1.0, 4.0, 0.4, 1.0, 1.7
    ds = simulate(Params(m=m, k1=k, k2=k, l=0.0, c=c, f0=f0, omega=w), 0.3, 0.0, 5000.0,
                  0.5, output="events")
    z = f0 / complex(k - m * w * w, c * w)  # x = Re(z e^{i w t})
    t_end = 5000.0
    x_ref = (z * np.exp(1j * w * t_end)).real
    v_ref = (1j * w * z * np.exp(1j * w * t_end)).real
    assert ds.event_x.values[-1] == pytest.approx(x_ref, abs=1e-10)
    assert ds.event_v.values[-1] == pytest.approx(v_ref, abs=1e-10)
    assert ds.sizes["event"] > 5000  # crossings of x = 0 and turns, all located


HARD_FORCED = {
    "k = 0 on one side (drifts off)": (dict(k1=0.0, k2=4.0, l=0.5, c=0.0, ffmax=0.1),
                                      1.0, 0.3),
    "stiff stop k1/k2 = 1e4": (dict(k1=1e4, k2=1.0, l=0.2, c=0.01, ffmax=0.05), 1.0, 0.0),
    "critical damping in contact": (dict(k1=4.0, k2=4.0, l=1.0, c=4.0, ffmax=0.2), 3.0, 0.0),
    "start on an edge": (dict(k1=4.0, k2=4.0, l=1.0, c=0.1, ffmax=0.2), 1.0, 0.0),
    "at rest in the gap": (dict(k1=4.0, k2=4.0, l=1.0, c=0.0, ffmax=0.8), 0.5, 0.0),
    "stuck at the start in a spring, released later": (
        dict(k1=4.0, k2=4.0, l=1.0, c=0.0, ffmax=0.8), 1.1, 0.0),
    "tiny damping near resonance": (dict(k1=4.0, k2=4.0, l=0.0, c=1e-9, ffmax=0.0),
                                    0.1, 0.0),
}


@pytest.mark.parametrize("name", HARD_FORCED)
@pytest.mark.slow
def test_hard_forced_cases_agree_between_steppers_and_with_scipy(name):
    p, x0, v0 = HARD_FORCED[name]
    params = Params(m=1.0, f0=1.0, omega=1.9, **p)
    exact = simulate(params, x0, v0, 20.0, 1e-3)
    rk4 = simulate(params, x0, v0, 20.0, 1e-4 if p["k1"] > 100 else 1e-3, method="rk4",
                   output="events")
    assert np.isfinite(exact.x.values).all() and np.isfinite(exact.a.values).all()
    if name.startswith("stuck at the start"):
        assert list(exact.event_kind.values[:2]) == ["start_stick", "release"]
    assert exact.sizes["event"] == rk4.sizes["event"]
    np.testing.assert_allclose(exact.event_time.values, rk4.event_time.values, atol=1e-6)
    events, (x_end, v_end) = scipy_forced(1.0, p["k1"], p["k2"], p["l"], p["c"],
                                          p["ffmax"], 1.0, 1.9, x0, v0, 20.0)
    np.testing.assert_allclose(exact.event_time.values[1:-1], [e[0] for e in events],
                               atol=1e-8)
    assert exact.x.values[-1] == pytest.approx(x_end, abs=1e-8)
