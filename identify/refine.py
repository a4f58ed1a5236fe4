"""The final estimate: the output error refines the equation error's fit, and decides
again on its own criterion which springs and which of c, ffmax and a constant force the
model holds (``docs/identification.md``, "Output error: the final estimate")."""

from __future__ import annotations

import math

import numpy as np

from . import output_error as oe
from .equation_error import candidates, edge_bounds, unreached
from .prepare import Problem
from .result import Estimate, FitResult, wald
from .select import Variant, fit_variant

#: A refit without a spring the output error found weak is kept when it follows x to
#: within this factor of the fit with it.
SAME_FIT = 1.01
#: The two stages disagree on a parameter when their estimates lie more than this many
#: standard errors of their difference apart.
DISAGREE = 3.0
#: A term the output error's BIC would leave out is kept when leaving it out moves
#: another estimate by more than this many of its standard errors.
MOVED = 3.0


def refine(result: FitResult, problem: Problem, signals) -> oe.OutputErrorFit | None:
    """Refine by output error from the equation-error result; the refined estimates
    and their Wald intervals replace the equation error's where it follows the data."""
    try:
        fitted = _fit_output_error(result, problem, signals)
        if not fitted.accepted:
            fitted = _springs_by_output_error(result, problem, signals, fitted)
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
        held, smaller = {}, []
        if fitted.accepted:
            fitted, smaller = _terms_dropped_by_output_error(result, signals, problem,
                                                             fitted)
            fitted, held, added = _terms_by_output_error(result, problem, signals, fitted)
            smaller += added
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
    result.follows_data, result.why_not_following = fitted.accepted, fitted.why
    if not fitted.accepted:
        result.notes.append(f"output error not used ({fitted.why}): the estimates are "
                            "the equation error's")
        return None
    result.equation_error = dict(result.params) | held
    sd = oe.edge_covariance(fitted)
    for name in sd:
        result.params[name] = wald(fitted.values[name], sd[name], name)
        result.params[name].wald_stderr = sd[name]
        if result.model_selection.get(name, {}).get("kept"):
            # held for the other estimates' sake, not supported: its interval reaches 0,
            # for it is kept exactly when its estimate happens to lie far from 0
            lo, hi = result.params[name].ci95
            result.params[name].ci95 = (min(lo, 0.0), max(hi, 0.0))
    for fit in smaller:
        _widened(result.params, fit)
    if problem.fit_m:
        result.m = fitted.values["m"]
    result.estimator = "output error"
    result.intervals = ("Wald, from the Jacobian of the output error (simulated minus "
                        "measured x and a, each weighted by the noise each shows apart "
                        "from the model)")
    result.notes.extend(_disagreements(result.equation_error, result.params, fitted))
    return fitted


def _disagreements(before: dict[str, Estimate], after: dict[str, Estimate],
                   fitted: oe.OutputErrorFit) -> list[str]:
    """A note for each parameter on which the two stages disagree beyond DISAGREE
    standard errors of their difference, saying which is reported and why."""
    notes = []
    for name, new in after.items():
        old = before.get(name)
        if old is None or not (old.identifiable and new.identifiable):
            continue
        spread = math.hypot(old.stderr, new.stderr)
        if abs(new.value - old.value) > DISAGREE * spread:
            notes.append(
                f"{name}: the equation error put it at {old.value:.6g} ± {old.stderr:.2g}, "
                f"the output error at {new.value:.6g} ± {new.stderr:.2g}; the output "
                "error's is reported: its simulation follows x and a to their measured "
                f"noise (x to {fitted.rms_x / fitted.noise_x:.3g} times it), while the "
                "equation error's regressors carry the noise of x and v")
    return notes


LABELS = {"c": "viscous damping", "ffmax": "dry friction", "f_bias": "a constant force"}


