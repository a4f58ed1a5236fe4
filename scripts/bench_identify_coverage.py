"""How often the default 95 % intervals of ``identify.fit`` hold the truth, how far the
estimates lean, and what a fit costs, on the scenes of ``tests/coverage_scenes.py``
over many noise draws.

    python scripts/bench_identify_coverage.py [--draws 100] [--jobs 2] [--scenes f,g]

Each scene's noise-free record comes from an independent solver (``baselines.
scipy_driven``: scipy's DOP853 restarted at every event, rtol 1e-12); every draw adds
Gaussian noise of 1 % of each signal's RMS to x and a (and to v when v is given, and
to a force measured rather than known), from its own seed.  v is either estimated from x or given.
Printed per scene and parameter: coverage of the 95 % interval, mean error over the
spread of the estimates (|value| <= 0.3 means no lean that matters), mean relative
error, the time per fit, and the spread and the reported standard error against the
Cramer-Rao bound of the exact model at the truth, with a measured force's noise where
the scene has one (``tests/cramer_rao.py``).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

# the scenes and the independent baselines are the tests' own
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import cramer_rao  # noqa: E402
from coverage_scenes import NAMES, SCENES, noisy_fit, record, truth  # noqa: E402


def coverage(key: str, draws: int, v_given: bool) -> dict:
    """Coverage, lean and cost of one scene over ``draws`` noise draws."""
    scene = SCENES[key]
    rec = record(scene)
    true = truth(scene)
    rows = {n: [] for n in NAMES}
    estimators = []
    start = time.perf_counter()
    for seed in range(draws):
        result = noisy_fit(scene, rec, 1000 + seed, v_given)
        estimators.append(result.estimator)
        for name in NAMES:
            est = result.params.get(name)
            if est is None or not est.identifiable or est.fixed:
                continue
            lo, hi = est.ci95
            rows[name].append((est.value - true[name], lo <= true[name] <= hi, est.stderr))
    seconds = (time.perf_counter() - start) / draws
    table = {}
    for name, pairs in rows.items():
        if len(pairs) < draws:
            continue
        err = np.array([e for e, _, _ in pairs])
        table[name] = {"coverage": float(np.mean([ok for _, ok, _ in pairs])),
                       "lean": float(err.mean() / err.std(ddof=1)),
                       # an edge at 0 relative to the gap's width
                       "mean_rel": float(err.mean() / (abs(true[name]) or true["l"])),
                       "spread": float(err.std(ddof=1)),
                       "stderr": float(np.mean([sd for *_, sd in pairs]))}
    # the bounds hold x and a (and the force) only: against them, the rows with v
    # estimated; with the force's noise where it is measured
    if not v_given:
        known = cramer_rao.known_force(key, list(table))
        noisy = cramer_rao.measured_force(key, list(table)) if scene.force_measured \
            else known
        for name in known:
            table[name] |= {"crb_known_force": known[name], "crb": noisy[name]}
    return {"scene": key, "v_given": v_given, "draws": draws, "seconds": seconds,
            "output_error": estimators.count("output error"), "table": table}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--scenes", default=",".join(SCENES))
    args = ap.parse_args()
    tasks = [(k, args.draws, given) for k in args.scenes.split(",") for given in
             (False, True)]
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(coverage, *zip(*tasks)))
    print(f"coverage of the default 95 % intervals (Wald of the output error), "
          f"{args.draws} draws, 1 % noise unless the scene says otherwise")
    print("| scene | v | s/fit | " + " | ".join(n for n in NAMES) + " |")
    print("|---|---|---|" + "---|" * len(NAMES))
    for r in results:
        cells = []
        for name in NAMES:
            e = r["table"].get(name)
            cells.append("-" if e is None else
                         f"{100 * e['coverage']:.0f} % ({e['lean']:+.2f})")
        print(f"| {r['scene']}: {SCENES[r['scene']].label} | "
              f"{'given' if r['v_given'] else 'estimated'} | {r['seconds']:.2f} | "
              + " | ".join(cells) + " |")
    print("\ncell: coverage (mean error / spread of the estimates)")
    print("\nmean relative error, v estimated:")
    for r in results:
        if not r["v_given"]:
            print(f"  {r['scene']}: " + ", ".join(
                f"{n} {e['mean_rel']:+.1e}" for n, e in r["table"].items()))
    print("\nprecision against the Cramer-Rao bound at the truth, v estimated: spread of "
          "the estimates / bound (mean reported standard error / bound); * the force "
          "measured with noise: the bound holds it, and [in brackets] the bound with the "
          "force known over it")
    for r in results:
        if not r["v_given"]:
            star = "*" if SCENES[r["scene"]].force_measured else ""
            print(f"  {r['scene']}{star}: " + ", ".join(
                f"{n} {e['spread'] / e['crb']:.2f} ({e['stderr'] / e['crb']:.2f})"
                + (f" [{e['crb'] / e['crb_known_force']:.2f}]" if star else "")
                for n, e in r["table"].items() if "crb" in e))
    fallbacks = [f"{r['scene']} ({'given' if r['v_given'] else 'est.'}): "
                 f"{r['draws'] - r['output_error']}" for r in results
                 if r["output_error"] < r["draws"]]
    print("draws left to the equation error: " + (", ".join(fallbacks) or "none"))


if __name__ == "__main__":
    main()
