"""Sweep definitions in TOML (stdlib ``tomllib``) -> validated arguments of ``sweep.run``.

``DEFAULT_TOML`` below, the sweep ``sweep map`` runs without a file, shows the shape: a
``[params]`` table of fixed values, a ``[sweep]`` table of axes (a list, or ``{start,
stop, num}``) in the order the Dataset's dimensions take, a ``[run]`` table of settings.
A ``[cases]`` table of equal-length lists replaces ``[sweep]`` for a list of cases.

A frequency response (``sweep response``, kind ``"response"``) has the same shape, with
f0 in ``[params]``, omega the first axis of ``[sweep]`` (the one swept up and down; or
f0, with omega in ``[params]``) and the ``[run]`` keys of ``RESPONSE_RUN_KEYS``.

A continuation (``sweep continue``, kind ``"continue"``) has ``[params]`` without the
continued parameter (x0 and v0 there are a guess of the first orbit), a
``[continuation]`` table (``CONTINUATION_KEYS``), an optional ``[sweep]`` of other
parameters (one branch each) and the ``[run]`` keys of ``CONTINUE_RUN_KEYS``.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._names import DEFAULT_MAX_CYCLES, INPUTS

TABLES = ("params", "sweep", "cases", "run", "continuation", "curve")
RUN_KEYS = {"t_end": float, "dt": float, "method": str, "max_cycles": int, "threads": int,
            "compression": str}
RESPONSE_RUN_KEYS = {"transient": int, "tolerance": float, "max_periods": int,
                     "max_order": int, "poincare": int, "lyapunov": int, "threads": int}
CONTINUE_RUN_KEYS = {"tolerance": float, "threads": int}
BASINS_RUN_KEYS = {"transient": int, "tolerance": float, "max_periods": int,
                   "max_order": int, "group_tolerance": float, "threads": int}
#: Keys of the ``[continuation]`` table of ``sweep continue``.
CONTINUATION_KEYS = {"parameter": str, "start": float, "stop": float, "step": float,
                     "max_points": int, "order": int, "from_file": str, "from_point": int}
#: Keys of the ``[curve]`` table of ``sweep continue``: a special point of a branch file
#: (``point``, or every point of a ``kind``) followed in a second parameter.
CURVE_KEYS = {"from_file": str, "point": int, "kind": str, "parameter": str,
              "start": float, "stop": float, "step": float, "max_points": int}
KINDS = ("map", "response", "continue", "basins")


@dataclass
class SweepDefinition:
    """The arguments of ``sweep.run`` read from a sweep file."""

    params: dict[str, float] = field(default_factory=dict)
    axes: dict[str, np.ndarray] = field(default_factory=dict)
    mode: str = "grid"
    run: dict[str, Any] = field(default_factory=dict)
    kind: str = "map"
    continuation: dict[str, Any] = field(default_factory=dict)
    curve: dict[str, Any] = field(default_factory=dict)

    def run_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``sweep.run`` or, for kind ``"response"``,
        ``sweep.frequency_response`` (fixed x0 and v0 moved out of params)."""
        params = {k: v for k, v in self.params.items() if k not in ("x0", "v0")}
        state = {k: v for k, v in self.params.items() if k in ("x0", "v0")}
        if self.kind == "continue":
            kwargs = dict(params=params, **self.continuation, **self.run)
            if self.axes:
                kwargs["axes"] = self.axes
            if state:  # x0, v0 near the first orbit
                kwargs["guess"] = (state.get("x0", 0.0), state.get("v0", 0.0))
            return kwargs
        mode = {"mode": self.mode} if self.kind == "map" else {}
        return dict(axes=self.axes, params=params, **mode, **state, **self.run)


#: The built-in sweep of ``sweep map`` with no file: the paper's parameters, x0 and l.
DEFAULT_TOML = """
[params]                # fixed values; the paper's first case where not given
c = 0.3

[sweep]                 # swept axes, in this order: a list, or {start, stop, num}
x0 = {start = 1.5, stop = 5.0, num = 200}
l = [0.0, 0.5, 1.0, 2.0]

[run]
t_end = 30.0
dt = 1e-3
method = "exact"
max_cycles = 100
"""


#: The built-in frequency response of ``sweep response`` with no file: the paper's
#: springs with light damping and friction, for three clearances.
DEFAULT_RESPONSE_TOML = """
[params]
f0 = 1.0
c = 0.2
ffmax = 0.1

[sweep]
omega = {start = 0.5, stop = 4.0, num = 120}
l = [0.0, 0.5, 1.0]

[run]
transient = 20
tolerance = 1e-8
max_periods = 2000
"""


#: The built-in continuation of ``sweep continue`` with no file: the oscillator of the
#: built-in frequency response at l = 0.5, its resonance curve through both folds, from
#: high omega (where the orbit is small and unique) down.
DEFAULT_CONTINUE_TOML = """
[params]
f0 = 1.0
c = 0.2
ffmax = 0.1
l = 0.5

[continuation]
parameter = "omega"
start = 4.0
stop = 0.5
step = 0.0175

[run]
tolerance = 1e-12
"""


