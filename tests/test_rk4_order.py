"""rk4 keeps order 4 with located events; a naive RK4 stepping over them does not."""

import numpy as np
import pytest

from baselines import naive_rk4
from sweep import Params, simulate

DTS = 0.02 / 2.0 ** np.arange(5)  # four halvings
T_CHECK = 5.0  # before case C sticks (t = 5.97)


def slope(errors):
    return np.polyfit(np.log(DTS), np.log(errors), 1)[0]


def sample_error(ds, ref):
    """Largest |x - x_exact| at the common grid times in [0, T_CHECK]."""
    x = ds.x.sel(t=slice(0, T_CHECK)).values
    t = ds.t.sel(t=slice(0, T_CHECK)).values
    return np.max(np.abs(x - ref.x.interp(t=t).values))


def event_time_error(ds, ref):
    n = min(ds.sizes["event"], ref.sizes["event"]) - 1  # the last is 'end'
    return np.max(np.abs(ds.event_time.values[:n] - ref.event_time.values[:n]))


@pytest.mark.parametrize("params", [Params(c=0.3), Params(ffmax=0.9)], ids=["B", "C"])
def test_rk4_with_located_events_has_order_four(params):
    # reference: the exact stepper on a fine grid containing every coarser one
    ref = simulate(params, 3.0, t_end=T_CHECK, dt=DTS[-1] / 4)
    runs = [simulate(params, 3.0, t_end=T_CHECK, dt=dt, method="rk4") for dt in DTS]
    e_samples = [sample_error(ds, ref) for ds in runs]
    e_events = [event_time_error(ds, ref) for ds in runs]
    assert slope(e_samples) >= 3.5, e_samples
    assert slope(e_events) >= 3.5, e_events


def test_naive_rk4_falls_to_order_one_with_friction():
    p = Params(ffmax=0.9)
    ref = simulate(p, 3.0, t_end=T_CHECK, dt=DTS[-1] / 4)
    errors = []
    for dt in DTS:
        xs, _ = naive_rk4(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, 3.0, 0.0, T_CHECK, dt)
        t = np.arange(len(xs)) * dt
        errors.append(np.max(np.abs(xs - ref.x.interp(t=t).values)))
    assert 0.5 <= slope(errors) <= 1.5, errors
