"""Output-error refinement: simulate the fitted model and match x(t).

The equation-error fit (``identify.fit``) regresses m a on the force law.  Here the
fitted model is simulated by ``sweep.simulate`` from an initial state that is fitted
too, and all parameters are adjusted so that the simulated x(t) matches the measured
one (least squares on x).  ``sweep`` keeps the paper's gap [0, l]: the simulation runs
in x - x_gap and is shifted back.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from sweep import Params, simulate

from .data import Signals

_ORDER = ("k1", "k2", "l", "c", "ffmax", "x_gap")


def simulate_fit(result, t0: float, t_end: float, dt: float, x0: float, v0: float):
    """x(t) of the fitted model on t0 + k dt, from (x0, v0) in the data's coordinates."""
    params, x_gap = result.simulation_params()
    ds = simulate(params, x0 - x_gap, v0, t_end=t_end, dt=dt, output="full")
    return ds.x.values + x_gap


def refine(result, sig: Signals) -> None:
    """Adjust the identifiable parameters and the initial state to match x(t)."""
    names = [n for n in _ORDER if result.params[n].identifiable]
    start = [result.params[n].value for n in names]
    v0 = float(sig.v[0]) if sig.v is not None else float((sig.x[1] - sig.x[0]) / sig.dt)
    p0 = np.array(start + [float(sig.x[0]), v0])
    t_end = float(sig.t[-1] - sig.t[0])
    fixed = {n: (result.params[n].value if result.params[n].identifiable else 0.0)
             for n in _ORDER}
    lower = np.array([0.0 if n != "x_gap" else -np.inf for n in names] + [-np.inf] * 2)

    def residual(p):
        values = fixed | dict(zip(names, p[:-2]))
        try:
            model = Params(m=result.m, k1=values["k1"], k2=values["k2"],
                           l=max(values["l"], 0.0), c=values["c"], ffmax=values["ffmax"])
            ds = simulate(model, p[-2] - values["x_gap"], p[-1], t_end=t_end, dt=sig.dt)
        except ValueError:
            return np.full(len(sig.x), 1e6)
        return ds.x.values[: len(sig.x)] + values["x_gap"] - sig.x

    res = optimize.least_squares(residual, np.maximum(p0, lower), bounds=(lower, np.inf),
                                 x_scale="jac", diff_step=1e-7, max_nfev=200)
    before = residual(np.maximum(p0, lower))
    rms_before = math.sqrt(float(np.mean(before**2)))
    rms_after = math.sqrt(float(np.mean(res.fun**2)))
    result.output_error = {n: float(v) for n, v in zip(names, res.x[:-2])} | {
        "x0": float(res.x[-2]), "v0": float(res.x[-1]), "rms_x": rms_after,
        "rms_x_equation_error_fit": rms_before, "evaluations": int(res.nfev)}
    result.notes.append(f"output-error refinement: rms of x from {rms_before:.3g} m "
                        f"(equation-error fit simulated) to {rms_after:.3g} m")
