"""The case table of a sweep or a response: its axes checked, its rows built.

A row holds the inputs of one case in the columns ``sweep._names.CASE_COLUMNS`` (the
model's parameters, then x0 and v0), the layout every kernel reads through
``_kernels.record.model_of``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._names import CASE_COLUMNS, INPUTS, MODEL_FIELDS, attrs
from ..model import Params
from ..motion.checks import finite_float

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


def check_forcing(cases) -> None:
    """Refuse cases (a row array or a ``CaseTable``) holding f0 > 0 with omega = 0 (a
    constant force); the message names the first such case."""
    table = cases if isinstance(cases, CaseTable) else None
    rows = table.reduced(("f0", "omega")) if table is not None else cases
    f0, omega = rows[:, CASE_COLUMNS.index("f0")], rows[:, CASE_COLUMNS.index("omega")]
    bad = np.flatnonzero((f0 > 0.0) & (omega == 0.0))
    if bad.size:
        first = int(bad[0]) if table is None or table.mode == "zip" else _case_index(
            table, rows[bad[0]])
        raise ValueError(f"omega must be > 0 [rad/s] where f0 > 0: case {first} has f0 = "
                         f"{f0[bad[0]]:g}, omega = 0")


def _case_index(table: "CaseTable", row: np.ndarray) -> int:
    """The first case of a product grid with the f0 and omega of ``row``."""
    index = [int(np.flatnonzero(values == row[CASE_COLUMNS.index(name)])[0])
             if name in ("f0", "omega") else 0 for name, values in table.axes.items()]
    return int(np.ravel_multi_index(index, table.shape))


class CaseTable:
    """The cases of a sweep, made block by block from its axes: the product of the axes
    (``grid``, the last axis fastest) or the axes side by side (``zip``); inputs not swept
    take their ``fixed`` value.  A product grid is never held whole."""

    def __init__(self, fixed: dict[str, float], axes: dict[str, np.ndarray], mode: str):
        self.fixed, self.axes, self.mode = fixed, axes, mode
        lengths = [len(a) for a in axes.values()]
        self.shape = tuple(lengths) if mode == "grid" else (lengths[0],)
        self.n = int(np.prod(self.shape))

    def rows(self, start: int, stop: int) -> np.ndarray:
        """Rows ``start`` to ``stop`` (columns ``sweep._names.CASE_COLUMNS``)."""
        stop = min(stop, self.n)
        if self.mode == "zip":
            swept = {name: values[start:stop] for name, values in self.axes.items()}
        else:
            index = np.unravel_index(np.arange(start, stop), self.shape)
            swept = {name: values[i] for (name, values), i in zip(self.axes.items(), index)}
        block = np.empty((stop - start, len(CASE_COLUMNS)))
        for j, name in enumerate(CASE_COLUMNS):
            block[:, j] = swept.get(name, self.fixed.get(name, 0.0))
        return block

    def reduced(self, names) -> np.ndarray:
        """Every combination of the values ``names`` take in the table (the others at
        their first values): what a check over those inputs alone needs to see."""
        if self.mode == "zip":
            return self.rows(0, self.n) if set(names) & set(self.axes) else self.rows(0, 1)
        kept = {n: (a if n in names else a[:1]) for n, a in self.axes.items()}
        return CaseTable(self.fixed, kept, "grid").rows(0, int(np.prod(
            [len(a) for a in kept.values()])))


def case_table(fixed: dict[str, float], axes: dict[str, np.ndarray], mode: str):
    """All rows of the cases at once (``CaseTable`` makes them block by block)."""
    table = CaseTable(fixed, axes, mode)
    return table.rows(0, table.n)


def worst_case(cases) -> Params:
    """The case with the largest rate |lambda| (it sets rk4's stability bound), of a
    row array or a ``CaseTable``."""
    if isinstance(cases, CaseTable):
        cases = cases.reduced(("m", "k1", "k2", "c"))
    column = {name: cases[:, CASE_COLUMNS.index(name)] for name in ("m", "k1", "k2", "c")}
    rate = np.maximum(column["c"] / column["m"],
                      np.sqrt(np.maximum(column["k1"], column["k2"]) / column["m"]))
    row = cases[int(np.argmax(rate))]
    return Params(**{name: row[CASE_COLUMNS.index(name)] for name in MODEL_FIELDS})


def axis_coord(name: str, values, dim: str | None = None):
    """A coordinate of the swept input ``name`` with its CF attributes."""
    return (dim or name, values, attrs(name))
