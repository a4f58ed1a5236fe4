"""The result of a fit: estimates with uncertainties, diagnostics, JSON and a table."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sweep._names import IDENTIFIED as PARAMETERS


@dataclass
class Estimate:
    """One parameter: value, standard error and 95 % interval (NaN with a reason when the
    data cannot determine it)."""

    value: float
    stderr: float = math.nan
    ci95: tuple[float, float] = (math.nan, math.nan)
    reason: str | None = None
    wald_stderr: float = math.nan

    @classmethod
    def unidentifiable(cls, reason: str) -> "Estimate":
        return cls(math.nan, reason=reason)

    @property
    def identifiable(self) -> bool:
        return self.reason is None and math.isfinite(self.value)

    def to_dict(self) -> dict[str, Any]:
        out = {"value": _num(self.value), "stderr": _num(self.stderr),
               "ci95": [_num(self.ci95[0]), _num(self.ci95[1])]}
        if self.reason:
            out["reason"] = self.reason
        return out


def _num(x):
    """JSON number or null (NaN and inf are not JSON)."""
    return float(x) if x is not None and math.isfinite(x) else None


@dataclass
class FitResult:
    """Estimates of k1, k2, l, c, ffmax and x_gap with diagnostics."""

    m: float
    velocity: str = ""
    params: dict[str, Estimate] = field(default_factory=dict)
    rms_a: float = math.nan
    r2: float = math.nan
    samples: dict[str, int] = field(default_factory=dict)
    intervals: str = ""
    model_selection: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    output_error: dict[str, float] | None = None
    #: Where the mass came from (the caller, a flag, a file's attribute).
    m_source: str = "given"
    #: The velocity the fit used [m/s] and the mask of samples in the residual.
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
            "model_selection": {k: {"supported": v["supported"],
                                    "delta_bic": _num(v["delta_bic"])}
                                for k, v in self.model_selection.items()},
            "units": dict(PARAMETERS) | {"m": "kg", "rms_a": "m/s2"},
            "notes": list(self.notes),
        }
        if self.output_error is not None:
            out["output_error"] = {k: _num(v) for k, v in self.output_error.items()}
        return out

    def to_json(self, path: str | Path | None = None) -> str:
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def table(self) -> str:
        """The estimates as a text table.  After an output-error refinement its values
        are the result, with the equation-error estimates and their intervals beside."""
        refined = self.output_error is not None
        head = (f"{'parameter':<10}{'output error':>14}{'equation error':>16}"
                if refined else f"{'parameter':<10}{'estimate':>14}")
        lines = [f"mass m = {self.m:g} kg ({self.m_source})",
                 f"{head}{'stderr':>12}   95 % interval", "-" * (62 + 16 * refined)]
        for name, unit in PARAMETERS.items():
            est = self.params.get(name)
            if est is None:
                continue
            first = f"{name:<10}"
            if refined:
                value = self.output_error.get(name)
                first += f"{value:>14.6g}" if value is not None else f"{'-':>14}"
            if not est.identifiable:
                lines.append(f"{first}{'undetermined':>{16 if refined else 14}}   ({unit})")
                continue
            lo, hi = est.ci95
            lines.append(f"{first}{est.value:>{16 if refined else 14}.6g}{est.stderr:>12.3g}"
                         f"   [{lo:.6g}, {hi:.6g}] {unit}")
        lines.append("-" * (62 + 16 * refined))
        if refined:
            lines.append(f"output error: rms of x {self.output_error['rms_x']:.4g} m "
                         f"(equation-error fit simulated: "
                         f"{self.output_error['rms_x_equation_error_fit']:.4g} m); "
                         "stderr and intervals are those of the equation-error fit")
        lines.append(f"rms of a residual {self.rms_a:.4g} m/s2, variance explained "
                     f"{self.r2:.6f}, samples used {self.samples.get('used', 0)} of "
                     f"{self.samples.get('total', 0)}")
        lines.append(f"intervals: {self.intervals}")
        lines.append(f"velocity: {self.velocity}")
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)

    def simulation_params(self):
        """(sweep.Params, x_gap): the fitted model for ``sweep.simulate``, which keeps the
        paper's gap [0, l]; simulate from x0 - x_gap and add x_gap to x."""
        from sweep import Params

        def val(name, default=0.0):
            e = self.params.get(name)
            return e.value if e is not None and e.identifiable else default

        x_gap = val("x_gap", 0.0)
        return Params(m=self.m, k1=val("k1"), k2=val("k2"), l=max(val("l"), 0.0),
                      c=val("c"), ffmax=val("ffmax")), x_gap
