"""Velocity from displacement: a Savitzky-Golay differentiator whose window is chosen
from the estimated noise level and the sampling step."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import oaconvolve, savgol_coeffs
from scipy.stats import median_abs_deviation

#: Polynomial order of the local fits.
POLYORDER = 3
#: Smallest and largest windows [samples].
MIN_WINDOW, MAX_WINDOW = 7, 2001
#: The window is the smallest whose noise in v is at most this fraction of rms(v)...
NOISE_FRACTION = 4e-3
#: ... and at most this fraction of the median time between velocity zeros, so that the
#: samples the fit excludes around each turning point (half a window on either side)
#: leave most of a short visit to a stiff spring.
TURN_FRACTION = 1.0 / 8.0
#: Sign changes of v count as velocity zeros only between samples faster than this
#: fraction of the record's high speeds (its 99th percentile of |v|).
TURN_SPEED = 0.05
#: White noise of variance s^2 gives a fourth difference of variance 70 s^2.
_D4 = math.sqrt(70.0)
#: The filter's own rounding, as a noise on x relative to max |x|: the FFT convolution
#: leaves about 2 eps max|x| times the filter's gain on v (measured: 2e-13 m/s on a stick
#: at x = -1.05 m, window 7 at dt = 1e-3 s), so noise-free data are never taken for
#: noiseless ones and a filtered stick's rounding is not taken for motion.
ROUNDING = 8.0 * 2.220446049250313e-16
#: A measured force whose noise is below this fraction of its rms is taken as exact.
EXACT_FORCE = 1e-6


@dataclass(frozen=True)
class VelocityEstimate:
    """v [m/s] and smoothed x [m] from x, with the settings used."""

    v: np.ndarray
    x: np.ndarray
    window: int
    noise_x: float
    noise_v: float

    def describe(self) -> str:
        return (f"v estimated from x by a Savitzky-Golay differentiator (order {POLYORDER}, "
                f"window {self.window} samples), chosen so that its noise, "
                f"{self.noise_v:.3g} m/s from the estimated noise of x "
                f"({self.noise_x:.3g} m), is at most {NOISE_FRACTION:.1%} of rms(v), and "
                f"the window at most {TURN_FRACTION:.3g} of the median time between "
                "velocity zeros")


def noise_level(signal: np.ndarray) -> float:
    """Standard deviation of white noise on a smooth signal, from its fourth difference
    (median absolute deviation, robust to the signal and to a few kinks)."""
    d4 = np.diff(signal, 4)
    if d4.size == 0:
        return 0.0
    return float(median_abs_deviation(d4, scale="normal") / _D4)


def force_noise(f: np.ndarray | None, harmonic=None) -> float:
    """The noise of a measured force [N] (``noise_level``): 0 without one, for a file's
    harmonic forcing, and for samples whose noise lies below ``EXACT_FORCE`` of their
    rms (a force known exactly, sampled)."""
    if f is None or harmonic is not None:
        return 0.0
    level = noise_level(f)
    return level if level > EXACT_FORCE * math.sqrt(float(np.mean(f * f))) else 0.0


@functools.lru_cache(maxsize=256)
def _coeffs(window: int, deriv: int, dt: float) -> np.ndarray:
    return savgol_coeffs(window, POLYORDER, deriv=deriv, delta=dt)


def derivative_gain(window: int, dt: float) -> float:
    """Factor from noise on x [m] to noise on the estimated v [m/s]."""
    h = _coeffs(window, 1, dt)
    return float(np.sqrt(np.sum(h * h)))


def savgol(x: np.ndarray, window: int, deriv: int, dt: float) -> np.ndarray:
    """Savitzky-Golay filter by overlap-add convolution (O(n log window)).  The first and
    last window // 2 samples are not reliable (the fit excludes them)."""
    return oaconvolve(x, _coeffs(window, deriv, dt), mode="same")


def choose_window(x: np.ndarray, dt: float, sigma: float) -> int:
    """Smallest window whose noise in v is at most NOISE_FRACTION of rms(v), capped at
    TURN_FRACTION of the median time between velocity zeros (with fewer than three
    zeros, of the time the mass is moving per zero, plus one)."""
    largest = min(MAX_WINDOW, len(x) - (1 - len(x) % 2))
    window = MIN_WINDOW
    if sigma > 0.0:
        rough = savgol(x, min(largest, 51) | 1, 1, dt)
        target = NOISE_FRACTION * float(np.sqrt(np.mean(rough * rough)))
        while window < largest and sigma * derivative_gain(window, dt) > target:
            window = min(largest, int(window * 1.25) | 1)
        v = savgol(x, window, 1, dt)
        # velocity zeros with hysteresis: only sign changes between samples clearly away
        # from zero count (noise during a stick phase, or a slow creep, must not)
        speed = np.abs(v)
        floor = max(3.0 * sigma * derivative_gain(window, dt),
                    TURN_SPEED * float(np.quantile(speed, 0.99)))
        clear = np.flatnonzero(speed > floor)
        signs = np.sign(v[clear])
        turns = clear[1:][np.diff(signs) != 0]
        if turns.size >= 3:
            cap = int(TURN_FRACTION * np.median(np.diff(turns))) | 1
        else:
            # a short motion (a crossing or two, then a long stick): the window must
            # still be short against the motion, not against the whole record
            cap = int(TURN_FRACTION * clear.size / (turns.size + 1)) | 1
        window = min(window, max(cap, MIN_WINDOW))
    return max(POLYORDER + 2 | 1, min(window, largest))


def estimate_velocity(x: np.ndarray, dt: float, window: int | None = None) -> VelocityEstimate:
    """Estimate v from x sampled every dt [s]; the window follows the noise level (at
    least the filter's own rounding, ``ROUNDING``) unless given."""
    sigma = max(noise_level(x), ROUNDING * float(np.max(np.abs(x))))
    if window is None:
        window = choose_window(x, dt, sigma)
    return VelocityEstimate(savgol(x, window, 1, dt), savgol(x, window, 0, dt), window,
                            sigma, sigma * derivative_gain(window, dt))
