"""Fit k1, k2, l, c, ffmax and the gap's position to x-a data (``docs/design.md``,
"Identification").

Method: separable least squares.  With both gap edges fixed, m a is linear in k1, k2,
c and ffmax (``identify.design``); that inner problem is solved exactly with
non-negativity, and the two edges are searched outside it (a grid, then Nelder-Mead on
the profile).  Which springs the data reach, and whether viscous damping and dry
friction are supported, is decided by BIC (``identify.select``).  All identifiable
parameters are then refined jointly by ``scipy.optimize.least_squares``.

Samples excluded from the residual: stick samples (v = 0) and samples whose |v| is
below three times the noise of the velocity, where friction is undetermined; with v
estimated from x also half a filter window around each zero of v (the filter smooths
the kink friction puts there) and at each end of the record.

Intervals: by default a parametric bootstrap over noise (the fitted model along the
observed motion plus noise at the estimated levels, refitted with the velocity
estimate and the edge search each time), because Wald intervals from the Jacobian alone
understate the errors when the regressors come from an estimated v and breakpoints are
in play; ``intervals="wald"`` gives those for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from sweep.model import net_force, stick_mask

from .data import Signals, check_signals
from .derivative import estimate_velocity, noise_level
from .design import COLUMNS, Design, regressors
from .result import Estimate, FitResult
from .select import Variant, fit_variant, select

#: Candidate edges of the grid search (quantiles of x).
GRID_POINTS = 49
INTERVALS = ("bootstrap", "wald")
DEFAULT_BOOT = 100
_Z95 = float(stats.norm.ppf(0.975))


@dataclass
class Prepared:
    """Signals ready for the regression: the samples used and how v was obtained."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    y: np.ndarray  # m a [N]
    used: np.ndarray
    stick: np.ndarray
    velocity: str
    window: int  # filter window [samples]; 1 when v was given
    noise_x: float
    noise_v: float
    m: float
    x_smooth: np.ndarray  # x through the velocity filter (the bootstrap's noise-free path)

    def design(self) -> Design:
        return Design(self.x[self.used], self.v[self.used], self.y[self.used])


def prepare(sig: Signals, m: float, window: int | None = None) -> Prepared:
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
    stick = (v == 0.0) | (np.abs(v) <= 3.0 * noise_v)
    # x itself is used raw: smoothing it by the velocity filter biases it at the kinks
    return Prepared(sig.t, sig.x, v, m * sig.a, ~stick & ~excluded, stick, velocity,
                    window, noise_x, noise_v, m, x_smooth)


