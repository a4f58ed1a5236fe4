"""Identification on the experiments people run (``docs/design.md``, "Identification"):
forced tests with a measured force, records that never reach a spring, several records
of one rig, a constant force, a fitted mass.

Data come from the simulator with known parameters (harmonic forcing, or a sampled
force), from an independent scipy solution restarted at every event
(``tests/baselines.scipy_driven``) for the broadband force, and from synthetic force
samples for the reach rule.  Records are 30 s at dt = 1e-3 s unless stated; noise is
1 % of each signal's RMS on x, a and f, with fixed seeds.
"""

import json
import math

import numpy as np
import pytest

import identify
from baselines import scipy_driven
from identify.equation_error import edge_allowance
from identify.select import REACH_SNR
from sweep import Params, simulate
from helpers import run_command

#: The rig of the forced tests: gap [-0.3, 0.7] m, the stiffer spring's linear
#: resonance sqrt(k1 / m) = 3 rad/s.
RIG = Params(m=1.0, k1=9.0, k2=4.0, l=1.0, c=0.1, ffmax=0.2)
GAP = -0.3
#: name: (f0 [N], omega [rad/s]); f0 grows with omega so that both springs are reached.
HARMONIC = {"below resonance": (2.5, 1.5), "near resonance": (6.0, 3.0),
            "above resonance": (15.0, 4.8)}
SEEDS = range(5)
NAMES = ("k1", "k2", "c", "ffmax", "x_gap", "x_upper", "l", "f_bias")
TOL_NOISY = {"k1": 0.02, "k2": 0.02, "c": 0.05, "ffmax": 0.05, "f_bias": 0.05}


def truth(p, gap, f_bias=0.0):
    return {"k1": p.k1, "k2": p.k2, "l": p.l, "c": p.c, "ffmax": p.ffmax, "x_gap": gap,
            "x_upper": gap + p.l, "f_bias": f_bias}


def rms(s):
    return float(np.sqrt(np.mean(s**2)))


def noisy(signal, seed, level=0.01):
    rng = np.random.default_rng(seed)
    return signal + level * rms(signal) * rng.standard_normal(signal.size)


def harmonic_record(p, gap, f0, omega, t_end=30.0, x0=0.0):
    """(t, x, v, a, f) of a run under f0 cos(omega t), x in the data's frame."""
    ds = simulate(Params(**(p.as_dict() | {"f0": f0, "omega": omega})), x0 - gap, 0.0,
                  t_end=t_end, dt=1e-3)
    t = ds.t.values
    return t, ds.x.values + gap, ds.v.values, ds.a.values, f0 * np.cos(omega * t)


def sampled_record(p, gap, force, t_end=30.0, x0=0.0, measured=None):
    """(t, x, v, a, f) of a run under the force samples force(t) at the output times;
    ``measured`` (default force) is what the record's force sensor shows."""
    t = np.arange(0.0, t_end + 5e-4, 1e-3)
    ds = simulate(p, x0 - gap, 0.0, t_end=t_end, dt=1e-3, force=(t, force(t)))
    return (ds.t.values, ds.x.values + gap, ds.v.values, ds.a.values,
            (measured or force)(ds.t.values))


def check(result, true, scale, tol, determined=NAMES):
    """Every parameter in ``determined`` within its tolerance: relative to the truth, or
    for the edges and l to tol of l, and for a true 0 to tol of its natural scale."""
    for name in determined:
        est = result[name]
        assert est.identifiable, (name, est.reason)
        value, ref = est.value, true[name]
        t = tol.get(name, tol.get("default")) if isinstance(tol, dict) else tol
        if name in ("x_gap", "x_upper", "l"):
            assert abs(value - ref) <= t * true["l"], (name, value, ref)
        elif ref == 0.0:
            assert abs(value) <= t * scale[name], (name, value)
        else:
            assert value == pytest.approx(ref, rel=t), (name, value, ref)


def scales(p, a):
    return {"c": 2 * math.sqrt(max(p.k1, p.k2) * p.m), "ffmax": p.m * np.max(np.abs(a)),
            "f_bias": p.m * np.max(np.abs(a))}


