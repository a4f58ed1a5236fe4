"""Everything that reads from or writes to the outside world: netCDF files with our
metadata (``netcdf``), sweep definitions in TOML (``config``), CSV tables of measured
signals and forces (``csv_files``), and the terminal (``terminal``: the parsers of both
commands and output to a pipe).

``read_netcdf``, ``open_file``, ``write_netcdf`` and ``TIME`` (the name of the time
coordinate of every history) are importable from here; the functions are imported on
first use, so that the command line's parsers load no xarray.
"""

from .._lazy import lazy_exports
from .._names import TIME

#: Public names and the modules that define them.
_EXPORTS = {"read_netcdf": "netcdf", "open_file": "netcdf", "write_netcdf": "netcdf"}

__all__ = ["TIME", *_EXPORTS]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, eager=("TIME",))
