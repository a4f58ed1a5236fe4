"""Pictures of curve files (``sweep.bifurcation_curve``): the loci of special points in
the plane of two parameters, the hysteresis region a fold curve with a cusp encloses
shaded, optionally over a brute-force response swept in both parameters.  Re-exported
by ``sweep.plot``."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .._names import CURVE_KINDS, CURVE_POINTS
from .._names import label as _label
from .axes import new_axes, title

#: Line style of each kind of curve.
STYLES = {"fold": ("C3", "-"), "period_doubling": ("C0", "--"), "family_end": ("C2", ":"),
          "grazing_1": ("C1", "-."), "grazing_2": ("C4", "-.")}
assert tuple(STYLES) == CURVE_KINDS
#: Marker of each codimension-two point.
MARKERS = {"cusp": "*", "turn": "d", "fold": "o", "period_doubling": "s",
           "grazing_1": "^", "grazing_2": "v", "stick_onset": "x"}
assert tuple(MARKERS) == CURVE_POINTS


def _curves(ds: xr.Dataset) -> list[tuple[str, xr.Dataset]]:
    """(kind, curve with its padding dropped) for each curve of the file."""
    if "curve" in ds.dims:
        return [(str(ds.curve_kind.values[i]), _points(ds.isel(curve=i)))
                for i in range(ds.sizes["curve"])]
    return [(ds.attrs["curve"], _points(ds))]


def _points(curve: xr.Dataset) -> xr.Dataset:
    return curve.isel(point=slice(0, int(curve.points)))


def curves(ds: xr.Dataset, ax=None, *, over: xr.Dataset | None = None):
    """The curves in the plane of the two parameters: folds, period doublings, family
    ends and grazings told apart by colour and style, codimension-two points marked
    (cusps as stars), the region inside a fold curve that passes a cusp shaded (three
    orbits coexist there: the hysteresis band of the frequency response).  ``over``: a
    ``frequency_response`` Dataset swept in both parameters, its up sweep's amplitude
    drawn as colour beneath, and where its up and down sweeps differ (the jumps)
    outlined."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ax = new_axes(ax)
    first, second = ds.attrs["parameters"].split()
    notes = []
    if over is not None:
        notes.append(_draw_over(ax, over, first, second))
    seen_kinds, seen_points, shaded = [], set(), False
    for kind, curve in _curves(ds):
        x, y = curve[first].values, curve[second].values
        colour, style = STYLES[kind]
        ax.plot(x, y, style, color=colour, lw=1.8)
        if kind not in seen_kinds:
            seen_kinds.append(kind)
        names = [str(s).split() for s in curve.special.values]
        if kind == "fold" and any("cusp" in n for n in names):
            ax.fill(x, y, color=colour, alpha=0.15, lw=0)
            shaded = True
        for i, point in enumerate(names):
            for name in point:
                ax.plot(x[i], y[i], MARKERS[name], color="k" if name == "cusp" else colour,
                        mec="k", ms=12 if name == "cusp" else 7, zorder=5)
                seen_points.add(name)
        start = int(curve.start_point)
        ax.plot(x[start], y[start], "o", color="w", mec=colour, ms=5, zorder=6)
    handles = [Line2D([], [], color=STYLES[k][0], ls=STYLES[k][1], lw=1.8,
                      label=k.replace("_", " ")) for k in seen_kinds]
    handles += [Line2D([], [], color="w", marker=MARKERS[n], mfc="0.3", mec="k",
                       ms=10 if n == "cusp" else 7, label=n.replace("_", " "))
                for n in CURVE_POINTS if n in seen_points]
    if shaded:
        handles.append(Patch(color=STYLES["fold"][0], alpha=0.15,
                             label="three orbits (hysteresis)"))
    handles.append(Line2D([], [], color="w", marker="o", mec="0.3", ms=5,
                          label="started from the branch"))
    ax.set_xlabel(_label(first))
    ax.set_ylabel(_label(second))
    title(ax, "Curves of special points in two parameters", ds, notes, fontsize=10)
    ax.legend(handles=handles, fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


def _draw_over(ax, over: xr.Dataset, first: str, second: str) -> str:
    """The response's up-sweep amplitude as colour on (first, second), and the outline
    of where the up and down sweeps differ; returns a note for the title."""
    if over.attrs.get("kind") != "response":
        raise ValueError("--over needs a response file (sweep response) swept in the "
                         "curves' two parameters")
    dims = set(over.amplitude.dims) - {"direction"}
    if dims != {first, second}:
        raise ValueError(f"--over: the response is swept in {', '.join(sorted(dims))}; "
                         f"the curves need {first} and {second}")
    up = over.amplitude.sel(direction="up").transpose(second, first)
    down = over.amplitude.sel(direction="down").transpose(second, first)
    mesh = ax.pcolormesh(over[first].values, over[second].values, up.values,
                         shading="nearest", cmap="Greys", alpha=0.6, zorder=0)
    ax.figure.colorbar(mesh, ax=ax, label="amplitude, brute force up [m]")
    jump = (np.abs(up - down) > 1e-6 * np.nanmax(np.abs(up.values))).astype(float)
    if 0 < float(jump.sum()) < jump.size:
        ax.contour(over[first].values, over[second].values, jump.values, levels=[0.5],
                   colors="k", linewidths=0.8, linestyles="--", zorder=1)
    return "brute force beneath (grey: up sweep; dashed: where up and down differ)"
