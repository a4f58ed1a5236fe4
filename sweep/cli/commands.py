"""The ``sweep`` command: argument parsing only, over the package's API.

The API (numpy, numba, xarray) is imported by each sub-command when it runs, after the
signal handlers are set: ``sweep --help`` loads none of it, and a Ctrl-C while it loads
ends like any other interrupt.
"""

from __future__ import annotations

import argparse
import signal
import sys
import warnings
from collections.abc import Sequence

from .._names import (
    COMPRESSION_NAMES, DEFAULT_COMPRESSION, DEFAULT_MAX_CYCLES, DISTRIBUTION, METHOD_NAMES,
    PARAMETER_DEFAULTS, PARAMETERS, RESPONSE_DEFAULTS, RESPONSE_START, RUN_DEFAULTS, TIME,
)
from .._version import __version__
from ..io.terminal import OneLineParser as _Parser
from ..io.terminal import join_negative_values

_RESPONSE_X0 = RESPONSE_START["x0"]


def _add_model_flags(parser: argparse.ArgumentParser, *, with_defaults: bool = True,
                     skip: tuple[str, ...] = ()) -> None:
    for name, (unit, long_name) in PARAMETERS.items():
        if name in skip:
            continue
        default = PARAMETER_DEFAULTS[name]
        parser.add_argument(
            f"--{name}", type=float, default=default if with_defaults else None,
            metavar="VALUE",
            help=f"{long_name} [{unit}] (default %(default)s)" if with_defaults
            else f"{long_name} [{unit}]: overrides [params] {name}")


def _add_overrides(parser: argparse.ArgumentParser, flags) -> None:
    """Flags that override a key of the TOML file: (flag, type, metavar, the key)."""
    for flag, kind, metavar, key in flags:
        parser.add_argument(flag, type=kind, metavar=metavar, help=f"overrides {key}")