def noisy_fit(record, draw, p, force_noise=True, **kwargs):
    """The fit of one noise draw of a record (v estimated); the force measured with
    noise too, unless it is a drive known exactly (``force_noise=False``)."""
    t, x, v, a, f = record
    if f is not None and force_noise:
        f = noisy(f, draw + 200)
    return identify.fit(t, noisy(x, draw), noisy(a, draw + 100), None, m=p.m, f=f,
                        **kwargs)


# ----------------------------------------------------------------- forced tests
@pytest.fixture(scope="module")
def harmonic_records():
    return {name: harmonic_record(RIG, GAP, f0, omega) for name, (f0, omega) in
            HARMONIC.items()}


@pytest.mark.parametrize("name", list(HARMONIC))
@pytest.mark.parametrize("given", [True, False], ids=["v given", "v estimated"])
def test_forced_records_give_the_parameters(harmonic_records, name, given):
    t, x, v, a, f = harmonic_records[name]
    result = identify.fit(t, x, a, v if given else None, m=RIG.m, f=f, intervals="wald")
    tol = 1e-6 if given else 1e-3
    check(result, truth(RIG, GAP), scales(RIG, a), tol)
    assert result["f_bias"].fixed  # no constant force: model selection leaves it out


@pytest.mark.parametrize("name", list(HARMONIC))
@pytest.mark.slow
def test_forced_records_with_one_percent_noise(harmonic_records, name):
    record = harmonic_records[name]
    for seed in SEEDS:
        result = noisy_fit(record, seed, RIG, force_noise=False)
        check(result, truth(RIG, GAP), scales(RIG, record[3]),
              TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02},
              determined=[n for n in NAMES if n != "f_bias" or not result[n].fixed])


def multisine(t, seed=5, band=(0.8, 5.0), n=16, level=6.0):
    """A multisine with random phases over a band [rad/s] covering the rig's
    resonances (the broadband test force), RMS ``level`` [N]."""
    rng = np.random.default_rng(seed)
    omegas = np.linspace(*band, n)
    phases = rng.uniform(0, 2 * np.pi, n)
    t = np.atleast_1d(t)
    f = np.cos(np.outer(t, omegas) + phases).sum(axis=1)
    return level * f * math.sqrt(2.0 / n)


@pytest.fixture(scope="module")
def broadband():
    """The same broadband test made by sweep (the force as samples) and by scipy."""
    by_sweep = sampled_record(RIG, GAP, multisine)
    t = by_sweep[0]

    def force(tt):  # a number for a number, an array for an array
        out = multisine(tt)
        return out if np.ndim(tt) else float(out[0])

    events, _, states = scipy_driven(RIG.m, RIG.k1, RIG.k2, RIG.l, RIG.c, RIG.ffmax, force,
                                     -GAP, 0.0, t[-1], 0.02, t_eval=t, rtol=1e-12,
                                     atol=1e-13)
    x, v, a = states
    by_scipy = (t, x + GAP, v, a, multisine(t))
    return {"sweep": by_sweep, "scipy": by_scipy}


@pytest.mark.parametrize("source", ["sweep", "scipy"])
@pytest.mark.slow
def test_a_broadband_force_gives_the_parameters(broadband, source):
    t, x, v, a, f = broadband[source]
    assert x.min() < GAP - 0.2 and x.max() > GAP + RIG.l + 0.2  # both springs, well in
    for given, tol in ((True, 1e-6), (False, 1e-3)):
        result = identify.fit(t, x, a, v if given else None, m=RIG.m, f=f,
                              intervals="wald")
        check(result, truth(RIG, GAP), scales(RIG, a), tol)
    for seed in SEEDS:
        result = noisy_fit(broadband[source], seed, RIG, intervals="wald")
        check(result, truth(RIG, GAP), scales(RIG, a),
              TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02},
              determined=[n for n in NAMES if n != "f_bias" or not result[n].fixed])


@pytest.mark.slow
def test_the_mass_is_estimated_from_a_forced_record(harmonic_records):
    record = harmonic_records["near resonance"]
    for seed in SEEDS:
        result = noisy_fit(record, seed, RIG, fit_m=True, intervals="wald")
        assert result["m"].value == pytest.approx(RIG.m, rel=0.01)
        assert result.m == result["m"].value and "estimated" in result.m_source
        lo, hi = result["m"].ci95
        assert lo < result["m"].value < hi
    assert "m_estimate" in result.to_dict()


