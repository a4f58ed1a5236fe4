"""Measured or simulated signals in: CSV or netCDF, checked.

A record is time t, displacement x, acceleration a and, optionally, velocity v and the
force f(t) acting on the mass (a shaker, a hammer, a drive).  A netCDF file written by
``sweep simulate`` with forcing carries it as the attributes f0 and omega: its force is
then f0 cos(omega t), from the file's own time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sweep.io.csv_files import read_csv

#: File endings read as netCDF (anything else as CSV).
NETCDF_SUFFIXES = (".nc", ".nc4", ".netcdf", ".cdf")
#: Relative spread of the time steps within which time is taken as it is.
EXACT_TOLERANCE = 1e-9
#: Distance from the uniform grid, as a fraction of its step, up to which times count
#: as rounded uniform ones (beyond it: a gap or jitter, refused).
UNIFORM_TOLERANCE = 0.01


@dataclass(frozen=True)
class Signals:
    """Checked signals: time t [s], displacement x [m], acceleration a [m/s^2] and,
    optionally, velocity v [m/s] and external force f [N]; all 1-D float arrays of one
    length.  ``m`` is the mass a file states [kg] (None when it states none) and
    ``notes`` say what was read and assumed."""

    t: np.ndarray
    x: np.ndarray
    a: np.ndarray
    v: np.ndarray | None = None
    f: np.ndarray | None = None
    m: float | None = None
    #: (f0 [N], omega [rad/s]) when f is a file's harmonic forcing f0 cos(omega t).
    harmonic: tuple[float, float] | None = None
    name: str = "the record"
    notes: tuple[str, ...] = ()

    @property
    def dt(self) -> float:
        """The (uniform) sampling step [s]."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))


