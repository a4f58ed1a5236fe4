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

The final estimate is the output error's (``identify.output_error``,
``docs/identification.md``), started from this one: the model simulated from fitted
initial states and matched to x and a, which no noise in a regressor can lean; its Wald
intervals are the default.  A parametric bootstrap of whichever stage gives the
estimate is the alternative.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy import optimize, stats

from sweep.model import net_force, stick_mask

from . import output_error as oe
from .data import Signals, check_signals
from .derivative import estimate_velocity, noise_level
from .design import COLUMNS, SIGNED, Design, global_columns, regressors
from .result import Estimate, FitResult
from .select import MIN_REGION_SAMPLES, REACH_SNR, Variant, fit_variant, select

#: Candidate edges of the grid search (quantiles of x).
GRID_POINTS = 49
INTERVALS = ("bootstrap", "wald")
DEFAULT_BOOT = 100
#: Relative difference between the given mass and the data's below which no note is made.
MASS_CHECK = 5e-3
#: Chance that an edge no spring shows lies outside the bound given for it.
EDGE_MISS = 0.01
_Z95 = float(stats.norm.ppf(0.975))
#: A refit without a spring the output error found weak is kept when it follows x to
#: within this factor of the fit with it.
SAME_FIT = 1.01
#: The names ``_wald`` knows the edges by (they may have either sign).
_MIN_SAMPLES = 16
#: Noise of x, relative to its rms, below which a record counts as noise-free (the
#: fourth difference of a smooth motion sampled at 1e-3 s is about 1e-10 of it).
NOISE_FREE = 1e-8


@dataclass
class Prepared:
    """One record ready for the regression: the samples used and how v was obtained."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray  # external force [N], zeros when none was measured
    used: np.ndarray
    slow: np.ndarray  # |v| within the velocity's noise: stick or slow sliding
    velocity: str
    window: int  # filter window [samples]; 1 when v was given
    noise_x: float
    noise_v: float
    noise_f: float
    x_smooth: np.ndarray  # x through the velocity filter (the bootstrap's noise-free path)
    has_force: bool


def prepare(sig: Signals, window: int | None = None) -> Prepared:
    """Velocity (given or estimated, with this filter window if given) and the mask of
    samples used."""
    n = len(sig.t)
    if sig.v is None:
        est = estimate_velocity(sig.x, sig.dt, window)
        v, window, noise_v, velocity = est.v, est.window, est.noise_v, est.describe()
        x_smooth, noise_x = est.x, est.noise_x
        margin = window // 2
        turns = np.flatnonzero(np.diff(np.sign(v)) != 0)
        excluded = np.zeros(n + 1, int)
        np.add.at(excluded, np.maximum(turns - margin, 0), 1)
        np.add.at(excluded, np.minimum(turns + margin + 2, n), -1)
        excluded = np.cumsum(excluded)[:n] > 0
        excluded[:margin] = True
        excluded[n - margin:] = True
    else:
        v = sig.v
        noise_v = noise_level(v)
        window, velocity = 1, "v given"
        excluded = np.zeros(n, bool)
        x_smooth, noise_x = sig.x, noise_level(sig.x)
    slow = (v == 0.0) | (np.abs(v) <= 3.0 * noise_v)
    f = np.zeros(n) if sig.f is None else sig.f
    noise_f = 0.0 if sig.f is None or sig.harmonic else noise_level(sig.f)
    # x itself is used raw: smoothing it by the velocity filter biases it at the kinks
    return Prepared(sig.t, sig.x, v, sig.a, f, ~slow & ~excluded, slow, velocity, window,
                    noise_x, noise_v, noise_f, x_smooth, sig.f is not None)


@dataclass
class Problem:
    """The records of one rig, prepared, with the mass (known, or fitted)."""

    records: list[Prepared]
    m: float
    fit_m: bool

    def stacked(self, name: str) -> np.ndarray:
        """One array of every record's used samples."""
        return np.concatenate([getattr(r, name)[r.used] for r in self.records])

    def lhs(self) -> np.ndarray:
        """y [N]: m a - f for a known mass, -f when m is fitted."""
        f = self.stacked("f")
        return -f if self.fit_m else self.m * self.stacked("a") - f

    def columns(self) -> np.ndarray:
        return global_columns(self.stacked("v"), self.stacked("a") if self.fit_m else None)

    def design(self) -> Design:
        return Design(self.stacked("x"), self.columns(), self.lhs(),
                      max(r.window for r in self.records))

    @property
    def n_used(self) -> int:
        return int(sum(r.used.sum() for r in self.records))