def _add_run_flags(parser: argparse.ArgumentParser) -> None:
    """Where a sweep runs (threads, or Dask), its progress bar and its output file."""
    parser.add_argument("--threads", type=int, metavar="N",
                        help="threads of the parallel kernel (default: all cores)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the Dask scheduler at ADDRESS (tcp://host:port)")
    where.add_argument("--local-cluster", action="store_true",
                       help="run on a Dask LocalCluster on loopback (2 workers)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("-o", "--output", required=True, metavar="FILE.nc",
                        help="netCDF file to write")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="sweep",
        description="Simulate an oscillator with clearance, viscous damping and dry "
                    "friction (stick-slip).")
    parser.add_argument("--version", action="version",
                        version=f"%(prog)s {__version__} ({DISTRIBUTION})")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND",
                                     parser_class=_Parser)
    sim = commands.add_parser(
        "simulate", help="one run to a netCDF file",
        description="Simulate one run (free vibration, or forced with --f0 and --omega) "
                    "and write x, v, a, the located events and the cycle metrics to "
                    "netCDF.  Every flag defaults to the paper's first case.")
    _add_model_flags(sim)
    sim.add_argument("--x0", type=float, default=RUN_DEFAULTS["x0"], metavar="VALUE",
                     help="initial displacement [m] (default %(default)s)")
    sim.add_argument("--v0", type=float, default=RUN_DEFAULTS["v0"], metavar="VALUE",
                     help="initial velocity [m/s] (default %(default)s)")
    sim.add_argument("--t-end", type=float, default=RUN_DEFAULTS["t_end"], metavar="S",
                     help="end time [s] (default %(default)s)")
    sim.add_argument("--dt", type=float, default=RUN_DEFAULTS["dt"], metavar="S",
                     help="output step [s] (default %(default)s)")
    sim.add_argument("--method", default=RUN_DEFAULTS["method"], choices=METHOD_NAMES,
                     help="stepper (default %(default)s)")
    sim.add_argument("--events-only", action="store_true",
                     help="store only the located events and the cycle metrics, not the "
                          "time history (for runs too long to store)")
    sim.add_argument("--force", metavar="FILE.csv",
                     help="drive the mass by a force given as samples: a CSV file with a "
                          "header row and columns t [s] and f [N], t increasing and "
                          "covering [0, t_end]; linear between samples (exact stepper)")
    steady = sim.add_argument_group(
        "steady state", "with --steady-state (and --f0, --omega): run to the periodic "
        "steady state first, then write one response period of it (t_end is not used)")
    steady.add_argument("--steady-state", action="store_true",
                        help="discard the transient and write the steady orbit")
    steady.add_argument("--transient", type=int, default=RESPONSE_DEFAULTS["transient"],
                        metavar="N", help="forcing periods discarded (default %(default)s)")
    steady.add_argument("--tolerance", type=float, default=RESPONSE_DEFAULTS["tolerance"],
                        metavar="TOL", help="steady-state tolerance (default %(default)s)")
    steady.add_argument("--max-periods", type=int,
                        default=RESPONSE_DEFAULTS["max_periods"], metavar="N",
                        help="forcing periods run at most (default %(default)s)")
    steady.add_argument("--max-order", type=int, default=RESPONSE_DEFAULTS["max_order"],
                        metavar="N", help="longest response period sought, in forcing "
                                          "periods (default %(default)s)")
    sim.add_argument("-o", "--output", required=True, metavar="FILE.nc",
                     help="netCDF file to write")
    sim.set_defaults(handler=_simulate)

    smap = commands.add_parser(
        "map", help="a parameter sweep and its amplitude-period map to netCDF",
        description="Run a sweep defined in a TOML file (or the built-in default: the "
                    "paper's parameters with c = 0.3, x0 and l swept) and write the "
                    "per-cycle results and the amplitude-period map to netCDF.")
    smap.add_argument("config", nargs="?", metavar="CONFIG.toml",
                      help="sweep definition ([params], [sweep] or [cases], [run])")
    _add_model_flags(smap, with_defaults=False)
    _add_overrides(smap, [
        ("--x0", float, "VALUE", "[params] x0 [m]"),
        ("--v0", float, "VALUE", "[params] v0 [m/s]"),
        ("--t-end", float, "S", "[run] t_end [s]"),
        ("--dt", float, "S", "[run] dt [s]"),
        ("--max-cycles", int, "N", f"[run] max_cycles (default {DEFAULT_MAX_CYCLES})"),
    ])
    smap.add_argument("--method", choices=METHOD_NAMES, help="overrides [run] method")
    smap.add_argument("--compression", choices=COMPRESSION_NAMES,
                      help=f"compression of the per-cycle variables (overrides [run] "
                           f"compression; default {DEFAULT_COMPRESSION}: zlib for readers "
                           "without the zstd filter)")
    _add_run_flags(smap)
    smap.set_defaults(handler=_map)

    sresp = commands.add_parser(
        "response", help="a forced frequency response (resonance curves) to netCDF",
        description="Sweep the forcing frequency omega (or the amplitude f0) up and then "
                    "down by continuation (each step from the previous steady state) for "
                    "every combination of the other axes, and write the steady-state "
                    "amplitude, penetrations, period ratio, stick fraction and Poincare "
                    "samples to netCDF.  The TOML file is shaped like that of `sweep map`, "
                    "with f0 in [params] and omega the first axis of [sweep] (or f0 "
                    "first, omega in [params]); with no file, a built-in example (three "
                    "clearances).")
    sresp.add_argument("config", nargs="?", metavar="CONFIG.toml",
                       help="response definition ([params], [sweep] with omega or f0 "
                            "first, [run])")
    _add_model_flags(sresp, with_defaults=False, skip=("omega",))  # omega is the axis
    _add_overrides(sresp, [
        ("--x0", float, "VALUE", f"[params] x0 [m] (start of each chain, default "
                                 f"{_RESPONSE_X0})"),
        ("--v0", float, "VALUE", "[params] v0 [m/s]"),
        ("--transient", int, "N", "[run] transient: forcing periods discarded per step"),
        ("--tolerance", float, "TOL", "[run] tolerance of the steady-state test"),
        ("--max-periods", int, "N", "[run] max_periods per step"),
        ("--max-order", int, "N", "[run] max_order: longest response period sought"),
        ("--poincare", int, "N", "[run] poincare: stroboscopic samples kept per step"),
    ])
    for end, kind, help_text in (("start", float, "first omega [rad/s]"),
                                 ("stop", float, "last omega [rad/s]"),
                                 ("num", int, "number of frequencies")):
        sresp.add_argument(f"--omega-{end}", type=kind, metavar="N" if kind is int else
                           "RAD_S", help=f"{help_text} of the omega axis (overrides [sweep] "
                                         "omega; the others keep its values)")
    _add_run_flags(sresp)
    sresp.set_defaults(handler=_response)

    scont = commands.add_parser(
        "continue", help="a branch of forced periodic orbits through folds to netCDF",
        description="Follow a branch of forced periodic orbits in omega (or f0) by "
                    "pseudo-arclength continuation, through folds, with each orbit's "
                    "Floquet multipliers and stability, and locate the special points "
                    "(fold, period doubling, branch point, grazing, stick onset, end of a "
                    "family of orbits in the gap).  The TOML file has [params] (f0 > 0, "
                    "not the continued parameter), [continuation] (parameter, start, "
                    "stop, step, max_points, order; from_file with from_point to switch "
                    "branches at a period doubling or branch point of a branch file), "
                    "[run] (tolerance) and optionally [sweep] of other parameters (one "
                    "branch each); with no file, a built-in example (a resonance curve "
                    "with a hysteresis band).  A file with [curve] instead (from_file, a "
                    "branch file; point, or kind for every special point of a kind; "
                    "parameter, start, stop, step, max_points) follows special points "
                    "of the branch in a second parameter: folds, period doublings, "
                    "grazings, ends of families, into a file of kind curve.")
    scont.add_argument("config", nargs="?", metavar="CONFIG.toml",
                       help="continuation definition ([params], [continuation], [run], "
                            "[sweep])")
    _add_model_flags(scont, with_defaults=False)
    _add_overrides(scont, [
        ("--start", float, "VALUE", "[continuation] start"),
        ("--stop", float, "VALUE", "[continuation] stop"),
        ("--step", float, "VALUE", "[continuation] step (largest change of the parameter)"),
        ("--max-points", int, "N", "[continuation] max_points"),
        ("--order", int, "N", "[continuation] order (period in forcing periods)"),
        ("--tolerance", float, "TOL", "[run] tolerance"),
    ])
    scont.add_argument("--threads", type=int, metavar="N",
                       help="branches run at once (default: all cores)")
    scont.add_argument("--quiet", action="store_true", help="no progress bar")
    scont.add_argument("-o", "--output", required=True, metavar="FILE.nc",
                       help="netCDF file to write")
    scont.set_defaults(handler=_continue)

    splot = commands.add_parser(
        "plot", help="pictures of a run or a sweep file",
        description="Draw a file written by `sweep simulate` (time history, trajectories, "
                    "3-D trajectory, spectrum, animation), by `sweep map` (period "
                    "against amplitude, or a colour map), by `sweep response` "
                    "(resonance curves, bifurcation diagram) or by `sweep continue` (the "
                    "branch with its stability and special points, or its Floquet "
                    "multipliers).  The file's kind is read from its global attributes.")
    splot.add_argument("file", metavar="FILE.nc", help="a file written by sweep")
    splot.add_argument("-o", "--output", required=True, metavar="FIG.png",
                       help="image to write (.png, .pdf, .svg; .gif or .mp4 for an animation)")
    splot.add_argument("--kind",
                       choices=SIMULATION_PLOTS + SWEEP_PLOTS + RESPONSE_PLOTS + BRANCH_PLOTS
                       + CURVE_PLOTS,
                       help="what to draw (default: history for a run, map for a sweep, "
                            "resonance for a response, branch for a branch, curves for "
                            "curves)")
    splot.add_argument("--over", metavar="RESPONSE.nc",
                       help="with a branch file: draw the brute-force up and down sweep of "
                            "a `sweep response` file beneath the branch; with a curve file: "
                            "a response swept in both parameters beneath the curves "
                            "(amplitude as colour, the jumps outlined)")
    splot.add_argument("--along", metavar="PARAM",
                       help="for a sweep or a response: the swept parameter that labels "
                            "the lines (or colours the points)")
    splot.add_argument("--against", metavar="PARAM",
                       help="the swept parameter on the x axis: with --kind bifurcation "
                            "(default: the continued one, omega or f0), or with --kind map "
                            "(each cycle's period against that input)")
    splot.add_argument("--sel", action="append", default=[], metavar="NAME=VALUE",
                       help="for a sweep or a response: draw the slice at this value (the "
                            "nearest) of a swept parameter the picture does not show; "
                            "repeatable (the others are taken at their first value, and the "
                            "title says so)")
    splot.add_argument("--surface", action="store_true",
                       help="with --kind 3d or trajectories: draw the force surface too")
    splot.add_argument("--frames", type=int, default=120, metavar="N",
                       help="with --kind animation: number of frames (default %(default)s)")
    splot.set_defaults(handler=_plot)
    return parser


