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

A step is redone shorter when it turns too far, strays from its predictor or has a
multiplier cross 1 without a fold (it has likely landed on a neighbouring branch); x and
v are rescaled as the orbit grows; a family's end is crossed from the located end; a
border that no step crosses (DP jumps where a stick phase or a contact appears) is
passed, or turned at, by solving the orbit afresh beside it; a branch that comes back
along itself is stopped (``docs/forced-response.md``, "How a branch stays on itself").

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

from .._kernels import corrector
from .._kernels.record import Model
from .._names import SPECIAL_POINTS
from .orbits import Image, NoConvergence, centring_shift, in_gap, solve_orbit

#: The parameters a branch can be continued in.
PARAMETERS = ("omega", "f0")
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
#: Smallest cosine of the angle the tangent may turn through in one step; a step that
#: turns more is halved (where two branches cross at a small angle, a long step can land
#: on the other one, and the branch then comes back along it).
_LEAST_TURN_COSINE = 0.995
#: Largest distance of a corrected point from the predictor's line, per unit step.
_MOST_DEVIATION = 0.05
#: Below this arclength step a turn or a fold without a multiplier at 1 is taken as it
#: is (a kink of the branch, as where sticking sets in, halving does not smooth).
_KINK_STEP = 1e-3
#: Change of an orbit's size (or of omega) from the scales of x and v in use that
#: rescales them.
_RESCALE = 1.5
#: Offsets of the start (in units of the scales of x and v) from which the other arm
#: of a nonsmooth fold is looked for.
_OTHER_ARM_SEARCH = (1e-4, 1e-3, 1e-2)
#: Points back along the branch among which the one passed nearest a parameter is
#: looked for.
_ARM_LOOKBACK = 20
#: A new point within this many steps of the first one closes an isola.
_ISOLA_DISTANCE = 0.5
#: A point this close (in chords) to the arc between two earlier points lies on it.
_ON_ARC = 1e-3
#: How far ahead (in steps) the end of a family is looked for when a step leaves it.
_END_REACH = 1.5
#: Step control, as fractions of the largest step: the first step, and what a failed
#: step is multiplied by before it is tried again.
_FIRST_STEP = 0.5
_RETRY = 0.5
#: A step that converged in at most ``_FEW_ITERATIONS`` grows by ``_GROW`` (up to the
#: largest step); one that took ``_MANY_ITERATIONS`` or more shrinks by ``_SHRINK``.
_FEW_ITERATIONS, _GROW = 3, 1.5
_MANY_ITERATIONS, _SHRINK = 7, 0.7
#: Points a branch has before it can close on itself.
_LEAST_POINTS_TO_CLOSE = 8
#: Step of the central differences of a family's equations, in scaled units.
_FAMILY_DIFFERENCE = 1e-7
#: Search iterations at most when a special point is located (bisection alone takes a
#: bracket of one step to the tolerance in about 40).
_LOCATE_ITERATIONS = 80


