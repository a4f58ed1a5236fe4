"""Branches that pass the end of a family of orbits in the gap, that stay on their own
branch where another one passes close by, and that are told from a branch coming back
along itself.

References: the closed-form amplitude of the family without friction (the mass moving
freely between the stops, f0 / (omega sqrt(m^2 omega^2 + c^2))); brute-force steady
states (``sweep.steady_state``: the motion run until it repeats, a method independent
of the continuation, valid for stable orbits); the same branch traced the other way and
at half the step.
"""

import math

import numpy as np
import pytest

import sweep
from sweep.forced.arclength import _closed
from sweep.forced.tracer import Point

#: Oscillators (m, k1, k2, l, c, ffmax) whose branches from 3.5 to 0.5 rad/s reach the
#: end of the family in the gap; the symmetric one passed before the asymmetric ones did.
TABLE = {
    "soft k2, friction": dict(m=1.1, k1=6.0, k2=2.5, l=1.2, c=0.12, ffmax=0.04),
    "stiff k2, no friction": dict(m=0.7, k1=3.0, k2=9.0, l=0.6, c=0.09, ffmax=0.0),
    "symmetric, friction": dict(m=1.0, k1=5.0, k2=5.0, l=0.8, c=0.15, ffmax=0.08),
}
F0 = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
#: Drawn in the fast tier; the rest of the table is in the slow one.
FAST = {("soft k2, friction", 0.5), ("stiff k2, no friction", 1.5)}


def points(branch):
    return branch.isel(point=slice(0, int(branch.points)))


def has(branch, name):
    return np.array([name in s.split() for s in branch.special.values])


def brute_force_error(params, branch, i):
    """Largest difference of amplitude, x_max and x_min [relative to the amplitude]
    between point i of ``branch`` and the steady state the motion reaches from a
    perturbed start (None when it reaches none of period 1)."""
    a = float(branch.amplitude[i])
    parameter = branch.attrs["parameter"]
    model = sweep.Params(**(params | {parameter: float(branch[parameter][i])}))
    # round-off per period is amplified by 1 / (1 - |mu|) at the fixed point: 1e-11
    brute = sweep.steady_state(model, float(branch.orbit_x0[i]) + 1e-5 * a,
                               float(branch.orbit_v0[i]), tolerance=1e-11,
                               max_periods=20000)
    if not float(brute.steady_period_ratio) == 1:
        return None
    names = ("amplitude",) if int(branch.family[i]) else ("amplitude", "x_max", "x_min")
    return max(abs(float(brute[f"steady_{n}"]) - float(branch[n][i])) for n in names) / a


def contracting(branch, below=0.95):
    """Indices of the points whose multipliers lie within ``below`` of the origin, a
    family's multiplier 1 aside."""
    mu = np.hypot(branch.multiplier_real, branch.multiplier_imag).values
    family = branch.family.values == 1
    largest = np.where(family, mu.min(axis=1), mu.max(axis=1))
    return np.flatnonzero(largest < below)


def assert_stable_points_are_steady(params, branch, count=6):
    chosen = contracting(branch)
    assert chosen.size >= 3
    for i in chosen[np.linspace(0, chosen.size - 1, min(count, chosen.size)).astype(int)]:
        error = brute_force_error(params, branch, i)
        assert error is not None and error <= 1e-8, (i, float(branch.omega[i]), error)


def table_cases(fast):
    return [pytest.param(name, f0, id=f"{name}-f0={f0}",
                         marks=() if (name, f0) in FAST else pytest.mark.slow)
            for name in TABLE for f0 in F0 if ((name, f0) in FAST) == fast]


@pytest.mark.parametrize("name, f0", table_cases(True) + table_cases(False))
def test_branches_from_3_5_to_0_5_reach_the_stop(name, f0):
    params = TABLE[name] | {"f0": f0}
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    assert str(branch.branch_end.values) == "stop"
    assert branch.omega.values[-1] == pytest.approx(0.5, rel=1e-12)
    assert_stable_points_are_steady(params, branch)


def family_end_frequency(m, l, c, f0):
    """omega [rad/s] where the free mass's amplitude f0 / (omega sqrt(m^2 omega^2 +
    c^2)) is l / 2: a quadratic in omega^2."""
    q = (2.0 * f0 / l) ** 2
    return math.sqrt((-c**2 + math.sqrt(c**4 + 4 * m**2 * q)) / (2 * m**2))


@pytest.mark.parametrize("k1, k2", [(3.0, 9.0),
                                    pytest.param(9.0, 3.0, marks=pytest.mark.slow),
                                    pytest.param(2.0, 5.5, marks=pytest.mark.slow)])
