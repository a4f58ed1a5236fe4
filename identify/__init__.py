"""Identification of k1, k2, l, c, ffmax and the gap's position from x-a trajectories.

Public API: :func:`fit`, :func:`fit_records`, :func:`fit_dataset`, :func:`load`,
:class:`FitResult`.
"""

import numpy as np

from sweep import __version__
from sweep.io import TIME

from .data import load, time_variable
from .fit import fit, fit_records
from .result import Estimate, FitResult


def fit_dataset(ds, **kwargs) -> FitResult:
    """Fit a Dataset written by ``sweep simulate`` (t, x, a and v; m from its
    attribute m unless given; forced by f0 cos(omega t) when its attributes say so)."""
    time = time_variable(ds, TIME)
    for name in (time, "x", "a"):
        if name not in ds.variables:
            raise ValueError(f"the Dataset has no variable {name!r}: not a simulation")
    source = "given"
    if "m" not in kwargs:
        if "m" not in ds.attrs:
            raise ValueError("the Dataset has no attribute m: give the mass, m=...")
        kwargs["m"], source = float(ds.attrs["m"]), "the Dataset's attribute m"
    v = ds["v"].values if "v" in ds.variables and kwargs.pop("use_v", True) else None
    t = ds[time].values
    if "f" not in kwargs and float(ds.attrs.get("f0", 0.0)) > 0.0:
        kwargs["f"] = float(ds.attrs["f0"]) * np.cos(float(ds.attrs["omega"]) * t)
    result = fit(t, ds["x"].values, ds["a"].values, v, **kwargs)
    result.m_source = source
    return result


__all__ = ["Estimate", "FitResult", "__version__", "fit", "fit_dataset", "fit_records", "load"]


def __dir__() -> list[str]:
    # the public names, as ``dir(sweep)`` lists them: not the helpers imported above
    return sorted(__all__)
