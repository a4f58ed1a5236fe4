"""Curves of special points as Datasets: ``sweep.bifurcation_curve`` and the file kind
``curve`` (``docs/forced-response.md``, "Curves of special points").

The numerical method is in ``sweep.forced.curves``; this module checks the inputs, starts the
curve at a special point of a branch Dataset, follows it both ways from there within
[start, stop] and lays the points out on a dimension ``point``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._names import CURVE_KINDS, PARAMETERS, attrs, units_summary
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import finite_float, model_record, whole_number
from .branches import ORBIT_METRICS, orbit_metrics, point_of_one_branch
from .curves import CurvePoint, System, centred, may_take, trace_curve
from .orbits import Image, floquet_multipliers
from .tracer import scale_length

#: Points of a curve at most, by default.
MAX_POINTS = 2000
#: Steps across [start, stop] by default (the largest step in the second parameter).
STEPS = 100
#: Default tolerance: each point solves its equations to this (the map's residual over
#: the amplitude, the test function scaled).
TOLERANCE = 1e-11


def _start(branch: xr.Dataset, point) -> tuple[int, list[str]]:
    point = point_of_one_branch(branch, point, "point")
    return point, str(branch.special.values[point]).split()


def _kind(names: list[str], kind: str | None, point: int) -> str:
    if kind is None:
        kind = next((k for k in CURVE_KINDS if k in names), None)
        if kind is None:
            raise ValueError(f"point {point} is {' '.join(names) or 'an ordinary point'}: "
                             f"a curve starts at one of {', '.join(CURVE_KINDS)}")
    elif kind not in CURVE_KINDS:
        raise ValueError(f"kind must be one of {', '.join(CURVE_KINDS)}, got {kind!r}")
    elif kind not in names:
        raise ValueError(f"point {point} is not a {kind} (it is "
                         f"{' '.join(names) or 'an ordinary point'})")
    if kind.startswith("grazing") and "family_end" in names:
        raise ValueError(f"point {point} grazes as the end of a family, whose members "
                         "graze an edge wherever they fit in the gap (a region, not a "
                         "curve): follow its family_end")
    return kind


def special_points(branch: xr.Dataset, kind: str) -> list[int]:
    """The indices of a branch's points of ``kind`` (one of ``CURVE_KINDS``); ValueError when
    there are none."""
    if kind not in CURVE_KINDS:
        raise ValueError(f"kind must be one of {', '.join(CURVE_KINDS)}, got {kind!r}")
    found = [i for i, s in enumerate(branch.special.values.ravel()) if kind in str(s).split()]
    if not found:
        raise ValueError(f"the branch has no {kind} point")
    return found


def bifurcation_curve(branch: xr.Dataset, point: int, parameter: str, start: float,
                      stop: float, *, kind: str | None = None, step: float | None = None,
                      max_points: int = MAX_POINTS, tolerance: float = TOLERANCE
                      ) -> xr.Dataset:
    """Follow a special point of a branch (fold, period doubling, grazing of either
    edge, end of a family) as a second parameter varies: its locus in the plane of the
    branch's parameter and ``parameter``.

    Parameters
    ----------
    branch : xarray.Dataset
        One branch (``sweep.continuation``, or a ``sweep continue`` file).
    point : int
        Index of the special point on the branch.
    parameter : str
        The second parameter: one of m, k1, k2, l, c, ffmax, f0, and omega when the
        branch was continued in f0.
    start, stop : float
        The curve is followed from the point both ways until the second parameter
        leaves [start, stop] (in its units); the branch's value must lie inside.
    kind : str, optional
        Which special point of the point to follow (``sweep._names.CURVE_KINDS``); by default
        the first of them there.
    step : float, optional
        Largest change of ``parameter`` from one point to the next (|stop - start| /
        100 by default).
    max_points : int
        Points at most on each side of the starting point.
    tolerance : float
        Each point solves |P(z) - z| <= tolerance x the amplitude and its test
        function to the tolerance.

    Returns
    -------
    xarray.Dataset
        Kind ``curve`` on ``point``: the two parameters (named as they are), the orbit
        there (``orbit_x0`` [m], ``orbit_v0`` [m/s], ``amplitude``, ``x_max``,
        ``x_min``, ``penetration_1``, ``penetration_2`` [m], ``stick_fraction``),
        ``multiplier_real``, ``multiplier_imag``, ``special`` (the codimension-two points
        met: ``sweep._names.CURVE_POINTS``), ``points``, ``start_point`` (the index of
        the branch's point) and ``curve_end`` (why each end ended, "first last").
        Attribute ``curve`` is the kind of curve.
    """
    index, names = _start(branch, point)
    kind = _kind(names, kind, index)
    first_parameter = branch.attrs["parameter"]
    allowed = [p for p in PARAMETERS if p != first_parameter
               and (p != "omega" or first_parameter == "f0")]
    if parameter not in allowed:
        raise ValueError(f"parameter must be one of {', '.join(allowed)} (not the "
                         f"branch's own {first_parameter}), got {parameter!r}")
    unit = PARAMETERS[parameter][0]
    start = finite_float("start", start, unit)
    stop = finite_float("stop", stop, unit)
    lo, hi = min(start, stop), max(start, stop)
    if start == stop:
        raise ValueError(f"start and stop must differ, both are {start:g}")
    if not (may_take(parameter, lo) and may_take(parameter, hi)):
        raise ValueError(f"{parameter} cannot take values in [{lo:g}, {hi:g}] {unit}")
    # a branch picked from several (a [sweep] of other parameters) holds its value of
    # the swept one as a scalar coordinate
    params = {k: float(branch[k]) if k in branch.coords else float(branch.attrs[k])
              for k in PARAMETERS if k != first_parameter}
    params[first_parameter] = float(branch[first_parameter][index])
    p2 = params[parameter]
    if not lo <= p2 <= hi:
        raise ValueError(f"the branch has {parameter} = {p2:g} {unit}, outside "
                         f"[{lo:g}, {hi:g}]")
    step = (hi - lo) / STEPS if step is None else finite_float("step", step, unit)
    if not step > 0.0:
        raise ValueError(f"step must be > 0, got {step:g}")
    max_points = whole_number("max_points", max_points, 2)
    tolerance = finite_float("tolerance", tolerance, "1")
    if not tolerance > 0.0:
        raise ValueError(f"tolerance must be > 0, got {tolerance:g}")
    order = int(branch.attrs["order"])
    model = model_record(Params(**params))
    z = np.array([float(branch.orbit_x0[index]), float(branch.orbit_v0[index])])
    image = Image.of(model, z, order)
    length = scale_length(model, image)
    scale = np.array([length, length * model.omega, float(branch.attrs["step"]), step])
    system = System(model, kind, (first_parameter, parameter), order, scale, tolerance)
    u0 = np.array([*(z / scale[:2]), params[first_parameter] / scale[2], p2 / scale[3]])
    if kind == "family_end":
        u0 = centred(system, u0, image)
    along_p2 = np.array([0.0, 0.0, 0.0, 1.0])
    found = system.correct(u0, along_p2)  # onto the curve at the branch's p2
    if found is None:
        raise ValueError(f"point {index} does not solve the {kind} equations to "
                         f"{tolerance:g} (the branch's tolerance may be looser)")

    def limits(u):
        _, q1, q2 = system.state(u)
        return may_take(first_parameter, q1) and may_take(parameter, q2)

    bounds = (lo / step, hi / step)
    halves = []
    for direction in ((-1.0, 1.0) if lo < p2 < hi else ((1.0,) if p2 == lo else (-1.0,))):
        first = CurvePoint(found[0].copy(), found[1])
        halves.append(trace_curve(system, first, bounds, direction, max_points, limits))
    backward = halves[0][0][::-1] if len(halves) == 2 else []
    points = backward[:-1] + halves[-1][0] if backward else halves[-1][0]
    ends = [halves[0][1], halves[-1][1]] if len(halves) == 2 else ["start", halves[0][1]]
    return _dataset(system, points, len(backward) - 1 if backward else 0, ends, params,
                    (start, stop, step, tolerance))


def _dataset(system: System, points: list[CurvePoint], start_point: int,
             ends: Sequence[str], params: dict, settings) -> xr.Dataset:
    start, stop, step, tolerance = settings
    first_parameter, parameter = system.names
    n = len(points)
    floats = {name: np.full(n, np.nan) for name in
              (first_parameter, parameter, *ORBIT_METRICS, "orbit_x0", "orbit_v0")}
    mu = np.full((n, 2), np.nan, dtype=complex)
    special = np.full(n, "", dtype=object)
    for i, point in enumerate(points):
        z, q1, q2 = system.state(point.u)
        floats[first_parameter][i], floats[parameter][i] = q1, q2
        for name, value in zip(ORBIT_METRICS,
                               orbit_metrics(system.model_at(point.u), z, system.order)):
            floats[name][i] = value
        floats["orbit_x0"][i], floats["orbit_v0"][i] = z
        mu[i] = floquet_multipliers(point.image.jac, point.image.det)
        special[i] = " ".join(point.special)
    data: dict[str, Any] = {name: ("point", values, attrs(name))
                            for name, values in floats.items()}
    data["multiplier_real"] = (("point", "multiplier"), mu.real, attrs("multiplier_real"))
    data["multiplier_imag"] = (("point", "multiplier"), mu.imag, attrs("multiplier_imag"))
    data["special"] = ("point", special, attrs("special", "curve"))
    data["points"] = ((), np.int32(n), attrs("points", "curve"))
    data["start_point"] = ((), np.int32(start_point), attrs("start_point", "curve"))
    data["curve_end"] = ((), np.array(" ".join(ends), dtype=object),
                         attrs("curve_end", "curve"))
    coords = {"point": ("point", np.arange(n, dtype=np.int32), attrs("point", "curve")),
              "multiplier": ("multiplier", np.arange(2, dtype=np.int32),
                             attrs("multiplier"))}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs("curve"))
    ds.attrs.update({k: v for k, v in params.items() if k not in system.names})
    ds.attrs.update(curve=system.kind, parameters=f"{first_parameter} {parameter}",
                    start=start, stop=stop, step=step, order=system.order,
                    tolerance=tolerance,
                    method="pseudo-arclength continuation of an extended system of the "
                           "stroboscopic map (exact monodromy matrix, its derivatives by "
                           "central differences)",
                    units_of_parameters=units_summary(PARAMETERS))
    return ds


def curves_file(curves: Sequence[xr.Dataset]) -> xr.Dataset:
    """Several curves (of one pair of parameters) on a dimension ``curve``, NaN-padded
    where they differ in length; ``curve_kind`` says what each is."""
    n = max(int(c.points) for c in curves)
    padded = []
    for c in curves:
        c = c.reindex(point=np.arange(n, dtype=np.int32))
        c["special"] = c.special.fillna("")
        padded.append(c.drop_attrs(deep=False))
    ds = xr.concat(padded, dim="curve", data_vars="all")
    ds["curve_kind"] = ("curve", np.array([c.attrs["curve"] for c in curves], dtype=object),
                        attrs("curve_kind", "curve"))
    ds.coords["curve"] = ("curve", np.arange(len(curves), dtype=np.int32),
                          attrs("curve", "curve"))
    ds.attrs.update({k: v for k, v in curves[0].attrs.items() if k != "curve"})
    return ds
