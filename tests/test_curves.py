"""Curves of special points in two parameters (``sweep.bifurcation_curve``), against
closed forms and independent methods.

References: the family's closed-form amplitude without friction (the end of the
family is where f0 = l omega sqrt(m^2 omega^2 + c^2) / 2); the scaling (x, l, f0) ->
(s x, s l, s f0) that leaves the frictionless model unchanged; one-parameter
continuation (its folds located by the tangent's turn, a different method); the
brute-force frequency response (the motion run to its steady state, swept up and
down); scipy's solution of the orbit with its own event logic
(``tests/baselines.scipy_forced``).
"""

import math
import re

import numpy as np
import pytest
from baselines import scipy_forced

import sweep

#: A clearance oscillator without friction whose two folds meet in a cusp at f0 1.62.
CLEARANCE = dict(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.0, f0=1.0)
#: Unequal springs, light damping: a family end at 1.54 rad/s.
STIFF_K2 = dict(m=0.7, k1=3.0, k2=9.0, l=0.6, c=0.09, ffmax=0.0, f0=0.5)


def points(ds):
    return ds.isel(point=slice(0, int(ds.points)))


def where(branch, name):
    return [int(i) for i in np.flatnonzero([name in s.split() for s in branch.special.values])]


@pytest.fixture(scope="module")
def clearance():
    branch = points(sweep.continuation(CLEARANCE, 1.5, 2.6, step=0.02))
    folds = where(branch, "fold")
    assert len(folds) == 2
    return branch, folds


@pytest.fixture(scope="module")
def stiff_k2():
    branch = points(sweep.continuation(STIFF_K2, 3.5, 0.5, step=0.02))
    (end,) = where(branch, "family_end")
    return branch, end


def family_end_f0(m, c, l, omega):
    return l * omega * np.sqrt(m**2 * omega**2 + c**2) / 2


@pytest.mark.parametrize("parameter, start, stop", [("f0", 0.2, 2.0), ("l", 0.2, 1.5),
                                                    ("c", 0.02, 0.4)])
def test_family_end_curves_are_the_closed_form(stiff_k2, parameter, start, stop):
    branch, end = stiff_k2
    curve = points(sweep.bifurcation_curve(branch, end, parameter, start, stop))
    assert curve.attrs["curve"] == "family_end" and curve.attrs["kind"] == "curve"
    assert str(curve.curve_end.values) == "stop stop"
    assert int(curve.points) > 50
    values = {name: curve[name].values if name == parameter else STIFF_K2[name]
              for name in ("m", "c", "l", "f0")}
    expected = family_end_f0(values["m"], values["c"], values["l"], curve.omega.values)
    np.testing.assert_allclose(expected, values["f0"], rtol=1e-8)
    np.testing.assert_allclose(curve.amplitude, 0.5 * np.asarray(values["l"]), rtol=1e-8)
    # the parameter covers [start, stop], its ends located on them
    assert curve[parameter].values[[0, -1]] == pytest.approx([start, stop], rel=1e-10)
    start_point = int(curve.start_point)
    assert float(curve[parameter][start_point]) == pytest.approx(STIFF_K2[parameter])


def test_grazing_along_a_family_end_curve_with_friction_from_scipy():
    params = STIFF_K2 | {"ffmax": 0.03}
    branch = points(sweep.continuation(params, 3.5, 0.5, step=0.02))
    (end,) = where(branch, "family_end")
    curve = points(sweep.bifurcation_curve(branch, end, "f0", 0.3, 1.2))
    assert str(curve.curve_end.values) == "stop stop"
    for i in np.linspace(0, int(curve.points) - 1, 4).astype(int):
        omega, f0 = float(curve.omega[i]), float(curve.f0[i])
        z = (float(curve.orbit_x0[i]), float(curve.orbit_v0[i]))
        events, state = scipy_forced(0.7, 3.0, 9.0, 0.6, 0.09, 0.03, f0, omega, *z,
                                     2 * math.pi / omega)
        np.testing.assert_allclose(state, z, atol=1e-9)  # an orbit
        turns = [x for _, kind, x in events if kind in ("turn", "stick")]
        assert max(turns) == pytest.approx(0.6, abs=1e-8)  # grazes spring 1
        assert min(turns) == pytest.approx(0.0, abs=1e-8)  # and spring 2