@dataclass
class Point:
    """A point of a branch: scaled u = (x, v, p), its map image, the tangent there, and
    the names of what happens there."""

    u: np.ndarray
    image: Image
    family: bool
    tangent: np.ndarray | None = None
    dh_dp: np.ndarray | None = None
    special: list[str] = field(default_factory=list)
    iterations: int = 0
    dh_dp_age: int = 0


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

    def rescale(self, points: list["Point"], length: float, omega: float) -> bool:
        """Take x and v onto the scales (``length``, ``length`` omega) when either has
        moved by more than ``_RESCALE`` from the one in use, converting every point;
        whether it did.

        A branch that climbs a resonance grows its orbit many times and, continued in
        omega, changes its velocities with omega: on scales fixed at the first point two
        orbits far apart in the motion can be close in u, and a step lands on either."""
        ratios = (length / self.scale[0], length * omega / self.scale[1])
        if all(1.0 / _RESCALE < ratio < _RESCALE for ratio in ratios):
            return False
        scale = np.array([length, length * omega, self.scale[2]])
        factor = self.scale / scale
        for point in points:
            point.u = point.u * factor
            point.tangent = point.tangent * factor
            point.tangent /= np.linalg.norm(point.tangent)
            point.dh_dp = point.dh_dp * factor[:2]
        self.scale = scale
        return True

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

    def dh_dp(self, u: np.ndarray) -> np.ndarray:
        """dH/dp by a central difference, scaled as u (rows x / L, v / (L omega0))."""
        return corrector.dh_dp(self.model, self.which, u, self.scale, self.order)

    def jacobian(self, image: Image, dh_dp: np.ndarray) -> np.ndarray:
        """[DP - I | dH/dp] in scaled units (2 x 3)."""
        dz = (image.jac - np.eye(2)) * self.scale[None, :2] / self.scale[:2, None]
        return np.column_stack([dz, dh_dp])

    def tangent(self, point: Point, previous: np.ndarray | None) -> np.ndarray:
        """The unit tangent at ``point`` oriented along ``previous`` (or towards
        increasing p)."""
        jac = self.jacobian(point.image, point.dh_dp)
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
               iterations: int = 0, dh_dp: np.ndarray | None = None, age: int = 0) -> Point:
        """The Point at a converged u, with its tangent oriented along ``previous``:
        from dH/dp ``dh_dp`` when given (``age`` points old), else a fresh one."""
        point = Point(u, image, family, iterations=iterations)
        point.dh_dp = self.dh_dp(u) if dh_dp is None else dh_dp
        point.dh_dp_age = 0 if dh_dp is None else age
        point.tangent = self.tangent(point, previous)
        return point

    # -- the corrector

    def centre(self, u: np.ndarray, image: Image) -> tuple[np.ndarray, Image]:
        """The member of a family centred in the gap."""
        shift = centring_shift(self.model_at(self.state(u)[1]), image)
        u = u + np.array([shift / self.scale[0], 0.0, 0.0])
        return u, self.image(u)

    def correct(self, predicted: np.ndarray, tangent: np.ndarray, dh_dp: np.ndarray,
                family: bool) -> tuple[np.ndarray, Image, int] | None:
        """Newton on H(u) = 0, tangent . (u - predicted) = 0 from ``predicted``; a
        family on (v, p) with x centred.  None when it does not converge.

        The first steps reuse ``dh_dp`` (a chord method: dH/dp costs two runs of the
        map); later ones recompute it, which a branch point needs (there the bordered
        system is nearly singular and the chord's error in dH/dp is amplified).  A step
        is halved while it does not lower the residual (``_kernels.corrector``).
        """
        start = np.array([predicted, tangent, [dh_dp[0], dh_dp[1], 0.0]])
        settings = corrector.CorrectorSettings(float(self.tolerance), _CORRECTOR_ITERATIONS,
                                               _CHORD_ITERATIONS, _HALVINGS)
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
        found = self.correct(predicted, tangent, point.dh_dp, family)
        if found is None:
            return None
        u, image, iterations = found
        if np.linalg.norm(u - predicted) > _STRAY * step:
            return None  # converged on the plane, but far from the branch: another one
        if not fresh and iterations <= _CHORD_ITERATIONS and point.dh_dp_age + 1 < _H_REUSE:
            return self.finish(u, image, family, tangent, iterations, point.dh_dp,
                               point.dh_dp_age + 1)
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
            for j in range(2):
                du = np.zeros(3)
                du[1 + j] = _FAMILY_DIFFERENCE
                jac[:, j] = (equations(u + du)[2] - equations(u - du)[2]) \
                    / (2 * _FAMILY_DIFFERENCE)
            try:
                du = np.linalg.solve(jac, -values)
            except np.linalg.LinAlgError:
                return None
            u = u.copy()
            u[1:] += du
        return None

    # -- test functions of the special points

    def tests(self, point: Point) -> dict[str, float]:
        image, model = point.image, self.model
        values = {
            "fold": point.tangent[2],
            "period_doubling": image.det_shifted(-1.0),
            "branch_point": math.nan if point.family else image.det_shifted(1.0),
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
        halved in two steps: a test with a kink, as at grazing or stick onset, stalls
        a secant), ending when a step moves p by less than the tolerance."""
        lo, hi, f_lo, f_hi = 0.0, step, f_start, f_end
        best, previous = None, None
        widths = [math.inf] * 2
        for _ in range(_LOCATE_ITERATIONS):
            sigma = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
            if not (lo < sigma < hi) or hi - lo > 0.5 * widths[-2]:
                sigma = 0.5 * (lo + hi)
            # at a branch point itself the corrector's system is singular: step aside
            for trial in (sigma, 0.5 * (lo + sigma), 0.5 * (sigma + hi)):
                point = self.advance(start, trial)
                if point is not None:
                    sigma = trial
                    break
            else:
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


def scale_length(model: Model, image: Image) -> float:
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
    length = scale_length(model, first)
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
    ds = _FIRST_STEP
    end = "max_points"
    border = None  # the point just past a multiplier's crossing of 1 without a fold
    trail = np.array([point.u])  # every point's u, for the retrace check
    while len(points) < max_points:
        current = points[-1]
        found, new = _attempt(tracer, current, ds, smooth=ds > _KINK_STEP)
        if new is None:
            ds *= _RETRY
            if ds >= _SMALLEST_STEP:
                continue
            if current is border:
                _turn_back_at_a_border(points)
                border, ds = None, _KINK_STEP
                continue
            new, turned = _past_a_border(tracer, points)
            if new is None:
                end = "corrector"
                break
            if turned:
                current.special.append("fold")
            found, ds = [], _KINK_STEP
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
        border = new if _multiplier_leapt(current, new) else None
        model_new = tracer.model_at(tracer.state(new.u)[1])
        if tracer.rescale(points, scale_length(model_new, new.image), model_new.omega):
            trail = np.array([q.u for q in points])
        else:
            trail = _appended(trail, [q.u for q in found] + [new.u])
        if on_point is not None:
            on_point(new.u[2] * step)
        closed = _closed(points, trail, ds)
        if closed is not None:
            end = closed
            break
        if new.iterations <= _FEW_ITERATIONS:
            ds = min(_GROW * ds, 1.0)
        elif new.iterations >= _MANY_ITERATIONS:
            ds *= _SHRINK
    if len(points) > max_points:  # special points located on the last step
        points, end = points[:max_points], "max_points"
    return Branch(points, end, tracer)


def _attempt(tracer: Tracer, current: Point, ds: float, smooth: bool
             ) -> tuple[list[Point], Point | None]:
    """The special points of a step of ``ds`` from ``current`` and the point it
    reaches (None when the corrector fails, or, if ``smooth``, the step is not
    ``_smooth_step``)."""
    new = tracer.advance(current, ds, fresh=False)
    if new is not None and smooth and not _smooth_step(current, new):
        new = None
    if new is not None:
        return _step_points(tracer, current, new, ds)
    if current.family:  # the step may have crossed the end of the family
        return _leave_family(tracer, current, ds)
    return [], None


def _past_a_border(tracer: Tracer, points: list[Point]) -> tuple[Point | None, bool]:
    """The branch taken on past a border no arclength step crosses, from its last
    point (where, say, a stick phase appears or shrinks to nothing and DP jumps): an
    orbit solved afresh a little ahead in p, or, when none lies ahead (a nonsmooth
    fold: two orbits, one of each kind, lie on the near side), the one a little behind
    that is not on the arm the branch came along.  Returns the new point (None when
    neither is found) and whether the branch turned back.

    The new point's tangent points away from the border."""
    current = points[-1]
    z, p = tracer.state(current.u)
    sense = math.copysign(1.0, current.u[2] - points[-2].u[2])
    for turned in (False, True):
        side = -sense if turned else sense
        at = p + side * _KINK_STEP * tracer.scale[2]
        model = tracer.model_at(at)
        near = []
        if turned:  # the orbit of the arm the branch came along is not the other arm
            passed = min(points[-_ARM_LOOKBACK:],
                         key=lambda q: abs(tracer.state(q.u)[1] - at))
            try:
                orbit = solve_orbit(model, tracer.state(passed.u)[0], tracer.order,
                                    tracer.tolerance)
                near.append(np.array([orbit.x0, orbit.v0]))
            except NoConvergence:
                return None, True
        for guess in _guesses(z, tracer.scale[:2], turned):
            try:
                orbit = solve_orbit(model, guess, tracer.order, tracer.tolerance)
            except NoConvergence:
                continue
            found = np.array([orbit.x0, orbit.v0])
            far = np.any(np.abs(found - z) > _OTHER_ARM_SEARCH[-1] * tracer.scale[:2])
            known = any(np.all(np.abs(found - q) <= 1e-6 * tracer.scale[:2]) for q in near)
            if orbit.family or far or known:
                continue
            u = np.array([*(found / tracer.scale[:2]), at / tracer.scale[2]])
            point = tracer.finish(u, tracer.image(u), False, None)
            if point.tangent @ (u - current.u) < 0:
                point.tangent = -point.tangent
            return point, turned
    return None, True


