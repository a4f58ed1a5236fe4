"""Intervals that cover and estimates that do not lean, over 100 noise draws of the
scenes of ``tests/coverage_scenes.py`` (records from an independent scipy
solution restarted at every event; 1 % noise on x and a, and on v when it is given).

A 95 % interval holds the truth in a fraction of 100 draws that is binomial about 0.95
(standard deviation 0.022): each parameter must lie in [0.88, 1.0] (below 0.88 has a
chance of 0.2 % if the level is right), each scene's parameters pooled in [0.90, 0.98].
The mean error over the spread of the estimates must be within 0.3 (a lean the
intervals would hide), the mean relative error within 0.2 % (springs and edges) and
1 % (c and ffmax).  The mean reported standard errors must also lie within 1.5 times
the Cramér–Rao bound of the exact model (``tests/cramer_rao.py``), with the noise of a
measured force in it.  The rest of the scenes, and the same draws with v
given, are in the benchmark's table (``scripts/bench_identify_coverage.py``).
"""

from dataclasses import replace

import numpy as np
import pytest

import cramer_rao
import identify
from coverage_scenes import NAMES, SCENES, noisy_fit, noisy_record, random_scene, record, \
    truth

pytestmark = pytest.mark.slow

DRAWS = 100
#: The largest mean reported standard error, in units of the Cramér–Rao bound.
EFFICIENCY = 1.5
ACCURACY = {"c": 0.01, "ffmax": 0.01}


@pytest.fixture(scope="module")
def records():
    return {key: record(SCENES[key]) for key in ("a", "c", "d", "h")}


@pytest.mark.parametrize("key,v_given", [("a", False), ("a", True), ("c", False),
                                         ("c", True), ("d", False), ("h", False)])
def test_default_intervals_cover_and_estimates_do_not_lean(records, key, v_given):
    scene, rec = SCENES[key], records[key]
    true = truth(scene)
    errors = {n: [] for n in NAMES}
    hits = {n: 0 for n in NAMES}
    stderr = {n: [] for n in NAMES}
    for seed in range(DRAWS):
        result = noisy_fit(scene, rec, 1000 + seed, v_given)
        assert result.estimator == "output error", result.notes
        for name in NAMES:
            est = result.params.get(name)
            if est is None or not est.identifiable or est.fixed:
                continue
            lo, hi = est.ci95
            assert lo < est.value < hi
            errors[name].append(est.value - true[name])
            stderr[name].append(est.stderr)
            hits[name] += lo <= true[name] <= hi
    determined = [n for n in NAMES if errors[n]]
    # the scene's own verdicts: scene c never reaches spring 2
    expected = {"k1", "c", "ffmax", "x_upper"} if key == "c" else set(NAMES) - {"m"}
    assert set(determined) == expected
    # the bound from x and a: a given v only adds information
    bound = cramer_rao.known_force(key, determined)
    for name in determined:
        assert len(errors[name]) == DRAWS, name  # determined in every draw
        err = np.asarray(errors[name])
        assert 0.88 <= hits[name] / DRAWS <= 1.0, (name, hits[name])
        assert abs(err.mean()) <= 0.3 * err.std(ddof=1), (name, err.mean(), err.std())
        assert abs(err.mean()) <= ACCURACY.get(name, 0.002) * abs(true[name]), name
        assert np.mean(stderr[name]) <= EFFICIENCY * bound[name], (
            name, np.mean(stderr[name]) / bound[name])
    pooled = sum(hits[n] for n in determined) / (DRAWS * len(determined))
    assert 0.90 <= pooled <= 0.98, (pooled, hits)


@pytest.mark.parametrize("level", [0.01, 0.05])
def test_random_free_scenes_cover_with_terms_chosen_by_the_final_estimate(level):
    """Sixteen random free scenes (friction on and off, records of 8 and 20 s), v
    estimated: the intervals pooled cover at about their level and no estimate lies far
    outside its interval.  Where BIC on the equation error drops a term the data need
    (dry friction at 5 % noise on draws 5 and 7), the output error, deciding on its own
    likelihood, restores it; before, c and ffmax came out 60 to 90 standard errors off."""
    hits = total = 0
    worst = []
    for seed in range(16):
        scene = random_scene(seed)
        rec = noisy_record(record(scene), seed + 77, level)
        result = identify.fit(rec["t"], rec["x"], rec["a"], m=scene.p[0])
        true = truth(scene)
        for name in ("k1", "k2", "c", "ffmax", "x_gap", "x_upper"):
            est = result.params[name]
            if not est.identifiable or est.fixed:
                continue
            z = abs(est.value - true[name]) / est.stderr
            total, hits = total + 1, hits + (z <= 1.96)
            worst.append((z, seed, name))
    assert 0.90 <= hits / total <= 0.995, (hits, total)
    assert max(worst)[0] < 4.0, sorted(worst)[-3:]




