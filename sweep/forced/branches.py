"""Branches of forced periodic orbits as Datasets: ``sweep.continuation`` and the file
kind ``branch`` (``docs/forced-response.md``, "Continuation of periodic orbits").

The numerical method is in ``sweep.forced.arclength``; this module checks the inputs, starts
each branch (one per combination of the other swept parameters, run in parallel
threads: the map's kernel releases the GIL) and lays the points out on a dimension
``point``, NaN-padded where branches differ in length.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np
import xarray as xr

from .._kernels.monodromy import strobe_map
from .._kernels.steady import orbit_outputs
from .._names import INPUTS, MODEL_FIELDS, ORBIT_DEFAULTS, RESPONSE_START, STEADY_OUTPUTS, \
    attrs, units_summary
from ..batch.cases import axis_coord, check_axes, fixed_params
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import before_kernels, finite_float, model_record, whole_number
from .arclength import PARAMETERS, Branch, trace
from .orbits import family_range, floquet_multipliers, is_stable, solve_orbit, warm_start
from .special_points import branch_switch

#: Points of a branch at most, by default.
MAX_POINTS = 5000
#: Steps across [start, stop] by default (the largest step in the parameter).
STEPS = 100
#: What a branch or curve file holds per point besides the parameters, the multipliers
#: and flags: the metrics of the orbit there.
ORBIT_METRICS = ("amplitude", "x_max", "x_min", "penetration_1", "penetration_2",
                 "stick_fraction")


def orbit_metrics(model, z, order: int) -> list[float]:
    """The ``ORBIT_METRICS`` of the periodic orbit of ``order`` forcing periods through
    the state z (x [m], v [m/s]) at phase 0."""
    out = np.empty(len(STEADY_OUTPUTS))
    orbit_outputs(model, z[0], z[1], order, out, np.empty((2, 0)))
    return [out[list(STEADY_OUTPUTS).index(name)] for name in ORBIT_METRICS]


def _check_parameter(parameter) -> str:
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {', '.join(PARAMETERS)} (the "
                         f"continued parameter), got {parameter!r}")
    return parameter


def point_of_one_branch(ds, index, what: str) -> int:
    """``index`` (negative from the end) as a point of the one branch ``ds`` holds; a
    one-line ValueError naming ``what`` otherwise."""
    if not isinstance(ds, xr.Dataset) or ds.attrs.get("kind") != "branch":
        raise ValueError(f"{what} needs a branch Dataset (sweep.continuation or a sweep "
                         "continue file)")
    if set(ds.special.dims) != {"point"}:
        raise ValueError(f"{what} needs one branch: select it first (the Dataset has "
                         f"dimensions {', '.join(ds.special.dims)})")
    n = int(ds.points)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
            or not -n <= index < n:
        raise ValueError(f"{what} index must be a whole number in [0, {n}), got {index!r}")
    return int(index) % n


def _from_point(from_point) -> tuple[float, np.ndarray, str, int, np.ndarray]:
    """(p, state, special, order, the branch's direction) of the point a switched branch
    starts from."""
    try:
        ds, index = from_point
    except (TypeError, ValueError):
        raise ValueError("from_point must be (branch Dataset, point index)") from None
    index = point_of_one_branch(ds, index, "from_point")
    special = str(ds.special.values[index]).split()
    kind = next((name for name in ("period_doubling", "branch_point") if name in special),
                None)
    if kind is None:
        raise ValueError(f"from_point {index} must be a period_doubling or branch_point "
                         f"point, it is {' '.join(special) or 'an ordinary point'}")
    parameter = ds.attrs["parameter"]
    state = np.array([float(ds.orbit_x0[index]), float(ds.orbit_v0[index])])
    # the branch's own direction there, from its neighbours
    n = int(ds.points)
    ends = [j for j in (index - 1, index + 1) if 0 <= j < n and int(ds.stable[j]) >= 0]
    if len(ends) < 2:
        raise ValueError(f"from_point {index} is an end of its branch: no direction there")
    points = np.array([[float(ds.orbit_x0[j]), float(ds.orbit_v0[j]), float(ds[parameter][j])]
                       for j in ends])
    return (float(ds[parameter][index]), state, kind, int(ds.attrs["order"]),
            points[1] - points[0])


#: Units of a branch's progress: [start, stop] in this many parts.
PROGRESS_STEPS = 1000


def continuation(params: Params | Mapping[str, float], start: float, stop: float, *,
                 parameter: str = "omega", step: float | None = None,
                 max_points: int = MAX_POINTS, order: int = 1,
                 tolerance: float = ORBIT_DEFAULTS["tolerance"],
                 from_point: tuple[xr.Dataset, int] | None = None,
                 guess: Sequence[float] | None = None,
                 axes: Mapping[str, Sequence[float]] | None = None,
                 threads: int | None = None, progress=None) -> xr.Dataset:
    """Follow a branch of forced periodic orbits in omega (or f0) by pseudo-arclength
    continuation, through folds, with the stability and special points of each orbit.

    Parameters
    ----------
    params : Params or mapping
        The oscillator and its forcing; the continued parameter's value is replaced by
        ``start`` (a mapping may leave it out).  f0 > 0 [N] when omega is continued.
    start, stop : float
        The branch starts at p = start and ends where p leaves [start, stop] on either
        side (omega [rad/s] or f0 [N], > 0, start != stop).
    parameter : {"omega", "f0"}
        The continued parameter.
    step : float, optional
        Largest change of the parameter from one point to the next (|stop - start| /
        100 by default); the arclength step adapts below it.
    max_points : int
        Points at most per branch (the file says when a branch stopped there).
    order : int
        Period of the orbits in forcing periods.
    tolerance : float
        Each point solves |P(z) - z| <= tolerance x the amplitude (v divided by omega),
        and special points are located to tolerance in the parameter.
    from_point : (xarray.Dataset, int), optional
        A point of a branch Dataset (one branch) to switch branches at: at a
        ``period_doubling`` point the branch of twice the order starts there, at a
        ``branch_point`` the other branch.
    guess : (float, float), optional
        State (x [m], v [m/s]) at phase 0 near the first orbit (by default a short
        simulation from rest at x = 0).
    axes : mapping, optional
        Other parameters, each a list of values: one branch per combination, run in
        parallel, on a dimension of each (never the continued parameter).
    threads : int, optional
        Threads running branches at once (all cores by default).
    progress : callable(done, total), optional
        Called as the branches go, with the parts of [start, stop] they have covered
        (``PROGRESS_STEPS`` per branch; a branch that ends counts whole).

    Returns
    -------
    xarray.Dataset
        Kind ``branch``, on (axes..., ``point``): the parameter, ``amplitude``,
        ``x_max``, ``x_min``, ``penetration_1``, ``penetration_2`` [m],
        ``stick_fraction``, ``orbit_x0`` [m], ``orbit_v0`` [m/s], ``multiplier_real``
        and ``multiplier_imag`` (with dimension ``multiplier``), ``stable`` and
        ``family`` (int8, -1 past a branch's end), ``family_shift_min``,
        ``family_shift_max`` [m], ``special`` (space-separated names from
        ``SPECIAL_POINTS``, or ""), and per branch ``points`` and ``branch_end`` (why it
        ended: ``sweep._names.BRANCH_ENDS``).
    """
    parameter = _check_parameter(parameter)
    start = finite_float("start", start, INPUTS[parameter][0])
    stop = finite_float("stop", stop, INPUTS[parameter][0])
    if start <= 0.0 or stop <= 0.0:
        raise ValueError(f"start and stop must be > 0 [{INPUTS[parameter][0]}] (the "
                         f"continued {parameter}), got start = {start:g}, stop = {stop:g}")
    if start == stop:
        raise ValueError(f"start and stop must differ, both are {start:g}")
    step = abs(stop - start) / STEPS if step is None else finite_float(
        "step", step, INPUTS[parameter][0])
    if not step > 0.0:
        raise ValueError(f"step must be > 0, got {step:g}")
    max_points = whole_number("max_points", max_points, 2)
    order = whole_number("order", order, 1)
    tolerance = finite_float("tolerance", tolerance, "1")
    if not tolerance > 0.0:
        raise ValueError(f"tolerance must be > 0, got {tolerance:g}")
    axes = dict(axes or {})
    if parameter in axes:
        raise ValueError(f"{parameter} is the continued parameter: it cannot also be swept")
    if isinstance(params, Mapping):
        params = dict(params) | {parameter: start}
    params = fixed_params(params, axes).as_dict() | {parameter: start}
    base = Params(**params)
    if parameter == "omega" and not base.f0 > 0.0:
        raise ValueError(f"a continuation of periodic orbits needs forcing: f0 must be > 0 "
                         f"[N], got f0 = {base.f0:g}")
    if parameter == "f0" and not base.omega > 0.0:
        raise ValueError("omega must be > 0 [rad/s] when f0 is continued")
    checked = check_axes(axes, params, "grid") if axes else {}
    for name in checked:
        if name not in MODEL_FIELDS:
            raise ValueError(f"{name} cannot be swept in a continuation: the branch does "
                             "not depend on an initial state (give guess= instead)")
    switch = None if from_point is None else _from_point(from_point)
    if switch is not None and checked:
        raise ValueError("from_point switches one branch: give no axes with it")
    if guess is not None:
        guess = np.asarray(guess, dtype=float)
        if guess.shape != (2,) or not np.all(np.isfinite(guess)):
            raise ValueError(f"guess must be two finite numbers (x0 [m], v0 [m/s]), got "
                             f"{guess!r}")
    shape = tuple(len(a) for a in checked.values())
    combos = [dict(zip(checked, (float(checked[n][i]) for n, i in zip(checked, index))))
              for index in np.ndindex(*shape)] if checked else [{}]
    settings = BranchSettings(parameter, start, stop, step, max_points, order, tolerance)
    covered = [0] * len(combos)
    lock = threading.Lock()

    def report(k, part):
        with lock:
            covered[k] = max(covered[k], min(part, PROGRESS_STEPS))
            if progress is not None:
                progress(sum(covered), PROGRESS_STEPS * len(combos))

    def one(k):
        def on_point(p):
            report(k, int(PROGRESS_STEPS * abs(p - start) / abs(stop - start)))

        branch = _branch(Params(**(params | combos[k])), settings, guess, switch, on_point)
        report(k, PROGRESS_STEPS)
        return branch

    workers = whole_number("threads", threads, 1) if threads is not None else os.cpu_count() or 1
    before_kernels(strobe_map)
    with ThreadPoolExecutor(max_workers=min(workers, len(combos))) as pool:
        branches = list(pool.map(one, range(len(combos))))
    return _dataset(branches, checked, shape, params, settings)


class BranchSettings(NamedTuple):
    """What every branch of a continuation shares: the continued parameter and its
    interval, the largest step, the points at most, the order and the tolerance."""

    parameter: str
    start: float
    stop: float
    step: float
    max_points: int
    order: int
    tolerance: float


def _branch(params: Params, settings: BranchSettings, guess, switch,
            on_point=None) -> Branch:
    parameter, start, stop, step, max_points, order, tolerance = settings
    model = model_record(params)
    bounds = (min(start, stop), max(start, stop))
    if switch is not None:
        p, state, kind, order, along = switch
        first, direction, order = branch_switch(model, parameter, state, p, kind, order,
                                                tolerance, step, along)
        return trace(model, parameter, p, bounds, first, order, tolerance, step,
                     max_points, direction=direction, first_special=[kind],
                     on_point=on_point)
    model = model._replace(**{parameter: start})
    if guess is None:
        guess = warm_start(model, RESPONSE_START["x0"], RESPONSE_START["v0"],
                           ORBIT_DEFAULTS["warm_up"] * order)
    orbit = solve_orbit(model, guess, order, tolerance)
    return trace(model, parameter, start, bounds, orbit.image, order, tolerance, step,
                 max_points, on_point=on_point)


def _point_values(branches: list[Branch], parameter: str):
    """Each point's values as (branch, point) arrays, NaN (-1, "") past a branch's end:
    the floats, the multipliers, the flags stable and family, the special points and
    the corrector's iterations."""
    n_points = max(len(b.points) for b in branches)
    n_branches = len(branches)
    floats = {name: np.full((n_branches, n_points), np.nan) for name in
              (parameter, *ORBIT_METRICS, "orbit_x0", "orbit_v0", "family_shift_min",
               "family_shift_max")}
    iterations = np.full((n_branches, n_points), -1, dtype=np.int32)
    mu = np.full((n_branches, n_points, 2), np.nan, dtype=complex)
    flags = {name: np.full((n_branches, n_points), -1, dtype=np.int8)
             for name in ("stable", "family")}
    special = np.full((n_branches, n_points), "", dtype=object)
    for b, branch in enumerate(branches):
        tracer = branch.tracer
        for i, point in enumerate(branch.points):
            z, p = tracer.state(point.u)
            model = tracer.model_at(p)
            floats[parameter][b, i] = p
            for name, value in zip(ORBIT_METRICS, orbit_metrics(model, z, tracer.order)):
                floats[name][b, i] = value
            floats["orbit_x0"][b, i], floats["orbit_v0"][b, i] = z
            image = point.image
            mu[b, i] = floquet_multipliers(image.jac, image.det)
            flags["stable"][b, i] = is_stable(mu[b, i], point.family)
            flags["family"][b, i] = point.family
            if point.family:
                floats["family_shift_min"][b, i], floats["family_shift_max"][b, i] = \
                    family_range(model, image)
            special[b, i] = " ".join(point.special)
            iterations[b, i] = point.iterations
    return floats, mu, flags, special, iterations


def _dataset(branches: list[Branch], checked, shape, params,
             settings: BranchSettings) -> xr.Dataset:
    parameter = settings.parameter
    floats, mu, flags, special, iterations = _point_values(branches, parameter)
    n_points = mu.shape[1]
    dims = [*checked, "point"]

    def arrange(a):
        return a.reshape(*shape, n_points, *a.shape[2:])

    data: dict[str, Any] = {}
    for name, values in floats.items():
        data[name] = (dims, arrange(values), attrs(name))
    data["multiplier_real"] = ((*dims, "multiplier"), arrange(mu.real),
                               attrs("multiplier_real"))
    data["multiplier_imag"] = ((*dims, "multiplier"), arrange(mu.imag),
                               attrs("multiplier_imag"))
    for name, values in flags.items():
        # -1 past the branch's end, a value of its own rather than a fill value, so
        # that the flag reads back as the small integer it is
        data[name] = (dims, arrange(values), attrs(name) | {
            "flag_values": np.array([-1, 0, 1], dtype=np.int8),
            "flag_meanings": "past_the_branch_end no yes"})
    data["newton_iterations"] = (dims, arrange(iterations), attrs("newton_iterations", "branch"))
    data["special"] = (dims, arrange(special), attrs("special", "branch"))
    data["points"] = (list(checked), np.array([len(b.points) for b in branches],
                                              dtype=np.int32).reshape(shape),
                      attrs("points", "branch"))
    data["branch_end"] = (list(checked), np.array([b.end for b in branches],
                                                  dtype=object).reshape(shape),
                          attrs("branch_end", "branch"))
    coords: dict[str, Any] = {name: axis_coord(name, v) for name, v in checked.items()}
    coords["point"] = ("point", np.arange(n_points, dtype=np.int32), attrs("point", "branch"))
    coords["multiplier"] = ("multiplier", np.arange(2, dtype=np.int32), attrs("multiplier"))
    ds = xr.Dataset(data, coords=coords)
    for name in (*flags, "newton_iterations"):
        ds[name].encoding["_FillValue"] = None
    ds.attrs.update(global_attrs("branch"))
    ds.attrs.update({k: v for k, v in params.items() if k not in checked and k != parameter})
    ds.attrs.update(parameter=parameter, start=settings.start, stop=settings.stop,
                    step=settings.step, max_points=settings.max_points,
                    order=branches[0].tracer.order, tolerance=settings.tolerance,
                    swept=" ".join(checked),
                    method="pseudo-arclength continuation of the stroboscopic map's fixed "
                           "points, exact monodromy matrix",
                    units_of_parameters=units_summary(INPUTS))
    return ds
