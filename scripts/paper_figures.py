"""Regenerate the paper's Figs. 2 to 7 (Kostek): time histories and trajectories of its
three cases, as PNG files.

    python scripts/paper_figures.py [OUTPUT_DIR]

Case A (Figs. 2, 3): m = 1 kg, k1 = k2 = 4 N/m, l = 1 m, c = 0, Ffmax = 0; case B
(Figs. 4, 5): c = 0.3 N/(m/s); case C (Figs. 6, 7): Ffmax = 0.9 N; all from x(0) = 3 m,
dx/dt(0) = 0, over 30 s at dt = 1e-3 s.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sweep import Params, simulate  # noqa: E402
from sweep.plot import time_history, trajectories  # noqa: E402

FIGURES = {  # figure numbers: (time histories, trajectories)
    "A": (Params(), (2, 3), 20.0),
    "B": (Params(c=0.3), (4, 5), 30.0),
    "C": (Params(ffmax=0.9), (6, 7), 8.0),
}


def main(out_dir: str = ".") -> list[Path]:
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for case, (params, (fig_h, fig_t), t_end) in FIGURES.items():
        ds = simulate(params, x0=3.0, v0=0.0, t_end=t_end, dt=1e-3)
        for number, draw in ((fig_h, time_history), (fig_t, trajectories)):
            fig = draw(ds, title=f"Fig. {number} (case {case})")
            path = folder / f"fig{number}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
            print(f"wrote {path}")
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
