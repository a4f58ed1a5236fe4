"""Velocity from displacement: a Savitzky-Golay differentiator whose window is chosen
from the estimated noise level and the sampling step."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

#: Polynomial order of the local fits.
POLYORDER = 3
#: Smallest and largest windows [samples].
MIN_WINDOW, MAX_WINDOW = 7, 2001
#: The window is the smallest whose noise in v is at most this fraction of rms(v).
NOISE_FRACTION = 4e-3
#: White noise of variance s^2 gives a fourth difference of variance 70 s^2.
_D4 = math.sqrt(70.0)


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
                f"({self.noise_x:.3g} m), is at most {NOISE_FRACTION:.1%} of rms(v); x "
                "smoothed by the same filter")


def noise_level(signal: np.ndarray) -> float:
    """Standard deviation of white noise on a smooth signal, from its fourth difference
    (median absolute deviation, robust to the signal and to a few kinks)."""
    d4 = np.diff(signal, 4)
    if d4.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(d4 - np.median(d4))) / _D4)


def derivative_gain(window: int, dt: float) -> float:
    """Factor from noise on x [m] to noise on the estimated v [m/s]."""
    h = savgol_coeffs(window, POLYORDER, deriv=1, delta=dt, use="dot")
    return float(np.sqrt(np.sum(h * h)))


def estimate_velocity(x: np.ndarray, dt: float) -> VelocityEstimate:
    """Estimate v from x sampled every dt [s]; the window follows the noise level."""
    sigma = noise_level(x)
    largest = min(MAX_WINDOW, len(x) - (1 - len(x) % 2))
    window = MIN_WINDOW
    if sigma > 0.0:
        rough = savgol_filter(x, min(largest, 51) | 1, POLYORDER, deriv=1, delta=dt)
        target = NOISE_FRACTION * float(np.sqrt(np.mean(rough * rough)))
        while window < largest and sigma * derivative_gain(window, dt) > target:
            window = min(largest, int(window * 1.25) | 1)
    window = max(POLYORDER + 2 | 1, min(window, largest))
    v = savgol_filter(x, window, POLYORDER, deriv=1, delta=dt, mode="interp")
    xs = savgol_filter(x, window, POLYORDER, deriv=0, mode="interp")
    return VelocityEstimate(v, xs, window, sigma, sigma * derivative_gain(window, dt))
