"""Amplitude-period maps from sweep Datasets (``docs/numerical-methods.md``, "Cycle metrics")."""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline, PchipInterpolator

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
    if low > high:
        return np.zeros(0)
    return np.linspace(low, high, num)


def _pooled(ds: xr.Dataset):
    pooled = [d for d in ("x0", "cycle") if d in ds["period"].dims]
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
    # a file written as the sweep went has max_cycles slots, NaN past the used ones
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
    coords = {MAP_DIM: (MAP_DIM, axis, MAP_AXIS_ATTRS)}
    coords |= {d: ds[d] for d in others if d in ds.coords}
    return xr.DataArray(
        result.reshape(len(axis), *other_shape), dims=(MAP_DIM, *others), coords=coords,
        name=MAP_VAR, attrs=MAP_ATTRS | {"interpolation": interpolation})


#: CF attributes of the map and its amplitude axis.
MAP_ATTRS = {"units": "s", "long_name": "period at a given amplitude, pooled over x0"}
MAP_AXIS_ATTRS = {"units": "m", "long_name": "amplitude (x_max - following x_min) / 2"}


def _one_curve(amp: np.ndarray, per: np.ndarray, axis: np.ndarray, interpolation: str):
    """Interpolate the pooled pairs (rows: cases along x0, columns: cycles)."""
    ok = np.isfinite(amp) & np.isfinite(per)
    out = np.full(len(axis), np.nan)
    if not ok.any():
        return out
    covered = np.zeros(len(axis), bool)
    for i in range(amp.shape[1]):
        col = amp[ok[:, i], i]
        if col.size:
            covered |= (axis >= col.min()) & (axis <= col.max())
    a, p = amp[ok], per[ok]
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
        values = PchipInterpolator(a, p, extrapolate=False)(axis)
    else:
        values = CubicSpline(a, p, extrapolate=False)(axis)
    out[covered] = values[covered]
    return out


def with_period_map(ds: xr.Dataset, amplitude: np.ndarray | None = None) -> xr.Dataset:
    """The sweep with its amplitude-period map added (``map_period`` on ``map_amplitude``),
    so that a file holds what its plot needs.  A list of cases (dimension ``case``) is
    returned as it is: its cases share no axis to pool along, and their per-cycle pairs
    are the map (``sweep.plot.period_amplitude`` draws them)."""
    if "case" in ds.dims:
        return ds
    return ds.assign({MAP_VAR: period_map(ds, amplitude)})


def append_period_map(path) -> None:
    """Add the amplitude-period map to a sweep file, computed from the file one slice at
    a time (``period_map``), with the encodings ``io.write_netcdf`` gives it."""
    import netCDF4

    with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
        if "case" in ds.dims:
            return
        pm = period_map(ds)
    with netCDF4.Dataset(path, "a") as nc:
        nc.createDimension(MAP_DIM, pm.sizes[MAP_DIM])
        axis = nc.createVariable(MAP_DIM, "f8", (MAP_DIM,))
        axis[:] = pm[MAP_DIM].values
        axis.setncatts(MAP_AXIS_ATTRS)
        var = nc.createVariable(MAP_VAR, "f8", pm.dims, fill_value=np.nan)
        var[:] = pm.values
        var.setncatts(pm.attrs)
