"""Identification on data made by the simulator from known parameters
(``docs/design.md``, "Identification").

Every record is sampled at dt = 1e-3 s over t in [0, 30] s (the coverage test: 5 s),
with fixed seeds; the fit never sees its own output.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

import identify
from identify.data import check_signals
from identify.design import global_columns, regressors
from sweep import Params, simulate
from sweep.io import open_file
from sweep.model import spring_forces
from helpers import run_command

# name: (params, x0 in the data's coordinates, gap position)
CASES = {
    "A": (Params(), 3.0, 0.0),
    "B": (Params(c=0.3), 3.0, 0.0),
    "C": (Params(ffmax=0.9), 3.0, 0.0),
    "asym": (Params(m=2.0, k1=9.0, k2=2.0, l=1.1, c=0.1, ffmax=0.3), 2.9, -0.4),
}
NAMES = ("k1", "k2", "l", "c", "ffmax", "x_gap", "x_upper", "f_bias")


def record(name, t_end=30.0):
    p, x0, gap = CASES[name]
    ds = simulate(p, x0 - gap, 0.0, t_end=t_end, dt=1e-3)
    return p, gap, ds.t.values, ds.x.values + gap, ds.a.values, ds.v.values


def truth(p, gap):
    return {"k1": p.k1, "k2": p.k2, "l": p.l, "c": p.c, "ffmax": p.ffmax, "x_gap": gap,
            "x_upper": gap + p.l, "f_bias": 0.0}


def scale(name, p, a):
    """Natural scale for a parameter whose true value is 0."""
    return {"c": 2 * math.sqrt(max(p.k1, p.k2) * p.m), "ffmax": p.m * np.max(np.abs(a)),
            "f_bias": p.m * np.max(np.abs(a)), "x_gap": p.l}.get(name, 1.0)


def check(result, p, gap, a, tol):
    for name, true in truth(p, gap).items():
        est = result.value(name)
        assert np.isfinite(est), name
        if true == 0 or name in ("x_gap", "x_upper"):
            assert abs(est - true) <= tol[name] * scale(name, p, a), (name, est)
        else:
            assert est == pytest.approx(true, rel=tol[name]), (name, est)


def noisy(x, a, seed, level=0.01):
    rng = np.random.default_rng(seed)
    return (x + level * np.sqrt(np.mean(x**2)) * rng.standard_normal(x.size),
            a + level * np.sqrt(np.mean(a**2)) * rng.standard_normal(a.size))


def test_regressors_are_the_force_law_of_sweep_model():
    rng = np.random.default_rng(0)
    x, v = rng.uniform(-3, 3, 200), rng.uniform(-2, 2, 200)
    k1, k2, lo, hi, c, f = 9.0, 2.0, -0.4, 0.7, 0.1, 0.3
    bias, m, acc = 0.2, 1.7, rng.uniform(-5, 5, 200)
    phi = regressors(x, global_columns(v, acc), lo, hi)
    model = spring_forces(x - lo, k1, k2, hi - lo) - c * v - f * np.sign(v) + bias - m * acc
    np.testing.assert_allclose(phi @ [k1, k2, c, f, bias, m], model, rtol=1e-13,
                               atol=1e-13)


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("given", [True, False], ids=["v given", "v estimated"])
def test_noise_free_data_give_the_parameters(name, given):
    p, gap, t, x, a, v = record(name)
    result = identify.fit(t, x, a, v if given else None, m=p.m, intervals="wald")
    tol = 1e-6 if given else 1e-3
    check(result, p, gap, a, dict.fromkeys(NAMES, tol))


@pytest.mark.parametrize("name", list(CASES))
def test_one_percent_noise(name):
    p, gap, t, x, a, _ = record(name)
    xn, an = noisy(x, a, seed=7)
    result = identify.fit(t, xn, an, None, m=p.m, intervals="wald")
    check(result, p, gap, a, {"k1": 0.02, "k2": 0.02, "l": 0.02, "x_gap": 0.02,
                              "x_upper": 0.02, "c": 0.05, "ffmax": 0.05, "f_bias": 0.05})


def test_model_selection_on_noisy_data():
    _, _, t, x, a, _ = record("B")
    b = identify.fit(t, *noisy(x, a, seed=3), m=1.0, intervals="wald")
    assert b.model_selection["ffmax"]["supported"] is False
    assert b.model_selection["c"]["supported"] is True
    assert any("dry friction is not supported" in n and "ffmax is not needed" in n
               for n in b.notes)
    _, _, t, x, a, _ = record("C")
    c = identify.fit(t, *noisy(x, a, seed=4), m=1.0, intervals="wald")
    assert c.model_selection["c"]["supported"] is False
    assert c.model_selection["ffmax"]["supported"] is True
    assert any("viscous damping is not supported" in n and "c is not needed" in n
               for n in c.notes)


@pytest.mark.slow
def test_bootstrap_intervals_cover_the_truth_with_the_estimate_inside():
    # pooled over the parameters determined and 40 noise draws of a 5 s record (the
    # constant force, absent, is held at 0 when model selection leaves it out)
    p, gap, t, x, a, _ = record("asym", t_end=5.0)
    true = truth(p, gap)
    hits = total = 0
    for seed in range(40):
        xn, an = noisy(x, a, seed=1000 + seed)
        result = identify.fit(t, xn, an, m=p.m, intervals="bootstrap", n_boot=40,
                              seed=seed)
        assert result.estimator == "output error" and "bootstrap" in result.intervals
        for name, value in true.items():
            if result[name].fixed:
                assert result[name].value == value == 0.0
                continue
            lo, hi = result[name].ci95
            assert lo < result[name].value < hi, name  # never at an end
            hits += lo <= value <= hi
            total += 1
    assert 0.90 <= hits / total <= 0.99, hits / total


def test_bootstrap_and_wald_intervals_of_the_output_error_agree():
    # both are right for the output error: their standard errors agree within the
    # bootstrap's own spread (40 refits: about 11 %)
    p, gap, t, x, a, _ = record("asym", t_end=5.0)
    xn, an = noisy(x, a, seed=11)
    boot = identify.fit(t, xn, an, m=p.m, intervals="bootstrap", n_boot=40)
    wald = identify.fit(t, xn, an, m=p.m)
    assert "bootstrap" in boot.intervals and "Wald" in wald.intervals
    for name in ("k1", "k2", "c", "x_gap", "x_upper"):
        assert boot[name].value == wald[name].value
        assert 0.7 < boot[name].stderr / wald[name].stderr < 1.4, name


def test_equation_error_wald_intervals_carry_a_warning():
    p, gap, t, x, a, _ = record("asym", t_end=5.0)
    xn, an = noisy(x, a, seed=11)
    ee = identify.fit(t, xn, an, m=p.m, output_error=False)
    assert ee.estimator == "equation error" and ee.equation_error is None
    assert any("understate" in n for n in ee.notes)
    oe = identify.fit(t, xn, an, m=p.m)
    assert oe.estimator == "output error"
    assert oe.equation_error["k1"].value == ee["k1"].value
    assert not any("understate" in n for n in oe.notes)


def test_a_spring_never_reached_is_reported_unidentifiable(tmp_path):
    # viscous gap: from x0 = -2 at rest the mass leaves spring 2 at 4 m/s and coasts
    # 4 m / 1.5 = 2.67 m < l = 3 m: it never reaches spring 1
    p = Params(l=3.0, c=1.5)
    ds = simulate(p, -2.0, t_end=30.0)
    assert ds.x.max() < p.l
    result = identify.fit(ds.t.values, ds.x.values, ds.a.values, ds.v.values, m=1.0,
                          intervals="wald")
    for name in ("k1", "l", "x_upper"):
        assert math.isnan(result.value(name))
    assert "spring 1 is not resolved" in result["k1"].reason
    # the edge lies beyond the farthest x, up to the noise (none here)
    assert result["x_upper"].lower_bound == pytest.approx(ds.x.max().item(), abs=1e-9)
    assert result["l"].lower_bound == pytest.approx(ds.x.max().item(), abs=1e-6)
    assert result.value("k2") == pytest.approx(4.0, rel=1e-6)
    assert result.value("x_gap") == pytest.approx(0.0, abs=1e-6)
    assert result.value("c") == pytest.approx(1.5, rel=1e-6)
    out = json.loads(result.to_json(tmp_path / "fit.json"))
    assert out["k1"]["value"] is None and out["l"]["ci95"] == [None, None]
    assert "spring 1 is not resolved" in out["k1"]["reason"]
    assert out["x_upper"]["upper_bound"] is None and out["x_upper"]["lower_bound"] < p.l
    with pytest.raises(ValueError, match="does not determine k1, x_upper"):
        result.simulation_params()
    params, x_gap = result.simulation_params(k1=4.0, x_upper=3.0)
    assert (params.k1, params.l, x_gap) == (4.0, pytest.approx(3.0, abs=1e-6),
                                            pytest.approx(0.0, abs=1e-6))


def test_fit_dataset_and_simulating_the_fit_back():
    p, gap, t, x, a, v = record("asym")
    ds = simulate(p, 3.3, t_end=30.0)
    result = identify.fit_dataset(ds, intervals="wald")  # m from the file's attributes
    assert result.m == 2.0 and result.value("k1") == pytest.approx(9.0, rel=1e-6)
    # the shifted data: simulating the fit from the first sample gives x back
    shifted = identify.fit(t, x, a, v, m=p.m, intervals="wald")
    params, x_gap = shifted.simulation_params()
    assert x_gap == pytest.approx(-0.4, abs=1e-6)
    back = simulate(params, x[0] - x_gap, v[0], t_end=30.0).x.values + x_gap
    np.testing.assert_allclose(back, x, atol=1e-5)


def test_output_error_follows_x_to_its_noise():
    p, gap, t, x, a, _ = record("asym", t_end=10.0)
    xn, an = noisy(x, a, seed=5)
    result = identify.fit(t, xn, an, m=p.m)
    oe = result.output_error
    noise = 0.01 * np.sqrt(np.mean(x**2))
    assert oe["rms_x"] == pytest.approx(noise, rel=0.05)  # the fit reaches the noise floor
    assert oe["noise_x"] == pytest.approx(noise, rel=0.05)
    assert oe["rms_x"] < oe["rms_x_equation_error_fit"]
    for name in ("k1", "k2", "l", "x_gap"):
        est = result[name]
        assert abs(est.value - truth(p, gap)[name]) < 4 * est.stderr, name
    assert result.follows_data is True and "NOT FITTED" not in result.table()


def test_a_model_that_cannot_follow_the_record_is_not_called_fitted():
    """A forced run given without its force: no parameter set of the free model makes
    the simulation follow x, and the result says so in its first line and in its JSON
    rather than reporting the equation error's estimates as a fit."""
    p = Params(m=1.0, k1=9.0, k2=4.0, l=1.0, c=0.1, ffmax=0.2, f0=6.0, omega=3.0)
    ds = simulate(p, 0.3, 0.0, t_end=10.0, dt=1e-3)
    xn, an = noisy(ds.x.values - 0.3, ds.a.values, seed=3)
    result = identify.fit(ds.t.values, xn, an, m=1.0)
    assert result.follows_data is False and result.estimator == "equation error"
    assert "times the noise" in result.why_not_following
    first = result.table().splitlines()[0]
    assert first.startswith("NOT FITTED: the simulated model follows x to ")
    assert json.loads(result.to_json())["follows_data"] is False


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("mutate,message", [
    (lambda t, x, a: (t[::-1], x, a), "time must be strictly increasing"),
    (lambda t, x, a: (np.r_[t[:5], t[4], t[6:]], x, a), "duplicated"),
    (lambda t, x, a: (t, np.r_[x[:3], np.nan, x[4:]], a), "x has 1 NaN or inf"),
    (lambda t, x, a: (t, x, np.r_[a[:3], np.inf, a[4:]]), "a has 1 NaN or inf"),
    (lambda t, x, a: (t[:10], x[:10], a[:10]), "fewer than"),
    (lambda t, x, a: (t, x[:-1], a), "mismatched lengths"),
    (lambda t, x, a: (t ** 1.5, x, a), "not uniformly sampled"),
])
def test_bad_arrays_are_refused(mutate, message):
    _, _, t, x, a, _ = record("C", t_end=2.0)
    with pytest.raises(ValueError, match=message):
        identify.fit(*mutate(t, x, a))