def _fit(signals, problem: Problem, start: dict[str, float], free: list[str],
         used_a=None) -> oe.OutputErrorFit:
    """The output error from ``start`` with the names ``free`` adjusted, each record with
    its velocity filter's window and the samples of a ``used_a`` (by default the
    equation error's)."""
    return oe.fit(signals, start, free, [r.window for r in problem.records],
                  used_a or [r.used for r in problem.records])


def _fit_if_it_follows(signals, problem: Problem, start: dict[str, float],
                       free: list[str], used_a=None) -> oe.OutputErrorFit | None:
    """``_fit``, or None where it fails or does not follow the data."""
    try:
        again = _fit(signals, problem, start, free, used_a)
    except (ValueError, np.linalg.LinAlgError):
        return None
    return again if again.accepted else None


def _refit(signals, problem: Problem, fitted: oe.OutputErrorFit, free: list[str],
           changed: dict[str, float]) -> oe.OutputErrorFit | None:
    """The output error again from ``fitted``'s estimate with the values ``changed`` and
    the names ``free`` adjusted, on its samples of a; None where it fails or does not
    follow the data."""
    start = {n: v for n, v in fitted.values.items() if n != "l"} | changed
    return _fit_if_it_follows(signals, problem, start, free, fitted.used_a)


def _terms_dropped_by_output_error(result: FitResult, signals, problem: Problem,
                                   fitted: oe.OutputErrorFit):
    """Each of c, ffmax and f_bias that the equation error kept, judged on the output
    error's criterion: where its squared Wald statistic (the covariance with a measured
    force's share) is below BIC's price ln n, the fit is redone without it, and it is
    left out where that fit follows the data, unless leaving it out moves another
    estimate by more than ``MOVED`` of the standard errors the smaller model would have
    (linearised): it is then kept, and the smaller fit returned beside the final one
    (``_widened``).  Returns the final fit and the smaller fits."""
    price = math.log(max(fitted.n_residuals, 2))
    smaller = []
    for name in [n for n in LABELS if n in fitted.names]:
        i, cov = fitted.names.index(name), fitted.covariance
        value, var = fitted.values[name], cov[i, i]
        if not (var > 0.0 and value * value / var < price):
            continue
        moved = [k for j, k in enumerate(fitted.names) if j != i and abs(
            cov[j, i] / var * value) > MOVED * math.sqrt(max(cov[j, j] - cov[j, i] ** 2 / var,
                                                           1e-300))]
        without = _refit(signals, problem, fitted, [n for n in fitted.names if n != name],
                         {name: 0.0})
        if without is None:
            continue
        z2 = value * value / var
        result.model_selection[name] = {"supported": False, "delta_bic": z2 - price,
                                        "decided_by": "output error"}
        result.notes = [n for n in result.notes if not n.startswith(f"{LABELS[name]} is")]
        if moved:
            result.model_selection[name]["kept"] = True
            result.notes.append(_kept_note(name, moved))
            smaller.append(without)
            continue
        result.params[name] = Estimate.fixed_at(0.0, "not supported by the output error")
        result.notes.append(
            f"{LABELS[name]} is not supported by the output error (BIC on its likelihood "
            f"lower without it by {price - z2:.3g}), though the equation error kept it: "
            "left out")
        fitted = without
    return fitted, smaller


def _kept_note(name: str, moved: list[str]) -> str:
    return (f"{LABELS[name]} is not supported by the output error's BIC ({name} is not "
            "needed to explain the data), but it is kept in the fit: without it "
            f"{', '.join(moved)} would move by more than {MOVED:g} of the standard errors "
            f"reported, so its interval reaches 0 and every other interval also holds "
            f"the fit without {name}")


def _widened(params: dict[str, Estimate], smaller: oe.OutputErrorFit) -> None:
    """Each interval widened to hold the smaller fit's, for a term kept only because
    leaving it out moves the others: it is kept exactly when its estimate happens to lie
    far from 0, and the others then lean with it; where the term does not act, the
    smaller fit's intervals are the ones that hold the truth."""
    for name, sd in oe.edge_covariance(smaller).items():
        est = params.get(name)
        if est is None or not est.identifiable or name in LABELS:
            continue
        lo, hi = wald(smaller.values[name], sd, name).ci95
        est.ci95 = (min(est.ci95[0], lo), max(est.ci95[1], hi))