def test_the_fold_curve_passes_the_cusp_and_returns_to_the_other_fold(clearance):
    branch, (upper, lower) = clearance
    curve = points(sweep.bifurcation_curve(branch, upper, "f0", 1.0, 3.0))
    assert curve.attrs["curve"] == "fold"
    assert str(curve.curve_end.values) == "start stop"
    specials = [s for s in curve.special.values if s]
    assert specials == ["cusp"]
    cusp = where(curve, "cusp")[0]
    assert 1.5 < float(curve.f0[cusp]) < 1.8
    # beyond the cusp the curve comes back to f0 = 1 at the branch's other fold
    assert float(curve.f0[-1]) == pytest.approx(1.0, rel=1e-12)
    assert float(curve.omega[0]) == pytest.approx(float(branch.omega[upper]), abs=1e-8)
    assert float(curve.omega[-1]) == pytest.approx(float(branch.omega[lower]), abs=1e-8)
    # a fold has a multiplier 1 all along the curve
    np.testing.assert_allclose(curve.multiplier_real.max("multiplier"), 1.0, atol=1e-8)


@pytest.mark.parametrize("f0", [pytest.param(0.6, marks=pytest.mark.slow), 1.3,
                                pytest.param(1.55, marks=pytest.mark.slow)])
def test_points_of_a_fold_curve_are_folds_of_the_one_parameter_branch(clearance, f0):
    branch, (upper, _) = clearance
    curve = points(sweep.bifurcation_curve(branch, upper, "f0", min(f0, 1.0),
                                           max(f0, 1.0)))
    # followed from the branch's f0 = 1 to f0: its last point is at f0
    omega = float(curve.omega[-1])
    assert float(curve.f0[-1]) == pytest.approx(f0, rel=1e-12)
    # the one-parameter branch at that f0 folds there
    one = points(sweep.continuation(CLEARANCE | {"f0": f0}, 1.2, 2.8, step=0.01))
    folds = one.omega.values[where(one, "fold")]
    assert np.min(np.abs(folds - omega)) <= 1e-8, (folds, omega)
    # and the brute-force up sweep, climbing the resonance from 1.2 rad/s, stays on the
    # upper branch to the fold and jumps down just past it
    grid = np.round(np.arange(1.2, omega + 0.05, 0.01), 10)
    brute = sweep.frequency_response({"omega": grid}, CLEARANCE | {"f0": f0,
                                                                  "omega": grid[0]},
                                     tolerance=1e-12, max_periods=20000)
    up = brute.amplitude.sel(direction="up").values
    jump = int(np.nanargmax(-np.diff(up)))
    assert grid[jump] < omega < grid[jump + 1]
    assert up[jump] - up[jump + 1] > 0.5 * up[jump]


def test_scaling_maps_the_fold_curve_in_f0_onto_the_one_in_l(clearance):
    branch, (upper, _) = clearance
    in_f0 = points(sweep.bifurcation_curve(branch, upper, "f0", 0.7, 1.0))
    in_l = points(sweep.bifurcation_curve(branch, upper, "l", 0.5, 0.5 / 0.7))
    # (omega, f0) at l = 0.5 goes to (omega, 0.5 * 1 / f0) at f0 = 1
    mapped_l = 0.5 * 1.0 / in_f0.f0.values
    omega_f0 = in_f0.omega.values
    assert str(in_l.curve_end.values) == "start stop"
    # both ends coincide exactly (the same fold, and the bound mapped onto the bound)
    assert float(in_l.omega[0]) == pytest.approx(omega_f0[0], abs=1e-10)
    assert float(in_l.omega[-1]) == pytest.approx(omega_f0[-1], abs=1e-8)
    assert float(in_l.l[-1]) == pytest.approx(mapped_l[-1], rel=1e-12)
    # in between, each point of one curve on the other (interpolated in l, in which
    # omega is monotone here, by a cubic on the dense points)
    order = np.argsort(mapped_l)
    for l, omega in zip(in_l.l.values[1:-1:7], in_l.omega.values[1:-1:7]):
        k = np.clip(np.searchsorted(mapped_l[order], l), 2, len(order) - 2)
        near = order[k - 2:k + 2]
        fit = np.polyfit(mapped_l[near] - l, omega_f0[near], 3)
        assert fit[-1] == pytest.approx(omega, abs=1e-8)
    # the states scale too: x with l
    x_f0 = in_f0.orbit_x0.values[-1] * mapped_l[-1] / 0.5
    assert float(in_l.orbit_x0[-1]) == pytest.approx(x_f0, rel=1e-8)


