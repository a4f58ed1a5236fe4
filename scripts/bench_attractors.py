"""Speed of the Lyapunov exponents and of the basins beside what they are made of.

    python scripts/bench_attractors.py [--periods 1000 4000] [--repeats 5]
                                       [--grids 21 61] [--figure docs/bench-attractors.png]

For each scene (a linear oscillator, a clearance with friction, a bilinear oscillator
against a hard stop in its chaotic window, a clearance that sticks every period) and each
number of periods it prints: the time of ``sweep.lyapunov`` (after compilation, median of
repeats; transient 0, so that the periods timed are the periods averaged), the time of
one call of the stroboscopic map with its Jacobian over the same periods
(``strobe_map(model, x0, v0, periods)``, the baseline), their ratio of rates, the events
per period, and the accuracy: the error of the exponents where a closed form gives them
(the linear oscillator: -c / 2m) and of their sum against Liouville's formula without
friction (-c / m), with the standard error reported beside them.  A second table times
``frequency_response`` with and without ``lyapunov=n`` on the hard-stop oscillator.  A
third times ``sweep.basins`` on square grids of starts (the default ``sweep basins``
oscillator, and the hard-stop one at omega = 2.0 rad/s) against the sweep kernel
(``sweep.run`` of the same starts for the mean number of periods the basins ran, its
cycle metrics in memory), as forcing periods simulated per second, with the share of the
basins' time spent running the starts (the rest: grouping, shooting each attractor,
sampling its orbit, the Dataset).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_simulate import machine  # noqa: E402
from sweep import Params, basins, frequency_response, lyapunov, run  # noqa: E402
from sweep.forced.basins import settle  # noqa: E402
from sweep.forced.response import check_settings  # noqa: E402
from sweep.io.config import load  # noqa: E402
from sweep._kernels.monodromy import strobe_map  # noqa: E402
from sweep.motion.checks import model_record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = {
    "linear": Params(m=1.0, k1=4.0, k2=4.0, l=0.0, c=0.1, ffmax=0.0, f0=1.0, omega=1.3),
    "clearance, friction": Params(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0,
                                  omega=1.7),
    "hard stop, chaotic": Params(m=1.0, k1=100.0, k2=1.0, l=0.0, c=0.1, ffmax=0.0, f0=1.0,
                                 omega=2.8),
    "sticks every period": Params(m=1.0, k1=4.0, k2=4.0, l=0.5, c=0.1, ffmax=1.0, f0=1.5,
                                  omega=1.0),
}


def median_time(fun, repeats):
    fun()  # compiled and warm
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fun()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def exponent_rows(periods_list, repeats):
    rows = []
    for name, p in SCENES.items():
        model = model_record(p)
        for periods in periods_list:
            ds = lyapunov(p, 0.5, 0.0, periods=periods, transient=0)
            t_exp = median_time(lambda: lyapunov(p, 0.5, 0.0, periods=periods, transient=0),
                                repeats)
            t_map = median_time(lambda: strobe_map(model, 0.5, 0.0, periods), repeats)
            image = strobe_map(model, 0.5, 0.0, periods)
            events = image.reversals + image.sticks  # velocity zeros: a lower count
            lam, se = ds.lyapunov.values, ds.lyapunov_stderr.values
            if name == "linear":
                error = float(np.abs(lam + p.c / (2 * p.m)).max())
            else:
                error = math.nan
            total = float(lam.sum() + p.c / p.m) if p.ffmax == 0 else math.nan
            rows.append((name, periods, t_exp, t_map, t_map / t_exp, events / periods,
                         lam, se, error, total, int(ds.stick_periods)))
    return rows


def response_rows(repeats, n_exponent):
    p = SCENES["hard stop, chaotic"].as_dict()
    del p["omega"]
    axes = {"omega": np.linspace(2.0, 3.2, 25)}
    plain = median_time(lambda: frequency_response(axes, p), repeats)
    rows = [("without", plain, 1.0)]
    for n in n_exponent:
        t = median_time(lambda: frequency_response(axes, p, lyapunov=n), repeats)
        rows.append((f"lyapunov={n}", t, t / plain))
    return rows


def basins_rows(grids, repeats):
    default = load(None, "basins").run_kwargs()["params"]
    scenes = {"sweep basins default": Params(**default),
              "hard stop, omega 2.0": Params(**(SCENES["hard stop, chaotic"].as_dict()
                                                | {"omega": 2.0}))}
    rows = []
    for name, p in scenes.items():
        period = 2.0 * math.pi / p.omega
        for num in grids:
            starts = {"x0": np.linspace(-2.0, 2.5, num), "v0": np.linspace(-4.0, 4.0, num)}
            ds = basins(p, starts)
            t_all = median_time(lambda: basins(p, starts), repeats)
            cases = _cases(p, starts)
            settings, _ = check_settings(20, 1e-8, 2000, 8, 0)
            t_run = median_time(lambda: settle(cases, settings), repeats)
            periods = float(ds.periods_run.sum())
            mean = max(1, round(periods / ds.basin.size))
            sweep_kwargs = dict(t_end=mean * period, method="exact", max_cycles=4 * mean)
            t_sweep = median_time(lambda: run(starts, p, **sweep_kwargs), repeats)
            rate_basins = periods / t_all
            rate_sweep = ds.basin.size * mean / t_sweep
            rows.append((name, num * num, ds.sizes["attractor"], mean, t_all, t_run / t_all,
                         rate_basins, rate_sweep, rate_basins / rate_sweep))
    return rows


def _cases(p, starts):
    from sweep.batch.cases import case_table, check_axes

    fixed = p.as_dict() | {"x0": 0.0, "v0": 0.0}
    return case_table(fixed, check_axes(starts, fixed, "grid"), "grid")


def figure(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6))
    names = list(SCENES)
    periods = sorted({r[1] for r in rows})
    width = 0.8 / len(periods)
    for j, n in enumerate(periods):
        ratio = [next(r[4] for r in rows if r[0] == name and r[1] == n) for name in names]
        ax.bar(np.arange(len(names)) + j * width, ratio, width, label=f"{n} periods")
    ax.axhline(0.5, color="k", ls="--", lw=0.8, label="aim: 0.5")
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, fontsize=8)
    ax.set_ylabel("rate of the exponents /\nrate of the strobe map")
    ax.set_title("Lyapunov exponents against the stroboscopic map with its Jacobian",
                 fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=int, nargs="+", default=[1000, 4000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--response-periods", type=int, nargs="+", default=[100, 400])
    parser.add_argument("--grids", type=int, nargs="+", default=[21, 61])
    parser.add_argument("--figure", default=str(ROOT / "docs" / "bench-attractors.png"))
    args = parser.parse_args(argv)
    print(f"machine: {machine()}")
    print(f"date: {time.strftime('%Y-%m-%d')}; median of {args.repeats} after compilation; "
          "the exponents and the map on one thread, the response on all")
    rows = exponent_rows(args.periods, args.repeats)
    print("\n| scene | periods | exponents [ms] | strobe map [ms] | rate ratio | "
          "velocity zeros / period | lambda_1, lambda_2 [1/s] | stderr | error vs closed "
          "form | sum + c/m | stick periods |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, n, t_exp, t_map, ratio, per, lam, se, err, total, stuck) in rows:
        print(f"| {name} | {n} | {1e3 * t_exp:.2f} | {1e3 * t_map:.2f} | {ratio:.2f} | "
              f"{per:.1f} | {lam[0]:.5g}, {lam[1]:.5g} | {se[0]:.2g}, {se[1]:.2g} | "
              f"{err:.1e} | {total:.1e} | {stuck} |")
    print("\nfrequency response of the hard-stop oscillator, 25 frequencies up and down:")
    print("| exponent | time [s] | against without |")
    print("|---|---|---|")
    for name, t, ratio in response_rows(max(1, args.repeats // 2), args.response_periods):
        print(f"| {name} | {t:.3f} | {ratio:.2f} |")
    print("\nbasins against the sweep kernel (periods simulated per second, all threads):")
    print("| scene | starts | attractors | mean periods | basins [s] | share running | "
          "basins periods/s | sweep periods/s | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (name, n, found, mean, t_all, share, rb, rs, ratio) in basins_rows(
            args.grids, max(1, args.repeats // 2)):
        print(f"| {name} | {n} | {found} | {mean} | {t_all:.3f} | {share:.2f} | {rb:.3g} | "
              f"{rs:.3g} | {ratio:.2f} |")
    if args.figure:
        figure(rows, args.figure)
        print(f"\nwrote {args.figure}")


if __name__ == "__main__":
    main()