def _terms_by_output_error(result: FitResult, problem: Problem, signals,
                           fitted: oe.OutputErrorFit):
    """Each of c, ffmax and f_bias that the equation error left out is tried in the
    output error, the final criterion: it is kept where BIC on the output error's
    likelihood (its residual weighted by the measured noise; the gain taken no larger
    than the term's squared Wald statistic, whose covariance holds a measured force's
    noise) favours it, or where leaving it out would move another parameter by more
    than ``MOVED`` of that parameter's standard errors (the smaller model's intervals
    would then not hold the truth: a small damping left out pulls the friction).  A term
    whose linearised step (``output_error.score``) gains less than half the price and
    moves nothing by half of ``MOVED`` is not refitted.  Returns the final fit and the
    equation error's estimates of the terms it adds, and the smaller fits of the terms
    kept only for the others' sake (``_widened``)."""
    price = math.log(max(fitted.n_residuals, 2))
    held, smaller = {}, []
    for name, label in LABELS.items():
        est = result.params.get(name)
        if est is None or not est.fixed:
            continue
        # a refit only where the linearised step from this fit leaves the question open
        fall, steps = oe.score(fitted, name, _small_start(name, problem),
                               signed=name == "f_bias")
        if fall < price / 2.0 and all(abs(steps[k]) < MOVED / 2.0 * fitted.stderr[k]
                                      for k in fitted.names):
            continue
        # from the output error's own estimate: only the new term has far to go
        with_it = _refit(signals, problem, fitted, [*fitted.names, name],
                         {name: _small_start(name, problem)})
        if with_it is None:
            continue
        # a measured noisy force drives errors the white weights of chi2 do not hold:
        # the gain is taken no larger than the term's Wald statistic, which does
        wald_z2 = (with_it.values[name] / with_it.stderr[name]) ** 2 if (
            with_it.stderr[name] > 0.0) else math.inf
        gain = min(fitted.chi2 - with_it.chi2, wald_z2)
        # in the standard errors the smaller model would report
        moved = [k for k in fitted.names if k in with_it.stderr and abs(
            with_it.values[k] - fitted.values[k]) > MOVED * fitted.stderr[k]]
        if gain > price:
            note = (f"{label} is supported by the output error (BIC on its likelihood lower "
                    f"with it by {gain - price:.3g}), though the equation error left it out")
            result.model_selection[name] = {"supported": True, "delta_bic": gain - price,
                                            "decided_by": "output error"}
        elif moved:
            note = _kept_note(name, moved)
            result.model_selection[name] |= {"kept": True}
            smaller.append(fitted)
        if gain > price or moved:
            result.notes = [n for n in result.notes if not n.startswith(f"{label} is not")]
            result.notes.append(note)
            # identifiable now: the output error fits it (its interval comes below)
            held[name], result.params[name] = est, Estimate(with_it.values[name])
            fitted = with_it
    return fitted, held, smaller


