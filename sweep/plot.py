"""Pictures from Datasets.  Each function takes a Dataset and an optional Axes (or
Figure) and returns it; nothing is computed here beyond what a picture needs.

Simulations: ``time_history`` (x, v, a with the located events lettered as in the
paper and the gap crossings shaded), ``trajectories`` (the paper's Figs. 3, 5, 7: x-v,
3-D x-v-a over its x-v projection, x-a with the spring energies shaded, v-a),
``spectrum``, ``animate``.  Sweeps: ``period_amplitude`` (lines) and ``period_image``
(colour map).  Frequency responses: ``resonance_curves`` (amplitude against omega, up
and down) and ``bifurcation`` (the stroboscopic samples against omega or f0).  Branches
of periodic orbits: ``branch`` and ``multipliers`` (``sweep.branchplot``).  Curves of
special points in two parameters: ``curves`` (``sweep.curveplot``).
"""

from __future__ import annotations

import string
from collections.abc import Mapping

import numpy as np
import xarray as xr

from ._names import TIME
from ._names import label as _label
from ._names import unit as _unit
from .figures import colours as _colours
from .figures import fixed_title as _fixed_title
from .figures import new_axes as _axes
from .figures import slice_of as _slice
from .figures import swept as _swept
from .figures import title as _title
from .figures import wrap as _wrap
from .maps import MAP_DIM, MAP_VAR, period_map
from .model import is_turning_point, net_force, spring_force, spring_forces, undamped_period

LABELS = {"x": "x [m]", "v": "dx/dt [m/s]", "a": "d²x/dt² [m/s²]", TIME: "t [s]"}
#: How many events get a letter (the rest are marked without one).
LETTERED = 16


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
    ax = _axes(ax)
    swept = _swept(ds)
    if along is not None and along not in swept:
        raise ValueError(f"along must be one of the swept inputs {swept}, got {along!r}")
    if against is not None and against not in swept:
        raise ValueError(f"against must be one of the swept inputs {swept}, got {against!r}")
    pm = ds[MAP_VAR] if MAP_VAR in ds else None
    if "case" in ds.dims or against is not None or (along is not None and (
            pm is None or along not in pm.dims) and along in ds.dims and along == "x0"):
        return _cycle_points(ds, ax, colour=along or swept[0], x=against, sel=sel)
    pm = period_map(ds) if pm is None else pm
    others = [d for d in pm.dims if d != MAP_DIM]
    along = along if along is not None else (others[0] if others else None)
    pm, notes = _slice(pm, [MAP_DIM, along], sel)
    amp = pm[MAP_DIM].values
    values = pm[along].values if along is not None else [None]
    colours, keyed = _line_colours(ax, along, values)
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
        ax.legend(fontsize=8, title="solid: sweep; dashed: eq. 8" if drew_eq8 else None,
                  title_fontsize=8)
    elif drew_eq8:
        ax.plot([], [], "k--", lw=1.0, label="eq. 8")
        ax.legend(fontsize=8)
    _title(ax, "Period against amplitude (pooled over x0)", ds, notes)
    return ax


def _cycle_points(ds, ax, *, colour, x, sel):
    """Every complete cycle of every case as a point: (amplitude or the input ``x``,
    period), coloured by the input ``colour``."""
    import matplotlib

    keep = [d for d in ds["period"].dims if d not in (sel or {})]
    pairs, notes = _slice(ds[["period", "amplitude"]], keep, sel)
    per, amp = pairs["period"], pairs["amplitude"]
    colour_values = np.broadcast_to(_input_values(per, colour, ds), per.shape)
    xs = (amp.values if x is None else
          np.broadcast_to(_input_values(per, x, ds), per.shape))
    ok = np.isfinite(per.values) & np.isfinite(xs)
    norm = matplotlib.colors.Normalize(*_range(colour_values))
    points = ax.scatter(xs[ok], per.values[ok], c=colour_values[ok], cmap="viridis",
                        norm=norm, s=9, lw=0)
    ax.figure.colorbar(points, ax=ax, label=_label(colour))
    ax.set_xlabel("amplitude (x_max - x_min) / 2 [m]" if x is None else _label(x))
    ax.set_ylabel("period [s]")
    _log_period_axis(ax, per.values[ok])
    ax.grid(True, alpha=0.3)
    what = "each complete cycle of each case"
    _title(ax, f"Period against {'amplitude' if x is None else x}: {what}", ds, notes)
    return ax


