"""How often the default 95 % intervals of ``identify.fit`` hold the truth, how far the
estimates lean, and what a fit costs, on six scenes over many noise draws.

    python scripts/bench_identify_coverage.py [--draws 100] [--jobs 2]

Each scene's noise-free record comes from an independent solver (``baselines.
scipy_driven``: scipy's DOP853 restarted at every event, rtol 1e-12); every draw adds
Gaussian noise of 1 % of each signal's RMS to x and a (and to v when v is given, and
to a measured force), from its own seed.  v is either estimated from x or given.
Printed per scene and parameter: coverage of the 95 % interval, mean error over the
spread of the estimates (|value| <= 0.3 means no lean that matters), mean relative
error, and the time per fit.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

import identify
from baselines import scipy_driven

DT = 1e-3
NAMES = ("k1", "k2", "c", "ffmax", "x_gap", "x_upper", "l", "m")


@dataclass(frozen=True)
class Scene:
    """An oscillator (m, k1, k2, l, c, ffmax), the gap's lower edge in the data's
    frame, the start (x0 above the lower edge, at rest), the record's length and its
    force (none, harmonic (f0, omega) given exactly, or a multisine measured with
    noise)."""

    label: str
    p: tuple[float, float, float, float, float, float]
    gap: float
    x0: float
    t_end: float
    force: str = "none"
    fit_m: bool = False


SCENES = {
    "a": Scene("free, both springs", (0.8, 7.0, 15.0, 0.5, 0.15, 0.12), 0.3, 2.0, 25.0),
    "b": Scene("forced, harmonic 6 cos 3t", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3, 0.3,
               20.0, "harmonic"),
    "b2": Scene("forced, multisine (force noisy)", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3,
                0.3, 20.0, "multisine"),
    "c": Scene("one swing in spring 1", (1.5, 12.0, 3.0, 3.0, 0.08, 0.25), -0.25, 3.3,
               15.0),
    "d": Scene("offset: gap 2 m from x = 0", (0.8, 7.0, 15.0, 0.5, 0.15, 0.12), 2.0, 2.0,
               25.0),
    "e": Scene("forced, multisine, m fitted", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3, 0.3,
               20.0, "multisine", fit_m=True),
}


def multisine(t):
    """Three tones across the rig's resonances [N]."""
    return 3.0 * np.cos(2.1 * t) + 2.5 * np.cos(3.3 * t + 1.0) + 2.0 * np.cos(4.7 * t + 2.0)


def harmonic(t):
    return 6.0 * np.cos(3.0 * t)


def record(scene: Scene) -> dict:
    """The noise-free record (t, x, v, a, f) of a scene, x in the data's frame."""
    m, k1, k2, l, c, ffmax = scene.p
    force = {"none": lambda t: 0.0 * t, "harmonic": harmonic, "multisine": multisine}[
        scene.force]
    t = np.arange(int(round(scene.t_end / DT)) + 1) * DT
    *_, states = scipy_driven(m, k1, k2, l, c, ffmax, force, scene.x0, 0.0, scene.t_end,
                              max_step=1.0 / 64.0, t_eval=t)
    x, v, a = states
    f = None if scene.force == "none" else force(t)
    return {"t": t, "x": x + scene.gap, "v": v, "a": a, "f": f}


def truth(scene: Scene) -> dict:
    m, k1, k2, l, c, ffmax = scene.p
    return {"k1": k1, "k2": k2, "c": c, "ffmax": ffmax, "x_gap": scene.gap,
            "x_upper": scene.gap + l, "l": l, "m": m}


def _rms(s):
    return float(np.sqrt(np.mean(s * s)))


def noisy_fit(scene: Scene, rec: dict, seed: int, v_given: bool, **kwargs):
    """One fit to the record with the draw ``seed`` of noise."""
    rng = np.random.default_rng(seed)

    def noisy(s):
        return s + 0.01 * _rms(s) * rng.standard_normal(s.size)

    x, a, v = noisy(rec["x"]), noisy(rec["a"]), noisy(rec["v"])
    f = rec["f"]
    if f is not None and scene.force == "multisine":
        f = noisy(f)
    return identify.fit(rec["t"], x, a, v if v_given else None, m=scene.p[0], f=f,
                        fit_m=scene.fit_m, **kwargs)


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
            rows[name].append((est.value - true[name], lo <= true[name] <= hi))
    seconds = (time.perf_counter() - start) / draws
    table = {}
    for name, pairs in rows.items():
        if len(pairs) < draws:
            continue
        err = np.array([e for e, _ in pairs])
        table[name] = {"coverage": float(np.mean([ok for _, ok in pairs])),
                       "lean": float(err.mean() / err.std(ddof=1)),
                       "mean_rel": float(err.mean() / abs(true[name]))}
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
          f"{args.draws} draws, 1 % noise")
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
    fallbacks = [f"{r['scene']} ({'given' if r['v_given'] else 'est.'}): "
                 f"{r['draws'] - r['output_error']}" for r in results
                 if r["output_error"] < r["draws"]]
    print("draws left to the equation error: " + (", ".join(fallbacks) or "none"))


if __name__ == "__main__":
    main()