def _guesses(z: np.ndarray, scale: np.ndarray, spread: bool):
    """z itself (unless ``spread``), then z offset along x and v by each of
    ``_OTHER_ARM_SEARCH`` times ``scale``."""
    if not spread:
        yield z
    for size in _OTHER_ARM_SEARCH:
        for direction in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            yield z + size * scale * np.array(direction)


def _smooth_step(current: Point, new: Point) -> bool:
    """Whether the step from ``current`` to ``new`` stays on one smooth branch: the
    tangent turns by less than ``_LEAST_TURN_COSINE`` allows, the new point lies near
    the predictor's line, and a multiplier crosses 1 (det(DP - I) changes sign) where,
    and only where, the parameter turns back (a fold).  A multiplier at 1 without a
    fold is a branch point, which a branch of a system without symmetry does not meet:
    far more often the step landed on another branch close by, so it is shortened until
    the crossing is either gone or within ``_KINK_STEP``.  A turn without a multiplier
    at 1 is a step that came back along another branch."""
    # a family member's x is set by the centring, not by the step: judge (v, p) alone
    first = 1 if current.family and new.family else 0
    tangent = current.tangent[first:] / np.linalg.norm(current.tangent[first:])
    if new.tangent[first:] @ tangent < _LEAST_TURN_COSINE * np.linalg.norm(
            new.tangent[first:]):
        return False
    travel = new.u[first:] - current.u[first:]
    along = travel @ tangent
    if np.linalg.norm(travel - along * tangent) > _MOST_DEVIATION * abs(along):
        return False
    if current.family or new.family:  # a family has a multiplier at 1 throughout
        return True
    folded = current.tangent[2] * new.tangent[2] < 0
    crossed = current.image.det_shifted(1.0) * new.image.det_shifted(1.0) < 0
    return folded == crossed


