"""Which model the data support: the springs reached, viscous damping, dry friction and
a constant force.

Each candidate structure is fitted by the separable least squares (edges searched, the
linear coefficients exact).  A spring counts only where the data resolve it
(``spring_resolved``); among the structures left the Bayesian information criterion
BIC = n ln(SSE / n) + p ln n decides, with the SSE floored at the rounding level of the
data so that noise-free records are not decided by rounding ("model only what a scene
needs").  Then each of c, ffmax and f_bias is kept only where BIC supports it and it
lowers the SSE by more than that rounding level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from .design import COLUMNS, Design

#: Fewest samples in a region for it to count (a spring's, or the gap's per direction).
MIN_REGION_SAMPLES = 10
#: A spring is resolved when the force it adds over the samples inside it, as a root sum
#: of squares sqrt(sum (k (x - edge))^2), is at least this many times the residual noise
#: of the force per sample.
REACH_SNR = 8.0
#: Relative accuracy of noise-free data (a simulator's output, rounding): residuals per
#: sample below this fraction of rms(y) are not evidence for a term.
ROUNDING = 1e-7
#: The optional terms, in the order of their columns.
TERMS = ("c", "ffmax", "f_bias")


@dataclass
class Variant:
    """One model structure and its least-squares fit."""

    springs: tuple[bool, bool]  # spring 1 (x > x_upper), spring 2 (x < x_gap)
    terms: tuple[bool, bool, bool] = (True, True, False)  # c, ffmax, f_bias
    fit_m: bool = False
    x_gap: float = -math.inf
    x_upper: float = math.inf
    theta: np.ndarray = field(default_factory=lambda: np.zeros(len(COLUMNS)))
    sse: float = math.inf
    n: int = 0

    @property
    def allowed(self) -> tuple[bool, ...]:
        return self.springs + self.terms + ((True,) if self.fit_m else ())

    @property
    def n_params(self) -> int:
        return sum(self.allowed) + int(self.springs[0]) + int(self.springs[1])

    def bic(self, floor: float) -> float:
        sse = max(self.sse, floor)
        return self.n * math.log(sse / self.n) + self.n_params * math.log(self.n)

    def coefficients(self) -> dict[str, float]:
        """The linear coefficients by name (0 for columns not fitted)."""
        return dict(zip(COLUMNS, self.theta)) | ({} if self.fit_m else {"m": math.nan})

    def with_terms(self, terms) -> "Variant":
        return Variant(self.springs, tuple(terms), self.fit_m)


def sse_floor(design: Design) -> float:
    """SSE below which differences are rounding: n (ROUNDING rms(y))^2."""
    return design.yy * ROUNDING**2


def fit_variant(design: Design, variant: Variant, candidates: np.ndarray,
                start: tuple[float, float] | None = None, xatol: float = 1e-10) -> Variant:
    """Least squares of one structure: a grid over the candidate edges (or ``start``),
    refined by Nelder-Mead (two edges) or a bounded scalar search (one edge) to
    ``xatol`` relative to the range of x."""
    s1, s2 = variant.springs
    allowed = variant.allowed
    spacing = float(np.min(np.diff(candidates))) if len(candidates) > 1 else 1.0
    scale = float(candidates[-1] - candidates[0]) or 1.0
    if s1 and s2:
        if start is None:
            i, j = np.triu_indices(len(candidates))
            k = int(np.argmin(design.sse(candidates[i], candidates[j], allowed)))
            start = (candidates[i[k]], candidates[j[k]])
        x_gap, x_upper = design.minimize_edges(start, spacing, allowed, xatol * scale)
    elif s1 or s2:
        def profile1(e):
            return design.solve(-np.inf, e, allowed)[1] if s1 else \
                design.solve(e, np.inf, allowed)[1]

        if start is None or not math.isfinite(start[0 if s2 else 1]):
            values = (design.sse(-np.inf, candidates, allowed) if s1 else
                      design.sse(candidates, np.inf, allowed))
            e0 = candidates[int(np.argmin(values))]
        else:
            e0 = start[1] if s1 else start[0]
        res = optimize.minimize_scalar(profile1, bounds=(e0 - spacing, e0 + spacing),
                                       method="bounded",
                                       options={"xatol": xatol * scale})
        e = res.x if res.fun <= profile1(e0) else e0
        x_gap, x_upper = (-np.inf, e) if s1 else (e, np.inf)
    else:
        x_gap, x_upper = -np.inf, np.inf
    theta, sse = design.solve(x_gap, x_upper, allowed)
    variant.x_gap, variant.x_upper, variant.theta, variant.sse = x_gap, x_upper, theta, float(sse)
    variant.n = design.n
    return variant


def noise_of(variant: Variant, design: Design) -> float:
    """Residual noise of the force per sample [N], floored at the rounding level."""
    return math.sqrt(max(variant.sse, sse_floor(design)) / design.n)


def spring_force_rss(design: Design, variant: Variant, spring: int) -> tuple[float, int]:
    """sqrt(sum (k (x - edge))^2) [N] over the samples inside spring 1 (0) or 2 (1) at
    the variant's fit, and how many samples that is."""
    xs = design.x_sorted + design.shift
    if spring == 0:
        depth = xs[xs > variant.x_upper] - variant.x_upper
    else:
        depth = variant.x_gap - xs[xs < variant.x_gap]
    return float(variant.theta[spring] * math.sqrt(float(depth @ depth))), int(depth.size)