#: The built-in basins of ``sweep basins`` with no file: a clearance of 0.5 m between
#: springs of 4 and 8 N/m, forced at omega = 2.05 rad/s inside its jump region (folds at
#: 1.918 and 2.180 rad/s), where a large orbit that enters both springs, a family in the
#: gap and a period-2 orbit coexist.
DEFAULT_BASINS_TOML = """
[params]
k1 = 4.0
k2 = 8.0
l = 0.5
c = 0.2
ffmax = 0.1
f0 = 1.0
omega = 2.05

[sweep]
x0 = {start = -2.0, stop = 2.5, num = 61}
v0 = {start = -4.0, stop = 4.0, num = 61}

[run]
transient = 20
tolerance = 1e-8
max_periods = 2000
"""


def load(path: str | Path | None, kind: str = "map") -> SweepDefinition:
    """Read a sweep file (the built-in default of ``kind`` when ``path`` is None)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if path is None:
        default = {"map": DEFAULT_TOML, "response": DEFAULT_RESPONSE_TOML,
                   "continue": DEFAULT_CONTINUE_TOML, "basins": DEFAULT_BASINS_TOML}[kind]
        return parse(default, "the built-in default", kind)
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ValueError(f"cannot read sweep file {str(path)!r}: {err.strerror}") from None
    definition = parse(text, str(path), kind)
    # a file a definition names lies beside it, wherever the command runs
    for table in (definition.continuation, definition.curve):
        if "from_file" in table:
            table["from_file"] = str(path.parent / Path(table["from_file"]).expanduser())
    return definition


def parse(text: str, where: str = "<string>", kind: str = "map") -> SweepDefinition:
    """Parse and check a sweep definition of ``kind`` (``KINDS``); ValueError
    names what is wrong."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where} is not valid TOML: {err}") from None
    unknown = [k for k in doc if k not in TABLES]
    if unknown:
        raise ValueError(f"{where}: unknown table [{unknown[0]}]; allowed: "
                         + ", ".join(f"[{t}]" for t in TABLES))
    for table in TABLES:
        if table in doc and not isinstance(doc[table], dict):
            raise ValueError(f"{where}: [{table}] must be a table")
    if kind == "continue":
        return _parse_continuation(doc, where)
    if "continuation" in doc:
        raise ValueError(f"{where}: [continuation] belongs to `sweep continue`")
    if ("sweep" in doc) == ("cases" in doc):
        raise ValueError(f"{where}: give exactly one of [sweep] (a grid) or [cases] "
                         "(a list of cases)")
    definition = SweepDefinition(mode="zip" if "cases" in doc else "grid", kind=kind)
    run_keys = {"map": RUN_KEYS, "response": RESPONSE_RUN_KEYS,
                "basins": BASINS_RUN_KEYS}[kind]
    if kind == "basins" and ("cases" in doc or list(doc["sweep"]) not in (["x0", "v0"],
                                                                          ["v0", "x0"])):
        raise ValueError(f"{where}: the [sweep] of basins holds exactly x0 and v0, the "
                         "starts (the oscillator and its forcing go in [params])")
    if kind == "response":
        if "cases" in doc:
            raise ValueError(f"{where}: a frequency response takes [sweep], not [cases]")
        first = next(iter(doc["sweep"]), None)
        if first not in ("omega", "f0"):
            raise ValueError(f"{where}: the first axis of [sweep] must be omega (or f0), "
                             f"the one swept up and down, got {first or 'none'}")
    for name, value in doc.get("params", {}).items():
        _check_name(name, where, "params")
        definition.params[name] = _number(value, f"[params] {name}", where)
    for name, value in doc.get("sweep" if definition.mode == "grid" else "cases").items():
        table = "sweep" if definition.mode == "grid" else "cases"
        _check_name(name, where, table)
        definition.axes[name] = _axis(value, f"[{table}] {name}", where)
    both = [name for name in definition.params if name in definition.axes]
    if both:
        table = "sweep" if definition.mode == "grid" else "cases"
        raise ValueError(f"{where}: {both[0]} is set in both [params] and [{table}]; give it "
                         "in one of them (fixed, or swept)")
    for key, value in doc.get("run", {}).items():
        if key not in run_keys:
            raise ValueError(f"{where}: unknown key [run] {key}; allowed: "
                             + ", ".join(run_keys))
        definition.run[key] = _typed(value, run_keys[key], f"[run] {key}", where)
    if kind == "map":
        definition.run.setdefault("max_cycles", DEFAULT_MAX_CYCLES)
    return definition


