"""The model driven by a force given as samples, linear between them (``docs/numerical-methods.md``,
"A sampled force"): each stretch between two samples is a force ramp with an exact
closed form in every region; the whole run is held against scipy restarted at every
event and at every sample of the force, and against the harmonic closed forms when the
samples come from f0 cos(omega t)."""


import numpy as np
import pytest
from scipy.integrate import solve_ivp

from baselines import scipy_driven
from helpers import region, run_command
from sweep import Params, simulate
from sweep._kernels.regions import FREE, RAMP, closed_form

#: Region constants (k, xo, s, m, c, ffmax) of each regime, and a ramp (f [N], slope [N/s]).
REGIMES = {
    "free, no damping": (0.0, 0.0, 1.0, 1.5, 0.0, 0.3),
    "free, viscous": (0.0, 0.0, -1.0, 1.5, 0.4, 0.3),
    "under-damped": (4.0, 1.0, 1.0, 1.0, 0.2, 0.3),
    "critical": (4.0, 0.0, -1.0, 1.0, 4.0, 0.1),
    "over-damped": (4.0, 0.0, 1.0, 1.0, 9.0, 0.2),
}
RAMP_FORCE = (0.7, -1.3)


def _scipy_ramp(k, xo, s, m, c, ffmax, x0, v0, t):
    f0, slope = RAMP_FORCE

    def rhs(tt, z):
        return [z[1], (-k * (z[0] - xo) - c * z[1] - s * ffmax + f0 + slope * tt) / m]

    sol = solve_ivp(rhs, (0, t), [x0, v0], method="DOP853", rtol=1e-13, atol=1e-14)
    return sol.y[0, -1], sol.y[1, -1]


@pytest.mark.parametrize("name", list(REGIMES))
@pytest.mark.parametrize("t", [1e-6, 0.05, 1.3])
def test_ramp_closed_form_matches_a_tight_scipy_solution(name, t):
    args = REGIMES[name]
    r = region(*args, ramp=RAMP_FORCE)
    assert r.forced == RAMP and (r.regime == FREE) == (args[0] == 0.0)
    x, v = closed_form(r, 0.3, -0.8, t)
    x_ref, v_ref = _scipy_ramp(*args, 0.3, -0.8, t)
    assert x == pytest.approx(x_ref, abs=2e-12) and v == pytest.approx(v_ref, abs=2e-12)


def test_a_zero_ramp_is_the_unforced_region():
    r = region(4.0, 1.0, 1.0, 1.0, 0.2, 0.3, ramp=(0.0, 0.0))
    assert r.forced != RAMP


def multisine(t, seed=3, band=(0.5, 4.0), n=12, rms=0.6):
    """A multisine with random phases over a band [rad/s] (the broadband test force)."""
    rng = np.random.default_rng(seed)
    omegas = np.linspace(*band, n)
    phases = rng.uniform(0, 2 * np.pi, n)
    f = np.sum(np.cos(np.outer(t, omegas) + phases), axis=1)
    return rms * f / np.sqrt(np.mean(f**2))


#: (params, x0, v0): the paper's case A (undamped, no friction: v a quadratic between
#: samples in the gap), a sticking gap case and a case reaching both springs.
RUNS = {
    "undamped, no friction": (Params(), 0.3, 0.0),
    "sticks in the gap": (Params(m=1.0, k1=4.0, k2=3.0, l=1.0, c=0.05, ffmax=0.4), 0.4, 0.0),
    "both springs": (Params(m=1.5, k1=9.0, k2=2.0, l=0.6, c=0.1, ffmax=0.05), 1.5, 0.0),
}


@pytest.mark.parametrize("name", list(RUNS))
def test_runs_under_a_sampled_force_match_scipy_with_restarts(name):
    p, x0, v0 = RUNS[name]
    t_f = np.arange(0.0, 20.0 + 1e-9, 0.05)
    f = multisine(t_f)
    ds = simulate(p, x0, v0, t_end=20.0, dt=1e-2, output="events", force=(t_f, f))

    def force(t):
        return float(np.interp(t, t_f, f))

    events, (x_end, v_end), _ = scipy_driven(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, force,
                                             x0, v0, 20.0, 0.02, breaks=t_f, rtol=1e-12,
                                             atol=1e-13)
    ours = [(t, k) for t, k in zip(ds.event_time.values, ds.event_kind.values)
            if k not in ("start", "start_turn", "start_stick", "end")]
    kinds = {"cross_l_up": "cross", "cross_l_down": "cross", "cross_0_up": "cross",
             "cross_0_down": "cross"}
    assert [kinds.get(k, k) for _, k in ours] == [k for _, k, _ in events]
    assert any(k == "release" for _, k, _ in events) or name != "sticks in the gap"
    np.testing.assert_allclose([t for t, _ in ours], [t for t, _, _ in events], atol=1e-9)
    assert ds.event_x.values[-1] == pytest.approx(x_end, abs=1e-9)
    assert ds.event_v.values[-1] == pytest.approx(v_end, abs=1e-9)