def fit(t, x, a, v=None, m: float = 1.0, *, f=None, fit_m: bool = False,
        intervals: str = "wald", n_boot: int = DEFAULT_BOOT, seed: int = 0,
        output_error: bool = True) -> FitResult:
    """Fit the oscillator's parameters to a measured or simulated x-a trajectory.

    Parameters
    ----------
    t : array
        Time [s], strictly increasing and uniformly sampled.
    x : array
        Displacement [m].
    a : array
        Acceleration [m/s^2].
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
    output_error : bool
        Refine by output error (default): simulate the model from fitted initial
        states and match the measured x (``identify.output_error``), which no noise in
        a regressor can lean.  Its estimates replace the equation error's when the
        simulation follows x to within its noise; otherwise a note says why not.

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
    sig = check_signals(t, x, a, v, f, min_samples=_MIN_SAMPLES)
    return fit_records([sig], m, fit_m=fit_m, intervals=intervals, n_boot=n_boot,
                       seed=seed, output_error=output_error)


def fit_records(records: Sequence[Signals | Mapping], m: float | None = None, *,
                fit_m: bool = False, intervals: str = "wald",
                n_boot: int = DEFAULT_BOOT, seed: int = 0,
                output_error: bool = True) -> FitResult:
    """Fit one parameter set to several records of one rig (one sensor frame: the gap's
    edges are shared).

    Parameters
    ----------
    records : sequence of Signals or mappings
        Each with t, x, a and optionally v and f (as ``identify.fit`` takes them), or
        as ``identify.load`` reads them.  A record that states a mass (a file's
        attribute m) must agree with ``m``.
    m : float, optional
        Mass [kg]; taken from the records when they state it and it is not given.
    fit_m, intervals, n_boot, seed, output_error
        As for ``identify.fit`` (output error takes one record).

    Returns
    -------
    FitResult
        As ``identify.fit``; ``samples`` counts over all records.
    """
    if intervals not in INTERVALS:
        raise ValueError(f"intervals must be one of {INTERVALS}, got {intervals!r}")
    if intervals == "bootstrap" and (isinstance(n_boot, bool) or not isinstance(n_boot, int)
                                     or n_boot < 20):
        raise ValueError(f"n_boot must be a whole number >= 20, got {n_boot!r}")
    signals = [_as_signals(r, i) for i, r in enumerate(records)]
    if not signals:
        raise ValueError("no records to fit")
    m, m_source = _mass(signals, m, fit_m)
    if fit_m and not any(s.f is not None for s in signals):
        raise ValueError("fit_m needs a measured force f: without one the equation of "
                         "motion fixes the parameters only relative to m")
    problem = Problem([prepare(s) for s in signals], m, fit_m)
    result, best = point_fit(problem)
    result.m_source = "estimated from the data with the measured force" if fit_m else m_source
    result.notes[:0] = [note for s in signals for note in s.notes]
    if any(s.f is not None for s in signals) and not fit_m:
        _check_mass_against_data(result, problem, best)
    refined, noise_free = None, _noise_free(signals)
    if output_error and noise_free:
        result.notes.append("the records are free of noise to within rounding (noise of x "
                            f"at most {NOISE_FREE:g} of its rms): the equation error is "
                            "exact, and no output-error refinement is made")
    elif output_error:
        refined = _output_error(result, problem, signals)
    if intervals == "bootstrap" and refined is not None:
        _bootstrap_output_error(result, refined, signals, problem, n_boot, seed)
    elif intervals == "bootstrap":
        _bootstrap(result, best, problem, n_boot, seed)
    elif refined is None and not noise_free:
        result.notes.append("the Wald intervals of the equation error understate the "
                            "errors when x and v are noisy (they take the regressors as "
                            "exact); intervals='bootstrap' (--intervals bootstrap) gives "
                            "ones that hold")
    return result


def _noise_free(signals) -> bool:
    return all(noise_level(s.x) <= NOISE_FREE * math.sqrt(float(np.mean(s.x * s.x)))
               for s in signals)


def _output_error(result: FitResult, problem: Problem, signals) -> oe.OutputErrorFit | None:
    """Refine by output error from the equation-error result; the refined estimates
    and their Wald intervals replace the equation error's where it follows the data."""
    try:
        fitted = _fit_output_error(result, problem, signals)
        weak = _weak_springs(result, problem, fitted) if fitted.accepted else []
        if weak:
            kept = dict(result.params), list(result.notes)
            for spring in weak:
                _drop_spring(result, problem, spring)
            without = _fit_output_error(result, problem, signals)
            # a spring the data resolve is not dropped: without it x is followed worse
            if without.accepted and without.rms_x <= SAME_FIT * fitted.rms_x:
                fitted = without
            else:
                result.params, result.notes = kept
    except (ValueError, np.linalg.LinAlgError) as err:
        result.notes.append(f"output error not used ({err}): the estimates are the "
                            "equation error's")
        return None
    result.output_error = {"rms_x": fitted.rms_x,
                           "rms_x_equation_error_fit": fitted.rms_x_start,
                           "noise_x": fitted.noise_x, "evaluations": fitted.evaluations}
    for i, (x0, v0) in enumerate(fitted.states):
        suffix = "" if len(fitted.states) == 1 else f"_{i}"
        result.output_error |= {f"x0{suffix}": x0, f"v0{suffix}": v0}
    if not fitted.accepted:
        result.notes.append(f"output error not used ({fitted.why}): the estimates are "
                            "the equation error's")
        return None
    result.equation_error = dict(result.params)
    sd = oe.edge_covariance(fitted)
    for name in sd:
        result.params[name] = _wald(fitted.values[name], sd[name], name)
        result.params[name].wald_stderr = sd[name]
    if problem.fit_m:
        result.m = fitted.values["m"]
    result.estimator = "output error"
    result.intervals = ("Wald, from the Jacobian of the output error (simulated minus "
                        "measured x and a, each weighted by its noise)")
    return fitted


