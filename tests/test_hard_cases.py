"""The hard cases (``docs/hard-cases.md``), for both steppers: each with the property it
must keep.

Cases also in ``tests/data/cases.json`` (grazing with friction, threshold stick, l = 0,
critical and over-damped contact, starts on the gap edge) are checked against it in
test_reference_cases.py; here are the outcomes and invariants, and the cases it lacks.
"""

import math

import numpy as np
import pytest

from baselines import scipy_events
from sweep import Params, simulate
from sweep._kernels.drive import _REANCHOR, DRIVERS, LOG_KIND
from sweep._kernels.events import END, EXACT, RK4
from sweep._kernels.record import FORCED_VIBRATION, FREE_VIBRATION
from sweep._names import EVENT_KINDS
from sweep.motion.checks import check_time_grid, model_record
from sweep.model import energy, is_turning_point

METHODS = ["exact", "rk4"]


def kinds(ds):
    return ds.event_kind.values.tolist()


def assert_finite(ds):
    for name in ("x", "v", "a", "event_time", "event_x", "event_v"):
        if name in ds:
            assert np.all(np.isfinite(ds[name].values)), name


# ------------------------------------------------------------------------ grazing
def test_graze_touched_and_left_inside_one_step_is_located():
    # undamped, x0 = -1.5 in spring 2: it reaches x = l + 1.5 for pi/2 s only; with
    # dt = 10 s the whole visit to spring 1 lies inside one output step
    p = Params()
    ds = simulate(p, -1.5, t_end=40.0, dt=10.0)
    assert kinds(ds)[:6] == ["start_turn", "cross_0_up", "cross_l_up", "turn",
                             "cross_l_down", "cross_0_down"]
    turn = kinds(ds).index("turn")
    assert ds.event_x.values[turn] == pytest.approx(2.5, abs=1e-14)
    period = math.pi + 2 * 1.0 / 3.0  # eq. 8, vmax = 2 * 1.5
    np.testing.assert_allclose(ds.period.values[: int(ds.n_cycles)], period, rtol=1e-12)


@pytest.mark.parametrize("method,dt", [("exact", 1e-3), ("exact", 3e4), ("rk4", 0.05)])
def test_graze_by_one_micrometre_crosses_the_gap_at_two_micrometres_per_second(method, dt):
    p = Params()
    t_end = 6e5
    ds = simulate(p, 1.0 + 1e-6, t_end=t_end, dt=dt, method=method, output="events")
    assert kinds(ds)[:3] == ["start_turn", "cross_l_down", "cross_0_down"]
    t_l, t_0 = ds.event_time.values[1:3]
    assert ds.event_v.values[1] == pytest.approx(-2e-6, rel=1e-6)
    assert t_0 - t_l == pytest.approx(1.0 / 2e-6, rel=1e-6)
    assert_finite(ds)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("excess,where", [(1e-10, "spring"), (-1e-10, "gap")])
def test_graze_with_friction_sticks_on_the_right_side_of_the_edge(method, excess, where):
    # from rest in spring 2, friction 0.9: choose x0 so that the kinetic energy left at
    # x = l is `excess`; energy balance: k2 x0^2 / 2 - f (l - x0) = excess
    k, f, l = 4.0, 0.9, 1.0
    x0 = (-f - math.sqrt(f * f + 2 * k * (f * l + excess))) / k
    ds = simulate(Params(ffmax=f), x0, t_end=30.0, dt=1e-3, method=method)
    assert ds.status.item() == "stuck"
    x_rest = float(ds.rest_position)
    assert (x_rest > l) if where == "spring" else (x_rest < l)
    assert abs(x_rest - l) < 1e-9


# ------------------------------------------------------------------ stick threshold
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("rel", [1e-6, 1e-9])
def test_stick_at_the_threshold(method, rel):
    # |Fs| at the first minimum of case A-like motion with friction F is
    # F* = sqrt(112/3) - 4; above it the mass sticks there, below it slides once more
    f_star = math.sqrt(112.0 / 3.0) - 4.0
    above = simulate(Params(ffmax=f_star * (1 + rel)), 3.0, t_end=30.0, method=method)
    below = simulate(Params(ffmax=f_star * (1 - rel)), 3.0, t_end=30.0, method=method)
    assert kinds(above) == ["start_turn", "cross_l_down", "cross_0_down", "stick"]
    assert kinds(below) == ["start_turn", "cross_l_down", "cross_0_down", "turn", "stick"]
    # the extra half-cycle of `below` lasts half a period of spring 2, pi / 2.  Its
    # amplitude is only ~ rel * 2 m, so the time of its velocity zero is conditioned as
    # (error of v) / (w^2 amplitude): exact for the closed form, not for rk4
    if method == "exact":
        t_turn, t_stick = below.event_time.values[-2:]
        assert t_stick - t_turn == pytest.approx(math.pi / 2, rel=1e-9)


