"""Parameter sweeps: thousands of cases in parallel into an xarray Dataset (GUIDE 3, 4, 7)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numba
import numpy as np
import xarray as xr

from ._kernels.events import EXACT
from ._kernels.grid import CASE_COLUMNS, N_PER_CYCLE, run_cases
from ._names import STATUSES
from .common import METHODS, check_time_grid, finite_float, sample_count
from .io import global_attrs
from .metrics import CYCLE_ATTRS, PER_CYCLE
from .model import PARAMETER_INFO, Params

#: Units and long names of every sweepable input.
INPUT_INFO = {name: PARAMETER_INFO[name] for name in CASE_COLUMNS[:8]} | {
    "x0": ("m", "initial displacement"),
    "v0": ("m/s", "initial velocity"),
}
#: Default cycle limit (``run.max_cycles`` in TOML).
DEFAULT_MAX_CYCLES = 100
#: Cases per chunk of a Dask task.  Locally, chunks adapt to about ``CHUNK_SECONDS`` of
#: work each (the unit of progress reports and of interruption).
DEFAULT_CHUNK = 2048
CHUNK_SECONDS = 0.25
_FIRST_CHUNK = 16
_MAX_CHUNK = 4096  # bounds the reused per-cycle work buffer (and its page faults)
MODES = ("grid", "zip")

Progress = Callable[[int, int], None]


def _check_axes(axes: Mapping[str, Any], fixed: dict[str, float], mode: str):
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not isinstance(axes, Mapping) or not axes:
        raise ValueError("at least one swept axis is needed (a mapping name -> values)")
    checked = {}
    for name, values in axes.items():
        if name not in INPUT_INFO:
            raise ValueError(f"unknown parameter {name!r}: sweepable are "
                             f"{', '.join(INPUT_INFO)}")
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"axis {name} is not numeric: {values!r}") from None
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"axis {name} must be a non-empty 1-D list of numbers, got "
                             f"shape {arr.shape}")
        for i, value in enumerate(arr):
            try:
                if name in ("x0", "v0"):
                    finite_float(name, value, INPUT_INFO[name][0])
                else:
                    # f0 and omega are checked together once the cases are known
                    alone = ({"omega": 1.0} if name == "f0" else
                             {"f0": 0.0} if name == "omega" else {})
                    Params(**{k: v for k, v in fixed.items() if k not in ("x0", "v0")}
                           | alone | {name: value})
            except ValueError as err:
                raise ValueError(f"{name}[{i}] = {value:g}: {err}") from None
        checked[name] = arr
    if mode == "zip":
        lengths = {len(a) for a in checked.values()}
        if len(lengths) != 1:
            raise ValueError("cases must be lists of equal length, got lengths "
                             + ", ".join(f"{k}: {len(a)}" for k, a in checked.items()))
    return checked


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


def _case_table(fixed: dict[str, float], axes: dict[str, np.ndarray], mode: str):
    if mode == "zip":
        n = len(next(iter(axes.values())))
        columns = {name: axes.get(name, np.full(n, fixed[name])) for name in CASE_COLUMNS}
    else:
        mesh = np.meshgrid(*axes.values(), indexing="ij")
        n = mesh[0].size
        swept = dict(zip(axes, (g.ravel() for g in mesh)))
        columns = {name: swept.get(name, np.full(n, fixed[name])) for name in CASE_COLUMNS}
    return np.ascontiguousarray(np.column_stack([columns[c] for c in CASE_COLUMNS]))


def _worst_case(cases: np.ndarray) -> Params:
    """The case with the largest rate |lambda| (it sets rk4's stability bound)."""
    m, k1, k2, c = cases[:, 0], cases[:, 1], cases[:, 2], cases[:, 4]
    rate = np.maximum(c / m, np.sqrt(np.maximum(k1, k2) / m))
    row = cases[int(np.argmax(rate))]
    return Params(**dict(zip(CASE_COLUMNS[:8], row[:8])))


def compute_chunk(cases: np.ndarray, settings: tuple,
                  work: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Run a block of cases through the parallel kernel; returns its summaries.

    ``settings`` is (t_end, dt, n_regular, n_out, method code, max_cycles).  This is the
    unit of work of the local run and of a Dask task alike.  The per-cycle outputs are
    filled in ``work`` (reused between blocks, so its pages are touched once) and
    returned trimmed to the cycles this block has: memory grows with cases times the
    cycles they have, never with the cycle limit or the steps.
    """
    t_end, dt, n_regular, n_out, method, max_cycles = settings
    n = cases.shape[0]
    if work is None or work.shape[1] < n or work.shape[2] != max_cycles:
        work = np.empty((N_PER_CYCLE, n, max_cycles))
    per_cycle = work[:, :n]
    out = {
        "n_cycles": np.empty(n, np.int64),
        "rest_time": np.empty(n),
        "rest_position": np.empty(n),
        "status": np.empty(n, np.int8),
        "event_limit_hit": np.empty(n, np.bool_),
    }
    run_cases(cases, t_end, dt, n_regular, n_out, method, max_cycles, per_cycle,
              out["n_cycles"], out["rest_time"], out["rest_position"], out["status"],
              out["event_limit_hit"])
    n_maxima = np.sum(~np.isnan(per_cycle[PER_CYCLE.index("x_max")]), axis=-1)
    out["per_cycle"] = per_cycle[:, :, : int(n_maxima.max(initial=0))].copy()
    return out


def _concatenate(parts: Sequence[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Join blocks in order, padding their per-cycle outputs with NaN to a common width."""
    width = max(1, max(p["per_cycle"].shape[2] for p in parts))
    joined = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]
              if key != "per_cycle"}
    per_cycle = np.full((N_PER_CYCLE, len(joined["n_cycles"]), width), np.nan)
    start = 0
    for p in parts:
        block = p["per_cycle"]
        per_cycle[:, start:start + block.shape[1], : block.shape[2]] = block
        start += block.shape[1]
    joined["per_cycle"] = per_cycle
    return joined