def _input_values(da, name, ds):
    """The values of the input ``name`` at each point of ``da``: its coordinate, a
    coordinate on ``case``, or the fixed value of the file."""
    if name in da.coords:
        return da[name].broadcast_like(da).values
    if name in ds.attrs:
        return np.full(da.shape, float(ds.attrs[name]))
    raise ValueError(f"{name!r} is neither swept nor fixed in this file")


def _range(values):
    finite = np.asarray(values, float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return 0.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


#: Most lines that get a legend entry each; more get a colour bar.
MAX_LEGEND = 8


def _line_colours(ax, name, values):
    """Colours for the lines of ``values`` of ``name``, and whether they get legend
    entries: up to ``MAX_LEGEND`` do, more get a colour bar of their values."""
    import matplotlib

    if name is None or len(values) <= MAX_LEGEND:
        return _colours(len(values)), True
    values = np.asarray(values, float)
    norm = matplotlib.colors.Normalize(*_range(values))
    cmap = matplotlib.colormaps["viridis"]
    ax.figure.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax,
                       label=_label(name))
    return [cmap(norm(v)) for v in values], False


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
    lo, hi = _range(values if values is not None else [])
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


# ------------------------------------------------------------------ simulations
def _event_letters(ds):
    """(time, x, kind, letter) of the events: S for the start, then A, B, C, ... in
    order (the first ``LETTERED``; the later ones have no letter)."""
    kinds = ds.event_kind.values
    keep = [i for i, k in enumerate(kinds) if k != "end"]
    letters = ["S"] + list(string.ascii_uppercase.replace("S", ""))
    return [(float(ds.event_time[i]), float(ds.event_x[i]), str(kinds[i]),
             letters[j] if j < min(LETTERED, len(letters)) else "")
            for j, i in enumerate(keep)]


#: On a trajectory plane, an event closer than this fraction of the axes' ranges to one
#: already lettered gets only a mark (a periodic orbit returns to the same points).
LETTER_SPACING = 0.03


def _need_history(ds):
    if TIME not in ds.dims or "x" not in ds:
        raise ValueError("the Dataset has no time history (x, v, a on time): not a "
                         "simulation written with its samples")


def time_history(ds: xr.Dataset, fig=None, *, title: str | None = None):
    """x, v and a on a shared time axis, the events lettered (S, A, B, ...), the
    stretches in the gap (uniform motion when c = ffmax = 0) shaded.  Returns the Figure."""
    import matplotlib.pyplot as plt

    _need_history(ds)
    fig = fig or plt.figure(figsize=(8, 7))
    axes = fig.subplots(3, 1, sharex=True)
    t = ds[TIME].values
    in_gap = (ds.x.values >= 0.0) & (ds.x.values <= float(ds.attrs.get("l", 0.0)))
    events = _event_letters(ds)
    for ax, var, colour in zip(axes, ("x", "v", "a"), ("C0", "C1", "C2")):
        ax.plot(t, ds[var].values, color=colour, lw=1.3)
        ax.fill_between(t, 0, 1, where=in_gap, transform=ax.get_xaxis_transform(),
                        color="0.85", alpha=0.6, lw=0, label="in the gap")
        for te, _, _, _ in events:
            ax.axvline(te, color="0.5", lw=0.5, ls=":")
        ax.set_ylabel(LABELS[var])
        ax.grid(True, alpha=0.3)
    for te, xe, kind, letter in events:
        if letter:
            axes[0].annotate(letter, (te, xe), textcoords="offset points", xytext=(0, 6),
                             ha="center", fontsize=8, color="C3")
            axes[0].plot(te, xe, "o", ms=3, color="C3")
    axes[0].margins(y=0.15)  # room for the letters under the title
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(LABELS[TIME])
    axes[0].set_title(_wrap(_titled(title, ds), axes[0], 9), fontsize=9)
    fig.tight_layout()
    return fig


