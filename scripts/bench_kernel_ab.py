"""The sweep kernel of two or more source trees, alternated in one process: free
vibration on the kernel distribution of docs/benchmarks.md, one thread.

    python scripts/bench_kernel_ab.py TREE_A TREE_B [...] [--rounds 60]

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


def load(tree: str, work: Path):
    """The tree's kernel as a function of a block of cases, and the case table."""
    name = "ab_" + "".join(c if c.isalnum() else "_" for c in str(Path(tree).resolve()))
    # copy2 keeps the modification times, so numba's cache of an unchanged tree holds
    shutil.copytree(Path(tree) / "sweep", work / name, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("__pycache__"))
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
    return call, table


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trees", nargs="+")
    parser.add_argument("--rounds", type=int, default=60)
    parser.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "gapvib-kernel-ab"),
                        help="where the renamed copies (and their numba caches) live")
    args = parser.parse_args(argv)
    numba.set_num_threads(1)
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(work))
    runs = {}
    for tree in args.trees:
        call, table = load(tree, work)
        call(table[:64])  # loads or compiles the kernel
        runs[tree] = (call, table)
    seconds = {tree: [] for tree in args.trees}
    for _ in range(args.rounds):
        for tree, (call, table) in runs.items():
            start = time.perf_counter()
            for i in range(0, N_CASES, BLOCK):
                call(table[i:i + BLOCK])
            seconds[tree].append(time.perf_counter() - start)
    base = seconds[args.trees[0]]
    print(f"# bench_kernel_ab: {machine()}\n# {N_CASES} free-vibration cases per round, "
          f"{args.rounds} rounds, one thread, the first tree as the reference\n")
    print("| tree | best rate | best / first | median of round ratios |")
    print("|---|---|---|---|")
    for tree, own in seconds.items():
        ratios = [b / a for a, b in zip(own, base)]
        print(f"| {tree} | {N_CASES / min(own):,.0f} cases/s | {min(base) / min(own):.3f} | "
              f"{statistics.median(ratios):.3f} |")


if __name__ == "__main__":
    main()
