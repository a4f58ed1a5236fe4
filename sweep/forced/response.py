"""Forced response: resonance curves by continuation, up and down in omega
(``docs/forced-response.md``).

For each combination of the other swept inputs (a chain) the forcing frequency (or the
forcing amplitude f0) is stepped up through its axis and then back down; each step
starts from the steady state of the previous one, so the branches of a nonlinear
resonance are followed and its jumps and hysteresis appear where they exist. Chains are
independent and run in parallel; within a chain the steps are sequential by nature.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._kernels.record import V0, X0, SteadySettings
from .._kernels.steady import PERIOD_RATIO, continue_chains
from .._kernels.steady import steady_state as _steady_state
from .._names import CASE_COLUMNS, INPUTS, RESPONSE_DEFAULTS, RESPONSE_START, RUN_SUMMARY, \
    STEADY_OUTPUTS, attrs, units_summary
from ..batch.blocks import threads as _threads
from ..batch.cases import axis_coord, case_table, check_axes, check_forcing, fixed_params
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import before_kernels, finite_float, model_record, whole_number
from ..motion.simulation import simulate

DIRECTIONS = ("up", "down")
#: Axes that can be continued (the first axis of a response), in kernel order.
CONTINUED = ("omega", "f0")

Progress = Callable[[int, int], None]
#: Continuation steps per call of the kernel (the unit of progress and interruption).
STEPS_PER_BLOCK = 10


def frequency_response(axes: Mapping[str, Sequence[float]],
                       params: Params | Mapping[str, float] | None = None, *,
                       x0: float = RESPONSE_START["x0"], v0: float = RESPONSE_START["v0"],
                       transient: int = RESPONSE_DEFAULTS["transient"],
                       tolerance: float = RESPONSE_DEFAULTS["tolerance"],
                       max_periods: int = RESPONSE_DEFAULTS["max_periods"],
                       max_order: int = RESPONSE_DEFAULTS["max_order"],
                       poincare: int = RESPONSE_DEFAULTS["poincare"],
                       lyapunov: int = 0,
                       threads: int | None = None,
                       progress: Progress | None = None,
                       scheduler: Any = None, chunk: int = 1) -> xr.Dataset:
    """Steady-state response to f0 cos(omega t), omega (or f0) swept up and then down.

    Parameters
    ----------
    axes : mapping of str to 1-D array
        First the axis swept up and down by continuation: ``omega`` [rad/s] (> 0), or
        ``f0`` [N] (>= 0) at the fixed omega of ``params``; increasing.  Any other
        inputs (f0 or omega, l [m], c [N s/m], ffmax [N], k1, k2 [N/m], m [kg], x0 [m],
        v0 [m/s]) follow, in the order the Dataset's dimensions take; every combination
        of them is one chain, and chains run in parallel.
    params : Params or mapping, optional
        Fixed parameters, f0 [N] among them (the paper's first case where not given).
    x0, v0 : float
        State [m], [m/s] from which each chain starts at the first value of its axis.
    transient : int
        Forcing periods discarded at each step before the steady state is sought.
    tolerance : float
        A steady state of order p is accepted when the stroboscopic state (at t = n 2
        pi / omega) repeats the one p periods earlier to ``tolerance`` times the
        amplitude (times omega for v).
    max_periods : int
        Periods run at most at one step; past it the step reports no steady state:
        every output NaN but ``periods_run`` (the Poincare points are the last ones
        run).
    max_order : int
        Largest response period sought, in forcing periods (subharmonics up to it).
    poincare : int
        Stroboscopic samples kept per step (the bifurcation diagram's points).
    lyapunov : int
        With n > 0, the largest Lyapunov exponent at each step, from the exact tangent
        map over n forcing periods run on from the steady state reached (``lyapunov``);
        the tangent vector is carried along the chain, and the chain goes on from the
        steady state, so every other output is the same as without it.
    threads : int, optional
        Threads of the parallel kernel (all cores by default); results do not depend
        on it.
    progress : callable(done, total), optional
        Called after each block of continuation steps (``STEPS_PER_BLOCK``; on Dask
        after each task), with the steady states counted over every chain and both
        directions, as the Dataset holds them.
    scheduler : str or dask.distributed.Client, optional
        Run the chains on Dask (an address, ``"local"`` for a LocalCluster on loopback,
        or a Client), ``chunk`` chains per task; the Dataset equals the local run's.

    Returns
    -------
    xarray.Dataset
        On (the continued axis, other axes..., ``direction``): ``amplitude``, ``x_max``,
        ``x_min``, ``penetration_1``, ``penetration_2`` [m], ``period_ratio``,
        ``stick_fraction``, ``turns_per_period``, ``periods_run`` [1]; ``poincare_x``
        [m] and ``poincare_v`` [m/s] with an extra dimension ``strobe`` (oldest first;
        the p points of an orbit of order p, repeated); with ``lyapunov``,
        ``largest_lyapunov`` [1/s] (> 0: chaos; a settled orbit has ln |mu| / (p T) of
        its largest Floquet multiplier mu).  Global attribute
        ``kind = "response"``; attribute ``continued`` names the continued axis.
    """
    lead = next(iter(axes), None) if isinstance(axes, Mapping) else None
    if lead not in CONTINUED:
        raise ValueError("the first swept axis of a frequency response must be omega (or "
                         "f0), got " + (", ".join(axes) if isinstance(axes, Mapping) and axes
                                        else "none"))
    values = _continued_axis(lead, axes[lead])
    params = fixed_params(params, axes)
    settings, poincare = check_settings(transient, tolerance, max_periods, max_order,
                                         poincare)
    lyapunov = whole_number("lyapunov", lyapunov, 0, "forcing periods of the exponent")
    fixed = params.as_dict() | {"x0": finite_float("x0", x0, "m"),
                                "v0": finite_float("v0", v0, "m/s"), lead: values[-1]}
    others = {k: v for k, v in axes.items() if k != lead}
    if lead == "f0" and "omega" not in others and fixed["omega"] <= 0.0:
        raise ValueError("omega must be > 0 [rad/s] in params when f0 is the continued axis")
    if others:
        checked = check_axes(others, fixed, "grid")
        cases = case_table(fixed, checked, "grid")
    else:
        checked = {}
        cases = np.array([[fixed[name] for name in CASE_COLUMNS]], dtype=float)
    check_forcing(cases)
    if lead == "omega":
        f0 = cases[:, CASE_COLUMNS.index("f0")]
        if np.any(f0 <= 0.0):
            raise ValueError(f"a frequency response needs forcing: f0 must be > 0 [N], got "
                             f"f0 = {f0[np.argmax(f0 <= 0.0)]:g} (set f0 in [params], by "
                             "--f0, or as an axis)")
    steps = np.full((2, values.size), np.nan)  # (omega, f0) per step; NaN: the case's
    steps[CONTINUED.index(lead)] = values
    if scheduler is None:
        before_kernels(continue_chains)
        results = _continuation(cases, steps, settings, poincare, lyapunov, threads,
                                progress)
    else:
        from ..batch.distributed import map_blocks

        per_chain = 2 * values.size  # steady states of one chain, up and down

        def chains_done(done, total):
            if progress is not None:
                progress(done * per_chain, total * per_chain)

        parts = map_blocks(_continuation, cases, (steps, settings, poincare, lyapunov),
                           scheduler, chunk=whole_number("chunk", chunk, 1),
                           progress=chains_done)
        results = tuple(np.concatenate([part[j] for part in parts], axis=2)
                        for j in range(3))
    return _dataset(results, lead, values, checked, fixed,
                    settings._asdict() | {"continued": lead, "lyapunov": lyapunov})


def check_settings(transient, tolerance, max_periods, max_order,
                    poincare) -> tuple[SteadySettings, int]:
    """The checked settings of a steady-state search, and the number of Poincare
    points kept."""
    tolerance = finite_float("tolerance", tolerance, "1")
    if tolerance < 0.0:
        raise ValueError(f"tolerance must be >= 0, got {tolerance}")
    settings = SteadySettings(whole_number("transient", transient, 0),
                              whole_number("max_periods", max_periods, 1), tolerance,
                              whole_number("max_order", max_order, 1))
    return settings, whole_number("poincare", poincare, 0)


def steady_state(params: Params, x0: float = 0.0, v0: float = 0.0, *, dt: float = 1e-3,
                 transient: int = RESPONSE_DEFAULTS["transient"],
                 tolerance: float = RESPONSE_DEFAULTS["tolerance"],
                 max_periods: int = RESPONSE_DEFAULTS["max_periods"],
                 max_order: int = RESPONSE_DEFAULTS["max_order"],
                 poincare: int = RESPONSE_DEFAULTS["poincare"]) -> xr.Dataset:
    """Run a forced oscillator from (x0, v0) to its periodic steady state, and simulate
    one response period of it.

    Parameters
    ----------
    params : Params
        The oscillator with its forcing, f0 > 0 [N] and omega > 0 [rad/s].
    x0, v0 : float
        Initial state [m], [m/s] at t = 0 (forcing phase 0).
    dt : float
        Output step [s] of the simulated response period.
    transient, tolerance, max_periods, max_order, poincare
        As in ``frequency_response``.

    Returns
    -------
    xarray.Dataset
        The ``simulate`` Dataset (kind ``simulation``: x, v, a on time, events, cycle
        metrics) of one response period (``max_order`` forcing periods when no steady
        state was found), its time starting at the stroboscopic state reached, plus the
        steady-state results ``steady_amplitude``, ``steady_x_max``, ... (the outputs
        of ``frequency_response``, prefixed) and ``steady_poincare_x``,
        ``steady_poincare_v`` on ``strobe``, and the state at the start of the
        written period, ``orbit_x0`` [m], ``orbit_v0`` [m/s].  Attribute
        ``steady_found`` is 1 when an orbit was found; ``start_x0``, ``start_v0`` are
        the state given.
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a sweep.Params, got {type(params).__name__}")
    if params.f0 <= 0.0:
        raise ValueError(f"a steady state needs forcing: f0 must be > 0 [N], got {params.f0}")
    x0 = finite_float("x0", x0, "m")
    v0 = finite_float("v0", v0, "m/s")
    settings, poincare = check_settings(transient, tolerance, max_periods, max_order,
                                         poincare)
    out = np.full(len(STEADY_OUTPUTS), np.nan)
    strobe = np.full((2, poincare), np.nan)
    x, v, found = _steady_state(model_record(params), x0, v0, settings, out, strobe)
    periods = int(out[PERIOD_RATIO]) if found else settings.max_order
    ds = steady_dataset(params, x, v, periods, out, strobe, dt)
    ds.attrs.update(steady_found=int(found), start_x0=x0, start_v0=v0,
                    **settings._asdict())
    return ds


def steady_dataset(params: Params, x: float, v: float, periods: int, out: np.ndarray,
                   strobe: np.ndarray, dt: float) -> xr.Dataset:
    """The layout of a steady state: ``periods`` forcing periods simulated from (x [m],
    v [m/s]) at phase 0 (``orbit_x0``, ``orbit_v0``), with the outputs ``out``
    (``STEADY_OUTPUTS`` order) as ``steady_*`` and the stroboscopic points ``strobe``
    (2, n) on ``strobe``.  The orbit's metrics are the ``steady_*`` outputs: the cycle
    metrics of the simulated stretch (maxima counted within a period or two, a status
    of ``moving``) are left out, and so are the simulation's attributes x0 and v0."""
    ds = simulate(params, x, v, t_end=periods * 2 * np.pi / params.omega, dt=dt)
    ds = ds.drop_dims("cycle").drop_vars([name for name in RUN_SUMMARY if name in ds])
    for name in ("x0", "v0"):
        del ds.attrs[name]
    ds["orbit_x0"] = ((), x, attrs("orbit_x0"))
    ds["orbit_v0"] = ((), v, attrs("orbit_v0"))
    for j, name in enumerate(STEADY_OUTPUTS):
        ds[f"steady_{name}"] = ((), out[j], attrs(name))
    ds["steady_poincare_x"] = ("strobe", strobe[0], attrs("steady_poincare_x", "simulation"))
    ds["steady_poincare_v"] = ("strobe", strobe[1], attrs("steady_poincare_v", "simulation"))
    ds = ds.assign_coords(strobe=("strobe", np.arange(strobe.shape[1], dtype=np.int32),
                                  attrs("strobe")))
    ds.attrs["time_origin"] = "t = 0 at the stroboscopic state reached (phase 0)"
    return ds


def _continued_axis(name: str, values) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"axis {name} is not numeric: {values!r}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"axis {name} must be a non-empty 1-D list, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr) | (arr <= 0.0))
    if bad.size:
        allowed = "> 0 [rad/s]" if name == "omega" else "> 0 [N] (a response needs forcing)"
        raise ValueError(f"{name}[{bad[0]}] = {arr[bad[0]]:g}: {name} must be {allowed} "
                         "in a frequency response")
    if arr.size > 1 and np.any(np.diff(arr) <= 0.0):
        raise ValueError(f"{name} must increase along its axis (it is swept up, then down)")
    return arr