def fit(t, x, a, v=None, m: float = 1.0, *, intervals: str = "bootstrap",
        n_boot: int = DEFAULT_BOOT, seed: int = 0, output_error: bool = False) -> FitResult:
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
        Mass [kg], > 0 (known).
    intervals : {"bootstrap", "wald"}
        ``bootstrap`` (default): parametric bootstrap over noise, ``n_boot`` refits;
        standard errors are the bootstrap's, intervals the bias-corrected normal ones
        (2 estimate - mean of refits +- 1.96 sd).  ``wald``: from the Jacobian of the
        joint fit alone (fast; understates the errors when v is estimated).
    n_boot, seed : int
        Bootstrap refits and the seed of their noise.
    output_error : bool
        Also refine by output error: simulate the fitted model and match x(t)
        (``identify.output_error``); the result then carries those estimates.

    Returns
    -------
    FitResult
        Estimates with standard errors and 95 % intervals for k1 [N/m], k2 [N/m],
        l [m], c [N s/m], ffmax [N] and x_gap [m] (the gap's lower edge; the paper puts
        it at 0), NaN with a reason where the data cannot determine a parameter; the
        residual RMS of a, the fraction of variance explained, the samples used per
        region, the model selection and notes.
    """
    m = _check_mass(m)
    if intervals not in INTERVALS:
        raise ValueError(f"intervals must be one of {INTERVALS}, got {intervals!r}")
    if intervals == "bootstrap" and (isinstance(n_boot, bool) or not isinstance(n_boot, int)
                                     or n_boot < 20):
        raise ValueError(f"n_boot must be a whole number >= 20, got {n_boot!r}")
    sig = check_signals(t, x, a, v, min_samples=16)
    prep = prepare(sig, m)
    result, best = point_fit(prep)
    if intervals == "bootstrap":
        _bootstrap(result, best, prep, n_boot, seed)
    if output_error:
        from .output_error import refine

        refine(result, sig)
    return result


def _check_mass(m) -> float:
    try:
        m = float(m)
    except (TypeError, ValueError):
        raise ValueError(f"m must be a number > 0 [kg], got {m!r}") from None
    if not math.isfinite(m) or m <= 0:
        raise ValueError(f"m must be a finite number > 0 [kg], got {m}")
    return m


def _candidates(prep: Prepared) -> np.ndarray:
    return np.unique(np.quantile(prep.x[prep.used], np.linspace(0.0, 1.0, GRID_POINTS)))


def point_fit(prep: Prepared) -> tuple[FitResult, Variant]:
    """Model selection, the separable fit and the joint refinement; Wald errors."""
    n_used = int(prep.used.sum())
    if n_used < 8:
        raise ValueError(f"only {n_used} sliding samples remain after excluding stick and "
                         "slow samples: fewer than the fit needs")
    design = prep.design()
    best, support = select(design, _candidates(prep))
    names, p, J, r = joint_refine(prep, best)
    sse = float(r @ r)
    cov = np.linalg.pinv(J.T @ J) * (sse / max(n_used - len(p), 1))
    result = FitResult(m=prep.m, velocity=prep.velocity, v_used=prep.v, used=prep.used)
    y = prep.y[prep.used]
    result.rms_a = math.sqrt(sse / n_used) / prep.m
    result.r2 = 1.0 - sse / float(np.sum((y - y.mean()) ** 2))
    result.model_selection = support
    _fill_estimates(result, dict(zip(names, p)), names, cov, best, prep)
    _count_samples(result, prep, dict(zip(names, p)))
    result.intervals = "Wald, from the Jacobian of the joint least squares"
    best.lo = dict(zip(names, p)).get("lo", best.lo)
    best.hi = dict(zip(names, p)).get("hi", best.hi)
    return result, best


def joint_refine(prep: Prepared, best: Variant):
    """Refine every fitted parameter jointly; returns (names, values, Jacobian, residuals)."""
    s1, s2 = best.springs
    names = [c for c, ok in zip(COLUMNS, best.allowed) if ok]
    names += (["lo"] if s2 else []) + (["hi"] if s1 else [])
    x, v, y = prep.x[prep.used], prep.v[prep.used], prep.y[prep.used]

    def unpack(p):
        d = dict(zip(names, p))
        return d, d.get("lo", -np.inf), d.get("hi", np.inf)

    def resid(p):
        d, lo, hi = unpack(p)
        return regressors(x, v, lo, hi) @ np.array([d.get(c, 0.0) for c in COLUMNS]) - y

    def jac(p):
        d, lo, hi = unpack(p)
        phi = regressors(x, v, lo, hi)
        cols = [phi[:, COLUMNS.index(c)] for c in names if c in COLUMNS]
        if "lo" in names:
            cols.append(d["k2"] * (x < lo))
        if "hi" in names:
            cols.append(d["k1"] * (x > hi))
        return np.column_stack(cols)

    coef = dict(zip(COLUMNS, best.theta))
    lower = np.array([0.0 if c in COLUMNS else -np.inf for c in names])
    p0 = np.maximum(np.array([coef[c] for c in names if c in COLUMNS] +
                             ([best.lo] if s2 else []) + ([best.hi] if s1 else [])), lower)
    res = optimize.least_squares(resid, p0, jac=jac, bounds=(lower, np.inf), method="trf",
                                 x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    r0 = resid(p0)
    p = res.x if res.fun @ res.fun <= r0 @ r0 else p0
    return names, p, jac(p), resid(p)


def _std(cov, names, name):
    i = names.index(name)
    return math.sqrt(max(cov[i, i], 0.0))


def _wald(value, sd):
    return Estimate(value, sd, (value - _Z95 * sd, value + _Z95 * sd))


def _fill_estimates(result, values, names, cov, best, prep):
    s1, s2 = best.springs
    x_used = prep.x[prep.used]
    for name in COLUMNS:
        if name in values:
            result.params[name] = _wald(values[name], _std(cov, names, name))
    for name, on in (("c", best.terms[0]), ("ffmax", best.terms[1])):
        if not on:
            result.params[name] = Estimate.unidentifiable(f"{name} was not fitted")
    if not s1:
        result.params["k1"] = Estimate.unidentifiable(
            f"the motion never reached spring 1, or too few usable samples lie in it (the "
            f"samples used stay below x = {x_used.max():.6g} m): k1 and the gap's upper "
            "edge, so l, are undetermined")
    if not s2:
        result.params["k2"] = Estimate.unidentifiable(
            f"the motion never reached spring 2, or too few usable samples lie in it (the "
            f"samples used stay above x = {x_used.min():.6g} m): k2 and the gap's lower "
            "edge x_gap, so l, are undetermined")
    result.params["x_gap"] = (_wald(values["lo"], _std(cov, names, "lo")) if s2 else
                              Estimate.unidentifiable(result.params["k2"].reason))
    if s1 and s2:
        g = np.zeros(len(names))
        g[names.index("lo")], g[names.index("hi")] = -1.0, 1.0
        result.params["l"] = _wald(values["hi"] - values["lo"],
                                   math.sqrt(max(g @ cov @ g, 0.0)))
    else:
        result.params["l"] = Estimate.unidentifiable(
            result.params["k1" if not s1 else "k2"].reason)
    for name, sel in result.model_selection.items():
        label = "viscous damping" if name == "c" else "dry friction"
        verdict = "supported" if sel["supported"] else "not supported"
        result.notes.append(f"{label} is {verdict} by the data (BIC without it "
                            f"{'higher' if sel['supported'] else 'lower'} by "
                            f"{abs(sel['delta_bic']):.3g})"
                            + ("" if sel["supported"] else f": {name} is not needed"))
    for name, est in result.params.items():
        if not est.identifiable and name in ("k1", "k2"):
            result.notes.append(f"{name}: {est.reason}")


def _count_samples(result, prep, values):
    lo, hi = values.get("lo", -np.inf), values.get("hi", np.inf)
    x = prep.x
    regions = {"spring_1": x > hi, "gap": (x >= lo) & (x <= hi), "spring_2": x < lo}
    result.samples = {
        "total": int(len(x)),
        "used": int(prep.used.sum()),
        "excluded_stick_or_slow": int(prep.stick.sum()),
        "excluded_near_turns_and_ends": int((~prep.used & ~prep.stick).sum()),
    } | {f"used_{k}": int((mask & prep.used).sum()) for k, mask in regions.items()}


def predict_acceleration(x, v, m, k1, k2, lo, hi, c, ffmax):
    """a [m/s^2] of the model along (x, v) with the stick rule (where v = 0 and
    |Fs| <= ffmax the mass sticks: a = 0), from ``sweep.model``'s force law with the gap
    [lo, hi] moved to [0, l].  An infinite edge means that spring is absent."""
    x = np.asarray(x, float)
    v = np.asarray(v, float)
    lo_eff = lo if math.isfinite(lo) else (hi if math.isfinite(hi) else 0.0)
    hi_eff = hi if math.isfinite(hi) else lo_eff
    springs = (k1 if math.isfinite(hi) else 0.0, k2 if math.isfinite(lo) else 0.0,
               hi_eff - lo_eff)
    force = net_force(x - lo_eff, v, *springs, c, ffmax)
    stuck = (v == 0.0) & stick_mask(net_force(x - lo_eff, 0.0, *springs, 0.0, 0.0), ffmax)
    return np.where(stuck, 0.0, force / m)


def _bootstrap(result: FitResult, best: Variant, prep: Prepared, n_boot: int,
               seed: int) -> None:
    """Parametric bootstrap over noise with bias-corrected normal intervals."""
    rng = np.random.default_rng(seed)
    coef = {name: (result.params[name].value if result.params[name].identifiable else 0.0)
            for name in COLUMNS}
    base = prep.x_smooth
    a_model = predict_acceleration(base, prep.v, prep.m, coef["k1"], coef["k2"], best.lo,
                                   best.hi, coef["c"], coef["ffmax"])
    noise_a = float(np.std(prep.y[prep.used] / prep.m - a_model[prep.used]))
    names = [n for n, e in result.params.items() if e.identifiable]
    draws = {name: [] for name in names}
    candidates = _candidates(prep)
    for _ in range(n_boot):
        xb = base + prep.noise_x * rng.standard_normal(len(prep.x))
        ab = a_model + noise_a * rng.standard_normal(len(prep.x))
        vb = None if prep.window != 1 else prep.v + prep.noise_v * rng.standard_normal(
            len(prep.x))
        try:
            pb = prepare(check_signals(prep.t, xb, ab, vb, min_samples=16), prep.m,
                         window=None if prep.window == 1 else prep.window)
            vb_fit = fit_variant(pb.design(), Variant(best.springs, best.terms), candidates,
                                 start=(best.lo, best.hi), xatol=1e-7)
        except (ValueError, np.linalg.LinAlgError):
            continue
        values = dict(zip(COLUMNS, vb_fit.theta)) | {"x_gap": vb_fit.lo,
                                                     "l": vb_fit.hi - vb_fit.lo}
        for name in names:
            draws[name].append(values[name])
    for name in names:
        d = np.asarray(draws[name], float)
        d = d[np.isfinite(d)]
        if d.size < 20:
            continue
        est = result.params[name]
        sd = float(np.std(d, ddof=1))
        centre = 2.0 * est.value - float(np.mean(d))
        est.wald_stderr, est.stderr = est.stderr, sd
        est.ci95 = (centre - _Z95 * sd, centre + _Z95 * sd)
    result.intervals = (f"parametric bootstrap over noise: {n_boot} refits of the fitted "
                        f"model plus noise (x: {prep.noise_x:.3g} m, a: {noise_a:.3g} m/s2, "
                        "estimated), velocity estimate and edge search redone each time; "
                        "bias-corrected normal intervals")
