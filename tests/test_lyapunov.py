"""Lyapunov exponents from the exact tangent map, against closed forms (the linear
oscillator), Floquet multipliers of orbits found by shooting, Liouville's formula with
the saltation of the reversals, and an independent two-trajectory estimate by scipy."""

import math

import numpy as np
import pytest

import sweep
from baselines import scipy_forced, spring_force
from sweep._kernels.monodromy import strobe_map
from sweep.cli.commands import main
from sweep.motion.checks import model_record

#: A bilinear oscillator against a hard one-sided stop (stiffness ratio 100, the kind
#: of Shaw and Holmes), forced where its motion is chaotic.
HARD_STOP = dict(m=1.0, k1=100.0, k2=1.0, l=0.0, c=0.1, ffmax=0.0, f0=1.0, omega=2.8)


#: Friction over forcing of the random draws: none, mostly sliding, mostly sticking.
FRICTION = {"none": (0.0, 0.0), "sliding": (0.02, 0.5), "sticking": (0.5, 0.9)}


def _random_clearance(rng, friction):
    """Asymmetric springs, a gap of 0 to 1 m, friction ``FRICTION[friction]`` times f0."""
    f0 = rng.uniform(0.5, 3.0)
    return sweep.Params(m=rng.uniform(0.5, 2.0), k1=rng.uniform(1.0, 10.0),
                        k2=rng.uniform(1.0, 10.0), l=rng.uniform(0.0, 1.0),
                        c=rng.uniform(0.05, 0.5), ffmax=rng.uniform(*FRICTION[friction]) * f0,
                        f0=f0, omega=rng.uniform(0.5, 4.0))


@pytest.mark.parametrize("seed", range(6))
def test_a_linear_forced_oscillator_has_the_exponents_of_its_eigenvalues(seed):
    """One spring each side, no gap, no friction: the exponents are the real parts of
    the eigenvalues of the linear system (-c / 2m twice when under-damped), and 2000
    periods from an unaligned start get within 1e-3, and within the standard error (which
    over-states the error of a regular motion: its blocks' deviations cancel in the
    sum)."""
    rng = np.random.default_rng(seed)
    m, k = rng.uniform(0.3, 3.0), rng.uniform(0.5, 20.0)
    zeta = rng.choice([rng.uniform(0.01, 0.8), rng.uniform(1.2, 2.0)])
    c = 2.0 * zeta * math.sqrt(k * m)
    p = sweep.Params(m=m, k1=k, k2=k, l=0.0, c=c, ffmax=0.0, f0=rng.uniform(0.1, 5.0),
                     omega=rng.uniform(0.3, 3.0) * math.sqrt(k / m))
    ds = sweep.lyapunov(p, periods=2000, transient=0)
    g, disc = c / (2.0 * m), (c / (2.0 * m)) ** 2 - k / m
    root = math.sqrt(disc) if disc > 0 else 0.0
    error = np.abs(ds.lyapunov.values - np.array([-g + root, -g - root]))
    assert np.all(error < 1e-3)
    assert np.all(error <= ds.lyapunov_stderr.values)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("friction", FRICTION)
def test_a_stable_orbit_has_the_exponents_of_its_floquet_multipliers(seed, friction):
    """Where a run settles on a stable orbit of p periods, its exponents converge to
    ln |mu| / (p T) of the multipliers that shooting finds at that orbit (a stick: the
    multiplier 0 and the exponent -inf, both exactly)."""
    p = _random_clearance(np.random.default_rng(100 + seed), friction)
    ds = sweep.lyapunov(p, periods=2000, transient=300)
    x, v = float(ds.x_end), float(ds.v_end)
    order = int(sweep.steady_state(p, x, v, transient=0).steady_period_ratio)
    orbit = sweep.periodic_orbit(p, (x, v), order=order)
    assert bool(orbit.stable)
    mu = np.abs(orbit.multiplier_real.values + 1j * orbit.multiplier_imag.values)
    with np.errstate(divide="ignore"):
        reference = np.log(mu) * p.omega / (2.0 * math.pi * order)
    lam, stderr = ds.lyapunov.values, ds.lyapunov_stderr.values
    assert not np.any(np.isnan(lam))
    stuck = np.isinf(reference)
    assert np.array_equal(np.isinf(lam), stuck)
    assert np.all(lam[stuck] == -np.inf) and np.all(stderr[stuck] == 0.0)
    assert (int(ds.stick_periods) > 0) == bool(stuck[1])
    if bool(orbit.family):
        # the neutral shift of a family: a member that touches a spring is pushed back
        # by less each period, so the first exponent tends to 0 like log(n) / (n T)
        n = 2300
        assert -3.0 * math.log(n) * p.omega / (2.0 * math.pi * n) < lam[0] <= 1e-12
        if not stuck[1]:
            assert abs(lam.sum() - reference.sum()) <= stderr[1]  # the other one
        return
    error = np.abs(lam[~stuck] - reference[~stuck])
    assert np.all(error <= np.maximum(stderr[~stuck], 1e-12))
    assert np.all(stderr[~stuck] < 2e-3)