def _multiplier_leapt(current: Point, new: Point) -> bool:
    """Whether a multiplier crossed 1 from ``current`` to ``new`` without a fold."""
    if current.family or new.family or current.tangent[2] * new.tangent[2] < 0:
        return False
    return current.image.det_shifted(1.0) * new.image.det_shifted(1.0) < 0


def _turn_back_at_a_border(points: list[Point]) -> None:
    """Send the branch back from its last point, just past a multiplier's crossing of
    1 that no orbit lies beyond: a nonsmooth fold, relabelled so.

    Where DP jumps (a contact or a stick begins or ends on the way) a multiplier can
    leap across 1.  Then, as for a border collision of a piecewise-smooth map, the
    branch goes on when the count of real multipliers above 1 keeps its parity and
    turns back when it does not; but a branch point of a symmetric oscillator (a
    multiplier passing 1 steeply) looks the same over a short step, so the branch is
    first taken on, and turned back only where no orbit lies ahead."""
    last = points[-1]
    last.tangent = -last.tangent
    for point in reversed(points[:-1]):
        if "branch_point" in point.special:
            point.special[point.special.index("branch_point")] = "fold"
            break
        if point.special == []:
            break


def _appended(trail: np.ndarray, rows: list[np.ndarray]) -> np.ndarray:
    """``trail`` with ``rows`` after its rows (a copy in C: cheaper than building the
    array from every point again)."""
    return np.concatenate([trail, np.array(rows)]) if rows else trail


def _closed(points: list[Point], trail: np.ndarray, ds: float) -> str | None:
    """"isola" when the newest point is back at the first, passed the same way;
    "retrace" when it lies on the branch already traced (on the cubic through two
    earlier neighbours and their tangents), passed the other way; else None.

    The two arms of a sharp fold pass close to each other the other way, so nearness
    alone does not mean a retrace: the new point must lie on the earlier arc."""
    if len(points) <= _LEAST_POINTS_TO_CLOSE:
        return None
    new = points[-1]
    earlier = trail[:len(points) - 4]
    nearest = int(np.argmin(np.linalg.norm(earlier - new.u, axis=1)))
    same_way = new.tangent @ points[nearest].tangent > 0
    if same_way:
        first = nearest == 0 and np.linalg.norm(new.u - points[0].u) < _ISOLA_DISTANCE * ds
        return "isola" if first else None
    for a, b in ((nearest - 1, nearest), (nearest, nearest + 1)):
        if 0 <= a and b < len(earlier) and _on_arc(points[a], points[b], new.u):
            return "retrace"
    return None


