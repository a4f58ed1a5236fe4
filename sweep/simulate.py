"""One run of the oscillator as an ``xarray.Dataset`` (GUIDE sections 2 to 4)."""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from ._kernels.drive import run_exact, run_rk4
from ._kernels.events import RK4
from ._names import EVENT_KINDS
from .common import METHODS, check_time_grid, event_bound, finite_float, sample_count
from .io import global_attrs
from .metrics import cycle_dataset
from .model import PARAMETER_INFO, Params

#: Largest time history ``simulate`` stores by default [bytes] (x, v, a and time).
MAX_HISTORY_BYTES = 2 * 1024**3
#: Kinds of output: the whole time history, or only events and cycle metrics.
OUTPUTS = ("full", "events")


def run_kernel(params: Params, x0: float, v0: float, t_end: float, dt: float,
               n_regular: int, n_out: int, method_code: int, store: bool,
               max_maxima: int = 2**62):
    """Call a driver kernel; returns (samples or None, events, status, rest, flag)."""
    size = n_out if store else 0
    xs, vs, acc = np.empty(size), np.empty(size), np.empty(size)
    p = params
    common = (p.m, p.k1, p.k2, p.l, p.c, p.ffmax, p.f0, p.omega, x0, v0, t_end, dt,
              n_regular)
    limits = (event_bound(params, t_end), max_maxima)
    if method_code == RK4:
        out = run_rk4(*common, n_out, xs, vs, acc, *limits)
    else:
        out = run_exact(*common, xs, vs, acc, *limits)
    log, n_ev, status, rest_t, rest_x, limit_hit = out
    ev_t, ev_kind, ev_x, ev_v, ev_dir = (row[:n_ev].copy() for row in log)
    events = (ev_t, ev_kind.astype(np.int8), ev_x, ev_v, ev_dir.astype(np.int8))
    samples = (xs, vs, acc) if store else None
    return samples, events, int(status), float(rest_t), float(rest_x), bool(limit_hit)


def simulate(params: Params, x0: float, v0: float = 0.0, t_end: float = 30.0,
             dt: float = 1e-3, method: str = "exact", output: str = "full",
             max_bytes: int = MAX_HISTORY_BYTES) -> xr.Dataset:
    """Simulate from (x0, v0) on the fixed grid t_k = k dt: free vibration, or forced
    by f0 cos(omega t) when params.f0 > 0.

    Parameters
    ----------
    params : Params
        The oscillator (m [kg], k1, k2 [N/m], l [m], c [N s/m], ffmax [N]) and its
        forcing (f0 [N], omega [rad/s]).
    x0 : float
        Initial displacement [m].
    v0 : float
        Initial velocity [m/s].
    t_end : float
        End time [s], >= 0.  When dt does not divide it, t_end is the last sample.
    dt : float
        Output step [s], 0 < dt <= t_end.  The ``exact`` stepper's error does not
        depend on it; ``rk4`` steps by it and refuses a dt past its stability bound.
    method : {"exact", "rk4"}
        Stepper: closed form per region (default) or classical Runge-Kutta 4, both
        with located events (x = 0, x = l, v = 0, the release from a stick under
        forcing) and the stick rule.
    output : {"full", "events"}
        ``full`` stores x, v, a at every sample; ``events`` only the located events
        and the cycle metrics (any t_end, memory independent of t_end / dt).
    max_bytes : int
        A full history larger than this is refused, with its size in the message.

    Returns
    -------
    xarray.Dataset
        Variables ``x`` [m], ``v`` [m/s], ``a`` [m/s^2] on ``time`` [s] (``full``
        only); the event table ``event_time``, ``event_kind``, ``event_x``,
        ``event_v`` on ``event`` (the paper's points A, B, C, D are crossings and
        turns); per-cycle ``period``, ``amplitude``, ``x_max``, ``x_min`` on ``cycle``;
        ``n_cycles``, ``rest_time``, ``rest_position`` and ``status``; the parameters,
        stepper, dt and version as attributes (GUIDE section 4).
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a sweep.Params, got {type(params).__name__}")
    x0 = finite_float("x0", x0, "m")
    v0 = finite_float("v0", v0, "m/s")
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {OUTPUTS}, got {output!r}")
    t_end, dt, n_regular = check_time_grid(params, t_end, dt, method)
    n_out = sample_count(t_end, dt, n_regular)
    store = output == "full"
    size = 4 * 8 * n_out
    if store and size > max_bytes:
        raise ValueError(
            f"t_end / dt = {t_end:g} / {dt:g} gives {n_out:.3g} samples "
            f"({size / 1e9:.3g} GB for time, x, v and a), more than max_bytes = "
            f"{max_bytes / 1e9:.3g} GB; use output='events' (CLI: --events-only) for "
            "events and cycle metrics only, or a larger dt"
        )
    code = METHODS[method][0]
    samples, events, status, rest_t, rest_x, limit_hit = run_kernel(
        params, x0, v0, t_end, dt, n_regular, n_out, code, store)
    if limit_hit:
        warnings.warn(
            f"the run was stopped at the event bound {event_bound(params, t_end)} "
            f"before t_end = {t_end} s (event chatter?)", RuntimeWarning, stacklevel=2)
    parts = [cycle_dataset(*events, l=params.l, status=status, rest_time=rest_t,
                           rest_position=rest_x), _event_dataset(*events)]
    if samples is not None:
        time = np.arange(n_out) * dt
        time[n_regular:] = t_end
        parts.append(_history_dataset(time, *samples))
    ds = xr.merge(parts, combine_attrs="override", join="exact", compat="no_conflicts")
    ds.attrs.update(global_attrs("simulation"))
    ds.attrs.update(run_attrs(params, t_end=t_end, dt=dt, method=method))
    ds.attrs.update(x0=x0, v0=v0, output=output, event_limit_hit=int(limit_hit))
    return ds


def run_attrs(params: Params, *, t_end: float, dt: float, method: str) -> dict:
    """Attributes recording the fixed parameters and the run settings."""
    attrs = {name: value for name, value in params.as_dict().items()}
    attrs.update(
        t_end=t_end, dt=dt, method=method,
        time_grid="t_k = k dt; t_end is the last sample when dt does not divide it",
        units_of_parameters="; ".join(f"{n} [{u}]" for n, (u, _) in PARAMETER_INFO.items()),
    )
    return attrs


def _history_dataset(time, x, v, a) -> xr.Dataset:
    return xr.Dataset(
        {
            "x": ("time", x, {"units": "m", "long_name": "displacement"}),
            "v": ("time", v, {"units": "m/s", "long_name": "velocity"}),
            "a": ("time", a, {"units": "m/s2", "long_name": "acceleration"}),
        },
        coords={"time": ("time", time, {"units": "s", "long_name": "time"})},
    )


def _event_dataset(ev_t, ev_kind, ev_x, ev_v, ev_dir) -> xr.Dataset:
    kinds = np.array([EVENT_KINDS[k] for k in ev_kind], dtype=object)
    return xr.Dataset(
        {
            "event_time": ("event", ev_t, {"units": "s", "long_name": "time of event"}),
            "event_kind": ("event", kinds, {
                "units": "1", "long_name": "kind of event",
                "flag_meanings": " ".join(EVENT_KINDS)}),
            "event_x": ("event", ev_x, {"units": "m", "long_name": "displacement at event"}),
            "event_v": ("event", ev_v, {"units": "m/s", "long_name": "velocity at event"}),
        },
        coords={"event": ("event", np.arange(len(ev_t)),
                          {"units": "1", "long_name": "event index"})},
    )
