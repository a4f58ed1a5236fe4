"""Fit diagnostics: the restoring force the data show against x with the fitted spring
law over it, and the residuals of each record.  Takes the data and a FitResult; draws,
computes nothing new."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sweep.plot.axes import wrap

from .data import Signals
from .equation_error import predict_acceleration
from .result import PARAMETERS

_TITLE_SIZE = 8


def fit_diagnostics(result, t=None, x=None, a=None, f=None, fig=None, *,
                    records: Sequence[Signals | Mapping] | None = None):
    """The restoring force m a - f - f_bias - Fd(v) - Ff(v) [N] at the samples the fit
    used against x, with the fitted spring law Fs(x) and the gap's edges over it; below
    it the residual of a against time, one panel per record.

    Give one record as ``t, x, a`` (and its measured force ``f`` [N], None for free
    vibration), or every record fitted together as ``records`` (``Signals`` or
    mappings of t, x, a[, f], in the order given to ``identify.fit_records``): each is
    then drawn in its own colour.  Returns the Figure."""
    import matplotlib.pyplot as plt

    if records is None:
        if t is None or x is None or a is None:
            raise ValueError("give t, x and a of the record, or records=[...]")
        records = [{"t": t, "x": x, "a": a, "f": f}]
    data = [_arrays(r, i) for i, r in enumerate(records)]
    if len(data) != len(result.used):
        raise ValueError(f"the fit has {len(result.used)} record(s), but {len(data)} "
                         "were given to draw")
    if fig is None:
        fig = plt.figure(figsize=(7.5, 4.6 + 1.5 * len(data)))
    axes = fig.subplots(1 + len(data), 1,
                        gridspec_kw={"height_ratios": [2.6] + [1.0] * len(data)})
    p = {n: (e.value if e.identifiable else 0.0) for n, e in result.params.items()}
    x_gap = p["x_gap"] if result.params["x_gap"].identifiable else -np.inf
    x_upper = p["x_upper"] if result.params["x_upper"].identifiable else np.inf
    m = result.m
    several = len(data) > 1
    x_all = np.concatenate([d[2] for d in data])
    for i, ((name, t_i, x_i, a_i, f_i), v, used) in enumerate(
            zip(data, result.v_used, result.used)):
        colour = f"C{i % 10}" if several else "0.45"
        # what the springs alone must supply: the data less every other force of the model
        restoring = m * a_i - f_i - p["f_bias"] + p["c"] * v + p["ffmax"] * np.sign(v)
        axes[0].plot(x_i[used], restoring[used], ".", ms=1.5, color=colour, alpha=0.5,
                     zorder=3,
                     label=(name if several else
                            "m a - f - f_bias - Fd - Ff (data, samples used)"))
        predicted = np.where(used, predict_acceleration(x_i, v, m, p, x_gap, x_upper, f_i), np.nan)
        ax = axes[1 + i]
        ax.plot(t_i, a_i - predicted, color=colour if several else "C2", lw=0.5)
        ax.set_ylabel("residual a\n[m/s²]")
        ax.set_title(f"{name}: residual at the samples used (stick, slow and "
                     "filter-margin samples left out)", fontsize=_TITLE_SIZE)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    grid = np.linspace(np.min(x_all), np.max(x_all), 600)
    springs = {"k1": p["k1"], "k2": p["k2"]}
    spring = m * predict_acceleration(grid, np.full_like(grid, 1e-300), m, springs, x_gap, x_upper)
    ax1 = axes[0]
    ax1.plot(grid, spring, color="C3", lw=1.2, label="fitted Fs(x)", zorder=2)
    for edge, name in ((x_gap, "x_gap"), (x_upper, "x_upper")):
        if np.isfinite(edge):
            ax1.axvline(edge, color="0.25", lw=0.8, ls=":")
            ax1.annotate(f" {name}", (edge, 0.02), xycoords=("data", "axes fraction"),
                         ha="left", va="bottom", fontsize=7, color="0.25")
    # each unresolved edge's band a colour of its own, so that the legend tells them apart
    for name, edge, band in (("x_upper", "lower_bound", "C1"), ("x_gap", "upper_bound", "C4")):
        bound = getattr(result.params[name], edge)
        if not result.params[name].identifiable and np.isfinite(bound):
            span = (bound, np.max(x_all)) if name == "x_upper" else (np.min(x_all), bound)
            ax1.axvspan(*span, color=band, alpha=0.12,
                        label=f"{name} undetermined: beyond here")
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("restoring force [N]")
    ax1.legend(fontsize=7, loc="upper right", markerscale=4)
    ax1.grid(True, alpha=0.3)
    ax1.set_title(wrap(_title(result, len(data)), ax1, _TITLE_SIZE), fontsize=_TITLE_SIZE)
    fig.tight_layout()
    return fig


def _arrays(record, i):
    """(name, t, x, a, f) of a record, f zeros when none was measured."""
    if isinstance(record, Signals):
        name, t, x, a, f = record.name, record.t, record.x, record.a, record.f
    else:
        name = record.get("name", f"record {i}")
        t, x, a, f = (record.get(k) for k in ("t", "x", "a", "f"))
    x = np.asarray(x, float)
    f = np.zeros_like(x) if f is None else np.asarray(f, float)
    return name, np.asarray(t, float), x, np.asarray(a, float), f


def _title(result, n_records):
    parts = []
    for name, unit in PARAMETERS.items():
        e = result.params[name]
        parts.append(f"{name} = {e.value:.4g} {unit}" if e.identifiable else f"{name}: -")
    source = f" ({n_records} records)" if n_records > 1 else ""
    return f"fit by {result.estimator}{source}: " + ", ".join(parts)