def test_past_the_family_end_the_branch_is_continuous_and_its_orbits_are_steady(k1, k2):
    params = dict(m=0.7, k1=k1, k2=k2, l=0.6, c=0.09, ffmax=0.0, f0=0.5)
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    assert str(branch.branch_end.values) == "stop"
    ends = np.flatnonzero(has(branch, "family_end"))
    assert ends.size == 1
    end = int(ends[0])
    assert has(branch, "grazing_1")[end] and has(branch, "grazing_2")[end]
    omega = branch.omega.values
    # the located end against the closed form of the family's amplitude
    assert omega[end] == pytest.approx(family_end_frequency(0.7, 0.6, 0.09, 0.5), rel=1e-9)
    assert float(branch.amplitude[end]) == pytest.approx(0.3, rel=1e-9)
    # continuous: the orbits past the end, solved afresh from the end's state at
    # omega_end - eps, tend to it as eps -> 0 (linearly), and the branch's first point
    # past the end is on that curve
    guess = (float(branch.orbit_x0[end]), float(branch.orbit_v0[end]))
    gaps = []
    for eps in (1e-3, 1e-4, 1e-5):
        orbit = sweep.periodic_orbit(sweep.Params(**params, omega=omega[end] - eps),
                                     guess=guess)
        assert int(orbit.family) == 0
        gaps.append(float(orbit.steady_amplitude) - 0.3)
    assert 0 < gaps[2] < gaps[1] < gaps[0] < 1e-2
    assert gaps[1] / gaps[2] == pytest.approx(10, rel=0.05)
    first = end + 1
    orbit = sweep.periodic_orbit(sweep.Params(**params, omega=omega[first]), guess=guess)
    assert float(orbit.steady_amplitude) == pytest.approx(float(branch.amplitude[first]),
                                                          rel=1e-9)
    # beyond the end, orbits that touch both springs, steady states of the motion
    beyond = [i for i in range(end + 1, end + 40) if int(branch.family[i]) == 0]
    assert len(beyond) >= 10
    assert np.all(branch.x_max.values[beyond] > 0.6)
    assert np.all(branch.x_min.values[beyond] < 0)
    checked = [i for i in beyond if i in set(contracting(branch))][::3]
    assert len(checked) >= 3
    for i in checked:
        error = brute_force_error(params, branch, i)
        assert error is not None and error <= 1e-8, (i, omega[i], error)


def test_a_branch_in_f0_passes_the_family_end():
    params = dict(m=0.7, k1=3.0, k2=9.0, l=0.6, c=0.09, ffmax=0.02, omega=2.0)
    branch = points(sweep.continuation(params, 0.3, 4.0, parameter="f0", step=0.04))
    assert str(branch.branch_end.values) == "stop"
    # past a fold the unstable contacting orbits grow as f0 falls, towards the orbit
    # that needs no forcing at this omega: the branch leaves at the lower bound
    assert has(branch, "family_end").sum() == 1 and has(branch, "fold").sum() == 1
    assert branch.f0.values[-1] == pytest.approx(0.3, rel=1e-12)
    assert_stable_points_are_steady(params, branch)


#: A symmetric clearance oscillator whose branch once came back along itself from
#: omega 0.98 at the default step.
TURNED_BACK = dict(m=1.0, k1=5.0, k2=5.0, l=0.3, c=0.1, ffmax=0.05, f0=0.5)


@pytest.fixture(scope="module")
def turned_back():
    runs = {}
    for start, stop in ((0.5, 3.0), (3.0, 0.5)):
        for step in (None, 0.0125):  # the default, |stop - start| / 100, and half of it
            runs[start, step] = points(sweep.continuation(TURNED_BACK, start, stop,
                                                          step=step))
    return runs


def special_list(branch):
    where = np.flatnonzero(branch.special.values != "")
    return sorted((float(branch.omega[i]), str(branch.special.values[i])) for i in where)


def test_the_branch_that_turned_back_reaches_the_stop_with_the_same_special_points(
        turned_back):
    reference = special_list(turned_back[0.5, None])
    names = [name for _, name in reference]
    assert names.count("branch_point") == 2 and names.count("fold") == 4
    for (start, step), branch in turned_back.items():
        assert str(branch.branch_end.values) == "stop"
        omega = branch.omega.values
        assert omega[0] == start and omega[-1] == pytest.approx(3.5 - start, rel=1e-12)
        found = special_list(branch)
        assert [name for _, name in found] == names, (start, step)
        # where a test jumps rather than passes through zero (a branch point where a
        # contact or a stick starts, a stick onset) the corrector resolves the place to
        # about 1e-7; elsewhere the tolerance holds
        loose = np.array(["branch_point" in n or "stick_onset" in n for n in names])
        error = np.abs(np.array([w for w, _ in found]) - [w for w, _ in reference])
        assert np.all(error[~loose] <= 1e-11 * 3.0) and np.all(error[loose] <= 1e-6)


def test_folds_turn_the_parameter_back_with_a_multiplier_at_one(turned_back):
    for branch in turned_back.values():
        omega = branch.omega.values
        for i in np.flatnonzero(has(branch, "fold")):
            # the parameter turns back: both neighbours on the same side
            assert (omega[i - 1] - omega[i]) * (omega[i + 1] - omega[i]) > 0
            assert np.max(branch.multiplier_real.values[i]) == pytest.approx(1.0, abs=1e-6)
            assert np.all(branch.multiplier_imag.values[i] == 0.0)


