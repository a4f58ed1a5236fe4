"""The ``sweep`` command: what each sub-command runs, over the package's API, and
``main``.  The parser is ``parser.py``, ``sweep plot`` is ``plot_command.py``.

The API (numpy, numba, xarray) is imported by each sub-command when it runs, after the
signal handlers are set: ``sweep --help`` loads none of it, and a Ctrl-C while it loads
ends like any other interrupt.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

from .._names import PARAMETERS, TIME
from ..io.terminal import (exit_with, join_negative_values, raise_if_interrupted,
                           run_command)
from .parser import build_parser
from .plot_command import plot_file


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
        order = f"order {int(ds.steady_period_ratio)}" if found else "none found"
        print(f"steady state: {order} after {int(ds.steady_periods_run)} periods",
              file=sys.stderr)
    else:
        ds = simulate(params, args.x0, args.v0, t_end=args.t_end, dt=args.dt,
                      method=args.method, output="events" if args.events_only else "full",
                      force=force)
    write_netcdf(ds, args.output)
    summary = (f"amplitude {float(ds.steady_amplitude):g} m" if args.steady_state else
               f"{_cycles(ds)}, status {ds.status.item()}")
    print(f"wrote {args.output}: {ds.sizes.get(TIME, 0)} samples, "
          f"{ds.sizes['event']} events, {summary}", file=sys.stderr)


def _definition_kwargs(args: argparse.Namespace, kind: str, overrides: dict) -> dict:
    """The API's keyword arguments: the TOML file's, then the command line's overrides (a
    flag for a parameter the file sweeps leaves that axis with the flag's value alone)."""
    from ..io import config

    kwargs = config.load(args.config, kind).run_kwargs()
    params = dict(kwargs.pop("params"))
    axes = kwargs.get("axes", {})
    for name in PARAMETERS:
        if getattr(args, name, None) is not None:
            if name in axes:  # a swept parameter given a value: that value alone
                axes[name] = [getattr(args, name)]
            else:
                params[name] = getattr(args, name)
    kwargs["params"] = params
    kwargs |= {k: v for k, v in overrides.items() if v is not None}
    units = {"map": "cases", "basins": "starts"}
    kwargs["progress"] = _progress_bar(args, kind, units.get(kind, "steady states"))
    if args.scheduler or args.local_cluster:
        from ..batch.distributed import distributed

        distributed()  # before anything runs: Dask is an optional part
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
        raise_if_interrupted()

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
        "max_order": args.max_order, "poincare": args.poincare, "lyapunov": args.lyapunov,
        "threads": args.threads})
    _omega_axis(args, kwargs)
    ds = frequency_response(**kwargs)
    raise_if_interrupted()
    write_netcdf(ds, args.output)
    found = int(np.isfinite(ds.period_ratio.values).sum())
    print(f"wrote {args.output}: {dict(ds.sizes)}, steady state found for {found} of "
          f"{ds.period_ratio.size} steady states sought", file=sys.stderr)


def _basins(args: argparse.Namespace) -> None:
    _notice_compiling("basins")
    from ..forced.basins import basins

    kwargs = _definition_kwargs(args, "basins", {
        "transient": args.transient, "tolerance": args.tolerance,
        "max_periods": args.max_periods, "max_order": args.max_order,
        "group_tolerance": args.group_tolerance, "threads": args.threads})
    kwargs["starts"] = kwargs.pop("axes")
    # written block by block as the starts finish, under a temporary name until complete
    ds = basins(**kwargs, output=args.output)
    raise_if_interrupted()
    found = ", ".join(f"{kind} of order {order}: {100 * f:.1f} %" for kind, order, f in
                      zip(ds.attractor_kind.values, ds.attractor_order.values,
                          ds.basin_fraction.values))
    print(f"wrote {args.output}: {ds.sizes['attractor']} attractors ({found}), "
          f"{100 * float(ds.unresolved_fraction):.1f} % of {ds.basin.size} starts "
          "unresolved", file=sys.stderr)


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
    raise_if_interrupted()
    write_netcdf(ds, args.output)
    ends = ", ".join(sorted(set(str(e) for e in ds.branch_end.values.ravel())))
    found = sum(len(str(s).split()) for s in ds.special.values.ravel())
    print(f"wrote {args.output}: {ds.special.size and int(ds.points.sum())} points on "
          f"{ds.points.size} branch(es) (ended: {ends}), {found} special points",
          file=sys.stderr)


def _cycles(ds) -> str:
    """What a run's ``cycle`` axis holds: one entry per maximum, the last without the
    next maximum its period and amplitude need."""
    n, slots = int(ds.n_cycles), ds.sizes["cycle"]
    if slots == n:
        return f"{n} cycles"
    return (f"{n} cycles ({slots} maxima on the cycle axis: the last {slots - n} without "
            "a next maximum, period and amplitude NaN)")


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



def _notice_compiling(command: str) -> None:
    from ..motion.checks import notice_compiling

    notice_compiling(f"sweep {command}")


def command() -> None:
    """The console entry point: ``main``, then exit with its status (after a signal at
    once, ``io.terminal.exit_with``)."""
    exit_with(main())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sweep`` console command; returns the exit status."""
    parser = build_parser({"simulate": _simulate, "map": _map, "response": _response,
                           "basins": _basins,
                           "continue": _continue, "plot": plot_file})
    args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else argv))
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2

    def work() -> None:
        # warnings of the API (a capped thread count, the event bound) as one-line notes
        # on stderr, each once per command
        with warnings.catch_warnings():
            warnings.simplefilter("default", RuntimeWarning)
            warnings.showwarning = lambda message, *_, **__: print(
                f"sweep {args.command}: note: {message}", file=sys.stderr)
            args.handler(args)

    try:
        # both signals end a run, leaving no file
        return run_command(f"sweep {args.command}", work)
    finally:
        if "sweep.motion.checks" in sys.modules:  # the notice belongs to this command only
            sys.modules["sweep.motion.checks"].compile_notice = None