def test_bad_curve_input_is_one_line(clearance):
    branch, (upper, _) = clearance
    cases = [((branch, 3, "f0", 0.5, 2.0), "ordinary point"),
             ((branch, upper, "omega", 0.5, 2.0), "parameter must be one of"),
             ((branch, upper, "f0", 2.0, 3.0), "outside"),
             ((branch, upper, "l", -1.0, 1.0), "cannot take"),
             ((branch, 10**6, "f0", 0.5, 2.0), "point index must be a whole number"),
             ((branch.isel(point=0), 0, "f0", 0.5, 2.0), "needs one branch")]
    for args, message in cases:
        with pytest.raises(ValueError, match=message) as error:
            sweep.bifurcation_curve(*args)
        assert "\n" not in str(error.value)
    with pytest.raises(ValueError, match="not a period_doubling"):
        sweep.bifurcation_curve(branch, upper, "f0", 0.5, 2.0, kind="period_doubling")


from sweep.cli import main  # noqa: E402
from sweep.io import read_netcdf  # noqa: E402

BRANCH_TOML = """
[params]
m = 1.0
k1 = 4.0
k2 = 8.0
l = 0.5
c = 0.2
ffmax = 0.0
f0 = 1.0
[continuation]
start = 1.5
stop = 2.6
step = 0.02
"""


@pytest.fixture(scope="module")
def branch_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("curves")
    (folder / "branch.toml").write_text(BRANCH_TOML)
    assert main(["continue", str(folder / "branch.toml"), "-o", str(folder / "branch.nc"),
                 "--quiet"]) == 0
    return folder


