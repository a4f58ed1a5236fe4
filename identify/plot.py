"""Fit diagnostics: the restoring force the data show against x with the fitted spring
law over it, and the residuals.  Takes the data and a FitResult; draws, computes nothing
new."""

from __future__ import annotations

import numpy as np

from sweep._names import IDENTIFIED

from .fit import predict_acceleration


def fit_diagnostics(result, t, x, a, f=None, fig=None):
    """Two panels: the restoring force m a - f - f_bias - Fd(v) - Ff(v) [N] at the
    samples the fit used against x, with the fitted spring law Fs(x) and the gap's edges
    over it; the residual of a against time.  ``f`` is the measured force [N] (None:
    free vibration).  Returns the Figure."""
    import matplotlib.pyplot as plt

    if fig is None:
        fig = plt.figure(figsize=(7.5, 6.5))
    ax1, ax2 = fig.subplots(2, 1, gridspec_kw={"height_ratios": [2.2, 1]})
    p = {n: (e.value if e.identifiable else 0.0) for n, e in result.params.items()}
    lo = p["x_gap"] if result.params["x_gap"].identifiable else -np.inf
    hi = p["x_upper"] if result.params["x_upper"].identifiable else np.inf
    f = np.zeros_like(x) if f is None else np.asarray(f, float)
    v = result.v_used
    used = result.used
    m = result.m
    predicted = np.where(used, predict_acceleration(x, v, m, p, lo, hi, f), np.nan)
    # what the springs alone must supply: the data less every other force of the model
    restoring = m * a - f - p["f_bias"] + p["c"] * v + p["ffmax"] * np.sign(v)
    ax1.plot(x[used], restoring[used], ".", ms=1.5, color="0.45", alpha=0.5,
             label="m a - f - f_bias - Fd - Ff (data, samples used)")
    grid = np.linspace(np.min(x), np.max(x), 600)
    springs = {"k1": p["k1"], "k2": p["k2"]}
    spring = m * predict_acceleration(grid, np.full_like(grid, 1e-300), m, springs, lo, hi)
    ax1.plot(grid, spring, color="C3", lw=1.6, label="fitted Fs(x)")
    for edge, name in ((lo, "x_gap"), (hi, "x_upper")):
        if np.isfinite(edge):
            ax1.axvline(edge, color="C0", lw=0.8, ls=":")
            ax1.annotate(f" {name}", (edge, 0.02), xycoords=("data", "axes fraction"),
                         ha="left", va="bottom", fontsize=7, color="C0")
    for name, edge in (("x_upper", "lower_bound"), ("x_gap", "upper_bound")):
        bound = getattr(result.params[name], edge)
        if not result.params[name].identifiable and np.isfinite(bound):
            ax1.axvspan(*((bound, np.max(x)) if name == "x_upper" else (np.min(x), bound)),
                        color="C1", alpha=0.08, label=f"{name} undetermined: beyond here")
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("restoring force [N]")
    ax1.set_title(_title(result), fontsize=8, wrap=True)
    ax1.legend(fontsize=7, loc="upper right")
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
