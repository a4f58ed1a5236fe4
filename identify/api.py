"""Fit k1, k2, l, c, ffmax, the gap's two edges, a constant force and (with a measured
force) the mass to x-a data (``docs/design.md``, "Identification").

First stage, the equation error: separable least squares.  With both gap edges fixed,
m a - f is linear in k1, k2, c, ffmax and f_bias (``identify.design``); that inner
problem is solved exactly
with non-negativity, and the two edges are searched outside it (a grid, then
Nelder-Mead on the profile).  Which springs the data reach, and which of viscous
damping, dry friction and a constant force are supported, is decided by the reach rule
and BIC (``identify.select``).  All fitted parameters are then refined jointly by
``scipy.optimize.least_squares``.  Several records share one parameter set and one
sensor frame: their samples enter one least squares.

Samples excluded from the residual: samples whose |v| is below three times the noise of
the velocity (v = 0 when v is given), where friction is undetermined (the stick rule
|Fs + f + f_bias| <= ffmax then tells stick samples from slow sliding ones); with v
estimated from x also half a filter window around each zero of v (the filter smooths
the kink friction puts there) and at each end of the record.

The final estimate is the output error's where it follows the data
(``identify.refine``, ``identify.output_error``, ``docs/identification.md``), started
from this one: the
model simulated from fitted initial states and matched to x and a, which no noise in a
regressor can lean; its Wald intervals are the default, a parametric bootstrap of
whichever stage gives the estimate the alternative.  Before either stage each record is
checked apart from the model (``identify.checks``: units, sensor frames).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from sweep.io import TIME
from sweep.motion.checks import before_kernels

from ._nnls import KERNELS

from .checks import EdgesSeen, check_frames, check_units, frame_offsets, in_units
from .data import Signals, check_signals, time_variable
from .equation_error import check_mass_against_data, point_fit
from .intervals import bootstrap, bootstrap_output_error
from .options import DEFAULT_BOOT, INTERVALS, unit_factor
from .prepare import MIN_SAMPLES, NOISE_FREE, Problem, as_signals, is_noise_free, mass_of, prepare
from .refine import refine
from .result import FitResult


def fit(t, x, a, v=None, m: float = 1.0, *, f=None, fit_m: bool = False,
        intervals: str = "wald", n_boot: int = DEFAULT_BOOT, seed: int = 0,
        output_error: bool = True, time_unit: str = "s", x_unit: str = "m",
        a_unit: str = "m/s2") -> FitResult:
    """Fit the oscillator's parameters to a measured or simulated x-a trajectory.

    Parameters
    ----------
    t : array
        Time [s] (or ``time_unit``), strictly increasing and uniformly sampled.
    x : array
        Displacement [m] (or ``x_unit``).
    a : array
        Acceleration [m/s^2] (or ``a_unit``).  It is checked against the second
        derivative of x before the fit: a factor far from 1 (time in ms, x in mm, a in g)
        is refused with the likely unit, a factor of a few percent is noted.
    v : array, optional
        Velocity [m/s]; estimated from x (Savitzky-Golay, ``identify.derivative``) when
        not given.
    m : float
        Mass [kg], > 0: known, or (``fit_m``) only a scale for the report.
    f : array, optional
        Measured external force on the mass [N] (a shaker, a hammer, a drive): the
        model is then m a = Fs(x) + Fd(v) + Ff(v) + f_bias + f.
    fit_m : bool
        Estimate m too (needs f: without a force the equation only fixes the
        parameters relative to m).  Without it, a record with f checks the given m and
        a note says when the data disagree with it beyond its interval.
    intervals : {"wald", "bootstrap"}
        ``wald`` (default): from the Jacobian of the final fit; with the output error
        (the default estimate) they hold at their level, with the equation error alone
        they understate the errors of noisy regressors (a note says so).
        ``bootstrap``: parametric bootstrap over noise, ``n_boot`` refits of the final
        estimator; standard errors are the refits' spread, intervals normal about the
        estimate (widened by the refits' mean shift from it).
    n_boot, seed : int
        Bootstrap refits and the seed of their noise.
    time_unit, x_unit, a_unit : str
        The units the arrays are in (``identify.options.UNITS``: "s", "ms", "us",
        "min"; "m", "cm", "mm", "um", "in"; "m/s2", "g", "cm/s2", "mm/s2"); v is in units
        of x per unit of time.  Everything is converted to SI before the fit.
    output_error : bool
        Refine by output error (default): simulate the model from fitted initial
        states and match the measured x (``identify.output_error``), which no noise in
        a regressor can lean.  Its estimates replace the equation error's when its
        residuals in x and a are at most min(1.3, 1.03 + 5 / sqrt(n)) times the noise
        each signal shows apart from the model (n its samples); otherwise a note says
        why not and ``follows_data`` is False.

    Returns
    -------
    FitResult
        Estimates with standard errors and 95 % intervals for k1 [N/m], k2 [N/m],
        l [m], c [N s/m], ffmax [N], x_gap and x_upper [m] (the gap's lower and upper
        edges; the paper puts them at 0 and l) and f_bias [N]; undetermined entries
        carry the reason and the bounds the data give; the residual RMS of a, the
        fraction of variance explained, the samples used per region, the model
        selection and notes.
    """
    sig = check_signals(t, x, a, v, f, min_samples=MIN_SAMPLES)
    return fit_records([sig], m, fit_m=fit_m, intervals=intervals, n_boot=n_boot,
                       seed=seed, output_error=output_error, time_unit=time_unit,
                       x_unit=x_unit, a_unit=a_unit)


def fit_records(records: Sequence[Signals | Mapping], m: float | None = None, *,
                fit_m: bool = False, intervals: str = "wald",
                n_boot: int = DEFAULT_BOOT, seed: int = 0,
                output_error: bool = True, time_unit: str = "s", x_unit: str = "m",
                a_unit: str = "m/s2", own_offsets: bool = False) -> FitResult:
    """Fit one parameter set to several records of one rig (one sensor frame: the gap's
    edges are shared, which is checked).

    Parameters
    ----------
    records : sequence of Signals or mappings
        Each with t, x, a and optionally v and f (as ``identify.fit`` takes them), or
        as ``identify.load`` reads them.  A record that states a mass (a file's
        attribute m) must agree with ``m``.
    m : float, optional
        Mass [kg]; taken from the records when they state it and it is not given.
    fit_m, intervals, n_boot, seed, output_error, time_unit, x_unit, a_unit
        As for ``identify.fit`` (the units hold for every record).
    own_offsets : bool
        Records whose gap edges, each fitted alone, disagree beyond their noise are
        refused as taken in different sensor frames.  With ``own_offsets`` each record
        is shifted into the first one's frame by its own offset (from the edges both
        determine; reported in ``offsets`` and a note) and then fitted with the others.

    Returns
    -------
    FitResult
        As ``identify.fit``; ``samples`` counts over all records.
    """
    # every choice is checked before anything is computed
    for signal, unit in (("time", time_unit), ("x", x_unit), ("a", a_unit)):
        unit_factor(signal, unit)
    if intervals not in INTERVALS:
        raise ValueError(f"intervals must be one of {INTERVALS}, got {intervals!r}")
    if intervals == "bootstrap" and (isinstance(n_boot, bool) or not isinstance(n_boot, int)
                                     or n_boot < 20):
        raise ValueError(f"n_boot must be a whole number >= 20, got {n_boot!r}")
    signals = [in_units(as_signals(r, i), time_unit, x_unit, a_unit)
               for i, r in enumerate(records)]
    if not signals:
        raise ValueError("no records to fit")
    m, m_source = mass_of(signals, m, fit_m)
    if fit_m and not any(s.f is not None for s in signals):
        raise ValueError("fit_m needs a measured force f: without one the equation of "
                         "motion fixes the parameters only relative to m")
    checked = [note for note in map(check_units, signals) if note]
    before_kernels(*KERNELS)  # a command's notice when they are to be compiled
    signals, ready, offsets, frame_note = _in_one_frame(signals, m, fit_m, own_offsets)
    problem = Problem(ready, m, fit_m)
    result, best = point_fit(problem)
    result.m_source = "estimated from the data with the measured force" if fit_m else m_source
    result.offsets = offsets
    result.notes[:0] = ([note for s in signals for note in s.notes] + checked
                        + ([frame_note] if frame_note else []))
    if any(s.f is not None for s in signals) and not fit_m:
        check_mass_against_data(result, problem, best)
    refined, noise_free = None, is_noise_free(signals)
    if output_error and noise_free:
        result.notes.append("the records are free of noise to within rounding (noise of x "
                            f"at most {NOISE_FREE:g} of its rms): the equation error is "
                            "exact, and no output-error refinement is made")
    elif output_error:
        refined = refine(result, problem, signals)
    if intervals == "bootstrap" and refined is not None:
        bootstrap_output_error(result, refined, signals, problem, n_boot, seed)
    elif intervals == "bootstrap":
        bootstrap(result, best, problem, n_boot, seed)
    elif refined is None and not noise_free:
        result.notes.append("the Wald intervals of the equation error understate the "
                            "errors when x and v are noisy (they take the regressors as "
                            "exact); intervals='bootstrap' (--intervals bootstrap) gives "
                            "ones that hold")
    return result


def _in_one_frame(signals: list[Signals], m: float, fit_m: bool, own_offsets: bool):
    """The records in one sensor frame, as signals and prepared for the fit, each
    record's offset into it [m] and a note: the edges each record shows alone are
    compared (``identify.checks``)."""
    ready = [prepare(s) for s in signals]
    if len(signals) == 1:
        return signals, ready, [0.0], None
    seen = []
    for sig, rec in zip(signals, ready):
        try:
            alone, _ = point_fit(Problem([rec], m, fit_m))
            edges = {e: (alone.params[e].value, alone.params[e].stderr)
                     for e in ("x_gap", "x_upper") if alone.params[e].identifiable}
        except ValueError:  # too little alone to fit (it still counts with the others)
            edges = {}
        seen.append(EdgesSeen(sig.name, edges, rec.noise_x))
    if not own_offsets:
        return signals, ready, [0.0] * len(signals), check_frames(seen)
    offsets = frame_offsets(seen)
    # a shift moves x and its smoothed copy alike; v and the samples used stay
    moved = [replace(sig, x=sig.x + d) for sig, d in zip(signals, offsets)]
    ready = [replace(rec, x=sig.x, x_smooth=rec.x_smooth + d)
             for rec, sig, d in zip(ready, moved, offsets)]
    note = ("each record in its own frame, shifted into the first one's by "
            + ", ".join(f"{sig.name}: {d:+.6g} m" for sig, d in zip(signals, offsets))
            + " (from the gap edges each determines alone)")
    return moved, ready, offsets, note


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
