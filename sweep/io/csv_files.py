"""CSV tables with a header row, read with one-line errors: measured signals for
``identify`` and force files for ``sweep simulate --force``."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np


def read_csv(path: str | Path) -> tuple[list[str], np.ndarray]:
    """(column names, values as a 2-D float array, one row at least) of a CSV file whose
    first row names its columns (a leading ``#``, as ``numpy.savetxt`` writes a header,
    is dropped); ValueError naming the problem when it is empty, has no rows or cannot
    be read as numbers."""
    path = Path(path)
    try:
        with path.open(newline="") as handle:
            first = handle.readline().strip()
            header = [h.strip() for h in first.lstrip("#").split(",")]
            with warnings.catch_warnings():  # no rows is said below, in one line
                warnings.simplefilter("ignore", UserWarning)
                table = np.loadtxt(handle, delimiter=",", ndmin=2)
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read {str(path)!r} as CSV: {err}") from None
    except ValueError as err:
        raise ValueError(f"{str(path)!r} has a value that is not a number or a short row "
                         f"({err})") from None
    if not first.lstrip("#").strip():
        raise ValueError(f"{str(path)!r} is empty: a CSV file needs a header row naming "
                         "its columns, then rows of numbers")
    if table.size == 0:
        raise ValueError(f"{str(path)!r} has a header ({', '.join(header)}) but no rows "
                         "of numbers")
    if table.shape[1] != len(header):
        raise ValueError(f"{str(path)!r} has {table.shape[1]} values per row for "
                         f"{len(header)} columns in its header")
    return header, table


def read_force(path) -> tuple[np.ndarray, np.ndarray]:
    """A sampled force from a CSV file with a header row and columns t [s] and f [N]:
    (t, f), or ValueError naming the problem (``simulation.check_force`` checks the
    values)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such force file: {str(path)!r}")
    header, table = read_csv(path)
    for name in ("t", "f"):
        if name not in header:
            raise ValueError(f"{str(path)!r} has no column {name!r} (columns: "
                             f"{', '.join(header)}): a force file has columns t [s], f [N]")
    return table[:, header.index("t")], table[:, header.index("f")]