def _continuation(cases, steps, settings, poincare, lyapunov, threads=None, progress=None):
    """Every chain (row of ``cases``) through the steps up and then down: (out, strobe,
    largest exponent) of shapes (step, direction, chain, ...)."""
    n_chains, n_steps = cases.shape[0], steps.shape[1]
    out = np.full((n_steps, 2, n_chains, len(STEADY_OUTPUTS)), np.nan)
    strobe = np.full((n_steps, 2, n_chains, 2, poincare), np.nan)
    largest = np.full((n_steps, 2, n_chains), np.nan)
    state = np.ascontiguousarray(cases[:, [X0, V0]].T)
    tangent = np.zeros((2, n_chains))
    tangent[0] = 1.0
    with _threads(None if threads is None else whole_number("threads", threads, 1)):
        done, total = 0, 2 * n_steps * n_chains
        for d in range(2):
            order = np.arange(n_steps) if d == 0 else np.arange(n_steps - 1, -1, -1)
            for block in np.array_split(order, max(1, round(n_steps / STEPS_PER_BLOCK))):
                block_out = np.full((block.size, n_chains, len(STEADY_OUTPUTS)), np.nan)
                block_strobe = np.full((block.size, n_chains, 2, poincare), np.nan)
                block_largest = np.full((block.size, n_chains), np.nan)
                continue_chains(cases, np.ascontiguousarray(steps[:, block]), state,
                                settings, block_out, block_strobe,
                                (lyapunov, tangent, block_largest))
                out[block, d] = block_out
                strobe[block, d] = block_strobe
                largest[block, d] = block_largest
                done += block.size * n_chains
                if progress is not None:
                    progress(done, total)
    return out, strobe, largest


