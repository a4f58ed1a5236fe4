"""Write the paper's three cases (Kostek, Figs. 2-7) to netCDF.

    python scripts/paper_cases.py [OUTPUT_DIR]

Case A: m = 1 kg, k1 = k2 = 4 N/m, l = 1 m, c = 0, Ffmax = 0; case B: c = 0.3 N s/m;
case C: Ffmax = 0.9 N; all from x0 = 3 m at rest, t in [0, 30] s at dt = 1e-3 s.
"""

import sys
from pathlib import Path

from sweep import Params, simulate
from sweep.io import write_netcdf

CASES = {
    "case_A": Params(),
    "case_B": Params(c=0.3),
    "case_C": Params(ffmax=0.9),
}


def main(out_dir: str = ".") -> list[Path]:
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, params in CASES.items():
        ds = simulate(params, x0=3.0, v0=0.0, t_end=30.0, dt=1e-3)
        ds.attrs["title"] = f"Kostek, paper {name.replace('_', ' ')}"
        written.append(write_netcdf(ds, folder / f"{name}.nc"))
        print(f"{written[-1]}: {int(ds.n_cycles)} cycles, status {ds.status.item()}")
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
