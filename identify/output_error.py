"""Output-error refinement: simulate the fitted model and match x(t).

The equation-error fit (``identify.fit``) regresses m a - f on the force law.  Here the
fitted model is simulated by ``sweep.simulate`` from an initial state that is fitted
too, under the record's own force (its harmonic forcing, or its measured force as a
sampled force, linear between samples) plus the fitted constant force, and all
parameters are adjusted so that the simulated x(t) matches the measured one (least
squares on x).  ``sweep`` keeps the paper's gap [0, l]: the simulation runs in
x - x_gap and is shifted back.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from sweep import Params, simulate

from .data import Signals

_ORDER = ("k1", "k2", "c", "ffmax", "x_gap", "x_upper", "f_bias")


def _run(result, values, sig: Signals, x0, v0):
    """x(t) [m] of the model with these values, in the data's coordinates."""
    f0, omega = sig.harmonic if sig.harmonic and values["f_bias"] == 0.0 else (0.0, 0.0)
    t = sig.t - sig.t[0]
    force = None
    if sig.f is not None and f0 == 0.0:
        force = (t, sig.f + values["f_bias"])
    elif values["f_bias"] != 0.0 and sig.f is None:
        force = (t[[0, -1]], np.full(2, values["f_bias"]))
    model = Params(m=result.m, k1=values["k1"], k2=values["k2"],
                   l=max(values["x_upper"] - values["x_gap"], 0.0), c=values["c"],
                   ffmax=values["ffmax"], f0=f0, omega=omega)
    ds = simulate(model, x0 - values["x_gap"], v0, t_end=float(t[-1]), dt=sig.dt,
                  force=force)
    return ds.x.values[: len(sig.x)] + values["x_gap"]


def refine(result, sig: Signals) -> None:
    """Adjust the fitted parameters and the initial state to match x(t)."""
    if sig.harmonic is not None and sig.t[0] != 0.0:
        raise ValueError("a harmonically forced record must start at t = 0 for the "
                         "output-error refinement (its phase is omega t)")
    # a spring the record never resolved is left out (k = 0 at the edge's bound): the
    # motion the data show never enters it
    absent = {}
    if not result.params["k1"].identifiable:
        absent |= {"k1": 0.0, "x_upper": result.params["x_upper"].lower_bound}
    if not result.params["k2"].identifiable:
        absent |= {"k2": 0.0, "x_gap": result.params["x_gap"].upper_bound}
    if "x_upper" in absent and "x_gap" in absent:
        absent["x_upper"] = max(absent["x_upper"], absent["x_gap"])
    params, x_gap = result.simulation_params(f_bias=0.0, **absent)
    bias = result.params["f_bias"]
    fixed = {"k1": params.k1, "k2": params.k2, "c": params.c, "ffmax": params.ffmax,
             "x_gap": x_gap, "x_upper": x_gap + params.l,
             "f_bias": bias.value if bias.identifiable else 0.0}
    names = [n for n in _ORDER if result.params[n].identifiable and not result.params[n].fixed]
    v0 = float(sig.v[0]) if sig.v is not None else float((sig.x[1] - sig.x[0]) / sig.dt)
    p0 = np.array([fixed[n] for n in names] + [float(sig.x[0]), v0])
    lower = np.array([0.0 if n not in ("x_gap", "x_upper", "f_bias") else -np.inf
                      for n in names] + [-np.inf] * 2)

    def residual(p):
        values = fixed | dict(zip(names, p[:-2]))
        try:
            return _run(result, values, sig, p[-2], p[-1]) - sig.x
        except ValueError:
            return np.full(len(sig.x), 1e6)

    res = optimize.least_squares(residual, np.maximum(p0, lower), bounds=(lower, np.inf),
                                 x_scale="jac", diff_step=1e-7, max_nfev=200)
    before = residual(np.maximum(p0, lower))
    rms_before = math.sqrt(float(np.mean(before**2)))
    rms_after = math.sqrt(float(np.mean(res.fun**2)))
    refined = dict(zip(names, res.x[:-2]))
    if "x_gap" in refined and "x_upper" in refined:
        refined["l"] = refined["x_upper"] - refined["x_gap"]
    result.output_error = {n: float(v) for n, v in refined.items()} | {
        "x0": float(res.x[-2]), "v0": float(res.x[-1]), "rms_x": rms_after,
        "rms_x_equation_error_fit": rms_before, "evaluations": int(res.nfev)}
    result.notes.append(f"output-error refinement: rms of x from {rms_before:.3g} m "
                        f"(equation-error fit simulated) to {rms_after:.3g} m")
