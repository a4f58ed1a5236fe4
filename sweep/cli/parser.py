"""The parser of the ``sweep`` command: one sub-parser per sub-command, the flags they
share, and the pictures ``sweep plot`` draws of each kind of file.  It imports nothing
of the API, so that ``sweep --help`` loads neither numba nor xarray."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping

from .._names import (
    COMPRESSION_NAMES, DEFAULT_COMPRESSION, DEFAULT_MAX_CYCLES, DISTRIBUTION,
    LYAPUNOV_DEFAULTS, METHOD_NAMES, PARAMETER_DEFAULTS, PARAMETERS, RESPONSE_DEFAULTS,
    RESPONSE_START, RUN_DEFAULTS,
)
from .._version import __version__
from ..io.terminal import OneLineParser as _Parser

#: What ``sweep plot --kind`` draws of each kind of file (the first: the default).
PLOT_KINDS = {
    "simulation": ("history", "trajectories", "3d", "spectrum", "animation"),
    "sweep": ("map", "map-image"),
    "response": ("resonance", "bifurcation"),
    "branch": ("branch", "multipliers"),
    "curve": ("curves",),
    "basins": ("basins",),
    "attractors": ("attractors",),
}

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


#: The flags of a steady-state search (``sweep response`` at each step, ``sweep basins``
#: from each start).
STEADY_OVERRIDES = [
    ("--transient", int, "N", "[run] transient: forcing periods run before the test"),
    ("--tolerance", float, "TOL", "[run] tolerance of the steady-state test"),
    ("--max-periods", int, "N", "[run] max_periods: forcing periods run at most"),
    ("--max-order", int, "N", "[run] max_order: longest period sought"),
]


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


def build_parser(handlers: Mapping[str, Callable[[argparse.Namespace], None]]
                 ) -> argparse.ArgumentParser:
    """The ``sweep`` parser; ``handlers`` maps each sub-command to the function that runs
    it (``args.handler``)."""
    parser = _Parser(
        prog="sweep",
        description="Simulate an oscillator with clearance, viscous damping and dry "
                    "friction (stick-slip).")
    parser.add_argument("--version", action="version",
                        version=f"%(prog)s {__version__} ({DISTRIBUTION})")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND",
                                     parser_class=_Parser)
    for name in ("simulate", "map", "response", "basins", "continue", "plot"):
        _SUB_PARSERS[name](commands, handlers[name])
    return parser


def _simulate_parser(commands, handler) -> None:
    """``sweep simulate``: one run."""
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
    sim.set_defaults(handler=handler)


def _map_parser(commands, handler) -> None:
    """``sweep map``: a sweep and its amplitude-period map."""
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
    smap.set_defaults(handler=handler)


def _response_parser(commands, handler) -> None:
    """``sweep response``: a frequency response."""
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
        *STEADY_OVERRIDES,
        ("--poincare", int, "N", "[run] poincare: stroboscopic samples kept per step"),
    ])
    sresp.add_argument("--lyapunov", type=int, nargs="?", const=LYAPUNOV_DEFAULTS["response"],
                       metavar="N", help="overrides [run] lyapunov: the largest Lyapunov "
                                         "exponent at each step, over N forcing periods "
                                         f"(alone: {LYAPUNOV_DEFAULTS['response']}; 0: "
                                         "none)")
    for end, kind, help_text in (("start", float, "first omega [rad/s]"),
                                 ("stop", float, "last omega [rad/s]"),
                                 ("num", int, "number of frequencies")):
        sresp.add_argument(f"--omega-{end}", type=kind, metavar="N" if kind is int else
                           "RAD_S", help=f"{help_text} of the omega axis (overrides [sweep] "
                                         "omega; the others keep its values)")
    _add_run_flags(sresp)
    sresp.set_defaults(handler=handler)


def _continue_parser(commands, handler) -> None:
    """``sweep continue``: a branch of periodic orbits, or curves of its special points."""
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
    scont.set_defaults(handler=handler)


def _basins_parser(commands, handler) -> None:
    """``sweep basins``: the attractors of a forced oscillator and their basins."""
    sbas = commands.add_parser(
        "basins", help="basins of attraction of a forced oscillator to netCDF",
        description="Run every start of a grid of (x0, v0) at forcing phase 0 to its "
                    "periodic steady state, group the runs into attractors, solve each "
                    "attractor as a periodic orbit by shooting (Floquet multipliers, "
                    "stability, its largest Lyapunov exponent) and write the basin map and "
                    "each attractor's basin fraction to netCDF.  The TOML file has the "
                    "oscillator and its forcing in [params] and exactly x0 and v0 in "
                    "[sweep]; with no file, a built-in example (three coexisting "
                    "attractors inside a jump region).")
    sbas.add_argument("config", nargs="?", metavar="CONFIG.toml",
                      help="basins definition ([params] with f0 and omega, [sweep] with x0 "
                           "and v0, [run])")
    _add_model_flags(sbas, with_defaults=False)
    _add_overrides(sbas, [
        *STEADY_OVERRIDES,
        ("--group-tolerance", float, "TOL", "[run] group_tolerance: how close two runs' "
                                            "stroboscopic points are to be one attractor"),
    ])
    _add_run_flags(sbas)
    sbas.set_defaults(handler=handler)


def _plot_parser(commands, handler) -> None:
    """``sweep plot``: pictures of a file."""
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
                       choices=[kind for kinds in PLOT_KINDS.values() for kind in kinds],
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
    splot.add_argument("--colour-by", choices=["lyapunov"],
                       help="with --kind bifurcation: colour each point by the largest "
                            "Lyapunov exponent of its step (a response run with "
                            "--lyapunov)")
    splot.add_argument("--surface", action="store_true",
                       help="with --kind 3d or trajectories: draw the force surface too")
    splot.add_argument("--frames", type=int, default=120, metavar="N",
                       help="with --kind animation: number of frames (default %(default)s)")
    splot.set_defaults(handler=handler)


#: The sub-parser of each sub-command.
_SUB_PARSERS = {"simulate": _simulate_parser, "map": _map_parser,
                "response": _response_parser, "basins": _basins_parser,
                "continue": _continue_parser,
                "plot": _plot_parser}
