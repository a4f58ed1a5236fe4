"""The ``identify`` command: argument parsing only, over ``identify.fit``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sweep import __version__
from sweep.io.terminal import OneLineParser as _Parser
from sweep.io.terminal import (exit_with, join_negative_values, print_quietly,
                               raise_if_interrupted, run_command)

from .options import DEFAULT_BOOT, INTERVALS, UNIT_FLAGS, UNITS


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="identify",
                description="Fit k1, k2, l, c, ffmax, the gap's two edges and a constant "
                            "force (and, with a measured force, the mass) to measured or "
                            "simulated x-a data (CSV with a header row, or netCDF), free or "
                            "forced, one record or several of one rig.  What the data cannot "
                            "determine is reported undetermined, with the reason and bounds.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__} (gapvib)")
    p.add_argument("data", metavar="DATA", nargs="+",
                   help="CSV (columns t,x,a[,v][,f]) or netCDF files; several records of "
                        "one rig are fitted together (one parameter set, one sensor frame)")
    p.add_argument("-o", "--output", required=True, metavar="FIT.json",
                   help="JSON file for the estimates")
    p.add_argument("--m", type=float, default=None, metavar="KG",
                   help="mass [kg]; needed for CSV (unless --fit-m), taken from the "
                        "attribute m of a netCDF file written by sweep simulate when not "
                        "given (a file whose m disagrees with --m is refused)")
    p.add_argument("--time-col", default="t", help="name of the time column (default t)")
    p.add_argument("--x-col", default="x", help="name of the displacement column (default x)")
    p.add_argument("--a-col", default="a", help="name of the acceleration column (default a)")
    p.add_argument("--v-col", default="v", help="name of the velocity column, used when "
                                                "present (default v)")
    p.add_argument("--f-col", default="f",
                   help="name of the column of the measured force on the mass [N], used "
                        "when present (default f); a netCDF file from sweep simulate with "
                        "forcing gets its f0 cos(omega t)")
    for signal, (flag, _) in UNIT_FLAGS.items():
        units = UNITS[signal]
        p.add_argument(flag, choices=list(units), default=next(iter(units)),
                       help=f"unit of the {signal} column (default %(default)s; converted to "
                            "SI before the fit, which checks a against d2x/dt2 first)")
    p.add_argument("--own-offsets", action="store_true",
                   help="several records in different sensor frames: shift each into the "
                        "first one's by its own offset (otherwise records whose gap edges "
                        "disagree are refused)")
    p.add_argument("--fit-m", action="store_true",
                   help="estimate the mass too (needs a measured force)")
    p.add_argument("--no-v", action="store_true",
                   help="ignore a velocity column and estimate v from x")
    p.add_argument("--intervals", choices=INTERVALS, default="wald",
                   help="interval method: wald (default; from the output error's "
                        "Jacobian) or bootstrap (refits over noise)")
    p.add_argument("--n-boot", type=int, default=DEFAULT_BOOT,
                   help="bootstrap refits (default %(default)s)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the bootstrap's noise (default %(default)s)")
    p.add_argument("--equation-error", action="store_true",
                   help="stop at the equation-error fit (no output-error refinement, "
                        "which simulates the model and matches x and a)")
    p.add_argument("--plot", metavar="FIT.png",
                   help="write the restoring force against x with the fitted spring law, and "
                        "the residuals of each record")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``identify`` console command; returns the exit status."""
    args = _build_parser().parse_args(join_negative_values(sys.argv[1:] if argv is None
                                                           else argv))
    try:
        return run_command("identify", lambda: _identify(args))
    finally:
        if "sweep.motion.checks" in sys.modules:  # the notice belongs to this command only
            sys.modules["sweep.motion.checks"].compile_notice = None


def command() -> None:
    """The console entry point: ``main``, then exit with its status (after a signal at
    once)."""
    exit_with(main())


def _identify(args) -> None:
    # numpy, numba and scipy load here, once an interrupt ends the command in one line
    from sweep.motion.checks import notice_compiling

    from .api import fit_records
    from .data import load

    notice_compiling("identify")

    records = [load(path, time=args.time_col, x=args.x_col, a=args.a_col,
                    v=None if args.no_v else args.v_col,
                    f=None if args.f_col == "f" else args.f_col) for path in args.data]
    if args.m is None and not args.fit_m and all(r.m is None for r in records):
        raise ValueError("the mass is needed: give --m KG (a CSV file does not carry "
                         "it; a netCDF file written by sweep simulate does)")
    result = fit_records(records, args.m, fit_m=args.fit_m, intervals=args.intervals,
                         n_boot=args.n_boot, seed=args.seed,
                         output_error=not args.equation_error, time_unit=args.time_unit,
                         x_unit=args.x_unit, a_unit=args.a_unit,
                         own_offsets=args.own_offsets)
    if args.m is not None and not args.fit_m:
        result.m_source = "given by --m"
    raise_if_interrupted()
    result.to_json(args.output)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from .plot import fit_diagnostics

        fit_diagnostics(result, records=records).savefig(args.plot, dpi=120)
    # the files first: a reader that closes the pipe early (| head) loses none
    print_quietly(result.table())


if __name__ == "__main__":  # pragma: no cover
    command()
