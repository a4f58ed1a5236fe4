"""Sweeps: eq. 8 on grids, agreement with simulate, maps, files, threads, Dask."""

import math

import numpy as np
import pytest
import xarray as xr

import sweep
from sweep import Params, period_map, run, simulate
from sweep.io import open_file, read_netcdf, write_netcdf
from sweep.batch.period_map import MAP_DIM, with_period_map
from sweep.motion.metrics import PER_CYCLE
from helpers import measures


def eq8(x_max, l, k1=4.0, k2=4.0, m=1.0):
    """Paper eq. 8 for a start at rest at x_max > l."""
    vmax = math.sqrt(k1 / m) * (x_max - l)
    return math.pi * math.sqrt(m / k1) + math.pi * math.sqrt(m / k2) + 2 * l / vmax


def test_undamped_sweep_matches_eq8_at_every_grid_point():
    x0 = np.linspace(1.5, 5.0, 15)
    ls = np.array([0.0, 0.5, 1.0, 1.4])
    ds = run({"x0": x0, "l": ls}, {"k1": 4.0, "k2": 9.0}, t_end=60.0, max_cycles=5)
    assert ds.period.dims == ("x0", "l", "cycle")
    for i, a in enumerate(x0):
        for j, l in enumerate(ls):
            n = int(ds.n_cycles[i, j])
            assert n >= 3
            expected = eq8(a, l, k1=4.0, k2=9.0)
            np.testing.assert_allclose(ds.period.values[i, j, :n], expected, rtol=1e-10)
            # amplitude: energy k1 (x0 - l)^2 = k2 x_min^2
            x_min = -(a - l) * math.sqrt(4.0 / 9.0)
            np.testing.assert_allclose(ds.amplitude.values[i, j, :n], (a - x_min) / 2,
                                       rtol=1e-12)
            assert ds.status.values[i, j] == ("cycle_limit" if n == 5 else "moving")


@pytest.mark.parametrize("method", ["exact", "rk4"])
@pytest.mark.parametrize("fixed", [{"c": 0.3}, {"ffmax": 0.9}, {"c": 0.1, "ffmax": 0.2}])
def test_sweep_agrees_case_by_case_with_simulate(method, fixed):
    axes = {"x0": np.array([1.2, 2.0, 3.0, 4.5]), "k2": np.array([1.0, 4.0])}
    ds = run(axes, fixed, t_end=30.0, dt=1e-3, method=method)
    for i, x0 in enumerate(axes["x0"]):
        for j, k2 in enumerate(axes["k2"]):
            one = simulate(Params(**fixed, k2=k2), x0, t_end=30.0, dt=1e-3, method=method,
                           output="events")
            n = one.sizes["cycle"]
            for name in PER_CYCLE:
                got = ds[name].values[i, j]
                np.testing.assert_array_equal(got[:n], one[name].values, err_msg=name)
                assert np.all(np.isnan(got[n:]))
            for name in ("n_cycles", "rest_time", "rest_position", "status"):
                assert ds[name].values[i, j] == one[name].values or (
                    np.isnan(ds[name].values[i, j]) and np.isnan(one[name].values)), name


def test_spring_metrics_of_the_papers_case_b():
    ds = run({"x0": [3.0]}, {"c": 0.3})
    one = simulate(Params(c=0.3), 3.0)
    kinds = one.event_kind.values.tolist()
    # cycle 0 (maximum 0 at t = 0 to maximum 1): starts 2 m into spring 1, enters
    # spring 2 and turns 1.445 m into it, and re-enters spring 1 before maximum 1
    assert ds.penetration_1.values[0, 0] == pytest.approx(2.0)
    i = kinds.index("cross_0_down")
    assert ds.impact_speed_2.values[0, 0] == abs(one.event_v.values[i])
    assert ds.penetration_2.values[0, 0] == pytest.approx(1.4450712348694712, abs=1e-12)
    j = kinds.index("cross_l_up")
    assert ds.impact_speed_1.values[0, 0] == one.event_v.values[j]
    # energy: the impact speed into spring 2 is the speed that spring's energy gives back
    assert 0.5 * ds.impact_speed_2.values[0, 0] ** 2 > 0.5 * 4.0 * 1.4450712348694712**2
    # the last maximum (1.0019 m, t = 27.9 s) starts a cycle that never enters spring 2
    last = int(ds.n_cycles[0])
    assert np.isnan(ds.impact_speed_2.values[0, last])


