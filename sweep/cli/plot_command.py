"""``sweep plot``: a picture of a file written by ``sweep``, of the kind the file's
global attributes name."""

from __future__ import annotations

import argparse
import sys

from .parser import PLOT_KINDS


def plot_file(args: argparse.Namespace) -> None:
    """Draw ``args.file`` into ``args.output``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot
    from ..io.netcdf import read_netcdf

    with read_netcdf(args.file) as ds:
        ds.load()
    file_kind = ds.attrs["kind"]
    allowed = PLOT_KINDS.get(file_kind, ())
    kind = args.kind or (allowed[0] if allowed else None)
    if kind not in allowed:
        raise ValueError(f"--kind {kind} does not apply to a file of kind {file_kind!r}; "
                         f"allowed: {', '.join(allowed) or 'none yet'}")
    over = None
    if args.over is not None:
        if file_kind not in ("branch", "curve", "attractors"):
            raise ValueError("--over applies to a branch or curve file (sweep continue) or "
                             "to a map of attractors (a curve file over it)")
        with read_netcdf(args.over) as over:
            over.load()
    if kind == "map-image" and "case" in ds.dims:
        raise ValueError("--kind map-image needs a grid with an axis to pool along; a list "
                         "of cases has none: --kind map draws its per-cycle pairs")
    sel = _selection(args.sel)
    if sel and file_kind == "simulation":
        raise ValueError("--sel applies to sweep and response files (a run has no axes)")
    if kind == "animation":
        if args.frames < 2:
            raise ValueError(f"--frames must be >= 2, got {args.frames}")
        plot.animate(ds, args.output, frames=args.frames)
    else:
        fig = _figure(PLOTTERS[kind](plot, ds, args, sel, over))
        fig.tight_layout()
        fig.savefig(args.output, dpi=120)
        plt.close(fig)
    print(f"wrote {args.output}", file=sys.stderr)


#: What each ``--kind`` draws: (plot module, Dataset, arguments, selection, over) ->
#: a Figure or Axes.
PLOTTERS = {
    "history": lambda plot, ds, args, sel, over: plot.time_history(ds),
    "trajectories": lambda plot, ds, args, sel, over: plot.trajectories(
        ds, surface=args.surface),
    "3d": lambda plot, ds, args, sel, over: plot.trajectory_3d(ds, surface=args.surface),
    "spectrum": lambda plot, ds, args, sel, over: plot.spectrum(ds),
    "map": lambda plot, ds, args, sel, over: plot.period_amplitude(
        ds, along=args.along, against=args.against, sel=sel),
    "map-image": lambda plot, ds, args, sel, over: plot.period_image(
        ds, along=args.along, sel=sel),
    "resonance": lambda plot, ds, args, sel, over: plot.resonance_curves(
        ds, along=args.along, sel=sel),
    "bifurcation": lambda plot, ds, args, sel, over: plot.bifurcation(
        ds, against=args.against, along=args.along, sel=sel, colour_by=args.colour_by),
    "branch": lambda plot, ds, args, sel, over: plot.branch(
        ds, over=over, along=args.along, sel=sel),
    "multipliers": lambda plot, ds, args, sel, over: plot.multipliers(ds, sel=sel),
    "curves": lambda plot, ds, args, sel, over: plot.curves(ds, over=over),
    "basins": lambda plot, ds, args, sel, over: plot.basin_map(ds),
    "attractors": lambda plot, ds, args, sel, over: plot.attractor_count(ds, over=over),
}
assert set(PLOTTERS) | {"animation"} == {kind for kinds in PLOT_KINDS.values()
                                          for kind in kinds}


def _figure(drawn):
    """The Figure of what a plotter returned (a Figure, or Axes)."""
    return getattr(drawn, "figure", drawn)


def _selection(items) -> dict[str, float]:
    """``--sel NAME=VALUE`` flags as {name: value}."""
    sel = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            sel[name.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise ValueError(f"--sel takes NAME=VALUE with a number, got {item!r}")
    return sel
