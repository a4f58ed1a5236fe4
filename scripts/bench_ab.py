"""A/B of two source trees of this project in one run, alternating: the
benchmarks of ``docs/benchmarks.md`` through the public API, so that a change can be
shown not to slow them.

    python scripts/bench_ab.py TREE_A TREE_B [--rounds 3]

Each measurement runs in a fresh process with the tree first on ``sys.path`` (after a
warm-up that loads or compiles its kernels), A then B, for ``--rounds`` rounds; each
figure is the minimum over its repeats, and the table shows per round B / A of the
rate (above 1: B faster) and the median of the rounds.  Make a tree of a commit with
``git worktree add /tmp/a COMMIT``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

from bench_simulate import machine

#: Benchmarks: name -> code that prints a JSON rate (work per second, higher is better).
BENCHES = {
    "simulate A exact (full, 30 s at dt 1e-3)": """
p = sweep.Params(); sweep.simulate(p, 3.0)
print(rate(lambda: sweep.simulate(p, 3.0), 40))""",
    "simulate B rk4 (full)": """
p = sweep.Params(c=0.3); sweep.simulate(p, 3.0, method="rk4")
print(rate(lambda: sweep.simulate(p, 3.0, method="rk4"), 10))""",
    "simulate C exact (events only)": """
p = sweep.Params(ffmax=0.9); sweep.simulate(p, 3.0, output="events")
print(rate(lambda: sweep.simulate(p, 3.0, output="events"), 400))""",
    "simulate forced 6 cos(3 t) N, exact (full, 20 s at dt 1e-3)": """
p = sweep.Params(k1=9.0, k2=4.0, c=0.1, ffmax=0.2, f0=6.0, omega=3.0)
sweep.simulate(p, 0.3, t_end=20.0)
print(rate(lambda: sweep.simulate(p, 0.3, t_end=20.0), 20))""",
    "simulate under three tones sampled at dt, exact (full, 20 s)": """
p = sweep.Params(k1=9.0, k2=4.0, c=0.1, ffmax=0.2)
t = np.arange(20001) * 1e-3
f = (t, 3 * np.cos(2.1 * t) + 2.5 * np.cos(3.3 * t + 1) + 2 * np.cos(4.7 * t + 2))
sweep.simulate(p, 0.3, t_end=20.0, force=f)
print(rate(lambda: sweep.simulate(p, 0.3, t_end=20.0, force=f), 20))""",
    "sweep 10 000 case-B-like cases, exact, 1 thread": """
axes = {"x0": np.linspace(1.5, 5, 100), "c": np.linspace(0.1, 0.5, 100)}
sweep.run(axes, threads=1)
print(rate(lambda: sweep.run(axes, threads=1), 7, 10000))""",
    "sweep 10 000 case-B-like cases, exact, 2 threads": """
axes = {"x0": np.linspace(1.5, 5, 100), "c": np.linspace(0.1, 0.5, 100)}
sweep.run(axes, threads=2)
print(rate(lambda: sweep.run(axes, threads=2), 7, 10000))""",
    "sweep 400 case-B-like cases, rk4, 2 threads": """
axes = {"x0": np.linspace(1.5, 5, 20), "c": np.linspace(0.1, 0.5, 20)}
sweep.run(axes, threads=2, method="rk4")
print(rate(lambda: sweep.run(axes, threads=2, method="rk4"), 3, 400))""",
    "frequency response 60 frequencies x 4 clearances, 1 thread": """
axes = {"omega": np.linspace(0.5, 4, 60), "l": np.linspace(0, 1, 4)}
p = dict(c=0.2, ffmax=0.1, f0=1.0)
sweep.frequency_response(axes, p, threads=1)
print(rate(lambda: sweep.frequency_response(axes, p, threads=1), 3, 480))""",
    "continuation of a resonance curve with a fold band, 1 branch": """
p = dict(m=1.0, k1=4.0, k2=8.0, l=0.5, c=0.2, ffmax=0.1, f0=1.0)
sweep.continuation(p, 1.5, 2.6, step=0.02)
print(rate(lambda: sweep.continuation(p, 1.5, 2.6, step=0.02), 5))""",
    "identify 100 000 samples, point estimate": """
import identify
truth = sweep.Params(m=2.0, k1=9.0, k2=2.0, l=1.1, c=0.02, ffmax=0.05)
sim = sweep.simulate(truth, x0=12.0, t_end=100.0)
t, x, a = sim.t.values, sim.x.values - 0.4, sim.a.values
identify.fit(t[:2000], x[:2000], a[:2000], m=2.0, intervals="wald")
print(rate(lambda: identify.fit(t, x, a, m=2.0, intervals="wald"), 15))""",
}

_PRELUDE = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
import sweep

def rate(work, repeats, units=1):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - t0)
    return json.dumps(units / best)
"""


def measure(tree: str, code: str) -> float:
    out = subprocess.run([sys.executable, "-c", _PRELUDE + code, tree], capture_output=True,
                         text=True, check=True, cwd="/")
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--only", help="run only the benchmarks whose name holds this")
    args = parser.parse_args(argv)
    print(f"# bench_ab: {machine()}\n# A = {args.a}\n# B = {args.b}\n")
    print("| benchmark | rate A | rate B | B / A per round | median B / A |")
    print("|---|---|---|---|---|")
    for name, code in BENCHES.items():
        if args.only and args.only not in name:
            continue
        a_rates, b_rates = [], []
        for _ in range(args.rounds):
            a_rates.append(measure(args.a, code))
            b_rates.append(measure(args.b, code))
        ratios = [b / a for a, b in zip(a_rates, b_rates)]
        print(f"| {name} | {max(a_rates):.4g}/s | {max(b_rates):.4g}/s | "
              f"{', '.join(f'{r:.3f}' for r in ratios)} | {statistics.median(ratios):.3f} |",
              flush=True)


if __name__ == "__main__":
    main()