def test_a_wrong_mass_is_noted_and_the_right_one_is_not(harmonic_records):
    t, x, v, a, f = harmonic_records["near resonance"]
    right = identify.fit(t, x, a, v, m=RIG.m, f=f, intervals="wald")
    assert not any("disagrees" in note for note in right.notes)
    wrong = identify.fit(t, x, a, v, m=1.2, f=f, intervals="wald")
    assert any("m = 1.2 kg disagrees with the data" in note for note in wrong.notes)
    with pytest.raises(ValueError, match="fit_m needs a measured force"):
        identify.fit(t, x, a, v, m=1.0, fit_m=True)


# ------------------------------------------------------------ springs not reached
#: A wide gap [-0.3, 3.7] m and two tests on it: pushed down, under 4 cos(2.5 t) - 4 from
#: x = 0, the mass enters spring 2 by 3.4 m and stays 0.45 m short of spring 1; pushed
#: up, under 4 cos(3.5 t) + 2 from x = 2, it enters spring 1 by 1.4 m and stays 1.5 m
#: clear of spring 2.
WIDE = Params(m=1.0, k1=9.0, k2=4.0, l=4.0, c=0.1, ffmax=0.2)


def pushed_down(t):
    return 4.0 * np.cos(2.5 * t) - 4.0


def pushed_up(t):
    return 4.0 * np.cos(3.5 * t) + 2.0


def unreached_records(t_end=30.0):
    return {
        "spring 1": (WIDE, GAP, sampled_record(WIDE, GAP, pushed_down, t_end)),
        "spring 2": (WIDE, GAP, sampled_record(WIDE, GAP, pushed_up, t_end, x0=2.0)),
        "neither": (RIG, GAP, harmonic_record(RIG, GAP, 2.5, 4.8, t_end)),
    }


@pytest.fixture(scope="module")
def unreached():
    return unreached_records()


UNDETERMINED = {"spring 1": ("k1", "x_upper", "l"), "spring 2": ("k2", "x_gap", "l"),
                "neither": ("k1", "k2", "x_gap", "x_upper", "l")}


def check_verdict(result, case, p, gap):
    true = truth(p, gap)
    for name in UNDETERMINED[case]:
        est = result[name]
        assert not est.identifiable and est.reason, name
        assert math.isnan(est.stderr) and all(math.isnan(c) for c in est.ci95)
        lo = est.lower_bound if math.isfinite(est.lower_bound) else -math.inf
        hi = est.upper_bound if math.isfinite(est.upper_bound) else math.inf
        assert lo <= true[name] <= hi, (name, lo, hi, true[name])
    if "x_upper" in UNDETERMINED[case]:
        assert math.isfinite(result["x_upper"].lower_bound)
        assert math.isnan(result["x_upper"].upper_bound)
    if "x_gap" in UNDETERMINED[case]:
        assert math.isfinite(result["x_gap"].upper_bound)
        assert math.isnan(result["x_gap"].lower_bound)
    out = result.to_dict()
    for name in UNDETERMINED[case]:
        entry = out[name]
        assert entry["value"] is None and entry["stderr"] is None
        assert entry["ci95"] == [None, None] and entry["reason"]
        assert {"lower_bound", "upper_bound"} <= set(entry)
    return [n for n in NAMES if n not in UNDETERMINED[case] and
            not (n == "f_bias" and result[n].fixed)]


@pytest.mark.parametrize("case", list(UNDETERMINED))
@pytest.mark.parametrize("given", [True, False], ids=["v given", "v estimated"])
def test_a_spring_not_reached_is_undetermined_and_bounded(unreached, case, given):
    p, gap, (t, x, v, a, f) = unreached[case]
    result = identify.fit(t, x, a, v if given else None, m=p.m, f=f, intervals="wald")
    determined = check_verdict(result, case, p, gap)
    check(result, truth(p, gap), scales(p, a), 1e-6 if given else 1e-3, determined)
    with pytest.raises(ValueError, match="does not determine"):
        result.simulation_params()


