"""The sweep kernel of two or more source trees, alternated in one process: free
vibration on the kernel distribution of docs/benchmarks.md, one thread; or with
``--forcing``, one forced run with its samples stored, as the output error simulates.

    python scripts/bench_kernel_ab.py TREE_A TREE_B [...] [--rounds 60]
        [--forcing {harmonic,sampled}]

Each tree's ``sweep`` package is copied under a name of its own (its modules import
each other relatively), so that one interpreter holds every tree's kernel and runs them
in turn, A B A B ..., on the same cases; the machine's slow spells then fall on all of
them alike, which separate processes (``bench_ab.py``) cannot promise for differences of
a few per cent.  Prints, per tree, the best rate and, against the first tree, the ratio
of best rates and the median of the per-round ratios (above 1: faster).  Make a tree of
a commit with ``git worktree add /tmp/a COMMIT``; the kernel's signature before the
model became one record is driven too.  Every tree delivers the same outputs: where a
kernel left the per-cycle outputs in its buffer, they are copied out trimmed to the used
slots as its caller did (today's kernel returns that copy).
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from bench_simulate import machine

#: Cases of one run, the cycle limit and the block handed to the kernel at a time.
N_CASES, MAX_CYCLES, BLOCK = 20_000, 64, 4096
#: The forced run (``--forcing``): runs per round, t_end [s] and dt [s].
N_RUNS, FORCED_T_END, FORCED_DT = 20, 20.0, 1e-3


def case_values(n: int) -> dict:
    """The kernel distribution of docs/benchmarks.md: m = 1, k1 = k2 = 4, l = 1, c in [0.05, 0.5],
    ffmax in [0, 0.5], x0 in [1.5, 5], v0 = 0, no forcing."""
    rng = np.random.default_rng(0)
    return dict(m=1.0, k1=4.0, k2=4.0, l=1.0, c=rng.uniform(0.05, 0.5, n),
                ffmax=rng.uniform(0.0, 0.5, n), f0=0.0, omega=0.0,
                x0=rng.uniform(1.5, 5.0, n), v0=0.0)


def _first_module(root: Path, package: str, *names: str):
    """The first of ``names`` (the module's place in newer, then older trees) that the
    tree has, imported."""
    name = next(n for n in names if (root / (n.replace(".", "/") + ".py")).exists())
    return importlib.import_module(f"{package}.{name}")


def load_forced(name: str, forcing: str):
    """One round of the tree's forced runs: an oscillator with a gap, damping and
    friction under 6 cos(3 t) N or three tones sampled at the output's dt, 20 s, its
    samples stored (the output error's simulation of a record)."""
    simulation = importlib.import_module(f"{name}.motion.simulation")
    checks = importlib.import_module(f"{name}.motion.checks")
    harmonic = forcing == "harmonic"
    params = importlib.import_module(f"{name}.model").Params(
        m=1.0, k1=9.0, k2=4.0, l=1.0, c=0.1, ffmax=0.2, f0=6.0 if harmonic else 0.0,
        omega=3.0 if harmonic else 0.0)
    grid = checks.check_time_grid(params, FORCED_T_END, FORCED_DT, "exact")
    t = np.arange(int(round(FORCED_T_END / FORCED_DT)) + 1) * FORCED_DT
    tones = 3.0 * np.cos(2.1 * t) + 2.5 * np.cos(3.3 * t + 1.0) + 2.0 * np.cos(4.7 * t + 2.0)
    force = None if harmonic else np.vstack([t, tones])

    def one_round():
        for _ in range(N_RUNS):
            simulation.run_kernel(params, 0.3, 0.0, grid, 0, True, force=force)
    return one_round


def load(tree: str, work: Path, forcing: str = "none"):
    """One round of the tree's kernel: the case table in blocks (or ``load_forced``)."""
    name = "ab_" + "".join(c if c.isalnum() else "_" for c in str(Path(tree).resolve()))
    # copy2 keeps the modification times, so numba's cache of an unchanged tree holds
    shutil.copytree(Path(tree) / "sweep", work / name, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("__pycache__"))
    if forcing != "none":
        return load_forced(name, forcing)
    kernels = _first_module(work / name, name, "_kernels.batch", "_kernels.grid")
    if hasattr(kernels, "CASE_COLUMNS"):  # the kernel before the model record
        columns = kernels.CASE_COLUMNS
        per_cycle = np.empty((kernels.N_PER_CYCLE, BLOCK, MAX_CYCLES))
        summary = [np.empty(BLOCK, np.int64), np.empty(BLOCK), np.empty(BLOCK),
                   np.empty(BLOCK, np.int8), np.empty(BLOCK, np.bool_)]

        def call(cases):
            n = len(cases)
            kernels.run_cases(cases, 30.0, 1e-3, 30_000, 30_001, 0, MAX_CYCLES,
                              per_cycle[:, :n], *[part[:n] for part in summary])
            # that kernel left the per-cycle outputs in the buffer: their copy trimmed to
            # the used slots (which today's kernel returns) as its caller made it
            used = np.sum(~np.isnan(per_cycle[2, :n]), axis=-1).max(initial=0)
            return per_cycle[:, :n, :used].copy()
    else:
        names = importlib.import_module(f"{name}._names")
        common = _first_module(work / name, name, "motion.checks", "common")
        params = importlib.import_module(f"{name}.model").Params()
        columns = names.CASE_COLUMNS
        grid = common.check_time_grid(params, 30.0, 1e-3, "exact")
        per_cycle = np.empty((len(names.PER_CYCLE), BLOCK, MAX_CYCLES))
        summary = np.empty((len(names.RUN_SUMMARY), BLOCK))

        def call(cases):
            n = len(cases)
            out = kernels.run_cases(cases, grid, 0, MAX_CYCLES, per_cycle[:, :n],
                                    summary[:, :n])
            if out is None:  # a kernel that left the outputs in the buffer, as above
                used = np.sum(~np.isnan(per_cycle[2, :n]), axis=-1).max(initial=0)
                out = per_cycle[:, :n, :used].copy()
            return out
    values = case_values(N_CASES)
    table = np.ascontiguousarray(
        np.column_stack([np.broadcast_to(values[column], N_CASES) for column in columns]))

    def one_round():
        for i in range(0, N_CASES, BLOCK):
            call(table[i:i + BLOCK])
    return one_round


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trees", nargs="+")
    parser.add_argument("--rounds", type=int, default=60)
    parser.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "gapvib-kernel-ab"),
                        help="where the renamed copies (and their numba caches) live")
    parser.add_argument("--forcing", choices=("none", "harmonic", "sampled"),
                        default="none", help="time forced runs with samples instead")
    args = parser.parse_args(argv)
    numba.set_num_threads(1)
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(work))
    rounds = {}
    for tree in args.trees:
        rounds[tree] = load(tree, work, args.forcing)
        rounds[tree]()  # loads or compiles the kernel
    seconds = {tree: [] for tree in args.trees}
    for _ in range(args.rounds):
        for tree, one_round in rounds.items():
            start = time.perf_counter()
            one_round()
            seconds[tree].append(time.perf_counter() - start)
    base = seconds[args.trees[0]]
    if args.forcing == "none":
        count, unit = N_CASES, "cases"
        what = f"{N_CASES} free-vibration cases"
    else:
        count, unit = N_RUNS, "runs"
        what = (f"{N_RUNS} runs under {args.forcing} forcing ({FORCED_T_END:g} s, dt = "
                f"{FORCED_DT:g} s, samples stored)")
    print(f"# bench_kernel_ab: {machine()}\n# {what} per round, "
          f"{args.rounds} rounds, one thread, the first tree as the reference\n")
    print("| tree | best rate | best / first | median of round ratios |")
    print("|---|---|---|---|")
    for tree, own in seconds.items():
        ratios = [b / a for a, b in zip(own, base)]
        print(f"| {tree} | {count / min(own):,.0f} {unit}/s | {min(base) / min(own):.3f} | "
              f"{statistics.median(ratios):.3f} |")


if __name__ == "__main__":
    main()
