"""The first stage of a fit, the equation error: the gap edges searched on a grid and
refined by Nelder-Mead around the exact non-negative least squares of the other
parameters (``identify.design``, ``identify.select``), then every parameter refined
jointly; the estimates with their Wald intervals and the bounds on edges no spring
shows."""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

from sweep.model import net_force, stick_mask

from .design import COLUMNS, SIGNED, regressors
from .prepare import Problem
from .result import Estimate, FitResult, wald
from .select import MIN_REGION_SAMPLES, REACH_SNR, Variant, select


#: Candidate edges of the grid search (quantiles of x).
GRID_POINTS = 49
#: Relative difference between the given mass and the data's below which no note is made.
MASS_CHECK = 5e-3
#: Chance that an edge no spring shows lies outside the bound given for it.
EDGE_MISS = 0.01


def candidates(problem: Problem) -> np.ndarray:
    return np.unique(np.quantile(problem.stacked("x"), np.linspace(0.0, 1.0, GRID_POINTS)))


def point_fit(problem: Problem) -> tuple[FitResult, Variant]:
    """Model selection, the separable fit and the joint refinement; Wald errors."""
    n_used = problem.n_used
    if n_used < 8:
        raise ValueError(f"only {n_used} sliding samples remain after excluding stick and "
                         "slow samples: fewer than the fit needs")
    design = problem.design()
    best, support = select(design, candidates(problem), problem.stacked("x"),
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
    fill_estimates(result, values, names, cov, best, problem)
    count_samples(result, problem, best)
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

    if not names:  # nothing left to fit: every term and spring was left out
        return names, np.zeros(0), np.zeros((y.size, 0)), resid(np.zeros(0))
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


def std_of(cov, names, name):
    i = names.index(name)
    return math.sqrt(max(cov[i, i], 0.0))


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


def unreached(spring, edge_name, bound, side, x_extreme):
    where = "above" if spring == 1 else "below"
    return (f"spring {spring} is not resolved by the data (the record does not enter it "
            f"by enough: fewer than {MIN_REGION_SAMPLES} sliding samples, or its force "
            f"there under {REACH_SNR:g} times the noise): its stiffness and the edge "
            f"{edge_name} are undetermined; x reaches {x_extreme:.6g} m, so if the record "
            f"never entered spring {spring}, {edge_name} lies {side} {bound:.6g} m "
            f"(allowing for the noise of x, with {1 - EDGE_MISS:.0%} confidence) and spring "
            f"{spring} {where} it; an entry whose force stays under that threshold is not "
            "ruled out, and would put the edge on the other side of this bound")


def fill_estimates(result, values, names, cov, best, problem):
    s1, s2 = best.springs
    top, bottom = edge_bounds(problem)
    x_all = np.concatenate([r.x for r in problem.records])
    for name in COLUMNS:
        if name in values:
            result.params[name] = wald(values[name], std_of(cov, names, name), name)
    # each spring's edge: estimated where the data reach the spring, else bounded
    for reached, spring, k, edge, bound, side, extreme, edge_bound in (
            (s1, 1, "k1", "x_upper", top, "above", float(x_all.max()), {"lower": top}),
            (s2, 2, "k2", "x_gap", bottom, "below", float(x_all.min()), {"upper": bottom})):
        if reached:
            result.params[edge] = wald(values[edge], std_of(cov, names, edge), edge)
        else:
            why = unreached(spring, edge, bound, side, extreme)
            result.params[k] = Estimate.undetermined(why, lower=0.0)
            result.params[edge] = Estimate.undetermined(why, **edge_bound)
    if s1 and s2:
        g = np.zeros(len(names))
        g[names.index("x_gap")], g[names.index("x_upper")] = -1.0, 1.0
        result.params["l"] = wald(values["x_upper"] - values["x_gap"],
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
        result.params["m"] = wald(values["m"], std_of(cov, names, "m"), "m")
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


def count_samples(result, problem, best):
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


def check_mass_against_data(result, problem, best):
    """With a measured force the data say what m is: compare the given one (a linear
    least squares at the fitted edges, with m as one more column)."""
    check = Problem(problem.records, problem.m, True)
    allowed = list(best.allowed) + [True]
    phi = regressors(check.stacked("x"), check.columns(), best.x_gap, best.x_upper)[:, allowed]
    y = check.lhs()
    theta, *_ = np.linalg.lstsq(phi, y, rcond=None)
    r = phi @ theta - y
    cov = np.linalg.pinv(phi.T @ phi) * (float(r @ r) / max(len(y) - phi.shape[1], 1))
    est = wald(float(theta[-1]), math.sqrt(max(cov[-1, -1], 0.0)), "m")
    lo, hi = est.ci95
    # the Wald interval alone is too narrow when v is estimated: a disagreement must
    # also be one that matters
    if abs(problem.m - est.value) > max(0.5 * (hi - lo), MASS_CHECK * problem.m):
        result.notes.append(f"the given m = {problem.m:g} kg disagrees with the data: with "
                            f"the measured force they give m = {est.value:.6g} kg, 95 % "
                            f"interval [{lo:.6g}, {hi:.6g}] (Wald); check the mass, or "
                            "fit it (fit_m, --fit-m)")
