"""Work-precision report: error against wall time for every method on hard cases.

    python scripts/work_precision.py [--out docs] [--cap 10] [--quick]

Cases: the paper's A, B, C and three hard ones (a graze with friction that enters
spring 1 by 1e-10 m and sticks there; a stick 1e-6 below the threshold, which slides one
more tiny half-cycle; a very stiff asymmetric pair k1/k2 = 1e4).  Methods: the project's
``exact`` and ``rk4`` over a range of dt; a naive fixed-step RK4 that steps over the
switching surfaces (written here, as the textbook baseline); scipy ``solve_ivp`` with
RK45, DOP853, LSODA and Radau over a range of rtol, with event restarts and without
events (``np.sign`` friction).  Each run is capped at --cap seconds; a run that hits the
cap is recorded as such.

Errors, against a reference of the script's own (the ``exact`` stepper, checked here
against eq. 8 where it applies and against scipy DOP853 with event restarts at
rtol = atol = 1e-13): the largest error of the first turning-point times (up to 8),
of the per-cycle periods, and of the rest position (cases that stick).  Methods without
events give turning points as the sign changes of v on their output grid, linearly
interpolated.  Wall time per case: median of repeated runs after compilation.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

# the independent baselines (scipy with event restarts, naive RK4) are the tests' own
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from baselines import TimeCap, naive_rk4, scipy_events, scipy_sign  # noqa: E402
from bench_simulate import machine  # noqa: E402
from sweep import METHODS, Params, simulate  # noqa: E402
from sweep.motion.checks import check_time_grid  # noqa: E402
from sweep.model import is_turning_point  # noqa: E402
from sweep.motion.simulation import run_kernel  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_F_STAR = math.sqrt(112.0 / 3.0) - 4.0  # |Fs| at case A's first minimum
CASES = {
    "A (undamped)": (Params(), 3.0, 30.0),
    "B (c = 0.3)": (Params(c=0.3), 3.0, 30.0),
    "C (ffmax = 0.9)": (Params(ffmax=0.9), 3.0, 30.0),
    "graze with friction": (Params(ffmax=0.9), -0.9325485849395785, 30.0),
    "stick at the threshold": (Params(ffmax=_F_STAR * (1 - 1e-6)), 3.0, 30.0),
    "stiff asymmetric k1/k2 = 1e4": (Params(k1=1e4, k2=1.0), 1.01, 30.0),
}
N_TURNS = 8


def metrics_from_events(ds):
    kinds = ds.event_kind.values
    turning = is_turning_point(kinds)
    t = ds.event_time.values[turning][:N_TURNS]
    periods = ds.period.values[np.isfinite(ds.period.values)]
    rest = float(ds.rest_position) if ds.status.item() == "stuck" else math.nan
    return t, periods, rest


def metrics_from_turning(tp, final):
    """From a list of (t, x) turning points, with t = 0 first, and the final state."""
    t = np.array([q[0] for q in tp])[:N_TURNS]
    x = np.array([q[1] for q in tp])
    maxima = _maxima(np.array([q[0] for q in tp]), x)
    rest = final[2] if final[0] == "stick" else math.nan
    return t, np.diff(maxima), rest


def _maxima(t, x):
    """Times of the maxima among alternating turning points."""
    if len(x) < 2:
        return t[:1]
    first_is_max = x[0] > x[1]
    return t[0 if first_is_max else 1::2]


def metrics_from_samples(t, x, v):
    """Turning points as sign changes of v, linearly interpolated (plus t = 0)."""
    s = np.sign(v)
    idx = np.flatnonzero((s[:-1] != 0) & (s[:-1] != s[1:]))
    frac = v[idx] / (v[idx] - v[idx + 1])
    tz = t[idx] + frac * (t[idx + 1] - t[idx])
    xz = x[idx] + frac * (x[idx + 1] - x[idx])
    tt = np.r_[0.0, tz] if v[0] == 0 else tz
    xx = np.r_[x[0], xz] if v[0] == 0 else xz
    return tt[:N_TURNS], np.diff(_maxima(tt, xx)), math.nan


def error(ref, got):
    t_r, p_r, rest_r = ref
    t_g, p_g, rest_g = got
    n = min(len(t_r), len(t_g))
    e_t = float(np.max(np.abs(t_g[:n] - t_r[:n]))) if n else math.nan
    m = min(len(p_r), len(p_g))
    e_p = float(np.max(np.abs(p_g[:m] - p_r[:m]))) if m else math.nan
    e_rest = abs(rest_g - rest_r) if np.isfinite(rest_r) else math.nan
    return e_t, e_p, e_rest


def timed(fun, cap, repeats):
    t0 = time.perf_counter()
    out = fun()
    first = time.perf_counter() - t0
    if first > cap:
        raise TimeCap
    times = [first]
    for _ in range(repeats - 1 if first < 0.5 else 0):
        t0 = time.perf_counter()
        fun()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run_case(name, params, x0, t_end, settings, cap, repeats):
    p = params
    ref_ds = simulate(p, x0, t_end=t_end, dt=1e-3, output="events")
    ref = metrics_from_events(ref_ds)
    checks = reference_checks(p, x0, t_end, ref)
    rows = []

    def add(method, setting, fun, metrics, result=None):
        """Time ``fun``; the errors come from ``metrics(result())`` (default: fun's output)."""
        try:
            wall, out = timed(fun, cap, repeats)
            got = metrics(out if result is None else result())
            note = "" if len(got[0]) == len(ref[0]) else (
                f"{len(got[0])} turning points in the first {N_TURNS}, not {len(ref[0])}")
            rows.append(dict(method=method, setting=setting, wall=wall,
                             err=error(ref, got), note=note))
        except TimeCap:
            rows.append(dict(method=method, setting=setting, wall=cap,
                             err=(math.nan,) * 3, note=f"hit the {cap:g} s cap"))
        except Exception as err:  # a baseline that fails outright is a result too
            rows.append(dict(method=method, setting=setting, wall=math.nan,
                             err=(math.nan,) * 3, note=f"failed: {type(err).__name__}"))

    for method in ("exact", "rk4"):
        for dt in settings["dt"][method]:
            if method == "rk4" and dt * p.largest_rate() > 2.78:
                continue
            grid = check_time_grid(p, t_end, dt, method)
            code = METHODS[method][0]
            # timed: the jitted driver alone (events only), what a sweep pays per case
            add(method, f"dt={dt:g}",
                lambda: run_kernel(p, x0, 0.0, grid, code, False),
                metrics_from_events,
                lambda: simulate(p, x0, t_end=t_end, dt=dt, method=method, output="events"))
    for dt in settings["naive"]:
        add("naive RK4 (steps over switches)", f"dt={dt:g}",
            lambda: (np.arange(int(round(t_end / dt)) + 1) * dt,
                     *naive_rk4(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, x0, 0.0, t_end, dt,
                                cap=cap)),
            lambda out: metrics_from_samples(*out))
    t_eval = np.linspace(0.0, t_end, int(round(t_end / 1e-3)) + 1)
    for solver in settings["scipy"]:
        for rtol in settings["rtol"]:
            add(f"scipy {solver} + event restarts", f"rtol={rtol:g}",
                lambda: scipy_events(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, x0, 0.0, t_end,
                                     rtol=rtol, atol=rtol * 1e-3, method=solver, cap=cap),
                lambda out: metrics_from_turning(*out))
            add(f"scipy {solver}, np.sign, no events", f"rtol={rtol:g}",
                lambda: (t_eval, *scipy_sign(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, x0, 0.0,
                                             t_end, t_eval, rtol, atol=rtol * 1e-3,
                                             method=solver, cap=cap, velocity=True)),
                lambda out: metrics_from_samples(*out))
    return rows, checks


def reference_checks(p, x0, t_end, ref):
    """The reference against eq. 8 (undamped, frictionless) and scipy at 1e-13."""
    lines = []
    if p.c == 0 and p.ffmax == 0:
        vmax = math.sqrt(p.k1 / p.m) * (x0 - p.l)
        eq8 = math.pi * math.sqrt(p.m / p.k1) + math.pi * math.sqrt(p.m / p.k2) + 2 * p.l / vmax
        lines.append(f"periods against eq. 8: {np.max(np.abs(ref[1] - eq8)):.1e} s")
    tp, final = scipy_events(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, x0, 0.0, t_end)
    e = error(ref, metrics_from_turning(tp, final))
    lines.append(f"against scipy DOP853 + events, rtol = atol = 1e-13: turning times "
                 f"{e[0]:.1e} s, periods {e[1]:.1e} s"
                 + (f", rest position {e[2]:.1e} m" if np.isfinite(e[2]) else ""))
    return lines


def fmt(x, spec=".1e"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def write_report(results, out_dir, cap, args):
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = ["# Work against precision", "",
             f"Measured by `python scripts/work_precision.py{' --quick' if args.quick else ''}`"
             f" on {machine()}, 2 cores; each run capped at {cap:g} s. Errors are the "
             "largest absolute errors of the first turning-point times and of the "
             "per-cycle periods [s], and of the rest position [m] for the cases that "
             "stick, against the `exact` stepper, itself checked as listed under each "
             "case; where a method finds a different number of turning points the note "
             "says so and the error is over those it has. Time is the wall time per case "
             "(median of repeats after compilation; for `exact` and `rk4` the jitted "
             "driver alone, without building the Dataset, about 1 ms more); ratio is "
             "that time over the fastest run in the case.", ""]
    lines += SUMMARY
    for name, (rows, checks) in results.items():
        fastest = min(r["wall"] for r in rows if np.isfinite(r["wall"]) and
                      "cap" not in r["note"])
        lines += ["", f"## {name}", "", "Reference checks: " + "; ".join(checks) + ".", "",
                  "| method | setting | error t_turn [s] | error period [s] | "
                  "error rest [m] | time per case [s] | ratio | note |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in rows:
            e_t, e_p, e_r = r["err"]
            ratio = r["wall"] / fastest if np.isfinite(r["wall"]) else math.nan
            lines.append(f"| {r['method']} | {r['setting']} | {fmt(e_t)} | {fmt(e_p)} | "
                         f"{fmt(e_r)} | {fmt(r['wall'], '.3g')} | {fmt(ratio, '.3g')} | "
                         f"{r['note']} |")
    (out_dir / "work-precision.md").write_text("\n".join(lines) + "\n")
    plot(results, out_dir / "work-precision.png")


SUMMARY = [
    "## What the figures show", "",
    "- The `exact` stepper is at the bottom left of every panel: its errors are "
    "rounding (0 to 1e-13 s; a zero is drawn at 1e-16) at every dt, and a case costs "
    "11 to 24 microseconds, the same at every dt, because it goes from event to event.",
    "- `rk4` with located events keeps order 4 (16 times smaller errors per halving of dt) "
    "down to 1e-12 s at dt = 1e-3 on the paper's cases, for 0.02 to 1.4 ms per case; on "
    "the stiff pair its stability bound (dt <= 2.8e-2 / sqrt(k1/m)) forces dt <= 2.5e-3 "
    "and it needs 5 ms for 3e-9 s.",
    "- The naive RK4 that steps over the switching surfaces falls to first order where "
    "friction switches; it finds the wrong number of turning points in the graze and "
    "threshold cases (those rows say so) and is drawn only where it finds them all.",
    "- scipy with event restarts is accurate (DOP853 at rtol 1e-10 reaches 1e-10 s) at 1 to "
    "80 ms per case; without events, `np.sign` friction makes every scipy solver slow "
    "(C, graze, threshold: most runs hit the 10 s cap) or wrong (a different number of "
    "turning points).",
    "- Where the project is not the best: these times exclude the first call, which "
    "compiles or loads the numba kernels (about 0.2 s from the cache, about 17 s "
    "without), "
    "and through `sweep.simulate` each call also pays about 1 ms to build its Dataset: "
    "for a single run at loose accuracy, scipy with event restarts at rtol 1e-4 (0.9 to "
    "2.1 ms on the graze and threshold cases) costs about as much end to end.  "
    "On the threshold case `rk4`'s error stops "
    "falling near 4e-11 s (the last half-cycle's amplitude is 2e-6 of the motion, so its "
    "velocity zero is ill-conditioned), and scipy DOP853 at rtol = atol = 1e-13 differs "
    "from the reference there by 6e-9 s for the same reason.  The exact stepper serves "
    "piecewise-linear force laws only; `rk4` and scipy take any.",
]


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    cols = 3
    rows_n = math.ceil(n / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(5.2 * cols, 4.2 * rows_n + 1.2),
                             squeeze=False)
    methods = list(dict.fromkeys(r["method"] for rows, _ in results.values() for r in rows))
    colours = matplotlib.colormaps["tab20"]
    for ax, (name, (rows, _)) in zip(axes.flat, results.items()):
        for i, method in enumerate(methods):
            # runs that found a different number of turning points are not drawn
            pts = [(r["wall"], r["err"][0]) for r in rows
                   if r["method"] == method and np.isfinite(r["err"][0]) and not r["note"]]
            if pts:
                w, e = zip(*sorted(pts))
                ax.loglog(w, np.maximum(e, 1e-16), marker="os^vD<>ph*Xd"[i % 12], ms=4,
                          lw=1.2 if i < 3 else 0.9, color=colours(i % 20), label=method)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("wall time per case [s]")
        ax.set_ylabel("error of turning-point times [s]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    handles, labels = [], []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.1 if rows_n > 1 else 0.18, 1, 1))
    fig.savefig(path, dpi=110)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs"))
    parser.add_argument("--cap", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true",
                        help="one case, few settings (the test suite runs this)")
    args = parser.parse_args(argv)
    if args.quick:
        cases = {k: CASES[k] for k in ("C (ffmax = 0.9)",)}
        settings = {"dt": {"exact": [1e-2], "rk4": [1e-2, 5e-3]}, "naive": [1e-2],
                    "scipy": ["RK45"], "rtol": [1e-6]}
    else:
        cases = CASES
        settings = {"dt": {"exact": [1e-1, 1e-2, 1e-3], "rk4": [1e-2, 5e-3, 2.5e-3, 1e-3]},
                    "naive": [1e-2, 1e-3, 1e-4], "scipy": ["RK45", "DOP853", "LSODA", "Radau"],
                    "rtol": [1e-4, 1e-7, 1e-10]}
    simulate(Params(), 3.0, t_end=1.0, method="rk4")  # compile both steppers first
    results = {}
    for name, (params, x0, t_end) in cases.items():
        case_settings = settings
        if params.largest_rate() > 10 and not args.quick:  # the stiff pair: rk4's bound
            case_settings = settings | {"dt": {"exact": settings["dt"]["exact"],
                                               "rk4": [2e-3, 1e-3, 5e-4, 2.5e-4]}}
        results[name] = run_case(name, params, x0, t_end, case_settings, args.cap,
                                 args.repeats)
        print(f"{name}: {len(results[name][0])} runs; " + "; ".join(results[name][1]),
              flush=True)
    write_report(results, Path(args.out), args.cap, args)
    print(f"wrote {Path(args.out) / 'work-precision.md'} and work-precision.png")


if __name__ == "__main__":
    main()
