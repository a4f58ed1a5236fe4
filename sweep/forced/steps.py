"""One step along a branch: the predictor and the corrector, and the end of a family of
orbits in the gap (``docs/forced-response.md``, "Continuation of periodic orbits").

The predictor goes along the branch's tangent; the corrector is Newton's method on
H(u) = 0 together with the arclength condition t . (u - u_predicted) = 0 (jitted:
``sweep._kernels.corrector``), a family on (v, p) with its member centred.
"""

from __future__ import annotations

import numpy as np

from .._kernels import corrector
from .orbits import Image
from .tracer import Point, Tracer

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
#: Step of the central differences of a family's equations, in scaled units.
_FAMILY_DIFFERENCE = 1e-7


def correct(tracer: Tracer, predicted: np.ndarray, tangent: np.ndarray, dh_dp: np.ndarray,
            family: bool) -> tuple[np.ndarray, Image, int] | None:
    """Newton on H(u) = 0, tangent . (u - predicted) = 0 from ``predicted``; a
    family on (v, p) with x centred.  None when it does not converge.

    The first steps reuse ``dh_dp`` (a chord method: dH/dp costs two runs of the
    map); later ones recompute it, which a branch point needs (there the bordered
    system is nearly singular and the chord's error in dH/dp is amplified).  A step
    is halved while it does not lower the residual (``_kernels.corrector``).
    """
    start = np.array([predicted, tangent, [dh_dp[0], dh_dp[1], 0.0]])
    settings = corrector.CorrectorSettings(float(tracer.tolerance), _CORRECTOR_ITERATIONS,
                                           _CHORD_ITERATIONS, _HALVINGS)
    converged, u, iterations, mapped = corrector.correct(
        tracer.model, tracer.which, tracer.order, start, tracer.scale, settings, family)
    if not converged:
        return None
    return u, Image.at(tracer.state(u)[0], mapped), iterations


def advance(tracer: Tracer, point: Point, step: float, tangent: np.ndarray | None = None,
            family: bool | None = None, fresh: bool = True) -> Point | None:
    """The corrected point an arclength ``step`` from ``point`` along ``tangent``
    (its own by default), in ``family`` mode (its own by default).  Unless
    ``fresh``, the new point keeps ``point``'s dH/dp when the corrector converged
    within its chord steps and that dH/dp is less than ``_H_REUSE`` points old (it
    costs two runs of the map; a located special point always gets a fresh one)."""
    tangent = point.tangent if tangent is None else tangent
    family = point.family if family is None else family
    predicted = point.u + step * tangent
    found = correct(tracer, predicted, tangent, point.dh_dp, family)
    if found is None:
        return None
    u, image, iterations = found
    if np.linalg.norm(u - predicted) > _STRAY * step:
        return None  # converged on the plane, but far from the branch: another one
    if not fresh and iterations <= _CHORD_ITERATIONS and point.dh_dp_age + 1 < _H_REUSE:
        return tracer.finish(u, image, family, tangent, iterations, point.dh_dp,
                             point.dh_dp_age + 1)
    return tracer.finish(u, image, family, tangent, iterations)


def family_end(tracer: Tracer, point: Point) -> Point | None:
    """The member of ``point``'s family (centred) whose range is the gap: Newton on
    (H_v, range - l) = 0 in (v, p) with the derivatives by differences (past the
    end the centred orbit penetrates the springs and is no orbit, so the
    arclength corrector of a family cannot be used there)."""
    def equations(u):
        u, image = tracer.centre(u, tracer.image(u))
        spare = image.x_max - image.x_min - tracer.model.l
        return u, image, np.array([image.residual[1] / tracer.scale[1],
                                   spare / tracer.scale[0]])
    u = point.u.copy()
    for iteration in range(_CORRECTOR_ITERATIONS):
        u, image, values = equations(u)
        if not np.all(np.isfinite(values)):
            return None
        if abs(values[1]) <= tracer.tolerance and tracer.error(u, image) <= tracer.tolerance:
            return tracer.finish(u, image, True, point.tangent, iteration)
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
