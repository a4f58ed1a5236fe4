"""Forced periodic orbits by shooting: Newton's method on the stroboscopic map with its
exact Jacobian, and the orbit's Floquet multipliers (``docs/numerical-methods.md``, "Periodic
orbits and their stability").

The map P takes the state at forcing phase 0 to the state ``order`` forcing periods
later; its Jacobian DP (the monodromy matrix) comes from the closed forms and the
saltation matrices of the events (``sweep._kernels.monodromy``), not from finite
differences.  An orbit that never touches a spring is one member of a family of shifts in
x: the member centred in the gap is returned, with the range of shifts that stay orbits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .._kernels.corrector import centring_shift as _centring_shift
from .._kernels.corrector import clear_of_springs, shooting_error
from .._kernels.monodromy import strobe_map
from .._kernels.record import Model, StrobeImage
from .._kernels.steady import orbit_outputs
from .._names import ORBIT_DEFAULTS, RESPONSE_DEFAULTS, RESPONSE_START, STEADY_OUTPUTS, attrs
from ..model import Params
from ..motion.checks import finite_float, model_record, whole_number
from .response import steady_dataset

#: Backtracking halves a Newton step at most this many times before taking it anyway.
_HALVINGS = 8


class NoConvergence(RuntimeError):
    """Newton's method on the stroboscopic map found no periodic orbit."""


@dataclass(frozen=True)
class Orbit:
    """A periodic orbit of the stroboscopic map and what is known of it.

    image : the map at the orbit (its state z at phase 0 [m, m/s], DP, det DP from its
    factors, the extremes of x, the reversals and sticks).  order : the forcing periods
    of the orbit.  multipliers : complex (2,), largest modulus first.  family : never
    touches a spring; shift_min, shift_max : the shifts [m] that keep a family member an
    orbit (NaN otherwise).  iterations, residual : Newton's count and final |P(z) - z|
    over the amplitude.
    """

    image: Image
    order: int
    multipliers: np.ndarray
    family: bool
    shift_min: float
    shift_max: float
    iterations: int
    residual: float

    @property
    def x0(self) -> float:
        return float(self.image.z[0])

    @property
    def v0(self) -> float:
        return float(self.image.z[1])

    @property
    def amplitude(self) -> float:
        return 0.5 * (self.image.x_max - self.image.x_min)

    @property
    def stable(self) -> bool:
        """Every multiplier inside the unit circle (a family's multiplier 1 aside)."""
        return is_stable(self.multipliers, self.family)


def is_stable(mu: np.ndarray, family: bool) -> bool:
    """Whether multipliers ``mu`` (largest modulus first) make an orbit stable: all
    inside the unit circle, a family's multiplier 1 aside."""
    moduli = np.abs(mu)
    return bool(np.all(moduli[1:] < 1.0) if family else np.all(moduli < 1.0))


def floquet_multipliers(jac: np.ndarray, det: float) -> np.ndarray:
    """Eigenvalues of the 2 x 2 monodromy matrix, largest modulus first (complex pairs:
    positive imaginary part first).  ``det`` is det DP as a product of its factors, so
    a stick gives the multiplier 0 exactly, and a triangular DP (a family) its diagonal."""
    if det == 0.0:
        pair = np.array([jac[0, 0] + jac[1, 1], 0.0], dtype=complex)
    elif jac[1, 0] == 0.0 or jac[0, 1] == 0.0:
        pair = np.array([jac[0, 0], jac[1, 1]], dtype=complex)
    else:
        half = 0.5 * (jac[0, 0] + jac[1, 1])
        disc = half * half - det
        if disc >= 0.0:
            big = half + math.copysign(math.sqrt(disc), half)  # no cancellation
            pair = np.array([big, det / big], dtype=complex)
        else:
            root = math.sqrt(-disc)
            pair = np.array([complex(half, root), complex(half, -root)])
    order = np.lexsort((-pair.imag, -np.abs(pair)))
    return pair[order]


@dataclass(frozen=True)
class Image:
    """The stroboscopic map at one state: P(z) [m, m/s], DP, det DP, the extremes of x
    [m] on the way, the sliding reversals and sticks, and the stick margin [N]
    (``_kernels.monodromy.strobe_map``)."""

    z: np.ndarray
    end: np.ndarray
    jac: np.ndarray
    det: float
    x_max: float
    x_min: float
    reversals: int
    sticks: int
    margin: float

    @classmethod
    def of(cls, model: Model, z, order: int) -> "Image":
        z = np.array(z, dtype=float)
        return cls.at(z, strobe_map(model, z[0], z[1], order))

    @classmethod
    def at(cls, z: np.ndarray, mapped: StrobeImage) -> "Image":
        """The Image of ``strobe_map``'s result ``mapped`` at the state z."""
        return cls(z, np.array([mapped.x, mapped.v]), mapped.jac, float(mapped.det),
                   float(mapped.x_max), float(mapped.x_min), int(mapped.reversals),
                   int(mapped.sticks), float(mapped.margin))

    def det_shifted(self, shift: float) -> float:
        """det(DP - shift I) = det DP - shift tr DP + shift^2: 0 where a multiplier is
        ``shift`` (1 at a fold or branch point, -1 at a period doubling)."""
        return self.det - shift * (self.jac[0, 0] + self.jac[1, 1]) + shift * shift

    @property
    def residual(self) -> np.ndarray:
        return self.end - self.z

    def error(self, omega: float) -> float:
        """max(|dx|, |dv| / omega) over the amplitude (absolute when the orbit is a
        point)."""
        dx, dv = self.residual
        return float(shooting_error(dx, dv, self.x_max, self.x_min, omega))


