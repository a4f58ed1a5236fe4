"""The parameter object and the force law (paper eqs. 2-6, 9)."""

import dataclasses
import math

import numpy as np
import pytest

from sweep import Params
from sweep.model import region_of, slide_direction, spring_force, sticks


def test_defaults_are_the_papers_first_case():
    p = Params()
    assert (p.m, p.k1, p.k2, p.l, p.c, p.ffmax, p.f0, p.omega) == (1, 4, 4, 1, 0, 0, 0, 0)


def test_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Params().k1 = 3.0


@pytest.mark.parametrize("name", ["k1", "k2", "l", "c", "ffmax"])
def test_negative_values_are_refused_by_name(name):
    with pytest.raises(ValueError, match=rf"{name} must be >= 0"):
        Params(**{name: -1.0})


@pytest.mark.parametrize("name", ["m", "k1", "k2", "l", "c", "ffmax"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_refused_by_name(name, bad):
    with pytest.raises(ValueError, match=rf"{name} must be finite"):
        Params(**{name: bad})


@pytest.mark.parametrize("m", [0.0, -2.0])
def test_mass_must_be_positive(m):
    with pytest.raises(ValueError, match=r"m must be > 0"):
        Params(m=m)


def test_non_numbers_are_refused():
    with pytest.raises(ValueError, match=r"k1 must be a real number"):
        Params(k1="stiff")
    with pytest.raises(ValueError, match=r"c must be a real number"):
        Params(c=True)


def test_forcing_needs_a_positive_frequency():
    assert Params(f0=1.0, omega=2.0).omega == 2.0
    assert Params(f0=0.0, omega=2.0).f0 == 0.0
    with pytest.raises(ValueError, match=r"omega must be > 0 \[rad/s\] when f0 > 0"):
        Params(f0=1.0, omega=0.0)
    with pytest.raises(ValueError, match=r"f0 must be >= 0"):
        Params(f0=-1.0, omega=2.0)
    with pytest.raises(ValueError, match=r"omega must be >= 0"):
        Params(f0=1.0, omega=-2.0)


def test_spring_force_is_eqs_2_to_4():
    k1, k2, l = 3.0, 5.0, 0.7
    for x in np.linspace(-2, 3, 101):
        expected = (-k1 * (x - l) if x > l else 0.0) + (-k2 * x if x < 0 else 0.0)
        assert spring_force(x, k1, k2, l) == pytest.approx(expected, abs=1e-15)


def test_region_on_an_edge_is_the_one_ahead():
    assert region_of(1.0, 1.0, 1.0) == 1 and region_of(1.0, -1.0, 1.0) == 0
    assert region_of(0.0, -1.0, 1.0) == 2 and region_of(0.0, 1.0, 1.0) == 0
    # without clearance there is no gap: x = 0 is the edge of both springs
    assert region_of(0.0, 1.0, 0.0) == 1 and region_of(0.0, -1.0, 0.0) == 2


def test_stick_rule_uses_less_or_equal_and_never_sgn0():
    assert sticks(0.9, 0.9) and sticks(-0.9, 0.9) and not sticks(0.9000001, 0.9)
    assert sticks(0.0, 0.0)  # at rest with no force: stays
    assert slide_direction(2.0) == 1.0 and slide_direction(-2.0) == -1.0


def test_largest_rate():
    assert Params(k1=1e4, k2=1.0).largest_rate() == pytest.approx(100.0)
    # over-damped in a spring: the fast root g + sqrt(g^2 - k/m) = 40 stays below the
    # gap's c/m = 50
    assert Params(k1=400.0, k2=4.0, c=50.0).largest_rate() == pytest.approx(50.0)
    # the gap's rate c/m can be the largest
    assert Params(k1=4.0, k2=4.0, c=10.0).largest_rate() == pytest.approx(10.0)


def test_the_turning_point_rule_is_one_list_for_kernels_and_arrays():
    from sweep._kernels.events import is_turning_point as kernel_rule
    from sweep._names import EVENT_KINDS, TURNING_POINTS
    from sweep.model import is_turning_point

    by_kernel = [name for code, name in enumerate(EVENT_KINDS) if kernel_rule(code)]
    assert by_kernel == list(TURNING_POINTS)
    assert is_turning_point(np.array(EVENT_KINDS)).tolist() == [
        name in TURNING_POINTS for name in EVENT_KINDS]


def test_eq8_is_the_undamped_period_of_case_a():
    from sweep.model import undamped_period

    # case A from x0 = 3: turning points 3 and -2, amplitude 2.5, T = pi + 2 / 4
    assert undamped_period(2.5, 1.0, 4.0, 4.0, 1.0) == pytest.approx(math.pi + 0.5, rel=1e-15)
    assert np.isnan(undamped_period(0.4, 1.0, 4.0, 4.0, 1.0))  # inside the gap


def test_nothing_compiles_when_the_package_is_imported():
    # jitted functions compile (or load from the cache) on first use, not at import
    import subprocess
    import sys

    code = ("import numba.core.dispatcher as d, sweep.model, sweep.batch.runner, "
            "sweep.motion.simulation\n"
            "import sweep.forced.response, sweep.cli\n"
            "compiled = [f for f in vars(sweep.model).values()\n"
            "            if isinstance(f, d.Dispatcher) and f.signatures]\n"
            "print(len(compiled))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "0"


def test_the_array_laws_are_the_scalar_ones_elementwise():
    from sweep.model import stick_mask, spring_forces

    x = np.linspace(-2.0, 3.0, 41).reshape(41, 1)
    np.testing.assert_array_equal(spring_forces(x, 3.0, 5.0, 1.0)[:, 0],
                                  [spring_force(v, 3.0, 5.0, 1.0) for v in x[:, 0]])
    f = np.array([-1.0, -0.5, 0.5, 0.5000001])
    assert stick_mask(f, 0.5).tolist() == [sticks(v, 0.5) for v in f] == [
        False, True, True, False]


def test_cached_on_disk_tells_a_first_run_from_a_later_one(tmp_path, monkeypatch):
    import importlib
    import sys

    from sweep.motion.checks import cached_on_disk

    (tmp_path / "fresh_kernel.py").write_text(
        "from numba import njit\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("fresh_kernel")
    assert not cached_on_disk(module.twice)
    assert module.twice(2.0) == 4.0
    assert cached_on_disk(module.twice)
    sys.modules.pop("fresh_kernel")