def _weak_springs(result: FitResult, problem: Problem, fitted: oe.OutputErrorFit):
    """The springs the output error does not need, which the data then do not
    resolve: a stiffness within sqrt(2 ln n) standard errors of zero (the price BIC puts
    on a spring's two parameters, n residuals), or a force at the deepest sample below
    the noise of m a."""
    x = np.concatenate([r.x for r in problem.records])
    z = math.sqrt(2.0 * math.log(max(x.size, 2)))
    weak = []
    for spring, k, edge in ((1, "k1", "x_upper"), (2, "k2", "x_gap")):
        if k not in fitted.names:
            continue
        value, sd = fitted.values[k], fitted.stderr[k]
        depth = (x.max() - fitted.values[edge]) if spring == 1 else (
            fitted.values[edge] - x.min())
        if value <= z * sd or value * max(depth, 0.0) <= result.m * result.rms_a:
            weak.append(spring)
    return weak


def _fit_output_error(result: FitResult, problem: Problem, signals) -> oe.OutputErrorFit:
    start, free = oe.start_from(result)
    return oe.fit(signals, start, free, [r.window for r in problem.records],
                  [r.used for r in problem.records])


def _drop_spring(result: FitResult, problem: Problem, spring: int) -> None:
    """Mark spring 1 or 2 as not resolved, with the bound the data give its edge."""
    top, bottom = edge_bounds(problem)
    x_all = np.concatenate([r.x for r in problem.records])
    k, edge = ("k1", "x_upper") if spring == 1 else ("k2", "x_gap")
    bound, side = (top, "above") if spring == 1 else (bottom, "below")
    why = _unreached(spring, edge, bound, side,
                     float(x_all.max() if spring == 1 else x_all.min()))
    result.params[k] = Estimate.undetermined(why, lower=0.0)
    result.params[edge] = (Estimate.undetermined(why, lower=top) if spring == 1 else
                           Estimate.undetermined(why, upper=bottom))
    other = result.params["x_gap" if spring == 1 else "x_upper"]
    lower = (other.value if other.identifiable else
             other.upper_bound if spring == 1 else other.lower_bound)
    span = top - lower if spring == 1 else lower - bottom
    result.params["l"] = Estimate.undetermined(
        f"l = x_upper - x_gap needs both edges, and {edge} is undetermined",
        lower=max(span, 0.0))
    result.notes.append(f"{k}: {why}")