def _springs_by_output_error(result: FitResult, problem: Problem, signals,
                             fitted: oe.OutputErrorFit) -> oe.OutputErrorFit:
    """Springs the equation error's reach rule left out, tried in the output error where
    the model without them does not follow the data.

    The reach rule holds a spring's force against the equation error's noise, inflated
    by the velocity filter's correlation; a record that enters a soft spring shallowly
    but often can fall under it while the simulation, which integrates that force over
    every entry, cannot follow x without the spring.  Each structure that adds missing
    springs is fitted by the equation error (its start) and then by output error, with
    the constant force left out (it may have stood in for the spring; the final
    criterion tries it again).  The one that follows the data with the lowest BIC on the
    output error's likelihood is kept; if none does, nothing changes."""
    params = result.params
    have = (params["k1"].identifiable, params["k2"].identifiable)
    if all(have):
        return fitted
    design, grid = problem.design(), candidates(problem)
    terms = tuple(params[n].identifiable and not params[n].fixed for n in ("c", "ffmax"))
    price = math.log(max(fitted.n_residuals, 2))
    best, best_springs, best_bic = None, None, math.inf
    # one spring more before both: a second is tried only where one does not suffice
    for springs in ((False, True), (True, False), (True, True)):
        if springs == have or any(h and not s for h, s in zip(have, springs)) or (
                best is not None and all(springs)):
            continue
        variant = fit_variant(design, Variant(springs, terms + (False,), problem.fit_m),
                              grid)
        start, free = _start_of(variant, result)
        trial = _fit_if_it_follows(signals, problem, start, free)
        if trial is not None and trial.chi2 + price * len(free) < best_bic:
            best, best_springs, best_bic = trial, springs, trial.chi2 + price * len(free)
    if best is None:
        return fitted
    for spring, (k, edge) in zip((1, 2), (("k1", "x_upper"), ("k2", "x_gap"))):
        if best_springs[spring - 1] and not have[spring - 1]:
            params[k], params[edge] = Estimate(best.values[k]), Estimate(best.values[edge])
            result.notes = [n for n in result.notes if not n.startswith(f"{k}: ")]
            result.notes.append(
                f"spring {spring} is resolved by the output error, though its force fell "
                "under the equation error's reach rule: without it the simulated model "
                f"follows x to {fitted.rms_x / fitted.noise_x:.3g} times its noise, with "
                f"it to {best.rms_x / best.noise_x:.3g} times")
    if all(best_springs):
        params["l"] = Estimate(best.values["x_upper"] - best.values["x_gap"])
    if params["f_bias"].identifiable:
        params["f_bias"] = Estimate.fixed_at(0.0, "left out with the springs tried again")
        result.model_selection["f_bias"] = {
            "supported": False, "delta_bic": math.nan, "decided_by": "output error",
            "reason": "it stood in for a spring the equation error left out"}
        result.notes = [n for n in result.notes if not n.startswith("a constant force")]
    return best


def _start_of(variant: Variant, result: FitResult) -> tuple[dict[str, float], list[str]]:
    """An equation-error variant's fit as the output error's start, and the names to
    adjust (edges of springs it leaves out at the bounds the data give)."""
    coef = variant.coefficients()
    start = {"m": result.m} | {n: float(coef[n]) for n in ("k1", "k2", "c", "ffmax")}
    start["f_bias"] = 0.0
    s1, s2 = variant.springs
    start["x_upper"] = variant.x_upper if s1 else result.params["x_upper"].lower_bound
    start["x_gap"] = variant.x_gap if s2 else result.params["x_gap"].upper_bound
    free = [n for n, on in (("k1", s1), ("k2", s2), ("c", variant.terms[0]),
                            ("ffmax", variant.terms[1]), ("m", variant.fit_m)) if on]
    free += ["x_gap", "l"] if s1 and s2 else ["x_gap"] if s2 else ["x_upper"]
    return start, free


def _small_start(name: str, problem: Problem) -> float:
    """A start just inside the bound of a term the equation error held at 0: a thousandth
    of the data's force scale m rms(a) [N] (over their speed scale rms(v) for c)."""
    a, v = problem.stacked("a"), problem.stacked("v")
    force = 1e-3 * problem.m * math.sqrt(float(np.mean(a * a)))
    return force / max(math.sqrt(float(np.mean(v * v))), 1e-300) if name == "c" else force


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
    return _fit(signals, problem, *oe.start_from(result))


def _drop_spring(result: FitResult, problem: Problem, spring: int) -> None:
    """Mark spring 1 or 2 as not resolved, with the bound the data give its edge."""
    top, bottom = edge_bounds(problem)
    x_all = np.concatenate([r.x for r in problem.records])
    k, edge = ("k1", "x_upper") if spring == 1 else ("k2", "x_gap")
    bound, side = (top, "above") if spring == 1 else (bottom, "below")
    why = unreached(spring, edge, bound, side,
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
