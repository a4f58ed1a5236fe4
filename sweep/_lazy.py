"""Names of a package imported on first use (PEP 562), so that importing the package
loads neither numba nor xarray nor matplotlib until a name that needs them is used."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping


def lazy_exports(package: str, exports: Mapping[str, str | None],
                 eager: tuple[str, ...] = ()) -> tuple[Callable, Callable]:
    """``__getattr__`` and ``__dir__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping
        Public name -> module (relative to the package) that defines it; ``None`` when the
        name is itself a submodule.
    eager : tuple of str
        Names the package defines itself, listed by ``dir`` beside the lazy ones.
    """
    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(f".{exports[name] or name}", package)
        value = module if exports[name] is None else getattr(module, name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted([*eager, *exports])

    return __getattr__, __dir__
