"""The main job end to end: a sweep with its amplitude-period map in memory, streamed
into its file, and through the ``sweep map`` command, as cases per second measured in
one process in alternated rounds, with the file's size and each path's peak memory.

    python scripts/bench_stream.py [--sizes 2e4 2e5 4e6] [--max-cycles 100 1000]
                                   [--rounds 3] [--compressions zstd zlib none]
                                   [--memory-cases 1e7] [--figure PATH]

The cases are damped ones with friction: x0 in [1.5, 5] m, c in [0.02, 0.5] N s/m and
ffmax in [0, 0.2] N (2e4: 100 x 20 x 10, 2e5: 1000 x 20 x 10, 4e6: 2000 x 1000 x 2),
k1 = k2 = 4 N/m, l = 1 m, t_end = 30 s, the exact stepper on all cores.  ``memory`` is
``sweep.run(..., period_map=True)``; ``stream`` the same with ``output=``; ``command``
is ``sweep map FILE.toml -o F`` run in the same process.  Each path's time is the best
of its rounds; the ratio is its throughput over the in-memory one.  Peak resident
memory (VmHWM) is measured in a fresh process per path, after the kernels are
loaded; ``--memory-cases`` adds a streamed command run of that many cases for the
memory bound.  ``--compressions`` times the streamed path with each compression on
the 2e5 grid.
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

from bench_simulate import machine

ROOT = Path(__file__).resolve().parents[1]
PARAMS = {"k1": 4.0, "k2": 4.0, "l": 1.0}
T_END = 30.0
#: Cases -> (x0, c, ffmax) points.
GRIDS = {20_000: (100, 20, 10), 200_000: (1000, 20, 10), 4_000_000: (2000, 1000, 2),
         10_000_000: (2000, 1000, 5)}


def axes_of(n: int) -> dict[str, np.ndarray]:
    n_x0, n_c, n_f = GRIDS[n]
    return {"x0": np.linspace(1.5, 5.0, n_x0), "c": np.linspace(0.02, 0.5, n_c),
            "ffmax": np.linspace(0.0, 0.2, n_f)}


def toml_of(n: int, max_cycles: int, compression: str = "zstd") -> str:
    (x0, c, f) = GRIDS[n]
    return (f"[params]\nk1 = 4.0\nk2 = 4.0\nl = 1.0\n[sweep]\n"
            f"x0 = {{start = 1.5, stop = 5.0, num = {x0}}}\n"
            f"c = {{start = 0.02, stop = 0.5, num = {c}}}\n"
            f"ffmax = {{start = 0.0, stop = 0.2, num = {f}}}\n"
            f"[run]\nt_end = {T_END}\nmax_cycles = {max_cycles}\n"
            f"compression = \"{compression}\"\n")


def run_path(path: str, n: int, max_cycles: int, folder: Path,
             compression: str = "zstd") -> tuple[float, int]:
    """One run of ``path``: (seconds, bytes of the file written, 0 in memory)."""
    import sweep
    from sweep.cli import main

    out = folder / f"{path}.nc"
    t0 = time.perf_counter()
    if path == "memory":
        # the Dataset is dropped at once: its freeing is timed too
        sweep.run(axes_of(n), PARAMS, t_end=T_END, max_cycles=max_cycles, period_map=True)
        return time.perf_counter() - t0, 0
    if path == "stream":
        sweep.run(axes_of(n), PARAMS, t_end=T_END, max_cycles=max_cycles,
                  period_map=True, output=out, compression=compression).close()
    else:
        config = folder / "bench.toml"
        config.write_text(toml_of(n, max_cycles, compression))
        t0 = time.perf_counter()
        if main(["map", str(config), "-o", str(out), "--quiet"]) != 0:
            raise RuntimeError("sweep map failed")
    wall = time.perf_counter() - t0
    size = out.stat().st_size
    out.unlink()
    return wall, size


_MEMORY_CHILD = """
import json, sys, tempfile
from pathlib import Path
sys.path.insert(0, %r)
import bench_stream
import sweep
sweep.run({"x0": [2.0, 3.0], "c": [0.1]}, bench_stream.PARAMS, period_map=True)
path, n, max_cycles = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with tempfile.TemporaryDirectory() as folder:
    wall, size = bench_stream.run_path(path, n, max_cycles, Path(folder))
# VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the forking parent
hwm = next(line for line in open("/proc/self/status") if line.startswith("VmHWM"))
print(json.dumps({"wall": wall, "size": size, "rss_mib": int(hwm.split()[1]) / 1024}))
""" % str(Path(__file__).resolve().parent)


def peak_memory(path: str, n: int, max_cycles: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, path, str(n),
                          str(max_cycles)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[2e4, 2e5, 4e6])
    parser.add_argument("--max-cycles", type=int, nargs="+", default=[100, 1000])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--compressions", nargs="*", default=["zstd", "zlib", "none"])
    parser.add_argument("--memory-cases", type=float, default=1e7)
    parser.add_argument("--figure", default=str(ROOT / "docs" / "bench-stream.png"))
    args = parser.parse_args(argv)
    import numba

    import sweep

    print(f"# bench_stream: {machine()}, {numba.get_num_threads()} threads, "
          f"{time.strftime('%Y-%m-%d')}")
    sweep.run({"x0": [2.0, 3.0], "c": [0.1]}, PARAMS, period_map=True)  # load the kernels
    paths = ("memory", "stream", "command")
    rows = []
    print("\n| cases | max_cycles | path | best of rounds | cases/s | ratio to memory "
          "| file size | peak RSS |\n|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for n in (int(s) for s in args.sizes):
            for max_cycles in args.max_cycles:
                rounds = args.rounds if n < 10**6 else max(1, args.rounds - 1)
                walls = {p: [] for p in paths}
                sizes = {}
                for _ in range(rounds):
                    for p in paths:
                        wall, size = run_path(p, n, max_cycles, Path(folder))
                        walls[p].append(wall)
                        sizes[p] = size
                rss = {p: peak_memory(p, n, max_cycles)["rss_mib"] for p in paths} \
                    if max_cycles == args.max_cycles[0] else {}
                best = {p: min(w) for p, w in walls.items()}
                for p in paths:
                    row = dict(cases=n, max_cycles=max_cycles, path=p, wall=best[p],
                               rate=n / best[p], ratio=best["memory"] / best[p],
                               size=sizes[p], rss=rss.get(p))
                    rows.append(row)
                    print(f"| {n:,} | {max_cycles} | {p} | {best[p]:.2f} s | "
                          f"{n / best[p]:,.0f} | {row['ratio']:.2f} | "
                          + (f"{sizes[p] / 1e6:.0f} MB" if sizes[p] else "-") + " | "
                          + (f"{rss[p]:,.0f} MiB" if p in rss else "-") + " |",
                          flush=True)
        if args.compressions:
            n = 200_000
            print(f"\nstreamed, {n:,} cases, max_cycles {args.max_cycles[0]}, by "
                  "compression (best of rounds, alternated):\n\n| compression | "
                  "cases/s | ratio to memory | file size |\n|---|---|---|---|")
            walls = {c: [] for c in ("memory", *args.compressions)}
            sizes = {}
            for _ in range(args.rounds):
                walls["memory"].append(run_path("memory", n, args.max_cycles[0],
                                                Path(folder))[0])
                for c in args.compressions:
                    wall, sizes[c] = run_path("stream", n, args.max_cycles[0],
                                              Path(folder), compression=c)
                    walls[c].append(wall)
            for c in args.compressions:
                print(f"| {c} | {n / min(walls[c]):,.0f} | "
                      f"{min(walls['memory']) / min(walls[c]):.2f} | "
                      f"{sizes[c] / 1e6:.0f} MB |", flush=True)
    if args.memory_cases:
        n = int(args.memory_cases)
        r = peak_memory("command", n, args.max_cycles[0])
        print(f"\nmemory bound: sweep map on {n:,} cases (max_cycles "
              f"{args.max_cycles[0]}): {r['wall']:.1f} s ({n / r['wall']:,.0f} cases/s), "
              f"file {r['size'] / 1e6:,.0f} MB, peak RSS {r['rss_mib']:,.0f} MiB")
    if args.figure:
        _figure(rows, args.figure)


def _figure(rows, figure) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.8))
    settings = sorted({(r["cases"], r["max_cycles"]) for r in rows})
    width = 0.38
    for k, path in enumerate(("stream", "command")):
        values = [next(r["ratio"] for r in rows if (r["cases"], r["max_cycles"]) == s
                       and r["path"] == path) for s in settings]
        ax.bar(np.arange(len(settings)) + (k - 0.5) * width, values, width, label=path)
    ax.axhline(0.8, color="k", lw=0.8, ls="--", label="aim 0.8")
    ax.set_xticks(np.arange(len(settings)),
                  [f"{n:,.0f} cases\nmax_cycles {m}" for n, m in settings], fontsize=8)
    ax.set_ylabel("throughput / in-memory sweep")
    ax.set_ylim(0, 1.2)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("sweep with its period map: to a file against in memory", fontsize=10)
    fig.tight_layout()
    fig.savefig(figure, dpi=120)
    print(f"\nfigure: {figure}")


if __name__ == "__main__":
    main()
