"""Forced-response pictures: resonance curves for several clearances and a bifurcation
diagram, through the command line (`sweep response`, then `sweep plot`).

    python scripts/forced_figures.py [OUTPUT_DIR]

Runs scripts/sweeps/resonance.toml, one_stop.toml and symmetric_stops.toml, writes each
result as netCDF and its picture as PNG, and prints how many steps found an orbit of each order.
"""

import sys
from pathlib import Path

import numpy as np

from sweep.cli import main as sweep
from sweep.io import read_netcdf

SWEEPS = Path(__file__).resolve().parent / "sweeps"
FIGURES = {"resonance": "resonance", "one_stop": "bifurcation",
           "symmetric_stops": "bifurcation"}


def main(out_dir: str = ".") -> list[Path]:
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, kind in FIGURES.items():
        data, picture = folder / f"response_{name}.nc", folder / f"response_{name}.png"
        if sweep(["response", str(SWEEPS / f"{name}.toml"), "-o", str(data), "--quiet"]):
            raise SystemExit(f"sweep response {name} failed")
        if sweep(["plot", str(data), "--kind", kind, "-o", str(picture)]):
            raise SystemExit(f"sweep plot {name} failed")
        with read_netcdf(data) as ds:
            ratio = ds.period_ratio.values
            orders, counts = np.unique(ratio[np.isfinite(ratio)], return_counts=True)
            summary = ", ".join(f"order {int(o)}: {c}" for o, c in zip(orders, counts))
            print(f"{name}: {ratio.size} steps; {summary}; none found: "
                  f"{int(np.isnan(ratio).sum())}")
        written += [data, picture]
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
