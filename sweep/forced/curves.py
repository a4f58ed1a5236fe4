"""Loci of special points in two parameters: a fold, period doubling, grazing or family
end of a branch followed as a second parameter varies (``sweep.bifurcation_curve``,
file kind ``curve``; ``docs/forced-response.md``, "Curves of special points").

A point of a curve is w = (x, v, p1, p2): the orbit's state at forcing phase 0, the
branch's parameter p1 and the second parameter p2.  It solves three equations,

    fold               P(z) - z = 0,  det(DP - I) = 0
    period doubling    P(z) - z = 0,  det(DP + I) = 0
    grazing_1 / _2     P(z) - z = 0,  x_max - l = 0 / x_min = 0
    family end         v of P(z) - z = 0,  (x_max + x_min) / 2 = l / 2,
                       x_max - x_min = l        (the centred member of a family)

(a standard extended system of the stroboscopic map P over ``order`` forcing periods).
The curve is followed by pseudo-arclength continuation in w scaled by (L, L omega, the
branch's step in p1, the curve's step in p2): the predictor along the null vector of the
3 x 4 Jacobian, Newton on the equations with the arclength condition.  The columns of
P(z) - z in z are the exact DP; every other entry is a central difference of the map
(the derivatives of det(DP -+ I) are differences of the exact DP).

On the way the codimension-two points are reported: a ``cusp`` (on a fold curve, where
its projection on the parameter plane reverses: two fold curves meet there and the
hysteresis between them ends), a ``turn`` (the curve turns back in p2: two such points
of a branch in p1 merge there), and where the curve's orbit meets another special
point: ``fold`` or ``period_doubling`` (a multiplier 1 or -1 on another curve),
``grazing_1``, ``grazing_2`` (a contact begins) and ``stick_onset``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._names import CURVE_POINTS
from .orbits import Image, centring_shift

#: Parameters that may be 0 (the others must stay > 0).
_MAY_BE_ZERO = ("k1", "k2", "l", "c", "ffmax")

#: Newton iterations at most per point.
_ITERATIONS = 12
#: Halvings of a Newton step at most while the residual does not fall.
_HALVINGS = 6
#: Relative step of the central differences.
_DIFFERENCE = 1e-6
#: Smallest arclength step (scaled) before the curve is given up.
_SMALLEST_STEP = 1e-6
#: Largest arclength step (scaled).
_LARGEST_STEP = 1.0
#: Smallest cosine between consecutive tangents; a step that turns more is halved.
_LEAST_TURN_COSINE = 0.995
#: Bisections when a codimension-two point is located.
_LOCATE_ITERATIONS = 60


@dataclass
class CurvePoint:
    """A point of a curve: scaled u = (x, v, p1, p2), the map's image there, the unit
    tangent and the names of what happens there."""

    u: np.ndarray
    image: Image
    tangent: np.ndarray | None = None
    special: list[str] = field(default_factory=list)


class System:
    """The defining equations of one kind of curve and their Jacobian, in scaled
    units."""

    def __init__(self, model, kind: str, names: tuple[str, str], order: int,
                 scale: np.ndarray, tolerance: float):
        self.model, self.kind, self.names, self.order = model, kind, names, order
        self.scale, self.tolerance = scale, tolerance

    def state(self, u: np.ndarray) -> tuple[np.ndarray, float, float]:
        w = u * self.scale
        return w[:2], w[2], w[3]

    def model_at(self, u: np.ndarray):
        _, p1, p2 = self.state(u)
        return self.model._replace(**{self.names[0]: float(p1), self.names[1]: float(p2)})

    def image(self, u: np.ndarray) -> Image:
        model = self.model_at(u)
        if self.kind == "family_end":
            # the family's orbits never touch a spring: run them without springs, so
            # that a trial state past the end is no contact (whose onset the map
            # follows only as a 3/2 power) but the same free motion, wider than l
            model = model._replace(k1=0.0, k2=0.0)
        return Image.of(model, self.state(u)[0], self.order)

    def equations(self, u: np.ndarray, image: Image | None = None
                  ) -> tuple[np.ndarray, Image]:
        """The three equations at u (scaled: x-like ones by L, v by L omega_0)."""
        image = self.image(u) if image is None else image
        model = self.model_at(u)
        length, speed = self.scale[0], self.scale[1]
        dx, dv = image.residual
        if self.kind == "family_end":
            middle = 0.5 * (image.x_max + image.x_min) - 0.5 * model.l
            span = image.x_max - image.x_min - model.l
            return np.array([dv / speed, middle / length, span / length]), image
        if self.kind == "fold":
            g = image.det_shifted(1.0)
        elif self.kind == "period_doubling":
            g = image.det_shifted(-1.0)
        elif self.kind == "grazing_1":
            g = (image.x_max - model.l) / length
        else:
            g = image.x_min / length
        return np.array([dx / length, dv / speed, g]), image

    def jacobian(self, u: np.ndarray, image: Image) -> np.ndarray:
        """d(equations)/du (3 x 4): the map's rows in z exact, the rest by central
        differences."""
        jac = np.empty((3, 4))
        for j in range(4):
            h = _DIFFERENCE * max(abs(u[j]), 1.0)
            du = np.zeros(4)
            du[j] = h
            jac[:, j] = (self.equations(u + du)[0] - self.equations(u - du)[0]) / (2 * h)
        if self.kind != "family_end":  # P(z) - z in z: the exact DP
            exact = image.jac - np.eye(2)
            jac[:2, :2] = exact * self.scale[None, :2] / self.scale[:2, None]
        return jac

    def converged(self, values: np.ndarray, image: Image, omega: float) -> bool:
        if self.kind == "family_end":
            amplitude = max(0.5 * (image.x_max - image.x_min), 1e-300)
            residual = abs(image.residual[1]) / (omega * amplitude)
            return residual <= self.tolerance and np.all(np.abs(values[1:]) <= self.tolerance)
        return image.error(omega) <= self.tolerance and abs(values[2]) <= self.tolerance

    def tangent(self, u: np.ndarray, image: Image, previous: np.ndarray | None
                ) -> np.ndarray:
        """The unit null vector of the Jacobian, along ``previous`` when given."""
        t = np.linalg.svd(self.jacobian(u, image))[2][-1]
        if previous is not None and t @ previous < 0:
            t = -t
        return t

    def correct(self, predicted: np.ndarray, tangent: np.ndarray
                ) -> tuple[np.ndarray, Image] | None:
        """Newton on the equations and tangent . (u - predicted) = 0."""
        u = predicted.copy()
        values, image = self.equations(u)
        for _ in range(_ITERATIONS):
            if not np.all(np.isfinite(values)):
                return None
            arc = tangent @ (u - predicted)
            if self.converged(values, image, self.model_at(u).omega) and abs(arc) <= 1e-9:
                return u, image
            system = np.vstack([self.jacobian(u, image), tangent])
            try:
                du = np.linalg.solve(system, -np.append(values, arc))
            except np.linalg.LinAlgError:
                return None
            norm = math.hypot(np.linalg.norm(values), arc)
            for _ in range(_HALVINGS):
                trial = u + du
                trial_values, trial_image = self.equations(trial)
                if math.hypot(np.linalg.norm(trial_values),
                              tangent @ (trial - predicted)) < norm:
                    break
                du *= 0.5
            u, values, image = trial, trial_values, trial_image
        return None


def _tests(system: System, point: CurvePoint, previous: CurvePoint | None
           ) -> dict[str, float]:
    """Test functions of the codimension-two points at ``point`` (NaN: not tested on
    this kind of curve)."""
    image, model = point.image, system.model_at(point.u)
    projected = point.tangent[2:] / max(np.linalg.norm(point.tangent[2:]), 1e-300)
    reference = previous.tangent[2:] if previous is not None else point.tangent[2:]
    kind = system.kind
    return {
        "cusp": float(projected @ reference) if kind == "fold" else math.nan,
        "turn": float(point.tangent[3]),
        "fold": image.det_shifted(1.0) if kind not in ("fold", "family_end") else math.nan,
        "period_doubling": (image.det_shifted(-1.0)
                            if kind not in ("period_doubling", "family_end") else math.nan),
        "grazing_1": (image.x_max - model.l
                      if kind not in ("grazing_1", "family_end") else math.nan),
        "grazing_2": image.x_min if kind not in ("grazing_2", "family_end") else math.nan,
        "stick_onset": image.margin if model.ffmax > 0.0 else math.nan,
    }


def trace_curve(system: System, first: CurvePoint, bounds: tuple[float, float],
                direction: float, max_points: int, limits: Callable[[np.ndarray], bool]
                ) -> tuple[list[CurvePoint], str]:
    """Follow the curve from ``first`` with p2 moving towards ``direction`` (+1 or
    -1) first, until p2 leaves ``bounds`` (scaled), ``limits(u)`` fails, the curve
    closes or it has ``max_points`` points."""
    first.tangent = system.tangent(first.u, first.image, None)
    if first.tangent[3] * direction < 0:
        first.tangent = -first.tangent
    points = [first]
    ds = 0.25
    lo, hi = bounds
    while len(points) < max_points:
        current = points[-1]
        predicted = current.u + ds * current.tangent
        found = system.correct(predicted, current.tangent) if limits(predicted) else None
        new = None
        if found is not None:
            new = CurvePoint(found[0], found[1])
            new.tangent = system.tangent(new.u, new.image, current.tangent)
            if ds > 1e-3 and new.tangent @ current.tangent < _LEAST_TURN_COSINE:
                new = None
        if new is None:
            ds *= 0.5
            if ds < _SMALLEST_STEP:
                return points, "corrector" if limits(predicted) else "bound"
            continue
        located = _located(system, current, new, ds)
        p2 = new.u[3]
        if not lo <= p2 <= hi:
            bound = hi if p2 > hi else lo
            points.extend(q for q in located if lo <= q.u[3] <= hi)
            edge = _locate(system, current, ds, lambda q: q.u[3] - bound,
                           current.u[3] - bound, p2 - bound)
            if edge is not None:
                points.append(edge)
            return points, "stop"
        points.extend(located)
        points.append(new)
        if len(points) > 8 and np.linalg.norm(new.u - first.u) < 0.5 * ds \
                and new.tangent @ first.tangent > 0:
            return points, "isola"
        ds = min(1.5 * ds, _LARGEST_STEP)
    return points[:max_points], "max_points"


def _located(system: System, current: CurvePoint, new: CurvePoint, ds: float
             ) -> list[CurvePoint]:
    """The codimension-two points between two consecutive points, located."""
    before = _tests(system, current, None)
    after = _tests(system, new, current)
    found = []
    for name in CURVE_POINTS:
        f0, f1 = (1.0, after["cusp"]) if name == "cusp" else (before[name], after[name])
        if not (math.isfinite(f0) and math.isfinite(f1)) or (f0 < 0) == (f1 < 0):
            continue
        if name == "cusp":
            test = lambda q: _tests(system, q, current)["cusp"]  # noqa: E731
        else:
            test = lambda q, n=name: _tests(system, q, None)[n]  # noqa: E731
        if name == "turn" and any("cusp" in q.special for q in found):
            continue  # at a cusp the curve turns back in both parameters at once
        point = _locate(system, current, ds, test, f0, f1)
        if point is not None:
            point.special.append(name)
            found.append(point)
    found.sort(key=lambda q: np.linalg.norm(q.u - current.u))
    return found


def _locate(system: System, start: CurvePoint, step: float,
            test: Callable[[CurvePoint], float], f_start: float, f_end: float
            ) -> CurvePoint | None:
    """The point between ``start`` and the point ``step`` along its tangent where
    ``test`` changes sign, by bisection on the arclength to the tolerance."""
    lo, hi, f_lo = 0.0, step, f_start
    best = None
    for _ in range(_LOCATE_ITERATIONS):
        sigma = 0.5 * (lo + hi)
        found = system.correct(start.u + sigma * start.tangent, start.tangent)
        if found is None:
            return best
        best = CurvePoint(found[0], found[1])
        best.tangent = system.tangent(best.u, best.image, start.tangent)
        f = test(best)
        if f == 0.0 or hi - lo <= system.tolerance:
            break
        if (f < 0) == (f_lo < 0):
            lo, f_lo = sigma, f
        else:
            hi = sigma
    return best


def centred(system: System, u: np.ndarray, image: Image) -> np.ndarray:
    """u with its state shifted so that the orbit is centred in the gap."""
    shift = centring_shift(system.model_at(u), image)
    return u + np.array([shift / system.scale[0], 0.0, 0.0, 0.0])


def may_take(name: str, value: float) -> bool:
    """Whether parameter ``name`` may take ``value``."""
    return value >= 0.0 if name in _MAY_BE_ZERO else value > 0.0