@pytest.mark.parametrize("case", list(UNDETERMINED))
@pytest.mark.slow
def test_a_spring_not_reached_with_noise(unreached, case):
    p, gap, record = unreached[case]
    for seed in SEEDS:
        result = noisy_fit(record, seed, p, force_noise=case != "neither")
        determined = check_verdict(result, case, p, gap)
        check(result, truth(p, gap), scales(p, record[3]),
              TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02}, determined)


def test_the_free_record_that_never_reaches_spring_1():
    # at rest at -1.05 m: the mass crosses the gap once and sticks, x within [-1.05, 2.11]
    # (six seconds of motion, then 24 s at rest)
    p, gap = Params(m=1.5, k1=4.0, k2=3.0, l=3.0, c=0.08, ffmax=0.25), -0.25
    ds = simulate(p, -1.05 - gap, 0.0, t_end=30.0, dt=1e-3)
    t, x, v, a = ds.t.values, ds.x.values + gap, ds.v.values, ds.a.values
    for vv, tol in ((v, 1e-6), (None, 1e-3)):
        result = identify.fit(t, x, a, vv, m=p.m, intervals="wald")
        determined = check_verdict(result, "spring 1", p, gap)
        check(result, truth(p, gap), scales(p, a), tol,
              [n for n in determined if n != "f_bias"])
        assert result["x_upper"].lower_bound == pytest.approx(x.max(), abs=1e-6)
        assert all(result[n].value >= 0 for n in ("k2", "c", "ffmax"))
    for seed in SEEDS:
        rng = np.random.default_rng(seed)
        xn = x + 0.01 * rms(x) * rng.standard_normal(x.size)
        an = a + 0.01 * rms(a) * rng.standard_normal(a.size)
        result = identify.fit(t, xn, an, m=p.m, intervals="wald")
        determined = check_verdict(result, "spring 1", p, gap)
        check(result, truth(p, gap), scales(p, a),
              TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02},
              [n for n in determined if n != "f_bias"])


@pytest.mark.slow
def test_edge_bounds_hold_at_a_flat_turning_point():
    # the truth right at the farthest x: spring 1 begins where this record turns, so
    # hundreds of samples lie within a noise sd of the edge; 300 noise draws
    p = Params(m=1.0, k1=4.0, k2=4.0, l=3.0, c=0.0, ffmax=0.2)
    ds = simulate(p, -0.6, 0.0, t_end=6.0, dt=1e-3)
    t, x, v, a = ds.t.values, ds.x.values, ds.v.values, ds.a.values
    edge = float(x.max())
    assert edge < p.l  # the record itself never leaves the gap upward
    sigma = 0.01 * rms(x)
    rng = np.random.default_rng(0)
    misses = naive = 0
    for _ in range(300):
        xn = x + sigma * rng.standard_normal(x.size)
        an = a + 0.01 * rms(a) * rng.standard_normal(x.size)
        # the bound is the first stage's verdict, which the output error keeps
        bound = identify.fit(t, xn, an, v, m=p.m, output_error=False)["x_upper"]
        misses += bound.lower_bound > edge
        naive += xn.max() - 3 * sigma > edge
    assert misses / 300 <= 0.01
    # three sds, the naive allowance, would miss far more often here
    assert naive / 300 > 0.05
    assert edge_allowance(x.size) > 3


