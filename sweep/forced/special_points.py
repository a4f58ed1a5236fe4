"""The special points of a branch and the branches that start at them
(``docs/forced-response.md``, "Continuation of periodic orbits").

Special points are found where a test function (``indicators``) changes sign between
two points and then located by a secant-bisection search on the arclength from the
earlier point: fold (the tangent's p component), period doubling (det(DP + I)), branch
point (det(DP - I) without a fold), grazing of either edge (x_max - l, x_min), stick
onset (the stick margin of the velocity zeros) and the end of a family (l minus the
centred member's range), where the branch passes from orbits in the gap to orbits
that touch the springs or back.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._kernels.record import Model
from .._names import SPECIAL_POINTS
from .orbits import Image, in_gap
from .steps import advance, family_end
from .tracer import Point, Tracer, scale_length

#: Search iterations at most when a special point is located (bisection alone takes a
#: bracket of one step to the tolerance in about 40).
_LOCATE_ITERATIONS = 80
#: How far ahead (in steps) the end of a family is looked for when a step leaves it.
_END_REACH = 1.5


def indicators(tracer: Tracer, point: Point) -> dict[str, float]:
    """The test function of each special point at ``point`` (NaN where it does not apply)."""
    image, model = point.image, tracer.model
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


def locate(tracer: Tracer, start: Point, step: float, test: Callable[[Point], float],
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
            point = advance(tracer, start, trial)
            if point is not None:
                sigma = trial
                break
        else:
            return best
        best = point
        f = test(point)
        moved = abs(sigma - previous) if previous is not None else hi - lo
        resolution = tracer.tolerance * max(abs(tracer.state(point.u)[1]), 1.0)
        if f == 0.0 or min(moved, hi - lo) * tracer.scale[2] <= resolution:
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


def _grazed_edges(model: Model) -> list[str]:
    """The grazing names of the edges a spring begins at."""
    return [name for name, k in (("grazing_1", model.k1), ("grazing_2", model.k2)) if k > 0]


def step_points(tracer: Tracer, current: Point, new: Point, ds: float
                ) -> tuple[list[Point], Point | None]:
    """The special points of the step from ``current`` to ``new``, and the point the
    branch goes on from: ``new``, or, where the orbits start or stop fitting in the gap,
    ``new`` followed as a family, or the step redone with orbits that touch the springs
    from the located end of the family (None when that fails).

    The end of a family is where its centred member grazes both edges
    (``steps.family_end``).
    """
    model = tracer.model_at(tracer.state(new.u)[1])
    fits = in_gap(model, new.image.x_max, new.image.x_min)
    if not (new.family or fits) and new.image.x_max - new.image.x_min < model.l:
        # a member of a family that grazes a spring by a rounding error is as good an
        # orbit as the centred one, but ill-conditioned: follow the family instead
        fits = tracer.error(*tracer.centre(new.u, new.image)) <= tracer.tolerance
    if new.family == fits:
        return special_points(tracer, current, new, ds), new
    if new.family:  # the centred member stopped fitting between current and new
        return leave_family(tracer, current, ds)
    # orbits that touch the springs stopped doing so: new is a family member
    new = tracer.finish(*tracer.centre(new.u, new.image), True, current.tangent,
                        new.iterations)
    end = family_end_ahead(tracer, new, -new.tangent, math.inf)
    return ([end] if end is not None else []), new


def family_end_ahead(tracer: Tracer, point: Point, towards: np.ndarray,
                     reach: float) -> Point | None:
    """The end of ``point``'s family when it lies ahead along ``towards`` within an
    arclength ``reach``, labelled with the edges it grazes; else None."""
    if tracer.model.k1 == 0.0 or tracer.model.k2 == 0.0:
        return None  # with one spring every shift away from it is an orbit: no end
    end = family_end(tracer, point)
    if end is None:
        return None
    ahead = (end.u - point.u) @ towards
    if not 0.0 < ahead <= reach:
        return None
    model = tracer.model_at(tracer.state(end.u)[1])
    end.special = _grazed_edges(model) + ["family_end"]
    return end


def leave_family(tracer: Tracer, current: Point, ds: float
                 ) -> tuple[list[Point], Point | None]:
    """The step of ``ds`` from the family member ``current`` across the end of its
    family: the located end, and the orbit touching the springs a step beyond it (None
    when the end is not within the step or the step beyond fails).

    Past the end the centred member penetrates the springs; with unequal springs it is
    no orbit (the orbits there are shifted towards the softer spring), so the family's
    own corrector cannot cross the end and the branch is taken on from the end itself.
    """
    end = family_end_ahead(tracer, current, current.tangent, _END_REACH * ds)
    if end is None:
        return [], None
    rest = ds - np.linalg.norm(end.u - current.u)
    regular = advance(tracer, end, max(rest, 0.1 * ds), family=False)
    return ([end], regular) if regular is not None else ([], None)


def special_points(tracer: Tracer, current: Point, new: Point, ds: float) -> list[Point]:
    """The special points between two consecutive points, located, in arclength order."""
    before, after = indicators(tracer, current), indicators(tracer, new)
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
        point = locate(tracer, current, ds, lambda q, n=name: indicators(tracer, q)[n],
                       f0, f1)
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
