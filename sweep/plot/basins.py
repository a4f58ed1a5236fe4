"""Pictures of basins files (``sweep.basins``): the basin map over the starts (x0, v0),
a colour per attractor, with each attractor's x-v orbit drawn over it; and of maps of
attractors (``sweep.attractor_map``): their number over two parameters, chaos marked."""

from __future__ import annotations

import numpy as np
import xarray as xr

from .._names import label as _label
from .axes import new_axes, title

#: Colour of the starts that settled on no orbit.
UNRESOLVED = "0.85"


def basin_map(ds: xr.Dataset, ax=None):
    """The basin map: each start (x0, v0) at forcing phase 0 coloured by the attractor
    it settles on (light grey: none found), each attractor's orbit over its period drawn
    in the x-v plane on top in a darker shade of its colour, its stroboscopic points
    (phase 0) marked, and a legend with each attractor's kind, order, amplitude, basin
    fraction and largest Lyapunov exponent."""
    import matplotlib
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    ax = new_axes(ax)
    n = ds.sizes["attractor"]
    palette = [matplotlib.colormaps["tab10"](i % 10) for i in range(n)]
    cmap = ListedColormap([UNRESOLVED, *palette])
    labels = ds.basin.transpose("v0", "x0").values
    ax.pcolormesh(ds.x0.values, ds.v0.values, labels + 1, cmap=cmap, vmin=-0.5,
                  vmax=n + 0.5, shading="nearest", rasterized=True)
    handles = []
    for i in range(n):
        a = ds.isel(attractor=i)
        edge = tuple(0.55 * np.asarray(palette[i][:3]))
        ax.plot(a.attractor_orbit_x.values, a.attractor_orbit_v.values, color=edge, lw=1.3)
        ax.plot(a.attractor_poincare_x.values, a.attractor_poincare_v.values, "o",
                ms=5, mfc=palette[i], mec="k", mew=0.8)
        exponent = float(a.attractor_lyapunov)
        handles.append(Patch(
            facecolor=palette[i], edgecolor=edge,
            label=f"{a.attractor_kind.item()}, order {int(a.attractor_order)}, amplitude "
                  f"{float(a.attractor_amplitude):.3g} m: "
                  f"{100 * float(a.basin_fraction):.1f} ± "
                  f"{100 * float(a.basin_fraction_stderr):.1f} %, λ1 {exponent:.3g} 1/s"))
    unresolved = float(ds.unresolved_fraction)
    if unresolved > 0:
        handles.append(Patch(facecolor=UNRESOLVED, label=f"no orbit found: "
                                                         f"{100 * unresolved:.1f} %"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.9)
    ax.set_xlabel(_label("x0"))
    ax.set_ylabel(_label("v0"))
    title(ax, f"Basins of attraction at forcing phase 0 ({ds.basin.size} starts)", ds,
          fontsize=9)
    return ax


def attractor_count(ds: xr.Dataset, ax=None, *, over: xr.Dataset | None = None):
    """A map of attractors (``sweep.attractor_map``) over its two parameters: the number
    of attractors found in each cell as colour, the cells with a positive largest
    Lyapunov exponent (chaos) marked with red crosses; ``over``, a curve file
    (``sweep.bifurcation_curve`` in the same two parameters), draws its folds and period
    doublings on top, where the count should change."""
    import matplotlib
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D

    from .loci import curves

    dims = list(ds.attractors.dims)
    if len(dims) != 2:
        raise ValueError(f"the picture of a map of attractors needs two parameters, this "
                         f"one has {dims}")
    if over is not None and set(over.attrs["parameters"].split()) == set(dims):
        dims = over.attrs["parameters"].split()
    ax = new_axes(ax)
    count = ds.attractors.transpose(dims[1], dims[0])
    top = max(int(count.max()), 1)
    palette = [UNRESOLVED] + [matplotlib.colormaps["viridis"](x)
                              for x in np.linspace(0.15, 0.95, top)]
    mesh = ax.pcolormesh(ds[dims[0]].values, ds[dims[1]].values, count.values,
                         cmap=ListedColormap(palette),
                         norm=BoundaryNorm(np.arange(-0.5, top + 1.0), top + 1),
                         shading="nearest")
    ax.figure.colorbar(mesh, ax=ax, ticks=range(top + 1), label="attractors found")
    lam = ds.largest_lyapunov.transpose(dims[1], dims[0]).values
    yy, xx = np.nonzero(lam > 0.0)
    ax.plot(ds[dims[0]].values[xx], ds[dims[1]].values[yy], "x", color="tab:red", ms=5,
            mew=1.2, ls="none")
    if over is not None:
        limits = ax.get_xlim(), ax.get_ylim()
        curves(over, ax=ax)
        ax.set_xlim(*limits[0])  # the map's cells, however far the curves go
        ax.set_ylim(*limits[1])
    handles = [Line2D([], [], marker="x", color="tab:red", ls="none",
                      label="largest Lyapunov exponent > 0 (chaos)")]
    if over is not None:
        handles = list(ax.get_legend().legend_handles) + handles
    ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.9)
    ax.set_xlabel(_label(dims[0]))
    ax.set_ylabel(_label(dims[1]))
    title(ax, f"Coexisting attractors from {ds.attrs['starts_per_cell']} starts a cell", ds,
          fontsize=9)
    return ax