def _bootstrap_output_error(result: FitResult, fitted: oe.OutputErrorFit, signals,
                            problem: Problem, n_boot: int, seed: int) -> None:
    """Parametric bootstrap of the output error: the fitted model's x from its fitted
    states plus white noise at the residual's level, refitted from the estimate."""
    rng = np.random.default_rng(seed)
    windows = [r.window for r in problem.records]
    paths = []
    used = [r.used for r in problem.records]
    for sig, state, r, u in zip(signals, fitted.states, fitted.residuals, used):
        x, a = oe.simulate(fitted.values, oe.Record(sig, *state), *state)
        sd_a = float(np.std(sig.a[u] - a[u])) if u.any() else 0.0
        paths.append((sig, x, a, float(np.sqrt(np.mean(r * r))), sd_a))
    names = list(oe.edge_covariance(fitted))
    draws = {name: [] for name in names}
    for _ in range(n_boot):
        records = [replace(sig, x=x + sd_x * rng.standard_normal(x.size),
                           a=a + sd_a * rng.standard_normal(a.size))
                   for sig, x, a, sd_x, sd_a in paths]
        try:
            again = oe.fit(records, fitted.values, fitted.names, windows, used)
        except (ValueError, np.linalg.LinAlgError):
            continue
        for name in names:
            draws[name].append(again.values[name])
    _bootstrap_intervals(result, draws)
    levels = ", ".join(f"x: {sd_x:.3g} m, a: {sd_a:.3g} m/s2" for *_, sd_x, sd_a in paths)
    result.intervals = (f"parametric bootstrap of the output error: {n_boot} refits of "
                        f"the fitted model's x and a plus white noise at the residuals' "
                        f"levels ({levels}); normal intervals about the estimate")


def _bootstrap_intervals(result: FitResult, draws: dict[str, list]) -> None:
    """Standard errors from the refits and intervals centred on the estimate, widened
    by the refits' mean shift from it (a bias the estimate may carry)."""
    for name, values in draws.items():
        d = np.asarray(values, float)
        d = d[np.isfinite(d)]
        if d.size < 20:
            continue
        est = result.params[name]
        sd = float(np.std(d, ddof=1))
        half = _Z95 * sd + abs(float(np.mean(d)) - est.value)
        lo, hi = est.value - half, est.value + half
        if name not in SIGNED and name not in ("x_gap", "x_upper"):
            lo = max(lo, 0.0)
        est.wald_stderr, est.stderr = est.stderr, sd
        est.ci95 = (lo, hi)


def _as_signals(record, i) -> Signals:
    if isinstance(record, Signals):
        return record
    if not isinstance(record, Mapping):
        raise ValueError(f"record {i} is neither Signals nor a mapping of t, x, a[, v, f]")
    missing = [k for k in ("t", "x", "a") if k not in record]
    if missing:
        raise ValueError(f"record {i} has no {missing[0]!r}")
    return check_signals(record["t"], record["x"], record["a"], record.get("v"),
                         record.get("f"), min_samples=_MIN_SAMPLES, name=f"record {i}")


def _mass(signals, m, fit_m) -> tuple[float, str]:
    stated = {s.name: s.m for s in signals if s.m is not None}
    if m is None and fit_m and not stated:
        return 1.0, "a placeholder: m is fitted"
    if m is None:
        if not stated:
            raise ValueError("the mass is needed: give m [kg] (no record states it)")
        name, m = next(iter(stated.items()))
        source = f"the attribute m of {name}"
    else:
        source = "given"
    m = check_mass(m)
    for name, value in stated.items():
        if not math.isclose(value, m, rel_tol=1e-12):
            raise ValueError(f"{name} states m = {value:g} kg, but the fit is for m = "
                             f"{m:g} kg: one rig has one mass")
    return m, source


