"""Paper-style amplitude-period maps: several clearances, damping values, friction values.

    python scripts/paper_maps.py [OUTPUT_DIR]

Runs the sweep definitions in scripts/sweeps/*.toml (the same files ``sweep map`` reads),
writes each result with its map as netCDF and draws period against amplitude as PNG.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sweep import run  # noqa: E402
from sweep.io import config  # noqa: E402
from sweep.io import write_netcdf  # noqa: E402
from sweep.batch.period_map import with_period_map  # noqa: E402
from sweep.plot import period_amplitude  # noqa: E402

SWEEPS = Path(__file__).resolve().parent / "sweeps"
TITLES = {"clearance": "several clearances l (c = 0, Ffmax = 0)",
          "damping": "several damping values c (l = 1 m)",
          "friction": "several friction values Ffmax (l = 1 m)"}


def main(out_dir: str = ".") -> list[Path]:
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, title in TITLES.items():
        definition = config.load(SWEEPS / f"{name}.toml")
        ds = with_period_map(run(**definition.run_kwargs()))
        written.append(write_netcdf(ds, folder / f"map_{name}.nc"))
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        period_amplitude(ds, ax, along=list(definition.axes)[1])
        ax.set_title(f"Period against amplitude: {title}", fontsize=10)
        fig.tight_layout()
        fig.savefig(folder / f"map_{name}.png", dpi=120)
        plt.close(fig)
        written.append(folder / f"map_{name}.png")
        print(f"wrote {written[-2]} and {written[-1]}")
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