def test_the_reach_rule_on_both_sides_of_its_threshold():
    # force samples along a path that enters spring 1 by a chosen depth d: the spring's
    # force over the samples in it, k1 sqrt(sum (x - hi)^2), at 2.5 and 0.4 times
    # REACH_SNR times the noise
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 20.0, 1e-3)
    m, k1, k2, lo, hi, c, ffmax, sigma = 1.0, 5.0, 3.0, -1.0, 1.0, 0.1, 0.3, 0.02

    def make(depth):
        amp = (hi - lo) / 2 + 0.5
        centre = hi + depth - amp
        x = centre + amp * np.sin(0.7 * t)
        v = 0.7 * amp * np.cos(0.7 * t)
        fs = np.where(x > hi, -k1 * (x - hi), np.where(x < lo, -k2 * (x - lo), 0.0))
        a = (fs - c * v - ffmax * np.sign(v)) / m + sigma * rng.standard_normal(t.size)
        inside = x[x > hi] - hi
        return t, x, v, a, k1 * math.sqrt(float(inside @ inside)) / (sigma * m)

    verdicts = {}
    for target in (2.5, 0.4):
        # the depth whose spring force is target * REACH_SNR noise sds (bisection)
        low, high = 1e-5, 0.5
        for _ in range(60):
            mid = math.sqrt(low * high)
            if make(mid)[4] < target * REACH_SNR:
                low = mid
            else:
                high = mid
        t_, x, v, a, snr = make(high)
        assert snr == pytest.approx(target * REACH_SNR, rel=0.05)
        result = identify.fit(t_, x, a, v, m=m, intervals="wald")
        verdicts[target] = result["k1"].identifiable
        assert result["k2"].value == pytest.approx(k2, rel=0.02)
    assert verdicts == {2.5: True, 0.4: False}


# ----------------------------------------------------------------- several records
@pytest.mark.slow
def test_two_records_each_reaching_one_spring_determine_the_model(unreached):
    p, gap = WIDE, GAP
    first, second = unreached["spring 1"][2], unreached["spring 2"][2]
    assert first[1].max() < gap + p.l and second[1].min() > gap
    for rec in (first, second):
        alone = identify.fit(rec[0], rec[1], rec[3], rec[2], m=p.m, f=rec[4],
                             intervals="wald")
        assert not (alone["k1"].identifiable and alone["k2"].identifiable)
    records = [dict(t=r[0], x=r[1], a=r[3], v=r[2], f=r[4]) for r in (first, second)]
    joint = identify.fit_records(records, p.m, intervals="wald")
    check(joint, truth(p, gap), scales(p, first[3]), 1e-6,
          [n for n in NAMES if n != "f_bias"])
    assert joint.samples["records"] == 2
    noisy_records = [dict(t=r[0], x=noisy(r[1], s), a=noisy(r[3], s + 100),
                          f=noisy(r[4], s + 200)) for s, r in enumerate((first, second))]
    joint = identify.fit_records(noisy_records, p.m, intervals="wald")
    check(joint, truth(p, gap), scales(p, first[3]),
          TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02},
          [n for n in NAMES if n != "f_bias" or not joint[n].fixed])


def test_records_that_state_another_mass_are_refused():
    t = np.arange(0.0, 1.0, 1e-3)
    rec = identify.data.check_signals(t, np.sin(t), -np.sin(t), m=2.0, name="b.nc")
    with pytest.raises(ValueError, match="b.nc states m = 2 kg"):
        identify.fit_records([rec], 1.0)


# ----------------------------------------------------------------- a constant force
@pytest.mark.parametrize("fraction,kept", [(0.002, None), (0.03, True)])
@pytest.mark.slow
def test_a_constant_force_is_kept_where_the_data_support_it(fraction, kept):
    f0, omega = HARMONIC["below resonance"]
    base = harmonic_record(RIG, GAP, f0, omega)
    bias = fraction * rms(RIG.m * base[3])

    def drive(t):
        return f0 * np.cos(omega * t) + bias

    record = sampled_record(RIG, GAP, drive, measured=lambda t: f0 * np.cos(omega * t))
    true = truth(RIG, GAP, f_bias=bias)
    scale = scales(RIG, record[3])
    for seed in SEEDS:
        result = noisy_fit(record, seed, RIG, intervals="wald")
        est = result["f_bias"]
        if kept:
            assert result.model_selection["f_bias"]["supported"] and not est.fixed
            assert est.value == pytest.approx(bias, rel=0.05)
        else:
            value = est.value if est.identifiable else 0.0
            assert abs(value - bias) <= 0.05 * scale["f_bias"]
        check(result, true, scale, TOL_NOISY | {"x_gap": 0.02, "x_upper": 0.02, "l": 0.02},
              ("k1", "k2", "c", "ffmax", "x_gap", "x_upper", "l"))


