"""Identification speed and accuracy: time to fit 1e4, 1e5 and 1e6 samples, and the
parameter errors at each noise level.

    python scripts/bench_identify.py [--boot 100]

Data: the asymmetric case k1 = 9, k2 = 2 N/m, gap from -0.4 to 0.7 m, c = 0.1 N s/m,
ffmax = 0.3 N, m = 2 kg, simulated by ``sweep.simulate`` at dt = 1e-3 s (so 1e4, 1e5 and
1e6 samples are 10 s, 100 s and 1000 s of motion kept going by a start far in spring 1
with light damping), with Gaussian noise of the given fraction of each signal's RMS on
x and a; v estimated from x.  The point estimate and the intervals are timed apart.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import identify
from bench_simulate import machine
from sweep import Params, simulate

PARAMS = Params(m=2.0, k1=9.0, k2=2.0, l=1.1, c=0.02, ffmax=0.05)
GAP = -0.4
TRUTH = {"k1": 9.0, "k2": 2.0, "l": 1.1, "c": 0.02, "ffmax": 0.05, "x_gap": GAP}


def data(n, level, seed=0):
    ds = simulate(PARAMS, 12.0, 0.0, t_end=(n - 1) * 1e-3, dt=1e-3)
    t, x, a = ds.time.values, ds.x.values + GAP, ds.a.values
    rng = np.random.default_rng(seed)
    return (t, x + level * np.sqrt(np.mean(x**2)) * rng.standard_normal(n),
            a + level * np.sqrt(np.mean(a**2)) * rng.standard_normal(n))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boot", type=int, default=100)
    args = parser.parse_args(argv)
    print(f"# bench_identify: {machine()}")
    print(f"# truth: {TRUTH}, m = {PARAMS.m} kg; v estimated from x")
    identify.fit(*data(2000, 0.01), m=PARAMS.m, intervals="wald")  # compile
    print("\n| samples | noise | point estimate | intervals (bootstrap, "
          f"{args.boot} refits) | " + " | ".join(f"error {k}" for k in TRUTH) + " |")
    print("|---" * (4 + len(TRUTH)) + "|")
    for n in (10_000, 100_000, 1_000_000):
        for level in (0.0, 0.01, 0.05):
            t, x, a = data(n, level)
            t0 = time.perf_counter()
            point = identify.fit(t, x, a, m=PARAMS.m, intervals="wald")
            t_point = time.perf_counter() - t0
            if level > 0 and n <= 100_000:
                t0 = time.perf_counter()
                identify.fit(t, x, a, m=PARAMS.m, n_boot=args.boot)
                t_boot = f"{time.perf_counter() - t0 - t_point:.2f} s"
            else:
                t_boot = "-"
            errs = []
            for k, true in TRUTH.items():
                e = point.value(k) - true
                errs.append(f"{e / abs(true):+.1e}" if true else f"{e:+.1e}")
            print(f"| {n:,} | {level:.0%} | {t_point:.2f} s | {t_boot} | "
                  + " | ".join(errs) + " |")
    print("\nerrors are relative; intervals are not timed for 1e6 samples (about ten "
          "times the 1e5 figure) nor for noise-free data")


if __name__ == "__main__":
    main()
