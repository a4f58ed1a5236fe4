"""Closed forms of one region against scipy and against their own limits."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import region
from sweep._kernels.regions import (
    CRITICAL, FREE, OVER, UNDER, closed_form, step_map, velocity_zero_time,
)

# (k, xo, s, m, c, ffmax, regime): one of each regime, with and without friction
REGIONS = [
    (4.0, 1.0, -1.0, 1.0, 0.3, 0.9, UNDER),
    (4.0, 0.0, 1.0, 2.0, 0.0, 0.0, UNDER),
    (4.0, 1.0, -1.0, 1.0, 4.0, 0.5, CRITICAL),
    (4.0, 0.0, 1.0, 1.0, 10.0, 0.5, OVER),
    (1e4, 1.0, 1.0, 1.0, 0.1, 0.05, UNDER),
    (0.0, 0.0, 1.0, 1.0, 0.3, 0.2, FREE),
    (0.0, 0.0, -1.0, 1.0, 0.0, 0.9, FREE),
    (0.0, 0.0, 1.0, 1.0, 0.01, 0.0, FREE),
]


def _scipy(k, xo, s, m, c, ffmax, x0, v0, t):
    sol = solve_ivp(lambda _, z: [z[1], (-k * (z[0] - xo) - c * z[1] - s * ffmax) / m],
                    (0, t), [x0, v0], method="DOP853", rtol=1e-13, atol=1e-13)
    return sol.y[:, -1]


@pytest.mark.parametrize("case", REGIONS)
def test_closed_form_matches_scipy(case):
    *args, regime = case
    r = region(*args)
    assert r.regime == regime
    x0, v0 = 2.0, 0.7 * args[2]
    for t in (0.01, 0.3, 1.7):
        x, v = closed_form(r, x0, v0, t)
        xr, vr = _scipy(*args, x0, v0, t)
        assert x == pytest.approx(xr, rel=1e-10, abs=1e-11)
        assert v == pytest.approx(vr, rel=1e-10, abs=1e-11)


@pytest.mark.parametrize("side", [1 - 1e-9, 1 + 1e-9])
def test_critical_is_the_limit_of_under_and_over_damping(side):
    crit = region(4.0, 0.0, 1.0, 1.0, 4.0, 0.3)
    near = region(4.0, 0.0, 1.0, 1.0, 4.0 * side, 0.3)
    assert crit.regime == CRITICAL and near.regime in (UNDER, OVER)
    for t in (0.1, 1.0, 5.0):
        xc, vc = closed_form(crit, 3.0, -1.0, t)
        xn, vn = closed_form(near, 3.0, -1.0, t)
        assert xn == pytest.approx(xc, rel=1e-7) and vn == pytest.approx(vc, rel=1e-7)


@pytest.mark.parametrize("case", REGIONS)
def test_step_map_repeated_equals_closed_form(case):
    *args, _ = case
    r = region(*args)
    h, n = 1e-3, 1000
    shift, d11, d12, d21, d22, b1, b2 = step_map(r, h)
    x0, v0 = 2.0, 0.7 * args[2]
    u, v = x0 - shift, v0
    for _ in range(n):
        u, v = u + (d11 * u + d12 * v + b1), v + (d21 * u + d22 * v + b2)
    x_ref, v_ref = closed_form(r, x0, v0, n * h)
    assert u + shift == pytest.approx(x_ref, rel=1e-12, abs=1e-12)
    assert v == pytest.approx(v_ref, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("case", REGIONS)
def test_velocity_zero_time_is_the_first_zero(case):
    *args, _ = case
    r = region(*args)
    s = args[2]
    x0, v0 = 2.0, 0.7 * s
    t_v = velocity_zero_time(r, x0, v0)
    grid = np.linspace(0, min(t_v, 50.0), 2001)[:-1]
    speeds = np.array([s * closed_form(r, x0, v0, t)[1] for t in grid])
    assert np.all(speeds > 0)  # no earlier zero
    if math.isfinite(t_v):
        assert closed_form(r, x0, v0, t_v)[1] == pytest.approx(0.0, abs=1e-12)