def _simulate(args: argparse.Namespace) -> None:
    _notice_compiling("simulate")
    from ..io.netcdf import write_netcdf
    from ..model import Params
    from ..forced.response import steady_state
    from ..motion.simulation import simulate

    params = Params(**{name: getattr(args, name) for name in PARAMETERS})
    force = None
    if args.force is not None:
        from ..io.csv_files import read_force

        force = read_force(args.force)
    if args.steady_state:
        if force is not None:
            raise ValueError("--steady-state needs harmonic forcing (--f0, --omega), not "
                             "--force")
        if args.method != "exact" or args.events_only:
            raise ValueError("--steady-state runs the exact stepper and writes the orbit's "
                             "time history: drop --method rk4 / --events-only")
        ds = steady_state(params, args.x0, args.v0, dt=args.dt, transient=args.transient,
                          tolerance=args.tolerance, max_periods=args.max_periods,
                          max_order=args.max_order)
        found = ds.attrs["steady_found"]
        print(f"steady state: {'order ' + str(int(ds.steady_period_ratio)) if found else 'none found'}"
              f" after {int(ds.steady_periods_run)} periods", file=sys.stderr)
    else:
        ds = simulate(params, args.x0, args.v0, t_end=args.t_end, dt=args.dt,
                      method=args.method, output="events" if args.events_only else "full",
                      force=force)
    write_netcdf(ds, args.output)
    summary = (f"amplitude {float(ds.steady_amplitude):g} m" if args.steady_state else
               f"{int(ds.n_cycles)} cycles, status {ds.status.item()}")
    print(f"wrote {args.output}: {ds.sizes.get(TIME, 0)} samples, "
          f"{ds.sizes['event']} events, {summary}", file=sys.stderr)