def _titled(prefix, ds):
    return _case_title(ds) if prefix is None else f"{prefix}: {_case_title(ds)}"


def _case_title(ds):
    a = ds.attrs
    forcing = (f", F0={a['f0']:g} N, ω={a.get('omega'):g} rad/s" if a.get("f0", 0) > 0
               else "")
    # a steady state starts at its orbit's state at phase 0, a run at its given one
    x0, v0 = ((float(ds.orbit_x0), float(ds.orbit_v0)) if "orbit_x0" in ds
              else (a.get("x0"), a.get("v0")))
    return (f"m={a.get('m'):g} kg, k1={a.get('k1'):g} N/m, k2={a.get('k2'):g} N/m, "
            f"l={a.get('l'):g} m, c={a.get('c'):g} N s/m, Ffmax={a.get('ffmax'):g} N"
            f"{forcing}, x(0)={x0:g} m, dx/dt(0)={v0:g} m/s")


def phase_plane(ds: xr.Dataset, ax=None, x: str = "x", y: str = "v"):
    """One trajectory plane (x-v, x-a or v-a) with the lettered events."""
    _need_history(ds)
    ax = _axes(ax)
    ax.plot(ds[x].values, ds[y].values, color="C0", lw=1.1)
    times = ds[TIME].values
    span = np.array([np.ptp(ds[x].values) or 1.0, np.ptp(ds[y].values) or 1.0])
    lettered = []
    for te, _, _, letter in _event_letters(ds):
        i = min(int(np.searchsorted(times, te)), len(times) - 1)
        point = np.array([ds[x].values[i], ds[y].values[i]])
        crowded = any(np.all(np.abs(point - q) < LETTER_SPACING * span) for q in lettered)
        if letter and not crowded:
            lettered.append(point)
            ax.plot(*point, "o", ms=3, color="C3")
            ax.annotate(letter, tuple(point), fontsize=7, textcoords="offset points",
                        xytext=(3, 3), color="C3")
        else:
            ax.plot(*point, "o", ms=2, color="0.45")
    ax.set_xlabel(LABELS[x])
    ax.set_ylabel(LABELS[y])
    ax.grid(True, alpha=0.3)
    return ax


def x_a_with_energy(ds: xr.Dataset, ax=None):
    """The x-a trajectory with the energy stored in each spring at the first turning
    points shaded (the paper's green areas E_S1 and E_S2)."""
    ax = phase_plane(ds, ax, "x", "a")
    a = ds.attrs
    m, k1, k2, l = a["m"], a["k1"], a["k2"], a["l"]
    turns = ds.event_x.values[is_turning_point(ds.event_kind.values)]
    first_max = next((x for x in turns if x > l), None)
    first_min = next((x for x in turns if x < 0), None)
    for edge, x_turn, name, k in ((l, first_max, "E_S1", k1), (0.0, first_min, "E_S2", k2)):
        if x_turn is None or k == 0:
            continue
        xs = np.linspace(edge, x_turn, 50)
        ax.fill_between(xs, 0, spring_forces(xs, k1, k2, l) / m, color="C2", alpha=0.35)
        energy = 0.5 * k * (x_turn - edge) ** 2
        # inside the triangle, near its right angle, on a white ground
        ax.annotate(f"{name} = {energy:.3g} J", (edge + 0.6 * (x_turn - edge),
                                                 0.2 * spring_force(x_turn, k1, k2, l) / m),
                    ha="center", va="center", fontsize=8, color="darkgreen",
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.0})
    return ax


