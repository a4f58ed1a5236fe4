"""Speed against error of one run: the project's steppers beside scipy ``solve_ivp``.

    python scripts/bench_simulate.py [--repeats 7] [--cap 10] [--figure docs/bench-simulate.png]

For the paper's cases A, B, C (t in [0, 30] s from x0 = 3 m at rest) it prints, per
method: wall time per run (median of repeats, after compilation, which is reported
apart), output steps per second, events per second, the largest error of the
turning-point times and of x at the reference samples, against the independent
reference values of tests/data/cases.json.  Baselines: scipy DOP853 with event
restarts, and RK45 / DOP853 on the raw force law with np.sign friction and no events
(each capped at --cap seconds a run, and labelled where it hit the cap).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

# the independent baselines (scipy with event restarts, naive RK4) are the tests' own
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from baselines import TimeCap, scipy_events, scipy_sign  # noqa: E402
from sweep import Params, simulate  # noqa: E402
from sweep._kernels.events import EXACT, RK4  # noqa: E402
from sweep.motion.checks import check_time_grid  # noqa: E402
from sweep.model import is_turning_point  # noqa: E402
from sweep.motion.simulation import run_kernel  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = {"A": Params(), "B": Params(c=0.3), "C": Params(ffmax=0.9)}
T_END, DT, X0 = 30.0, 1e-3, 3.0


def machine() -> str:
    import numba
    import scipy

    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{cpu}, {platform.machine()}, Python {platform.python_version()}, "
            f"numpy {np.__version__}, numba {numba.__version__}, scipy {scipy.__version__}")


def timed(fun, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fun()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def reference(name):
    cases = json.loads((ROOT / "tests" / "data" / "cases.json").read_text())["cases"]
    case = next(c for c in cases if c["name"] == name)
    tp = np.array([p["t"] for p in case["first_turning_points"]])
    return tp, np.array(case["samples"]["t"]), np.array(case["samples"]["x"])


def our_errors(ds, ref_tp, t_s, x_s):
    kinds = ds.event_kind.values
    t_tp = ds.event_time.values[is_turning_point(kinds)]
    n = min(len(t_tp), len(ref_tp))
    idx = np.rint(t_s / DT).astype(int)
    return np.max(np.abs(t_tp[:n] - ref_tp[:n])), np.max(np.abs(ds.x.values[idx] - x_s))


def bench_case(name, params, repeats, cap):
    ref_tp, t_s, x_s = reference(name)
    rows = []
    p = params
    n_regular = int(round(T_END / DT)) + 1
    grid = check_time_grid(p, T_END, DT, "exact")
    for method, code in (("exact", EXACT), ("rk4", RK4)):
        t0 = time.perf_counter()
        simulate(p, X0, t_end=1.0, dt=DT, method=method)
        compile_s = time.perf_counter() - t0
        wall, ds = timed(lambda: simulate(p, X0, t_end=T_END, dt=DT, method=method), repeats)
        e_tp, e_x = our_errors(ds, ref_tp, t_s, x_s)
        # the kernel alone: what a sweep pays per case
        k_wall, _ = timed(lambda: run_kernel(p, X0, 0.0, grid, code, True), 5 * repeats)
        ev_wall, ev = timed(lambda: run_kernel(p, X0, 0.0, grid, code, False), 5 * repeats)
        n_events = ev[1].shape[1]
        rows.append(dict(method=f"{method} kernel (dt={DT:g})", wall=k_wall,
                         steps=n_regular / k_wall, events=n_events / ev_wall, e_tp=e_tp,
                         e_x=e_x, note=f"events only: {ev_wall * 1e6:.1f} us per run"))
        rows.append(dict(method=f"{method} via simulate() (dt={DT:g})", wall=wall,
                         steps=n_regular / wall, events=np.nan, e_tp=e_tp, e_x=e_x,
                         note=f"Dataset included; first call {compile_s:.2f} s "
                              "(compile or cache load)"))
    for rtol in (1e-10, 1e-13):
        try:
            wall, (tp, _) = timed(lambda: scipy_events(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, X0,
                                                       0.0, T_END, rtol=rtol, atol=rtol,
                                                       cap=cap), max(1, repeats // 3))
            t_tp = np.array([q[0] for q in tp])
            n = min(len(t_tp), len(ref_tp))
            rows.append(dict(method=f"solve_ivp DOP853 + events (rtol={rtol:g})", wall=wall,
                             steps=np.nan, events=np.nan,
                             e_tp=np.max(np.abs(t_tp[:n] - ref_tp[:n])), e_x=np.nan, note=""))
        except TimeCap:
            rows.append(dict(method=f"solve_ivp DOP853 + events (rtol={rtol:g})", wall=cap,
                             steps=np.nan, events=np.nan, e_tp=np.nan, e_x=np.nan,
                             note=f"hit the {cap:g} s cap"))
    for solver, rtol in (("RK45", 1e-6), ("DOP853", 1e-9)):
        label = f"solve_ivp {solver}, np.sign, no events (rtol={rtol:g})"
        try:
            t0 = time.perf_counter()
            x = scipy_sign(p.m, p.k1, p.k2, p.l, p.c, p.ffmax, X0, 0.0, T_END, t_s, rtol,
                           method=solver, cap=cap)
            wall = time.perf_counter() - t0
            rows.append(dict(method=label, wall=wall, steps=np.nan, events=np.nan,
                             e_tp=np.nan, e_x=np.max(np.abs(x - x_s)), note=""))
        except TimeCap:
            rows.append(dict(method=label, wall=cap, steps=np.nan, events=np.nan, e_tp=np.nan,
                             e_x=np.nan, note=f"hit the {cap:g} s cap"))
    return rows


def fmt(v, spec):
    return "-" if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, spec)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cap", type=float, default=10.0)
    parser.add_argument("--figure", default=str(ROOT / "docs" / "bench-simulate.png"))
    args = parser.parse_args(argv)
    print(f"# bench_simulate: {machine()}")
    print(f"# t_end = {T_END} s, dt = {DT} s, x0 = {X0} m; median of {args.repeats} runs")
    results = {}
    for name, params in CASES.items():
        rows = bench_case(name, params, args.repeats, args.cap)
        results[name] = rows
        print(f"\n## case {name}\n")
        print("| method | time per run | output steps/s | events/s | error t_turn [s] "
              "| error x [m] | note |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['method']} | {r['wall'] * 1e3:.3f} ms | {fmt(r['steps'], '.3g')} | "
                  f"{fmt(r['events'], '.3g')} | {fmt(r['e_tp'], '.1e')} | {fmt(r['e_x'], '.1e')}"
                  f" | {r['note']} |")
    if args.figure:
        plot(results, args.figure)
        print(f"\nfigure: {args.figure}")


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(5 * len(results), 4.6), sharey=True)
    methods = list(dict.fromkeys(r["method"] for rows in results.values() for r in rows))
    markers = dict(zip(methods, "o^sDvP*X"))
    for ax, (name, rows) in zip(axes, results.items()):
        for r in rows:
            err = r["e_tp"] if not np.isnan(r["e_tp"]) else r["e_x"]
            i = methods.index(r["method"])
            if np.isnan(err):  # hit the cap: drawn at the cap, at the top
                ax.annotate("cap", (r["wall"], 1e-3), color=f"C{i}", fontsize=8)
                continue
            ax.loglog(r["wall"], max(err, 1e-16), markers[r["method"]], color=f"C{i}",
                      ms=7, label=r["method"])
        ax.set_title(f"case {name}")
        ax.set_xlabel("wall time per run [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("largest error: turning-point time [s] (else x [m])")
    handles = [plt.Line2D([], [], ls="", marker=markers[m], color=f"C{i}", label=m)
               for i, m in enumerate(methods)]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.14, 1, 1))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
