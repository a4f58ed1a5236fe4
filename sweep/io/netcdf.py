"""netCDF output: atomic writes and the metadata every file of ours carries
(``docs/design.md``, "Files")."""

from __future__ import annotations

import datetime
import os
import shlex
import sys
import tempfile
from pathlib import Path

import xarray as xr

from .._names import DISTRIBUTION, FILE_KINDS, TIME, TIME_ATTRS
from .._version import __version__
#: The ``title`` of each file kind.
TITLES = {
    "simulation": "one run of an oscillator with clearance, viscous damping and dry "
                  "friction",
    "sweep": "cycle metrics of a parameter sweep of an oscillator with clearance, viscous "
             "damping and dry friction",
    "response": "forced steady states of an oscillator with clearance, viscous damping and "
                "dry friction, by continuation up and down",
    "branch": "a branch of forced periodic orbits of an oscillator with clearance, viscous "
              "damping and dry friction, by pseudo-arclength continuation, with their "
              "stability",
    "curve": "curves of special points (folds, period doublings, grazings, ends of "
             "families) of forced periodic orbits of an oscillator with clearance, viscous "
             "damping and dry friction, in two parameters",
    "lyapunov": "Lyapunov exponents of a forced run of an oscillator with clearance, "
                "viscous damping and dry friction, from the exact tangent map",
    "basins": "basins of attraction of the forced motion of an oscillator with clearance, "
              "viscous damping and dry friction: the attractor each start settles on",
    "attractors": "coexisting attractors and the largest Lyapunov exponent of the forced "
                  "motion of an oscillator with clearance, viscous damping and dry "
                  "friction, over two parameters",
}
assert tuple(TITLES) == FILE_KINDS


def global_attrs(kind: str) -> dict[str, str]:
    """The global attributes that say what a file is and what wrote it."""
    if kind not in FILE_KINDS:
        raise ValueError(f"kind must be one of {FILE_KINDS}, got {kind!r}")
    return {
        "title": f"{DISTRIBUTION}: {TITLES[kind]}",
        "kind": kind,
        "source": f"{DISTRIBUTION} {__version__}",
        "Conventions": "CF-1.8",
    }


def command_line() -> str:
    """The command that is running, as a shell would read it (for ``history``)."""
    argv = [os.path.basename(sys.argv[0]) or "python", *sys.argv[1:]]
    return " ".join(shlex.quote(a) for a in argv)


def history_attr(history: str | None = None) -> str:
    """The ``history`` attribute: the UTC time and the command (by default the running
    command line)."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"{stamp}: {history or command_line()}"


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike, *,
                 history: str | None = None) -> Path:
    """Write ``ds`` to ``path`` (netCDF4) through a temporary file and a rename.

    The global attribute ``history`` records when and by what command the file was
    written (``history``, by default the running command line).  Coordinates are
    written without ``_FillValue`` (CF: a coordinate has no missing values).  Strings
    are written as character arrays, as a streamed sweep writes its status, so that
    every string variable of every file reads back with one dtype.  An
    interrupted or failed write never leaves a truncated file under ``path``: the data
    go to a temporary file in the same folder, which replaces ``path`` only when
    complete, and is removed on any error (KeyboardInterrupt included).
    """
    path = Path(path)
    ds = ds.copy(deep=False)
    ds.attrs["history"] = history_attr(history)
    encoding = netcdf_encoding(ds)
    tmp = temporary_path(path)
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
        publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    return path


def netcdf_encoding(ds: xr.Dataset) -> dict:
    """How ``write_netcdf`` encodes ``ds``: float coordinates without ``_FillValue``,
    strings as character arrays."""
    encoding = {name: {"_FillValue": None} for name in ds.coords
                if ds[name].dtype.kind == "f"}
    return encoding | {name: {"dtype": "S1"} for name in ds.variables
                       if ds[name].dtype.kind in "OUS"}


def temporary_path(path: Path) -> str:
    """A new temporary file beside ``path`` (in its folder, which must exist), where a
    file is written before ``publish`` gives it its name; each call has its own, so a
    stale one left by a killed run is never touched."""
    folder = Path(path).resolve().parent
    if not folder.is_dir():
        raise ValueError(f"output folder {str(folder)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{Path(path).name}.", suffix=".part", dir=folder)
    os.close(fd)
    return tmp


def discard(nc, tmp: str) -> None:
    """Close the netCDF4 Dataset ``nc`` (when open) and remove its temporary file
    ``tmp``: what an interrupted or failed write leaves is nothing."""
    try:
        if nc is not None and nc.isopen():
            nc.close()
    except (AttributeError, RuntimeError):
        pass
    if os.path.exists(tmp):
        os.remove(tmp)


def publish(tmp: str, path: Path) -> None:
    """Give the complete temporary file ``tmp`` the usual mode (mkstemp makes 0600) and
    its name ``path``, in one rename."""
    current = os.umask(0)
    os.umask(current)
    os.chmod(tmp, 0o666 & ~current)
    os.replace(tmp, path)


def open_file(path: str | os.PathLike) -> xr.Dataset:
    """``xarray.open_dataset`` of one of this package's files (plain
    ``xarray.open_dataset`` reads them as well).  A history whose time axis is named
    ``time`` and counted in seconds since 1970-01-01, as older files of this package
    have it, comes back on ``t`` in plain seconds, as a new file's."""
    ds = xr.open_dataset(path, engine="netcdf4", decode_times=False)
    old = ds.variables.get("time")
    if (old is not None and TIME not in ds.variables and ds.attrs.get("kind") in FILE_KINDS
            and "since 1970-01-01" in str(old.attrs.get("units", ""))):
        ds = ds.rename({"time": TIME})
        ds[TIME].attrs = dict(TIME_ATTRS)
    return ds


def read_netcdf(path: str | os.PathLike) -> xr.Dataset:
    """Open a file written by this package, refusing one that is not ours."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {str(path)!r}")
    try:
        ds = open_file(path)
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