def trajectory_3d(ds: xr.Dataset, ax=None, *, surface: bool = False):
    """The 3-D x-v-a trajectory with its x-v projection drawn under it (the paper's
    Figs. 3b, 5b, 7b); optionally the force surface a = (Fs + Fd + Ff) / m."""
    import matplotlib.pyplot as plt

    _need_history(ds)
    standalone = ax is None
    if ax is None:
        ax = plt.figure(figsize=(6.4, 5.2)).add_subplot(projection="3d")
    x, v, acc = ds.x.values, ds.v.values, ds.a.values
    floor = float(np.min(acc)) - 0.15 * (float(np.ptp(acc)) or 1.0)
    ax.plot(x, v, np.full_like(x, floor), color="C0", lw=0.9, alpha=0.8,
            label="x-v projection")
    ax.plot(x, v, acc, color="C3", lw=1.2, label="x-v-a trajectory")
    if surface:
        a = ds.attrs
        xg, vg = np.meshgrid(np.linspace(x.min(), x.max(), 40), np.linspace(v.min(), v.max(), 40))
        ag = net_force(xg, vg, a["k1"], a["k2"], a["l"], a["c"], a["ffmax"]) / a["m"]
        ax.plot_wireframe(xg, vg, ag, rstride=3, cstride=3, color="C2", lw=0.5, alpha=0.45)
    # labels set off from their tick labels, which a 3-D axis draws close to the line
    ax.set_xlabel(LABELS["x"], labelpad=8)
    ax.set_ylabel(LABELS["v"], labelpad=10)
    ax.set_zlabel(LABELS["a"], labelpad=8)
    ax.legend(fontsize=7, loc="upper left")
    if standalone:
        ax.set_title(_wrap(_case_title(ds), ax, 8), fontsize=8)
    return ax


def trajectories(ds: xr.Dataset, fig=None, *, surface: bool = False,
                 title: str | None = None):
    """The paper's four trajectory views: (a) x-v, (b) 3-D x-v-a, (c) x-a with the
    spring energies, (d) v-a.  Returns the Figure."""
    import matplotlib.pyplot as plt

    fig = fig or plt.figure(figsize=(11, 9))
    phase_plane(ds, fig.add_subplot(2, 2, 1), "x", "v").set_title("(a) x-v", fontsize=9)
    trajectory_3d(ds, fig.add_subplot(2, 2, 2, projection="3d"), surface=surface).set_title(
        "(b) x-v-a", fontsize=9)
    x_a_with_energy(ds, fig.add_subplot(2, 2, 3)).set_title("(c) x-a", fontsize=9)
    phase_plane(ds, fig.add_subplot(2, 2, 4), "v", "a").set_title("(d) v-a", fontsize=9)
    fig.suptitle(_wrap(_titled(title, ds), fig, 9), fontsize=9)
    fig.tight_layout()
    return fig


def spectrum(ds: xr.Dataset, fig=None):
    """FFT amplitude spectra of x and of a (Hann window): the higher harmonics that
    clearance and friction put into the response.  Returns the Figure."""
    import matplotlib.pyplot as plt

    _need_history(ds)
    fig = fig or plt.figure(figsize=(7.5, 5.5))
    axes = fig.subplots(2, 1, sharex=True)
    t = ds[TIME].values
    dt = float(t[1] - t[0])
    for ax, var in zip(axes, ("x", "a")):
        y = ds[var].values - np.mean(ds[var].values)
        w = np.hanning(len(y))
        amp = 2.0 * np.abs(np.fft.rfft(y * w)) / np.sum(w)
        f = np.fft.rfftfreq(len(y), dt)
        ax.semilogy(f[1:], np.maximum(amp[1:], 1e-16), lw=0.9)
        ax.set_ylabel(f"|{var}| [{'m' if var == 'x' else 'm/s²'}]")
        ax.grid(True, which="both", alpha=0.3)
        peak = f[1:][np.argmax(amp[1:])]
        ax.set_xlim(0, max(12 * peak, 2.0))
        ax.set_ylim(bottom=max(amp[1:].max() * 1e-7, 1e-16))
    axes[0].set_title(_wrap("Amplitude spectrum (Hann window)\n" + _case_title(ds), axes[0],
                            9), fontsize=9)
    axes[-1].set_xlabel("frequency [Hz]")
    fig.tight_layout()
    return fig


