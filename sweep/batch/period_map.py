"""Amplitude-period maps from sweep Datasets (``docs/numerical-methods.md``, "Cycle metrics")."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .._names import PER_CYCLE, attrs

#: Name of the regular amplitude axis and of the map variable in a sweep file (they must
#: not clash with the per-cycle variable ``amplitude``).
MAP_DIM = "map_amplitude"
MAP_VAR = "map_period"
#: Points of the default amplitude axis.
DEFAULT_POINTS = 200
INTERPOLATIONS = ("pchip", "cubic", "linear")


def default_amplitude_axis(ds: xr.Dataset, num: int = DEFAULT_POINTS) -> np.ndarray:
    """A regular amplitude axis [m] over the range of the cycles that have a period
    (read one slice of the sweep at a time)."""
    low, high = np.inf, -np.inf
    for amp, per in _slices(ds):
        finite = amp[np.isfinite(amp) & np.isfinite(per)]
        if finite.size:
            low, high = min(low, finite.min()), max(high, finite.max())
    return _amplitude_axis(low, high, num)


def _amplitude_axis(low: float, high: float, num: int = DEFAULT_POINTS) -> np.ndarray:
    """``num`` amplitudes from ``low`` to ``high`` [m]; none when no cycle had a period
    (low > high)."""
    return np.zeros(0) if low > high else np.linspace(low, high, num)


#: The swept input the map pools over (with the cycles): free runs from rest are
#: autonomous, so cases that differ only in their start lie on one curve.
POOLED = "x0"


def _pooled(ds: xr.Dataset):
    pooled = [d for d in (POOLED, "cycle") if d in ds["period"].dims]
    others = [d for d in ds["period"].dims if d not in pooled]
    return pooled, others


#: Bytes of per-cycle data read at once when a map is computed from a file.
READ_BUDGET = 64 * 1024**2


def _slices(ds: xr.Dataset):
    """(amplitude, period) of each combination of the swept inputs other than x0, as
    (x0, cycle) arrays, in order.  They are read in groups along the last of those inputs,
    as many slices at a time as ``READ_BUDGET`` holds: a file's chunks run along the
    case order, so a slice alone touches every chunk of the pooled axis, and reading the
    slices one by one would decompress each chunk once per slice."""
    pooled, others = _pooled(ds)
    # older streamed files have max_cycles slots, NaN past the ones their attribute
    # cycle_slots_used counts
    slots = min(int(ds.attrs.get("cycle_slots_used", ds.sizes["cycle"])), ds.sizes["cycle"])

    def read(name, part):
        # select on the file's own axes, then transpose in memory: a lazy transpose
        # before the selection makes xarray index the file point by point
        part = part | {"cycle": slice(0, slots)}
        data = ds[name].isel(part).load()
        return data.transpose(*(d for d in (*others, *pooled) if d in data.dims)).values

    if not others:
        a = read("amplitude", {}).reshape(-1, slots)
        yield a, read("period", {}).reshape(a.shape)
        return
    outer, last = others[:-1], others[-1]
    slice_bytes = 8 * int(np.prod([ds.sizes[d] for d in pooled]))
    group = max(1, READ_BUDGET // (2 * slice_bytes))
    for index in np.ndindex(*(ds.sizes[d] for d in outer)):
        sel = dict(zip(outer, index))
        for start in range(0, ds.sizes[last], group):
            part = sel | {last: slice(start, start + group)}
            a_part, p_part = read("amplitude", part), read("period", part)
            for a, p in zip(a_part, p_part):
                a = a.reshape(-1, slots)
                yield a, p.reshape(a.shape)


def period_map(ds: xr.Dataset, amplitude: np.ndarray | None = None, *,
               interpolation: str = "pchip") -> xr.DataArray:
    """The period as a function of amplitude, pooled over ``x0``, on a regular axis.

    Free runs from rest are autonomous: every maximum restarts the motion a run started
    there would have, so the per-cycle (amplitude, period) pairs of all cases that
    differ only in x0 lie on one curve.  They are pooled along ``x0`` (and over the
    cycles), sorted by amplitude and interpolated onto ``amplitude``, keeping every
    other swept dimension.  The result is NaN outside the amplitudes the cases cover:
    the union over cycle index i of the range of amplitude[i] across x0.  The sweep is
    read one combination of the other inputs at a time, so a sweep opened lazily from
    its file is never loaded whole.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep (``sweep.run``) with per-cycle ``amplitude`` [m] and ``period`` [s].
    amplitude : 1-D array, optional
        The regular amplitude axis [m]; by default ``DEFAULT_POINTS`` points over the
        covered range.
    interpolation : {"pchip", "cubic", "linear"}
        Interpolant through the pooled points.  ``pchip`` (the default) keeps monotone
        stretches monotone and does not ring at the kinks that friction puts in the
        curve (where the cycle's next maximum becomes a stick).  Measured on the
        paper's undamped case (k1 = k2 = 4, l = 1, amplitudes 1.1 to 3.2 m, x0 axis over
        [1.5, 5] m): 250 x0 points give 4e-9 relative error against eq. 8, 500 give
        3e-10, 1000 give 3e-11 (``pchip`` and ``cubic`` alike); ``linear`` errs by
        h^2 |T''| / 8 and needs about 10^5 points for 1e-9.

    Returns
    -------
    xarray.DataArray
        ``map_period`` [s] on (``map_amplitude``, other swept dims...).
    """
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, got "
                         f"{interpolation!r}")
    for name in ("amplitude", "period"):
        if name not in ds or "cycle" not in ds[name].dims:
            raise ValueError(f"the Dataset has no per-cycle '{name}': not a sweep result")
    if "case" in ds.dims:
        raise ValueError("a list of cases (dimension 'case') has no axis to pool along: "
                         "its per-cycle pairs are the map (sweep.plot.period_amplitude "
                         "draws them)")
    axis = default_amplitude_axis(ds) if amplitude is None else np.asarray(amplitude, float)
    if axis.ndim != 1:
        raise ValueError("amplitude must be a 1-D array")
    _, others = _pooled(ds)
    other_shape = tuple(ds.sizes[d] for d in others)
    result = np.full((len(axis), int(np.prod(other_shape))), np.nan)
    for j, (amp, per) in enumerate(_slices(ds)):
        result[:, j] = _one_curve(amp, per, axis, interpolation)
    return _map_array(result, axis, others, other_shape,
                      {d: ds[d] for d in others if d in ds.coords}, interpolation)


def _map_array(result, axis, others, other_shape, coords, interpolation) -> xr.DataArray:
    """The map variable: ``result`` (amplitude, combination) on its axes."""
    coords = {MAP_DIM: (MAP_DIM, axis, MAP_AXIS_ATTRS)} | coords
    return xr.DataArray(
        result.reshape(len(axis), *other_shape), dims=(MAP_DIM, *others), coords=coords,
        name=MAP_VAR, attrs=MAP_ATTRS | {"interpolation": interpolation})


#: CF attributes of the map and its amplitude axis.
MAP_ATTRS = attrs(MAP_VAR, "sweep")
MAP_AXIS_ATTRS = attrs(MAP_DIM, "sweep")


def _one_curve(amp: np.ndarray, per: np.ndarray, axis: np.ndarray, interpolation: str):
    """Interpolate the pooled pairs of a slice (rows: cases along x0, columns: cycles)."""
    ok = np.isfinite(amp) & np.isfinite(per)
    return curve_from_pairs(amp[ok], per[ok], np.nonzero(ok)[1], axis, interpolation)


def curve_from_pairs(a: np.ndarray, p: np.ndarray, cycle: np.ndarray, axis: np.ndarray,
                     interpolation: str) -> np.ndarray:
    """The period on ``axis`` from the finite (amplitude ``a``, period ``p``) pairs of one
    combination, with the cycle index of each, in the order x0 first, then cycle.

    The curve is defined where the axis lies in the range of amplitude[i] over x0 for
    some cycle i; the pairs are sorted by amplitude (stably), pairs with one amplitude
    to rounding are averaged into one point, and the interpolant runs through them."""
    out = np.full(len(axis), np.nan)
    if a.size == 0:
        return out
    by_cycle = np.argsort(cycle, kind="stable")
    sorted_cycles = cycle[by_cycle]
    starts = np.flatnonzero(np.r_[True, sorted_cycles[1:] != sorted_cycles[:-1]])
    lows = np.minimum.reduceat(a[by_cycle], starts)
    highs = np.maximum.reduceat(a[by_cycle], starts)
    covered = ((axis[:, None] >= lows) & (axis[:, None] <= highs)).any(axis=1)
    order = np.argsort(a, kind="stable")
    a, p = a[order], p[order]
    # pairs with the same amplitude (to rounding) are the same point of the curve
    keep = np.concatenate(([True], np.diff(a) > 1e-12 * np.maximum(1.0, np.abs(a[1:]))))
    groups = np.cumsum(keep) - 1
    a = a[keep]
    p = np.bincount(groups, weights=p) / np.bincount(groups)
    if a.size == 1:
        out[covered & (axis == a[0])] = p[0]
        return out
    if interpolation == "linear" or a.size < 4:
        values = np.interp(axis, a, p)
    elif interpolation == "pchip":
        values = pchip(a, p, axis)
    else:
        from scipy.interpolate import CubicSpline  # only here: 0.3 s of start-up

        values = CubicSpline(a, p, extrapolate=False)(axis)
    out[covered] = values[covered]
    return out


def pchip(x: np.ndarray, y: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The monotone piecewise cubic Hermite interpolant through (x, y), x increasing
    (at least 2 points), evaluated at ``at``; NaN outside [x[0], x[-1]].

    The slopes are Fritsch and Butland's weighted harmonic means of the neighbouring
    secants (0 where they differ in sign or one is 0), with the three-point end slopes
    limited to keep the ends monotone: the interpolant of scipy's
    ``PchipInterpolator``, written here so that a map needs no ``scipy.interpolate``
    (most of a warm ``sweep map``'s import time beyond its libraries)."""
    h = np.diff(x)
    m = np.diff(y) / h
    d = np.empty_like(y)
    if x.size == 2:
        d[:] = m[0]
    else:
        w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
        flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0.0) | (m[:-1] == 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
            d[1:-1] = np.where(flat, 0.0, 1.0 / mean)
        d[0] = _end_slope(h[0], h[1], m[0], m[1])
        d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    out = np.full(at.shape, np.nan)
    inside = (at >= x[0]) & (at <= x[-1])
    i = np.clip(np.searchsorted(x, at[inside], side="right") - 1, 0, x.size - 2)
    t = at[inside] - x[i]
    c2 = (3.0 * m[i] - 2.0 * d[i] - d[i + 1]) / h[i]
    c3 = (d[i] + d[i + 1] - 2.0 * m[i]) / h[i] ** 2
    out[inside] = y[i] + t * (d[i] + t * (c2 + t * c3))
    return out


def _end_slope(h0, h1, m0, m1):
    """The slope at an end: three-point, set to 0 against the end secant's sign and
    capped at three times it where the secants differ in sign."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return d


def with_period_map(ds: xr.Dataset, amplitude: np.ndarray | None = None) -> xr.Dataset:
    """The sweep with its amplitude-period map added (``map_period`` on ``map_amplitude``),
    so that a file holds what its plot needs.  A list of cases (dimension ``case``) is
    returned as it is: its cases share no axis to pool along, and their per-cycle pairs
    are the map (``sweep.plot.period_amplitude`` draws them)."""
    if "case" in ds.dims:
        return ds
    return ds.assign({MAP_VAR: period_map(ds, amplitude)})


def write_map(nc, pm: xr.DataArray) -> None:
    """Write the map ``pm`` into the open netCDF4 Dataset ``nc``, with the encodings
    ``io.write_netcdf`` gives it (no fill value on the axis)."""
    nc.createDimension(MAP_DIM, pm.sizes[MAP_DIM])
    axis = nc.createVariable(MAP_DIM, "f8", (MAP_DIM,))
    axis[:] = pm[MAP_DIM].values
    axis.setncatts(MAP_AXIS_ATTRS)
    var = nc.createVariable(MAP_VAR, "f8", pm.dims, fill_value=np.nan)
    var[:] = pm.values
    var.setncatts(pm.attrs)


#: Bytes of (amplitude, period) pairs that a streamed sweep keeps in memory to build its
#: map from the blocks as they arrive (about 4.8 M cycles); past them the pairs go to
#: scratch files by groups of combinations, each read back alone at the end, so that
#: memory stays bounded at any size.
PAIR_BUDGET = 128 * 1024**2
#: Groups of combinations the pairs are spilled into, at most.
SPILL_GROUPS = 256
#: One pair as kept: the row of the case table, the cycle, amplitude [m], period [s].
PAIR = np.dtype([("row", np.int64), ("cycle", np.int32), ("a", np.float64),
                 ("p", np.float64)])
_PERIOD, _AMPLITUDE = (tuple(PER_CYCLE).index(n) for n in ("period", "amplitude"))


class MapBuilder:
    """The amplitude-period map of a sweep built from its blocks as they arrive (in any
    order), equal to ``period_map`` of the whole sweep.

    Each block (``add``) leaves only its finite (amplitude, period) pairs with their row
    and cycle; the map (``result``) gathers each combination of the other swept inputs
    in the grid's order (x0, then cycle) and interpolates it as ``period_map`` does.
    Past ``budget`` bytes the pairs are written to unnamed scratch files in ``scratch``
    by groups of combinations, and each group is read back alone.

    Parameters
    ----------
    dims, shape : sequence
        The sweep's dimensions (``x0`` among them or not) and their sizes.
    coords : mapping
        Coordinates of the dimensions, name -> (dim, values, attrs).
    scratch : path, optional
        Folder of the scratch files (the system's temporary folder by default).
    """

    def __init__(self, dims, shape, coords, scratch=None, budget: int = PAIR_BUDGET):
        self.shape = tuple(int(n) for n in shape)
        self.others = [i for i, d in enumerate(dims) if d != POOLED]
        self.other_dims = [dims[i] for i in self.others]
        self.other_shape = tuple(self.shape[i] for i in self.others)
        self.n_combinations = int(np.prod(self.other_shape))
        self.coords = {d: coords[d] for d in self.other_dims if d in coords}
        self.scratch, self.budget = scratch, budget
        self.kept: list[np.ndarray] = []
        self.nbytes = 0
        self.spilled: list | None = None
        self.per_group = -(-self.n_combinations // SPILL_GROUPS)
        self.low, self.high = np.inf, -np.inf

    def _combination(self, rows: np.ndarray) -> np.ndarray:
        if not self.others:
            return np.zeros(rows.size, np.int64)
        index = np.unravel_index(rows, self.shape)
        return np.ravel_multi_index([index[i] for i in self.others], self.other_shape)

    def add(self, start: int, per_cycle: np.ndarray) -> None:
        """Keep the pairs of the block of rows from ``start`` (per-cycle outputs of shape
        (len(PER_CYCLE), rows, slots))."""
        amp, per = per_cycle[_AMPLITUDE], per_cycle[_PERIOD]
        ok = np.isfinite(amp) & np.isfinite(per)
        rows, cycle = np.nonzero(ok)
        pairs = np.empty(rows.size, PAIR)
        pairs["row"], pairs["cycle"], pairs["a"], pairs["p"] = start + rows, cycle, \
            amp[ok], per[ok]
        if pairs.size:
            self.low = min(self.low, pairs["a"].min())
            self.high = max(self.high, pairs["a"].max())
        if self.spilled is not None:
            self._spill(pairs)
            return
        self.kept.append(pairs)
        self.nbytes += pairs.nbytes
        if self.nbytes > self.budget:
            import tempfile

            groups = -(-self.n_combinations // self.per_group)
            self.spilled = [tempfile.TemporaryFile(dir=self.scratch, buffering=2**16)
                            for _ in range(groups)]
            kept, self.kept = self.kept, []
            for part in kept:
                self._spill(part)

    def _spill(self, pairs: np.ndarray) -> None:
        group = self._combination(pairs["row"]) // self.per_group
        order = np.argsort(group, kind="stable")
        pairs, group = pairs[order], group[order]
        bounds = np.searchsorted(group, np.arange(len(self.spilled) + 1))
        for g in np.flatnonzero(np.diff(bounds)):
            self.spilled[g].write(pairs[bounds[g]:bounds[g + 1]].tobytes())

    def _groups(self):
        if self.spilled is None:
            yield np.concatenate(self.kept) if self.kept else np.empty(0, PAIR)
            self.kept = []
            return
        for handle in self.spilled:
            handle.flush()
            handle.seek(0)
            yield np.frombuffer(handle.read(), PAIR)
            handle.close()
        self.spilled = None

    def result(self, interpolation: str = "pchip") -> xr.DataArray:
        """The map on the default amplitude axis (``default_amplitude_axis``)."""
        axis = _amplitude_axis(self.low, self.high)
        result = np.full((len(axis), self.n_combinations), np.nan)
        for pairs in self._groups():
            if not pairs.size:  # no cycle of these combinations has a period
                continue
            rows = pairs["row"]
            if rows.size > 1 and np.any(rows[1:] < rows[:-1]):  # blocks out of order
                # stable: a row's pairs come from one block, in the order of its cycles
                pairs = pairs[np.argsort(rows, kind="stable")]
            combination = self._combination(pairs["row"])
            # the grid's order within each combination (x0, then the cycle) kept by a
            # stable sort, a radix sort where the combinations fit in 16 bits
            key = (combination.astype(np.uint16) if self.n_combinations <= 2**16
                   else combination)
            order = np.argsort(key, kind="stable")
            pairs, combination = pairs[order], combination[order]
            starts = np.flatnonzero(np.r_[True, combination[1:] != combination[:-1]])
            for lo, hi in zip(starts, np.r_[starts[1:], combination.size]):
                part = pairs[lo:hi]
                result[:, combination[lo]] = curve_from_pairs(
                    part["a"], part["p"], part["cycle"], axis, interpolation)
        return _map_array(result, axis, self.other_dims, self.other_shape, self.coords,
                          interpolation)

    def close(self) -> None:
        """Drop the pairs (and their scratch files)."""
        for handle in self.spilled or ():
            handle.close()
        self.spilled, self.kept = None, []