def check_mass(m) -> float:
    """m as a float [kg], or ValueError."""
    try:
        m = float(m)
    except (TypeError, ValueError):
        raise ValueError(f"m must be a number > 0 [kg], got {m!r}") from None
    if not math.isfinite(m) or m <= 0:
        raise ValueError(f"m must be a finite number > 0 [kg], got {m}")
    return m


def _candidates(problem: Problem) -> np.ndarray:
    return np.unique(np.quantile(problem.stacked("x"), np.linspace(0.0, 1.0, GRID_POINTS)))


def point_fit(problem: Problem) -> tuple[FitResult, Variant]:
    """Model selection, the separable fit and the joint refinement; Wald errors."""
    n_used = problem.n_used
    if n_used < 8:
        raise ValueError(f"only {n_used} sliding samples remain after excluding stick and "
                         "slow samples: fewer than the fit needs")
    design = problem.design()
    best, support = select(design, _candidates(problem), problem.stacked("x"),
                           problem.stacked("v"), problem.fit_m)
    names, p, J, r = joint_refine(problem, best)
    values = dict(zip(names, p))
    best.x_gap, best.x_upper = values.get("x_gap", best.x_gap), values.get("x_upper", best.x_upper)
    best.theta = np.array([values.get(c, 0.0) for c in COLUMNS])
    sse = float(r @ r)
    cov = np.linalg.pinv(J.T @ J) * (sse / max(n_used - len(p), 1))
    m = values["m"] if problem.fit_m else problem.m
    records = problem.records
    result = FitResult(m=m, velocity="; ".join(dict.fromkeys(r.velocity for r in records)),
                       v_used=[r.v for r in records], used=[r.used for r in records])
    y = problem.lhs()
    result.rms_a = math.sqrt(sse / n_used) / m
    result.r2 = 1.0 - sse / float(np.sum((y - y.mean()) ** 2))
    result.model_selection = support
    _fill_estimates(result, values, names, cov, best, problem)
    _count_samples(result, problem, best)
    result.intervals = "Wald, from the Jacobian of the joint least squares"
    return result, best