def animate(ds: xr.Dataset, path, *, frames: int = 120, fps: int = 20, trail: float = 0.12):
    """The phase point circulating on the x-v and x-a planes, with a trail of the last
    ``trail`` fraction of the motion, written as a GIF (Pillow) or, for a .mp4 path
    where ffmpeg exists, an MP4.  A run that sticks is animated until soon after it
    rests.  Returns the path."""
    import matplotlib.pyplot as plt
    from matplotlib import animation

    _need_history(ds)
    writer = _video_writer(str(path), fps)
    n = ds.sizes[TIME]
    if ds.status.item() == "stuck":  # nothing moves after the rest: stop soon after it
        n = min(n, int(np.searchsorted(ds[TIME].values, 1.1 * float(ds.rest_time))) + 1)
    idx = np.linspace(0, n - 1, frames).astype(int)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 4))
    for ax, y in ((ax1, "v"), (ax2, "a")):
        ax.plot(ds.x.values, ds[y].values, color="0.8", lw=0.8)
        ax.set_xlabel(LABELS["x"])
        ax.set_ylabel(LABELS[y])
        ax.grid(True, alpha=0.3)
    point_v, = ax1.plot([], [], "o", color="C3")
    point_a, = ax2.plot([], [], "o", color="C3")
    trail_v, = ax1.plot([], [], color="C3", lw=1.2)
    trail_a, = ax2.plot([], [], color="C3", lw=1.2)
    stamp = ax1.set_title("t = 0.00 s", fontsize=9)  # set before the layout: room kept
    x, v, acc, t = ds.x.values, ds.v.values, ds.a.values, ds[TIME].values
    span = max(1, int(trail * n))

    def draw(j):
        i = idx[j]
        lo = max(0, i - span)
        point_v.set_data([x[i]], [v[i]])
        point_a.set_data([x[i]], [acc[i]])
        trail_v.set_data(x[lo:i + 1], v[lo:i + 1])
        trail_a.set_data(x[lo:i + 1], acc[lo:i + 1])
        stamp.set_text(f"t = {t[i]:.2f} s")
        return point_v, point_a, trail_v, trail_a, stamp

    fig.tight_layout()
    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=writer)
    plt.close(fig)
    return path


#: Video formats and the matplotlib writer each needs.
VIDEO_WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}


def _video_writer(path: str, fps: int):
    """The writer for ``path``, refused before any frame is drawn when its format is not
    a video one or its program is missing."""
    from matplotlib import animation

    suffix = path[path.rfind("."):].lower() if "." in path else ""
    if suffix not in VIDEO_WRITERS:
        raise ValueError(f"an animation is written as {' or '.join(VIDEO_WRITERS)}, got "
                         f"{path!r}")
    name = VIDEO_WRITERS[suffix]
    if not animation.writers.is_available(name):
        raise ValueError(f"writing {suffix} needs {name}, which is not installed here "
                         f"(install it, e.g. apt-get install ffmpeg, or write a .gif)"
                         if name == "ffmpeg" else f"writing {suffix} needs Pillow")
    return animation.writers[name](fps=fps)


def period_image(ds: xr.Dataset, ax=None, *, along: str | None = None,
                 sel: Mapping[str, float] | None = None):
    """Colour map of the period over (amplitude, a swept parameter), each value of the
    parameter drawn at its own value (uneven values stay uneven)."""
    import matplotlib.colors as mcolors
    from matplotlib.ticker import FuncFormatter

    ax = _axes(ax)
    pm = ds[MAP_VAR] if MAP_VAR in ds else period_map(ds)
    others = [d for d in pm.dims if d != MAP_DIM]
    if not others:
        raise ValueError("a colour map needs a swept parameter besides x0")
    along = along or others[0]
    if along not in others:
        raise ValueError(f"along must be one of {others} (x0 is pooled into the map), got "
                         f"{along!r}")
    pm, notes = _slice(pm, [MAP_DIM, along], sel)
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
    _title(ax, f"Period over amplitude and {along} (white: not covered)", ds, notes)
    return ax


