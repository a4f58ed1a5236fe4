"""Pictures from Datasets.  Each function takes a Dataset and an optional Axes and
returns the Axes; nothing is computed here beyond what a picture needs."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .grid import INPUT_INFO
from .maps import MAP_DIM, MAP_VAR, period_map


def _axes(ax=None, **subplot_kw):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 4.4), **subplot_kw)
    return ax


def _label(name: str) -> str:
    unit, long_name = INPUT_INFO.get(name, ("", name))
    return f"{name} [{unit}]" if unit else name


def period_amplitude(ds: xr.Dataset, ax=None, *, along: str | None = None, eq8: bool = True):
    """Period against amplitude, one line per value of ``along`` (a swept parameter).

    Uses the file's ``map_period`` when present (otherwise ``sweep.period_map``), and
    draws the paper's eq. 8 dashed for the undamped, frictionless lines.
    """
    ax = _axes(ax)
    pm = ds[MAP_VAR] if MAP_VAR in ds else period_map(ds)
    others = [d for d in pm.dims if d != MAP_DIM]
    if along is None:
        along = others[0] if others else None
    if along is not None and along not in others:
        raise ValueError(f"along must be one of the swept dimensions {others}, got {along!r}")
    rest = [d for d in others if d != along]
    if rest:
        pm = pm.isel({d: 0 for d in rest})
    amp = pm[MAP_DIM].values
    values = pm[along].values if along is not None else [None]
    colours = _colours(len(values))
    for value, colour in zip(values, colours):
        line = pm.sel({along: value}) if along is not None else pm
        label = f"{along} = {value:g} {INPUT_INFO[along][0]}" if along is not None else None
        ax.plot(amp, line.values, color=colour, lw=1.8, label=label)
        if eq8:
            _draw_eq8(ax, ds, along, value, amp, colour)
    ax.set_xlabel("amplitude (x_max - x_min) / 2 [m]")
    ax.set_ylabel("period [s]")
    _log_period_axis(ax)
    ax.grid(True, alpha=0.3)
    if along is not None:
        ax.legend(fontsize=8, title="solid: sweep; dashed: eq. 8" if eq8 else None,
                  title_fontsize=8)
    return ax


def _param(ds, name, along, value):
    return value if name == along else float(ds.attrs.get(name, np.nan))


def _draw_eq8(ax, ds, along, value, amp, colour):
    p = {n: _param(ds, n, along, value) for n in ("m", "k1", "k2", "l", "c", "ffmax")}
    if not (p["c"] == 0 and p["ffmax"] == 0 and p["k1"] > 0 and p["k2"] > 0):
        return
    # start at rest at x_max: k1 (x_max - l)^2 = k2 x_min^2, A = (x_max - x_min) / 2
    r = np.sqrt(p["k1"] / p["k2"])
    y = 2 * amp / (1 + r) - p["l"] / (1 + r)  # x_max - l
    with np.errstate(divide="ignore", invalid="ignore"):
        vmax = np.sqrt(p["k1"] / p["m"]) * y
        t = (np.pi * np.sqrt(p["m"] / p["k1"]) + np.pi * np.sqrt(p["m"] / p["k2"])
             + 2 * p["l"] / vmax)
    ax.plot(amp[y > 0], t[y > 0], ls="--", color=colour, lw=1.0, alpha=0.9)


def _log_period_axis(ax):
    """Log scale (the period diverges as the amplitude falls to l / 2), plain numbers."""
    from matplotlib.ticker import FuncFormatter

    ax.set_yscale("log")
    plain = FuncFormatter(lambda y, _: f"{y:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)
    ax.tick_params(axis="y", which="minor", labelsize=7)


def _colours(n):
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]