def in_gap(model: Model, x_max: float, x_min: float) -> bool:
    """Whether motion between x_min and x_max [m] meets no spring."""
    return bool(clear_of_springs(model.l, model.k1, model.k2, x_max, x_min))


def centring_shift(model: Model, image: Image) -> float:
    """The shift in x [m] that centres the orbit of ``image`` in the gap (with one
    spring: puts it l / 2 clear of that spring, ``_kernels.corrector.family_middle``)."""
    return float(_centring_shift(model.l, model.k1, model.k2, image.x_max, image.x_min))


def family_range(model: Model, image: Image) -> tuple[float, float]:
    """The shifts [m] of a centred family member that keep it clear of the springs."""
    if model.k1 > 0.0 and model.k2 > 0.0:
        half = 0.5 * (model.l - (image.x_max - image.x_min))
        return -half, half
    return (-image.x_min if model.k2 > 0.0 else -math.inf,
            model.l - image.x_max if model.k1 > 0.0 else math.inf)


def orbit_of(model: Model, image: Image, order: int, iterations: int) -> Orbit:
    """The ``Orbit`` at a converged ``image`` (a family member is centred first)."""
    family = in_gap(model, image.x_max, image.x_min)
    shift_min = shift_max = math.nan
    if family:
        image = Image.of(model, image.z + [centring_shift(model, image), 0.0], order)
        shift_min, shift_max = family_range(model, image)
    return Orbit(image, order, floquet_multipliers(image.jac, image.det), family, shift_min,
                 shift_max, iterations, image.error(model.omega))


def newton_step(image: Image) -> np.ndarray:
    """The least-squares solution dz of (DP - I) dz = -(P(z) - z) (a family's DP - I
    has an exactly zero x column: its step leaves x alone)."""
    return -np.linalg.lstsq(image.jac - np.eye(2), image.residual, rcond=None)[0]


def solve_orbit(model: Model, guess: Sequence[float], order: int = 1,
                tolerance: float = ORBIT_DEFAULTS["tolerance"],
                max_iterations: int = ORBIT_DEFAULTS["max_iterations"]) -> Orbit:
    """Newton's method on P^order(z) = z from ``guess`` (x [m], v [m/s] at phase 0).

    Each step (``newton_step``) is halved while it does not lower the residual.  Raises
    ``NoConvergence`` when the residual is not below ``tolerance`` after
    ``max_iterations`` steps, or the run from a trial state is cut short.
    """
    image = Image.of(model, guess, order)
    res = image.error(model.omega)
    iterations = 0
    while not res <= tolerance:
        if iterations == max_iterations or not math.isfinite(res):
            raise NoConvergence(
                f"Newton's method on the stroboscopic map did not converge: residual "
                f"{res:.3g} (tolerance {tolerance:g}) after {iterations} iterations, at "
                f"x = {image.z[0]:.6g} m, v = {image.z[1]:.6g} m/s (omega = "
                f"{model.omega:g} rad/s, f0 = {model.f0:g} N)")
        iterations += 1
        if image.x_max - image.x_min < model.l and not in_gap(model, image.x_max,
                                                               image.x_min):
            # Newton approaches a family only linearly, through members that graze a
            # spring ever less: try the member shifted to the middle of the gap first
            centred = Image.of(model, image.z + [centring_shift(model, image), 0.0], order)
            if centred.error(model.omega) < res:
                image, res = centred, centred.error(model.omega)
                continue
        step = newton_step(image)
        for _ in range(_HALVINGS):
            trial = Image.of(model, image.z + step, order)
            if trial.error(model.omega) < res:
                break
            step *= 0.5
        image, res = trial, trial.error(model.omega)
    return orbit_of(model, image, order, iterations)


def warm_start(model: Model, x0: float, v0: float, periods: int) -> np.ndarray:
    """The stroboscopic state after ``periods`` forcing periods from (x0, v0)."""
    return Image.of(model, (x0, v0), periods).end