@contextlib.contextmanager
def _threads(n: int | None):
    if n is None:
        yield
        return
    if not 1 <= int(n) <= numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads must be between 1 and {numba.config.NUMBA_NUM_THREADS}, "
                         f"got {n}")
    previous = numba.get_num_threads()
    numba.set_num_threads(int(n))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def run_local(cases, settings, *, threads=None, chunk=None,
              progress: Progress | None = None):
    """All cases in this process, block by block (interruptible between blocks).

    With ``chunk`` None, a block holds about ``CHUNK_SECONDS`` of work: the first is
    small, the next ones are sized from the measured rate.
    """
    parts = []
    n = cases.shape[0]
    with _threads(threads):
        size = _FIRST_CHUNK * numba.get_num_threads() if chunk is None else chunk
        # one buffer for every block: blocks never exceed it (adaptive ones stop at
        # _MAX_CHUNK); only the part a block uses is ever touched
        largest = size if chunk is not None else max(size, _MAX_CHUNK)
        work = np.empty((N_PER_CYCLE, min(n, largest), settings[5]))
        start = 0
        if progress is not None:
            progress(0, n)
        while start < n:
            t0 = time.perf_counter()
            parts.append(compute_chunk(cases[start:start + size], settings, work))
            start += size
            if progress is not None:
                progress(min(start, n), n)
            if chunk is None:
                rate = size / max(time.perf_counter() - t0, 1e-6)
                # never shrink: the first block's time includes compiling the kernel
                size = int(min(max(rate * CHUNK_SECONDS, size), 4 * size, _MAX_CHUNK))
    return _concatenate(parts)


