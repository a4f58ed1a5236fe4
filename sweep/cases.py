"""The case table of a sweep or a response: its axes checked, its rows built.

A row holds the inputs of one case in the columns ``sweep._names.CASE_COLUMNS`` (the
model's parameters, then x0 and v0), the layout every kernel reads through
``_kernels.record.model_of``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._names import CASE_COLUMNS, INPUTS, MODEL_FIELDS, attrs
from .common import finite_float
from .model import Params

MODES = ("grid", "zip")


def check_axes(axes: Mapping[str, Any], fixed: dict[str, float], mode: str):
    """The swept axes as float arrays, every value checked with the fixed parameters
    ``fixed`` (ValueError naming the axis, the index and the rule)."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not isinstance(axes, Mapping) or not axes:
        raise ValueError("at least one swept axis is needed (a mapping name -> values)")
    checked = {}
    for name, values in axes.items():
        if name not in INPUTS:
            raise ValueError(f"unknown parameter {name!r}: sweepable are "
                             f"{', '.join(INPUTS)}")
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"axis {name} is not numeric: {values!r}") from None
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"axis {name} must be a non-empty 1-D list of numbers, got "
                             f"shape {arr.shape}")
        bad = np.flatnonzero(_violates(name, arr))
        if bad.size:  # the message of the first bad value, as the scalar rules give it
            i = int(bad[0])
            try:
                _check_value(name, arr[i], fixed)
            except ValueError as err:
                raise ValueError(f"{name}[{i}] = {arr[i]:g}: {err}") from None
        checked[name] = arr
    if mode == "zip":
        lengths = {len(a) for a in checked.values()}
        if len(lengths) != 1:
            raise ValueError("cases must be lists of equal length, got lengths "
                             + ", ".join(f"{k}: {len(a)}" for k, a in checked.items()))
    return checked


#: The lower bound of each parameter: (bound, whether the bound itself is allowed).
_LOWER = {name: (0.0, name != "m") for name in MODEL_FIELDS}


def _violates(name: str, arr: np.ndarray) -> np.ndarray:
    """Where values of the input ``name`` break a rule of ``Params`` (or, for x0 and v0,
    finiteness), on the whole axis at once."""
    bad = ~np.isfinite(arr)
    if name in _LOWER:
        bound, closed = _LOWER[name]
        bad |= (arr < bound) if closed else (arr <= bound)
    return bad


def _check_value(name: str, value: float, fixed: dict[str, float]) -> None:
    """The scalar rules for one value of the input ``name`` (ValueError with their
    message).  f0 and omega are checked together once the cases are known."""
    if name not in _LOWER:
        finite_float(name, value, INPUTS[name][0])
        return
    alone = {"omega": 1.0} if name == "f0" else {"f0": 0.0} if name == "omega" else {}
    Params(**{k: v for k, v in fixed.items() if k in MODEL_FIELDS} | alone | {name: value})


def fixed_params(params: Params | Mapping[str, float] | None, axes) -> Params:
    """The fixed parameters as Params.  A mapping that sets f0 but not omega, while
    omega is swept, is completed with omega's first positive value: the fixed omega is
    then never used, and f0 > 0 alone is no error."""
    if params is None:
        params = Params()
    if isinstance(params, Mapping):
        params = dict(params)
        if isinstance(axes, Mapping) and "omega" in axes and "omega" not in params:
            try:
                positive = [float(w) for w in np.ravel(axes["omega"]) if float(w) > 0.0]
            except (TypeError, ValueError):
                positive = []  # the axis check names the problem
            params["omega"] = positive[0] if positive else 0.0
        params = Params(**params)
    if not isinstance(params, Params):
        raise ValueError(f"params must be a Params or a mapping, got {type(params).__name__}")
    return params


def check_forcing(cases: np.ndarray) -> None:
    """Refuse a case table holding f0 > 0 with omega = 0 (a constant force)."""
    f0, omega = cases[:, CASE_COLUMNS.index("f0")], cases[:, CASE_COLUMNS.index("omega")]
    bad = np.flatnonzero((f0 > 0.0) & (omega == 0.0))
    if bad.size:
        raise ValueError(f"omega must be > 0 [rad/s] where f0 > 0: case {bad[0]} has f0 = "
                         f"{f0[bad[0]]:g}, omega = 0")


def case_table(fixed: dict[str, float], axes: dict[str, np.ndarray], mode: str):
    """Rows of every case: the product of the axes (``grid``, the last axis fastest) or
    the axes side by side (``zip``); inputs not swept take their ``fixed`` value."""
    if mode == "zip":
        n = len(next(iter(axes.values())))
        columns = {name: axes.get(name, np.full(n, fixed[name])) for name in CASE_COLUMNS}
    else:
        mesh = np.meshgrid(*axes.values(), indexing="ij")
        n = mesh[0].size
        swept = dict(zip(axes, (g.ravel() for g in mesh)))
        columns = {name: swept.get(name, np.full(n, fixed[name])) for name in CASE_COLUMNS}
    return np.ascontiguousarray(np.column_stack([columns[c] for c in CASE_COLUMNS]))


def worst_case(cases: np.ndarray) -> Params:
    """The case with the largest rate |lambda| (it sets rk4's stability bound)."""
    column = {name: cases[:, CASE_COLUMNS.index(name)] for name in ("m", "k1", "k2", "c")}
    rate = np.maximum(column["c"] / column["m"],
                      np.sqrt(np.maximum(column["k1"], column["k2"]) / column["m"]))
    row = cases[int(np.argmax(rate))]
    return Params(**{name: row[CASE_COLUMNS.index(name)] for name in MODEL_FIELDS})


def axis_coord(name: str, values, dim: str | None = None):
    """A coordinate of the swept input ``name`` with its CF attributes."""
    return (dim or name, values, attrs(name))
