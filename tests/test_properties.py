"""Properties over random valid inputs (hypothesis): invariants every run must keep."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sweep import Params, simulate
from sweep._names import STATUSES
from sweep.model import energy, is_turning_point, spring_force

positive = st.floats(0.2, 5.0)
stiffness = st.one_of(st.just(0.0), st.floats(0.5, 50.0))
nonneg = st.one_of(st.just(0.0), st.floats(0.01, 2.0))


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(m=positive, k1=stiffness, k2=stiffness, l=st.floats(0.0, 2.0), c=nonneg,
       ffmax=nonneg, x0=st.floats(-4.0, 4.0), v0=st.floats(-4.0, 4.0))
def test_runs_keep_their_invariants(m, k1, k2, l, c, ffmax, x0, v0):
    p = Params(m=m, k1=k1, k2=k2, l=l, c=c, ffmax=ffmax)
    ds = simulate(p, x0, v0, t_end=15.0, dt=1e-2, output="events")
    t = ds.event_time.values
    kinds = ds.event_kind.values.tolist()
    assert np.all(np.isfinite(t)) and np.all(np.diff(t) >= 0) and t[-1] <= 15.0
    assert np.all(np.isfinite(ds.event_x.values))
    assert ds.status.item() in STATUSES
    # energy never grows (dissipation only), to rounding
    e = energy(p, ds.event_x.values, ds.event_v.values)
    assert np.all(np.diff(e) <= 1e-9 * max(e[0], 1.0))
    # where friction or damping is absent, energy is conserved
    if c == 0 and ffmax == 0:
        np.testing.assert_allclose(e, e[0], rtol=1e-10, atol=1e-12)
    # turning points alternate maxima and minima, and a turn is never inside the gap
    # unless it is a stick (no force there to turn the mass back)
    turning = np.flatnonzero(is_turning_point(kinds))
    for i in turning:
        x = ds.event_x.values[i]
        if kinds[i] == "turn":
            assert abs(spring_force(x, k1, k2, l)) > ffmax
    xs = ds.event_x.values[turning]
    if len(xs) >= 3:
        d = np.sign(np.diff(xs))
        assert np.all(d[1:] != d[:-1])
    # a stuck run rests where friction can hold it
    if ds.status.item() == "stuck":
        assert abs(spring_force(float(ds.rest_position), k1, k2, l)) <= ffmax


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(k1=st.floats(1.0, 20.0), k2=st.floats(1.0, 20.0), l=st.floats(0.0, 1.5),
       c=nonneg, ffmax=nonneg, x0=st.floats(1.6, 4.0))
def test_the_two_steppers_agree(k1, k2, l, c, ffmax, x0):
    p = Params(k1=k1, k2=k2, l=l, c=c, ffmax=ffmax)
    ex = simulate(p, x0, t_end=8.0, dt=1e-3, output="events")
    rk = simulate(p, x0, t_end=8.0, dt=1e-3, method="rk4", output="events")
    n = min(ex.sizes["event"], rk.sizes["event"]) - 1
    # a grazing or threshold case may legitimately differ late; the first events agree
    m = min(n, 6)
    assert ex.event_kind.values[:m].tolist() == rk.event_kind.values[:m].tolist()
    np.testing.assert_allclose(rk.event_time.values[:m], ex.event_time.values[:m],
                               atol=1e-8)
    assert math.isfinite(float(rk.event_x.values[-1]))