def run(axes: Mapping[str, Sequence[float]], params: Params | Mapping[str, float] | None = None,
        *, x0: float = 3.0, v0: float = 0.0, t_end: float = 30.0, dt: float = 1e-3,
        method: str = "exact", max_cycles: int = DEFAULT_MAX_CYCLES, mode: str = "grid",
        threads: int | None = None, chunk: int | None = None,
        progress: Progress | None = None, scheduler: Any = None) -> xr.Dataset:
    """Sweep the oscillator over a grid (or a list) of cases; keep cycle summaries only.

    Parameters
    ----------
    axes : mapping of str to 1-D array
        Swept inputs, any of m [kg], k1, k2 [N/m], l [m], c [N s/m], ffmax [N],
        f0 [N], omega [rad/s], x0 [m], v0 [m/s], in the order the Dataset's
        dimensions take.
    params : Params or mapping, optional
        Fixed parameters (the paper's first case where not given).
    x0, v0 : float
        Fixed initial state [m], [m/s] where not swept.
    t_end, dt : float
        End time and step [s].  The ``exact`` stepper goes from event to event (its
        error does not depend on dt); ``rk4`` takes fixed steps of dt.
    method : {"exact", "rk4"}
    max_cycles : int
        Cycle limit: a case stops counting after this many complete cycles.
    mode : {"grid", "zip"}
        ``grid``: the full product of the axes, one dimension per axis, in order;
        ``zip``: the axes are equal-length lists of cases, one dimension ``case``.
    threads : int, optional
        Threads of the parallel kernel (all cores by default).  Results do not depend
        on it.
    chunk : int, optional
        Cases per block (progress reports, interruption, Dask tasks); by default about
        0.25 s of work locally and ``DEFAULT_CHUNK`` cases on Dask.
    progress : callable(done, total), optional
        Called after each block.
    scheduler : str or dask.distributed.Client, optional
        Run the blocks on Dask: a scheduler address, ``"local"`` for a LocalCluster on
        loopback, or a Client.  The Dataset is identical to the local run.

    Returns
    -------
    xarray.Dataset
        Per-cycle ``period`` [s], ``amplitude``, ``x_max``, ``x_min``, per-spring
        ``penetration_1``, ``penetration_2`` [m] and ``impact_speed_1``,
        ``impact_speed_2`` [m/s] on (swept dims..., ``cycle``), NaN-padded; per case
        ``n_cycles``, ``rest_time``, ``rest_position``, ``status``; attributes for the
        fixed parameters and the run settings (GUIDE sections 3 and 4).
    """
    params = fixed_params(params, axes)
    fixed = params.as_dict() | {"x0": finite_float("x0", x0, "m"),
                                "v0": finite_float("v0", v0, "m/s")}
    if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) \
            or max_cycles < 1:
        raise ValueError(f"max_cycles must be a whole number >= 1, got {max_cycles!r}")
    if chunk is not None and (isinstance(chunk, bool) or
                              not isinstance(chunk, (int, np.integer)) or chunk < 1):
        raise ValueError(f"chunk must be a whole number >= 1, got {chunk!r}")
    checked = _check_axes(axes, fixed, mode)
    cases = _case_table(fixed, checked, mode)
    check_forcing(cases)
    t_end, dt, n_regular = check_time_grid(_worst_case(cases), t_end, dt, method)
    code = METHODS[method][0]
    settings = (t_end, dt, n_regular, sample_count(t_end, dt, n_regular), code,
                int(max_cycles))
    if scheduler is None:
        results = run_local(cases, settings, threads=threads, chunk=chunk, progress=progress)
    else:
        from .distributed import run_dask

        results = run_dask(cases, settings, scheduler, chunk=chunk or DEFAULT_CHUNK,
                           progress=progress)
    return _dataset(results, checked, fixed, mode, settings, method)


def _dataset(results, axes, fixed, mode, settings, method) -> xr.Dataset:
    t_end, dt, _, _, code, max_cycles = settings
    if mode == "zip":
        dims = ["case"]
        shape = [len(next(iter(axes.values())))]
        coords = {"case": ("case", np.arange(shape[0]), {"units": "1", "long_name": "case"})}
        coords |= {name: ("case", values, _input_attrs(name)) for name, values in axes.items()}
    else:
        dims = list(axes)
        shape = [len(v) for v in axes.values()]
        coords = {name: (name, values, _input_attrs(name)) for name, values in axes.items()}
    per_cycle = results["per_cycle"]
    n_slots = per_cycle.shape[2]
    per_cycle = per_cycle.reshape(N_PER_CYCLE, *shape, n_slots)
    coords["cycle"] = ("cycle", np.arange(n_slots),
                       {"units": "1", "long_name": "cycle index (counts the maxima)"})
    data = {name: ((*dims, "cycle"), per_cycle[j], CYCLE_ATTRS[name])
            for j, name in enumerate(PER_CYCLE)}
    status = np.array(STATUSES, dtype=object)[results["status"]].reshape(shape)
    data |= {
        "n_cycles": (dims, results["n_cycles"].reshape(shape), CYCLE_ATTRS["n_cycles"]),
        "rest_time": (dims, results["rest_time"].reshape(shape), CYCLE_ATTRS["rest_time"]),
        "rest_position": (dims, results["rest_position"].reshape(shape),
                          CYCLE_ATTRS["rest_position"]),
        "status": (dims, status, CYCLE_ATTRS["status"]),
        "event_limit_hit": (dims, results["event_limit_hit"].reshape(shape).astype(np.int8),
                            {"units": "1", "long_name": "1 where the run hit the event bound"}),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs("sweep"))
    ds.attrs.update({name: value for name, value in fixed.items() if name not in axes})
    ds.attrs.update(
        t_end=t_end, dt=dt, method=method, max_cycles=max_cycles, mode=mode,
        swept=" ".join(axes),
        stepping=("event to event (exact closed forms; no samples, error independent of dt)"
                  if code == EXACT else "fixed steps of dt with located events"),
        units_of_parameters="; ".join(f"{n} [{u}]" for n, (u, _) in INPUT_INFO.items()),
    )
    return ds


def _input_attrs(name: str) -> dict[str, str]:
    unit, long_name = INPUT_INFO[name]
    return {"units": unit, "long_name": long_name}