def _on_arc(a: Point, b: Point, u: np.ndarray) -> bool:
    """Whether u lies on the cubic Hermite arc from ``a`` to ``b`` (their tangents as
    its ends' directions), to ``_ON_ARC`` of the arc's chord."""
    chord = b.u - a.u
    h = np.linalg.norm(chord)
    if h == 0.0:
        return False
    tau = (u - a.u) @ chord / h**2
    if not 0.0 <= tau <= 1.0:
        return False
    h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
    h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
    arc = h00 * a.u + h10 * h * a.tangent + h01 * b.u + h11 * h * b.tangent
    return np.linalg.norm(u - arc) <= _ON_ARC * h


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
    if new.family:  # the centred member stopped fitting between current and new
        return _leave_family(tracer, current, ds)
    # orbits that touch the springs stopped doing so: new is a family member
    new = tracer.finish(*tracer.centre(new.u, new.image), True, current.tangent,
                        new.iterations)
    end = _family_end_ahead(tracer, new, -new.tangent, math.inf)
    return ([end] if end is not None else []), new


def _family_end_ahead(tracer: Tracer, point: Point, towards: np.ndarray,
                      reach: float) -> Point | None:
    """The end of ``point``'s family when it lies ahead along ``towards`` within an
    arclength ``reach``, labelled with the edges it grazes; else None."""
    if tracer.model.k1 == 0.0 or tracer.model.k2 == 0.0:
        return None  # with one spring every shift away from it is an orbit: no end
    end = tracer.family_end(point)
    if end is None:
        return None
    ahead = (end.u - point.u) @ towards
    if not 0.0 < ahead <= reach:
        return None
    model = tracer.model_at(tracer.state(end.u)[1])
    end.special = _grazed_edges(model) + ["family_end"]
    return end


def _leave_family(tracer: Tracer, current: Point, ds: float
                  ) -> tuple[list[Point], Point | None]:
    """The step of ``ds`` from the family member ``current`` across the end of its
    family: the located end, and the orbit touching the springs a step beyond it (None
    when the end is not within the step or the step beyond fails).

    Past the end the centred member penetrates the springs; with unequal springs it is
    no orbit (the orbits there are shifted towards the softer spring), so the family's
    own corrector cannot cross the end and the branch is taken on from the end itself.
    """
    end = _family_end_ahead(tracer, current, current.tangent, _END_REACH * ds)
    if end is None:
        return [], None
    rest = ds - np.linalg.norm(end.u - current.u)
    regular = tracer.advance(end, max(rest, 0.1 * ds), family=False)
    return ([end], regular) if regular is not None else ([], None)


def _special_points(tracer: Tracer, current: Point, new: Point, ds: float) -> list[Point]:
    """The special points between two consecutive points, located, in arclength order."""
    before, after = tracer.tests(current), tracer.tests(new)
    found: list[tuple[float, Point]] = []
    folded = before["fold"] * after["fold"] < 0
    crossed = before["branch_point"] * after["branch_point"] < 0
    for name in SPECIAL_POINTS:
        f0, f1 = before[name], after[name]
        if not (math.isfinite(f0) and math.isfinite(f1)) or (f0 < 0) == (f1 < 0):
            continue
        if name == "branch_point" and folded:
            continue  # det(DP - I) changes sign at a fold as well
        if name == "fold" and not (crossed or current.family or new.family):
            continue  # the parameter turns at a kink, where no multiplier is 1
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
    length = scale_length(model, image)
    tracer = Tracer(model, parameter, order, tolerance, step, length)
    u = np.array([state[0] / length, state[1] / tracer.scale[1], p / step])
    jac = tracer.jacobian(image, tracer.dh_dp(u))
    _, _, vt = np.linalg.svd(jac)
    own = np.asarray(along, dtype=float) / tracer.scale
    own /= np.linalg.norm(own)
    span = vt[1:].T  # the two weakest directions: the null space there
    c = span.T @ own
    other = span @ np.array([-c[1], c[0]])
    return image, other * tracer.scale, order
