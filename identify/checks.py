"""Records checked before a fit, apart from any model: the units of t, x and a (the
measured a against the second derivative of x) and, for several records, their sensor
frames (the gap's edges each record shows alone) (``docs/identification.md``, "Records
checked before fitting").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.signal import oaconvolve

from .data import Signals
from .derivative import noise_level
from .options import UNIT_FLAGS, UNITS, unit_factor

#: A scale of a against d2x/dt2 farther than this factor from 1 is a units mistake.
UNIT_MISMATCH = 1.2
#: A scale within UNIT_MISMATCH but off 1 by more than this and by more than
#: CALIBRATION_Z standard errors is reported as the sensors' calibration.
CALIBRATION = 0.005
CALIBRATION_Z = 3.0
#: A scale known to better than this relative standard error can be judged at all.
DECIDABLE = 0.05
#: The smoothing's noise on d2x/dt2 sought, relative to rms(a).
SMOOTH_NOISE = 0.01
#: Blocks of the delete-one jackknife for the scale's standard error.
BLOCKS = 16


@dataclass(frozen=True)
class Scale:
    """a against d2x/dt2 on one record: a = scale * d2x/dt2, with its standard error."""

    scale: float
    stderr: float

    @property
    def decidable(self) -> bool:
        return math.isfinite(self.scale) and self.stderr <= DECIDABLE * abs(self.scale)


def in_units(sig: Signals, time_unit: str = "s", x_unit: str = "m",
             a_unit: str = "m/s2") -> Signals:
    """The record in SI units (t [s], x [m], v [m/s], a [m/s^2]) from the units its
    columns are in (``identify.options.UNITS``; v in units of x per unit of time)."""
    ft, fx, fa = (unit_factor("time", time_unit), unit_factor("x", x_unit),
                  unit_factor("a", a_unit))
    if ft == fx == fa == 1.0:
        return sig
    harmonic = None if sig.harmonic is None else (sig.harmonic[0], sig.harmonic[1] / ft)
    note = (f"{sig.name}: read with time in {time_unit}, x in {x_unit}, a in {a_unit} "
            "and converted to s, m, m/s^2")
    return replace(sig, t=sig.t * ft, x=sig.x * fx, a=sig.a * fa,
                   v=None if sig.v is None else sig.v * (fx / ft), harmonic=harmonic,
                   notes=sig.notes + (note,))


def _kernel(width: float) -> np.ndarray:
    """A Gaussian of standard deviation ``width`` samples, unit sum."""
    half = int(math.ceil(4.0 * width))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) / width) ** 2)
    return k / k.sum()


def acceleration_scale(sig: Signals) -> Scale:
    """The factor between the measured a and the second difference of x.

    The second difference of x over dt^2 is the triangle-weighted mean of x'' over two
    steps, exactly, even across the jumps friction puts into a; smoothing it and a by
    one Gaussian makes both the same linear average of the same function when a = x'',
    whatever the motion (contacts, reversals, sticks), so no model and no window choice
    biases the comparison.  The Gaussian is the narrowest whose noise on d2x/dt2 is
    ``SMOOTH_NOISE`` of rms(a).  The scale is <A, A> / <A, X> (A the smoothed a, X the
    smoothed d2x/dt2: the noise left in X does not bias it), its standard error a
    delete-one-block jackknife."""
    dt = sig.dt
    d2 = np.diff(sig.x, 2) / (dt * dt)
    a = sig.a[1:-1]
    sigma = noise_level(sig.x)
    width, largest = 1.0, len(a) / (4.0 * BLOCKS)
    while True:
        kernel = _kernel(min(width, largest))
        if len(kernel) + BLOCKS >= len(a):
            return Scale(math.nan, math.inf)
        smooth_x = oaconvolve(d2, kernel, mode="valid")
        # the noise this kernel leaves on d2x/dt2, against what it lets through
        gain = float(np.linalg.norm(np.diff(kernel, 2))) / (dt * dt)
        if width >= largest or sigma * gain <= SMOOTH_NOISE * _rms(smooth_x):
            break
        width *= 1.25
    smooth_a = oaconvolve(a, kernel, mode="valid")
    aa = np.array([float(b @ b) for b in np.array_split(smooth_a, BLOCKS)])
    ax = np.array([float(p @ q) for p, q in zip(np.array_split(smooth_a, BLOCKS),
                                               np.array_split(smooth_x, BLOCKS))])
    if not ax.sum() > 0.0:
        return Scale(math.nan, math.inf)
    scale = aa.sum() / ax.sum()
    with np.errstate(divide="ignore", invalid="ignore"):
        leave_out = (aa.sum() - aa) / (ax.sum() - ax)
    if not np.all(np.isfinite(leave_out)):
        return Scale(scale, math.inf)
    stderr = math.sqrt((BLOCKS - 1) / BLOCKS * float(np.sum((leave_out - leave_out.mean())
                                                            ** 2)))
    return Scale(float(scale), stderr)


def _likely_units(scale: float) -> list[str]:
    """The units of one column that would make a = ``scale`` d2x/dt2, as flags."""
    effects = ([("time", u, 1.0 / (f * f)) for u, f in UNITS["time"].items()]
               + [("x", u, f) for u, f in UNITS["x"].items()]
               + [("a", u, 1.0 / f) for u, f in UNITS["a"].items()])
    return [f"{signal} in {unit} ({UNIT_FLAGS[signal][0]} {unit}, or "
            f"{UNIT_FLAGS[signal][1]}={unit!r})" for signal, unit, effect in effects
            if effect != 1.0 and abs(math.log(scale / effect)) <= math.log(UNIT_MISMATCH)]


def check_units(sig: Signals) -> str | None:
    """Refuse a record whose a is not d2x/dt2 in the same units (ValueError, one line that
    names the likely unit and the flag that fixes it); return a note when a differs from
    it by a calibration factor of a few percent, or when the check cannot be made."""
    found = acceleration_scale(sig)
    if not found.decidable:
        return (f"{sig.name}: the units of t, x and a could not be checked (a against "
                "d2x/dt2 is lost in the noise)")
    scale, sd = found.scale, found.stderr
    if scale <= 0.0 or abs(math.log(scale)) > math.log(UNIT_MISMATCH):
        likely = _likely_units(scale) if scale > 0.0 else []
        why = ("likely " + " or ".join(likely) if likely else
               "no single unit of t, x or a explains it; check the columns and their units")
        raise ValueError(f"{sig.name}: a is {scale:.4g} times d2x/dt2 (where both are "
                         f"smooth; expected 1 in s, m and m/s^2): {why}")
    if abs(scale - 1.0) > max(CALIBRATION, CALIBRATION_Z * sd):
        return (f"{sig.name}: a is {scale:.4f} ± {sd:.2g} times d2x/dt2 (95 %: "
                f"[{scale - 1.96 * sd:.4f}, {scale + 1.96 * sd:.4f}]): the calibration of "
                "x or a is off by that factor; the fit takes a as measured")
    return None


def _rms(s: np.ndarray) -> float:
    return math.sqrt(float(np.mean(s * s)))


#: Two records' estimates of one gap edge that differ by more than this many standard
#: errors of the difference (and by more than FRAME_NOISE noise sds of x) are taken to be
#: in different sensor frames.
FRAME_Z = 4.0
FRAME_NOISE = 1.0


@dataclass(frozen=True)
class EdgesSeen:
    """The gap's edges one record shows when fitted alone [m] (None: not determined),
    with their standard errors and the noise of the record's x."""

    name: str
    edges: dict[str, tuple[float, float]]
    noise_x: float