def _dataset(results, lead, values, others, fixed, settings) -> xr.Dataset:
    out, strobe, largest = results
    other_shape = [len(v) for v in others.values()]
    dims = [lead, *others, "direction"]

    def arrange(a):  # (step, direction, chain, ...) -> (step, others..., direction, ...)
        a = np.moveaxis(a, 1, 2)
        return a.reshape(values.size, *other_shape, 2, *a.shape[3:])

    steady = arrange(out)
    points = arrange(strobe)
    data = {name: (dims, steady[..., j], attrs(name))
            for j, name in enumerate(STEADY_OUTPUTS)}
    data["poincare_x"] = ((*dims, "strobe"), points[..., 0, :], attrs("poincare_x", "response"))
    data["poincare_v"] = ((*dims, "strobe"), points[..., 1, :], attrs("poincare_v", "response"))
    if settings["lyapunov"] > 0:
        data["largest_lyapunov"] = (dims, arrange(largest), attrs("largest_lyapunov",
                                                                   "response"))
    coords: dict[str, Any] = {lead: axis_coord(lead, values)}
    coords |= {name: axis_coord(name, v) for name, v in others.items()}
    coords["direction"] = ("direction", np.array(DIRECTIONS, dtype=object),
                           attrs("direction", "response"))
    coords["strobe"] = ("strobe", np.arange(points.shape[-1], dtype=np.int32),
                        attrs("strobe"))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs("response"))
    ds.attrs.update({k: v for k, v in fixed.items() if k not in others and k != lead})
    ds.attrs.update(settings)
    ds.attrs.update(
        swept=" ".join([lead, *others]), method="exact",
        continuation=f"{lead} up, then down; each step starts from the previous steady "
                     "state",
        units_of_parameters=units_summary(INPUTS),
    )
    return ds