def test_sweep_continue_writes_every_fold_curve_of_a_branch_file(branch_file, capsys,
                                                                 monkeypatch, tmp_path):
    toml = branch_file / "curves.toml"
    # the branch file named beside the definition, the command run from elsewhere
    toml.write_text('[curve]\nfrom_file = "branch.nc"\nkind = "fold"\n'
                    'parameter = "f0"\nstart = 0.5\nstop = 1.2\n')
    monkeypatch.chdir(tmp_path)
    assert main(["continue", str(toml), "-o", str(branch_file / "curves.nc")]) == 0
    assert "2 curve(s) of fold in omega and f0" in capsys.readouterr().err
    with read_netcdf(branch_file / "curves.nc") as ds:
        assert ds.attrs["kind"] == "curve" and ds.sizes["curve"] == 2
        assert list(ds.curve_kind.values) == ["fold", "fold"]
        # the same curves as the API's, point for point
        with read_netcdf(branch_file / "branch.nc") as branch:
            branch.load()
        folds = where(branch, "fold")
        api = sweep.bifurcation_curve(branch, folds[1], "f0", 0.5, 1.2)
        n = int(api.points)
        np.testing.assert_array_equal(ds.omega.isel(curve=1, point=slice(0, n)), api.omega)
    # a picture of it, and over a response that is not swept in both parameters: an error
    out = branch_file / "curves.png"
    assert main(["plot", str(branch_file / "curves.nc"), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["plot", str(branch_file / "curves.nc"), "--over",
                 str(branch_file / "branch.nc"), "-o", str(out)]) == 2
    assert "--over needs a response file" in capsys.readouterr().err


@pytest.mark.parametrize("text, message", [
    ('[curve]\nfrom_file = "branch.nc"\nparameter = "f0"\nstart = 0.5\nstop = 1.2\n',
     "needs point"),
    ('[curve]\nfrom_file = "branch.nc"\nkind = "fold"\nstart = 0.5\nstop = 1.2\n',
     "needs parameter"),
    ('[params]\nm = 1.0\n[curve]\nfrom_file = "branch.nc"\nkind = "fold"\n'
     'parameter = "f0"\nstart = 0.5\nstop = 1.2\n', "give no \\[params\\]"),
    ('[curve]\nfrom_file = "branch.nc"\nkind = "branch_point"\nparameter = "f0"\n'
     'start = 0.5\nstop = 1.2\n', "kind must be one of"),
    ('[curve]\nfrom_file = "branch.nc"\nkind = "grazing_2"\nparameter = "f0"\n'
     'start = 0.5\nstop = 1.2\n', "follow its family_end"),
    ('[curve]\nfrom_file = "branch.nc"\npoint = 3\nparameter = "f0"\nstart = 0.5\n'
     'stop = 1.2\n', "ordinary point"),
])
def test_bad_curve_files_are_one_line_exit_2_and_no_file(branch_file, tmp_path, capsys, text,
                                                          message, monkeypatch):
    monkeypatch.chdir(branch_file)
    (branch_file / "bad.toml").write_text(text)
    out = tmp_path / "bad.nc"
    assert main(["continue", "bad.toml", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and err.count("\n") == 1, err
    assert not out.exists()


def test_a_curve_file_takes_no_model_flags(branch_file, capsys, monkeypatch):
    monkeypatch.chdir(branch_file)
    (branch_file / "c.toml").write_text('[curve]\nfrom_file = "branch.nc"\nkind = "fold"\n'
                                        'parameter = "f0"\nstart = 0.5\nstop = 1.2\n')
    assert main(["continue", "c.toml", "--k1", "5", "-o", "c.nc"]) == 2
    assert "--k1: a [curve] file takes the oscillator" in capsys.readouterr().err


#: One stiff stop at the rest position, no gap, no friction: a period doubling at 2.441
#: rad/s, and a model homogeneous in (x, f0) (no length of its own).
ONE_STOP = dict(m=1.0, k1=25.0, k2=1.0, l=0.0, c=0.05, ffmax=0.0, f0=1.0)


@pytest.fixture(scope="module")
def one_stop():
    branch = points(sweep.continuation(ONE_STOP, 2.0, 3.0, step=0.02))
    (pd,) = where(branch, "period_doubling")
    return branch, pd


def test_a_period_doubling_curve_in_f0_is_vertical_without_a_gap(one_stop):
    branch, pd = one_stop
    curve = points(sweep.bifurcation_curve(branch, pd, "f0", 0.5, 1.5))
    assert curve.attrs["curve"] == "period_doubling"
    assert str(curve.curve_end.values) == "stop stop"
    # homogeneous: scaling x and f0 together changes nothing, so omega stays put
    np.testing.assert_allclose(curve.omega, float(branch.omega[pd]), rtol=1e-9)
    np.testing.assert_allclose(curve.amplitude / curve.f0,
                               float(branch.amplitude[pd]) / 1.0, rtol=1e-8)
    np.testing.assert_allclose(curve.multiplier_real.min("multiplier"), -1.0, atol=1e-8)


def test_a_period_doubling_curve_in_c_against_the_one_parameter_branch(one_stop):
    branch, pd = one_stop
    curve = points(sweep.bifurcation_curve(branch, pd, "c", 0.02, 0.12))
    assert str(curve.curve_end.values) == "stop stop"
    for at in (0, -1):  # c = 0.02 and 0.12, located on the bounds
        c, omega = float(curve.c[at]), float(curve.omega[at])
        one = points(sweep.continuation(ONE_STOP | {"c": c}, 3.0, 2.0, step=0.02))
        doublings = one.omega.values[where(one, "period_doubling")]
        assert np.min(np.abs(doublings - omega)) <= 1e-8, (c, doublings, omega)