@pytest.fixture(scope="module")
def forced_records():
    return {key: record(SCENES[key]) for key in ("f", "g", "b2")}


@pytest.mark.parametrize("key", ["f", "g", "b2"])
def test_forced_records_cover_and_are_as_precise_as_the_bound_allows(forced_records, key):
    """Three forced records of 20 s, v estimated, 100 noise draws each: a harmonic
    drive whose force is measured with 1 % noise (f: shot in stretches, each from its
    own state), a record that enters a soft spring only 0.08 m deep under an exact drive
    (g: a spring the equation error's reach rule leaves out, decided again by the
    output error) and a multisine measured with noise (b2).  The intervals cover at
    their level, no estimate leans, every bound stated holds, a constant force that
    does not act is claimed in at most 3 draws, the mean standard error of each
    parameter is within 1.5 times the Cramér–Rao bound with the force's noise, and on f
    the output error is at least as precise as the equation error beside it (fitted in
    one piece, 1.2 to 2 times less precise on this record and 68 to 177 times on one of
    40 s)."""
    scene, rec = SCENES[key], forced_records[key]
    true = truth(scene)
    hits, errors = {n: 0 for n in NAMES}, {n: [] for n in NAMES}
    stderr = {n: [] for n in NAMES}
    false_forces = []
    for seed in range(DRAWS):
        result = noisy_fit(scene, rec, 2000 + seed, False)
        assert result.estimator == "output error", result.notes
        for name in NAMES:
            est = result.params.get(name)
            if est is None or est.fixed:
                continue
            if not est.identifiable:  # a bound the data give must hold
                assert not (est.lower_bound > true[name] or est.upper_bound < true[name]), (
                    seed, name, est)
                continue
            lo, hi = est.ci95
            errors[name].append(est.value - true[name])
            stderr[name].append(est.stderr)
            hits[name] += lo <= true[name] <= hi
        if key == "f":
            for name in ("k1", "k2", "c"):
                assert result[name].stderr <= 1.5 * result.equation_error[name].stderr, name
        f_bias = result["f_bias"]
        if not (f_bias.fixed or f_bias.ci95[0] <= 0.0 <= f_bias.ci95[1]):
            false_forces.append((seed, f_bias.value / f_bias.stderr))
    # no constant force acts: one claimed beyond its interval is BIC's false alarm
    assert len(false_forces) <= 3, false_forces
    determined = [n for n in NAMES if errors[n]]
    expected = {"k2", "c", "ffmax", "x_gap"} if key == "g" else set(NAMES) - {"m"}
    assert set(determined) == expected
    bound = cramer_rao.measured_force(key, determined)
    for name in determined:
        err = np.asarray(errors[name])
        assert len(err) == DRAWS, name
        assert 0.88 <= hits[name] / DRAWS <= 1.0, (name, hits[name])
        assert abs(err.mean()) <= 0.3 * err.std(ddof=1), (name, err.mean(), err.std())
        assert np.mean(stderr[name]) <= EFFICIENCY * bound[name], (
            name, np.mean(stderr[name]) / bound[name])
    pooled = sum(hits[n] for n in determined) / (DRAWS * len(determined))
    assert 0.90 <= pooled <= 0.98, (pooled, hits)


def test_the_bound_with_a_noisy_force_is_the_dense_one_and_above_the_known_force_one():
    """The Kalman filter's bound (``cramer_rao.measured_force``) on a 1.5 s record of
    scene f equals the dense Schur complement of the joint information of parameters
    and every force sample, with the force's noise at zero equals the whole-record
    bound with the force known (two linearisations: one-step and whole-record
    differences), and lies above it with the noise."""
    scene = replace(SCENES["f"], t_end=1.5)
    names = ["k1", "k2", "c", "ffmax", "x_gap", "x_upper", "l"]
    noisy = cramer_rao.measured_force("f", names, scene)
    dense = cramer_rao.dense_measured_force(scene, names)
    known = cramer_rao.known_force("f", names, scene)
    exact_force = cramer_rao.measured_force("f", names, scene, force_noise=0.0)
    for name in names:
        assert noisy[name] == pytest.approx(dense[name], rel=2e-3), name
        assert exact_force[name] == pytest.approx(known[name], rel=2e-3), name
        assert noisy[name] > 1.05 * known[name], name
