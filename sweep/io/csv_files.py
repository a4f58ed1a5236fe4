"""CSV tables with a header row, read with one-line errors: measured signals for
``identify`` and force files for ``sweep simulate --force``."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np


#: Separators a CSV file may use, in the order they are tried on the header row.
SEPARATORS = (",", ";", "\t")


class Table(NamedTuple):
    """A CSV file read: its column names, its values (2-D, floats) and notes on how it
    was read (a separator other than the comma, timestamps taken as seconds)."""

    header: list[str]
    values: np.ndarray
    notes: list[str]


def read_csv(path: str | Path) -> Table:
    """A CSV file whose first row names its columns (a leading ``#``, as
    ``numpy.savetxt`` writes a header, is dropped), read with one-line errors.

    The separator is the comma, or a semicolon or tab where the header row has no comma
    (a semicolon file may write decimal commas).  A column of ISO 8601 timestamps
    (``2026-12-22T14:05:00.125``) is read as seconds from its first row, with a note.
    ValueError names the problem when the file is empty, has no rows or holds a value
    that is not a number."""
    path = Path(path)
    try:
        with path.open(newline="") as handle:
            lines = handle.read().splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"cannot read {str(path)!r} as CSV: {err}") from None
    first = lines[0].strip().lstrip("#") if lines else ""
    if not first.strip():
        raise ValueError(f"{str(path)!r} is empty: a CSV file needs a header row naming "
                         "its columns, then rows of numbers")
    separator = next((s for s in SEPARATORS if s in first), ",")
    header = [h.strip() for h in first.split(separator)]
    if len(header) == 1:
        raise ValueError(f"{str(path)!r} names one column in its header ({header[0]!r}): "
                         "separate the columns by commas, semicolons or tabs")
    rows = [line for line in lines[1:] if line.strip()]
    notes = [] if separator == "," else [
        f"{path.name}: values separated by {'tabs' if separator == chr(9) else 'semicolons'}"]
    converters = _converters(path, header, rows[0].split(separator) if rows else [],
                             separator, notes)
    try:
        with warnings.catch_warnings():  # no rows is said below, in one line
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(rows, delimiter=separator, ndmin=2, converters=converters)
    except ValueError as err:
        raise ValueError(f"{str(path)!r} has a value that is not a number or a short row "
                         f"({err}; separator {separator!r})") from None
    if table.size == 0:
        raise ValueError(f"{str(path)!r} has a header ({', '.join(header)}) but no rows "
                         "of numbers")
    if table.shape[1] != len(header):
        raise ValueError(f"{str(path)!r} has {table.shape[1]} values per row for "
                         f"{len(header)} columns in its header (separator "
                         f"{separator!r})")
    return Table(header, table, notes)


def _converters(path: Path, header: list[str], first_row: list[str], separator: str,
                notes: list[str]) -> dict:
    """How loadtxt reads the columns that are not plain numbers: a timestamp on the
    first row as seconds from it, and in a file separated by semicolons or tabs every
    number with a decimal comma or point."""
    plain = None if separator == "," else (lambda text: float(text.replace(",", ".")))
    converters = {}
    for i, value in enumerate(first_row[:len(header)]):
        value = value.strip()
        if _is_number(value if plain is None else value.replace(",", ".")):
            if plain is not None:
                converters[i] = plain
            continue
        try:
            start = np.datetime64(value, "ns")
        except ValueError:
            continue  # a bad value: loadtxt says where
        converters[i] = (lambda text, start=start:
                         float((np.datetime64(text.strip(), "ns") - start)
                               / np.timedelta64(1, "ns")) * 1e-9)
        notes.append(f"{path.name}: column {header[i]!r} holds timestamps, taken as "
                     f"seconds from the first, {value}")
    return converters


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def read_force(path) -> tuple[np.ndarray, np.ndarray]:
    """A sampled force from a CSV file with a header row and columns t [s] and f [N]:
    (t, f), or ValueError naming the problem (``simulation.check_force`` checks the
    values)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such force file: {str(path)!r}")
    header, table, _ = read_csv(path)
    for name in ("t", "f"):
        if name not in header:
            raise ValueError(f"{str(path)!r} has no column {name!r} (columns: "
                             f"{', '.join(header)}): a force file has columns t [s], f [N]")
    return table[:, header.index("t")], table[:, header.index("f")]
