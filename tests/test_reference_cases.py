"""Every case of ``tests/data/cases.json`` (``tests/data/README.md``), for both steppers."""

import numpy as np
import pytest

import json

from conftest import REFERENCE
from sweep import Params, simulate

CASES = [c["name"] for c in json.loads(REFERENCE.read_text())["cases"]]
STATUS = {"stick": "stuck", "asymptotic": "creeping", "moving": "moving"}
#: The reference file truncates lists at this length (its "description").
TRUNCATED = 400

#: rk4 settings per case: dt, and the tolerance its error of order dt^4 allows.
RK4 = {"stiff_asym": (1e-4, 1e-8), "stiff_asym_damped": (1e-4, 1e-8),
       "graze_undamped": (None, None), "long_A": (1e-3, 1e-9),
       "stick_below_1e-09": (1e-3, 1e-6)}


def run(case, method, dt):
    p = Params(**case["params"])
    output = "events" if case["t_end"] > 1e4 else "full"
    return simulate(p, case["x0"], case["v0"], case["t_end"], dt, method=method,
                    output=output)


def check(ds, case, tol):
    ref_events = case["events"]
    n = len(ref_events)
    assert ds.sizes["event"] == case["n_events"]
    assert ds.event_kind.values[:n].tolist() == [e["kind"] for e in ref_events]
    np.testing.assert_allclose(ds.event_time.values[:n], [e["t"] for e in ref_events],
                               rtol=tol, atol=tol)
    np.testing.assert_allclose(ds.event_x.values[:n], [e["x"] for e in ref_events],
                               rtol=0, atol=tol)
    np.testing.assert_allclose(ds.event_v.values[:n], [e["v"] for e in ref_events],
                               rtol=0, atol=tol)
    assert int(ds.n_cycles) == case["n_cycles"]
    m = min(len(case["periods"]), int(ds.n_cycles))
    np.testing.assert_allclose(ds.period.values[:m], case["periods"][:m], rtol=tol)
    amplitudes = ds.amplitude.values[~np.isnan(ds.amplitude.values)]
    m = min(len(case["amplitudes"]), len(amplitudes))
    if len(case["amplitudes"]) < TRUNCATED:
        assert len(amplitudes) == len(case["amplitudes"])
    else:  # the file keeps the first TRUNCATED of a longer list
        assert len(amplitudes) >= TRUNCATED
    np.testing.assert_allclose(amplitudes[:m], case["amplitudes"][:m], rtol=0, atol=tol)
    rest = case["rest"]
    assert ds.status.item() == STATUS[rest["kind"]]
    if rest["x"] is not None:
        assert float(ds.rest_position) == pytest.approx(rest["x"], abs=tol)
    if rest["t"] is not None:
        assert float(ds.rest_time) == pytest.approx(rest["t"], abs=tol)
    if "x" in ds:
        samples = case["samples"]
        t_ref = np.asarray(samples["t"])
        idx = np.clip(np.searchsorted(ds.t.values, t_ref - 1e-9), 0, ds.sizes["t"] - 1)
        on_grid = np.abs(ds.t.values[idx] - t_ref) <= 1e-9 * np.maximum(1.0, t_ref)
        assert on_grid.sum() >= 2
        for var in ("x", "v", "a"):
            got = ds[var].values[idx[on_grid]]
            np.testing.assert_allclose(got, np.asarray(samples[var])[on_grid], rtol=0,
                                       atol=10 * tol, err_msg=var)


@pytest.mark.parametrize("name", CASES)
def test_exact_matches_reference(reference_cases, name):
    # the reference solver sums event times over long runs; 1e-9 covers its own drift
    check(run(reference_cases[name], "exact", 1e-3), reference_cases[name], 1e-9)


@pytest.mark.parametrize("name", CASES)
def test_exact_with_coarse_dt_matches_reference(reference_cases, name):
    case = reference_cases[name]
    check(run(case, "exact", case["t_end"] / 30), case, 1e-9)


@pytest.mark.parametrize("name", [n for n in CASES if RK4.get(n, (1, 1))[0] is not None])
def test_rk4_matches_reference(reference_cases, name):
    dt, tol = RK4.get(name, (1e-3, 1e-9))
    check(run(reference_cases[name], "rk4", dt), reference_cases[name], tol)