@pytest.mark.parametrize("m", [0.0, -1.0, math.nan])
def test_mass_must_be_positive(m):
    _, _, t, x, a, _ = record("C", t_end=2.0)
    with pytest.raises(ValueError, match="m must be"):
        identify.fit(t, x, a, m=m)


def run_cli(*args):
    return run_command("identify", *args)


@pytest.mark.slow
def test_cli_on_csv_writes_json_and_a_plot(tmp_path):
    import matplotlib.image as mpimg

    p, gap, t, x, a, _ = record("asym", t_end=10.0)
    xn, an = noisy(x, a, seed=2)
    csv = tmp_path / "data.csv"
    np.savetxt(csv, np.column_stack([t, xn, an]), delimiter=",", header="t,x,a",
               comments="")
    out, png = tmp_path / "fit.json", tmp_path / "fit.png"
    res = run_cli(str(csv), "-o", str(out), "--m", "2", "--plot", str(png), "--n-boot", "30")
    assert res.returncode == 0, res.stderr
    assert "95 % interval" in res.stdout and "k1" in res.stdout
    fit = json.loads(out.read_text())
    assert set(NAMES) <= set(fit)
    for name in NAMES:
        assert set(fit[name]) >= {"value", "stderr", "ci95"}
    assert fit["k1"]["value"] == pytest.approx(9.0, rel=0.02)
    assert "rms_a" in fit and isinstance(fit["notes"], list)
    img = mpimg.imread(png)
    assert img.shape[0] > 300 and img[..., :3].std() > 0.05


