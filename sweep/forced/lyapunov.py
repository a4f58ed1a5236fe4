"""Lyapunov exponents of a forced run from the exact tangent map
(``docs/numerical-methods.md``, "Lyapunov exponents").

The tangent map of each forcing period is the stroboscopic map's exact Jacobian, with
the saltation matrix of every contact, reversal, stick and release
(``sweep._kernels.monodromy``); Benettin's QR renormalisation along a long run
(``sweep._kernels.tangent``) turns their product into the two exponents.  Smooth-only
Jacobians, finite differences across events and integrators stopped at callbacks are
what this replaces.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .._kernels.tangent import tangent_frequency, tangent_growth
from .._names import LYAPUNOV_DEFAULTS, attrs
from ..io.netcdf import global_attrs
from ..model import Params
from ..motion.checks import before_kernels, finite_float, model_record, whole_number


def lyapunov(params: Params, x0: float = 0.0, v0: float = 0.0, *,
             periods: int = LYAPUNOV_DEFAULTS["periods"],
             transient: int = LYAPUNOV_DEFAULTS["transient"],
             blocks: int = LYAPUNOV_DEFAULTS["blocks"]) -> xr.Dataset:
    """Both Lyapunov exponents of the forced motion from (x0, v0).

    Parameters
    ----------
    params : Params
        The oscillator with its forcing, f0 > 0 [N] and omega > 0 [rad/s].
    x0, v0 : float
        State [m], [m/s] at t = 0 (forcing phase 0).
    periods : int
        Forcing periods over which the exponents are averaged (>= ``blocks``).
    transient : int
        Forcing periods run first, through which the tangent vector turns toward its
        most expanding direction; they are not averaged.
    blocks : int
        The averaged periods are cut into this many blocks (>= 2); the standard error is
        the spread of the blocks' exponents over sqrt(blocks).

    Returns
    -------
    xarray.Dataset
        ``lyapunov`` [1/s] and ``lyapunov_stderr`` [1/s] on ``exponent`` (largest
        first); ``stick_periods``, the averaged periods with a stick (any makes the
        second exponent -inf exactly: a stick pins v and the tangent map has rank one;
        its standard error is then 0); ``x_end`` [m] and ``v_end`` [m/s], the state at
        the end (phase 0).  Global attribute ``kind = "lyapunov"``, the parameters,
        the start and the settings.  A chaotic motion has a positive first exponent; a
        stable periodic orbit of p periods has ln|mu| / (p T) of its Floquet
        multipliers mu; without friction the two add up to -c / m.

    Raises
    ------
    ValueError
        For free vibration (f0 = 0: no forcing period) and invalid settings; also when
        a period exceeds its event bound (chatter without end).
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a sweep.Params, got {type(params).__name__}")
    if params.f0 <= 0.0:
        raise ValueError("Lyapunov exponents are taken period by period of the forcing: "
                         f"f0 must be > 0 [N], got {params.f0} (free vibration has no "
                         "period)")
    x0 = finite_float("x0", x0, "m")
    v0 = finite_float("v0", v0, "m/s")
    blocks = whole_number("blocks", blocks, 2)
    periods = whole_number("periods", periods, blocks, "at least one per block")
    transient = whole_number("transient", transient, 0)
    model = model_record(params)
    before_kernels(tangent_growth)
    q = np.array([1.0, 0.0])
    x, v, _, ok = _grown(model, x0, v0, q, np.empty((2, transient)))
    logs = np.empty((2, periods))
    if ok:
        x, v, stuck, ok = _grown(model, x, v, q, logs)
    if not ok:
        raise ValueError("a forcing period exceeded its event bound (the motion chatters "
                         f"without end) from x0 = {x0:g} m, v0 = {v0:g} m/s")
    exponents, stderr = exponents_of(logs, 2.0 * math.pi / params.omega, blocks)
    ds = xr.Dataset(
        {"lyapunov": ("exponent", exponents, attrs("lyapunov", "lyapunov")),
         "lyapunov_stderr": ("exponent", stderr, attrs("lyapunov_stderr", "lyapunov")),
         "stick_periods": ((), np.int32(stuck), attrs("stick_periods", "lyapunov")),
         "x_end": ((), x, attrs("x_end", "lyapunov")),
         "v_end": ((), v, attrs("v_end", "lyapunov"))},
        coords={"exponent": ("exponent", np.arange(2, dtype=np.int32), attrs("exponent"))})
    ds.attrs.update(global_attrs("lyapunov"))
    ds.attrs.update(params.as_dict())
    ds.attrs.update(x0=x0, v0=v0, periods=periods, transient=transient, blocks=blocks,
                    method="Benettin QR renormalisation of the exact tangent map, period "
                           "by period")
    return ds


#: Forcing periods per call of the kernel: the unit of interruption (a long run answers
#: Ctrl-C within a call).
PERIODS_PER_CALL = 1000


def _grown(model, x, v, q, logs):
    """``tangent_growth`` into ``logs`` (2, n), ``PERIODS_PER_CALL`` periods a call."""
    nu = tangent_frequency(model)
    stuck = 0
    for first in range(0, logs.shape[1], PERIODS_PER_CALL):
        part = np.empty((2, min(PERIODS_PER_CALL, logs.shape[1] - first)))
        x, v, sticks, ok = tangent_growth(model, x, v, q, part, nu)
        logs[:, first:first + part.shape[1]] = part
        stuck += sticks
        if not ok:
            return x, v, stuck, False
    return x, v, stuck, True


def exponents_of(logs: np.ndarray, period: float,
                 blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """The exponents [1/s] and their standard errors from the per-period logarithms of
    the renormalisation (``logs`` (2, n), ``tangent_growth``) over a forcing period [s].

    The standard error is the largest of three measures, each right where the others
    fail: the spread of the blocks' exponents over sqrt(blocks), for a chaotic motion
    whose periods decorrelate; the range of the running sum about its mean growth
    (max - min of S_k - k S_n / n) over n T, for a regular motion, where the error is the
    difference of a bounded term between the run's ends (the tangent vector's phase
    about an orbit) that blocks of a whole number of its turns do not see; and the
    difference between the exponents of the run's two halves, for a motion still
    drifting (a family member approached algebraically as it grazes a spring: the
    exponent then converges like log(n) / n).  An exponent that is -inf (a collapsed
    tangent space) has standard error 0.
    """
    n = logs.shape[1]
    exponents = logs.sum(axis=1) / (n * period)
    stderr = np.zeros(2)
    for i in range(2):
        if np.isfinite(exponents[i]):
            means = [part.mean() / period for part in np.array_split(logs[i], blocks)]
            first, second = (part.mean() / period for part in np.array_split(logs[i], 2))
            bridge = np.cumsum(logs[i]) - np.arange(1, n + 1) * (exponents[i] * period)
            stderr[i] = max(np.std(means, ddof=1) / math.sqrt(blocks),
                            (max(bridge.max(), 0.0) - min(bridge.min(), 0.0)) / (n * period),
                            abs(first - second))
    return exponents, stderr