def test_a_constant_force_the_record_cannot_separate_is_not_reported():
    # no gap (l = 0): in a spring a constant force is the same as a shifted edge
    p = Params(m=1.0, k1=9.0, k2=4.0, l=0.0, c=0.1, ffmax=0.2)
    t, x, v, a, f = harmonic_record(p, 0.0, 2.5, 1.5)
    result = identify.fit(t, x, a, v, m=p.m, f=f, intervals="wald")
    est = result["f_bias"]
    assert not est.identifiable and "not separable from the gap's edges" in est.reason
    assert result.value("k1") == pytest.approx(9.0, rel=1e-6)


# ----------------------------------------------------------------- honest intervals
def _coverage(record, p, gap, n_draws):
    """Per parameter determined: how often its default 95 % interval held the truth,
    of how many draws."""
    hits, totals = {}, {}
    for draw in range(n_draws):
        result = noisy_fit(record, 5000 + draw, p)
        for name, value in truth(p, gap).items():
            est = result[name]
            if not est.identifiable or est.fixed:
                continue
            lo, hi = est.ci95
            assert hi > lo and lo <= est.value <= hi, (name, est)
            hits[name] = hits.get(name, 0) + (lo <= value <= hi)
            totals[name] = totals.get(name, 0) + 1
    return hits, totals


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["forced", "one spring"])
def test_intervals_are_honest_with_a_noisy_force(scene):
    # 100 noise draws of a 5 s record, v estimated, the force measured with 1 % noise
    # (its share of the errors drawn by the output error)
    if scene == "forced":
        p, gap = RIG, GAP
        record = harmonic_record(p, gap, *HARMONIC["near resonance"], t_end=5.0)
    else:
        p, gap = WIDE, GAP
        record = unreached_records(t_end=5.0)["spring 1"][2]
    hits, totals = _coverage(record, p, gap, 100)
    print(scene, {name: f"{hits[name]}/{totals[name]}" for name in totals})
    pooled = sum(hits.values()) / sum(totals.values())
    assert 0.90 <= pooled <= 0.99, (pooled, hits, totals)
    # the parameters the scene determines (an absent constant force is kept, wrongly,
    # in a few draws only: model selection's false alarms)
    assert totals.get("f_bias", 0) <= 5
    for name in totals:
        if name != "f_bias":
            assert totals[name] == 100 and hits[name] / totals[name] >= 0.85, name


# ----------------------------------------------------------------- the command line
def run_cli(*args):
    return run_command("identify", *args)


@pytest.mark.slow
def test_cli_on_a_forced_simulation_file(tmp_path):
    from sweep.cli import main as sweep_main

    sim = tmp_path / "forced.nc"
    assert sweep_main(["simulate", "--f0", "1", "--omega", "1.7", "--c", "0.1", "--ffmax",
                       "0.3", "--x0", "0", "--t-end", "60", "-o", str(sim)]) == 0
    out = tmp_path / "fit.json"
    res = run_cli(str(sim), "-o", str(out), "--intervals", "wald")
    assert res.returncode == 0, res.stderr
    fit = json.loads(out.read_text())
    assert any("was forced" in n and "f0 cos(omega t)" in n for n in fit["notes"])
    for name, value in (("k1", 4.0), ("k2", 4.0), ("l", 1.0), ("c", 0.1), ("ffmax", 0.3)):
        assert fit[name]["value"] == pytest.approx(value, rel=1e-6), name
    assert fit["r2"] > 0.999999
    res = run_cli(str(sim), "-o", str(out), "--intervals", "wald", "--fit-m")
    assert res.returncode == 0, res.stderr
    assert json.loads(out.read_text())["m_estimate"]["value"] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.slow