@pytest.mark.slow
def test_cli_on_a_simulation_file_with_renamed_columns(tmp_path):
    sim = tmp_path / "run.nc"
    from sweep.cli import main as sweep_main

    assert sweep_main(["simulate", "--c", "0.3", "--m", "2", "-o", str(sim)]) == 0
    out = tmp_path / "fit.json"
    res = run_cli(str(sim), "-o", str(out), "--intervals", "wald")
    assert res.returncode == 0, res.stderr
    fit = json.loads(out.read_text())
    assert fit["m"] == 2.0 and fit["c"]["value"] == pytest.approx(0.3, rel=1e-6)
    csv = tmp_path / "renamed.csv"
    with open_file(sim) as ds:
        np.savetxt(csv, np.column_stack([ds.t, ds.x, ds.a]), delimiter=",",
                   header="time_s,disp,acc", comments="")
    res = run_cli(str(csv), "-o", str(out), "--time-col", "time_s", "--x-col", "disp",
                  "--a-col", "acc", "--m", "2", "--intervals", "wald")
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("content,args,message", [
    ("t,x\n0,1\n1,2\n", [], "has no column 'a'"),
    ("t,x,a\n0,1,2\n0,1,2\n" + "".join(f"{i},1,2\n" for i in range(1, 30)), [],
     "time must be strictly increasing"),
    ("t,x,a\n0,1,nan\n" + "".join(f"{i},1,2\n" for i in range(1, 30)), [], "NaN or inf"),
    ("t,x,a\n0,1,zz\n", [], "not a number"),
    ("t,x,a\n" + "".join(f"{i},{i},2\n" for i in range(5)), [], "fewer than"),
    ("t,x,a\n" + "".join(f"{i},{i},2\n" for i in range(40)), ["--m", "0"], "m must be"),
])
@pytest.mark.slow
def test_cli_bad_input_one_line_exit_2(tmp_path, content, args, message):
    data = tmp_path / "bad.csv"
    data.write_text(content)
    out = tmp_path / "fit.json"
    res = run_cli(str(data), "-o", str(out), *args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], res.stderr
    assert not out.exists()


