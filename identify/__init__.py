"""Identification of k1, k2, l, c, ffmax and the gap's position from x-a trajectories.

Public API: :func:`fit`, :func:`fit_records`, :func:`fit_dataset`, :func:`load`,
:class:`FitResult`.  Each name is imported on first use (PEP 562), so that the
``identify`` command sets its signal handlers before numpy, numba and scipy load.
"""

import importlib

from sweep import __version__

#: Public names and the modules that define them.
_EXPORTS = {"Estimate": "result", "FitResult": "result", "fit": "api", "fit_dataset": "api",
            "fit_records": "api", "load": "data"}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    # the public names, as ``dir(sweep)`` lists them
    return sorted(__all__)