def spring_resolved(design: Design, variant: Variant, spring: int) -> bool:
    """The reach rule: at least MIN_REGION_SAMPLES samples inside the spring, whose
    force there is resolved at REACH_SNR times the residual noise.

    With v estimated by a filter of w samples the residuals are correlated over about
    w samples, so a sum over the spring's samples holds about w times fewer independent
    errors than samples: the noise it is held against is sqrt(w) times the noise per
    sample (``design.correlation`` = w; 1 when v is given).
    """
    rss, count = spring_force_rss(design, variant, spring)
    noise = noise_of(variant, design) * math.sqrt(design.correlation)
    return count >= MIN_REGION_SAMPLES and rss >= REACH_SNR * noise


def admissible(design: Design, variant: Variant) -> bool:
    """Every spring of the structure is resolved by the data."""
    return all(spring_resolved(design, variant, j) for j in (0, 1) if variant.springs[j])


def bias_separable(x, v, variant: Variant) -> str | None:
    """None when the samples separate a constant force from the edges (sliding in the
    gap in both directions, MIN_REGION_SAMPLES each), else why not."""
    in_gap = (x >= variant.x_gap) & (x <= variant.x_upper)
    up, down = int(np.sum(in_gap & (v > 0))), int(np.sum(in_gap & (v < 0)))
    if min(up, down) >= MIN_REGION_SAMPLES:
        return None
    return (f"a constant force is not separable from the gap's edges here: in a spring it "
            f"is the same as moving the edge, and the record slides in the gap in too few "
            f"samples ({up} moving up, {down} moving down; {MIN_REGION_SAMPLES} each needed)")


def select(design: Design, candidates: np.ndarray, x, v, fit_m: bool = False):
    """The spring structure with the lowest BIC among those whose springs are resolved,
    then which of c, ffmax and f_bias are supported.  Returns (best variant, support,
    the rejected structures' reasons)."""
    floor = sse_floor(design)
    fitted = []
    for springs in ((True, True), (False, True), (True, False), (False, False)):
        var = fit_variant(design, Variant(springs, fit_m=fit_m), candidates)
        if admissible(design, var):
            fitted.append(var)
    best = min(fitted, key=lambda var: var.bic(floor))

    def refit(terms, start_from=best):
        return fit_variant(design, best.with_terms(terms), candidates,
                           (start_from.x_gap, start_from.x_upper) if any(best.springs) else None)

    def pair(without_terms, with_terms):
        """Both fits, each also started from the other's edges, so that the comparison
        is of the terms and not of where the edge search happened to stop."""
        a, b = refit(without_terms), refit(with_terms)
        a2, b2 = refit(without_terms, b), refit(with_terms, a)
        return min(a, a2, key=lambda v: v.sse), min(b, b2, key=lambda v: v.sse)

    def gain(without, with_it):
        """BIC's verdict, and a term must also lower the SSE by more than rounding."""
        delta = without.bic(floor) - with_it.bic(floor)
        return delta, bool(delta > 0 and without.sse - with_it.sse > floor)

    support = {}
    why_not = bias_separable(x, v, best)
    if why_not is None:
        unbiased, biased = pair(best.terms, (True, True, True))
        delta, kept = gain(unbiased, biased)
        # the biased fit may trade the bias against the edges (a gap closed up): it
        # must still slide in its own gap to be separable
        traded = bias_separable(x, v, biased)
        support["f_bias"] = {"supported": False, "delta_bic": float(delta)}
        if kept and (traded or not admissible(design, biased)):
            kept = False
            support["f_bias"]["why_not"] = ("the fit with it moves the edges until "
                                            + (traded or "a spring is not resolved"))
        support["f_bias"]["supported"] = kept
        best = biased if kept else unbiased
    else:
        support["f_bias"] = {"supported": False, "delta_bic": math.nan, "reason": why_not}
    terms = list(best.terms)
    for j, name in enumerate(TERMS[:2]):
        without, with_it = pair([on and i != j for i, on in enumerate(best.terms)],
                                best.terms)
        delta, kept = gain(without, with_it)
        support[name] = {"supported": kept, "delta_bic": float(delta)}
        terms[j] = kept
    best = min((refit(terms), refit(terms, best)), key=lambda v: v.sse)
    return best, {name: support[name] for name in TERMS}
