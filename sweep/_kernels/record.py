"""The records the kernels take: the model, the time grid and a row of the case table.

Kernels receive the model as one ``Model`` record (numba compiles named tuples), built
here from a row of the case table (columns ``sweep._names.CASE_COLUMNS``) and nowhere
else, so no kernel unpacks a row by index of its own.
"""

from collections import namedtuple

from numba import njit

from .._names import CASE_COLUMNS, MODEL_FIELDS

#: The oscillator and its forcing: m [kg], k1, k2 [N/m], l [m], c [N s/m], ffmax [N],
#: f0 [N], omega [rad/s].
Model = namedtuple("Model", MODEL_FIELDS)
Model.__doc__ = "The oscillator's parameters, as the kernels take them."

#: Whether a force may drive a run, the driver's second code beside the stepper's:
#: FREE_VIBRATION (``is_free``) or FORCED_VIBRATION (f0 cos(omega t) or a sampled force;
#: f0 = 0 is allowed).  Given as a constant, it compiles every kernel a free run reaches
#: a second time, from the same source, with the forcing branches removed: free
#: vibration then pays nothing for forcing.
FREE_VIBRATION = 0
FORCED_VIBRATION = 1

#: The output grid: samples at k dt for k < n_regular, then t_end when dt does not
#: divide it; n_out samples in all.
TimeGrid = namedtuple("TimeGrid", ("t_end", "dt", "n_regular", "n_out"))
TimeGrid.__doc__ = "Output grid of a run: t_end [s], dt [s], n_regular, n_out."

#: How a steady state is sought: periods run before the first comparison, periods run
#: at most, the tolerance of the repeat (relative to the amplitude) and the highest
#: order p of a period-p orbit looked for.
SteadySettings = namedtuple("SteadySettings", ("transient", "max_periods", "tolerance",
                                               "max_order"))
SteadySettings.__doc__ = "How a steady state is sought (``steady.steady_state``)."

#: One run of the driver: the event log (rows ``drive.LOG_*``), the number of events in
#: it, the status code, where the mass came to rest (time [s], position [m]; NaN when
#: it did not) and whether the event log filled.
RunResult = namedtuple("RunResult", ("log", "n_events", "status", "rest_time",
                                     "rest_position", "event_limit_hit"))
RunResult.__doc__ = "What one run of the driver returns."

#: The stroboscopic map at one state: P(x0, v0) = (x, v) [m, m/s], DP (``jac``, 2 x 2)
#: and det DP from its factors (0 exactly with a stick), the extremes of x [m] on the
#: way, the counts of sliding reversals and stick entries, and the stick margin [N].
StrobeImage = namedtuple("StrobeImage", ("x", "v", "jac", "det", "x_max", "x_min",
                                         "reversals", "sticks", "margin"))
StrobeImage.__doc__ = "What the stroboscopic map returns."

#: Columns of the initial state, the clearance and the forcing amplitude in a case row.
X0 = CASE_COLUMNS.index("x0")
V0 = CASE_COLUMNS.index("v0")
L = CASE_COLUMNS.index("l")
F0 = CASE_COLUMNS.index("f0")
# the model's fields are the first columns of a row, in the same order
assert CASE_COLUMNS[:len(MODEL_FIELDS)] == MODEL_FIELDS


@njit(cache=True)
def model_of(row):
    """The ``Model`` of a case row (a float64 array in ``CASE_COLUMNS`` order)."""
    return Model(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7])


@njit(cache=True)
def with_forcing(model, f0, omega):
    """``model`` (a ``Model``) with the forcing f0 [N], omega [rad/s]."""
    return Model(model.m, model.k1, model.k2, model.l, model.c, model.ffmax, f0, omega)


@njit(cache=True)
def is_free(f0, n_force_samples):
    """Whether a run is free vibration: no harmonic forcing (f0 = 0 [N]) and no sampled
    force.  Such a run is driven with the code FREE_VIBRATION."""
    return not (f0 > 0.0 or n_force_samples > 0)


@njit(cache=True)
def sample_time(k, grid):
    """Time [s] of output sample k."""
    return k * grid.dt if k < grid.n_regular else grid.t_end
