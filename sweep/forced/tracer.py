"""The point of a branch and the map it is a fixed point of, scaled for continuation
(``docs/forced-response.md``, "Continuation of periodic orbits").

A point of a branch is u = (x, v, p): the orbit's state at forcing phase 0 and the
continued parameter p, scaled by (L, L omega_0, step) so that the three are comparable
(L a length of the first orbit, omega_0 the first frequency, step the largest step in p).
It solves H(u) = P(z; p) - z = 0.  The tangent of the branch is the null vector of
[DP - I | dH/dp], with DP exact and dH/dp a central difference of P; a family of orbits
in the gap (shift-invariant: DP - I has a zero column) is followed on (v, p) alone with
the member centred in the gap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._kernels import corrector
from .._kernels.record import Model
from .orbits import Image, centring_shift

#: Change of an orbit's size (or of omega) from the scales of x and v in use that
#: rescales them.
_RESCALE = 1.5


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

    def centre(self, u: np.ndarray, image: Image) -> tuple[np.ndarray, Image]:
        """The member of a family centred in the gap."""
        shift = centring_shift(self.model_at(self.state(u)[1]), image)
        u = u + np.array([shift / self.scale[0], 0.0, 0.0])
        return u, self.image(u)


def scale_length(model: Model, image: Image) -> float:
    """The length L [m] that scales x: the largest of the orbit's amplitude, the gap and
    the static deflection f0 / k under the stiffer spring (so that a branch climbing a
    resonance from a small orbit is not cut into steps of that orbit's size)."""
    stiffest = max(model.k1, model.k2)
    static = model.f0 / stiffest if stiffest > 0.0 else 0.0
    return max(0.5 * (image.x_max - image.x_min), model.l, static, 1e-300)
