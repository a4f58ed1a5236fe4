"""One run of the oscillator as an ``xarray.Dataset`` (``docs/design.md``, "File kinds")."""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from .._kernels.drive import DRIVERS, LOG_KIND, LOG_T, LOG_V, LOG_X
from .._kernels.record import FORCED_VIBRATION, FREE_VIBRATION, TimeGrid, is_free
from .._kernels.sampled import no_force
from .._names import EVENT_KINDS, HISTORY, PARAMETERS, RUN_DEFAULTS, TIME, TIME_ATTRS, \
    attrs, units_summary
from ..io.netcdf import global_attrs
from ..signals import signals_held
from ..io.terminal import raise_if_interrupted
from ..model import Params
from .checks import METHODS, before_kernels, check_time_grid, event_bound, \
    finite_float, model_record
from .metrics import cycle_dataset

#: Largest time history ``simulate`` stores by default [bytes] (x, v, a and time).
MAX_HISTORY_BYTES = 2 * 1024**3
#: Kinds of output: the whole time history, or only events and cycle metrics.
OUTPUTS = ("full", "events")


def run_kernel(params: Params, x0: float, v0: float, grid: TimeGrid, method_code: int,
               store: bool, max_maxima: int = 2**62, force: np.ndarray | None = None):
    """Call the driver kernel (``force``: a sampled force as (2, n) times and values, or
    None); returns (samples or None, event log, status, rest time, rest position, event
    limit hit)."""
    force = no_force() if force is None else force
    size = grid.n_out if store else 0
    forcing = FREE_VIBRATION if is_free(params.f0, force.shape[1]) else FORCED_VIBRATION
    driver = DRIVERS[method_code, forcing]
    before_kernels(driver)
    samples = (np.empty(size), np.empty(size), np.empty(size))
    model = model_record(params)
    # each segment of a sampled force may hold a stick, a release and two crossings
    limits = (event_bound(model, grid.t_end) + 4 * force.shape[1], max_maxima)
    # a signal's KeyboardInterrupt raised inside numba's dispatch can crash the process
    # (signal 11): it is delivered once the run is back
    with signals_held():
        ran = driver(model, float(x0), float(v0), grid, samples, limits, force)
    raise_if_interrupted()  # one that came while the driver compiled
    return (samples if store else None, ran.log[:, :ran.n_events].copy(), int(ran.status),
            float(ran.rest_time), float(ran.rest_position), bool(ran.event_limit_hit))


