"""Basins of attraction of the forced motion: which attractor each start settles on, and
the share of starts each one takes (``docs/forced-response.md``, "Attractors and their
basins").

Every start on a grid of (x0, v0) at forcing phase 0 is run by the steady-state kernel
of the frequency response (the same test of a repeated stroboscopic state, in parallel,
block by block); each block's runs are grouped into attractors as it finishes
(``attractors.Grouper``), and each attractor is then solved as a periodic orbit by
shooting (``attractors.solved``), so that its points, its Floquet multipliers and its
stability are those of an orbit, not of a run's last periods: two groups that converge
to one orbit become one attractor.  With ``output`` the labels go to the file as the
blocks finish (``basins_file``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from .._kernels.record import V0, X0
from .._kernels.steady import AMPLITUDE, PERIOD_RATIO, PERIODS_RUN, X_MAX, X_MIN, \
    continue_chains
from .._names import BASINS_DEFAULTS, RESPONSE_DEFAULTS, STEADY_OUTPUTS, attrs
from ..batch.blocks import threads as _threads
from ..batch.cases import axis_coord, case_table, check_axes, fixed_params
from ..io.netcdf import global_attrs, open_file
from ..model import Params
from ..motion.checks import before_kernels, finite_float, whole_number
from .attractors import ORBIT_SAMPLES, Grouper, Settled, relabel, solved
from .response import check_settings

Progress = Callable[[int, int], None]
#: Starts per call of the kernel (the unit of progress and interruption).
STARTS_PER_BLOCK = 256


def basins(params: Params | Mapping[str, float], starts: Mapping[str, Sequence[float]], *,
           transient: int = RESPONSE_DEFAULTS["transient"],
           tolerance: float = RESPONSE_DEFAULTS["tolerance"],
           max_periods: int = RESPONSE_DEFAULTS["max_periods"],
           max_order: int = RESPONSE_DEFAULTS["max_order"],
           group_tolerance: float = BASINS_DEFAULTS["group_tolerance"],
           threads: int | None = None, progress: Progress | None = None,
           scheduler: Any = None, chunk: int = STARTS_PER_BLOCK,
           output: str | os.PathLike | None = None) -> xr.Dataset:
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
    output : path, optional
        Write the result to this netCDF file block by block as the starts finish (under
        a temporary name until complete: an interrupted run leaves no file), and return
        it opened lazily: memory holds the attractors, not the starts.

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
        the share of starts labelled -1.  Global attribute ``kind = "basins"``.  The
        same, with or without ``output``, locally or on Dask.
    """
    check_starts(starts)
    params = fixed_params(params, starts)
    if params.f0 <= 0.0:
        raise ValueError(f"basins need forcing: f0 must be > 0 [N], got {params.f0} (free "
                         "vibration settles at rest)")
    settings, _ = check_settings(transient, tolerance, max_periods, max_order, 0)
    group_tolerance = checked_group_tolerance(group_tolerance)
    fixed = params.as_dict() | {"x0": 0.0, "v0": 0.0}
    checked = check_axes(starts, fixed, "grid")
    cases = case_table(fixed, checked, "grid")
    chunk = whole_number("chunk", chunk, 1)
    file_attrs = (global_attrs("basins") | params.as_dict() | settings._asdict()
                  | {"group_tolerance": group_tolerance, "swept": " ".join(checked)})
    if output is None:
        sink = _InMemory(cases.shape[0])
    else:
        from .basins_file import BasinsWriter

        sink = BasinsWriter(output, _per_start(checked, None, None), file_attrs)
    try:
        grouper = Grouper(params.l, params.omega, group_tolerance)
        counts = np.zeros(0)
        for first, out, strobe, _ in settled_blocks(cases, settings, threads, progress,
                                                     scheduler, chunk):
            labels = grouper.add(settled_of(out, strobe))
            counts = np.bincount(labels[labels >= 0], minlength=len(grouper.kinds)) + \
                np.pad(counts, (0, len(grouper.kinds) - counts.size))
            sink.add(first, labels, out[:, PERIODS_RUN])
        found, final = solved(params, grouper, settings.max_order, curves=True)
        merged = np.bincount(final, weights=counts, minlength=len(found))
        attractors = _attractors(found, merged, cases.shape[0], settings.max_order, params.l)
        if output is None:
            ds = _per_start(checked, sink.labels(final), sink.periods).merge(attractors)
            ds.attrs = dict(file_attrs)
            return ds
        sink.finish(final, attractors)
    except BaseException:
        sink.abandon()
        raise
    return open_file(output)


def check_starts(starts) -> None:
    """Refuse starts that are not a mapping of exactly x0 and v0 to values."""
    names = list(starts) if isinstance(starts, Mapping) else []
    if sorted(names) != ["v0", "x0"]:
        raise ValueError("starts must be a mapping of exactly x0 [m] and v0 [m/s] to "
                         f"values, got {names or type(starts).__name__}")


def checked_group_tolerance(value) -> float:
    """The grouping tolerance as a float in (0, 1), or ValueError."""
    value = finite_float("group_tolerance", value, "1")
    if not 0.0 < value < 1.0:
        raise ValueError(f"group_tolerance must be in (0, 1), got {value:g}")
    return value


class _InMemory:
    """Where the labels and periods of the starts go without a file."""

    def __init__(self, n: int):
        self.provisional = np.full(n, -1, dtype=np.int64)
        self.periods = np.full(n, np.nan)

    def add(self, first: int, labels: np.ndarray, periods: np.ndarray) -> None:
        self.provisional[first:first + labels.size] = labels
        self.periods[first:first + labels.size] = periods

    def labels(self, final: np.ndarray) -> np.ndarray:
        return relabel(self.provisional, final)

    def abandon(self) -> None:
        pass


