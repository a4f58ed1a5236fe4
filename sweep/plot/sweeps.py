"""Pictures of sweep files (``sweep.run``): the period against the amplitude, one line
per value of a swept parameter with the paper's Eq. (8) beside them
(``period_amplitude``), and the period as a colour map over the amplitude and a swept
parameter (``period_image``)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from .._names import label as _label
from .._names import unit as _unit
from ..batch.period_map import MAP_DIM, MAP_VAR, period_map
from ..model import undamped_period
from .axes import line_axis, line_colours, new_axes, slice_of, swept, title, value_range


#: What the dashed lines of a period map are, in words a reader without the paper
#: follows.
EQ8 = "closed form, no damping (paper's eq. 8)"


def period_amplitude(ds: xr.Dataset, ax=None, *, along: str | None = None, eq8: bool = True,
                     against: str | None = None, sel: Mapping[str, float] | None = None):
    """Period against amplitude, one line per value of ``along`` (a swept parameter).

    A product grid uses the file's ``map_period`` when present (otherwise
    ``sweep.period_map``) and draws the paper's eq. 8 dashed for the undamped,
    frictionless lines; many lines get a colour bar instead of a legend.  A list of cases
    (``case`` dimension), ``along`` x0 (which the map pools) or ``against`` an input (the
    x axis an input instead of the amplitude) draws every cycle of every case as a point,
    coloured by ``along``.  ``sel`` picks one value (the nearest) of dimensions the
    picture does not show; the others are taken at their first value, and the title
    says which.
    """
    ax = new_axes(ax)
    inputs = swept(ds)
    if along is not None and along not in inputs:
        raise ValueError(f"along must be one of the swept inputs {inputs}, got {along!r}")
    if against is not None and against not in inputs:
        raise ValueError(f"against must be one of the swept inputs {inputs}, got {against!r}")
    pm = ds[MAP_VAR] if MAP_VAR in ds else None
    if "case" in ds.dims or against is not None or (along is not None and (
            pm is None or along not in pm.dims) and along in ds.dims and along == "x0"):
        return _cycle_points(ds, ax, colour=along or inputs[0], x=against, sel=sel)
    pm = period_map(ds) if pm is None else pm
    others = [d for d in pm.dims if d != MAP_DIM]
    along = line_axis(others, along, sel, "each line of the map")
    pm, notes = slice_of(pm, [MAP_DIM, along], sel)
    amp = pm[MAP_DIM].values
    values = pm[along].values if along is not None else [None]
    colours, keyed = line_colours(ax, along, values)
    drew_eq8 = False
    for value, colour in zip(values, colours):
        line = pm.sel({along: value}) if along is not None else pm
        label = f"{along} = {value:g} {_unit(along)}" if along is not None and keyed else None
        ax.plot(amp, line.values, color=colour, lw=1.8, label=label)
        if eq8:
            drew_eq8 |= _draw_eq8(ax, ds, along, value, amp, colour)
    ax.set_xlabel("amplitude (x_max - x_min) / 2 [m]")
    ax.set_ylabel("period [s]")
    _log_period_axis(ax, pm.values)
    ax.grid(True, alpha=0.3)
    if keyed and along is not None:
        ax.legend(fontsize=8, title=f"solid: sweep; dashed: {EQ8}" if drew_eq8 else None,
                  title_fontsize=8)
    elif drew_eq8:
        ax.plot([], [], "k--", lw=1.0, label=EQ8)
        ax.legend(fontsize=8)
    title(ax, "Period against amplitude (pooled over x0)", ds, notes)
    return ax


def _cycle_points(ds, ax, *, colour, x, sel):
    """Every complete cycle of every case as a point: (amplitude or the input ``x``,
    period), coloured by the input ``colour``."""
    import matplotlib

    keep = [d for d in ds["period"].dims if d not in (sel or {})]
    pairs, notes = slice_of(ds[["period", "amplitude"]], keep, sel)
    per, amp = pairs["period"], pairs["amplitude"]
    colour_values = np.broadcast_to(_input_values(per, colour, ds), per.shape)
    xs = (amp.values if x is None else
          np.broadcast_to(_input_values(per, x, ds), per.shape))
    ok = np.isfinite(per.values) & np.isfinite(xs)
    norm = matplotlib.colors.Normalize(*value_range(colour_values))
    points = ax.scatter(xs[ok], per.values[ok], c=colour_values[ok], cmap="viridis",
                        norm=norm, s=9, lw=0)
    ax.figure.colorbar(points, ax=ax, label=_label(colour))
    ax.set_xlabel("amplitude (x_max - x_min) / 2 [m]" if x is None else _label(x))
    ax.set_ylabel("period [s]")
    _log_period_axis(ax, per.values[ok])
    ax.grid(True, alpha=0.3)
    what = "each complete cycle of each case"
    title(ax, f"Period against {'amplitude' if x is None else x}: {what}", ds, notes)
    return ax


def _input_values(da, name, ds):
    """The values of the input ``name`` at each point of ``da``: its coordinate, a
    coordinate on ``case``, or the fixed value of the file."""
    if name in da.coords:
        return da[name].broadcast_like(da).values
    if name in ds.attrs:
        return np.full(da.shape, float(ds.attrs[name]))
    raise ValueError(f"{name!r} is neither swept nor fixed in this file")




def _param(ds, name, along, value):
    return value if name == along else float(ds.attrs.get(name, np.nan))


def _draw_eq8(ax, ds, along, value, amp, colour) -> bool:
    """The paper's eq. 8 under an undamped, frictionless line; whether it was drawn."""
    p = {n: _param(ds, n, along, value) for n in ("m", "k1", "k2", "l", "c", "ffmax")}
    if not (p["c"] == 0 and p["ffmax"] == 0):
        return False
    period = undamped_period(amp, p["m"], p["k1"], p["k2"], p["l"])
    if not np.isfinite(period).any():
        return False
    ax.plot(amp, period, ls="--", color=colour, lw=1.0, alpha=0.9)
    return True