@pytest.mark.parametrize("periods", [1, 7, 100, 1000])
@pytest.mark.parametrize("seed", range(4))
def test_without_friction_the_exponents_add_up_to_minus_c_over_m(seed, periods):
    """Contact crossings keep the phase-space area (their saltation matrices have
    determinant 1), so the tangent matrices, renormalised period by period, shrink
    areas at exp(-c t / m) over any number of periods, chaotic runs included."""
    rng = np.random.default_rng(200 + seed)
    params = [_random_clearance(rng, "none"), sweep.Params(**HARD_STOP)]
    for p in params:
        ds = sweep.lyapunov(p, x0=rng.uniform(-1, 1), v0=rng.uniform(-1, 1),
                            periods=max(periods, 2), transient=0, blocks=2)
        assert float(ds.lyapunov.sum()) == pytest.approx(-p.c / p.m, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_with_friction_the_sum_follows_the_saltation_of_each_reversal(seed):
    """While sliding, areas shrink as exp(-c t / m); a reversal at velocity zero
    multiplies them by a+ / a- = (|D| - ffmax) / (|D| + ffmax), D the spring and external
    force there (``docs/numerical-methods.md``, "Lyapunov exponents").  The reversals are
    taken from an independent simulation of the same run."""
    rng = np.random.default_rng(300 + seed)
    periods = 40
    for _ in range(20):  # the first draw that never sticks (a stick: -inf, asserted)
        p = _random_clearance(rng, "sliding")
        p = sweep.Params(**(p.as_dict() | {"f0": 4.0 * p.ffmax + rng.uniform(1.0, 3.0)}))
        x0, v0 = rng.uniform(-0.5, 1.5), rng.uniform(0.2, 1.0)
        ds = sweep.lyapunov(p, x0, v0, periods=periods, transient=0, blocks=2)
        if int(ds.stick_periods) == 0:
            break
        assert float(ds.lyapunov[1]) == -np.inf
    assert int(ds.stick_periods) == 0
    t_end = periods * 2.0 * math.pi / p.omega
    run = sweep.simulate(p, x0, v0, t_end=t_end, dt=t_end / 10)
    turns = run.event_kind.values == "turn"
    assert turns.sum() >= periods  # the draw exercises reversals
    t, x = run.event_time.values[turns], run.event_x.values[turns]
    drive = np.abs([spring_force(xi, p.k1, p.k2, p.l) for xi in x]
                   + p.f0 * np.cos(p.omega * t))
    liouville = -p.c / p.m + np.sum(np.log((drive - p.ffmax) / (drive + p.ffmax))) / t_end
    assert float(ds.lyapunov.sum()) == pytest.approx(liouville, rel=1e-9, abs=1e-12)


def test_a_stick_makes_the_second_exponent_minus_inf_never_nan():
    p = sweep.Params(m=1.0, k1=4.0, k2=4.0, l=0.5, c=0.1, ffmax=1.0, f0=1.5, omega=1.0)
    ds = sweep.lyapunov(p, periods=200, transient=50)
    assert int(ds.stick_periods) == 200
    assert float(ds.lyapunov[1]) == -np.inf and float(ds.lyapunov_stderr[1]) == 0.0
    assert np.isfinite(float(ds.lyapunov[0]))
    assert not np.any(np.isnan(ds.lyapunov_stderr.values))


@pytest.mark.slow
def test_a_chaotic_exponent_agrees_with_two_trajectories_by_scipy():
    """Against a hard stop the motion is chaotic: the largest exponent is positive and
    equals, within the standard error of the difference, the growth of the distance
    between two nearby solutions by scipy (restarted at every contact, renormalised each
    period to 1e-8), which uses no tangent map at all."""
    p = sweep.Params(**HARD_STOP)
    ds = sweep.lyapunov(p, periods=4000, transient=200)
    lam, se = float(ds.lyapunov[0]), float(ds.lyapunov_stderr[0])
    assert lam > 10.0 * se
    period = 2.0 * math.pi / p.omega
    scale = np.array([1.0, 1.0 / math.sqrt(p.k1 / p.m)])
    z = np.array([float(ds.x_end), float(ds.v_end)])
    d0 = 1e-8
    y = z + np.array([d0, 0.0])
    logs = []
    for _ in range(500):
        z, y = (np.array(scipy_forced(**HARD_STOP, x0=s[0], v0=s[1], t_end=period)[1])
                for s in (z, y))
        d = float(np.hypot(*((y - z) * scale)))
        logs.append(math.log(d / d0))
        y = z + (y - z) * (d0 / d)
    means = [block.mean() / period for block in np.array_split(np.array(logs), 20)]
    reference, reference_se = np.mean(logs) / period, np.std(means, ddof=1) / math.sqrt(20)
    assert abs(lam - reference) <= math.hypot(se, reference_se)


def test_bad_input_is_refused_in_one_line():
    with pytest.raises(ValueError, match="free vibration has no period"):
        sweep.lyapunov(sweep.Params(c=0.1))
    forced = sweep.Params(c=0.1, f0=1.0, omega=1.0)
    with pytest.raises(ValueError, match="periods must be a whole number >= 20"):
        sweep.lyapunov(forced, periods=10)
    with pytest.raises(ValueError, match="blocks must be a whole number >= 2"):
        sweep.lyapunov(forced, blocks=1)
    with pytest.raises(ValueError, match="x0 must be a finite number"):
        sweep.lyapunov(forced, x0=math.nan)
    with pytest.raises(ValueError, match="params must be a sweep.Params"):
        sweep.lyapunov({"f0": 1.0})


def test_a_response_gains_the_largest_exponent_and_nothing_else_changes():
    """``frequency_response(..., lyapunov=n)``: at a step that settled on an orbit of p
    periods, the largest exponent is ln |mu| / (p T) of the orbit's largest multiplier
    within log(cond V) / (n T), V the eigenvectors of its monodromy matrix in the
    tangent coordinates (x, v / nu) (how far |J^n q| can stray from |mu|^n for any unit
    q); in the chaotic window it is positive; every other output is as without it."""
    p = {k: v for k, v in HARD_STOP.items() if k != "omega"}
    omega = np.array([2.0, 2.2, 2.4, 2.78])
    n = 420  # a whole number of periods of every orbit up to order 7
    plain = sweep.frequency_response({"omega": omega}, p)
    ds = sweep.frequency_response({"omega": omega}, p, lyapunov=n)
    assert ds.attrs["lyapunov"] == n
    for name in plain.data_vars:
        np.testing.assert_array_equal(plain[name].values, ds[name].values)
    assert set(ds.data_vars) - set(plain.data_vars) == {"largest_lyapunov"}
    nu = math.sqrt(max(p["k1"], p["k2"]) / p["m"])
    settled = 0
    for w in omega:
        for direction in ("up", "down"):
            step = ds.sel(omega=w, direction=direction)
            lam = float(step.largest_lyapunov)
            if not np.isfinite(float(step.period_ratio)):
                continue
            order = int(step.period_ratio)
            start = (float(step.poincare_x[-1]), float(step.poincare_v[-1]))
            orbit = sweep.periodic_orbit(sweep.Params(**p, omega=w), start, order=order)
            mu = orbit.multiplier_real.values[0] + 1j * orbit.multiplier_imag.values[0]
            image = strobe_map(model_record(sweep.Params(**p, omega=w)), *start, order)
            jac = image.jac * np.array([[1.0, nu], [1.0 / nu, 1.0]])
            bound = math.log(np.linalg.cond(np.linalg.eig(jac)[1])) * w / (2 * math.pi * n)
            reference = math.log(abs(mu)) * w / (2.0 * math.pi * order)
            assert abs(lam - reference) <= bound
            settled += 1
    assert settled >= 5
    assert np.all(ds.largest_lyapunov.sel(omega=2.78).values > 0.05)


HARD_STOP_TOML = """
[params]
k1 = 100.0
k2 = 1.0
l = 0.0
c = 0.1
f0 = 1.0
[sweep]
omega = {start = 2.6, stop = 2.9, num = 4}
"""


def test_sweep_response_lyapunov_and_its_bifurcation_picture(tmp_path, capsys):
    config, out, png = tmp_path / "r.toml", tmp_path / "r.nc", tmp_path / "bif.png"
    config.write_text(HARD_STOP_TOML)
    argv = ["response", str(config), "--quiet"]
    assert main([*argv, "--lyapunov", "50", "-o", str(out)]) == 0
    with sweep.io.open_file(out) as ds:
        assert ds.largest_lyapunov.dims == ("omega", "direction")
        assert ds.largest_lyapunov.attrs["units"] == "1/s"
        assert ds.attrs["lyapunov"] == 50
    assert main(["plot", str(out), "--kind", "bifurcation", "--colour-by", "lyapunov",
                 "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000
    config.write_text(HARD_STOP_TOML + "[run]\nlyapunov = 30\n")
    assert main([*argv, "-o", str(out)]) == 0
    with sweep.io.open_file(out) as ds:
        assert ds.attrs["lyapunov"] == 30 and "largest_lyapunov" in ds
    assert main([*argv, "--lyapunov", "0", "-o", str(out)]) == 0  # without the exponent
    capsys.readouterr()
    assert main(["plot", str(out), "--kind", "bifurcation", "--colour-by", "lyapunov",
                 "-o", str(png)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no Lyapunov exponents: run sweep response with --lyapunov" in err
    assert len(err.splitlines()) == 1


@pytest.mark.slow
def test_a_long_run_of_the_exponents_answers_ctrl_c_at_once(tmp_path):
    """Two million periods take about a minute; an interrupt a second into them ends the
    call with KeyboardInterrupt within a call of the kernel, not at its end."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "long.py"
    script.write_text("import sweep\n"
                      f"p = sweep.Params(**{HARD_STOP!r})\n"
                      "sweep.lyapunov(p, periods=20, transient=0)\n"
                      "print('go', flush=True)\n"
                      "sweep.lyapunov(p, periods=2_000_000, transient=0)\n")
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "go"
    time.sleep(1.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - sent < 5.0
    assert proc.returncode != 0 and "KeyboardInterrupt" in err