def check_signals(t, x, a, v=None, f=None, *, min_samples: int = 8, **info) -> Signals:
    """Validate arrays; ValueError names the problem (one line).  ``info``: the other
    fields of ``Signals`` (m, name, notes)."""
    arrays = ({"t": t, "x": x, "a": a} | ({} if v is None else {"v": v})
              | ({} if f is None else {"f": f}))
    checked = {}
    for name, values in arrays.items():
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} is not numeric") from None
        if arr.ndim != 1:
            raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"{name} has {int(bad.sum())} NaN or inf values (first at "
                             f"sample {i})")
        checked[name] = arr
    lengths = {name: len(arr) for name, arr in checked.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError("mismatched lengths: " + ", ".join(f"{k} {n}" for k, n in
                                                            lengths.items()))
    n = lengths["t"]
    if n < min_samples:
        raise ValueError(f"{n} samples are fewer than the {min_samples} the fit needs "
                         "(more than its unknowns)")
    steps = np.diff(checked["t"])
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        kind = "duplicated" if steps[i] == 0 else "decreasing"
        raise ValueError(f"time must be strictly increasing: {kind} at sample {i + 1} "
                         f"(t = {checked['t'][i + 1]:g} s)")
    t, note = uniform_time(checked["t"])
    if note:
        info["notes"] = tuple(info.get("notes", ())) + (note,)
    return Signals(t, checked["x"], checked["a"], checked.get("v"), checked.get("f"),
                   **info)


def uniform_time(t: np.ndarray) -> tuple[np.ndarray, str]:
    """Strictly increasing times as a uniform grid, with a note when they were only
    nearly uniform; ValueError for a gap or jitter beyond ``UNIFORM_TOLERANCE`` of the
    step.

    Loggers round their timestamps (float32 seconds, microseconds, datetime64 taken
    back to seconds): such times lie within a small fraction of a step of the straight
    line through them, which is then the record's time."""
    steps = np.diff(t)
    if (steps.max() - steps.min()) <= EXACT_TOLERANCE * steps.mean():
        return t, ""
    k = np.arange(t.size, dtype=float)
    dt, t0 = np.polyfit(k, t, 1)
    line = t0 + dt * k
    off = np.abs(t - line)
    worst = int(np.argmax(off))
    if off[worst] <= UNIFORM_TOLERANCE * dt:
        return line, (f"time is uniform to within {off[worst] / dt:.2g} of its step "
                      f"(rounded timestamps): the fitted step {dt:.10g} s from "
                      f"t = {t0:.10g} s is used")
    typical = float(np.median(steps))
    big = int(np.argmax(steps))
    if steps[big] > (1.0 + 2.0 * UNIFORM_TOLERANCE) * typical and (
            steps[big] - typical > 0.5 * typical):
        raise ValueError(f"time has a gap of {steps[big]:.6g} s ({steps[big] / typical:.3g} "
                         f"steps of {typical:.6g} s) after sample {big} (t = {t[big]:.6g} "
                         "s): fit the stretches either side as separate records, or "
                         "resample onto a uniform grid first")
    raise ValueError(f"time is not uniformly sampled: sample {worst} (t = {t[worst]:.6g} s)"
                     f" lies {off[worst] / dt:.3g} steps off the uniform grid of step "
                     f"{dt:.6g} s (at most {UNIFORM_TOLERANCE:g} of a step is taken as "
                     "rounding); resample onto a uniform grid first")


def load(path: str | Path, *, time: str = "t", x: str = "x", a: str = "a",
         v: str | None = "v", f: str | None = None) -> Signals:
    """Read signals from a CSV file (header row) or a netCDF file.

    In a netCDF file the time is the variable or coordinate ``t`` (as ``sweep
    simulate`` writes it; ``time`` where the file has no ``t``) unless ``time`` names
    another, in seconds from the first sample when it is counted against an epoch
    ("seconds since ..."); ``v`` is used when present.
    The force is the column or variable ``f`` when present (``f`` names another, which
    must then exist); a netCDF file without one whose attributes say it was forced
    (f0 > 0, as ``sweep simulate`` writes) gets f0 cos(omega t).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {str(path)!r}")
    if path.suffix.lower() in NETCDF_SUFFIXES:
        return _load_netcdf(path, time, x, a, v, f)
    return _load_csv(path, time, x, a, v, f)


def _load_csv(path, time, x, a, v, f_col):
    header, table, read_notes = read_csv(path)
    wanted = {"time": time, "x": x, "a": a} | ({} if f_col is None else {"f": f_col})
    missing = [col for col in wanted.values() if col not in header]
    if missing:
        raise ValueError(f"{str(path)!r} has no column {missing[0]!r} (columns: "
                         f"{', '.join(header)})")
    optional = [(key, col) for key, col in (("v", v), ("f", f_col or "f")) if col in header]
    columns = {key: table[:, header.index(col)] for key, col in
               list(wanted.items()) + optional}
    used_f = dict(optional).get("f")
    notes = (*read_notes, *((f"{path.name}: force from its column {used_f!r}",) if used_f
                            else ()))
    return check_signals(columns["time"], columns["x"], columns["a"], columns.get("v"),
                         columns.get("f"), name=path.name, notes=notes)


def _load_netcdf(path, time, x, a, v, f):
    import xarray as xr

    try:
        ds = xr.open_dataset(path, decode_times=False)
    except Exception as err:  # netCDF4 raises its own errors
        raise ValueError(f"{str(path)!r} is not a readable netCDF file ({err})") from None
    with ds:
        kind = ds.attrs.get("kind")
        if kind in ("sweep", "response"):
            raise ValueError(f"{str(path)!r} is a {kind} file (summaries per case, no time "
                             "history): identify needs time, x and a, as `sweep simulate` "
                             "writes them")
        time_name = time_variable(ds, time)
        for name in (time_name, x, a) + (() if f is None else (f,)):
            if name not in ds.variables:
                raise ValueError(f"{str(path)!r} has no variable {name!r} (has: "
                                 f"{', '.join(map(str, ds.variables))})")
        has_v = v is not None and v in ds.variables
        t = _seconds(ds[time_name])
        force, notes, harmonic = None, (), None
        f_name = "f" if f is None else f
        f0 = float(ds.attrs.get("f0", 0.0))
        if f_name in ds.variables:
            force = ds[f_name].values
            notes = (f"{path.name}: force from its variable {f_name!r}",)
            if f0 > 0.0:
                stated = f0 * np.cos(float(ds.attrs.get("omega", 0.0)) * t)
                off = float(np.max(np.abs(np.asarray(force, float) - stated)))
                if not off <= 1e-9 * f0:
                    raise ValueError(f"{str(path)!r} states harmonic forcing (attributes f0 ="
                                     f" {f0:g} N, omega = {ds.attrs.get('omega')}) but its "
                                     f"force {f_name!r} differs from f0 cos(omega t) by up to"
                                     f" {off:.3g} N: which force acted is unclear")
        elif f0 > 0.0:
            omega = float(ds.attrs.get("omega", 0.0))
            force, harmonic = f0 * np.cos(omega * t), (f0, omega)
            notes = (f"{path.name} was forced (its attributes f0 = {f0:g} N, omega = "
                     f"{omega:g} rad/s): fitted with its force f0 cos(omega t)",)
        m = float(ds.attrs["m"]) if "m" in ds.attrs else None
        return check_signals(t, ds[x].values, ds[a].values,
                             ds[v].values if has_v else None, force, m=m,
                             harmonic=harmonic, name=path.name, notes=notes)


def time_variable(ds, time: str = "t") -> str:
    """The name of a Dataset's time variable: ``time`` as asked, except that the default
    ``t`` falls back on ``time``, as older files of ``sweep`` name it."""
    return "time" if time == "t" and "t" not in ds.variables else time


#: Seconds in each unit a CF time coordinate may count in ("<unit> since <epoch>").
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3,
               "milliseconds": 1e-3, "min": 60.0, "minute": 60.0, "minutes": 60.0,
               "h": 3600.0, "hour": 3600.0, "hours": 3600.0, "day": 86400.0,
               "days": 86400.0}


def _seconds(time) -> np.ndarray:
    """A time variable read without decoding, in seconds: plain seconds (or another unit
    of ``_TIME_UNITS``) as they are, a CF time counted against an epoch ("<unit> since
    <epoch>", as loggers and older files of ``sweep`` write it) in seconds from its
    first sample."""
    units = str(time.attrs.get("units", "s")).strip()
    since = " since " in units
    head = units.split(" since ")[0].strip().lower() if since else units
    scale = _TIME_UNITS.get(head, 1.0)
    seconds = np.asarray(time.values, dtype=float)
    if since and seconds.size:
        seconds = seconds - seconds[0]
    return seconds * scale
