"""Pictures of frequency-response files (``sweep.frequency_response``): the
steady-state amplitude against omega, swept up and down (``resonance_curves``), and the
stroboscopic samples against omega or f0 (``bifurcation``)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from .._names import LYAPUNOV_DEFAULTS
from .._names import label as _label
from .._names import unit as _unit
from .axes import line_axis, line_colours, new_axes, slice_of, title


def resonance_curves(ds: xr.Dataset, ax=None, *, along: str | None = None,
                     sel: Mapping[str, float] | None = None):
    """Steady-state amplitude against omega (the continued axis), one colour per value
    of ``along``: the up sweep solid with dots, the down sweep dashed with open circles,
    so the jumps and the hysteresis between them show.  Steps without a steady state
    are crossed at the foot of the axes (up lower, down higher).  ``sel`` as in
    ``period_amplitude``."""
    from matplotlib.lines import Line2D

    ax = new_axes(ax)
    lead = ds.amplitude.dims[0]
    others = [d for d in ds.amplitude.dims if d not in (lead, "direction")]
    along = line_axis(others, along, sel, "each resonance curve")
    sub, notes = slice_of(ds[["amplitude", "period_ratio"]], [lead, along, "direction"], sel)
    omega = sub[lead].values
    values = sub[along].values if along is not None else [None]
    colours, keyed = line_colours(ax, along, values)
    for value, colour in zip(values, colours):
        line = sub.sel({along: value}) if along is not None else sub
        label = (f"{along} = {value:.4g} {_unit(along)}" if along is not None and keyed
                 else None)
        up, down = line.amplitude.sel(direction="up"), line.amplitude.sel(direction="down")
        ax.plot(omega, up.values, "-", color=colour, lw=1.6, marker=".", ms=4, label=label)
        ax.plot(omega, down.values, "--", color=colour, lw=1.2, marker="o", ms=3.5,
                mfc="none")
        for height, direction in ((0.03, "up"), (0.06, "down")):
            # a step without a steady state has no amplitude: crossed at the foot
            lost = ~np.isfinite(line.period_ratio.sel(direction=direction).values)
            ax.plot(omega[lost], np.full(lost.sum(), height), "x", color=colour, ms=5,
                    transform=ax.get_xaxis_transform())
    ax.set_xlabel(_label(lead))
    ax.set_ylabel("amplitude (x_max - x_min) / 2 [m]")
    title(ax, "Resonance curves", ds, notes, fontsize=10)
    ax.grid(True, alpha=0.3)
    styles = [Line2D([], [], color="k", ls="-", marker=".", label=f"{lead} up"),
              Line2D([], [], color="k", ls="--", marker="o", mfc="none",
                     label=f"{lead} down"),
              Line2D([], [], color="k", ls="", marker="x",
                     label="no steady state (at the foot)")]
    ax.legend(handles=ax.get_legend_handles_labels()[0] + styles, fontsize=8)
    return ax


def bifurcation(ds: xr.Dataset, ax=None, *, against: str | None = None,
                along: str | None = None, direction: str | None = None,
                sel: Mapping[str, float] | None = None, colour_by: str | None = None):
    """The stroboscopic samples of x (x at t = n 2 pi / omega after the transient)
    against ``against`` (by default the continued axis, omega or f0; or another swept
    input): one point per period-1 orbit, p points for a subharmonic of order p, a
    cloud where no steady state was found.  Both directions are drawn unless
    ``direction`` picks one; with ``along``, one colour per value of that input;
    with ``colour_by="lyapunov"`` (a response run with ``lyapunov``), each point
    coloured by the largest Lyapunov exponent of its step (red: chaos).  ``sel`` as in
    ``period_amplitude``."""
    if colour_by not in (None, "lyapunov"):
        raise ValueError(f"colour_by must be None or 'lyapunov', got {colour_by!r}")
    if colour_by and "largest_lyapunov" not in ds:
        raise ValueError("this response has no Lyapunov exponents: run sweep response "
                         "with --lyapunov (or frequency_response(..., lyapunov="
                         f"{LYAPUNOV_DEFAULTS['response']}))")
    if colour_by and along is not None:
        raise ValueError("colour by the Lyapunov exponent or along a parameter, not both")
    ax = new_axes(ax)
    lead = ds.poincare_x.dims[0]
    swept = [d for d in ds.poincare_x.dims if d not in ("direction", "strobe")]
    against = against or lead
    for name, value in (("against", against), ("along", along)):
        if value is not None and value not in swept:
            raise ValueError(f"{name} must be one of the swept dimensions {swept}, got "
                             f"{value!r}")
    if along == against:
        raise ValueError(f"along and against are both {along!r}")
    sub, notes = slice_of(ds.poincare_x, [against, along, "direction", "strobe"], sel)
    directions = ("up", "down") if direction is None else (direction,)
    if colour_by:
        exponent, _ = slice_of(ds.largest_lyapunov, [against, "direction"], sel)
        _coloured_by_exponent(ax, sub, exponent, against, directions)
    elif along is None:
        for name, colour in zip(directions, ("tab:blue", "tab:red")):
            _strobe_points(ax, sub.sel(direction=name), against, colour, name)
            ax.plot([], [], STROBE_MARKERS[name], ms=5, color=colour, mfc="none",
                    label=f"{lead} {name}" if against == lead else f"{lead} {name} (continued)")
        ax.legend(fontsize=8)
    else:
        values = sub[along].values
        colours, keyed = line_colours(ax, along, values)
        for value, colour in zip(values, colours):
            for name in directions:
                _strobe_points(ax, sub.sel({along: value, "direction": name}), against,
                               colour, name)
            if keyed:
                ax.plot([], [], "s", ms=5, color=colour,
                        label=f"{along} = {value:.4g} {_unit(along)}")
        for name in directions:
            ax.plot([], [], STROBE_MARKERS[name], ms=5, color="k", mfc="none",
                    label=f"{lead} {name}")
        ax.legend(fontsize=8)
        notes.append(f"{lead} {' and '.join(directions)}")
    ax.set_xlabel(_label(against))
    ax.set_ylabel("x at t = n 2π/ω [m]")
    title(ax, "Bifurcation diagram (stroboscopic samples)", ds, notes, fontsize=10)
    ax.grid(True, alpha=0.3)
    return ax


#: Markers of the stroboscopic samples by direction: open, so that where the two
#: directions agree both show.
STROBE_MARKERS = {"up": "^", "down": "v"}


def _coloured_by_exponent(ax, points, exponent, against, directions):
    """The stroboscopic samples coloured by the largest exponent of their step, on a
    scale centred at 0 (blue: settled, red: chaos), each side to its extreme, with a
    colour bar."""
    from matplotlib.colors import TwoSlopeNorm

    finite = exponent.values[np.isfinite(exponent.values)]
    low = float(finite.min()) if finite.size else -1.0
    high = float(finite.max()) if finite.size else 1.0
    # each side of 0 on its own scale, so that the chaos of a few steps shows in full red
    norm = TwoSlopeNorm(0.0, min(low, -1e-12), max(high, 1e-12))
    drawn = None
    for name in directions:
        pts = points.sel(direction=name).transpose(against, "strobe")
        xs = np.repeat(pts[against].values, pts.sizes["strobe"])
        lam = np.repeat(exponent.sel(direction=name).transpose(against).values,
                        pts.sizes["strobe"])
        drawn = ax.scatter(xs, pts.values.ravel(), c=lam, cmap="coolwarm", norm=norm,
                           marker=STROBE_MARKERS[name], s=12, linewidths=0.4, label=name)
    ax.legend(fontsize=8, title="direction")
    ax.figure.colorbar(drawn, ax=ax, label="largest Lyapunov exponent [1/s]")


def _strobe_points(ax, points, against, colour, direction):
    """The stroboscopic samples of one direction (dims: against, strobe)."""
    points = points.transpose(against, "strobe")
    xs = np.repeat(points[against].values, points.sizes["strobe"])
    ax.plot(xs, points.values.ravel(), STROBE_MARKERS[direction], ms=3.5, color=colour,
            mfc="none", mew=0.6, alpha=0.8, ls="none")
