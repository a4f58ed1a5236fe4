"""Records made ready for a fit: the velocity (given, or estimated from x), the samples
the residual uses, the noise levels, the mass, and the problem several records make
together (``docs/design.md``, "Identification")."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .data import Signals, check_signals
from .derivative import estimate_velocity, force_noise, noise_level
from .design import Design, global_columns


#: Fewest samples a record may have.
MIN_SAMPLES = 16
#: Noise of x, relative to its rms, below which a record counts as noise-free (the
#: fourth difference of a smooth motion sampled at 1e-3 s is about 1e-10 of it).
NOISE_FREE = 1e-8


@dataclass
class Prepared:
    """One record ready for the regression: the samples used and how v was obtained."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray  # external force [N], zeros when none was measured
    used: np.ndarray
    slow: np.ndarray  # |v| within the velocity's noise: stick or slow sliding
    velocity: str
    window: int  # filter window [samples]; 1 when v was given
    noise_x: float
    noise_v: float
    noise_f: float
    x_smooth: np.ndarray  # x through the velocity filter (the bootstrap's noise-free path)
    has_force: bool


def prepare(sig: Signals, window: int | None = None) -> Prepared:
    """Velocity (given or estimated, with this filter window if given) and the mask of
    samples used."""
    n = len(sig.t)
    if sig.v is None:
        est = estimate_velocity(sig.x, sig.dt, window)
        v, window, noise_v, velocity = est.v, est.window, est.noise_v, est.describe()
        x_smooth, noise_x = est.x, est.noise_x
        margin = window // 2
        turns = np.flatnonzero(np.diff(np.sign(v)) != 0)
        excluded = np.zeros(n + 1, int)
        np.add.at(excluded, np.maximum(turns - margin, 0), 1)
        np.add.at(excluded, np.minimum(turns + margin + 2, n), -1)
        excluded = np.cumsum(excluded)[:n] > 0
        excluded[:margin] = True
        excluded[n - margin:] = True
    else:
        v = sig.v
        noise_v = noise_level(v)
        window, velocity = 1, "v given"
        excluded = np.zeros(n, bool)
        x_smooth, noise_x = sig.x, noise_level(sig.x)
    slow = (v == 0.0) | (np.abs(v) <= 3.0 * noise_v)
    f = np.zeros(n) if sig.f is None else sig.f
    noise_f = force_noise(sig.f, sig.harmonic)
    # x itself is used raw: smoothing it by the velocity filter biases it at the kinks
    return Prepared(sig.t, sig.x, v, sig.a, f, ~slow & ~excluded, slow, velocity, window,
                    noise_x, noise_v, noise_f, x_smooth, sig.f is not None)


@dataclass
class Problem:
    """The records of one rig, prepared, with the mass (known, or fitted)."""

    records: list[Prepared]
    m: float
    fit_m: bool

    def stacked(self, name: str) -> np.ndarray:
        """One array of every record's used samples."""
        return np.concatenate([getattr(r, name)[r.used] for r in self.records])

    def lhs(self) -> np.ndarray:
        """y [N]: m a - f for a known mass, -f when m is fitted."""
        f = self.stacked("f")
        return -f if self.fit_m else self.m * self.stacked("a") - f

    def columns(self) -> np.ndarray:
        return global_columns(self.stacked("v"), self.stacked("a") if self.fit_m else None)

    def design(self) -> Design:
        return Design(self.stacked("x"), self.columns(), self.lhs(),
                      max(r.window for r in self.records))

    @property
    def n_used(self) -> int:
        return int(sum(r.used.sum() for r in self.records))


def as_signals(record, i) -> Signals:
    if isinstance(record, Signals):
        return record
    if not isinstance(record, Mapping):
        raise ValueError(f"record {i} is neither Signals nor a mapping of t, x, a[, v, f]")
    missing = [k for k in ("t", "x", "a") if k not in record]
    if missing:
        raise ValueError(f"record {i} has no {missing[0]!r}")
    return check_signals(record["t"], record["x"], record["a"], record.get("v"),
                         record.get("f"), min_samples=MIN_SAMPLES, name=f"record {i}")


def mass_of(signals, m, fit_m) -> tuple[float, str]:
    stated = {s.name: s.m for s in signals if s.m is not None}
    if m is None and fit_m and not stated:
        return 1.0, "a placeholder: m is fitted"
    if m is None:
        if not stated:
            raise ValueError("the mass is needed: give m [kg] (no record states it)")
        name, m = next(iter(stated.items()))
        source = f"the attribute m of {name}"
    else:
        source = "given"
    m = check_mass(m)
    for name, value in stated.items():
        if not math.isclose(value, m, rel_tol=1e-12):
            raise ValueError(f"{name} states m = {value:g} kg, but the fit is for m = "
                             f"{m:g} kg: one rig has one mass")
    return m, source


def check_mass(m) -> float:
    """m as a float [kg], or ValueError."""
    try:
        m = float(m)
    except (TypeError, ValueError):
        raise ValueError(f"m must be a number > 0 [kg], got {m!r}") from None
    if not math.isfinite(m) or m <= 0:
        raise ValueError(f"m must be a finite number > 0 [kg], got {m}")
    return m


def is_noise_free(signals) -> bool:
    return all(noise_level(s.x) <= NOISE_FREE * math.sqrt(float(np.mean(s.x * s.x)))
               for s in signals)