def _log_period_axis(ax, values=None):
    """Log scale (the period diverges as the amplitude falls to l / 2), plain numbers,
    ticks dense enough that every line has a labelled one near it: within a factor of
    3, evenly spaced ones (3.5, 4, 4.5, ...); within two decades every digit of each
    decade (1, 1.5, 2, 2.5, 3, 4, ... 9); wider, 1, 2 and 5 of each decade."""
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    ax.set_yscale("log")
    plain = FuncFormatter(lambda y, _: f"{y:g}")
    lo, hi = value_range(values if values is not None else [])
    ratio = hi / lo if values is not None and 0 < lo else np.inf
    if ratio < 3:
        locator = MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10])
    else:
        locator = LogLocator(base=10, numticks=40, subs=(
            (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0) if ratio < 100
            else (1.0, 2.0, 5.0)))
    ax.yaxis.set_major_locator(locator)
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_major_formatter(plain)


def period_image(ds: xr.Dataset, ax=None, *, along: str | None = None,
                 sel: Mapping[str, float] | None = None):
    """Colour map of the period over (amplitude, a swept parameter), each value of the
    parameter drawn at its own value (uneven values stay uneven)."""
    import matplotlib.colors as mcolors
    from matplotlib.ticker import FuncFormatter

    ax = new_axes(ax)
    pm = ds[MAP_VAR] if MAP_VAR in ds else period_map(ds)
    others = [d for d in pm.dims if d != MAP_DIM]
    if not others:
        raise ValueError("a colour map needs a swept parameter besides x0")
    if along is not None and along not in others:
        raise ValueError(f"along must be one of {others} (x0 is pooled into the map), got "
                         f"{along!r}")
    along = line_axis(others, along, sel, "the colour map's rows")
    if along is None:
        raise ValueError(f"--sel picks one value of every swept parameter besides x0 "
                         f"({', '.join(others)}), and the colour map draws its rows "
                         "across one: leave one out, or --kind map for the lines")
    pm, notes = slice_of(pm, [MAP_DIM, along], sel)
    pm = pm.sortby(along).transpose(along, MAP_DIM)
    values = pm.values
    finite = values[np.isfinite(values)]
    norm = mcolors.LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    rows = pm[along].values
    mesh = ax.pcolormesh(pm[MAP_DIM].values, rows, values, shading="nearest", norm=norm,
                         cmap="viridis")
    if len(rows) <= 12:
        ax.set_yticks(rows, [f"{v:g}" for v in rows])
    bar = ax.figure.colorbar(mesh, ax=ax, label="period [s]")
    bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
    bar.ax.yaxis.set_minor_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
    ax.set_xlabel("amplitude (x_max - x_min) / 2 [m]")
    ax.set_ylabel(_label(along))
    title(ax, f"Period over amplitude and {along} (white: not covered)", ds, notes)
    return ax