def joint_refine(problem: Problem, best: Variant):
    """Refine every fitted parameter jointly; returns (names, values, Jacobian, residuals)."""
    s1, s2 = best.springs
    names = [c for c, ok in zip(COLUMNS, best.allowed) if ok]
    names += (["x_gap"] if s2 else []) + (["x_upper"] if s1 else [])
    x, g, y = problem.stacked("x"), problem.columns(), problem.lhs()
    n_cols = g.shape[1] + 2

    def unpack(p):
        d = dict(zip(names, p))
        return d, d.get("x_gap", -np.inf), d.get("x_upper", np.inf)

    def resid(p):
        d, x_gap, x_upper = unpack(p)
        return regressors(x, g, x_gap, x_upper) @ np.array([d.get(c, 0.0) for c in
                                                    COLUMNS[:n_cols]]) - y

    def jac(p):
        d, x_gap, x_upper = unpack(p)
        phi = regressors(x, g, x_gap, x_upper)
        cols = [phi[:, COLUMNS.index(c)] for c in names if c in COLUMNS]
        if "x_gap" in names:
            cols.append(d["k2"] * (x < x_gap))
        if "x_upper" in names:
            cols.append(d["k1"] * (x > x_upper))
        return np.column_stack(cols)

    coef = dict(zip(COLUMNS, best.theta))
    lower = np.array([(-np.inf if c in SIGNED else 0.0) if c in COLUMNS else -np.inf
                      for c in names])
    p0 = np.maximum(np.array([coef[c] for c in names if c in COLUMNS] +
                             ([best.x_gap] if s2 else []) + ([best.x_upper] if s1 else [])), lower)
    res = optimize.least_squares(resid, p0, jac=jac, bounds=(lower, np.inf), method="trf",
                                 x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    r0 = resid(p0)
    p = res.x if res.fun @ res.fun <= r0 @ r0 else p0
    return names, p, jac(p), resid(p)


def _std(cov, names, name):
    i = names.index(name)
    return math.sqrt(max(cov[i, i], 0.0))


def _wald(value, sd, name):
    lo, hi = value - _Z95 * sd, value + _Z95 * sd
    if name not in SIGNED and name not in ("x_gap", "x_upper"):
        lo = max(lo, 0.0)  # the parameter is >= 0
    return Estimate(value, sd, (lo, hi))


def edge_allowance(n: int) -> float:
    """Noise sds of x to allow at the extreme of n samples: the largest of n noise draws
    exceeds z sds with probability at most n P(Z > z) (Bonferroni), so z = the
    1 - EDGE_MISS / n quantile keeps the bound with probability >= 1 - EDGE_MISS
    whatever the record (3 sds are not enough: a flat turning point holds hundreds of
    samples within one sd of the peak)."""
    return float(stats.norm.isf(EDGE_MISS / max(n, 1)))


def edge_bounds(problem: Problem) -> tuple[float, float]:
    """What the records bound of edges no spring shows [m]: the upper edge lies above
    the highest x seen less the noise allowance, the lower below the lowest plus it."""
    n = sum(len(r.x) for r in problem.records)
    z = edge_allowance(n)
    top = max(float(r.x.max()) - z * r.noise_x for r in problem.records)
    bottom = min(float(r.x.min()) + z * r.noise_x for r in problem.records)
    return top, bottom


def _unreached(spring, edge_name, bound, side, x_extreme):
    where = "above" if spring == 1 else "below"
    return (f"spring {spring} is not resolved by the data (the record does not enter it "
            f"by enough: fewer than {MIN_REGION_SAMPLES} sliding samples, or its force "
            f"there under {REACH_SNR:g} times the noise): its stiffness and the edge "
            f"{edge_name} are undetermined; x reaches {x_extreme:.6g} m, so {edge_name} "
            f"lies {side} {bound:.6g} m (allowing for the noise of x, with "
            f"{1 - EDGE_MISS:.0%} confidence) and spring {spring} {where} it")


def _fill_estimates(result, values, names, cov, best, problem):
    s1, s2 = best.springs
    top, bottom = edge_bounds(problem)
    x_all = np.concatenate([r.x for r in problem.records])
    for name in COLUMNS:
        if name in values:
            result.params[name] = _wald(values[name], _std(cov, names, name), name)
    if s1:
        result.params["x_upper"] = _wald(values["x_upper"], _std(cov, names, "x_upper"), "x_upper")
    else:
        why = _unreached(1, "x_upper", top, "above", float(x_all.max()))
        result.params["k1"] = Estimate.undetermined(why, lower=0.0)
        result.params["x_upper"] = Estimate.undetermined(why, lower=top)
    if s2:
        result.params["x_gap"] = _wald(values["x_gap"], _std(cov, names, "x_gap"), "x_gap")
    else:
        why = _unreached(2, "x_gap", bottom, "below", float(x_all.min()))
        result.params["k2"] = Estimate.undetermined(why, lower=0.0)
        result.params["x_gap"] = Estimate.undetermined(why, upper=bottom)
    if s1 and s2:
        g = np.zeros(len(names))
        g[names.index("x_gap")], g[names.index("x_upper")] = -1.0, 1.0
        result.params["l"] = _wald(values["x_upper"] - values["x_gap"],
                                   math.sqrt(max(g @ cov @ g, 0.0)), "l")
    else:
        upper = values["x_upper"] if s1 else top
        lower = values["x_gap"] if s2 else bottom
        result.params["l"] = Estimate.undetermined(
            "l = x_upper - x_gap needs both edges, and "
            + ("x_upper" if not s1 else "x_gap") + " is undetermined",
            lower=max(upper - lower, 0.0))
    for name in ("c", "ffmax", "f_bias"):
        sel = result.model_selection[name]
        if name in values:
            continue
        if "reason" in sel:
            result.params[name] = Estimate.undetermined(sel["reason"])
        else:
            result.params[name] = Estimate.fixed_at(0.0, f"not supported by the data: {name}"
                                                    " is not needed and set to 0")
    if problem.fit_m:
        result.params["m"] = _wald(values["m"], _std(cov, names, "m"), "m")
    labels = {"c": "viscous damping", "ffmax": "dry friction", "f_bias": "a constant force"}
    for name, sel in result.model_selection.items():
        if "reason" in sel:
            result.notes.append(f"f_bias: {sel['reason']}; it is not fitted")
            continue
        verdict = "supported" if sel["supported"] else "not supported"
        delta = sel["delta_bic"]
        why = (f"BIC without it {'higher' if delta > 0 else 'lower'} by {abs(delta):.3g}"
               + ((", but " + sel["why_not"]) if "why_not" in sel else
                  ", but what it explains is below the data's rounding level"
                  if delta > 0 and not sel["supported"] else ""))
        result.notes.append(f"{labels[name]} is {verdict} by the data ({why})"
                            + ("" if sel["supported"] else f": {name} is not needed"))
    for name in ("k1", "k2"):
        if not result.params[name].identifiable:
            result.notes.append(f"{name}: {result.params[name].reason}")


def _count_samples(result, problem, best):
    coef = best.coefficients()
    totals = dict.fromkeys(("total", "used", "excluded_stick", "excluded_slow_sliding",
                            "excluded_near_turns_and_ends", "used_spring_1", "used_gap",
                            "used_spring_2"), 0)
    for r in problem.records:
        drive = net_force(r.x - _finite(best.x_gap, best.x_upper), 0.0, *_springs(best), 0.0, 0.0,
                          r.f + coef["f_bias"])
        stuck = r.slow & stick_mask(drive, coef["ffmax"])
        regions = {"spring_1": r.x > best.x_upper,
                   "gap": (r.x >= best.x_gap) & (r.x <= best.x_upper),
                   "spring_2": r.x < best.x_gap}
        counts = {"total": len(r.x), "used": r.used.sum(), "excluded_stick": stuck.sum(),
                  "excluded_slow_sliding": (r.slow & ~stuck).sum(),
                  "excluded_near_turns_and_ends": (~r.used & ~r.slow).sum()}
        counts |= {f"used_{k}": (mask & r.used).sum() for k, mask in regions.items()}
        for k, n in counts.items():
            totals[k] += int(n)
    if len(problem.records) > 1:
        totals["records"] = len(problem.records)
    result.samples = totals


def _finite(x_gap, x_upper):
    """The edge the force law's x = 0 is put at: x_gap, else x_upper, else 0."""
    return x_gap if math.isfinite(x_gap) else (x_upper if math.isfinite(x_upper) else 0.0)


def _springs(variant):
    """(k1, k2, l) of ``sweep.model``'s force law for the variant's fit."""
    gap_edge = _finite(variant.x_gap, variant.x_upper)
    upper_edge = variant.x_upper if math.isfinite(variant.x_upper) else gap_edge
    coef = variant.coefficients()
    return (coef["k1"] if math.isfinite(variant.x_upper) else 0.0,
            coef["k2"] if math.isfinite(variant.x_gap) else 0.0, upper_edge - gap_edge)


def predict_acceleration(x, v, m, coef, x_gap, x_upper, f=0.0):
    """a [m/s^2] of the model along (x, v) under the external force f [N], from
    ``sweep.model``'s force law with the gap [x_gap, x_upper] moved to [0, l] (an infinite edge:
    that spring is absent), coefficients ``coef`` by name (k1, k2, c, ffmax, f_bias).

    Where v = 0 the stick rule decides: the mass sticks (a = 0) while
    |Fs + f + f_bias| <= ffmax and otherwise slides off in the direction of that force,
    with friction against it (the release is predicted, not assumed).
    """
    x = np.asarray(x, float)
    v = np.asarray(v, float)
    variant = Variant((math.isfinite(x_upper), math.isfinite(x_gap)), x_gap=x_gap, x_upper=x_upper,
                      theta=np.array([coef.get(c, 0.0) for c in COLUMNS]))
    shift, springs = _finite(x_gap, x_upper), _springs(variant)
    external = f + coef.get("f_bias", 0.0)
    ffmax = coef.get("ffmax", 0.0)
    drive = net_force(x - shift, 0.0, *springs, 0.0, 0.0, external)
    sliding = net_force(x - shift, v, *springs, coef.get("c", 0.0), ffmax, external)
    at_rest = v == 0.0
    stuck = at_rest & stick_mask(drive, ffmax)
    force = np.where(at_rest, drive - ffmax * np.sign(drive), sliding)
    return np.where(stuck, 0.0, force / m)


def _check_mass_against_data(result, problem, best):
    """With a measured force the data say what m is: compare the given one (a linear
    least squares at the fitted edges, with m as one more column)."""
    check = Problem(problem.records, problem.m, True)
    allowed = list(best.allowed) + [True]
    phi = regressors(check.stacked("x"), check.columns(), best.x_gap, best.x_upper)[:, allowed]
    y = check.lhs()
    theta, *_ = np.linalg.lstsq(phi, y, rcond=None)
    r = phi @ theta - y
    cov = np.linalg.pinv(phi.T @ phi) * (float(r @ r) / max(len(y) - phi.shape[1], 1))
    est = _wald(float(theta[-1]), math.sqrt(max(cov[-1, -1], 0.0)), "m")
    lo, hi = est.ci95
    # the Wald interval alone is too narrow when v is estimated: a disagreement must
    # also be one that matters
    if abs(problem.m - est.value) > max(0.5 * (hi - lo), MASS_CHECK * problem.m):
        result.notes.append(f"the given m = {problem.m:g} kg disagrees with the data: with "
                            f"the measured force they give m = {est.value:.6g} kg, 95 % "
                            f"interval [{lo:.6g}, {hi:.6g}] (Wald); check the mass, or "
                            "fit it (fit_m, --fit-m)")


def _bootstrap(result: FitResult, best: Variant, problem: Problem, n_boot: int,
               seed: int) -> None:
    """Parametric bootstrap over noise with bias-corrected normal intervals."""
    rng = np.random.default_rng(seed)
    coef = best.coefficients()
    m = result.m
    paths = []
    for r in problem.records:
        v_model = np.where(r.slow, 0.0, r.v)
        a_model = predict_acceleration(r.x_smooth, v_model, m, coef, best.x_gap, best.x_upper, r.f)
        noise_a = float(np.std(r.a[r.used] - a_model[r.used])) if r.used.any() else 0.0
        paths.append((r, a_model, noise_a))
    names = [n for n, e in result.params.items() if e.identifiable and e.fixed is None]
    draws = {name: [] for name in names}
    candidates = _candidates(problem)
    for _ in range(n_boot):
        try:
            records = []
            for r, a_model, noise_a in paths:
                n = len(r.x)
                xb = r.x_smooth + r.noise_x * rng.standard_normal(n)
                ab = a_model + noise_a * rng.standard_normal(n)
                fb = r.f + r.noise_f * rng.standard_normal(n) if r.has_force else None
                vb = None if r.window != 1 else r.v + r.noise_v * rng.standard_normal(n)
                sig = check_signals(r.t, xb, ab, vb, fb, min_samples=_MIN_SAMPLES)
                records.append(prepare(sig, None if r.window == 1 else r.window))
            boot = Problem(records, problem.m, problem.fit_m)
            fitted = fit_variant(boot.design(), Variant(best.springs, best.terms,
                                                        best.fit_m),
                                 candidates, start=(best.x_gap, best.x_upper), xatol=1e-7)
        except (ValueError, np.linalg.LinAlgError):
            continue
        values = fitted.coefficients() | {"x_gap": fitted.x_gap, "x_upper": fitted.x_upper,
                                          "l": fitted.x_upper - fitted.x_gap}
        for name in names:
            draws[name].append(values[name])
    _bootstrap_intervals(result, draws)
    levels = ", ".join(f"x: {r.noise_x:.3g} m, a: {noise_a:.3g} m/s2"
                       + (f", f: {r.noise_f:.3g} N" if r.has_force else "")
                       for r, _, noise_a in paths)
    result.intervals = (f"parametric bootstrap over noise: {n_boot} refits of the fitted "
                        f"model plus noise ({levels}, estimated), velocity estimate and "
                        "edge search redone each time; normal intervals about the estimate, widened by "
                        "the refits' mean shift")