def test_zip_mode_gives_one_case_dimension():
    ds = run({"x0": [3.0, 2.0, 4.0], "c": [0.0, 0.3, 0.1]}, mode="zip")
    assert ds.period.dims == ("case", "cycle") and ds.sizes["case"] == 3
    assert ds.x0.dims == ("case",) and list(ds.c.values) == [0.0, 0.3, 0.1]
    assert ds.period.values[0, 0] == pytest.approx(math.pi + 0.5, rel=1e-12)
    with pytest.raises(ValueError, match="equal length"):
        run({"x0": [3.0, 2.0], "c": [0.0]}, mode="zip")


def test_cycle_limit():
    ds = run({"x0": [3.0]}, t_end=1000.0, max_cycles=7)
    assert ds.status.values[0] == "cycle_limit" and int(ds.n_cycles[0]) == 7
    assert ds.sizes["cycle"] == 7 and ds.attrs["max_cycles"] == 7


def test_results_do_not_depend_on_threads_or_chunks():
    axes = {"x0": np.linspace(1.5, 5, 40), "ffmax": [0.0, 0.3, 0.9]}
    one = run(axes, {"c": 0.05}, threads=1)
    two = run(axes, {"c": 0.05}, threads=2, chunk=7)
    xr.testing.assert_identical(one, two)


def test_file_round_trip_carries_the_metadata(tmp_path):
    ds = with_period_map(run({"x0": np.linspace(1.5, 5, 20), "l": [0.5, 1.0]}, {"c": 0.3}))
    path = write_netcdf(ds, tmp_path / "map.nc")
    back = open_file(path)
    assert back.attrs["kind"] == "sweep" and back.attrs["c"] == 0.3
    assert back.attrs["method"] == "exact" and "event to event" in back.attrs["stepping"]
    for attr in ("m", "k1", "k2", "ffmax", "v0", "t_end", "dt", "max_cycles", "source"):
        assert attr in back.attrs, attr
    for name in list(back.data_vars) + list(back.coords):
        assert "long_name" in back[name].attrs, name
        assert ("units" in back[name].attrs) == measures(back[name]), name
    assert back.map_period.dims == (MAP_DIM, "l")
    # the file adds only its history: the time and command that wrote it
    read = read_netcdf(path).load()
    assert read.attrs.pop("history").startswith("20")
    xr.testing.assert_identical(read, ds)
    back.close()


def test_period_map_reproduces_eq8_as_a_function_of_amplitude():
    # the docstring's claim: 500 x0 points over [1.5, 5] m give better than 1e-9
    x0 = np.linspace(1.5, 5.0, 500)
    ds = run({"x0": x0, "l": [1.0]}, t_end=30.0, max_cycles=2)
    amp = np.linspace(1.1, 3.2, 57)
    pm = period_map(ds, amp)
    assert pm.dims == (MAP_DIM, "l")
    # k1 = k2: A = (2 (x0 - l) + l) / 2, so x0 = A + l / 2
    expected = np.array([eq8(a + 0.5, 1.0) for a in amp])
    np.testing.assert_allclose(pm.values[:, 0], expected, rtol=1e-9, atol=0)
    # outside the covered amplitudes: NaN
    outside = period_map(ds, np.array([0.5, 4.6]))  # covered: 1.0 to 4.5
    assert np.all(np.isnan(outside.values))


def test_period_map_pools_damped_cycles_onto_one_curve():
    # the pairs of all x0 lie on one curve: a map from a coarse x0 grid equals, at the
    # amplitudes of a single finer run's cycles, that run's own periods
    ds = run({"x0": np.linspace(2.0, 5.0, 600)}, {"c": 0.05}, t_end=60.0)
    probe = simulate(Params(c=0.05), 3.37, t_end=60.0, output="events")
    n = int(probe.n_cycles)
    amp, per = probe.amplitude.values[:n], probe.period.values[:n]
    pm = period_map(ds, amp)
    ok = np.isfinite(pm.values)
    assert ok.sum() >= 5
    np.testing.assert_allclose(pm.values[ok], per[ok], rtol=1e-8)


