"""Checks of run settings shared by ``simulate`` and the sweep (like scipy's _ivp/common)."""

from __future__ import annotations

import math
import os
import sys

import numpy as np

from .._kernels.events import EXACT, RK4
from .._kernels.events import event_bound as _event_bound
from .._kernels.record import Model, TimeGrid, model_of
from .._names import METHOD_NAMES, MODEL_FIELDS
from ..model import Params

#: Steppers by name: kernel code and a one-line description.
METHODS: dict[str, tuple[int, str]] = {
    "exact": (EXACT, "closed-form solution of each region, events in closed form"),
    "rk4": (RK4, "classical Runge-Kutta 4 with located events"),
}
assert tuple(METHODS) == METHOD_NAMES

#: RK4's stability interval on the negative real axis is [-2.785, 0] and on the
#: imaginary axis [-2.828i, 2.828i]: dt times the largest rate must stay below both.
RK4_STABILITY_LIMIT = 2.785


def whole_number(name: str, value, least: int, meaning: str = "") -> int:
    """``value`` as an int >= ``least`` (a bool is not one), or ValueError naming
    ``name`` (and what it counts, ``meaning``)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        what = f" ({meaning})" if meaning else ""
        raise ValueError(f"{name} must be a whole number >= {least}{what}, got {value!r}")
    return int(value)


def finite_float(name: str, value, unit: str) -> float:
    """``value`` as a finite float, or ValueError naming ``name``."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a finite number [{unit}], got {value!r}")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number [{unit}], got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number [{unit}], got {value}")
    return value


def check_method(method: str) -> int:
    """Kernel code of the stepper ``method``."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    return METHODS[method][0]


def rk4_dt_bound(params: Params) -> float:
    """Largest stable dt [s] of the rk4 stepper for these parameters (inf if none)."""
    rate = params.largest_rate()
    return math.inf if rate == 0.0 else RK4_STABILITY_LIMIT / rate


def check_time_grid(params: Params, t_end, dt, method: str) -> TimeGrid:
    """Validate t_end [s] and dt [s] for ``method``; return the output grid.

    Samples are at k dt for k = 0 .. n_regular - 1, plus t_end itself when dt does not
    divide it (to within rounding): n_out samples in all (``sample_count``).
    """
    t_end = finite_float("t_end", t_end, "s")
    dt = finite_float("dt", dt, "s")
    if t_end < 0.0:
        raise ValueError(f"t_end must be >= 0 [s], got {t_end}")
    if dt <= 0.0:
        raise ValueError(f"dt must be > 0 [s], got {dt}")
    if t_end > 0.0 and dt > t_end:
        raise ValueError(f"dt must be <= t_end = {t_end} [s], got {dt}")
    code = check_method(method)
    if code == RK4:
        bound = rk4_dt_bound(params)
        if dt > bound:
            raise ValueError(
                f"dt = {dt} s is past the rk4 stability bound {bound:.6g} s "
                f"({RK4_STABILITY_LIMIT} / largest rate {params.largest_rate():.6g} 1/s, "
                "set by the stiffest spring or c/m); use a smaller dt or method='exact'"
            )
    n_regular = int(math.floor(t_end / dt * (1.0 + 4e-16))) + 1
    if (n_regular - 1) * dt > t_end:
        n_regular -= 1
    return TimeGrid(t_end, dt, n_regular, sample_count(t_end, dt, n_regular))


def sample_count(t_end: float, dt: float, n_regular: int) -> int:
    """Number of output samples: the regular ones, plus t_end when dt does not divide it.

    A last regular sample within 1e-9 dt of t_end counts as t_end (no near-duplicate).
    """
    return n_regular + (1 if t_end - (n_regular - 1) * dt > 1e-9 * dt else 0)


def case_row(params: Params, x0: float = 0.0, v0: float = 0.0) -> np.ndarray:
    """One row of the case table (columns ``sweep._names.CASE_COLUMNS``: the model's
    fields, then x0 and v0)."""
    return np.array([getattr(params, name) for name in MODEL_FIELDS] + [x0, v0], dtype=float)


def model_record(params: Params) -> Model:
    """The record the kernels take for ``params``, built as the sweep kernel builds it
    from a case row."""
    return model_of(case_row(params))


def event_bound(params: Params | Model, t_end: float) -> int:
    """Most events a run may log before it is stopped and flagged (``events.event_bound``)."""
    model = params if isinstance(params, Model) else model_record(params)
    return int(_event_bound(model, float(t_end)))


#: Called with no arguments before kernels that numba's cache on disk does not hold are
#: compiled (after the inputs are checked); the command line sets it to say so.
compile_notice = None


def notice_compiling(prog: str) -> None:
    """Have the API say on stderr, once, when it compiles kernels for the command
    ``prog`` (only when they are not cached yet, and only once it has checked the
    inputs); a command clears it when it ends (``compile_notice = None``)."""
    global compile_notice

    def notice() -> None:
        print(f"{prog}: compiling the numba kernels (the first run after an install; "
              "cached for later runs)", file=sys.stderr, flush=True)

    compile_notice = notice


def before_kernels(*kernels) -> None:
    """Give ``compile_notice`` once when any of these jitted functions is to be compiled
    (the first run after an install)."""
    global compile_notice
    if compile_notice is not None and not cached_on_disk(*kernels):
        notice, compile_notice = compile_notice, None
        notice()


def cached_on_disk(*kernels) -> bool:
    """Whether numba's cache on disk already holds compiled code of these jitted
    functions (False on the first run after an install, which compiles them)."""
    try:
        return all(os.path.exists(kernel._cache._cache_file._index_path)
                   for kernel in kernels)
    except AttributeError:  # a numba that keeps its cache elsewhere: nothing to say
        return True
