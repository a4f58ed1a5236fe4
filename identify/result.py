"""The result of a fit: estimates with uncertainties, diagnostics, JSON and a table."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scipy import stats

from sweep.model import UNITS

from .design import SIGNED

#: Identified quantities, in the order a fit reports them: name -> units.
PARAMETERS: dict[str, str] = {
    **{name: UNITS[name] for name in ("k1", "k2", "l", "c", "ffmax")},
    "x_gap": "m", "x_upper": "m", "f_bias": "N",
}


@dataclass
class Estimate:
    """One parameter: value, standard error and 95 % interval.

    Undetermined (the data cannot fix it): value NaN, with the reason and whatever
    bounds the data do give (``lower_bound``, ``upper_bound``; NaN where none).  Fixed
    (model selection left the term out): the value it is held at, with the reason.
    """

    value: float
    stderr: float = math.nan
    ci95: tuple[float, float] = (math.nan, math.nan)
    reason: str | None = None
    wald_stderr: float = math.nan
    lower_bound: float = math.nan
    upper_bound: float = math.nan
    fixed: str | None = None

    @classmethod
    def undetermined(cls, reason: str, lower: float = math.nan,
                     upper: float = math.nan) -> "Estimate":
        return cls(math.nan, reason=reason, lower_bound=lower, upper_bound=upper)

    @classmethod
    def fixed_at(cls, value: float, why: str) -> "Estimate":
        return cls(value, fixed=why)

    @property
    def identifiable(self) -> bool:
        return self.reason is None and math.isfinite(self.value)

    def to_dict(self) -> dict[str, Any]:
        out = {"value": _num(self.value), "stderr": _num(self.stderr),
               "ci95": [_num(self.ci95[0]), _num(self.ci95[1])]}
        if self.reason:
            out |= {"reason": self.reason, "lower_bound": _num(self.lower_bound),
                    "upper_bound": _num(self.upper_bound)}
        if self.fixed:
            out["fixed"] = self.fixed
        return out


def _num(x):
    """JSON number or null (NaN and inf are not JSON)."""
    return float(x) if x is not None and math.isfinite(x) else None


#: The two-sided 95 % quantile of the normal distribution.
Z95 = float(stats.norm.ppf(0.975))


def wald(value, sd, name):
    lo, hi = value - Z95 * sd, value + Z95 * sd
    if name not in SIGNED and name not in ("x_gap", "x_upper"):
        lo = max(lo, 0.0)  # the parameter is >= 0
    return Estimate(value, sd, (lo, hi))


@dataclass
class FitResult:
    """Estimates of k1, k2, l, c, ffmax, the gap's edges x_gap and x_upper and f_bias
    (and m when fitted), with diagnostics."""

    m: float
    velocity: str = ""
    params: dict[str, Estimate] = field(default_factory=dict)
    rms_a: float = math.nan
    r2: float = math.nan
    samples: dict[str, int] = field(default_factory=dict)
    intervals: str = ""
    model_selection: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: Which estimate ``params`` holds: "output error" or "equation error".
    estimator: str = "equation error"
    #: The equation-error estimates, when the output error replaced them.
    equation_error: dict[str, Estimate] | None = None
    #: How the output error went: rms of x, the noise of x, initial states.
    output_error: dict[str, float] | None = None
    #: Whether the fitted model, simulated, follows the records to their measured noise
    #: (None where that was not tried: noise-free records, ``output_error=False``), and
    #: why not.
    follows_data: bool | None = None
    why_not_following: str = ""
    #: Where the mass came from (the caller, a flag, a file's attribute).
    m_source: str = "given"
    #: Each record's shift into the first one's sensor frame [m] (0 in one frame).
    offsets: list[float] = field(default_factory=list)
    #: The velocity the fit used [m/s] and the mask of samples in the residual, one
    #: array of each per record.
    v_used: Any = field(default=None, repr=False)
    used: Any = field(default=None, repr=False)

    def __getitem__(self, name: str) -> Estimate:
        return self.params[name]

    def value(self, name: str) -> float:
        return self.params[name].value

    def to_dict(self) -> dict[str, Any]:
        out = {name: self.params[name].to_dict() for name in PARAMETERS if name in self.params}
        out |= {
            "m": self.m, "m_source": self.m_source, "rms_a": _num(self.rms_a),
            "r2": _num(self.r2),
            "samples": dict(self.samples), "velocity": self.velocity,
            "intervals": self.intervals,
            "model_selection": {k: {"supported": bool(v["supported"]),
                                    "delta_bic": _num(v["delta_bic"])}
                                | ({"reason": v["reason"]} if "reason" in v else {})
                                | ({"kept": True} if v.get("kept") else {})
                                for k, v in self.model_selection.items()},
            "units": dict(PARAMETERS) | {"m": "kg", "rms_a": "m/s2"},
            "notes": list(self.notes),
        }
        if "m" in self.params:
            out["m_estimate"] = self.params["m"].to_dict()
        out["estimator"] = self.estimator
        out["follows_data"] = self.follows_data
        if self.follows_data is False:
            out["why_not_following"] = self.why_not_following
        if any(self.offsets):
            out["offsets"] = [float(d) for d in self.offsets]
        if self.output_error is not None:
            out["output_error"] = {k: _num(v) for k, v in self.output_error.items()}
        if self.equation_error is not None:
            out["equation_error"] = {k: e.to_dict() for k, e in self.equation_error.items()}
        return out

    def to_json(self, path: str | Path | None = None) -> str:
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def table(self) -> str:
        """The estimates as a text table; after the output error, the equation error's
        estimates (its start) beside."""
        beside = self.equation_error
        mass = self.params.get("m")
        interval = (f", stderr {mass.stderr:.3g}, 95 % interval [{mass.ci95[0]:.6g}, "
                    f"{mass.ci95[1]:.6g}]" if mass is not None else "")
        rule = "-" * (66 + 16 * (beside is not None))
        lines = ([f"NOT FITTED: {self.why_not_following}; the estimates below are the "
                  "equation error's, and their intervals do not hold"]
                 if self.follows_data is False else [])
        lines += [f"mass m = {self.m:.6g} kg ({self.m_source}{interval})",
                 f"{'parameter':<10}{self.estimator:>16}{'stderr':>12}   "
                 f"{'95 % interval':<28}" + (f"{'equation error':>16}" if beside else ""),
                  rule]
        for name, unit in PARAMETERS.items():
            est = self.params.get(name)
            if est is None:
                continue
            if not est.identifiable:
                row = f"{'undetermined':>16}   {_bounds(est, unit)}"
            elif est.fixed:
                row = f"{est.value:>16.6g}{'-':>12}   (not supported: held at {est.value:g})"
            else:
                lo, hi = est.ci95
                row = (f"{est.value:>16.6g}{est.stderr:>12.3g}   "
                       f"{f'[{lo:.6g}, {hi:.6g}] {unit}':<28}")
                if beside and name in beside and beside[name].identifiable:
                    row += f"{beside[name].value:>16.6g}"
            lines.append(f"{name:<10}{row}".rstrip())
        lines.append(rule)
        if self.output_error is not None:
            oe = self.output_error
            lines.append(f"output error: rms of x {oe['rms_x']:.4g} m against its noise "
                         f"{oe['noise_x']:.4g} m (the equation-error fit simulated: "
                         f"{oe['rms_x_equation_error_fit']:.4g} m)")
        lines.append(f"rms of a residual {self.rms_a:.4g} m/s2 (equation error), variance "
                     f"explained {self.r2:.6f}, samples used {self.samples.get('used', 0)} "
                     f"of {self.samples.get('total', 0)}")
        lines.append(f"intervals: {self.intervals}")
        lines.append(f"velocity: {self.velocity}")
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)

    def simulation_params(self, **given):
        """(sweep.Params, x_gap): the fitted model for ``sweep.simulate``, which keeps the
        paper's gap [0, l]; simulate from x0 - x_gap and add x_gap to x.

        Parameters the fit left undetermined (k1, k2, x_gap, x_upper) must be given
        here by name (``simulation_params(k1=4.0, x_upper=1.2)``); otherwise this
        refuses, naming them.  A fitted constant force has no place in ``sweep.Params``
        and is refused too unless ``f_bias=0`` is given.
        """
        from sweep import Params

        unknown = set(given) - {"k1", "k2", "c", "ffmax", "x_gap", "x_upper", "f_bias"}
        if unknown:
            raise ValueError(f"simulation_params takes k1, k2, c, ffmax, x_gap, x_upper "
                             f"and f_bias, not {sorted(unknown)}")
        values = {}
        for name in ("k1", "k2", "c", "ffmax", "x_gap", "x_upper", "f_bias"):
            e = self.params.get(name)
            if name in given:
                values[name] = float(given[name])
            elif e is not None and e.identifiable:
                values[name] = e.value
            elif name in ("c", "ffmax", "f_bias") and (e is None or e.fixed):
                values[name] = 0.0
        missing = [n for n in ("k1", "k2", "x_gap", "x_upper") if n not in values]
        if missing:
            raise ValueError(f"the fit does not determine {', '.join(missing)}: give "
                             + ", ".join(f"{n}=..." for n in missing) +
                             " to simulation_params to simulate it")
        if values.get("f_bias", 0.0) != 0.0:
            raise ValueError(f"the fit has a constant force f_bias = {values['f_bias']:.4g}"
                             " N, which sweep.Params cannot hold; give f_bias=0 to drop it")
        if values["x_upper"] < values["x_gap"]:
            raise ValueError(f"x_upper = {values['x_upper']:g} m lies below x_gap = "
                             f"{values['x_gap']:g} m")
        return Params(m=self.m, k1=values["k1"], k2=values["k2"],
                      l=values["x_upper"] - values["x_gap"], c=values.get("c", 0.0),
                      ffmax=values.get("ffmax", 0.0)), values["x_gap"]


def _bounds(est: Estimate, unit: str) -> str:
    """The bounds of an undetermined estimate, as text."""
    parts = []
    if math.isfinite(est.lower_bound):
        parts.append(f">= {est.lower_bound:.6g}")
    if math.isfinite(est.upper_bound):
        parts.append(f"<= {est.upper_bound:.6g}")
    return f"({' and '.join(parts)} {unit})" if parts else f"({unit})"