def _definition_kwargs(args: argparse.Namespace, kind: str, overrides: dict) -> dict:
    """The API's keyword arguments: the TOML file's, then the command line's overrides."""
    from ..io import config

    kwargs = config.load(args.config, kind).run_kwargs()
    params = dict(kwargs.pop("params"))
    for name in PARAMETERS:
        if getattr(args, name, None) is not None:
            params[name] = getattr(args, name)
    kwargs["params"] = params
    kwargs |= {k: v for k, v in overrides.items() if v is not None}
    kwargs["progress"] = _progress_bar(args, kind, "cases" if kind == "map" else
                                       "steady states")
    if args.scheduler or args.local_cluster:
        kwargs["scheduler"] = args.scheduler or "local"
        kwargs.pop("threads", None)
    return kwargs


def _progress_bar(args: argparse.Namespace, kind: str, unit: str):
    """The ``progress`` callable of a long command: a tqdm bar on a terminal (none with
    --quiet), and the place where an interrupt that a library swallowed is raised again."""
    from .progress import ProgressBar

    bar = None if args.quiet else ProgressBar(f"sweep {kind}", unit=unit, disable=None)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar(done, total)
        if _INTERRUPTED:  # the KeyboardInterrupt was swallowed (numba's compiler does)
            raise KeyboardInterrupt

    return progress


def _map(args: argparse.Namespace) -> None:
    _notice_compiling("map")
    from ..batch.runner import run

    kwargs = _definition_kwargs(args, "map", {
        "x0": args.x0, "v0": args.v0, "t_end": args.t_end, "dt": args.dt,
        "method": args.method, "max_cycles": args.max_cycles, "threads": args.threads,
        "compression": args.compression})
    # written block by block as the sweep goes (memory does not grow with the cases),
    # under a temporary name until complete
    with run(**kwargs, output=args.output, period_map=True) as ds:
        print(f"wrote {args.output}: {dict(ds.sizes)}", file=sys.stderr)


