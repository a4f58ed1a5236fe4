"""Pictures of simulation files (``sweep.simulate``): the time history with the located
events lettered as in the paper and the gap crossings shaded (``time_history``), the
paper's trajectories (Figs. 3, 5, 7: x-v, 3-D x-v-a over its x-v projection, x-a with
the spring energies shaded, v-a; ``trajectories`` and its parts), the spectrum and an
animation."""

from __future__ import annotations

import string

import numpy as np
import xarray as xr

from .._names import TIME
from ..model import is_turning_point, net_force, spring_force, spring_forces
from .axes import new_axes, wrap

LABELS = {"x": "x [m]", "v": "dx/dt [m/s]", "a": "d²x/dt² [m/s²]", TIME: "t [s]"}
#: How many events get a letter (the rest are marked without one).
LETTERED = 16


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
    axes[0].set_title(wrap(_titled(title, ds), axes[0], 9), fontsize=9)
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
    ax = new_axes(ax)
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
        ax.set_title(wrap(_case_title(ds), ax, 8), fontsize=8)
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
    fig.suptitle(wrap(_titled(title, ds), fig, 9), fontsize=9)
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
    axes[0].set_title(wrap("Amplitude spectrum (Hann window)\n" + _case_title(ds), axes[0],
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

    fig.tight_layout()
    # frame by frame through the writer: one draw of the figure per frame, where
    # FuncAnimation.save draws it three times
    with writer.saving(fig, str(path), dpi=fig.dpi):
        for j in range(frames):
            draw(j)
            writer.grab_frame()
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