def _point(u, tangent):
    u = np.asarray(u, dtype=float)
    tangent = np.asarray(tangent, dtype=float)
    return Point(u, None, False, tangent=tangent / np.linalg.norm(tangent))


def _path(curve, derivative, s):
    return [_point(curve(t), derivative(t)) for t in s]


def closed_after(path, n, ds):
    """What the retrace check says when the first n points of ``path`` are traced."""
    return _closed(path[:n], np.array([q.u for q in path[:n]]), ds)


def test_a_retrace_an_isola_and_a_sharp_fold_are_told_apart():
    def out_and_back(t):  # a parabola x = p^2 / 20, walked out to p = 10 and back
        p = t if t <= 10 else 20 - t
        return np.array([p * p / 20, 0.0, p])

    def out_and_back_tangent(t):
        sign = 1.0 if t <= 10 else -1.0
        p = t if t <= 10 else 20 - t
        return sign * np.array([p / 10, 0.0, 1.0])

    s = np.arange(0.0, 20.0, 0.5)
    retraced = _path(out_and_back, out_and_back_tangent, s)
    ends = [closed_after(retraced, n, 0.5) for n in range(1, len(retraced) + 1)]
    first = ends.index("retrace")
    assert 21 <= first <= 24 and set(ends[:first]) == {None}  # back 4 points on

    circle = _path(lambda t: np.array([np.cos(t), np.sin(t), 0.0]),
                   lambda t: np.array([-np.sin(t), np.cos(t), 0.0]),
                   np.linspace(0.0, 2 * np.pi, 41))
    ends = [closed_after(circle, n, 0.157) for n in range(1, len(circle) + 1)]
    assert ends[-1] == "isola" and set(ends[:-1]) == {None}

    # a fold whose two arms pass 0.02 apart the other way: not a retrace
    def hairpin(t):
        return np.array([0.01 * np.tanh(t - 5.0), 0.0, -(t - 5.0) ** 2 / 50])

    def hairpin_tangent(t):
        return np.array([0.01 / np.cosh(t - 5.0) ** 2, 0.0, -(t - 5.0) / 25])

    fold = _path(hairpin, hairpin_tangent, np.linspace(0.0, 10.0, 81))
    assert {closed_after(fold, n, 0.125) for n in range(1, len(fold) + 1)} == {None}


def random_oscillators(count, seed):
    """Seeded draws over the continuation benchmark's ranges, asymmetric springs and
    friction on every other draw."""
    rng = np.random.default_rng(seed)
    cases = []
    for n in range(count):
        cases.append(dict(m=rng.uniform(0.5, 1.5), k1=rng.uniform(1.0, 10.0),
                          k2=rng.uniform(1.0, 10.0), l=rng.uniform(0.0, 1.2),
                          c=rng.uniform(0.05, 0.5),
                          ffmax=0.0 if n % 2 else rng.uniform(0.0, 0.15),
                          f0=rng.uniform(0.3, 3.0)))
    return cases


@pytest.mark.parametrize("params", [pytest.param(p, id=f"draw{n}")
                                    for n, p in enumerate(random_oscillators(2, 7))])
def test_random_oscillators_branches_hold(params):
    # the first draw sticks along part of its branch, which turns back where the
    # stick phase ends (a nonsmooth fold)
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    assert str(branch.branch_end.values) in ("stop", "isola")
    assert_stable_points_are_steady(params, branch, count=4)


@pytest.mark.slow
@pytest.mark.parametrize("params", [pytest.param(p, id=f"draw{n}")
                                    for n, p in enumerate(random_oscillators(30, 2026))])
def test_thirty_random_oscillators_branches_hold(params):
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    assert str(branch.branch_end.values) in ("stop", "isola")
    assert_stable_points_are_steady(params, branch)


@pytest.mark.parametrize("k1, k2", [(4.0, 0.0), (0.0, 4.0)])
def test_with_one_spring_the_family_never_ends(k1, k2):
    # the mass free between one stop and nothing: every shift away from the stop is an
    # orbit, whatever the amplitude, so the family is the whole branch
    params = dict(m=1.0, k1=k1, k2=k2, l=0.5, c=0.2, ffmax=0.0, f0=1.0)
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    assert str(branch.branch_end.values) == "stop"
    assert np.all(branch.family.values == 1) and not branch.special.values.any()
    omega = branch.omega.values
    np.testing.assert_allclose(branch.amplitude, 1.0 / (omega * np.hypot(omega, 0.2)),
                               rtol=1e-10)
    # the member kept is the one l / 2 clear of the stop
    near = branch.x_max if k1 > 0 else branch.x_min
    np.testing.assert_allclose(near, 0.25, atol=1e-12)
