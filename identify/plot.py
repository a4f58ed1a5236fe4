"""Fit diagnostics: the measured x-a trajectory with the fitted force law over it, and
the residuals.  Takes the data and a FitResult; draws, computes nothing new."""

from __future__ import annotations

import numpy as np

from sweep._names import IDENTIFIED

from .fit import predict_acceleration


def fit_diagnostics(result, t, x, a, fig=None):
    """Two panels: x-a (measured trajectory, fitted model along it at the samples the
    fit used, the spring force law Fs(x)/m with the fitted gap) and the residual of a
    against time.  Returns the Figure."""
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(7.5, 6.5))
    ax1, ax2 = fig.subplots(2, 1, gridspec_kw={"height_ratios": [2.2, 1]})
    p = {n: (e.value if e.identifiable else 0.0) for n, e in result.params.items()}
    lo = p["x_gap"] if result.params["x_gap"].identifiable else -np.inf
    hi = (lo + p["l"]) if result.params["l"].identifiable else (
        np.inf if not result.params["k1"].identifiable else lo)
    predicted = predict_acceleration(x, result.v_used, result.m, p["k1"], p["k2"], lo, hi,
                                     p["c"], p["ffmax"])
    predicted = np.where(result.used, predicted, np.nan)
    ax1.plot(x, a, color="0.6", lw=0.6, label="measured a")
    ax1.plot(x, predicted, color="C3", lw=1.0, alpha=0.8, label="fitted model along (x, v)")
    grid = np.linspace(np.min(x), np.max(x), 400)
    spring = predict_acceleration(grid, np.zeros_like(grid) + 1e-300, result.m, p["k1"],
                                  p["k2"], lo, hi, 0.0, 0.0)
    ax1.plot(grid, spring, color="k", ls="--", lw=1.2, label="spring force Fs(x) / m")
    for edge in (lo, hi):
        if np.isfinite(edge):
            ax1.axvline(edge, color="C0", lw=0.8, ls=":")
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("a [m/s2]")
    ax1.set_title(_title(result), fontsize=9)
    ax1.legend(fontsize=8, loc="upper right")
    ax1.grid(True, alpha=0.3)
    ax2.plot(t, a - predicted, color="C2", lw=0.5)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("residual a [m/s2]")
    ax2.set_title("residual at the samples used (stick, slow and filter-margin samples "
                  "left out)", fontsize=8)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def _title(result):
    parts = []
    for name, unit in IDENTIFIED.items():
        e = result.params[name]
        parts.append(f"{name} = {e.value:.4g} {unit}" if e.identifiable else f"{name}: -")
    return "fit: " + ", ".join(parts)