# --------------------------------------------------------------- no spring on a side
@pytest.mark.parametrize("method", METHODS)
def test_no_spring_on_one_side_escapes(method):
    ds = simulate(Params(k1=0.0), -2.0, t_end=10.0, dt=1e-3, method=method)
    assert kinds(ds) == ["start_turn", "cross_0_up", "cross_l_up", "end"]
    assert ds.status.item() == "escaped"
    # leaves with the speed spring 2 gave it: sqrt(k2/m) * 2 = 4 m/s, uniformly
    assert float(ds.x[-1]) == pytest.approx(1.0 + 4.0 * (10.0 - ds.event_time.values[2]),
                                            rel=1e-9)
    assert_finite(ds)


@pytest.mark.parametrize("method", METHODS)
def test_no_spring_with_damping_creeps_to_a_finite_limit(method):
    p = Params(k1=0.0, c=0.5)
    ds = simulate(p, -2.0, t_end=40.0, method=method)
    assert ds.status.item() == "creeping"
    i = kinds(ds).index("cross_l_up")
    x_l, v_l = ds.event_x.values[i], ds.event_v.values[i]
    assert float(ds.rest_position) == pytest.approx(x_l + v_l * p.m / p.c, rel=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_no_spring_with_friction_stops_beyond_the_edge(method):
    ds = simulate(Params(k1=0.0, ffmax=0.5), -2.0, t_end=40.0, method=method)
    assert ds.status.item() == "stuck" and float(ds.rest_position) > 1.0


def test_no_springs_at_all_is_uniform_motion():
    ds = simulate(Params(k1=0.0, k2=0.0), 0.5, 1.0, t_end=5.0)
    assert ds.status.item() == "escaped"
    # samples come from the closed form, carried by the step map for at most _REANCHOR
    # steps: at most that many roundings of x
    np.testing.assert_allclose(ds.x.values, 0.5 + ds.t.values, rtol=0,
                               atol=_REANCHOR * np.spacing(5.5))


# ------------------------------------------------------------- stiff and asymmetric
@pytest.mark.parametrize("method,dt", [("exact", 1e-3), ("exact", 1.0), ("rk4", 2e-5)])
@pytest.mark.parametrize("ratio", [1e4, 1e6])
def test_very_stiff_asymmetric_pair(method, dt, ratio):
    p = Params(k1=ratio, k2=1.0)
    x0 = 1.01
    if method == "rk4" and ratio == 1e6:
        dt = 2e-6
    t_end = 20.0 if method == "exact" else 8.0
    ds = simulate(p, x0, t_end=t_end, dt=dt, method=method, output="events")
    e = energy(p, ds.event_x.values, ds.event_v.values)
    tol = 1e-12 if method == "exact" else 1e-9
    np.testing.assert_allclose(e, e[0], rtol=tol)
    # eq. 8: T = pi sqrt(m/k1) + pi sqrt(m/k2) + 2 l / vmax
    vmax = math.sqrt(ratio) * 0.01
    period = math.pi / math.sqrt(ratio) + math.pi + 2.0 / vmax
    n = int(ds.n_cycles)
    assert n >= 1
    np.testing.assert_allclose(ds.period.values[:n], period, rtol=tol)


def test_rk4_refuses_a_dt_past_its_stability_bound_for_the_stiff_spring():
    with pytest.raises(ValueError, match=r"dt = 0.001 s is past the rk4 stability bound"):
        simulate(Params(k1=1e8, k2=1.0), 1.01, t_end=1.0, dt=1e-3, method="rk4")


# ------------------------------------------------------------------ start positions
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("x0", [0.0, 0.4, 1.0])
def test_start_at_rest_in_the_gap_or_on_its_edge_stays(method, x0):
    ds = simulate(Params(), x0, 0.0, t_end=5.0, method=method)
    assert kinds(ds) == ["start_stick"]
    assert ds.status.item() == "stuck" and float(ds.rest_time) == 0.0
    assert float(ds.rest_position) == x0
    assert np.all(ds.x.values == x0) and np.all(ds.v.values == 0) and np.all(ds.a.values == 0)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("x0,v0,first", [(0.0, -2.0, "turn"), (0.0, 2.0, "cross_l_up"),
                                         (1.0, 2.0, "turn"), (1.0, -2.0, "cross_0_down")])
def test_start_exactly_on_an_edge_enters_the_region_ahead(method, x0, v0, first):
    ds = simulate(Params(), x0, v0, t_end=10.0, method=method)
    assert kinds(ds)[:2] == ["start", first]
    # undamped: every start on an edge with |v0| = 2 has vmax = 2, period pi + 1
    n = int(ds.n_cycles)
    np.testing.assert_allclose(ds.period.values[:n], math.pi + 1.0,
                               rtol=1e-12 if method == "exact" else 1e-9)


# ------------------------------------------------------------------- tiny damping
def test_tiny_damping_loses_energy_slowly_and_agrees_across_steppers():
    p = Params(c=1e-7)
    ex = simulate(p, 3.0, t_end=300.0, dt=1e-3, output="events")
    rk = simulate(p, 3.0, t_end=300.0, dt=1e-3, method="rk4", output="events")
    turns = ex.event_kind.values == "turn"
    e = energy(p, ex.event_x.values[turns], 0.0)
    assert np.all(np.diff(e) < 0)
    # the energy lost over a half-cycle is about c * integral of v^2: below 1e-5 J here
    assert 0 < e[0] - e[-1] < 1e-3
    n = min(ex.sizes["event"], rk.sizes["event"]) - 1
    np.testing.assert_allclose(rk.event_time.values[:n], ex.event_time.values[:n],
                               atol=1e-9)


# ------------------------------------------------------------------ long runs
def test_ten_thousand_periods_without_drift():
    p = Params()
    period = math.pi + 0.5
    ds = simulate(p, 3.0, t_end=1e4 * period, dt=1e-3, output="events")
    e = energy(p, ds.event_x.values, ds.event_v.values)
    np.testing.assert_allclose(e, 8.0, rtol=1e-12)
    # a period is a difference of event times near t_end: a few ulp(t_end) of rounding
    rtol = 4 * np.spacing(1e4 * period) / period  # 8e-12
    np.testing.assert_allclose(ds.period.values[: int(ds.n_cycles)], period, rtol=rtol)
    maxima = ds.event_time.values[ds.event_kind.values == "turn"][1::2]
    assert maxima[-1] == pytest.approx(len(maxima) * period, rel=1e-14)


# --------------------------------------------------------------- mass other than 1
@pytest.mark.parametrize("method", METHODS)
def test_mass_other_than_one(method):
    p = Params(m=2.5, k1=3.0, k2=7.0, l=0.6)
    x0 = 2.0
    vmax = math.sqrt(p.k1 / p.m) * (x0 - p.l)
    period = math.pi * math.sqrt(p.m / p.k1) + math.pi * math.sqrt(p.m / p.k2) + 2 * p.l / vmax
    ds = simulate(p, x0, t_end=40.0, method=method)
    n = int(ds.n_cycles)
    assert n >= 5
    np.testing.assert_allclose(ds.period.values[:n], period,
                               rtol=1e-12 if method == "exact" else 1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_mass_other_than_one_with_damping_and_friction_against_scipy(method):
    p = Params(m=0.3, k1=2.0, k2=5.0, l=0.4, c=0.05, ffmax=0.1)
    ref, final = scipy_events(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, 2.0, 0.0, 20.0)
    ds = simulate(p, 2.0, t_end=20.0, dt=1e-3, method=method)
    turning = is_turning_point(ds.event_kind.values)
    assert turning.sum() == len(ref)
    np.testing.assert_allclose(ds.event_time.values[turning], [q[0] for q in ref],
                               atol=1e-9 if method == "exact" else 1e-7)


# ------------------------------------------------------------------- event chatter
def test_many_events_per_step_with_a_coarse_grid():
    # dt = t_end / 30 over 1000 s: about 15 events per output step
    ds = simulate(Params(), 3.0, t_end=1000.0, dt=1000.0 / 30)
    assert ds.sizes["event"] == 1649  # as the reference's long_A
    assert_finite(ds)


@pytest.mark.parametrize("stored", [False, True])
def test_the_event_bound_stops_both_steppers_alike_and_says_so(stored):
    p = Params()
    grid = check_time_grid(p, 100.0, 1e-3, "rk4")
    logs = {}
    for method in (EXACT, RK4):
        size = grid.n_out if stored else 0
        samples = (np.empty(size), np.empty(size), np.empty(size))
        log, n_ev, status, _, _, limit_hit = DRIVERS[method, FORCED_VIBRATION](
            model_record(p), 3.0, 0.0, grid, samples, (10, 2**62), np.empty((2, 0)))
        assert limit_hit and n_ev == 11 and log[LOG_KIND, n_ev - 1] == END
        logs[method] = log[:, :n_ev]
        if stored:  # samples up to the stop, none after it
            t_stop = log[0, n_ev - 1]
            k = int(np.ceil(t_stop / grid.dt))
            assert np.isfinite(samples[0][:k - 1]).all() and np.isnan(samples[0][k + 1:]).all()
    np.testing.assert_array_equal(logs[EXACT][LOG_KIND], logs[RK4][LOG_KIND])
    np.testing.assert_allclose(logs[EXACT][0], logs[RK4][0], atol=1e-9)


@pytest.mark.parametrize("method", [EXACT, RK4])
@pytest.mark.parametrize("params, x0, v0", [
    (Params(), 3.0, 0.0), (Params(c=0.3, ffmax=0.2), 3.0, 0.0), (Params(ffmax=0.9), 3.0, 0.0),
    (Params(ffmax=0.3), 1.0 + 0.075, 0.0),  # stick at the threshold |Fs| = ffmax
    (Params(k2=0.0, c=0.1), -0.5, -1.0),  # creeps away on the side without spring
    (Params(k1=0.0, k2=0.0, ffmax=0.1), 0.5, 1.0),  # friction stops it in the open
    (Params(c=2.5), 3.0, 0.0), (Params(c=4.0), 3.0, 0.0),  # over-damped, critical
    (Params(l=0.0, c=0.05, ffmax=0.05), 2.0, 0.5),
])
def test_the_free_vibration_kernel_is_the_driver_with_forcing_folded_away(method, params,
                                                                          x0, v0):
    # FREE_VIBRATION compiles the same driver with the forcing branches removed: on
    # these cases it gives the general driver's events, samples and outcome to the last bit
    grid = check_time_grid(params, 12.0, 0.01, "exact" if method == EXACT else "rk4")
    results = []
    for forcing in (FORCED_VIBRATION, FREE_VIBRATION):
        samples = (np.empty(grid.n_out), np.empty(grid.n_out), np.empty(grid.n_out))
        log, n_ev, status, rest_t, rest_x, hit = DRIVERS[method, forcing](
            model_record(params), x0, v0, grid, samples, (10_000, 2**62), np.empty((2, 0)))
        results.append((log[:, :n_ev], np.array(samples), status, rest_t, rest_x, hit))
    general, free = results
    np.testing.assert_array_equal(general[0], free[0])
    np.testing.assert_array_equal(general[1], free[1])
    # status, rest time and position, event-limit flag (NaN equal to NaN)
    np.testing.assert_array_equal(np.array(general[2:], float), np.array(free[2:], float))


@pytest.mark.parametrize("params, x0", [
    (Params(), 3.0), (Params(c=0.3), 3.0), (Params(ffmax=0.9), 3.0),
    (Params(c=0.01), 0.5), (Params(k2=0.0, c=0.0), -0.5),
    (Params(c=0.1, ffmax=0.3, f0=1.0, omega=1.7), 0.0),
    (Params(k1=4, k2=4, l=0.5, ffmax=0.7, f0=1.0, omega=0.5), 0.2),
])
def test_both_steppers_give_the_same_events_and_ends(params, x0):
    # one driver: the same event kinds in the same order, the same end and status, the
    # times within each stepper's accuracy (rk4 at dt = 1e-3: about 1e-9 s here)
    ex = simulate(params, x0, t_end=40.0, dt=1e-3, method="exact")
    rk = simulate(params, x0, t_end=40.0, dt=1e-3, method="rk4")
    assert ex.event_kind.values.tolist() == rk.event_kind.values.tolist()
    assert ex.status.item() == rk.status.item()
    np.testing.assert_allclose(ex.event_time.values, rk.event_time.values, atol=1e-7)
    np.testing.assert_allclose(ex.x.values, rk.x.values, atol=1e-6)
    assert set(ex.event_kind.values) <= set(EVENT_KINDS)


@pytest.mark.parametrize("method", METHODS)
def test_a_creep_that_decays_into_subnormals_stays_finite_and_creeping(method):
    # c = 0.01 in the gap: v0 e^{-t c / m} is below 1e-300 after about 6.9e4 s
    p = Params(c=0.01)
    ds = simulate(p, 0.5, 0.001, t_end=8e4, dt=1.0 if method == "exact" else 0.5,
                  method=method)
    assert ds.status.item() == "creeping" and np.isnan(float(ds.rest_time))
    assert float(ds.rest_position) == pytest.approx(0.6, rel=1e-12)
    assert_finite(ds)
    assert ds.v.values[-1] == 0.0 or abs(ds.v.values[-1]) < 1e-300
    assert ds.x.values[-1] == pytest.approx(0.6, rel=1e-12)
