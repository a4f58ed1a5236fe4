"""Sweep throughput: cases per second for both steppers on 1 and 2 threads, peak memory,
and scipy ``solve_ivp`` with event restarts on a sample, as a ratio measured in one run;
then the forced frequency response (``--response-only`` runs only that part) and its
continuation (``--continuation-only``).

    python scripts/bench_sweep.py [--cases 10000] [--scipy-sample 300] [--figure PATH]
                                  [--response-only] [--response-figure PATH]
                                  [--kernel-only] [--scaling-only] [--startup-only]
                                  [--continuation-only] [--continuation-figure PATH]

``--kernel-only``: the sweep kernel alone against ``sweep.run`` (a zip table and a
product grid) and against a reduced kernel that keeps only periods and amplitudes, on
100 000 damped cases with friction, on 1 and 2 threads.

``--startup-only``: ``sweep --help`` and ``sweep map -o map.nc`` (numba's cache warm)
against importing numpy, numba, xarray, netCDF4 and scipy.optimize in a bare
interpreter, each in fresh processes.

Frequency response: 200 frequencies swept up and down for 10 clearances l in [0, 1] m
(k1 = k2 = 4 N/m, c = 0.2 N s/m, ffmax = 0.1 N, f0 = 1 N, omega in [0.5, 4] rad/s), each
to its steady state (20 periods of transient, tolerance 1e-8, at most 2000 periods):
4000 steady states, timed on 1 and 2 threads, with the accuracy of the same settings
on the linear case (l = 0, ffmax = 0) against the closed-form FRF, and scipy's time for
the same number of forcing periods on a sample of frequencies.

Continuation: the same 10 clearances traced over omega in [4, 0.5] rad/s by
pseudo-arclength continuation (``sweep.continuation``, step at most 0.0175 rad/s, the
brute-force grid's spacing, unstable parts and special points included, tolerance
1e-12), against the brute-force response above measured in the same run on the same
threads; with corrector iterations per point and both methods' accuracy on the linear
case (l = 0, ffmax = 0).  Then the folds of the branch at l = 0.44 m followed in f0 and
its family end in l (``sweep.bifurcation_curve``): points, time, time per point.

The cases are damped ones like the paper's case B: x0 in [1.5, 5] m times c in
[0.1, 0.5] N s/m (a square grid), k1 = k2 = 4 N/m, l = 1 m, t_end = 30 s, dt = 1e-3 s.
Each configuration runs in a fresh process, after a warm-up sweep that loads the
compiled kernels, so its peak resident memory (ru_maxrss) is its own; exact sweeps are
timed as the median of three (the Dataset's construction included).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# the independent baselines (scipy with event restarts, naive RK4) are the tests' own
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from baselines import scipy_events, scipy_forced  # noqa: E402
from bench_simulate import machine  # noqa: E402
from sweep import frequency_response, run  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
T_END, DT = 30.0, 1e-3

_CHILD = """
import json, resource, sys, time
import numpy as np
from sweep import run
n, method, threads = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
side = int(round(n ** 0.5))
axes = {"x0": np.linspace(1.5, 5.0, side), "c": np.linspace(0.1, 0.5, side)}
run({"x0": [3.0, 2.0], "c": [0.3]}, method=method, threads=threads)  # load the kernels
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
walls = []
for _ in range(3 if method == "exact" else 1):  # exact sweeps are short: median of 3
    t0 = time.perf_counter()
    ds = run(axes, method=method, threads=threads, t_end=%r, dt=%r)
    walls.append(time.perf_counter() - t0)
wall = sorted(walls)[len(walls) // 2]
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"cases": side * side, "wall": wall, "rss_kib": rss, "rss0_kib": rss0,
                  "cycles": int(ds.sizes["cycle"])}))