def _check_guess(guess) -> np.ndarray:
    try:
        z = np.asarray(guess, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"guess must be (x0 [m], v0 [m/s]), got {guess!r}") from None
    if z.shape != (2,) or not np.all(np.isfinite(z)):
        raise ValueError(f"guess must be two finite numbers (x0 [m], v0 [m/s]), got "
                         f"{guess!r}")
    return z


def check_forced(params: Params) -> Params:
    """``params`` as a forced oscillator (f0 > 0, omega > 0), or a one-line error."""
    if not isinstance(params, Params):
        raise ValueError(f"params must be a sweep.Params, got {type(params).__name__}")
    if not params.f0 > 0.0 or not params.omega > 0.0:
        raise ValueError(f"a periodic orbit needs forcing: f0 > 0 [N] and omega > 0 "
                         f"[rad/s], got f0 = {params.f0:g}, omega = {params.omega:g}")
    return params


def periodic_orbit(params: Params, guess: Sequence[float] | None = None, order: int = 1,
                   tolerance: float = ORBIT_DEFAULTS["tolerance"], *, dt: float = 1e-3,
                   max_iterations: int = ORBIT_DEFAULTS["max_iterations"],
                   poincare: int = RESPONSE_DEFAULTS["poincare"]) -> xr.Dataset:
    """The forced periodic orbit of period ``order`` x 2 pi / omega near ``guess``, by
    Newton's method on the stroboscopic map with the exact monodromy matrix.

    Parameters
    ----------
    params : Params
        The oscillator with its forcing, f0 > 0 [N] and omega > 0 [rad/s].
    guess : (float, float), optional
        Starting state (x [m], v [m/s]) at forcing phase 0.  Without one, Newton starts
        from the state reached after a short simulation (``ORBIT_DEFAULTS["warm_up"]``
        response periods from rest at x = 0).
    order : int
        Period of the orbit in forcing periods (2: a period-doubled orbit).
    tolerance : float
        Newton stops when |P(z) - z| <= tolerance x the amplitude (v divided by omega).
    dt : float
        Output step [s] of the simulated orbit.
    max_iterations : int
        Newton iterations at most; past them ``NoConvergence`` is raised.
    poincare : int
        Stroboscopic samples kept (the orbit's ``order`` points, repeated).

    Returns
    -------
    xarray.Dataset
        The layout of ``steady_state``: the orbit simulated over one period (time from
        phase 0), its ``steady_*`` metrics and ``steady_poincare_*`` points, plus
        ``orbit_x0``, ``orbit_v0``, ``multiplier_real`` and ``multiplier_imag`` on
        ``multiplier`` (2, largest modulus first), ``stable``, ``family`` (the orbit
        never touches a spring: the member centred in the gap, with
        ``family_shift_min`` and ``family_shift_max``), ``newton_iterations`` and
        ``newton_residual``.

    Raises
    ------
    NoConvergence
        When Newton's method does not converge (no orbit is returned).
    """
    check_forced(params)
    order = whole_number("order", order, 1, "forcing periods")
    tolerance = finite_float("tolerance", tolerance, "1")
    if not tolerance > 0.0:
        raise ValueError(f"tolerance must be > 0, got {tolerance:g}")
    model = model_record(params)
    if guess is None:
        z = warm_start(model, RESPONSE_START["x0"], RESPONSE_START["v0"],
                       ORBIT_DEFAULTS["warm_up"] * order)
    else:
        z = _check_guess(guess)
    orbit = solve_orbit(model, z, order, tolerance, int(max_iterations))
    return orbit_dataset(params, orbit, tolerance, dt, poincare)


def orbit_dataset(params: Params, orbit: Orbit, tolerance: float, dt: float,
                  poincare: int) -> xr.Dataset:
    """The Dataset of ``periodic_orbit`` for a solved ``orbit``."""
    out = np.full(len(STEADY_OUTPUTS), np.nan)
    strobe = np.full((2, poincare), np.nan)
    orbit_outputs(model_record(params), orbit.x0, orbit.v0, orbit.order, out, strobe)
    ds = steady_dataset(params, orbit.x0, orbit.v0, orbit.order, out, strobe, dt)
    values = {
        "multiplier_real": ("multiplier", orbit.multipliers.real),
        "multiplier_imag": ("multiplier", orbit.multipliers.imag),
        "stable": np.int8(orbit.stable), "family": np.int8(orbit.family),
        "family_shift_min": orbit.shift_min, "family_shift_max": orbit.shift_max,
        "newton_iterations": np.int32(orbit.iterations), "newton_residual": orbit.residual,
    }
    for name, value in values.items():
        dims, data = value if isinstance(value, tuple) else ((), value)
        ds[name] = (dims, data, attrs(name))
    ds = ds.assign_coords(multiplier=("multiplier", np.arange(2, dtype=np.int32),
                                      attrs("multiplier")))
    ds.attrs.update(steady_found=1, order=orbit.order, tolerance=tolerance,
                    steady_method="shooting: Newton on the stroboscopic map with the "
                                  "exact monodromy matrix")
    return ds
