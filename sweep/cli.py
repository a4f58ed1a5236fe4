"""The ``sweep`` command: argument parsing only, over the package's API (GUIDE 5)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ._version import __version__
from .common import METHODS
from .io import DISTRIBUTION, write_netcdf
from .model import PARAMETER_INFO, Params
from .simulate import simulate

#: Defaults of a run: the paper's first case (Kostek, Figs. 2 and 3).
RUN_DEFAULTS = {"x0": 3.0, "v0": 0.0, "t_end": 30.0, "dt": 1e-3, "method": "exact"}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse's hook
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_model_flags(parser: argparse.ArgumentParser) -> None:
    defaults = Params()
    for name, (unit, long_name) in PARAMETER_INFO.items():
        if name in ("f0", "omega"):
            continue  # reserved for forcing
        parser.add_argument(f"--{name}", type=float, default=getattr(defaults, name),
                            metavar="VALUE",
                            help=f"{long_name} [{unit}] (default {getattr(defaults, name)})")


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
        description="Simulate one free-vibration run and write x, v, a, the located "
                    "events and the cycle metrics to netCDF.  Every flag defaults to the "
                    "paper's first case.")
    _add_model_flags(sim)
    sim.add_argument("--x0", type=float, default=RUN_DEFAULTS["x0"], metavar="VALUE",
                     help="initial displacement [m] (default 3)")
    sim.add_argument("--v0", type=float, default=RUN_DEFAULTS["v0"], metavar="VALUE",
                     help="initial velocity [m/s] (default 0)")
    sim.add_argument("--t-end", type=float, default=RUN_DEFAULTS["t_end"], metavar="S",
                     help="end time [s] (default 30)")
    sim.add_argument("--dt", type=float, default=RUN_DEFAULTS["dt"], metavar="S",
                     help="output step [s] (default 1e-3)")
    sim.add_argument("--method", default=RUN_DEFAULTS["method"], choices=sorted(METHODS),
                     help="stepper (default exact)")
    sim.add_argument("--events-only", action="store_true",
                     help="store only the located events and the cycle metrics, not the "
                          "time history (for runs too long to store)")
    sim.add_argument("-o", "--output", required=True, metavar="FILE.nc",
                     help="netCDF file to write")
    sim.set_defaults(handler=_simulate)
    return parser


def _simulate(args: argparse.Namespace) -> None:
    params = Params(**{name: getattr(args, name) for name in PARAMETER_INFO
                       if name not in ("f0", "omega")})
    ds = simulate(params, args.x0, args.v0, t_end=args.t_end, dt=args.dt,
                  method=args.method, output="events" if args.events_only else "full")
    write_netcdf(ds, args.output)
    print(f"wrote {args.output}: {ds.sizes.get('time', 0)} samples, "
          f"{ds.sizes['event']} events, {int(ds.n_cycles)} cycles, "
          f"status {ds.status.item()}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sweep`` console command; returns the exit status."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        args.handler(args)
    except ValueError as err:
        print(f"sweep {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sweep {args.command}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