def settled_blocks(cases, settings, threads=None, progress=None, scheduler=None,
                   chunk=STARTS_PER_BLOCK) -> Iterator[tuple]:
    """Every start (row of ``cases``) run to its steady state, block by block in the
    order of the rows, locally or on Dask: (first row, outputs (n, ``STEADY_OUTPUTS``),
    stroboscopic points (n, 2, max_order), states reached (2, n)) of each block."""
    if scheduler is not None:
        from ..batch.distributed import map_blocks

        parts = map_blocks(_settle, cases, (settings,), scheduler, chunk=chunk,
                           progress=progress)
        first = 0
        for part in parts:
            yield (first, *part)
            first += part[0].shape[0]
        return
    before_kernels(continue_chains)
    with _threads(None if threads is None else whole_number("threads", threads, 1)):
        for first in range(0, cases.shape[0], chunk):
            part = _settle(cases[first:first + chunk], settings)
            yield (first, *part)
            if progress is not None:
                progress(first + part[0].shape[0], cases.shape[0])


def settle(cases, settings, threads=None, progress=None, scheduler=None,
           chunk=STARTS_PER_BLOCK):
    """``settled_blocks`` joined: the outputs, points and states of every start."""
    parts = [part[1:] for part in settled_blocks(cases, settings, threads, progress,
                                                 scheduler, chunk)]
    return tuple(np.concatenate([part[j] for part in parts], axis=-1 if j == 2 else 0)
                 for j in range(3))


def _settle(rows, settings):
    """One block of starts through the kernel."""
    state = np.ascontiguousarray(rows[:, [X0, V0]].T)
    out = np.full((1, rows.shape[0], len(STEADY_OUTPUTS)), np.nan)
    strobe = np.full((1, rows.shape[0], 2, settings.max_order), np.nan)
    steps = np.full((2, 1), np.nan)  # one step, at the case's own forcing
    continue_chains(rows, steps, state, settings, out, strobe,
                    (0, np.zeros((2, rows.shape[0])), np.zeros((1, 0))))
    return out[0], strobe[0], state


def settled_of(out: np.ndarray, strobe: np.ndarray) -> Settled:
    """The ``Settled`` record of the outputs and points of ``settle``."""
    order = np.nan_to_num(out[:, PERIOD_RATIO]).astype(np.int64)
    return Settled(order, strobe, out[:, X_MAX], out[:, X_MIN], out[:, AMPLITUDE])


def _per_start(starts, labels, periods_run) -> xr.Dataset:
    """The variables on the starts (``labels`` None: their layout only, no values)."""
    dims = list(starts)
    shape = [starts[name].size for name in dims]

    def values(a, dtype):
        return np.zeros(shape, dtype) if a is None else a.reshape(shape).astype(dtype)

    return xr.Dataset(
        {"basin": (dims, values(labels, np.int32), attrs("basin", "basins")),
         "periods_run": (dims, values(periods_run, float), attrs("periods_run"))},
        coords={name: axis_coord(name, starts[name]) for name in dims})


def _attractors(found, counts, n, max_order, l) -> xr.Dataset:
    """The variables on ``attractor``: the solved attractors with ``counts`` starts each
    of ``n``."""
    fraction = counts / n
    samples = max_order * ORBIT_SAMPLES + 1

    def per_attractor(key, dtype=float):
        return np.array([a[key] for a in found], dtype=dtype)

    def rows(key, row, width):  # (attractor, width): row ``row`` of each one's ``key``
        table = np.full((len(found), width), np.nan)
        for i, a in enumerate(found):
            table[i] = a[key][row]
        return table

    data = {
        "attractor_kind": ("attractor", per_attractor("kind", object)),
        "attractor_order": ("attractor", per_attractor("order", np.int32)),
        "attractor_amplitude": ("attractor", per_attractor("amplitude")),
        "attractor_poincare_x": (("attractor", "strobe"), rows("points", 0, max_order)),
        "attractor_poincare_v": (("attractor", "strobe"), rows("points", 1, max_order)),
        "attractor_orbit_x": (("attractor", "orbit_sample"), rows("curve", 0, samples)),
        "attractor_orbit_v": (("attractor", "orbit_sample"), rows("curve", 1, samples)),
        "attractor_impacts_1": ("attractor", (per_attractor("x_max") > l).astype(np.int8)),
        "attractor_impacts_2": ("attractor", (per_attractor("x_min") < 0.0).astype(np.int8)),
        "attractor_stable": ("attractor", per_attractor("stable", np.int8)),
        "attractor_lyapunov": ("attractor", per_attractor("lyapunov")),
        "basin_fraction": ("attractor", fraction),
        "basin_fraction_stderr": ("attractor", np.sqrt(fraction * (1.0 - fraction) / n)),
        "unresolved_fraction": ((), (n - float(counts.sum())) / n),
    }
    coords = {"attractor": ("attractor", np.arange(len(found), dtype=np.int32),
                            attrs("attractor")),
              "strobe": ("strobe", np.arange(max_order, dtype=np.int32), attrs("strobe")),
              "orbit_sample": ("orbit_sample", np.arange(samples, dtype=np.int32),
                               attrs("orbit_sample"))}
    return xr.Dataset({name: (*value, attrs(name, "basins")) for name, value in data.items()},
                      coords=coords)
