"""The paper's three cases against closed forms, energy balances and scipy."""

import math

import numpy as np
import pytest

from baselines import scipy_events
from sweep import Params, simulate
from sweep.model import energy, is_turning_point

CASE_A = Params()  # m = 1, k1 = k2 = 4, l = 1, c = ffmax = 0
CASE_B = Params(c=0.3)
CASE_C = Params(ffmax=0.9)
PERIOD_A = math.pi + 0.5  # eq. 8 with vmax = 4


def turning_points(ds):
    kinds = ds.event_kind.values
    mask = is_turning_point(kinds)
    return ds.event_time.values[mask], ds.event_x.values[mask]


@pytest.mark.parametrize("dt", [1e-2, 1e-3])
def test_case_a_period_is_eq8(dt):
    ds = simulate(CASE_A, 3.0, t_end=30.0, dt=dt)
    periods = ds.period.values[: int(ds.n_cycles)]
    assert len(periods) == 8
    np.testing.assert_allclose(periods, PERIOD_A, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ds.amplitude.values[:8], 2.5, rtol=1e-13)


def test_case_a_energy_conserved_over_1000_periods_at_events_and_samples():
    t_end = 1000 * PERIOD_A
    ds = simulate(CASE_A, 3.0, t_end=t_end, dt=1e-3)
    e0 = energy(CASE_A, 3.0, 0.0)  # 8 J
    e_events = energy(CASE_A, ds.event_x.values, ds.event_v.values)
    assert np.max(np.abs(e_events - e0)) / e0 < 1e-12
    e_samples = energy(CASE_A, ds.x.values, ds.v.values)
    assert np.max(np.abs(e_samples - e0)) / e0 < 1e-10
    assert int(ds.n_cycles) == 1000 or int(ds.n_cycles) == 999  # t_end is the 1000th max
    np.testing.assert_allclose(ds.period.values[: int(ds.n_cycles)], PERIOD_A, rtol=1e-12)


def test_rk4_energy_drift_over_1000_periods():
    ds = simulate(CASE_A, 3.0, t_end=1000 * PERIOD_A, dt=1e-3, method="rk4")
    e0 = energy(CASE_A, 3.0, 0.0)
    assert np.max(np.abs(energy(CASE_A, ds.x.values, ds.v.values) - e0)) / e0 < 1e-8


@pytest.mark.parametrize("params", [CASE_B, CASE_C], ids=["B", "C"])
@pytest.mark.parametrize("method,dt,tol", [("exact", 1e-3, 1e-9), ("exact", 0.5, 1e-9),
                                           ("rk4", 1e-3, 1e-7)])
def test_cases_b_c_against_scipy_with_event_restarts(params, method, dt, tol):
    p = params
    ref_tp, ref_final = scipy_events(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, 3.0, 0.0, 30.0)
    ds = simulate(p, 3.0, t_end=30.0, dt=dt, method=method)
    t, x = turning_points(ds)
    assert len(t) == len(ref_tp)
    np.testing.assert_allclose(t, [q[0] for q in ref_tp], rtol=0, atol=tol)
    np.testing.assert_allclose(x, [q[1] for q in ref_tp], rtol=0, atol=tol)
    if ref_final[0] == "stick":
        assert ds.status.item() == "stuck"
        assert float(ds.rest_time) == pytest.approx(ref_final[1], abs=tol)


def test_case_b_creeps_into_the_gap_after_three_cycles():
    ds = simulate(CASE_B, 3.0, t_end=30.0)
    assert int(ds.n_cycles) == 3
    assert ds.status.item() == "creeping" and math.isnan(float(ds.rest_time))
    # the last coast in the gap tends to x + v m / c: inside the gap
    last = ds.event_kind.values.tolist().index("cross_l_down", len(ds.event) - 3)
    x_l, v_l = ds.event_x.values[last], ds.event_v.values[last]
    assert float(ds.rest_position) == pytest.approx(x_l + v_l * CASE_B.m / CASE_B.c,
                                                    rel=1e-14)
    assert 0.0 < float(ds.rest_position) < CASE_B.l


def test_case_c_rests_for_good_inside_the_friction_widened_gap():
    p = CASE_C
    ds = simulate(p, 3.0, t_end=30.0)
    assert ds.status.item() == "stuck"
    x_rest = float(ds.rest_position)
    assert -p.ffmax / p.k2 <= x_rest <= p.l + p.ffmax / p.k1
    after = ds.t.values >= float(ds.rest_time)
    assert np.all(ds.x.values[after] == x_rest) and np.all(ds.v.values[after] == 0)
    assert np.all(ds.a.values[after] == 0)


@pytest.mark.parametrize("params,x0", [(CASE_C, 3.0), (Params(ffmax=0.3, k2=1.5), 4.0),
                                       (Params(ffmax=0.9, l=0.0), 3.0)])
def test_friction_work_equals_energy_lost_between_turning_points(params, x0):
    ds = simulate(params, x0, t_end=60.0)
    t, x = turning_points(ds)
    assert len(x) >= 3
    e = energy(params, x, np.zeros_like(x))
    lost = e[:-1] - e[1:]
    work = params.ffmax * np.abs(np.diff(x))
    np.testing.assert_allclose(lost, work, rtol=1e-12)


def test_coulomb_decrement_without_clearance():
    k, f = 4.0, 0.9
    p = Params(k1=k, k2=k, l=0.0, ffmax=f)
    ds = simulate(p, 3.0, t_end=30.0)
    _, x = turning_points(ds)
    assert len(x) >= 4
    for xn, xn1 in zip(x[:-1], x[1:]):
        assert xn1 == pytest.approx(2 * math.copysign(1, xn) * f / k - xn, abs=1e-14)
    # each half-cycle shrinks by 2 f / k while it crosses the centre; the last may not
    assert abs(x[-1]) <= f / k