def test_releases_are_where_the_force_balance_reaches_ffmax():
    p, x0, v0 = RUNS["sticks in the gap"]
    t_f = np.arange(0.0, 20.0 + 1e-9, 0.05)
    f = multisine(t_f)
    ds = simulate(p, x0, v0, t_end=20.0, dt=1e-2, output="events", force=(t_f, f))
    kinds = ds.event_kind.values
    releases = np.flatnonzero(kinds == "release")
    assert releases.size >= 3
    for i in releases:
        # the release is where |Fs(x) + f(t)| = ffmax, f the linear interpolant
        x = ds.event_x.values[i]
        fs = -p.k1 * (x - p.l) if x > p.l else (-p.k2 * x if x < 0 else 0.0)
        balance = fs + np.interp(ds.event_time.values[i], t_f, f)
        assert abs(balance) == pytest.approx(p.ffmax, abs=1e-12)


def test_samples_of_a_harmonic_force_converge_to_the_harmonic_run():
    # linear interpolation of f0 cos(omega t) at spacing h errs by at most
    # f0 omega^2 h^2 / 8 in force; the run follows at second order in h
    p = Params(m=1.0, k1=4.0, k2=4.0, l=1.0, c=0.3, ffmax=0.1)
    f0, omega, t_end = 1.0, 1.7, 20.0
    harmonic = simulate(Params(**(p.as_dict() | {"f0": f0, "omega": omega})), 0.0, 0.0,
                        t_end=t_end, dt=0.01)
    errors = []
    for h in (0.02, 0.01, 0.005):
        t_f = np.arange(0.0, t_end + h / 2, h)
        ds = simulate(p, 0.0, 0.0, t_end=t_end, dt=0.01, force=(t_f, f0 * np.cos(omega * t_f)))
        errors.append(float(np.max(np.abs(ds.x.values - harmonic.x.values))))
        # the stored force is the interpolant, within its error bound of the cosine
        bound = f0 * omega**2 * h**2 / 8
        assert np.max(np.abs(ds.f.values - f0 * np.cos(omega * ds.t.values))) <= bound
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.0)), (errors, ratios)
    assert errors[-1] < 1e-4


@pytest.mark.parametrize("force,params,method,message", [
    ((np.array([0.0, 2.0, 1.0, 40.0]), np.zeros(4)), Params(), "exact", "strictly increasing"),
    ((np.array([0.0, 1.0, 40.0]), np.array([0.0, np.nan, 0.0])), Params(), "exact", "NaN"),
    ((np.array([0.5, 40.0]), np.zeros(2)), Params(), "exact", "must cover the run"),
    ((np.array([0.0, 10.0]), np.zeros(2)), Params(), "exact", "must cover the run"),
    ((np.array([0.0, 40.0]), np.zeros(3)), Params(), "exact", "one length"),
    ((np.array([0.0, 40.0]), np.zeros(2)), Params(f0=1.0, omega=1.0), "exact", "not both"),
    ((np.array([0.0, 40.0]), np.zeros(2)), Params(), "rk4", "exact stepper"),
])
def test_a_bad_sampled_force_is_refused(force, params, method, message):
    with pytest.raises(ValueError, match=message):
        simulate(params, 0.5, 0.0, t_end=30.0, dt=1e-2, method=method, force=force)


def _sweep(*args):
    return run_command("sweep", *args)


@pytest.mark.slow
def test_cli_simulate_with_a_force_file(tmp_path):
    from sweep.io import open_file

    t_f = np.arange(0.0, 10.0 + 1e-9, 0.05)
    path = tmp_path / "force.csv"
    np.savetxt(path, np.column_stack([t_f, multisine(t_f)]), delimiter=",", header="t,f",
               comments="")
    out = tmp_path / "run.nc"
    res = _sweep("simulate", "--force", str(path), "--t-end", "10", "--dt", "0.01",
                 "--c", "0.05", "--ffmax", "0.4", "-o", str(out))
    assert res.returncode == 0, res.stderr
    with open_file(out) as ds:
        assert "sampled force" in ds.attrs["forcing"] and ds.f.attrs["units"] == "N"
        np.testing.assert_allclose(ds.f.values, np.interp(ds.t.values, t_f,
                                                          multisine(t_f)), atol=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,f\n0,0\n2,1\n1,0\n10,0\n")
    res = _sweep("simulate", "--force", str(bad), "--t-end", "10", "-o", str(tmp_path / "b.nc"))
    assert res.returncode == 2 and "strictly increasing" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "b.nc").exists()