def test_cli_on_csv_with_a_force_column_and_several_files(tmp_path, harmonic_records):
    t, x, v, a, f = harmonic_records["below resonance"]
    paths = []
    for i, (lo, hi) in enumerate(((0, 15000), (15000, 30001))):
        path = tmp_path / f"part{i}.csv"
        np.savetxt(path, np.column_stack([t[lo:hi], x[lo:hi], a[lo:hi], f[lo:hi]]),
                   delimiter=",", header="t,x,a,force", comments="")
        paths.append(str(path))
    out = tmp_path / "fit.json"
    res = run_cli(*paths, "--m", "1", "--f-col", "force", "-o", str(out), "--intervals",
                  "wald")
    assert res.returncode == 0, res.stderr
    fit = json.loads(out.read_text())
    assert fit["samples"]["records"] == 2
    assert fit["k1"]["value"] == pytest.approx(9.0, rel=1e-3)
    assert fit["x_upper"]["value"] == pytest.approx(GAP + 1.0, abs=1e-3)
    plot = tmp_path / "fit.png"
    res = run_cli(paths[0], "--m", "1", "--f-col", "force", "-o", str(out), "--intervals",
                  "wald", "--plot", str(plot))
    assert res.returncode == 0 and plot.stat().st_size > 10_000


@pytest.mark.slow
def test_cli_refuses_a_bad_force_and_disagreeing_masses(tmp_path, harmonic_records):
    t, x, v, a, f = harmonic_records["below resonance"]
    bad = tmp_path / "bad.csv"
    f_bad = f[:2000].copy()
    f_bad[7] = np.nan
    np.savetxt(bad, np.column_stack([t[:2000], x[:2000], a[:2000], f_bad]), delimiter=",",
               header="t,x,a,f", comments="")
    out = tmp_path / "fit.json"
    res = run_cli(str(bad), "--m", "1", "-o", str(out))
    assert res.returncode == 2 and "f has 1 NaN or inf" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not out.exists()
    res = run_cli(str(bad), "--m", "1", "--f-col", "drive", "-o", str(out))
    assert res.returncode == 2 and "has no column 'drive'" in res.stderr
    from sweep.cli import main as sweep_main

    sims = [tmp_path / "m1.nc", tmp_path / "m2.nc"]
    for path, m in zip(sims, ("1", "2")):
        assert sweep_main(["simulate", "--m", m, "--t-end", "5", "-o", str(path)]) == 0
    res = run_cli(*map(str, sims), "-o", str(out))
    assert res.returncode == 2 and "m2.nc states m = 2 kg" in res.stderr
    res = run_cli(str(sims[1]), "--m", "1", "-o", str(out))
    assert res.returncode == 2 and "one rig has one mass" in res.stderr
    with pytest.raises(ValueError, match="mismatched lengths"):
        identify.fit(t, x, a, f=f[:-1])


def test_output_error_simulates_the_measured_force(broadband):
    # the simulation runs under the record's force as samples, linear between them
    t, x, v, a, f = (s[:10001] for s in broadband["sweep"])
    xn = noisy(x, 1)
    result = identify.fit(t, xn, noisy(a, 2), m=RIG.m, f=noisy(f, 3))
    assert result.estimator == "output error"
    assert result.output_error["rms_x"] == pytest.approx(0.01 * rms(x), rel=0.05)
    for name in ("k1", "k2", "x_gap", "x_upper"):
        est = result[name]
        assert abs(est.value - truth(RIG, GAP)[name]) < 4 * est.stderr, name


@pytest.mark.slow
def test_a_file_whose_force_disagrees_with_its_forcing_attributes_is_refused(tmp_path):
    from sweep.io import open_file

    sim = tmp_path / "forced.nc"
    from sweep.cli import main as sweep_main

    assert sweep_main(["simulate", "--f0", "1", "--omega", "1.7", "--x0", "0", "--t-end",
                       "5", "-o", str(sim)]) == 0
    with open_file(sim) as ds:
        ds = ds.load()
    ds["f"] = ("t", 1.2 * np.cos(1.7 * ds.t.values), {"units": "N"})
    bad = tmp_path / "bad.nc"
    ds.to_netcdf(bad)
    res = run_cli(str(bad), "-o", str(tmp_path / "fit.json"), "--intervals", "wald")
    assert res.returncode == 2 and "states harmonic forcing" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    ds["f"] = ("t", np.cos(1.7 * ds.t.values), {"units": "N"})
    good = tmp_path / "good.nc"
    ds.to_netcdf(good)
    res = run_cli(str(good), "-o", str(tmp_path / "fit.json"), "--intervals", "wald")
    assert res.returncode == 0, res.stderr
