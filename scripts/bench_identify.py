"""Identification speed and accuracy: time to fit 1e4, 1e5 and 1e6 samples, and the
parameter errors at each noise level; a forced record with its measured force; two
records fitted together; and (``--coverage N``) how often the bootstrap intervals of a
forced record hold the truth over N noise draws.

    python scripts/bench_identify.py [--boot 30] [--coverage 200] [--aims]

Data: the asymmetric case k1 = 9, k2 = 2 N/m, gap from -0.4 to 0.7 m, c = 0.1 N s/m,
ffmax = 0.3 N, m = 2 kg, simulated by ``sweep.simulate`` at dt = 1e-3 s (so 1e4, 1e5 and
1e6 samples are 10 s, 100 s and 1000 s of motion kept going by a start far in spring 1
with light damping), with Gaussian noise of the given fraction of each signal's RMS on
x and a; v estimated from x.  Timed apart: the equation error alone
(``output_error=False``), the default fit (the output error after it, with Wald
intervals), and the bootstrap's refits beyond the default fit.

Forced: k1 = 9, k2 = 4 N/m, gap [-0.3, 0.7] m, c = 0.1 N s/m, ffmax = 0.2 N, m = 1 kg,
driven by 6 cos(3 t) N (at the stiffer spring's linear resonance), 1 % noise on x, a
and the force.  Joint: the same springs with the gap [-0.3, 3.7] m, one record pushed
into spring 2 by 4 cos(2.5 t) - 4 N and one into spring 1 by 4 cos(3.5 t) + 2 N (each
alone leaves a spring undetermined), half the samples each.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import identify
from bench_simulate import machine
from sweep import Params, simulate

PARAMS = Params(m=2.0, k1=9.0, k2=2.0, l=1.1, c=0.02, ffmax=0.05)
FORCED = Params(m=1.0, k1=9.0, k2=4.0, l=1.0, c=0.1, ffmax=0.2)
WIDE = Params(m=1.0, k1=9.0, k2=4.0, l=4.0, c=0.1, ffmax=0.2)
FORCED_GAP = -0.3
GAP = -0.4
TRUTH = {"k1": 9.0, "k2": 2.0, "l": 1.1, "c": 0.02, "ffmax": 0.05, "x_gap": GAP}


def data(n, level, seed=0):
    ds = simulate(PARAMS, 12.0, 0.0, t_end=(n - 1) * 1e-3, dt=1e-3)
    t, x, a = ds.t.values, ds.x.values + GAP, ds.a.values
    rng = np.random.default_rng(seed)
    return (t, x + level * np.sqrt(np.mean(x**2)) * rng.standard_normal(n),
            a + level * np.sqrt(np.mean(a**2)) * rng.standard_normal(n))


def _noisy(signal, rng, level=0.01):
    return signal + level * np.sqrt(np.mean(signal**2)) * rng.standard_normal(signal.size)


def forced_record(p, n, drive, x0=0.0, seed=0):
    """(t, x, a, f) of n samples at dt = 1e-3 s under drive(t) [N], 1 % noise on each."""
    t_end = (n - 1) * 1e-3
    t = np.arange(n) * 1e-3
    ds = simulate(p, x0 - FORCED_GAP, 0.0, t_end=t_end, dt=1e-3, force=(t, drive(t)))
    rng = np.random.default_rng(seed)
    return dict(t=ds.t.values, x=_noisy(ds.x.values + FORCED_GAP, rng),
                a=_noisy(ds.a.values, rng), f=_noisy(ds.f.values, rng))


def _errors(result, truth):
    out = []
    for k, true in truth.items():
        est = result[k]
        if not est.identifiable:
            out.append("undetermined")
            continue
        e = est.value - true
        out.append(f"{e / abs(true):+.1e}" if true else f"{e:+.1e}")
    return out


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _table_head(title, samples, boot, truth):
    print(f"\n## {title}\n")
    print(f"| {samples} | equation error | default fit | bootstrap ({boot} refits) | "
          + " | ".join(f"error {k}" for k in truth) + " |")
    print("|---" * (4 + len(truth)) + "|")


def _three_timings(fit, boot, with_boot=True):
    """(default result, seconds of the equation error alone, of the default fit, of
    the bootstrap beyond it as text)."""
    _, t_ee = _timed(lambda: fit(output_error=False))
    point, t_point = _timed(fit)
    t_boot = "-"
    if with_boot:
        _, t_all = _timed(lambda: fit(intervals="bootstrap", n_boot=boot))
        t_boot = f"{t_all - t_point:.2f} s"
    label = f"{t_point:.2f} s"
    if point.estimator != "output error":  # the noise-free records, and any fall-back
        label += " (equation error)"
    return point, t_ee, label, t_boot


def forced_table(boot):
    truth = {"k1": 9.0, "k2": 4.0, "l": 1.0, "c": 0.1, "ffmax": 0.2, "x_gap": FORCED_GAP}
    _table_head("forced record, measured force (6 cos(3 t) N), 1 % noise on x, a and f",
                "samples", boot, truth)
    for n in (10_000, 100_000, 1_000_000):
        rec = forced_record(FORCED, n, lambda t: 6.0 * np.cos(3.0 * t))
        point, t_ee, t_point, t_boot = _three_timings(
            lambda **kw: identify.fit(rec["t"], rec["x"], rec["a"], m=1.0, f=rec["f"], **kw),
            boot, n <= 100_000)
        print(f"| {n:,} | {t_ee:.2f} s | {t_point} | {t_boot} | "
              + " | ".join(_errors(point, truth)) + " |")


def joint_table(boot):
    truth = {"k1": 9.0, "k2": 4.0, "l": 4.0, "c": 0.1, "ffmax": 0.2, "x_gap": FORCED_GAP}
    _table_head("two records fitted together (each reaches one spring), 1 % noise",
                "samples in all", boot, truth)
    for n in (10_000, 100_000):
        records = [forced_record(WIDE, n // 2, lambda t: 4.0 * np.cos(2.5 * t) - 4.0),
                   forced_record(WIDE, n // 2, lambda t: 4.0 * np.cos(3.5 * t) + 2.0,
                                 x0=2.0, seed=1)]
        point, t_ee, t_point, t_boot = _three_timings(
            lambda **kw: identify.fit_records(records, 1.0, **kw), boot)
        print(f"| {n:,} | {t_ee:.2f} s | {t_point} | {t_boot} | "
              + " | ".join(_errors(point, truth)) + " |")


def coverage_run(draws, boot):
    truth = {"k1": 9.0, "k2": 4.0, "l": 1.0, "c": 0.1, "ffmax": 0.2, "x_gap": FORCED_GAP,
             "x_upper": FORCED_GAP + 1.0}
    print(f"\n## coverage of the 95 % bootstrap intervals: {draws} noise draws of a forced "
          f"10 s record, {boot} refits each\n")
    hits = dict.fromkeys(truth, 0)
    counts = dict.fromkeys(truth, 0)
    t0 = time.perf_counter()
    for draw in range(draws):
        rec = forced_record(FORCED, 10_001, lambda t: 6.0 * np.cos(3.0 * t), seed=draw)
        result = identify.fit(rec["t"], rec["x"], rec["a"], m=1.0, f=rec["f"],
                              intervals="bootstrap", n_boot=boot, seed=draw)
        for name, value in truth.items():
            est = result[name]
            if est.identifiable:
                lo, hi = est.ci95
                hits[name] += lo <= value <= hi
                counts[name] += 1
    elapsed = time.perf_counter() - t0
    print("| parameter | " + " | ".join(truth) + " | pooled |")
    print("|---" * (len(truth) + 2) + "|")
    pooled = sum(hits.values()) / max(sum(counts.values()), 1)
    print("| coverage | " + " | ".join(f"{hits[k] / max(counts[k], 1):.3f}" for k in truth)
          + f" | {pooled:.3f} |")
    print(f"\n{draws} draws in {elapsed:.0f} s ({elapsed / draws:.2f} s per fit with "
          "intervals)")


#: The stages of a default fit, as cProfile names their functions: (label, module file,
#: function).
STAGES = (("records checked", "checks.py", "check_units"),
          ("equation error", "equation_error.py", "point_fit"),
          ("output error (all of it)", "refine.py", "refine"),
          ("  force-noise draws", "output_error.py", "_force_noise_changes"),
          ("  terms decided", "refine.py", "_terms_by_output_error"),
          ("    by the linear screen", "output_error.py", "score"))


def speed_aims():
    """The aims: a forced record of 4e4 samples with a noisy measured force in 2 s, a
    free record of 1e5 samples in 1 s, intervals included; the time of each stage."""
    import cProfile
    import pstats

    print("\n## the speed aims (default fit, Wald intervals; median of three draws)\n")
    print("| record | aim | median | " + " | ".join(s[0].strip() for s in STAGES) + " |")
    print("|---" * (3 + len(STAGES)) + "|")
    cases = {
        "forced, 40,000 samples, force measured": (
            2.0, lambda seed: forced_record(FORCED, 40_000, lambda t: 6.0 * np.cos(3.0 * t),
                                            seed=seed), 1.0),
        "free, 100,000 samples": (
            1.0, lambda seed: dict(zip(("t", "x", "a"), data(100_000, 0.01, seed))), PARAMS.m),
    }
    for label, (aim, make, m) in cases.items():
        times, shares = [], []
        for seed in range(3):
            rec = make(seed)
            args = (rec["t"], rec["x"], rec["a"])
            _, seconds = _timed(lambda: identify.fit(*args, m=m, f=rec.get("f")))
            times.append(seconds)
            # the shares from a second, profiled fit of the same record
            prof = cProfile.Profile()
            t0 = time.perf_counter()
            prof.runcall(identify.fit, *args, m=m, f=rec.get("f"))
            total = time.perf_counter() - t0
            stats = pstats.Stats(prof).stats
            shares.append([sum(v[3] for k, v in stats.items()
                               if k[0].endswith(f"identify/{where}") and k[2] == func)
                           / total for _, where, func in STAGES])
        share = np.median(np.array(shares), axis=0)
        print(f"| {label} | {aim:.0f} s | {np.median(times):.2f} s | "
              + " | ".join(f"{100 * x:.0f} %" for x in share) + " |")
    print("\nmedian: the fit alone; shares: of a second fit of each record under cProfile "
          "(which slows Python calls), each indented stage a part of the one above it")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boot", type=int, default=30)
    parser.add_argument("--coverage", type=int, default=0, metavar="N",
                        help="also run N noise draws of a forced record for coverage")
    parser.add_argument("--aims", action="store_true",
                        help="only the speed aims, with the time of each stage")
    args = parser.parse_args(argv)
    print(f"# bench_identify: {machine()}")
    print(f"# truth: {TRUTH}, m = {PARAMS.m} kg; v estimated from x")
    identify.fit(*data(2000, 0.01), m=PARAMS.m, intervals="wald")  # compile
    if args.aims:
        speed_aims()
        return
    print("\n| samples | noise | equation error | default fit | bootstrap "
          f"({args.boot} refits) | " + " | ".join(f"error {k}" for k in TRUTH) + " |")
    print("|---" * (5 + len(TRUTH)) + "|")
    for n in (10_000, 100_000, 1_000_000):
        for level in (0.0, 0.01, 0.05):
            t, x, a = data(n, level)
            point, t_ee, t_point, t_boot = _three_timings(
                lambda **kw: identify.fit(t, x, a, m=PARAMS.m, **kw), args.boot,
                level > 0 and n <= 100_000)
            errs = []
            for k, true in TRUTH.items():
                e = point.value(k) - true
                errs.append(f"{e / abs(true):+.1e}" if true else f"{e:+.1e}")
            print(f"| {n:,} | {level:.0%} | {t_ee:.2f} s | {t_point} | {t_boot} | "
                  + " | ".join(errs) + " |")
    print("\nerrors are relative; intervals are not timed for 1e6 samples (about ten "
          "times the 1e5 figure) nor for noise-free data")
    forced_table(args.boot)
    joint_table(args.boot)
    if args.coverage:
        coverage_run(args.coverage, args.boot)


if __name__ == "__main__":
    main()