def test_cli_missing_netcdf_variable(tmp_path):
    path = tmp_path / "other.nc"
    xr.Dataset({"x": ("time", np.zeros(20)), "time": ("time", np.arange(20.0))}).to_netcdf(path)
    res = run_cli(str(path), "-o", str(tmp_path / "f.json"))
    assert res.returncode == 2 and "has no variable 'a'" in res.stderr



def test_a_filtered_stick_recorded_without_noise_is_at_rest():
    # the filter's rounding on a long noise-free stick (about 1e-13 m/s) is not motion,
    # even when the stick is most of the record (the noise of x estimates as 0 then)
    from identify.derivative import estimate_velocity

    for p, x0 in ((Params(ffmax=0.9), 3.0),
                  (Params(m=1.5, k1=4.0, k2=3.0, l=3.0, c=0.08, ffmax=0.25), -0.8)):
        ds = simulate(p, x0, 0.0, t_end=30.0, dt=1e-3)
        assert ds.status.item() == "stuck"
        est = estimate_velocity(ds.x.values, 1e-3)
        t, margin = ds.t.values, est.window * 1e-3
        inside = (t > float(ds.rest_time) + margin) & (t < t[-1] - margin)
        assert inside.sum() > 20_000
        assert np.all(np.abs(est.v[inside]) <= 3.0 * est.noise_v)