def _parse_continuation(doc: dict, where: str) -> SweepDefinition:
    """A ``sweep continue`` file: [params], [continuation], optional [sweep] and [run];
    or [curve] and an optional [run]."""
    if "curve" in doc:
        return _parse_curve(doc, where)
    if "cases" in doc:
        raise ValueError(f"{where}: a continuation takes [sweep] (other parameters, one "
                         "branch each), not [cases]")
    if "continuation" not in doc:
        raise ValueError(f"{where}: a continuation needs a [continuation] table "
                         "(parameter, start, stop)")
    definition = SweepDefinition(kind="continue")
    for key, value in doc["continuation"].items():
        if key not in CONTINUATION_KEYS:
            raise ValueError(f"{where}: unknown key [continuation] {key}; allowed: "
                             + ", ".join(CONTINUATION_KEYS))
        definition.continuation[key] = _typed(value, CONTINUATION_KEYS[key],
                                              f"[continuation] {key}", where)
    missing = [k for k in ("start", "stop") if k not in definition.continuation]
    if missing:
        raise ValueError(f"{where}: [continuation] needs {' and '.join(missing)}")
    if ("from_point" in definition.continuation) != ("from_file" in definition.continuation):
        raise ValueError(f"{where}: [continuation] from_point and from_file go together "
                         "(a point of a branch file)")
    parameter = definition.continuation.get("parameter", "omega")
    if parameter not in ("omega", "f0"):
        raise ValueError(f"{where}: [continuation] parameter must be one of omega, f0 (the "
                         f"continued parameter), got {parameter!r}")
    for name, value in doc.get("params", {}).items():
        _check_name(name, where, "params")
        if name == parameter:
            raise ValueError(f"{where}: {name} is the continued parameter: give it in "
                             "[continuation] (start, stop), not in [params]")
        definition.params[name] = _number(value, f"[params] {name}", where)
    for name, value in doc.get("sweep", {}).items():
        _check_name(name, where, "sweep")
        if name == parameter:
            raise ValueError(f"{where}: {name} is the continued parameter: it cannot be "
                             "in [sweep]")
        if name in definition.params:
            raise ValueError(f"{where}: {name} is set in both [params] and [sweep]; give "
                             "it in one of them (fixed, or swept)")
        definition.axes[name] = _axis(value, f"[sweep] {name}", where)
    for key, value in doc.get("run", {}).items():
        if key not in CONTINUE_RUN_KEYS:
            raise ValueError(f"{where}: unknown key [run] {key}; allowed: "
                             + ", ".join(CONTINUE_RUN_KEYS))
        definition.run[key] = _typed(value, CONTINUE_RUN_KEYS[key], f"[run] {key}", where)
    return definition


def _check_name(name: str, where: str, table: str) -> None:
    if name not in INPUTS:
        raise ValueError(f"{where}: unknown parameter [{table}] {name}; allowed: "
                         + ", ".join(INPUTS))


def _number(value, what: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: {what} must be a number, got {value!r}")
    return float(value)


def _typed(value, kind, what: str, where: str):
    if kind is float:
        return _number(value, what, where)
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ValueError(f"{where}: {what} must be a whole number, got {value!r}")
    if kind is str and not isinstance(value, str):
        raise ValueError(f"{where}: {what} must be a string, got {value!r}")
    return value


def _axis(value, what: str, where: str) -> np.ndarray:
    if isinstance(value, dict):
        keys = set(value)
        if keys != {"start", "stop", "num"}:
            raise ValueError(f"{where}: {what} must be a list or {{start, stop, num}}, got "
                             f"keys {sorted(keys)}")
        start = _number(value["start"], f"{what}.start", where)
        stop = _number(value["stop"], f"{what}.stop", where)
        num = value["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ValueError(f"{where}: {what}.num must be a whole number >= 1, got {num!r}")
        return np.linspace(start, stop, num)
    if not isinstance(value, list):
        raise ValueError(f"{where}: {what} must be a list or {{start, stop, num}}, got "
                         f"{value!r}")
    if not value:
        raise ValueError(f"{where}: {what} is empty")
    return np.array([_number(v, f"{what}[{i}]", where) for i, v in enumerate(value)])


def _parse_curve(doc: dict, where: str) -> SweepDefinition:
    """A ``sweep continue`` file of curves: [curve] and an optional [run] (tolerance);
    the oscillator is the branch file's."""
    others = [t for t in ("params", "sweep", "continuation") if t in doc]
    if others:
        raise ValueError(f"{where}: [curve] takes the oscillator from its branch file: "
                         f"give no [{others[0]}] with it")
    definition = SweepDefinition(kind="continue")
    for key, value in doc["curve"].items():
        if key not in CURVE_KEYS:
            raise ValueError(f"{where}: unknown key [curve] {key}; allowed: "
                             + ", ".join(CURVE_KEYS))
        definition.curve[key] = _typed(value, CURVE_KEYS[key], f"[curve] {key}", where)
    missing = [k for k in ("from_file", "parameter", "start", "stop")
               if k not in definition.curve]
    if missing:
        raise ValueError(f"{where}: [curve] needs {', '.join(missing)}")
    if "point" not in definition.curve and "kind" not in definition.curve:
        raise ValueError(f"{where}: [curve] needs point (an index of the branch file) or "
                         "kind (every special point of that kind)")
    for key, value in doc.get("run", {}).items():
        if key != "tolerance":
            raise ValueError(f"{where}: unknown key [run] {key} with [curve]; allowed: "
                             "tolerance")
        definition.run[key] = _typed(value, float, f"[run] {key}", where)
    return definition
