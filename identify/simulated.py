"""The records as the output error simulates them: each one's signals, the samples of a
in its residual and its noise, the model simulated over it exactly, the stretches a
record under a noisy force is shot in, and where the simulated a jumps
(``docs/identification.md``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sweep.model import Params
from sweep.motion.checks import METHODS, check_time_grid
from sweep.motion.simulation import run_kernel

from .data import Signals
from .derivative import MIN_WINDOW, choose_window, force_noise, noise_level

#: A record under a measured noisy force is shot in stretches of about this many periods
#: of its motion, and of at least MIN_STRETCH samples.
STRETCH_PERIODS = 3.0
MIN_STRETCH = 400
#: Samples of a left out on either side of each velocity zero, stick and release of
#: the simulated model: a jumps there by friction, and a jump crossing a sample would
#: make the residual jump with the parameters.
JUMP_MARGIN = 2
JUMP_Z = 4.0
_EXACT = METHODS["exact"][0]


@dataclass
class Record:
    """One record as the output error sees it: the signals, the samples of a in the
    residual, a start for its initial state and the noise of x and a."""

    sig: Signals
    x0: float
    v0: float
    used_a: np.ndarray | None = None
    noise_x: float = 1.0
    noise_a: float = 1.0

    def residual(self, x_sim, a_sim, n) -> np.ndarray:
        """Weighted simulated minus measured x and a on the first n samples."""
        rx = (x_sim - self.sig.x[:n]) / self.noise_x
        if self.used_a is None:
            return rx
        used = self.used_a[:n]
        return np.concatenate([rx, (a_sim[used] - self.sig.a[:n][used]) / self.noise_a])

    @property
    def n(self) -> int:
        return len(self.sig.x)

    def stage_length(self, stage: float) -> int:
        """The samples of the residual on a fraction ``stage`` of the record."""
        return max(int(stage * self.n), min(self.n, 16))


def simulate(values: dict[str, float], record: Record, x0: float, v0: float,
             n: int | None = None, with_v: bool = False) -> tuple[np.ndarray, ...]:
    """x [m] and a [m/s^2] (and v [m/s] with ``with_v``) of the model with these values
    (k1, k2, c, ffmax, f_bias, m, x_gap, x_upper) from (x0, v0) in the data's frame, at
    the record's first n samples."""
    sig = record.sig
    n = record.n if n is None else n
    t = sig.t[:n] - sig.t[0]
    bias = values.get("f_bias", 0.0)
    # f0 cos(omega t) runs exactly from t = 0; otherwise the force's samples are used
    exact = sig.harmonic is not None and bias == 0.0 and sig.t[0] == 0.0
    f0, omega = sig.harmonic if exact else (0.0, 0.0)
    force = None
    if sig.f is not None and f0 == 0.0:
        force = np.vstack([t, sig.f[:n] + bias])
    elif bias != 0.0:
        force = np.array([[0.0, max(t[-1], sig.dt)], [bias, bias]])
    l = max(values["x_upper"] - values["x_gap"], 0.0)
    model = Params(m=values["m"], k1=values["k1"], k2=values["k2"], l=l, c=values["c"],
                   ffmax=values["ffmax"], f0=f0, omega=omega)
    grid = check_time_grid(model, float(t[-1]), sig.dt, "exact")
    samples = run_kernel(model, x0 - values["x_gap"], v0, grid, _EXACT, True,
                         force=force)[0]
    x, v, a = (s[:n] for s in samples)
    return (x + values["x_gap"], a, v) if with_v else (x + values["x_gap"], a)


def away_from_jumps(values: dict[str, float], record: Record, x0: float, v0: float,
                    spread_v: np.ndarray) -> np.ndarray:
    """The samples of a whose simulated value (the model with ``values`` from (x0, v0))
    lies clear of every jump of friction: a change of sign of v, a stick or a release,
    and the start, where v0's sign sets friction.  Without friction, every sample.

    A jump's time is known to spread_v / |a| near it, spread_v [m/s] the standard error
    of the simulated v at each sample: ``JUMP_MARGIN`` samples and ``JUMP_Z`` of those
    standard errors are left out on either side (a motion dying out turns ever more
    slowly, and its last turns are placed less well)."""
    keep = np.ones(record.n, bool)
    if values["ffmax"] <= 0.0:
        return keep
    _, a, v = simulate(values, record, x0, v0, with_v=True)
    sign = np.sign(v)
    # a jump between samples k and k + 1 (a stick runs at v = 0 exactly)
    for k in np.flatnonzero(sign[1:] != sign[:-1]):
        side = slice(max(k - 1, 0), min(k + 3, record.n))
        rate = max(float(np.max(np.abs(a[side]))), 1e-300)
        late = float(np.max(spread_v[side])) / rate / record.sig.dt
        margin = JUMP_MARGIN + int(min(math.ceil(JUMP_Z * late), record.n))
        keep[max(k + 1 - margin, 0):k + 1 + margin] = False
    keep[:JUMP_MARGIN] = False
    return keep


def initial_state(sig: Signals, window: int) -> tuple[float, float]:
    """(x0, v0) from a cubic through the record's first samples: ``window`` of them, or
    when that is shorter than the velocity filter would take at this noise, as many
    as it would (a given v has window 1, and a cubic through a few noisy samples
    starts the state fit far off)."""
    if window < MIN_WINDOW:
        window = choose_window(sig.x, sig.dt, noise_level(sig.x))
    w = int(min(max(window, MIN_WINDOW), len(sig.x)))
    tau = sig.t[:w] - sig.t[0]
    poly = np.polynomial.Polynomial.fit(tau, sig.x[:w], 3)
    return float(poly(0.0)), float(poly.deriv()(0.0))


def stretches(sig: Signals) -> list[slice]:
    """The stretches of a record shot each from its own state: the whole record, unless
    a measured force carries noise (then about ``STRETCH_PERIODS`` periods of the motion's
    dominant frequency each, at least ``MIN_STRETCH`` samples)."""
    n = len(sig.x)
    if not force_noise(sig.f, sig.harmonic):
        return [slice(0, n)]
    # periods in the record: the spectrum's peak above its lowest bins, where the drift
    # of the centre of an asymmetric, decaying motion lies
    spectrum = np.abs(np.fft.rfft(sig.x - np.mean(sig.x)))
    periods = int(np.argmax(spectrum[3:])) + 3 if spectrum.size > 4 else 1
    size = max(int(n * STRETCH_PERIODS / periods), MIN_STRETCH)
    edges = np.linspace(0, n, max(n // size, 1) + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def piece(sig: Signals, part: slice) -> Signals:
    if part == slice(0, len(sig.x)):
        return sig
    cut = {name: getattr(sig, name)[part] for name in ("t", "x", "a", "v", "f")
           if getattr(sig, name) is not None}
    return replace(sig, **cut)