def _response(args: argparse.Namespace) -> None:
    _notice_compiling("response")
    import numpy as np

    from ..io.netcdf import write_netcdf
    from ..forced.response import frequency_response

    kwargs = _definition_kwargs(args, "response", {
        "x0": args.x0, "v0": args.v0, "transient": args.transient,
        "tolerance": args.tolerance, "max_periods": args.max_periods,
        "max_order": args.max_order, "poincare": args.poincare, "threads": args.threads})
    _omega_axis(args, kwargs)
    ds = frequency_response(**kwargs)
    _unless_interrupted()
    write_netcdf(ds, args.output)
    found = int(np.isfinite(ds.period_ratio.values).sum())
    print(f"wrote {args.output}: {dict(ds.sizes)}, steady state found for {found} of "
          f"{ds.period_ratio.size} steady states sought", file=sys.stderr)


def _omega_axis(args: argparse.Namespace, kwargs: dict) -> None:
    """--omega-start, --omega-stop, --omega-num: the omega axis of a response, each
    part not given kept from the definition's axis."""
    import numpy as np

    given = {"start": args.omega_start, "stop": args.omega_stop, "num": args.omega_num}
    if all(v is None for v in given.values()):
        return
    axes = kwargs["axes"]
    if "omega" not in axes or next(iter(axes)) != "omega":
        raise ValueError("--omega-start/--omega-stop/--omega-num set the continued omega "
                         "axis; this response continues f0")
    old = np.asarray(axes["omega"], dtype=float)
    start = old[0] if given["start"] is None else given["start"]
    stop = old[-1] if given["stop"] is None else given["stop"]
    num = len(old) if given["num"] is None else given["num"]
    if num < 1:
        raise ValueError(f"--omega-num must be >= 1, got {num}")
    axes["omega"] = np.linspace(start, stop, num)


def _continue(args: argparse.Namespace) -> None:
    _notice_compiling("continue")
    from ..io import config
    from ..forced.branches import continuation
    from ..io.netcdf import write_netcdf

    definition = config.load(args.config, "continue")
    if definition.curve:
        _curves(args, definition)
        return
    kwargs = definition.run_kwargs()
    params = dict(kwargs.pop("params"))
    parameter = kwargs.get("parameter", "omega")
    for name in PARAMETERS:
        if getattr(args, name, None) is not None:
            if name == parameter:
                raise ValueError(f"--{name}: {name} is the continued parameter (give "
                                 "--start and --stop)")
            if name in kwargs.get("axes", {}):
                raise ValueError(f"--{name}: {name} is swept in [sweep] of the file")
            params[name] = getattr(args, name)
    kwargs["params"] = params
    overrides = {"start": args.start, "stop": args.stop, "step": args.step,
                 "max_points": args.max_points, "order": args.order,
                 "tolerance": args.tolerance, "threads": args.threads}
    kwargs |= {k: v for k, v in overrides.items() if v is not None}
    source = kwargs.pop("from_file", None)
    index = kwargs.pop("from_point", None)
    if source is not None:
        kwargs["from_point"] = (_branch_file(source), index)
    ds = continuation(**kwargs, progress=_progress_bar(args, "continue", "parts"))
    _unless_interrupted()
    write_netcdf(ds, args.output)
    ends = ", ".join(sorted(set(str(e) for e in ds.branch_end.values.ravel())))
    found = sum(len(str(s).split()) for s in ds.special.values.ravel())
    print(f"wrote {args.output}: {ds.special.size and int(ds.points.sum())} points on "
          f"{ds.points.size} branch(es) (ended: {ends}), {found} special points",
          file=sys.stderr)


def _branch_file(source: str):
    """The branch file ``source`` (``from_file`` of a continuation or curve file),
    loaded; a one-line error when it is another kind of file."""
    from ..io.netcdf import read_netcdf

    with read_netcdf(source) as branch:
        branch.load()
    if branch.attrs["kind"] != "branch":
        raise ValueError(f"from_file {source!r} is a {branch.attrs['kind']} file, not a "
                         "branch (sweep continue)")
    return branch