def frame_offsets(seen: list[EdgesSeen]) -> list[float]:
    """Each record's shift from the first one's frame [m] (x in the first frame = x +
    offset), from the edges both determine; ValueError where a record shares no
    determined edge with the first."""
    first = seen[0]
    offsets = [0.0]
    for rec in seen[1:]:
        common = [e for e in first.edges if e in rec.edges]
        if not common:
            raise ValueError(f"{rec.name} and {first.name} determine no gap edge in common "
                             "(each reaches other springs): their frames cannot be "
                             "matched; fit them in one frame")
        offsets.append(float(np.mean([first.edges[e][0] - rec.edges[e][0]
                                      for e in common])))
    return offsets


def check_frames(seen: list[EdgesSeen]) -> str | None:
    """ValueError (one line naming the record and by how much) when two records' edges
    disagree beyond their intervals; a note when no two records can be compared."""
    compared = False
    first = seen[0]
    for rec in seen[1:]:
        for edge in (e for e in first.edges if e in rec.edges):
            compared = True
            (v0, s0), (v1, s1) = first.edges[edge], rec.edges[edge]
            gap = abs(v1 - v0)
            allowed = max(FRAME_Z * math.hypot(s0, s1),
                          FRAME_NOISE * math.hypot(first.noise_x, rec.noise_x))
            if gap > allowed:
                raise ValueError(
                    f"{rec.name} puts the gap's edge {edge} at {v1:.6g} m, {first.name} at "
                    f"{v0:.6g} m: {v1 - v0:+.4g} m apart, beyond what their noise allows "
                    f"({allowed:.2g} m); the sensor's zero moved between them? "
                    "--own-offsets (own_offsets=True) fits each with its own offset")
    if not compared:
        return ("the records' frames could not be compared (they determine no gap edge in "
                "common): they are taken to share one sensor zero")
    return None
