"""Branches of forced periodic orbits by pseudo-arclength continuation in omega or f0,
through folds, with their stability and special points (``docs/forced-response.md``,
"Continuation of periodic orbits").

``trace`` follows one branch: it chooses each step's length and decides whether the
point a step reaches is on the branch.  The parts it uses are modules of their own: the
scaled point, the map and the tangent (``tracer``), one predictor-corrector step and
the end of a family (``steps``), the special points between two points and the
branches that start at them (``special_points``).

A step is redone shorter when it turns too far, strays from its predictor or has a
multiplier cross 1 without a fold (it has likely landed on a neighbouring branch); x and
v are rescaled as the orbit grows; a family's end is crossed from the located end; a
border that no step crosses (DP jumps where a stick phase or a contact appears) is
passed, or turned at, by solving the orbit afresh beside it; a branch that comes back
along itself is stopped (``docs/forced-response.md``, "How a branch stays on itself").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._kernels.record import Model
from .orbits import Image, NoConvergence, in_gap, solve_orbit
from .special_points import leave_family, locate, step_points
from .steps import advance
from .tracer import Point, Tracer, scale_length

#: The parameters a branch can be continued in.
PARAMETERS = ("omega", "f0")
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


@dataclass
class Branch:
    """The points of a branch in order, and why it ended."""

    points: list[Point]
    end: str
    tracer: Tracer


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
            edge = locate(tracer, current, ds, lambda q: q.u[2] - bound,
                          current.u[2] - bound, p_new - bound)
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
    new = advance(tracer, current, ds, fresh=False)
    if new is not None and smooth and not _smooth_step(current, new):
        new = None
    if new is not None:
        return step_points(tracer, current, new, ds)
    if current.family:  # the step may have crossed the end of the family
        return leave_family(tracer, current, ds)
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