def resonance_curves(ds: xr.Dataset, ax=None, *, along: str | None = None,
                     sel: Mapping[str, float] | None = None):
    """Steady-state amplitude against omega (the continued axis), one colour per value
    of ``along``: the up sweep solid with dots, the down sweep dashed with open circles,
    so the jumps and the hysteresis between them show.  Steps without a steady state
    are crossed at the foot of the axes (up lower, down higher).  ``sel`` as in
    ``period_amplitude``."""
    from matplotlib.lines import Line2D

    ax = _axes(ax)
    lead = ds.amplitude.dims[0]
    others = [d for d in ds.amplitude.dims if d not in (lead, "direction")]
    if along is not None and along not in others:
        raise ValueError(f"along must be one of the swept dimensions {others}, got {along!r}")
    along = along if along is not None else (others[0] if others and others[0] not in
                                             (sel or {}) else None)
    sub, notes = _slice(ds[["amplitude", "period_ratio"]], [lead, along, "direction"], sel)
    omega = sub[lead].values
    values = sub[along].values if along is not None else [None]
    colours, keyed = _line_colours(ax, along, values)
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
    _title(ax, "Resonance curves", ds, notes, fontsize=10)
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
                sel: Mapping[str, float] | None = None):
    """The stroboscopic samples of x (x at t = n 2 pi / omega after the transient)
    against ``against`` (by default the continued axis, omega or f0; or another swept
    input): one point per period-1 orbit, p points for a subharmonic of order p, a
    cloud where no steady state was found.  Both directions are drawn unless
    ``direction`` picks one; with ``along``, one colour per value of that input.
    ``sel`` as in ``period_amplitude``."""
    ax = _axes(ax)
    lead = ds.poincare_x.dims[0]
    swept = [d for d in ds.poincare_x.dims if d not in ("direction", "strobe")]
    against = against or lead
    for name, value in (("against", against), ("along", along)):
        if value is not None and value not in swept:
            raise ValueError(f"{name} must be one of the swept dimensions {swept}, got "
                             f"{value!r}")
    if along == against:
        raise ValueError(f"along and against are both {along!r}")
    sub, notes = _slice(ds.poincare_x, [against, along, "direction", "strobe"], sel)
    directions = ("up", "down") if direction is None else (direction,)
    if along is None:
        for name, colour in zip(directions, ("tab:blue", "tab:red")):
            _strobe_points(ax, sub.sel(direction=name), against, colour, name)
            ax.plot([], [], STROBE_MARKERS[name], ms=5, color=colour, mfc="none",
                    label=f"{lead} {name}" if against == lead else f"{lead} {name} (continued)")
        ax.legend(fontsize=8)
    else:
        values = sub[along].values
        colours, keyed = _line_colours(ax, along, values)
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
    _title(ax, "Bifurcation diagram (stroboscopic samples)", ds, notes, fontsize=10)
    ax.grid(True, alpha=0.3)
    return ax


#: Markers of the stroboscopic samples by direction: open, so that where the two
#: directions agree both show.
STROBE_MARKERS = {"up": "^", "down": "v"}


def _strobe_points(ax, points, against, colour, direction):
    """The stroboscopic samples of one direction (dims: against, strobe)."""
    points = points.transpose(against, "strobe")
    xs = np.repeat(points[against].values, points.sizes["strobe"])
    ax.plot(xs, points.values.ravel(), STROBE_MARKERS[direction], ms=3.5, color=colour,
            mfc="none", mew=0.6, alpha=0.8, ls="none")


# branches of periodic orbits live in their own module; they are pictures of this set
from .branchplot import branch, multipliers  # noqa: E402
from .curveplot import curves  # noqa: E402
