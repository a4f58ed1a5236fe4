"""Every kind of picture ``sweep plot`` and ``identify --plot`` draw, once each, made by
the commands a user types, and the page that shows them (``docs/gallery.md``).

    python scripts/gallery.py [OUTPUT_DIR]      # default: docs/gallery and docs/gallery.md

Each entry runs its commands in OUTPUT_DIR (files are small: short runs, small grids).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import identify.cli
import sweep.cli

ROOT = Path(__file__).resolve().parents[1]

#: (file to make, commands that make it); a command is a shell line of sweep or identify.
FILES = [
    ("a.nc", ["sweep simulate -o a.nc"]),
    ("c.nc", ["sweep simulate --ffmax 0.9 -o c.nc"]),
    ("forced.nc", ["sweep simulate --f0 1 --omega 1.7 --c 0.1 --ffmax 0.3 --x0 0 -o forced.nc"]),
    ("grid.toml", []),
    ("grid.nc", ["sweep map grid.toml -o grid.nc"]),
    ("cases.toml", []),
    ("cases.nc", ["sweep map cases.toml -o cases.nc"]),
    ("frf.nc", ["sweep response -o frf.nc"]),
    ("branch.nc", ["sweep continue -o branch.nc"]),
    ("curves.toml", []),
    ("curves.nc", ["sweep continue curves.toml -o curves.nc"]),
    ("frf2.toml", []),
    ("frf2.nc", ["sweep response frf2.toml -o frf2.nc"]),
    ("shaken.nc", ["sweep simulate --f0 6 --omega 3 --k1 9 --k2 4 --c 0.1 --ffmax 0.2 "
                   "--x0 0 --t-end 30 -o shaken.nc"]),
    ("shaken-soft.nc", ["sweep simulate --f0 2.5 --omega 1.5 --k1 9 --k2 4 --c 0.1 "
                        "--ffmax 0.2 --x0 0.5 --t-end 30 -o shaken-soft.nc"]),
]
TOML = {
    "grid.toml": "[params]\nffmax = 0.05\n[sweep]\nx0 = {start = 1.5, stop = 5.0, num = 60}\n"
                 "l = [0.0, 0.5, 1.5]\nc = [0.05, 0.2]\n[run]\nt_end = 40.0\n",
    "cases.toml": "[cases]\nx0 = [2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 2.2, 2.8, 3.6, 4.2]\n"
                  "c = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]\n"
                  "[run]\nt_end = 40.0\n",
    "curves.toml": "[curve]\nfrom_file = \"branch.nc\"\nkind = \"fold\"\nparameter = \"f0\"\n"
                   "start = 0.3\nstop = 2.0\n",
    "frf2.toml": "[params]\nc = 0.2\nffmax = 0.1\nl = 0.5\n[sweep]\n"
                 "omega = {start = 0.9, stop = 2.1, num = 41}\n"
                 "f0 = {start = 0.3, stop = 1.4, num = 23}\n",
}
#: (picture, what it shows, command).
PICTURES = [
    ("history.png", "time history of x, v and a with the lettered events (the paper's case A)",
     "sweep plot a.nc -o history.png"),
    ("trajectories.png", "the paper's four trajectory views: x-v, 3-D x-v-a, x-a with the "
     "spring energies, v-a (case C, friction 0.9 N)",
     "sweep plot c.nc --kind trajectories -o trajectories.png"),
    ("3d.png", "the 3-D x-v-a trajectory with the force surface, forced",
     "sweep plot forced.nc --kind 3d --surface -o 3d.png"),
    ("spectrum.png", "amplitude spectra of x and a, forced",
     "sweep plot forced.nc --kind spectrum -o spectrum.png"),
    ("animation.gif", "the phase point on the x-v and x-a planes",
     "sweep plot c.nc --kind animation --frames 40 -o animation.gif"),
    ("map.png", "period against amplitude for three clearances, at one damping of two "
     "(chosen by --sel)", "sweep plot grid.nc --along l --sel c=0.2 -o map.png"),
    ("map-image.png", "the same as a colour map, clearances at their own values",
     "sweep plot grid.nc --kind map-image --along l -o map-image.png"),
    ("map-cases.png", "a list of cases: every cycle's period against its amplitude, "
     "coloured by c", "sweep plot cases.nc --along c -o map-cases.png"),
    ("map-against.png", "each cycle's period against the damping of its case",
     "sweep plot cases.nc --against c --along x0 -o map-against.png"),
    ("resonance.png", "resonance curves up and down for three clearances",
     "sweep plot frf.nc -o resonance.png"),
    ("bifurcation.png", "the bifurcation diagram of the stroboscopic samples, one colour "
     "per clearance", "sweep plot frf.nc --kind bifurcation --along l -o bifurcation.png"),
    ("branch.png", "a branch of periodic orbits by continuation through its folds (stable "
     "solid, unstable dashed, special points marked) over the brute-force up and down "
     "sweeps of the same oscillator", "sweep plot branch.nc --over frf.nc -o branch.png"),
    ("multipliers.png", "the Floquet multipliers of every orbit of that branch, with the "
     "unit circle", "sweep plot branch.nc --kind multipliers -o multipliers.png"),
    ("curves.png", "the folds of that branch followed in f0: the two folds of its "
     "resonance meet in a cusp, inside them three orbits coexist (shaded)",
     "sweep plot curves.nc -o curves.png"),
    ("curves-over.png", "the same curves over a brute-force response swept in omega and "
     "f0 (grey: the up sweep's amplitude; dashed: where the up and down sweeps differ)",
     "sweep plot curves.nc --over frf2.nc -o curves-over.png"),
    ("fit.png", "a fit's diagnostics: the restoring force the data show against x with "
     "the fitted spring law over it, and the residuals",
     "identify c.nc -o fit.json --plot fit.png --intervals wald"),
    ("fit-forced.png", "the same for a forced test (the file's force f0 cos(omega t) taken "
     "off: m a - f - Fd - Ff against x)",
     "identify shaken.nc -o fit.json --plot fit-forced.png --intervals wald"),
    ("fit-records.png", "two records of one rig fitted together (one parameter set, the "
     "gap's edges shared): each record's samples in its own colour, and a residual panel "
     "for each", "identify shaken.nc shaken-soft.nc -o fit.json --plot fit-records.png"),
]


def run(line: str, where: Path) -> None:
    """Run one command line of the gallery in ``where``."""
    import os

    words = shlex.split(line)
    main = {"sweep": sweep.cli.main, "identify": identify.cli.main}[words[0]]
    here = os.getcwd()
    os.chdir(where)
    try:
        status = main(words[1:] + (["--quiet"] if words[1] in ("map", "response") else []))
    finally:
        os.chdir(here)
    if status != 0:
        raise RuntimeError(f"`{line}` exited with {status}")


def main(out: Path | None = None) -> Path:
    """Make every file and picture in ``out`` and write the page; returns its path."""
    default = out is None
    out = ROOT / "docs" / "gallery" if default else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, commands in FILES:
        if name in TOML:
            (out / name).write_text(TOML[name])
        for line in commands:
            run(line, out)
    for _, _, line in PICTURES:
        run(line, out)
    for name, _ in FILES:
        (out / name).unlink()
    (out / "fit.json").unlink()
    page = ROOT / "docs" / "gallery.md" if default else out / "gallery.md"
    page.write_text(_page(out if not default else Path("gallery")))
    return page


def _page(folder: Path) -> str:
    lines = ["# Gallery", "",
             "Every kind of picture the tool draws, once each, with the commands that made "
             "it. `python scripts/gallery.py` makes them all again (the test suite runs it).",
             "", "The files the pictures are drawn from:", "", "```sh"]
    for name, commands in FILES:
        if name in TOML:
            lines += [f"cat > {name} <<'EOF'", TOML[name].rstrip(), "EOF"]
        lines += commands
    lines += ["```", ""]
    for picture, what, line in PICTURES:
        lines += [f"## {Path(picture).stem}", "", what[0].upper() + what[1:] + ":", "",
                  f"    {line}", "", f"![{what}]({folder / picture})", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else None))
