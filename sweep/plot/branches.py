"""Pictures of branch files (``sweep.continuation``): the resonance curve with its
stability and special points (``branch``) and the Floquet multipliers in the complex
plane (``multipliers``).  Re-exported by ``sweep.plot``."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from .._names import MODEL_FIELDS, SPECIAL_POINTS
from .._names import label as _label
from .._names import unit as _unit
from .axes import colours, line_axis, new_axes, slice_of, title

#: Marker of each special point.
MARKERS = {"fold": "o", "period_doubling": "s", "branch_point": "D", "grazing_1": "^",
           "grazing_2": "v", "stick_onset": "*", "family_end": "P"}
assert tuple(MARKERS) == SPECIAL_POINTS


def _lines(ds: xr.Dataset, along, sel):
    """The branches to draw: [(label or None, one branch)], the name colouring them,
    and the notes of the slice."""
    others = [d for d in ds.special.dims if d != "point"]
    along = line_axis(others, along, sel, "each branch")
    sub, notes = slice_of(ds, [along, "point", "multiplier"], sel)
    if along is None:
        return [(None, sub)], along, notes
    return [(f"{along} = {float(v):.4g} {_unit(along)}", sub.sel({along: v}))
            for v in sub[along].values], along, notes


def _branch_points(line):
    n = int(line.points)
    return line.isel(point=slice(0, n))


def branch(ds: xr.Dataset, ax=None, *, over: xr.Dataset | None = None,
           along: str | None = None, sel: Mapping[str, float] | None = None):
    """Amplitude against the continued parameter: stable orbits solid, unstable dashed,
    family members (orbits in the gap) thinner, special points marked and named in the
    legend; optionally over a brute-force response of the same oscillator (``over``,
    a ``frequency_response`` Dataset: up dots, down circles).  One colour per value of
    ``along``; ``sel`` picks the slice of other swept parameters."""
    from matplotlib.lines import Line2D

    ax = new_axes(ax)
    parameter = ds.attrs["parameter"]
    lines, along, notes = _lines(ds, along, sel)
    palette = ["C0"] if len(lines) == 1 else colours(len(lines))
    seen = set()
    for (label, line), colour in zip(lines, palette):
        line = _branch_points(line)
        p, amp = line[parameter].values, line.amplitude.values
        stable = line.stable.values == 1
        # each segment takes the style of its worse end, so the line has no gaps
        unstable = ~stable
        joined = unstable | np.r_[unstable[1:], False] | np.r_[False, unstable[:-1]]
        ax.plot(p, np.where(stable, amp, np.nan), "-", color=colour, lw=1.8, label=label)
        ax.plot(p, np.where(joined, amp, np.nan), "--", color=colour, lw=1.2)
        for i, names in enumerate(line.special.values):
            names = str(names).split()
            # several at one point (a grazing where a family ends): drawn one inside the
            # other, the later smaller and on top, so that each stays in sight
            for k, name in enumerate(names):
                ax.plot(p[i], amp[i], MARKERS[name], color=colour, mec="k",
                        ms=7 + 5 * (len(names) - 1 - k), zorder=5 + k)
                seen.add(name)
        if over is not None:
            notes = list(dict.fromkeys([*notes, *_draw_over(ax, over, ds, line, parameter)]))
    ax.set_xlabel(_label(parameter))
    ax.set_ylabel("amplitude (x_max - x_min) / 2 [m]")
    heading = f"Branch of period-{int(ds.attrs['order'])} orbits by continuation"
    title(ax, heading, ds, notes, fontsize=10)
    ax.grid(True, alpha=0.3)
    handles = [Line2D([], [], color="k", ls="-", label="stable"),
               Line2D([], [], color="k", ls="--", label="unstable")]
    handles += [Line2D([], [], color="w", marker=MARKERS[n], mfc="0.6", mec="k", ms=7,
                       label=n.replace("_", " ")) for n in SPECIAL_POINTS if n in seen]
    if over is not None:
        handles += [Line2D([], [], color="0.45", ls="", marker=".",
                           label="brute force up"),
                    Line2D([], [], color="0.45", ls="", marker="o", mfc="none",
                           label="brute force down")]
    ax.legend(handles=ax.get_legend_handles_labels()[0] + handles, fontsize=8)
    return ax


def _draw_over(ax, over, ds, line, parameter) -> list[str]:
    """The brute-force response at the branch's parameters (nearest values); returns
    the notes that say which slice of it was drawn."""
    if over.attrs.get("kind") != "response" or over.attrs.get("continued") != parameter:
        raise ValueError(f"--over needs a response file continued in {parameter} (sweep "
                         "response)")
    for name in MODEL_FIELDS:
        mine, theirs = ds.attrs.get(name), over.attrs.get(name)
        if name != parameter and mine is not None and theirs is not None \
                and not np.isclose(float(mine), float(theirs), rtol=1e-12, atol=0.0):
            raise ValueError(f"--over: the response has {name} = {float(theirs):g}, the "
                             f"branch {name} = {float(mine):g}: not the same oscillator")
    sub, drawn = over, []
    for name in [d for d in over.amplitude.dims if d not in (parameter, "direction")]:
        value = float(line[name]) if name in line.coords else float(
            ds.attrs.get(name, np.nan))
        if not np.isfinite(value):
            raise ValueError(f"--over: the response sweeps {name}, which the branch file "
                             "does not set")
        sub = sub.sel({name: value}, method="nearest")
        drawn.append(f"brute force at {name} = {float(sub[name]):.4g} {_unit(name)}")
    x = sub[parameter].values
    ax.plot(x, sub.amplitude.sel(direction="up").values, ".", color="0.45", ms=4, zorder=1)
    ax.plot(x, sub.amplitude.sel(direction="down").values, "o", color="0.45", ms=4.5,
            mfc="none", mew=0.7, zorder=1)
    return drawn or [f"brute force: {over.attrs.get('swept', parameter)} as in its file"]


def multipliers(ds: xr.Dataset, ax=None, *, sel: Mapping[str, float] | None = None):
    """The Floquet multipliers of every point in the complex plane with the unit circle
    (inside: stable), coloured by the continued parameter; special points ringed."""
    import matplotlib

    ax = new_axes(ax)
    parameter = ds.attrs["parameter"]
    lines, _, notes = _lines(ds, None, sel)
    theta = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(theta), np.sin(theta), color="0.3", lw=1.0, label="unit circle")
    values = np.concatenate([_branch_points(line)[parameter].values for _, line in lines])
    norm = matplotlib.colors.Normalize(np.nanmin(values), np.nanmax(values))
    zeros = 0
    for _, line in lines:
        line = _branch_points(line)
        p = np.repeat(line[parameter].values, 2)
        re = line.multiplier_real.values.ravel()
        im = line.multiplier_imag.values.ravel()
        points = ax.scatter(re, im, c=p, cmap="viridis", norm=norm, s=10, zorder=3)
        # the multiplier a special point is about: the largest, with its conjugate (the
        # other of a real pair may be 0, where a stick puts many and a ring hides them)
        largest = np.tile([True, False], line.sizes["point"])
        ringed = np.repeat(line.special.values != "", 2) & (largest | (im != 0.0))
        ax.scatter(re[ringed], im[ringed], s=60, facecolors="none", edgecolors="k",
                   zorder=4)
        zeros += int(np.sum((re == 0.0) & (im == 0.0)))
    ax.figure.colorbar(points, ax=ax, label=_label(parameter))
    ax.scatter([], [], s=60, facecolors="none", edgecolors="k", label="special point")
    if zeros:
        ax.scatter([0.0], [0.0], marker="x", s=40, color="C3", zorder=5,
                   label=f"0 (a stick phase): {zeros} point{'s' * (zeros != 1)}")
    ax.axhline(0, color="0.7", lw=0.6)
    ax.axvline(0, color="0.7", lw=0.6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("Re multiplier")
    ax.set_ylabel("Im multiplier")
    title(ax, "Floquet multipliers along the branch", ds, notes, fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, alpha=0.3)
    return ax