def simulate(params: Params, x0: float, v0: float = RUN_DEFAULTS["v0"],
             t_end: float = RUN_DEFAULTS["t_end"], dt: float = RUN_DEFAULTS["dt"],
             method: str = RUN_DEFAULTS["method"], output: str = "full",
             max_bytes: int = MAX_HISTORY_BYTES, force=None) -> xr.Dataset:
    """Simulate from (x0, v0) on the fixed grid t_k = k dt: free vibration, forced by
    f0 cos(omega t) when params.f0 > 0, or driven by a force given as samples.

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
    force : (array, array), optional
        A measured or designed force on the mass as samples (t_f [s], f [N]), linear
        between them; t_f strictly increasing and covering [0, t_end].  Each stretch
        between two samples is a force ramp, under which every region keeps its exact
        closed form; releases from a stick are where |Fs + f(t)| passes ffmax.  Exact
        stepper only, and not together with f0; the output then has the force ``f``
        on ``time``.

    Returns
    -------
    xarray.Dataset
        Variables ``x`` [m], ``v`` [m/s], ``a`` [m/s^2] on ``time`` [s] (``full``
        only); the event table ``event_time``, ``event_kind``, ``event_x``,
        ``event_v`` on ``event`` (the paper's points A, B, C, D are crossings and
        turns); per-cycle ``period``, ``amplitude``, ``x_max``, ``x_min`` on ``cycle``;
        ``n_cycles``, ``rest_time``, ``rest_position`` and ``status``; the parameters,
        stepper, dt and version as attributes (``docs/design.md``).
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a sweep.Params, got {type(params).__name__}")
    x0 = finite_float("x0", x0, "m")
    v0 = finite_float("v0", v0, "m/s")
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {OUTPUTS}, got {output!r}")
    grid = check_time_grid(params, t_end, dt, method)
    t_end, dt, n_out = grid.t_end, grid.dt, grid.n_out
    store = output == "full"
    size = 4 * 8 * n_out
    if store and size > max_bytes:
        raise ValueError(
            f"t_end / dt = {t_end:g} / {dt:g} gives {n_out:.3g} samples "
            f"({size / 1e9:.3g} GB for time, x, v and a), more than max_bytes = "
            f"{max_bytes / 1e9:.3g} GB; use output='events' (CLI: --events-only) for "
            "events and cycle metrics only, or a larger dt"
        )
    samples_f = no_force() if force is None else check_force(force, params, t_end, method)
    code = METHODS[method][0]
    samples, log, status, rest_t, rest_x, limit_hit = run_kernel(params, x0, v0, grid, code,
                                                                 store, force=samples_f)
    _check_finite(log, samples, params, x0, v0)
    if limit_hit:
        warnings.warn(
            f"the run was stopped at the event bound {event_bound(params, t_end)} "
            f"before t_end = {t_end} s (event chatter?)", RuntimeWarning, stacklevel=2)
    parts = [cycle_dataset(log, l=params.l, status=status, rest_time=rest_t,
                           rest_position=rest_x), _event_dataset(log)]
    if samples is not None:
        time = np.arange(n_out) * dt
        time[grid.n_regular:] = t_end
        parts.append(_history_dataset(time, *samples))
        if samples_f.shape[1]:
            parts.append(xr.Dataset({"f": (TIME, np.interp(time, *samples_f),
                                           attrs("f"))}))
    ds = xr.merge(parts, combine_attrs="override", join="exact", compat="no_conflicts")
    ds.attrs.update(global_attrs("simulation"))
    ds.attrs.update(run_attrs(params, t_end=t_end, dt=dt, method=method))
    ds.attrs.update(x0=x0, v0=v0, output=output, event_limit_hit=int(limit_hit))
    if samples_f.shape[1]:
        ds.attrs["forcing"] = (f"a sampled force: {samples_f.shape[1]} samples from t = "
                               f"{samples_f[0, 0]:g} to {samples_f[0, -1]:g} s, linear "
                               "between them")
    return ds


def _check_finite(log: np.ndarray, samples, params: Params, x0: float, v0: float) -> None:
    """ValueError where the motion leaves double precision (an inf or NaN in the events
    or the samples): such values are out of the model's reach, and a file of them would
    say nothing."""
    values = [log[[LOG_T, LOG_X, LOG_V]]] + ([] if samples is None else list(samples))
    if all(np.isfinite(v).all() for v in values):
        return
    raise ValueError(
        f"the motion from x0 = {x0:g} m, v0 = {v0:g} m/s leaves double precision "
        f"(k1 = {params.k1:g}, k2 = {params.k2:g} N/m, m = {params.m:g} kg, f0 = "
        f"{params.f0:g} N): its displacement, velocity or acceleration overflows; scale "
        "the problem (units of mm or km, a smaller x0 or stiffness)")


def check_force(force, params: Params, t_end: float, method: str) -> np.ndarray:
    """A sampled force (t_f [s], f [N]) checked for ``simulate``: the (2, n) array the
    driver takes, or ValueError naming the problem."""
    try:
        t_f, f = force
        arr = np.array([np.asarray(t_f, dtype=float), np.asarray(f, dtype=float)])
    except (TypeError, ValueError):
        raise ValueError("force must be a pair (t_f, f) of 1-D arrays of one length [s], "
                         "[N]") from None
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise ValueError(f"force must be a pair (t_f, f) of 1-D arrays of one length, at "
                         f"least 2 samples; got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        row, i = np.argwhere(bad)[0]
        raise ValueError(f"force has a NaN or inf {'time' if row == 0 else 'value'} at "
                         f"sample {i}")
    steps = np.diff(arr[0])
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"the force's times must be strictly increasing: sample {i} (t = "
                         f"{arr[0, i]:g} s) is not after the one before")
    if arr[0, 0] > 0.0 or arr[0, -1] < t_end:
        raise ValueError(f"the force's samples span t = {arr[0, 0]:g} to {arr[0, -1]:g} s; "
                         f"they must cover the run, 0 to t_end = {t_end:g} s")
    if params.f0 != 0.0:
        raise ValueError("give either harmonic forcing (f0, omega) or a sampled force, "
                         "not both")
    if method != "exact":
        raise ValueError(f"a sampled force needs the exact stepper (method 'exact'), got "
                         f"{method!r}")
    return np.ascontiguousarray(arr)


def run_attrs(params: Params, *, t_end: float, dt: float, method: str) -> dict:
    """Attributes recording the fixed parameters and the run settings."""
    return params.as_dict() | dict(
        t_end=t_end, dt=dt, method=method,
        time_grid="t_k = k dt; t_end is the last sample when dt does not divide it",
        units_of_parameters=units_summary(PARAMETERS),
    )


def _history_dataset(time, x, v, a) -> xr.Dataset:
    data = {name: (TIME, values, attrs(name)) for name, values in zip(HISTORY, (x, v, a))}
    return xr.Dataset(data, coords={TIME: (TIME, time, TIME_ATTRS)})


def _event_dataset(log) -> xr.Dataset:
    kinds = np.array([EVENT_KINDS[int(k)] for k in log[LOG_KIND]], dtype=object)
    return xr.Dataset(
        {
            "event_time": ("event", log[LOG_T], attrs("event_time", "simulation")),
            "event_kind": ("event", kinds, attrs("event_kind", "simulation")),
            "event_x": ("event", log[LOG_X], attrs("event_x", "simulation")),
            "event_v": ("event", log[LOG_V], attrs("event_v", "simulation")),
        },
        coords={"event": ("event", np.arange(log.shape[1], dtype=np.int32),
                          attrs("event"))},
    )