# ----------------------------------------------------------------- short events, times
def test_a_short_stay_in_a_spring_does_not_pull_its_stiffness():
    # one swing into spring 1 (about 0.6 s, 590 samples, as long as the velocity filter's
    # window) then the decay in the gap: the equation error, whose regressors x and the
    # filtered v are noisy and smoothed, puts k1 near 11.3 (truth 12) with intervals that
    # exclude 12; the output error has no noisy regressor
    p, gap = Params(m=1.5, k1=12.0, k2=3.0, l=3.0, c=0.08, ffmax=0.25), -0.25
    ds = simulate(p, 3.3, 0.0, t_end=15.0, dt=1e-3)
    t, x, a = ds.t.values, ds.x.values + gap, ds.a.values
    assert 300 < np.sum(x > gap + p.l) < 1000
    leaned, errors = 0, []
    for seed in range(6):
        xn, an = noisy(x, a, seed=300 + seed)
        result = identify.fit(t, xn, an, m=p.m)
        k1 = result["k1"]
        assert k1.ci95[0] <= 12.0 <= k1.ci95[1] or abs(k1.value - 12.0) < 3 * k1.stderr
        errors.append((k1.value - 12.0) / k1.stderr)
        ee = result.equation_error["k1"]
        leaned += not ee.ci95[0] <= 12.0 <= ee.ci95[1]
        assert not result["k2"].identifiable  # spring 2 is never reached
    assert leaned >= 4  # the equation error alone would be wrong here
    assert abs(np.mean(errors)) < 1.5


@pytest.mark.parametrize("rounding", ["float32", "microseconds", "datetime64"])
def test_rounded_timestamps_are_accepted_with_a_fitted_step(rounding):
    p, gap, t, x, a, _ = record("asym", t_end=25.0)
    times = {"float32": lambda: t.astype(np.float32),
             "microseconds": lambda: np.round(t * (1 + 3e-7) + 0.1234567, 6),
             "datetime64": lambda: ((np.datetime64("2026-03-01T08:00:00", "ns")
                                     + (t * 1e9).round().astype("timedelta64[ns]"))
                                    .astype("int64")) / 1e9}[rounding]()
    assert np.ptp(np.diff(times)) > 1e-9  # not uniform as written
    sig = check_signals(times, x, a)
    assert sig.dt == pytest.approx(1e-3, rel=1e-6)
    assert any("rounded timestamps" in n for n in sig.notes)
    assert np.max(np.abs(np.diff(sig.t) - sig.dt)) < 1e-12 * max(1.0, abs(sig.t[-1]))
    xn, an = noisy(x, a, seed=3)
    result = identify.fit(times, xn, an, m=p.m)
    exact = identify.fit(t, xn, an, m=p.m)
    assert any("rounded timestamps" in n for n in result.notes)
    for name in ("k1", "k2", "c", "ffmax", "x_gap", "x_upper"):
        assert result.value(name) == pytest.approx(exact.value(name), rel=1e-6, abs=1e-9)


