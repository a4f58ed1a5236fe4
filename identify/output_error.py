"""Output-error refinement: simulate the fitted model and match x(t).

The equation-error fit (``identify.fit``) regresses m a - f on the force law.  Here the
fitted model is simulated by ``sweep.simulate`` (with the record's harmonic forcing,
when it has one) from an initial state that is fitted too, and all parameters are
adjusted so that the simulated x(t) matches the measured one (least squares on x).
``sweep`` keeps the paper's gap [0, l]: the simulation runs in x - x_gap and is shifted
back.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from sweep import Params, simulate

from .data import Signals

_ORDER = ("k1", "k2", "c", "ffmax", "x_gap", "x_upper")


def _model(result, values, sig: Signals) -> Params:
    f0, omega = sig.harmonic or (0.0, 0.0)
    return Params(m=result.m, k1=values["k1"], k2=values["k2"],
                  l=max(values["x_upper"] - values["x_gap"], 0.0), c=values["c"],
                  ffmax=values["ffmax"], f0=f0, omega=omega)


def refine(result, sig: Signals) -> None:
    """Adjust the fitted parameters and the initial state to match x(t)."""
    if sig.f is not None and sig.harmonic is None:
        raise ValueError("the output-error refinement simulates the model, and sweep "
                         "simulates harmonic forcing f0 cos(omega t) only: a record with a "
                         "measured force is fitted by equation error alone")
    if sig.harmonic is not None and sig.t[0] != 0.0:
        raise ValueError("a harmonically forced record must start at t = 0 for the "
                         "output-error refinement (its phase is omega t)")
    params, x_gap = result.simulation_params()
    fixed = {"k1": params.k1, "k2": params.k2, "c": params.c, "ffmax": params.ffmax,
             "x_gap": x_gap, "x_upper": x_gap + params.l}
    names = [n for n in _ORDER if result.params[n].identifiable and not result.params[n].fixed]
    v0 = float(sig.v[0]) if sig.v is not None else float((sig.x[1] - sig.x[0]) / sig.dt)
    p0 = np.array([fixed[n] for n in names] + [float(sig.x[0]), v0])
    t_end = float(sig.t[-1] - sig.t[0])
    lower = np.array([0.0 if n not in ("x_gap", "x_upper") else -np.inf for n in names]
                     + [-np.inf] * 2)

    def residual(p):
        values = fixed | dict(zip(names, p[:-2]))
        try:
            ds = simulate(_model(result, values, sig), p[-2] - values["x_gap"], p[-1],
                          t_end=t_end, dt=sig.dt)
        except ValueError:
            return np.full(len(sig.x), 1e6)
        return ds.x.values[: len(sig.x)] + values["x_gap"] - sig.x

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