def _curves(args: argparse.Namespace, definition) -> None:
    """``sweep continue`` of a [curve] file: each chosen special point of the branch
    file followed in the second parameter, into one file of kind ``curve``."""
    from ..forced.bifurcation import bifurcation_curve, curves_file, special_points
    from ..io.netcdf import write_netcdf

    given = [f"--{name}" for name in PARAMETERS if getattr(args, name, None) is not None]
    given += ["--order"] if args.order is not None else []
    if given:
        raise ValueError(f"{given[0]}: a [curve] file takes the oscillator and the order "
                         "from its branch file")
    curve = dict(definition.curve)
    branch = _branch_file(curve.pop("from_file"))
    overrides = {"start": args.start, "stop": args.stop, "step": args.step,
                 "max_points": args.max_points, "tolerance": args.tolerance}
    curve |= definition.run | {k: v for k, v in overrides.items() if v is not None}
    chosen = [curve.pop("point")] if "point" in curve else \
        special_points(branch, curve["kind"])
    curves = [bifurcation_curve(branch, i, **curve) for i in chosen]
    ds = curves_file(curves)
    write_netcdf(ds, args.output)
    found = sum(len(str(s).split()) for s in ds.special.values.ravel())
    print(f"wrote {args.output}: {len(curves)} curve(s) of "
          f"{', '.join(sorted(set(c.attrs['curve'] for c in curves)))} in "
          f"{ds.attrs['parameters'].replace(' ', ' and ')}, {int(ds.points.sum())} points, "
          f"{found} codimension-two points", file=sys.stderr)


SIMULATION_PLOTS = ("history", "trajectories", "3d", "spectrum", "animation")
SWEEP_PLOTS = ("map", "map-image")
RESPONSE_PLOTS = ("resonance", "bifurcation")
BRANCH_PLOTS = ("branch", "multipliers")
CURVE_PLOTS = ("curves",)


def _plot(args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot
    from ..io.netcdf import read_netcdf

    with read_netcdf(args.file) as ds:
        ds.load()
    file_kind = ds.attrs["kind"]
    allowed = {"simulation": SIMULATION_PLOTS, "sweep": SWEEP_PLOTS,
               "response": RESPONSE_PLOTS, "branch": BRANCH_PLOTS,
               "curve": CURVE_PLOTS}.get(file_kind, ())
    kind = args.kind or (allowed[0] if allowed else None)
    if kind not in allowed:
        raise ValueError(f"--kind {kind} does not apply to a file of kind {file_kind!r}; "
                         f"allowed: {', '.join(allowed) or 'none yet'}")
    over = None
    if args.over is not None:
        if file_kind not in ("branch", "curve"):
            raise ValueError("--over applies to a branch or curve file (sweep continue)")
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
        ds, against=args.against, along=args.along, sel=sel),
    "branch": lambda plot, ds, args, sel, over: plot.branch(
        ds, over=over, along=args.along, sel=sel),
    "multipliers": lambda plot, ds, args, sel, over: plot.multipliers(ds, sel=sel),
    "curves": lambda plot, ds, args, sel, over: plot.curves(ds, over=over),
}
assert set(PLOTTERS) | {"animation"} == set(SIMULATION_PLOTS + SWEEP_PLOTS + RESPONSE_PLOTS
                                             + BRANCH_PLOTS + CURVE_PLOTS)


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


_INTERRUPTED = False


def _notice_compiling(command: str) -> None:
    """Have the API say on stderr when it compiles the kernels: only when they are not
    cached yet, and only once it has checked the inputs."""
    from ..motion import checks

    def notice() -> None:
        print(f"sweep {command}: compiling the numba kernels (the first run after an "
              "install; cached for later runs)", file=sys.stderr, flush=True)

    checks.compile_notice = notice


def _unless_interrupted() -> None:
    """Raise KeyboardInterrupt for an interrupt that a library swallowed (numba's
    compiler, Dask's shutdown): an interrupted run writes no file."""
    if _INTERRUPTED:
        raise KeyboardInterrupt


def _interrupt(signum, frame):
    """SIGINT and SIGTERM: raise KeyboardInterrupt, and remember it, because an interrupt
    that lands while numba compiles a kernel can be swallowed there; the sweep's
    progress callback raises it again after the block."""
    global _INTERRUPTED
    _INTERRUPTED = True
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sweep`` console command; returns the exit status."""
    parser = _build_parser()
    args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else argv))
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    # both signals end a run, leaving no file; the caller's handlers come back after it
    handlers = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    global _INTERRUPTED
    _INTERRUPTED = False
    try:
        # warnings of the API (a capped thread count, the event bound) as one-line notes
        # on stderr, each once per command
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = lambda message, *_, **__: print(
                f"sweep {args.command}: note: {message}", file=sys.stderr)
            args.handler(args)
    except ValueError as err:
        print(f"sweep {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sweep {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        if "sweep.motion.checks" in sys.modules:  # the notice belongs to this command only
            sys.modules["sweep.motion.checks"].compile_notice = None
    return 0