@pytest.mark.parametrize("axes,params,message", [
    ({"q": [1.0]}, None, "unknown parameter 'q'"),
    ({"x0": []}, None, "non-empty"),
    ({"x0": ["a", "b"]}, None, "not numeric"),
    ({"l": [1.0, -0.5]}, None, r"l\[1\] = -0.5: l must be >= 0"),
    ({"x0": [1.0, math.inf]}, None, r"x0\[1\] = inf"),
    ({"m": [1.0, 0.0]}, None, r"m\[1\] = 0: m must be > 0"),
    ({"x0": [3.0]}, {"c": -1}, "c must be >= 0"),
])
def test_bad_sweeps_are_refused_by_name(axes, params, message):
    with pytest.raises(ValueError, match=message):
        run(axes, params)


def test_rk4_sweep_refuses_a_dt_past_the_stiffest_case():
    with pytest.raises(ValueError, match="rk4 stability bound"):
        run({"k1": [4.0, 1e8]}, method="rk4", dt=1e-3)


def test_progress_reports_reach_the_total():
    seen = []
    run({"x0": np.linspace(1.5, 5, 300)}, progress=lambda d, n: seen.append((d, n)))
    assert seen[0] == (0, 300) and seen[-1] == (300, 300)
    assert all(b[0] >= a[0] for a, b in zip(seen, seen[1:]))


def _per_case_message(axes, fixed):
    """The message of the first bad value by the rules of Params applied value by
    value (how axes were checked before the check was vectorised)."""
    from sweep import Params
    from sweep.motion.checks import finite_float

    for name, values in axes.items():
        for i, value in enumerate(np.asarray(values, float)):
            try:
                if name in ("x0", "v0"):
                    finite_float(name, value, {"x0": "m", "v0": "m/s"}[name])
                else:
                    alone = ({"omega": 1.0} if name == "f0" else
                             {"f0": 0.0} if name == "omega" else {})
                    Params(**(fixed | alone | {name: value}))
            except ValueError as err:
                return f"{name}[{i}] = {value:g}: {err}"
    return None


@pytest.mark.parametrize("mode", ["grid", "zip"])
@pytest.mark.parametrize("seed", range(12))
def test_vectorised_validation_gives_the_per_case_messages(mode, seed):
    rng = np.random.default_rng(seed)
    names = ["m", "k1", "k2", "l", "c", "ffmax", "f0", "omega", "x0", "v0"]
    picked = list(rng.choice(names, size=3, replace=False))
    n = 6
    axes = {name: rng.uniform(0.5, 2.0, n) for name in picked}
    # one or two bad values somewhere: negative, zero (the rule of m), inf or nan
    for _ in range(int(rng.integers(1, 3))):
        name = picked[int(rng.integers(len(picked)))]
        axes[name][int(rng.integers(n))] = rng.choice([-1.5, 0.0, np.inf, np.nan, -0.0])
    fixed = {"f0": 0.0, "omega": 0.0}
    expected = _per_case_message(axes, sweep.Params(**fixed).as_dict())
    if expected is None:
        run(axes, fixed, mode=mode, t_end=0.5)
        return
    with pytest.raises(ValueError) as err:
        run(axes, fixed, mode=mode, t_end=0.5)
    assert str(err.value) == expected


@pytest.mark.parametrize("mode", ["grid", "zip"])
@pytest.mark.parametrize("name", ["m", "k1", "k2", "l", "c", "ffmax", "f0", "omega",
                                  "x0", "v0"])
@pytest.mark.parametrize("bad", [-1.0, 0.0, np.inf, -np.inf, np.nan])
def test_every_rule_of_the_vectorised_check_gives_the_per_case_message(mode, name, bad):
    other = "c" if name != "c" else "l"
    axes = {other: [0.1, 0.2, 0.3], name: [1.0, 2.0, bad]}
    fixed = {"f0": 0.0, "omega": 0.0}
    expected = _per_case_message(axes, sweep.Params(**fixed).as_dict())
    if expected is None:  # 0 is allowed for all but m; -1 is allowed for x0 and v0
        assert (bad == 0.0 and name != "m") or (bad == -1.0 and name in ("x0", "v0"))
        return
    with pytest.raises(ValueError) as err:
        run(axes, fixed, mode=mode, t_end=0.1)
    assert str(err.value) == expected
