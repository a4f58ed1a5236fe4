"""Which model the data support: the springs reached, viscous damping, dry friction.

Each candidate structure is fitted by the separable least squares (edges searched, the
linear coefficients exact) and compared by the Bayesian information criterion
BIC = n ln(SSE / n) + p ln n: "model only what a scene needs".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from .design import Design

#: Fewest samples in a spring's region for the spring to count as reached.
MIN_REGION_SAMPLES = 10


@dataclass
class Variant:
    """One model structure and its least-squares fit."""

    springs: tuple[bool, bool]  # spring 1 (x > hi), spring 2 (x < lo)
    terms: tuple[bool, bool] = (True, True)  # c, ffmax
    lo: float = -math.inf
    hi: float = math.inf
    theta: np.ndarray = field(default_factory=lambda: np.zeros(4))
    sse: float = math.inf
    n: int = 0

    @property
    def allowed(self) -> tuple[bool, bool, bool, bool]:
        return (self.springs[0], self.springs[1], self.terms[0], self.terms[1])

    @property
    def n_params(self) -> int:
        return sum(self.allowed) + int(self.springs[0]) + int(self.springs[1])

    def bic(self, yy: float) -> float:
        sse = max(self.sse, 1e-30 * max(yy, 1e-300))
        return self.n * math.log(sse / self.n) + self.n_params * math.log(self.n)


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

        lo, hi = design.minimize_edges(start, spacing, allowed, xatol * scale)
    elif s1 or s2:
        def profile1(e):
            return design.solve(-np.inf, e, allowed)[1] if s1 else \
                design.solve(e, np.inf, allowed)[1]

        if start is None:
            values = (design.sse(-np.inf, candidates, allowed) if s1 else
                      design.sse(candidates, np.inf, allowed))
            k = int(np.argmin(values))
            e0 = candidates[k]
        else:
            e0 = start[1] if s1 else start[0]
        res = optimize.minimize_scalar(profile1, bounds=(e0 - spacing, e0 + spacing),
                                       method="bounded",
                                       options={"xatol": xatol * scale})
        e = res.x if res.fun <= profile1(e0) else e0
        lo, hi = (-np.inf, e) if s1 else (e, np.inf)
    else:
        lo, hi = -np.inf, np.inf
    theta, sse = design.solve(lo, hi, allowed)
    variant.lo, variant.hi, variant.theta, variant.sse = lo, hi, theta, float(sse)
    variant.n = design.n
    return variant


def select(design: Design, candidates: np.ndarray):
    """The spring structure with the lowest BIC among those whose springs are reached,
    then whether c and ffmax are supported (BIC with and without each)."""
    fitted = []
    for springs in ((True, True), (False, True), (True, False), (False, False)):
        v = fit_variant(design, Variant(springs), candidates)
        below, above = design.counts(v.lo, v.hi)
        if ((not springs[0] or above >= MIN_REGION_SAMPLES) and
                (not springs[1] or below >= MIN_REGION_SAMPLES)):
            fitted.append(v)
    best = min(fitted, key=lambda v: v.bic(design.yy))
    start = (best.lo, best.hi)
    support = {}
    for j, name in enumerate(("c", "ffmax")):
        without = fit_variant(design, Variant(best.springs, (j != 0, j != 1)), candidates,
                              start if best.springs == (True, True) else None)
        delta = without.bic(design.yy) - best.bic(design.yy)
        support[name] = {"supported": bool(delta > 0), "delta_bic": float(delta)}
    return best, support