""" % (T_END, DT)


def child(n, method, threads):
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n), method, str(threads)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def scipy_sample(n, rtol, seed=0):
    """Time per case and the turning-point times of a random sample of the grid."""
    rng = np.random.default_rng(seed)
    x0s = rng.uniform(1.5, 5.0, n)
    cs = rng.uniform(0.1, 0.5, n)
    t0 = time.perf_counter()
    turning = [scipy_events(1.0, 4.0, 4.0, 1.0, c, 0.0, x0, 0.0, T_END, rtol=rtol, atol=rtol)[0]
               for x0, c in zip(x0s, cs)]
    return (time.perf_counter() - t0) / n, x0s, cs, turning


def period_errors(x0s, cs, turning):
    """Largest difference of per-cycle periods: project (exact) against scipy."""
    ds = run({"x0": x0s, "c": cs}, mode="zip", t_end=T_END, dt=DT)
    worst = 0.0
    for i, tp in enumerate(turning):
        # viscous damping only: turning points alternate, from the maximum at t = 0
        ref = np.diff([q[0] for q in tp][::2])
        n = min(len(ref), int(ds.n_cycles[i]))
        if n:
            worst = max(worst, float(np.max(np.abs(ds.period.values[i, :n] - ref[:n]))))
    return worst


_SCALING_CHILD = """
import json, resource, sys, tempfile, time
import numpy as np
from sweep import run
n, mode, where, compression = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4] == "1"
run({"x0": [3.0, 2.0], "c": [0.3]}, max_cycles=32)  # load the kernels
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if mode == "grid":  # x0 times c, nearly square
    side = int(round(n ** 0.5))
    axes = {"x0": np.linspace(1.5, 5.0, side), "c": np.linspace(0.1, 0.5, n // side)}
else:
    rng = np.random.default_rng(0)
    axes = {"x0": rng.uniform(1.5, 5.0, n), "c": rng.uniform(0.1, 0.5, n)}
kwargs = dict(mode=mode, t_end=30.0, max_cycles=32)
t0 = time.perf_counter()
if where == "memory":
    ds = run(axes, **kwargs)
else:
    with tempfile.TemporaryDirectory() as folder:  # outside the repository
        ds = run(axes, output=folder + "/s.nc", compression=compression, **kwargs)
        ds.close()
wall = time.perf_counter() - t0
cases = int(np.prod([len(a) for a in axes.values()])) if mode == "grid" else n
print(json.dumps({"cases": cases, "wall": wall,
                  "rss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "rss0_kib": rss0}))
"""


_KERNEL_CHILD = """
import json, math, sys, time
import numba
import numpy as np
from numba import njit, prange
from sweep import Params, run
from sweep._names import CASE_COLUMNS, PER_CYCLE, RUN_SUMMARY
from sweep._kernels.drive import LOG_DIR, LOG_KIND, LOG_T, LOG_X, integrate as drive
from sweep._kernels.events import EXACT, event_bound, is_turning_point
from sweep._kernels.batch import run_cases
from sweep._kernels.record import FREE_VIBRATION, V0, X0, model_of
from sweep._kernels.sampled import no_force
from sweep.motion.checks import check_time_grid

threads, n, max_cycles, ROUNDS = int(sys.argv[1]), int(sys.argv[2]), 64, int(sys.argv[3])
numba.set_num_threads(threads)
rng = np.random.default_rng(0)
axes = {"c": rng.uniform(0.05, 0.5, n), "ffmax": rng.uniform(0.0, 0.5, n),
        "x0": rng.uniform(1.5, 5.0, n)}
fixed = dict(m=1.0, k1=4.0, k2=4.0, l=1.0, c=0.0, ffmax=0.0, f0=0.0, omega=0.0, x0=0.0,
             v0=0.0)
table = np.empty((n, len(CASE_COLUMNS)))
for j, name in enumerate(CASE_COLUMNS):
    table[:, j] = axes.get(name, fixed[name])
grid = check_time_grid(Params(), 30.0, 1e-3, "exact")


@njit(parallel=True)
def reduced(cases, grid, max_cycles, periods, amplitudes):
    # the same event-to-event driver (its free-vibration specialisation, as the sweep
    # kernel runs these cases), keeping only each cycle's period and amplitude
    empty = np.empty(0)
    none = no_force()
    for i in prange(cases.shape[0]):
        model = model_of(cases[i])
        log, n_ev, _, _, _, _ = drive(EXACT, FREE_VIBRATION, model,
                                      (cases[i, X0], cases[i, V0]), grid,
                                      (empty, empty, empty),
                                      (event_bound(model, grid.t_end), max_cycles), none)
        k, t_max, x_min = 0, math.nan, math.nan
        for e in range(n_ev):
            kind = int(log[LOG_KIND, e])
            if not is_turning_point(kind):
                continue
            if log[LOG_DIR, e] > 0.0:
                if not math.isnan(t_max) and k < max_cycles:
                    periods[i, k] = log[LOG_T, e] - t_max
                    amplitudes[i, k] = 0.5 * (log[LOG_X, e] - x_min)
                    k += 1
                t_max = log[LOG_T, e]
            else:
                x_min = log[LOG_X, e]


# the kernels run on blocks of BLOCK cases into reused buffers, as sweep.run does (one
# buffer for all cases would time page faults, not the kernel)
BLOCK = 4096
per_cycle = np.empty((len(PER_CYCLE), BLOCK, max_cycles))
summary = np.empty((len(RUN_SUMMARY), BLOCK))
periods = np.full((BLOCK, max_cycles), np.nan)
amplitudes = np.full((BLOCK, max_cycles), np.nan)


def kernel(cases):
    for i in range(0, len(cases), BLOCK):
        block = cases[i:i + BLOCK]
        run_cases(block, grid, EXACT, max_cycles, per_cycle[:, :len(block)],
                  summary[:, :len(block)])


def reduced_kernel(cases):
    for i in range(0, len(cases), BLOCK):
        block = cases[i:i + BLOCK]
        reduced(block, grid, max_cycles, periods[:len(block)], amplitudes[:len(block)])


side = int(round(n ** 0.5))
grid_axes = {"c": np.linspace(0.05, 0.5, side), "x0": np.linspace(1.5, 5.0, side)}
grid_table = np.empty((side * side, len(CASE_COLUMNS)))
cc, xx = np.meshgrid(grid_axes["c"], grid_axes["x0"], indexing="ij")
for j, name in enumerate(CASE_COLUMNS):
    grid_table[:, j] = {"c": cc.ravel(), "x0": xx.ravel()}.get(name, fixed[name])
grid_table[:, CASE_COLUMNS.index("ffmax")] = 0.2
kernel(table[:64])
reduced_kernel(table[:64])
run({k: v[:64] for k, v in axes.items()}, mode="zip", max_cycles=max_cycles,
    threads=threads)
run({"c": [0.1], "x0": [2.0]}, {"ffmax": 0.2}, max_cycles=max_cycles, threads=threads)
work = {
    "kernel": (lambda: kernel(table), 1.0),
    "reduced": (lambda: reduced_kernel(table), 1.0),
    "zip": (lambda: run(axes, mode="zip", max_cycles=max_cycles, threads=threads), 1.0),
    "kernel_grid": (lambda: kernel(grid_table), n / (side * side)),
    "grid": (lambda: run(grid_axes, {"ffmax": 0.2}, max_cycles=max_cycles, threads=threads),
             n / (side * side)),
}
# the five alternate, ROUNDS times, and each keeps its best: a slow spell of the machine
# then falls on all of them rather than on one
walls = {name: [] for name in work}
for _ in range(ROUNDS):
    for name, (fn, scale) in work.items():
        t0 = time.perf_counter()
        fn()
        walls[name].append((time.perf_counter() - t0) * scale)
out = {name: min(times) for name, times in walls.items()}
print(json.dumps(out))
"""


#: Alternated rounds of the kernel table (each figure the best of its rounds).
ROUNDS = 7


def kernel_table(n=100_000):
    """The sweep kernel alone, a reduced kernel keeping only periods and amplitudes, and
    sweep.run on a zip table and on a product grid (c x x0, ffmax = 0.2, about as many
    cases; its kernel timed on its own cases), on 1 and 2 threads (rates in cases/s)."""
    print(f"\n## the kernel and the Python layer: {n:,} damped cases with friction (k1 = k2 "
          "= 4, l = 1, c in [0.05, 0.5], ffmax in [0, 0.5], x0 in [1.5, 5], t_end = 30 s, "
          f"max_cycles = 64); best of {ROUNDS} alternated rounds\n")
    print("| threads | reduced kernel | kernel | sweep.run, zip | kernel, grid | "
          "sweep.run, grid | kernel / reduced | run / kernel, zip | run / kernel, grid |")
    print("|---|---|---|---|---|---|---|---|---|")
    rates = {}
    for threads in (1, 2):
        out = subprocess.run([sys.executable, "-c", _KERNEL_CHILD, str(threads), str(n),
                              str(ROUNDS)],
                             capture_output=True, text=True, check=True, cwd=ROOT)
        walls = json.loads(out.stdout.strip().splitlines()[-1])
        rate = {k: n / w for k, w in walls.items()}
        rates[threads] = rate
        print(f"| {threads} | {rate['reduced']:,.0f} | {rate['kernel']:,.0f} | "
              f"{rate['zip']:,.0f} | {rate['kernel_grid']:,.0f} | {rate['grid']:,.0f} | "
              f"{rate['kernel'] / rate['reduced']:.3f} | {rate['zip'] / rate['kernel']:.3f} | "
              f"{rate['grid'] / rate['kernel_grid']:.3f} |", flush=True)
    print(f"\ntwo threads / one: kernel {rates[2]['kernel'] / rates[1]['kernel']:.2f}, "
          f"reduced {rates[2]['reduced'] / rates[1]['reduced']:.2f}, sweep.run zip "
          f"{rates[2]['zip'] / rates[1]['zip']:.2f}")


def scaling(figure):
    """Wall time and peak memory against the number of cases, in memory and streamed."""
    rows = []
    plan = ([("grid", "memory", True, n) for n in (10**3, 10**4, 10**5, 10**6)]
            + [("grid", "stream", c, n) for c in (True, False)
               for n in (10**3, 10**4, 10**5, 10**6, 10**7)]
            + [("zip", "memory", True, n) for n in (10**3, 10**4, 10**5, 10**6)]
            + [("zip", "stream", True, n) for n in (10**3, 10**5, 10**6)])
    for mode, where, compression, n in plan:
        out = subprocess.run([sys.executable, "-c", _SCALING_CHILD, str(n), mode, where,
                              "1" if compression else "0"], capture_output=True,
                             text=True, check=True, cwd=ROOT)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        r |= {"mode": mode, "where": where, "compression": compression}
        rows.append(r)
        print(f"| {mode} | {where}{' (zlib)' if where == 'stream' and compression else ''}"
              f" | {r['cases']:,} | {r['wall']:.2f} s | {r['cases'] / r['wall']:,.0f} | "
              f"{r['rss_kib'] / 1024:,.0f} MiB |", flush=True)
    if figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
        for key in sorted({(r["mode"], r["where"], r["compression"]) for r in rows}):
            sel = [r for r in rows if (r["mode"], r["where"], r["compression"]) == key]
            label = f"{key[0]}, {key[1]}" + (" (zlib)" if key[1] == "stream" and key[2]
                                              else "")
            n = [r["cases"] for r in sel]
            ax1.loglog(n, [r["wall"] for r in sel], "o-", label=label)
            ax2.loglog(n, [r["rss_kib"] / 1024 for r in sel], "o-", label=label)
        ax1.set_xlabel("cases")
        ax1.set_ylabel("wall time [s]")
        ax2.set_xlabel("cases")
        ax2.set_ylabel("peak resident memory [MiB]")
        for ax in (ax1, ax2):
            ax.grid(True, which="both", alpha=0.3)
        ax2.legend(fontsize=8)
        fig.suptitle("sweep.run: time and memory against cases (x0 x c, t_end = 30 s, "
                     "max_cycles = 32, 2 threads)", fontsize=9)
        fig.tight_layout()
        fig.savefig(figure, dpi=120)
        print(f"figure: {figure}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--scipy-sample", type=int, default=300)
    parser.add_argument("--figure", default=str(ROOT / "docs" / "bench-sweep.png"))
    parser.add_argument("--response-only", action="store_true",
                        help="only the frequency-response benchmark")
    parser.add_argument("--scaling-only", action="store_true",
                        help="only the table of time and memory against cases")
    parser.add_argument("--scaling-figure", default=str(ROOT / "docs" / "bench-scaling.png"))
    parser.add_argument("--kernel-only", action="store_true",
                        help="only the kernel against sweep.run and a reduced kernel")
    parser.add_argument("--response-figure",
                        default=str(ROOT / "docs" / "bench-response.png"))
    parser.add_argument("--continuation-only", action="store_true",
                        help="only continuation against the brute-force response")
    parser.add_argument("--startup-only", action="store_true",
                        help="only the start-up of the command against bare imports")
    parser.add_argument("--continuation-figure",
                        default=str(ROOT / "docs" / "bench-continuation.png"))
    args = parser.parse_args(argv)
    print(f"# bench_sweep: {machine()}")
    if args.kernel_only:
        kernel_table()
        return
    if args.scaling_only:
        print("\n| mode | where | cases | wall | cases/s | peak RSS |\n|---|---|---|---|---|---|")
        scaling(args.scaling_figure)
        return
    if args.continuation_only:
        continuation_table(args)
        return
    if args.startup_only:
        startup_table()
        return
    if not args.response_only:
        free_vibration(args)
        kernel_table()
        startup_table()
    response(args)
    if not args.response_only:
        continuation_table(args)


#: What the command's start-up is measured against: the libraries it needs, imported in
#: a bare interpreter.
BARE_IMPORTS = "import numpy, numba, xarray, netCDF4, scipy.optimize"
ONE_CASE = BARE_IMPORTS + "; import sweep; sweep.run({'x0': [2.0]})"


def startup_table(repeats=7):
    """Wall time of ``sweep --help`` and of ``sweep map -o map.nc`` on built-in defaults
    (numba's cache warm: one run first), each in a fresh process, against the bare
    imports; the best of ``repeats``, taking turns."""
    sweep_command = [str(Path(sys.executable).with_name("sweep"))]
    with tempfile.TemporaryDirectory() as folder:
        runs = {
            "bare imports": [sys.executable, "-c", BARE_IMPORTS],
            # the libraries, numba's load of the cached sweep kernel and one case: what
            # it adds to the bare imports is numba's own loading
            "one case through sweep.run": [sys.executable, "-c", ONE_CASE],
            "sweep --help": sweep_command + ["--help"],
            "sweep map -o map.nc": sweep_command + ["map", "-o", str(Path(folder) / "map.nc")],
        }
        aims = {"sweep --help": 0.7, "sweep map -o map.nc": 1.35}
        for command in runs.values():  # warm-up: the first run after an install compiles
            subprocess.run(command, capture_output=True, check=True)
        walls = {name: [] for name in runs}
        for _ in range(repeats):
            for name, command in runs.items():
                t0 = time.perf_counter()
                subprocess.run(command, capture_output=True, check=True)
                walls[name].append(time.perf_counter() - t0)
    best = {name: min(times) for name, times in walls.items()}
    print(f"\n## start-up, numba's cache warm: best of {repeats} fresh processes, taking "
          "turns\n")
    print("| command | wall | / bare imports | aim |\n|---|---|---|---|")
    for name, wall in best.items():
        ratio = wall / best["bare imports"]
        aim = f"<= {aims[name]}" if name in aims else "-"
        print(f"| {name} | {wall:.2f} s | {ratio:.2f} | {aim} |", flush=True)


FRF_PARAMS = dict(m=1.0, k1=4.0, k2=4.0, c=0.2, ffmax=0.1, f0=1.0)
FRF_RUN = dict(transient=20, tolerance=1e-8, max_periods=2000)


def response(args):
    """The frequency-response benchmark (see the module docstring)."""
    omega = np.linspace(0.5, 4.0, 200)
    axes = {"omega": omega, "l": np.linspace(0.0, 1.0, 10)}
    frequency_response({"omega": [1.0, 2.0], "l": [0.5]}, FRF_PARAMS, **FRF_RUN)  # compile
    rows = []
    for threads in (1, 2):
        t0 = time.perf_counter()
        ds = frequency_response(axes, FRF_PARAMS, threads=threads, **FRF_RUN)
        wall = time.perf_counter() - t0
        rows.append((threads, wall, ds))
    n_steady = ds.amplitude.size
    found = int(np.isfinite(ds.period_ratio.values).sum())
    periods = ds.periods_run.values
    linear = frequency_response({"omega": omega}, FRF_PARAMS | {"l": 0.0, "ffmax": 0.0},
                                **FRF_RUN)
    k, m, c, f0 = FRF_PARAMS["k1"], FRF_PARAMS["m"], FRF_PARAMS["c"], FRF_PARAMS["f0"]
    exact = f0 / np.sqrt((k - m * omega**2) ** 2 + (c * omega) ** 2)
    lin_err = float(np.max(np.abs(linear.amplitude.values / exact[:, None] - 1)))
    # scipy for the same number of periods, from rest, at a sample of frequencies (l = 0.5)
    sample = omega[::40]
    n_per = int(np.median(periods))
    t0 = time.perf_counter()
    for w in sample:
        p = FRF_PARAMS | {"l": 0.5}
        scipy_forced(*(p[n] for n in ("m", "k1", "k2", "l", "c", "ffmax", "f0")), w, 0.0,
                     0.0, n_per * 2 * np.pi / w, rtol=1e-10, atol=1e-12)
    scipy_each = (time.perf_counter() - t0) / len(sample)
    print(f"\n# frequency response: {len(omega)} frequencies up and down x 10 clearances = "
          f"{n_steady} steady states; {found} found within {FRF_RUN['max_periods']} "
          f"periods, tolerance {FRF_RUN['tolerance']:g}; periods per step: median "
          f"{n_per}, mean {periods.mean():.0f}, max {periods.max():.0f}")
    print("\n| solver | threads | time for all | time per steady state | steady states/s |")
    print("|---|---|---|---|---|")
    for threads, wall, _ in rows:
        print(f"| exact, event to event | {threads} | {wall:.2f} s | "
              f"{wall / n_steady * 1e3:.2f} ms | {n_steady / wall:,.0f} |")
    print(f"| scipy DOP853 + event restarts, rtol 1e-10, {n_per} periods, l = 0.5 m "
          f"(sample of {len(sample)}) | 1 | {scipy_each * n_steady:.0f} s (extrapolated) | "
          f"{scipy_each * 1e3:.0f} ms | {1 / scipy_each:.2f} |")
    print(f"\naccuracy at these settings: linear case (l = 0, ffmax = 0), 200 frequencies up "
          f"and down: largest relative amplitude error against the closed-form FRF "
          f"{lin_err:.1e}")
    if args.response_figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from sweep.plot import resonance_curves

        fig, ax = plt.subplots(figsize=(7.5, 5))
        resonance_curves(rows[-1][2].isel(l=[0, 3, 6, 9]), ax)
        fig.tight_layout()
        fig.savefig(args.response_figure, dpi=120)
        plt.close(fig)
        print(f"figure: {args.response_figure}")


def continuation_table(args):
    """Continuation of the response benchmark's branches against its brute force."""
    from sweep import continuation

    omega = np.linspace(0.5, 4.0, 200)
    clearances = np.linspace(0.0, 1.0, 10)
    step = float(omega[1] - omega[0])
    continuation(FRF_PARAMS | {"l": 0.5}, 2.0, 2.2, step=0.05)  # load the kernels
    frequency_response({"omega": [1.0, 2.0], "l": [0.5]}, FRF_PARAMS, **FRF_RUN)
    rows = []
    for threads in (1, 2):
        t0 = time.perf_counter()
        brute = frequency_response({"omega": omega, "l": clearances}, FRF_PARAMS,
                                   threads=threads, **FRF_RUN)
        brute_wall = time.perf_counter() - t0
        t0 = time.perf_counter()
        branches = continuation(FRF_PARAMS, 4.0, 0.5, step=step, axes={"l": clearances},
                                threads=threads)
        wall = time.perf_counter() - t0
        rows.append((threads, brute_wall, wall, branches))
    branches = rows[-1][3]
    used = branches.newton_iterations.values
    used = used[used >= 0]
    unstable = int((branches.stable.values == 0).sum())
    special = [name for s in branches.special.values.ravel() for name in str(s).split()]
    counts = {name: special.count(name) for name in sorted(set(special))}
    linear_params = FRF_PARAMS | {"l": 0.0, "ffmax": 0.0}
    k, m, c, f0 = FRF_PARAMS["k1"], FRF_PARAMS["m"], FRF_PARAMS["c"], FRF_PARAMS["f0"]
    line = continuation(linear_params, 4.0, 0.5, step=step)
    n = int(line.points)
    w = line.omega.values[:n]
    exact = f0 / np.sqrt((k - m * w**2) ** 2 + (c * w) ** 2)
    cont_err = float(np.max(np.abs(line.amplitude.values[:n] / exact - 1)))
    brute_line = frequency_response({"omega": omega}, linear_params, **FRF_RUN)
    exact = f0 / np.sqrt((k - m * omega**2) ** 2 + (c * omega) ** 2)
    brute_err = float(np.max(np.abs(brute_line.amplitude.values / exact[:, None] - 1)))
    print(f"\n# continuation: 10 clearances, omega from 4 to 0.5 rad/s, step <= {step:.4f} "
          f"rad/s, tolerance 1e-12: {int(branches.points.sum())} points "
          f"({unstable} unstable), ends: "
          + ", ".join(sorted(set(str(e) for e in branches.branch_end.values)))
          + "; corrector iterations per point: mean "
          f"{used.mean():.2f}, max {used.max()}; special points: "
          + ", ".join(f"{k} {v}" for k, v in counts.items()))
    print("\n| threads | brute force, 4000 steady states | continuation, 10 branches | "
          "ratio |")
    print("|---|---|---|---|")
    for threads, brute_wall, wall, _ in rows:
        print(f"| {threads} | {brute_wall:.2f} s | {wall:.2f} s | {brute_wall / wall:.1f} |")
    print(f"\naccuracy, linear case (l = 0, ffmax = 0): continuation "
          f"{cont_err:.1e} (tolerance 1e-12), brute force {brute_err:.1e} (tolerance "
          f"{FRF_RUN['tolerance']:g}), largest relative amplitude error against the "
          "closed-form FRF")
    curve_table(branches.sel(l=clearances[4]))
    if args.continuation_figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from sweep.plot import branch

        fig, ax = plt.subplots(figsize=(7.5, 5))
        branch(branches.isel(l=[0, 3, 6, 9]), ax, over=brute)
        fig.tight_layout()
        fig.savefig(args.continuation_figure, dpi=120)
        plt.close(fig)
        print(f"figure: {args.continuation_figure}")


def curve_table(branch):
    """Curves of special points of one benchmark branch in a second parameter: every
    fold followed in f0 over [0.3, 2] N, and the end of the family (where its orbits
    graze both stops) in l over [0.2, 1] m; points, time and time per point, with the
    largest deviation of the family end's range from l along its curve."""
    from sweep import bifurcation_curve

    branch = branch.isel(point=slice(0, int(branch.points)))
    named = [(i, s.split()) for i, s in enumerate(branch.special.values) if s]
    folds = [i for i, names in named if "fold" in names]
    end = next(i for i, names in named if "family_end" in names)
    bifurcation_curve(branch, folds[0], "f0", 0.9, 1.1)  # load the kernels
    print(f"\n## curves of special points, from the branch at l = "
          f"{float(branch.l):.4g} m (tolerance 1e-11)\n")
    print("| curve | second parameter | points | codimension-two points | time | "
          "per point |\n|---|---|---|---|---|---|")
    runs = [(f"fold at omega = {float(branch.omega[i]):.4f}", i, "f0", 0.3, 2.0)
            for i in folds]
    runs.append((f"family end (grazing both stops) at omega = {float(branch.omega[end]):.4f}",
                 end, "l", 0.2, 1.0))
    for name, i, parameter, lo, hi in runs:
        t0 = time.perf_counter()
        curve = bifurcation_curve(branch, i, parameter, lo, hi)
        wall = time.perf_counter() - t0
        n = int(curve.points)
        found = [s for s in curve.special.values if s]
        extra = ""
        if parameter == "l":
            spread = np.max(np.abs(curve.x_max.values - curve.x_min.values - curve.l.values))
            extra = f" (range - l at most {spread:.1e} m)"
        print(f"| {name} | {parameter} in [{lo:g}, {hi:g}] | {n} | "
              f"{', '.join(found) or 'none'}{extra} | {wall:.2f} s | "
              f"{1e3 * wall / n:.1f} ms |", flush=True)


def free_vibration(args):
    """The free-vibration sweep benchmark (see the module docstring)."""
    print(f"# {args.cases} case-B-like cases (x0 x c grid), t_end = {T_END} s, dt = {DT} s")
    rows = []
    for method in ("exact", "rk4"):
        for threads in (1, 2):
            r = child(args.cases, method, threads)
            r |= {"method": method, "threads": threads, "rate": r["cases"] / r["wall"]}
            rows.append(r)
    mem = [child(n, "exact", 2) for n in (args.cases, 4 * args.cases)]
    sample = {}
    for rtol in (1e-10, 1e-13):
        per_case, x0s, cs, turning = scipy_sample(args.scipy_sample, rtol)
        sample[rtol] = (per_case, period_errors(x0s, cs, turning))
    # our rk4 against our exact on the same sample (accuracy of the rk4 sweep)
    rng = np.random.default_rng(0)
    x0s, cs = rng.uniform(1.5, 5.0, args.scipy_sample), rng.uniform(0.1, 0.5, args.scipy_sample)
    ex = run({"x0": x0s, "c": cs}, mode="zip", t_end=T_END, dt=DT)
    rk = run({"x0": x0s, "c": cs}, mode="zip", t_end=T_END, dt=DT, method="rk4")
    rk_err = float(np.nanmax(np.abs(rk.period.values - ex.period.values)))

    best_scipy = 1.0 / sample[1e-13][0]
    print("\n| stepper | threads | cases/s | time for all | peak RSS | ratio to scipy "
          "(rtol 1e-13) | period error |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        err = "reference" if r["method"] == "exact" else f"{rk_err:.1e} s vs exact"
        print(f"| {r['method']} ({'event to event' if r['method'] == 'exact' else 'dt steps'})"
              f" | {r['threads']} | {r['rate']:,.0f} | {r['wall']:.2f} s | "
              f"{r['rss_kib'] / 1024:.0f} MiB | {r['rate'] / best_scipy:,.0f}x | {err} |")
    for rtol, (per_case, err) in sample.items():
        print(f"| scipy DOP853 + event restarts, rtol={rtol:g} (sample of "
              f"{args.scipy_sample}) | 1 | {1 / per_case:,.1f} | "
              f"{per_case * args.cases:.0f} s (extrapolated) | - | "
              f"{(1 / per_case) / best_scipy:.2f}x | {err:.1e} s vs exact |")
    print("\nmemory (exact, 2 threads): "
          + "; ".join(f"{m['cases']} cases: peak RSS {m['rss_kib'] / 1024:.0f} MiB "
                      f"(before the sweep {m['rss0_kib'] / 1024:.0f} MiB), "
                      f"{m['cycles']} cycle slots" for m in mem))
    grow = (mem[1]["rss_kib"] - mem[0]["rss_kib"]) * 1024 / (mem[1]["cases"] - mem[0]["cases"])
    print(f"growth: {grow:,.0f} bytes per case (8 per-cycle float64 outputs x "
          f"{mem[0]['cycles']} cycles = {8 * 8 * mem[0]['cycles']} bytes, plus work arrays)")
    if args.figure:
        plot(rows, sample, args)
        print(f"figure: {args.figure}")


def plot(rows, sample, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{r['method']}\n{r['threads']} thr" for r in rows]
    rates = [r["rate"] for r in rows]
    for rtol, (per_case, _) in sample.items():
        labels.append(f"scipy\nrtol {rtol:g}")
        rates.append(1 / per_case)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar(labels, rates, color=["C0", "C0", "C1", "C1", "C2", "C2"])
    ax.set_yscale("log")
    ax.set_ylabel("cases per second")
    ax.set_title(f"{args.cases} damped cases (t_end = {T_END:g} s)", fontsize=10)
    for i, v in enumerate(rates):
        ax.text(i, v * 1.15, f"{v:,.0f}", ha="center", fontsize=8)
    ax.set_ylim(top=max(rates) * 5)
    fig.tight_layout()
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    main()
