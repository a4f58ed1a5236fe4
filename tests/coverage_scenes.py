"""The scenes of the identification coverage experiment: oscillators, their records
from the independent scipy solution (``baselines.scipy_driven``) and one noisy fit each.
Used by ``tests/test_identify_coverage.py`` and ``scripts/bench_identify_coverage.py``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import identify
from baselines import scipy_driven

DT = 1e-3
#: The noise of a draw in ``noisy_fit`` unless a scene says otherwise, as a fraction of
#: each signal's rms.
LEVEL = 0.01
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
    #: The force is measured with noise (as x and a) rather than known.
    force_measured: bool = False
    #: The noise of every signal, as a fraction of its rms.
    level: float = LEVEL


SCENES = {
    "a": Scene("free, both springs", (0.8, 7.0, 15.0, 0.5, 0.15, 0.12), 0.3, 2.0, 25.0),
    "b": Scene("forced, harmonic 6 cos 3t", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3, 0.3,
               20.0, "harmonic"),
    "b2": Scene("forced, multisine (force noisy)", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3,
                0.3, 20.0, "multisine", force_measured=True),
    "c": Scene("one swing in spring 1", (1.5, 12.0, 3.0, 3.0, 0.08, 0.25), -0.25, 3.3,
               15.0),
    "d": Scene("offset: gap 2 m from x = 0", (0.8, 7.0, 15.0, 0.5, 0.15, 0.12), 2.0, 2.0,
               25.0),
    "e": Scene("forced, multisine, m fitted", (1.0, 9.0, 4.0, 1.0, 0.1, 0.2), -0.3, 0.3,
               20.0, "multisine", fit_m=True, force_measured=True),
    "f": Scene("forced, harmonic 6 cos 3t (force noisy)", (1.0, 12.0, 4.0, 1.0, 0.1, 0.2),
               -0.3, 0.3, 20.0, "harmonic", force_measured=True),
    "g": Scene("forced, 0.08 m into a soft spring", (2.0, 9.0, 2.0, 1.1, 0.1, 0.3), 0.0,
               0.4, 20.0, "harmonic"),
    "h": Scene("free, small c beside friction, 5 % noise", (1.0, 10.0, 6.0, 0.6, 0.03, 0.15),
               0.2, 2.0, 20.0, level=0.05),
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
        return s + scene.level * _rms(s) * rng.standard_normal(s.size)

    x, a, v = noisy(rec["x"]), noisy(rec["a"]), noisy(rec["v"])
    f = rec["f"]
    if scene.force_measured:
        f = noisy(f)
    return identify.fit(rec["t"], x, a, v if v_given else None, m=scene.p[0], f=f,
                        fit_m=scene.fit_m, **kwargs)


def random_scene(seed: int) -> tuple[Scene, np.ndarray | None]:
    """A free scene drawn at random: asymmetric springs, friction on or off (half the
    draws), a damping from small to large, a record of 8 or 20 s from a start above the
    gap that reaches both springs."""
    r = np.random.default_rng(seed)
    m, k1, k2 = r.uniform(0.5, 2.0), r.uniform(3.0, 30.0), r.uniform(3.0, 30.0)
    l, c = r.uniform(0.2, 1.5), r.uniform(0.02, 0.3)
    ffmax = float(r.choice([0.0, r.uniform(0.05, 0.3)]))
    gap, t_end = r.uniform(-1.0, 1.0), float(r.choice([8.0, 20.0]))
    return Scene(f"random free {seed}", (m, k1, k2, l, c, ffmax), gap,
                 l + r.uniform(0.8, 2.0), t_end)


def noisy_record(rec: dict, seed: int, level: float) -> dict:
    """The record with white noise of ``level`` times each signal's rms on x and a."""
    rng = np.random.default_rng(seed)
    return rec | {k: rec[k] + level * _rms(rec[k]) * rng.standard_normal(rec[k].size)
                  for k in ("x", "a")}