def test_a_gap_in_time_and_jitter_are_refused_where_they_are():
    t = np.arange(2000) * 1e-3
    x, a = np.sin(t), -np.sin(t)
    gap = np.r_[t[:700], t[705:]]
    with pytest.raises(ValueError, match=r"gap of 0.006 s \(6 steps of 0.001 s\) after "
                                         r"sample 699 \(t = 0.699 s\)"):
        check_signals(gap, x[:gap.size], a[:gap.size])
    jitter = t + np.where(np.arange(t.size) == 1234, 4e-5, 0.0)
    with pytest.raises(ValueError, match=r"sample 1234 .* lies 0.04 steps off the uniform"):
        check_signals(jitter, x, a)


def test_diagnostics_draw_every_record(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from identify.plot import fit_diagnostics

    p = Params(m=1.0, k1=9.0, k2=4.0, l=4.0, c=0.1, ffmax=0.2)
    records = []
    for i, drive in enumerate((lambda s: 4 * np.cos(2.5 * s) - 4,
                               lambda s: 4 * np.cos(3.5 * s) + 2)):
        grid = np.arange(8001) * 1e-3
        ds = simulate(p, 0.3, 0.0, t_end=8.0, dt=1e-3, force=(grid, drive(grid)))
        xn, an = noisy(ds.x.values, ds.a.values, seed=i)
        records.append({"t": ds.t.values, "x": xn, "a": an, "f": ds.f.values,
                        "name": f"run {i + 1}"})
    result = identify.fit_records([{k: r[k] for k in "txaf"} for r in records], m=1.0)
    fig = fit_diagnostics(result, records=records)
    assert len(fig.axes) == 3
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "run 1" in legend and "run 2" in legend
    assert [ax.get_title().split(":")[0] for ax in fig.axes[1:]] == ["run 1", "run 2"]
    # each record's samples are drawn against its own x: both springs appear
    xs = np.concatenate([line.get_xdata() for line in fig.axes[0].lines[:2]])
    assert xs.min() < -1.0 and xs.max() > 4.5
    fig.savefig(tmp_path / "two.png")
    with pytest.raises(ValueError, match="2 record"):
        fit_diagnostics(result, records=records[:1])


def test_diagnostics_tell_the_unresolved_edges_apart(tmp_path):
    """A record that touches neither spring: both edges' bands drawn, each a colour of
    its own in the legend, and the residual in the units the other labels write."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.colors import to_rgba

    from identify.plot import fit_diagnostics

    p = Params(m=1.0, k1=9.0, k2=4.0, l=12.0, c=0.3, ffmax=0.05, f0=1.0, omega=1.5)
    ds = simulate(p, 6.0, 0.0, t_end=20.0, dt=1e-3)
    xn, an = noisy(ds.x.values, ds.a.values, seed=3)
    result = identify.fit(ds.t.values, xn, an, m=1.0,
                          f=1.0 * np.cos(1.5 * ds.t.values))
    assert not result["x_gap"].identifiable and not result["x_upper"].identifiable
    fig = fit_diagnostics(result, records=[{"t": ds.t.values, "x": xn, "a": an,
                                            "f": np.cos(1.5 * ds.t.values)}])
    legend = fig.axes[0].get_legend()
    bands = {t.get_text(): to_rgba(h.get_facecolor()) for t, h in
             zip(legend.get_texts(), legend.legend_handles) if "beyond here" in t.get_text()}
    assert len(bands) == 2 and len(set(bands.values())) == 2, bands
    assert fig.axes[1].get_ylabel() == "residual a\n[m/s²]"
    fig.savefig(tmp_path / "bands.png")
