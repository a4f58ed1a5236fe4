"""netCDF output: atomic writes and the metadata every file of ours carries (GUIDE 4)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import xarray as xr

from ._version import __version__

#: Package (distribution) name recorded in the ``source`` attribute.
DISTRIBUTION = "gapvib"
#: File kinds (global attribute ``kind``) this package writes.
FILE_KINDS = ("simulation", "sweep", "response", "fit")


def global_attrs(kind: str) -> dict[str, str]:
    """The global attributes that say what a file is and what wrote it."""
    if kind not in FILE_KINDS:
        raise ValueError(f"kind must be one of {FILE_KINDS}, got {kind!r}")
    return {
        "kind": kind,
        "source": f"{DISTRIBUTION} {__version__}",
        "Conventions": "CF-1.8",
    }


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` (netCDF4) through a temporary file and a rename.

    An interrupted or failed write never leaves a truncated file under ``path``: the
    data go to a temporary file in the same folder, which replaces ``path`` only when
    complete, and is removed on any error (KeyboardInterrupt included).
    """
    path = Path(path)
    folder = path.resolve().parent
    if not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return path


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def read_netcdf(path: str | os.PathLike) -> xr.Dataset:
    """Open a file written by this package, refusing one that is not ours."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {str(path)!r}")
    try:
        ds = xr.open_dataset(path, engine="netcdf4")
    except Exception as err:  # netCDF4 raises OSError or its own errors
        raise ValueError(f"{str(path)!r} is not a readable netCDF file ({err})") from None
    source = str(ds.attrs.get("source", ""))
    if ds.attrs.get("kind") not in FILE_KINDS or not source.startswith(DISTRIBUTION):
        ds.close()
        raise ValueError(
            f"{str(path)!r} was not written by {DISTRIBUTION} (its global attributes "
            f"'kind' and 'source' are missing or not ours)"
        )
    return ds
