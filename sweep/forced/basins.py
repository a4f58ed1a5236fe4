"""Basins of attraction of the forced motion: which attractor each start settles on, and
the share of starts each one takes (``docs/forced-response.md``, "Attractors and their
basins").

Every start on a grid of (x0, v0) at forcing phase 0 is run by the steady-state kernel
of the frequency response (the same test of a repeated stroboscopic state, in parallel,
block by block); the runs are grouped into attractors (``attractors.group``), and each
attractor is then solved as a periodic orbit by shooting, so that its points, its
Floquet multipliers and its stability are those of an orbit, not of a run's last
periods: two groups that converge to one orbit become one attractor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._kernels.record import V0, X0
from .._kernels.steady import (
    AMPLITUDE, PERIOD_RATIO, PERIODS_RUN, X_MAX, X_MIN, continue_chains, orbit_outputs,
)
from .._names import BASINS_DEFAULTS, RESPONSE_DEFAULTS, STEADY_OUTPUTS, TIME, attrs
from ..batch.blocks import threads as _threads
from ..batch.cases import axis_coord, case_table, check_axes, fixed_params
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import before_kernels, finite_float, model_record, whole_number
from ..motion.simulation import simulate
from .attractors import KINDS, Settled, group, kinds_of, same_orbit
from .orbits import NoConvergence, solve_orbit
from .response import check_settings

Progress = Callable[[int, int], None]
#: Starts per call of the kernel (the unit of progress and interruption).
STARTS_PER_BLOCK = 256
#: Two attractors whose orbits, solved by shooting, agree to this much of their
#: amplitude are one.
SAME_ORBIT = 1e-7
#: Samples of each attractor's orbit per forcing period (its x-v curve in the picture).
ORBIT_SAMPLES = 200


def basins(params: Params | Mapping[str, float], starts: Mapping[str, Sequence[float]], *,
           transient: int = RESPONSE_DEFAULTS["transient"],
           tolerance: float = RESPONSE_DEFAULTS["tolerance"],
           max_periods: int = RESPONSE_DEFAULTS["max_periods"],
           max_order: int = RESPONSE_DEFAULTS["max_order"],
           group_tolerance: float = BASINS_DEFAULTS["group_tolerance"],
           threads: int | None = None, progress: Progress | None = None,
           scheduler: Any = None, chunk: int = STARTS_PER_BLOCK) -> xr.Dataset:
    """The attractor each start (x0, v0) settles on, and each attractor's basin fraction.

    Parameters
    ----------
    params : Params or mapping
        The forced oscillator, f0 > 0 [N] and omega > 0 [rad/s].
    starts : mapping
        ``{"x0": values [m], "v0": values [m/s]}``: every combination is one start at
        forcing phase 0 (the Dataset's dimensions take the order given).
    transient, tolerance, max_periods, max_order
        As in ``frequency_response``: periods run before the test, the test's tolerance
        relative to the amplitude, the periods run at most and the highest order sought.
    group_tolerance : float
        Two runs reach the same attractor when their stroboscopic points agree to this
        much of the amplitude (x; v over omega), in some rotation; it must exceed how
        far a run's last periods stand from its orbit.
    threads, progress, scheduler, chunk
        As in ``frequency_response``; ``chunk`` starts per block (and per Dask task).

    Returns
    -------
    xarray.Dataset
        On (x0, v0): ``basin`` (int32: the label of the attractor reached, whose basin
        holds the start; -1 where no orbit of order <= max_order repeated within
        max_periods) and ``periods_run``.
        On ``attractor``: ``attractor_kind`` (orbit, family: never touches a spring, its
        members grouped whatever their shift; rest: stuck for good),
        ``attractor_order``, ``attractor_amplitude`` [m], ``attractor_poincare_x`` [m]
        and ``attractor_poincare_v`` [m/s] on ``strobe`` (the orbit's points, NaN past
        its order; a family's centred member), ``attractor_orbit_x`` [m] and
        ``attractor_orbit_v`` [m/s] on ``orbit_sample`` (the orbit over its p periods
        from phase 0, ``ORBIT_SAMPLES`` a period, NaN after), ``attractor_impacts_1`` and
        ``attractor_impacts_2`` (it enters spring 1, spring 2), ``attractor_stable``
        (1: both Floquet multipliers inside the unit circle, a family's 1 aside; 0: not;
        -1: shooting did not converge), ``attractor_lyapunov`` [1/s] (ln |mu| / (p T)
        of the largest multiplier), ``basin_fraction`` and ``basin_fraction_stderr``
        (binomial, sqrt(f (1 - f) / n) over the n starts).  ``unresolved_fraction`` is
        the share of starts labelled -1.  Global attribute ``kind = "basins"``.
    """
    names = list(starts) if isinstance(starts, Mapping) else []
    if sorted(names) != ["v0", "x0"]:
        raise ValueError("starts must be a mapping of exactly x0 [m] and v0 [m/s] to "
                         f"values, got {names or type(starts).__name__}")
    params = fixed_params(params, starts)
    if params.f0 <= 0.0:
        raise ValueError(f"basins need forcing: f0 must be > 0 [N], got {params.f0} (free "
                         "vibration settles at rest)")
    settings, _ = check_settings(transient, tolerance, max_periods, max_order, 0)
    group_tolerance = finite_float("group_tolerance", group_tolerance, "1")
    if not 0.0 < group_tolerance < 1.0:
        raise ValueError(f"group_tolerance must be in (0, 1), got {group_tolerance:g}")
    fixed = params.as_dict() | {"x0": 0.0, "v0": 0.0}
    checked = check_axes(starts, fixed, "grid")
    cases = case_table(fixed, checked, "grid")
    chunk = whole_number("chunk", chunk, 1)
    out, strobe, _ = settle(cases, settings, threads, progress, scheduler, chunk)
    settled = settled_of(out, strobe)
    labels = group(settled, params.l, params.omega, group_tolerance)
    found = solved(params, settled, labels, settings, curves=True)
    return _dataset(params, checked, labels, out[:, PERIODS_RUN], found,
                    settings._asdict() | {"group_tolerance": group_tolerance})


def settle(cases, settings, threads=None, progress=None, scheduler=None,
           chunk=STARTS_PER_BLOCK):
    """Every start (row of ``cases``) run to its steady state, locally or on Dask: the
    outputs (n, ``STEADY_OUTPUTS``), the stroboscopic points (n, 2, max_order) and the
    states reached (2, n)."""
    if scheduler is None:
        before_kernels(continue_chains)
        return _settle(cases, settings, threads, progress, chunk)
    from ..batch.distributed import map_blocks

    parts = map_blocks(_settle, cases, (settings,), scheduler, chunk=chunk,
                       progress=progress)
    return tuple(np.concatenate([part[j] for part in parts], axis=-1 if j == 2 else 0)
                 for j in range(3))


def _settle(cases, settings, threads=None, progress=None, chunk=STARTS_PER_BLOCK):
    n = cases.shape[0]
    out = np.full((n, len(STEADY_OUTPUTS)), np.nan)
    strobe = np.full((n, 2, settings.max_order), np.nan)
    state = np.ascontiguousarray(cases[:, [X0, V0]].T)
    steps = np.full((2, 1), np.nan)  # one step, at the case's own forcing
    with _threads(None if threads is None else whole_number("threads", threads, 1)):
        for first in range(0, n, chunk):
            rows = cases[first:first + chunk]
            block_state = np.ascontiguousarray(state[:, first:first + rows.shape[0]])
            block_out = np.full((1, rows.shape[0], len(STEADY_OUTPUTS)), np.nan)
            block_strobe = np.full((1, rows.shape[0], 2, settings.max_order), np.nan)
            continue_chains(rows, steps, block_state, settings, block_out, block_strobe,
                            (0, np.zeros((2, rows.shape[0])), np.zeros((1, 0))))
            out[first:first + rows.shape[0]] = block_out[0]
            strobe[first:first + rows.shape[0]] = block_strobe[0]
            state[:, first:first + rows.shape[0]] = block_state
            if progress is not None:
                progress(first + rows.shape[0], n)
    return out, strobe, state


def settled_of(out: np.ndarray, strobe: np.ndarray) -> Settled:
    """The ``Settled`` record of the outputs and points of ``settle``."""
    order = np.nan_to_num(out[:, PERIOD_RATIO]).astype(np.int64)
    return Settled(order, strobe, out[:, X_MAX], out[:, X_MIN], out[:, AMPLITUDE])


def solved(params: Params, settled: Settled, labels: np.ndarray, settings,
           curves: bool) -> list[dict]:
    """Each attractor solved by shooting from its first run's state, the attractors
    that converge to one orbit merged (``labels`` relabelled in place, 0, 1, ...); with
    ``curves``, each one's orbit sampled too."""
    model = model_record(params)
    kinds = kinds_of(settled, params.l)
    found: list[dict] = []
    for label in range(labels.max() + 1):
        members = np.flatnonzero(labels == label)
        first = members[0]
        kind, order = KINDS[kinds[first]], int(settled.order[first])
        attractor = _attractor(model, params, settled, first, kind, order, settings, curves)
        twin = next((i for i, other in enumerate(found) if _same(other, attractor,
                                                                 params.omega)), None)
        if twin is None:
            labels[members] = len(found)
            found.append(attractor)
        else:
            labels[members] = twin
    return found


def _attractor(model, params, settled, run, kind, order, settings, curves) -> dict:
    """One attractor from the state of run ``run``: shooting's orbit and multipliers (a
    run at rest as it is)."""
    x, v = settled.points[run, 0, 0], settled.points[run, 1, 0]
    stable, exponent = 1, 0.0
    if kind != "rest":
        try:
            orbit = solve_orbit(model, np.array([x, v]), order, 1e-12, 100)
        except NoConvergence:
            stable, exponent = -1, math.nan
        else:
            x, v = orbit.x0, orbit.v0
            stable = int(orbit.stable)
            # a run that ends on a family's member touching an edge is that family's
            kind = "family" if orbit.family else "orbit"
            exponent = (math.log(abs(orbit.multipliers[0])) * params.omega
                        / (2.0 * math.pi * order))
    out = np.full(len(STEADY_OUTPUTS), np.nan)
    strobe = np.empty((2, order))
    orbit_outputs(model, x, v, order, out, strobe)
    points = np.full((2, settings.max_order), np.nan)
    points[:, :order] = strobe
    curve = np.full((2, settings.max_order * ORBIT_SAMPLES + 1), np.nan)
    if curves:
        period = 2.0 * math.pi / params.omega
        run_of = simulate(params, x, v, t_end=order * period, dt=period / ORBIT_SAMPLES)
        curve[0, :run_of.sizes[TIME]] = run_of.x.values
        curve[1, :run_of.sizes[TIME]] = run_of.v.values
    return {"kind": kind, "order": order, "amplitude": out[AMPLITUDE], "points": points,
            "x_max": out[X_MAX], "x_min": out[X_MIN], "stable": stable,
            "lyapunov": exponent, "curve": curve}


def _same(a: dict, b: dict, omega: float) -> bool:
    """Whether two solved attractors are one orbit (a family: one shape)."""
    if a["kind"] != b["kind"] or a["order"] != b["order"]:
        return False
    if a["kind"] == "rest":
        return True

    def shape(d):  # x (less its least value for a family) and v / omega [m]
        pts = d["points"][:, :d["order"]] / np.array([[1.0], [omega]])
        return pts - np.array([[d["x_min"] if d["kind"] == "family" else 0.0], [0.0]])

    return same_orbit(shape(a), shape(b), SAME_ORBIT * max(a["amplitude"], b["amplitude"]))


def _dataset(params, starts, labels, periods_run, found, settings) -> xr.Dataset:
    dims = list(starts)
    shape = [starts[name].size for name in dims]
    n = labels.size
    counts = np.bincount(labels[labels >= 0], minlength=len(found)).astype(float)
    fraction = counts / n
    l = params.l
    samples = settings["max_order"] * ORBIT_SAMPLES + 1

    def per_attractor(key, dtype=float):
        return np.array([a[key] for a in found], dtype=dtype)

    def rows(key, row, width):  # (attractor, width): row ``row`` of each one's ``key``
        table = np.full((len(found), width), np.nan)
        for i, a in enumerate(found):
            table[i] = a[key][row]
        return table

    data = {
        "basin": (dims, labels.reshape(shape).astype(np.int32), attrs("basin", "basins")),
        "periods_run": (dims, periods_run.reshape(shape), attrs("periods_run")),
        "attractor_kind": ("attractor", per_attractor("kind", object),
                           attrs("attractor_kind", "basins")),
        "attractor_order": ("attractor", per_attractor("order", np.int32),
                            attrs("attractor_order", "basins")),
        "attractor_amplitude": ("attractor", per_attractor("amplitude"),
                                attrs("attractor_amplitude", "basins")),
        "attractor_poincare_x": (("attractor", "strobe"),
                                 rows("points", 0, settings["max_order"]),
                                 attrs("attractor_poincare_x", "basins")),
        "attractor_poincare_v": (("attractor", "strobe"),
                                 rows("points", 1, settings["max_order"]),
                                 attrs("attractor_poincare_v", "basins")),
        "attractor_orbit_x": (("attractor", "orbit_sample"),
                              rows("curve", 0, samples),
                              attrs("attractor_orbit_x", "basins")),
        "attractor_orbit_v": (("attractor", "orbit_sample"),
                              rows("curve", 1, samples),
                              attrs("attractor_orbit_v", "basins")),
        "attractor_impacts_1": ("attractor", (per_attractor("x_max") > l).astype(np.int8),
                                attrs("attractor_impacts_1", "basins")),
        "attractor_impacts_2": ("attractor", (per_attractor("x_min") < 0.0).astype(np.int8),
                                attrs("attractor_impacts_2", "basins")),
        "attractor_stable": ("attractor", per_attractor("stable", np.int8),
                             attrs("attractor_stable", "basins")),
        "attractor_lyapunov": ("attractor", per_attractor("lyapunov"),
                               attrs("attractor_lyapunov", "basins")),
        "basin_fraction": ("attractor", fraction, attrs("basin_fraction", "basins")),
        "basin_fraction_stderr": ("attractor", np.sqrt(fraction * (1.0 - fraction) / n),
                                  attrs("basin_fraction_stderr", "basins")),
        "unresolved_fraction": ((), float(np.mean(labels < 0)),
                                attrs("unresolved_fraction", "basins")),
    }
    coords = {name: axis_coord(name, starts[name]) for name in dims}
    coords["attractor"] = ("attractor", np.arange(len(found), dtype=np.int32),
                           attrs("attractor"))
    coords["strobe"] = ("strobe", np.arange(settings["max_order"], dtype=np.int32),
                        attrs("strobe"))
    coords["orbit_sample"] = ("orbit_sample", np.arange(samples, dtype=np.int32),
                              attrs("orbit_sample"))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs("basins"))
    ds.attrs.update(params.as_dict())
    ds.attrs.update(settings)
    ds.attrs["swept"] = " ".join(dims)
    return ds

