"""Branches of forced periodic orbits by pseudo-arclength continuation in omega or f0,
through folds, with their stability and special points (``docs/forced-response.md``,
"Continuation of periodic orbits").

A point of a branch is u = (x, v, p): the orbit's state at forcing phase 0 and the
continued parameter p, scaled by (L, L omega_0, step) so that the three are comparable
(L a length of the first orbit, omega_0 the first frequency, step the largest step in p).
It solves H(u) = P(z; p) - z = 0.  The predictor goes along the branch's tangent, the
null vector of [DP - I | dH/dp]; the corrector is Newton's method on H together with
the arclength condition t . (u - u_predicted) = 0, with DP exact and dH/dp a central
difference of P (recomputed at each accepted point).  A family of orbits in the gap
(shift-invariant: DP - I has a zero column) is followed on (v, p) alone with the member
centred in the gap.

Special points are found where a test function changes sign between two points and
then located by a secant-bisection search on the arclength from the earlier point:
fold (the tangent's p component), period doubling (det(DP + I)), branch point
(det(DP - I) without a fold), grazing of either edge (x_max - l, x_min), stick onset (the
stick margin of the velocity zeros) and the end of a family (l minus the centred
member's range).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._kernels import corrector
from ._kernels.record import Model
from .orbits import Image, centring_shift, in_gap

#: The parameters a branch can be continued in.
PARAMETERS = ("omega", "f0")
#: Names of the special points, in the order they are reported.
SPECIAL_POINTS = ("fold", "period_doubling", "branch_point", "grazing_1", "grazing_2",
                  "stick_onset", "family_end")
#: Why a branch ended.
ENDS = {"stop": "the parameter left [start, stop]",
        "isola": "the branch returned to its first point (an isola)",
        "max_points": "max_points was reached",
        "corrector": "the corrector failed at the smallest step"}

#: Corrector iterations at most per point; past them the step is halved.
_CORRECTOR_ITERATIONS = 12
#: Corrector iterations with the dH/dp of the point it started from.
_CHORD_ITERATIONS = 3
#: Points that share one dH/dp at most along a branch.
_H_REUSE = 3
#: Halvings of a corrector step at most while the residual does not fall.
_HALVINGS = 6
#: A corrected point farther than this many steps from its prediction is refused (the
#: corrector's plane can meet another branch); the step is halved instead.
_STRAY = 0.5
#: Smallest arclength step (scaled) before the branch is given up.
_SMALLEST_STEP = 1e-7
#: Search iterations at most when a special point is located.
_LOCATE_ITERATIONS = 40


@dataclass
class Point:
    """A point of a branch: scaled u = (x, v, p), its map image, the tangent there, and
    the names of what happens there."""

    u: np.ndarray
    image: Image
    family: bool
    tangent: np.ndarray | None = None
    h_p: np.ndarray | None = None
    special: list[str] = field(default_factory=list)
    iterations: int = 0
    h_age: int = 0


class Tracer:
    """Continuation of one branch of ``model``'s orbits of ``order`` forcing periods in
    ``parameter``."""

    def __init__(self, model: Model, parameter: str, order: int, tolerance: float,
                 step: float, length: float):
        self.model, self.parameter, self.order = model, parameter, order
        self.which = corrector.OMEGA if parameter == "omega" else corrector.F0
        self.tolerance = tolerance
        omega0 = model.omega
        self.scale = np.array([length, length * omega0, step])

    # -- the map and its derivatives at a point

    def model_at(self, p: float) -> Model:
        return self.model._replace(**{self.parameter: float(p)})

    def state(self, u: np.ndarray) -> tuple[np.ndarray, float]:
        y = u * self.scale
        return y[:2], y[2]

    def image(self, u: np.ndarray) -> Image:
        z, p = self.state(u)
        return Image.of(self.model_at(p), z, self.order)

    def error(self, u: np.ndarray, image: Image) -> float:
        return image.error(self.model_at(self.state(u)[1]).omega)

    def h_p(self, u: np.ndarray) -> np.ndarray:
        """dH/dp by a central difference, scaled as u (rows x / L, v / (L omega0))."""
        return corrector.h_p(self.model, self.which, u, self.scale, self.order)

    def jacobian(self, image: Image, h_p: np.ndarray) -> np.ndarray:
        """[DP - I | dH/dp] in scaled units (2 x 3)."""
        dz = (image.jac - np.eye(2)) * self.scale[None, :2] / self.scale[:2, None]
        return np.column_stack([dz, h_p])

    def tangent(self, point: Point, previous: np.ndarray | None) -> np.ndarray:
        """The unit tangent at ``point`` oriented along ``previous`` (or towards
        increasing p)."""
        jac = self.jacobian(point.image, point.h_p)
        if point.family:  # x is fixed by the phase condition: the row of v alone
            t = np.array([0.0, -jac[1, 2], jac[1, 1]])
        else:
            (a, b, c), (d, e, f) = jac
            t = np.array([b * f - c * e, c * d - a * f, a * e - b * d])  # rows' cross
        t /= np.linalg.norm(t)
        if previous is not None:
            # a family's tangent has no x: on the step into a family keep the sense of p
            same = t[2] * previous[2] if point.family and previous[0] != 0.0 else t @ previous
            if same < 0:
                t = -t
        elif t[2] < 0:
            t = -t
        return t

    def finish(self, u: np.ndarray, image: Image, family: bool, previous: np.ndarray | None,
               iterations: int = 0, h_p: np.ndarray | None = None, age: int = 0) -> Point:
        """The Point at a converged u, with its tangent oriented along ``previous``:
        from dH/dp ``h_p`` when given (``age`` points old), else a fresh one."""
        point = Point(u, image, family, iterations=iterations)
        point.h_p = self.h_p(u) if h_p is None else h_p
        point.h_age = 0 if h_p is None else age
        point.tangent = self.tangent(point, previous)
        return point

    # -- the corrector

    def centre(self, u: np.ndarray, image: Image) -> tuple[np.ndarray, Image]:
        """The member of a family centred in the gap."""
        shift = centring_shift(self.model_at(self.state(u)[1]), image)
        u = u + np.array([shift / self.scale[0], 0.0, 0.0])
        return u, self.image(u)

    def correct(self, predicted: np.ndarray, tangent: np.ndarray, h_p: np.ndarray,
                family: bool) -> tuple[np.ndarray, Image, int] | None:
        """Newton on H(u) = 0, tangent . (u - predicted) = 0 from ``predicted``; a
        family on (v, p) with x centred.  None when it does not converge.

        The first steps reuse ``h_p`` (a chord method: dH/dp costs two runs of the
        map); later ones recompute it, which a branch point needs (there the bordered
        system is nearly singular and the chord's error in dH/dp is amplified).  A step
        is halved while it does not lower the residual (``_kernels.corrector``).
        """
        start = np.array([predicted, tangent, [h_p[0], h_p[1], 0.0]])
        settings = (float(self.tolerance), _CORRECTOR_ITERATIONS, _CHORD_ITERATIONS,
                    _HALVINGS)
        converged, u, iterations, mapped = corrector.correct(
            self.model, self.which, self.order, start, self.scale, settings, family)
        if not converged:
            return None
        return u, Image.at(self.state(u)[0], mapped), iterations

    def advance(self, point: Point, step: float, tangent: np.ndarray | None = None,
                family: bool | None = None, fresh: bool = True) -> Point | None:
        """The corrected point an arclength ``step`` from ``point`` along ``tangent``
        (its own by default), in ``family`` mode (its own by default).  Unless
        ``fresh``, the new point keeps ``point``'s dH/dp when the corrector converged
        within its chord steps and that dH/dp is less than ``_H_REUSE`` points old (it
        costs two runs of the map; a located special point always gets a fresh one)."""
        tangent = point.tangent if tangent is None else tangent
        family = point.family if family is None else family
        predicted = point.u + step * tangent
        found = self.correct(predicted, tangent, point.h_p, family)
        if found is None:
            return None
        u, image, iterations = found
        if np.linalg.norm(u - predicted) > _STRAY * step:
            return None  # converged on the plane, but far from the branch: another one
        if not fresh and iterations <= _CHORD_ITERATIONS and point.h_age + 1 < _H_REUSE:
            return self.finish(u, image, family, tangent, iterations, point.h_p,
                               point.h_age + 1)
        return self.finish(u, image, family, tangent, iterations)

    def family_end(self, point: Point) -> Point | None:
        """The member of ``point``'s family (centred) whose range is the gap: Newton on
        (H_v, range - l) = 0 in (v, p) with the derivatives by differences (past the
        end the centred orbit penetrates the springs and is no orbit, so the
        arclength corrector of a family cannot be used there)."""
        def equations(u):
            u, image = self.centre(u, self.image(u))
            spare = image.x_max - image.x_min - self.model.l
            return u, image, np.array([image.residual[1] / self.scale[1],
                                       spare / self.scale[0]])
        u = point.u.copy()
        for iteration in range(_CORRECTOR_ITERATIONS):
            u, image, values = equations(u)
            if not np.all(np.isfinite(values)):
                return None
            if abs(values[1]) <= self.tolerance and self.error(u, image) <= self.tolerance:
                return self.finish(u, image, True, point.tangent, iteration)
            jac = np.empty((2, 2))
            for j, h in enumerate((1e-7, 1e-7)):
                du = np.zeros(3)
                du[1 + j] = h
                jac[:, j] = (equations(u + du)[2] - equations(u - du)[2]) / (2 * h)
            u = u.copy()
            u[1:] += np.linalg.solve(jac, -values)
        return None

    # -- test functions of the special points

    def tests(self, point: Point) -> dict[str, float]:
        image, model = point.image, self.model
        tr = image.jac[0, 0] + image.jac[1, 1]
        values = {
            "fold": point.tangent[2],
            "period_doubling": 1.0 + tr + image.det,
            "branch_point": math.nan if point.family else 1.0 - tr + image.det,
            "grazing_1": math.nan if point.family else image.x_max - model.l,
            "grazing_2": math.nan if point.family else image.x_min,
            "stick_onset": image.margin if model.ffmax > 0.0 else math.nan,
            "family_end": math.nan,  # located where the orbits' kind changes
        }
        return values

    def locate(self, start: Point, step: float, test: Callable[[Point], float],
               f_start: float, f_end: float) -> Point | None:
        """The point between ``start`` and the point ``step`` further along its tangent
        where ``test`` vanishes, to the tolerance in p: Illinois' secant steps kept in
        the bracket (bisection when a step would leave it, or when the bracket has not
        halved in three steps: a test with a kink, as at grazing or stick onset, stalls
        a secant), ending when a step moves p by less than the tolerance."""
        lo, hi, f_lo, f_hi = 0.0, step, f_start, f_end
        best, previous = None, None
        widths = [math.inf] * 3
        for _ in range(_LOCATE_ITERATIONS):
            sigma = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
            if not (lo < sigma < hi) or hi - lo > 0.5 * widths[-3]:
                sigma = 0.5 * (lo + hi)
            point = self.advance(start, sigma)
            if point is None:
                return best
            best = point
            f = test(point)
            moved = abs(sigma - previous) if previous is not None else hi - lo
            resolution = self.tolerance * max(abs(self.state(point.u)[1]), 1.0)
            if f == 0.0 or min(moved, hi - lo) * self.scale[2] <= resolution:
                return point
            previous = sigma
            if (f < 0) == (f_hi < 0):
                hi, f_hi = sigma, f
                f_lo *= 0.5
            else:
                lo, f_lo = sigma, f
                f_hi *= 0.5
            widths.append(hi - lo)
        return best


@dataclass
class Branch:
    """The points of a branch in order, and why it ended."""

    points: list[Point]
    end: str
    tracer: Tracer


def _length(model: Model, image: Image) -> float:
    """The length L [m] that scales x: the largest of the orbit's amplitude, the gap and
    the static deflection f0 / k under the stiffer spring (so that a branch climbing a
    resonance from a small orbit is not cut into steps of that orbit's size)."""
    stiffest = max(model.k1, model.k2)
    static = model.f0 / stiffest if stiffest > 0.0 else 0.0
    return max(0.5 * (image.x_max - image.x_min), model.l, static, 1e-300)


def trace(model: Model, parameter: str, start: float, bounds: tuple[float, float],
          first: Image, order: int, tolerance: float, step: float, max_points: int,
          direction: np.ndarray | None = None, first_special: list[str] | None = None,
          on_point=None) -> Branch:
    """Follow the branch through the converged orbit ``first`` (at p = start) until p
    leaves ``bounds`` (lo, hi), it closes, or it has ``max_points`` points;
    ``on_point(p)`` (optional) is called with the parameter of each new point.

    ``direction`` (x [m], v [m/s], p; optional) is the first predictor's direction: a
    branch switched onto at a special point.  By default the branch sets off along its
    tangent into the interval.
    """
    length = _length(model, first)
    tracer = Tracer(model._replace(**{parameter: float(start)}), parameter, order,
                    tolerance, step, length)
    lo, hi = bounds[0] / step, bounds[1] / step
    u0 = np.array([first.z[0] / length, first.z[1] / tracer.scale[1], start / step])
    family = in_gap(tracer.model, first.x_max, first.x_min)
    if family and direction is None:
        u0, first = tracer.centre(u0, first)
    point = tracer.finish(u0, first, family and direction is None, None)
    point.special = list(first_special or [])
    if direction is not None:  # switched onto at a special point: DP - I is singular
        scaled = np.asarray(direction, dtype=float) / tracer.scale
        point.tangent = scaled / np.linalg.norm(scaled)
    elif start >= bounds[1]:
        point.tangent = -point.tangent
    points = [point]
    ds = 0.5
    end = "max_points"
    while len(points) < max_points:
        current = points[-1]
        new = tracer.advance(current, ds, fresh=False)
        found, new = ([], None) if new is None else _step_points(tracer, current, new, ds)
        if new is None:
            ds *= 0.5
            if ds < _SMALLEST_STEP:
                end = "corrector"
                break
            continue
        p_new = new.u[2]
        if not lo <= p_new <= hi:
            bound = hi if p_new > hi else lo
            points.extend(q for q in found if lo <= q.u[2] <= hi)
            edge = tracer.locate(current, ds, lambda q: q.u[2] - bound, current.u[2] - bound,
                                 p_new - bound)
            if edge is not None:
                points.append(edge)
            end = "stop"
            break
        points.extend(found)
        points.append(new)
        if on_point is not None:
            on_point(new.u[2] * step)
        if len(points) > 8 and np.linalg.norm(new.u - points[0].u) < 0.5 * ds:
            end = "isola"
            break
        if new.iterations <= 3:
            ds = min(1.5 * ds, 1.0)
        elif new.iterations >= 7:
            ds *= 0.7
    if len(points) > max_points:  # special points located on the last step
        points, end = points[:max_points], "max_points"
    return Branch(points, end, tracer)


def _grazed_edges(model: Model) -> list[str]:
    """The grazing names of the edges a spring begins at."""
    return [name for name, k in (("grazing_1", model.k1), ("grazing_2", model.k2)) if k > 0]


def _step_points(tracer: Tracer, current: Point, new: Point, ds: float
                 ) -> tuple[list[Point], Point | None]:
    """The special points of the step from ``current`` to ``new``, and the point the
    branch goes on from: ``new``, or, where the orbits start or stop fitting in the gap,
    ``new`` followed as a family, or the step redone with orbits that touch the springs
    from the located end of the family (None when that fails).

    The end of a family is where its centred member grazes both edges
    (``Tracer.family_end``).
    """
    model = tracer.model_at(tracer.state(new.u)[1])
    fits = in_gap(model, new.image.x_max, new.image.x_min)
    if not (new.family or fits) and new.image.x_max - new.image.x_min < model.l:
        # a member of a family that grazes a spring by a rounding error is as good an
        # orbit as the centred one, but ill-conditioned: follow the family instead
        fits = tracer.error(*tracer.centre(new.u, new.image)) <= tracer.tolerance
    if new.family == fits:
        return _special_points(tracer, current, new, ds), new
    leaving = new.family
    if leaving:  # the centred member stopped fitting between current and new
        family_side, towards = current, current.tangent
    else:  # orbits that touch the springs stopped doing so: new is a family member
        new = tracer.finish(*tracer.centre(new.u, new.image), True, current.tangent,
                            new.iterations)
        family_side, towards = new, -new.tangent
    end = tracer.family_end(family_side)
    found = []
    if end is not None and (end.u - family_side.u) @ towards > 0:
        end.special = _grazed_edges(model) + ["family_end"]
        found = [end]
    if not leaving:
        return found, new
    origin = found[0] if found else current
    rest = ds - np.linalg.norm(origin.u - current.u)
    regular = tracer.advance(origin, max(rest, 0.1 * ds), family=False)
    return (found, regular) if regular is not None else ([], None)


def _special_points(tracer: Tracer, current: Point, new: Point, ds: float) -> list[Point]:
    """The special points between two consecutive points, located, in arclength order."""
    before, after = tracer.tests(current), tracer.tests(new)
    found: list[tuple[float, Point]] = []
    folded = before["fold"] * after["fold"] < 0
    for name in SPECIAL_POINTS:
        f0, f1 = before[name], after[name]
        if not (math.isfinite(f0) and math.isfinite(f1)) or (f0 < 0) == (f1 < 0):
            continue
        if name == "branch_point" and folded:
            continue  # det(DP - I) changes sign at a fold as well
        if name == "stick_onset" and not (f0 > 0 >= f1 or f1 > 0 >= f0):
            continue
        point = tracer.locate(current, ds, lambda q, n=name: tracer.tests(q)[n], f0, f1)
        if point is None:
            continue
        point.special.append(name)
        distance = np.linalg.norm(point.u - current.u)
        for other_distance, other in found:
            if abs(other_distance - distance) * tracer.scale[2] <= 1e-9:
                other.special.append(name)
                break
        else:
            found.append((distance, point))
    found.sort(key=lambda item: item[0])
    return [point for _, point in found]


def branch_switch(model: Model, parameter: str, state: np.ndarray, p: float,
                  special: str, order: int, tolerance: float, step: float,
                  along: np.ndarray) -> tuple[Image, np.ndarray, int]:
    """The first orbit, the first direction (x [m], v [m/s], p) and the order of the
    branch that starts at a special point: at ``period_doubling`` the orbit of twice the
    order, at ``branch_point`` the other branch of the same order.

    There [DP - I | dH/dp] of the new order has a two-dimensional null space, which
    holds the tangent of the branch the point was found on (``along``, in the units of
    the direction) and the new branch's direction, orthogonal to it.
    """
    model = model._replace(**{parameter: float(p)})
    if special == "period_doubling":
        order *= 2
    image = Image.of(model, state, order)
    length = _length(model, image)
    tracer = Tracer(model, parameter, order, tolerance, step, length)
    u = np.array([state[0] / length, state[1] / tracer.scale[1], p / step])
    jac = tracer.jacobian(image, tracer.h_p(u))
    _, _, vt = np.linalg.svd(jac)
    own = np.asarray(along, dtype=float) / tracer.scale
    own /= np.linalg.norm(own)
    span = vt[1:].T  # the two weakest directions: the null space there
    c = span.T @ own
    other = span @ np.array([-c[1], c[0]])
    return image, other * tracer.scale, order
