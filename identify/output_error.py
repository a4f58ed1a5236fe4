"""Output error: the parameters and initial states whose simulated x(t) matches the
measured x (``docs/identification.md``).

The equation-error fit (``identify.fit``) regresses m a - f on x and v, and both of
those regressors carry noise (x measured, v estimated from it through a filter that
smooths every kink): least squares then leans (errors in variables).  Here nothing
noisy enters as a regressor: the model is simulated exactly (``sweep``'s closed-form
stepper, stick rule and events) from a fitted initial state of each record under the
record's own force, and the residual is simulated minus measured x.  With white noise
and a this is the maximum-likelihood estimate, and its Wald intervals, from the
Jacobian of that residual, are the right size.

The residual holds every sample of x and the samples of a away from friction's jumps
(where a jump crossing a sample would make the residual jump with the parameters),
each signal weighted by its noise: first the samples the equation error used, away
from the velocity zeros of an estimated v, then, once fitted, every sample but a few
about each jump of the fitted simulation, with one more Gauss-Newton step (not under
a noisy measured force, whose noise moves the simulated jumps).  A record
driven by a measured, noisy force is cut into stretches of a few periods, each
simulated from its own fitted state (multiple shooting): the force's noise then moves
the simulation only within a stretch, not over the whole record.

``sweep`` keeps the paper's gap [0, l]: each run is made in x - x_gap and shifted back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import optimize

from .data import Signals
from .derivative import force_noise, noise_level
from .simulated import Record, away_from_jumps, initial_state, piece, simulate, stretches

#: Parameters the output error can adjust, in the order of its vector.
ORDER = ("k1", "k2", "c", "ffmax", "f_bias", "m", "x_gap", "l", "x_upper")
#: Parameters that are >= 0.
NON_NEGATIVE = ("k1", "k2", "c", "ffmax", "m", "l")
#: The fit is kept when the rms of its residual in x and in a is at most
#: min(TRACKING, 1 + TRACKING_SLACK + TRACKING_Z / sqrt(n)) times the noise each signal
#: shows apart from the model, n the samples of that signal in the residual (above it the
#: model does not follow the record, and Wald intervals would mean nothing).  Good fits
#: lie within about 1 % of 1 at 2e4 samples, the spread falling as 1/sqrt(n); a wrong
#: minimum of a long record can follow x to 1.1 times its noise.
TRACKING = 1.3
TRACKING_SLACK = 0.03
TRACKING_Z = 5.0
#: Relative step of the difference Jacobian: the exact stepper is smooth to rounding.
DIFF_STEP = 1e-7
#: Fraction of each record on which the initial states are fitted first, the
#: parameters held: the start of a record fixes its phase.
START = 0.1
#: Noisy copies of a measured force drawn for its share of the covariance.
FORCE_DRAWS = 32


@dataclass
class OutputErrorFit:
    """Estimates by output error with Wald standard errors, per-record initial states,
    and how well the simulation follows x."""

    values: dict[str, float]
    stderr: dict[str, float]
    covariance: np.ndarray
    names: list[str]
    #: Each record's initial state (x0 [m], v0 [m/s]).
    states: list[tuple[float, float]]
    rms_x: float
    rms_x_start: float
    noise_x: float
    evaluations: int
    accepted: bool
    why: str = ""
    #: Each record's simulated minus measured x [m].
    residuals: list[np.ndarray] = field(default_factory=list, repr=False)
    #: The stretches shot: (record index, its samples, the stretch's initial state).
    stretches: list[tuple[int, slice, tuple[float, float]]] = field(default_factory=list,
                                                                     repr=False)
    #: Sum of squares of the residual weighted by the measured noise, and its length:
    #: the likelihood that decides which terms the model holds.
    chi2: float = math.nan
    n_residuals: int = 0
    #: The weighted residual's Jacobian at the fit (parameters, then each stretch's
    #: state), the residual itself and the stretches as simulated: what ``score``
    #: linearises about.
    jacobian: np.ndarray | None = field(default=None, repr=False)
    weighted_residual: np.ndarray | None = field(default=None, repr=False)
    records: list[Record] = field(default_factory=list, repr=False)
    #: The residual changes drawn from a measured force's noise (None without one).
    force_changes: np.ndarray | None = field(default=None, repr=False)
    #: Each record's samples of a in the residual (None: x alone), for a refit.
    used_a: list[np.ndarray | None] = field(default_factory=list, repr=False)


class _Vector:
    """The map between the adjusted parameters with each record's (x0, v0) and one
    vector, with bounds."""

    def __init__(self, free: list[str], fixed: dict[str, float], n_records: int):
        self.free, self.fixed, self.n_records = free, fixed, n_records

    def values(self, p) -> dict[str, float]:
        d = self.fixed | dict(zip(self.free, p[: len(self.free)]))
        if "l" in d and "x_gap" in self.free:
            d["x_upper"] = d["x_gap"] + d["l"]
        return d

    def states(self, p) -> list[tuple[float, float]]:
        s = p[len(self.free):]
        return [(float(s[2 * i]), float(s[2 * i + 1])) for i in range(self.n_records)]

    def pack(self, values, states) -> np.ndarray:
        return np.array([values[n] for n in self.free] + [v for s in states for v in s])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lower = [0.0 if n in NON_NEGATIVE else -np.inf for n in self.free]
        upper = [np.inf] * len(self.free)
        for i, n in enumerate(self.free):
            if n == "x_upper":
                lower[i] = self.fixed["x_gap"]  # only spring 1 is in play
            elif n == "x_gap" and "l" not in self.free:
                upper[i] = self.fixed["x_upper"]  # only spring 2 is in play
        free_states = [np.inf] * (2 * self.n_records)
        return np.array(lower + [-np.inf] * len(free_states)), np.array(upper + free_states)


def fit(signals: list[Signals], start: dict[str, float], free: list[str],
        windows: list[int], used_a: list[np.ndarray] | None = None) -> OutputErrorFit:
    """Adjust the parameters ``free`` (names of ``ORDER``; the edges as x_gap and l when
    both springs are in play) and each stretch's initial state (``stretches``), from
    ``start`` (every value of ``ORDER`` but l), so that the simulated x, and a on the
    samples ``used_a`` of each record (none: x alone), match the records'."""
    used_a = used_a or [None] * len(signals)
    pieces, records = [], []
    for i, (sig, window, used) in enumerate(zip(signals, windows, used_a)):
        noise_x, noise_a = measured_noise(sig, start["m"])
        # noise-free records: weights on the scale of the signal's own rounding
        noise_x = max(noise_x, 1e-12 * float(np.max(np.abs(sig.x))), 1e-300)
        noise_a = max(noise_a, 1e-12 * float(np.max(np.abs(sig.a))), 1e-300)
        for part in stretches(sig):
            part_sig = piece(sig, part)
            records.append(Record(part_sig, *initial_state(part_sig, window),
                                  None if used is None else used[part], noise_x, noise_a))
            pieces.append((i, part))
    fixed = {n: v for n, v in start.items() if n not in free}
    vec = _Vector(free, fixed, len(records))
    values0 = dict(start) | {"l": start["x_upper"] - start["x_gap"]}
    lower, upper = vec.bounds()

    def residual(p, stage=1.0, on=records):
        return _stacked(on, vec.values(p), vec.states(p), stage)

    # the states alone on a short start, then everything on growing stretches
    p = np.clip(vec.pack(values0, [(r.x0, r.v0) for r in records]), lower, upper)
    k = len(free)

    def of_states(s):
        return residual(np.r_[p[:k], s], START)

    fun, jac = _jacobian(of_states, 0, _rows(records, START))
    states = optimize.least_squares(fun, p[k:], x_scale="jac", jac=jac)
    p[k:] = states.x
    x_errors = _x_errors(records, residual(p))
    fun, jac = _jacobian(residual, k, _rows(records, 1.0), upper)
    res = optimize.least_squares(fun, p, bounds=(lower, upper), x_scale="jac", jac=jac,
                                 max_nfev=200)
    p, r, J = res.x, res.fun, res.jac
    evaluations = states.nfev + res.nfev + states.njev * 2 + res.njev * (k + 2)
    if _away_from_jumps(records, vec.values(p), vec.states(p), J, _covariance(J, r, p.size)):
        p, r, J = _step_on_new_samples(residual, k, records, p, (lower, upper))
        evaluations += k + 4
    changes = _force_noise_changes(records, lambda on: residual(p, on=on) - r,
                                   vec.values(p)["m"])
    cov = _covariance(J, r, p.size) + force_share(J, changes)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    values = vec.values(p)
    stderr = dict(zip(free, sd[:k]))
    errors = _x_errors(records, r)
    rms, noise_x = _rms(np.concatenate(errors)), _rms(np.array([rec.noise_x for rec in records]))
    accepted, why = True, ""
    n_x = sum(rec.n for rec in records)
    n_a = sum(int(rec.used_a.sum()) for rec in records if rec.used_a is not None)
    for signal, ratio, n in (("x", rms / noise_x, n_x), ("a", _rms_of_a(records, r), n_a)):
        limit = tracking_limit(n)
        if not ratio <= limit:
            accepted = False
            why = (f"the simulated model follows {signal} to {ratio:.3g} times the noise "
                   f"{signal} shows apart from the model (at most {limit:.3g} follows the "
                   f"data at {n} samples)")
            break
    shot = [(i, part, state) for (i, part), state in zip(pieces, vec.states(p))]
    firsts = [next(state for j, part, state in shot if j == i) for i in range(len(signals))]
    by_record = [np.concatenate([e for (j, _), e in zip(pieces, errors) if j == i])
                 for i in range(len(signals))]
    return OutputErrorFit(values, stderr, cov[:k, :k], list(free), firsts, rms,
                          _rms(np.concatenate(x_errors)), noise_x, int(evaluations),
                          accepted, why, by_record, shot, float(r @ r), int(r.size),
                          J, r, records, changes, _per_record(records, pieces, signals))


def _away_from_jumps(records: list[Record], values: dict[str, float], states,
                     J: np.ndarray, cov: np.ndarray) -> bool:
    """Each record's samples of a set to those away from the fitted simulation's
    friction jumps (``simulated.away_from_jumps``), each jump's time known from the
    standard error of the simulated v (from x's rows of the Jacobian J, differenced in
    time, and the covariance cov); True where that changed any.

    The samples a record starts with are the equation error's, away from the velocity
    zeros of an estimated v: half its filter's window about each, which leaves out the
    deepest part of every swing (14 % of a record that turns often).  The simulation
    places its jumps to a fraction of a sample, unless a noisy force drives it."""
    changed = False
    for (rec, of_x, _), state in zip(list(_layout(records)), states):
        # a noisy measured force moves the simulated jumps by more than the parameters'
        # covariance says (by its own noise, within each stretch): such a record keeps
        # the equation error's samples
        if rec.used_a is None or force_noise(rec.sig.f, rec.sig.harmonic):
            continue
        # the simulated v's sensitivities, [m/s per unit of each parameter and state]
        dv = np.gradient(J[of_x] * rec.noise_x, rec.sig.dt, axis=0)
        spread_v = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", dv, cov, dv), 0.0))
        keep = away_from_jumps(values, rec, *state, spread_v)
        changed |= not np.array_equal(keep, rec.used_a)
        rec.used_a = keep
    return changed


def _step_on_new_samples(residual, n_params: int, records: list[Record], p: np.ndarray,
                         bounds):
    """One Gauss-Newton step from the fit ``p`` on the records' new samples of a (the
    fit moves by a fraction of its standard errors when samples are added): (p, the
    residual and the Jacobian there), the step taken only where it lowers the sum of
    squares."""
    fun, jac = _jacobian(residual, n_params, _rows(records, 1.0), bounds[1])
    r = fun(p)
    J = jac(p)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0.0] = 1.0
    trial = np.clip(p + np.linalg.lstsq(J / scale, -r, rcond=None)[0] / scale, *bounds)
    r_trial = residual(trial)
    if r_trial @ r_trial < r @ r:
        return trial, r_trial, J
    return p, r, J


def _per_record(records: list[Record], pieces, signals) -> list[np.ndarray | None]:
    """Each signal's samples of a in the residual, from its stretches'."""
    out = []
    for i, sig in enumerate(signals):
        parts = [(part, rec.used_a) for rec, (j, part) in zip(records, pieces) if j == i]
        if any(used is None for _, used in parts):
            out.append(None)
            continue
        used = np.zeros(len(sig.x), bool)
        for part, keep in parts:
            used[part] = keep
        out.append(used)
    return out


def _stacked(records: list[Record], values: dict[str, float], states, stage: float = 1.0):
    """The weighted residual of every stretch, each simulated from its state, on a
    fraction ``stage`` of each."""
    out = []
    for rec, (x0, v0) in zip(records, states):
        n = rec.stage_length(stage)
        out.append(rec.residual(*simulate(values, rec, x0, v0, n), n))
    return np.concatenate(out)


def score(fit: OutputErrorFit, name: str, step: float, signed: bool = False):
    """What adding the term ``name`` (held at 0 in ``fit``) would do, linearised: one
    Gauss-Newton step from the fit with the term's column by a forward difference of
    ``step``.  Returns the fall of the chi-square, taken no larger than the term's
    squared Wald statistic (its variance with a measured force's share), and the step of
    each adjusted parameter (both zero when the term, unless ``signed``, would go below
    0)."""
    states = [state for *_, state in fit.stretches]
    r0 = fit.weighted_residual
    column = (_stacked(fit.records, fit.values | {name: step}, states) - r0) / step
    J = np.column_stack([fit.jacobian, column])
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0.0] = 1.0
    delta = np.linalg.lstsq(J / scale, -r0, rcond=None)[0] / scale
    if not signed and delta[-1] <= 0.0:
        return 0.0, dict.fromkeys(fit.names, 0.0)
    after = r0 + J @ delta
    variance = (_covariance(J, after, J.shape[1]) + force_share(J, fit.force_changes))[-1, -1]
    fall = min(float(r0 @ r0 - after @ after), delta[-1] ** 2 / max(variance, 1e-300))
    return fall, dict(zip(fit.names, delta))


def tracking_limit(n: int) -> float:
    """The largest ratio of a residual's rms to the measured noise that still follows
    the data, for n samples of the signal (``TRACKING``)."""
    return min(TRACKING, 1.0 + TRACKING_SLACK + TRACKING_Z / math.sqrt(max(n, 1)))


def fitted_record(fit: OutputErrorFit, sig: Signals, index: int):
    """The fitted model's x [m] and a [m/s^2] over record ``index`` (its signals
    ``sig``), each stretch simulated from its fitted state."""
    parts = [simulate(fit.values, Record(piece(sig, part), *state), *state)
             for i, part, state in fit.stretches if i == index]
    return np.concatenate([x for x, _ in parts]), np.concatenate([a for _, a in parts])


def _rows(records: list[Record], stage: float) -> list[slice]:
    """Each record's rows in the stacked residual on a fraction ``stage`` of it."""
    return [slice(of_x.start, (of_a or of_x).stop)
            for _, of_x, of_a in _layout(records, stage)]


def _jacobian(residual, n_params: int, rows: list[slice], upper=None):
    """``residual`` remembering its last value, and its forward-difference Jacobian at
    p, whose vector holds ``n_params`` parameters then each stretch's (x0, v0), the
    stretch's residual in ``rows``: a column per parameter, and one evaluation for the
    x0 (and one for the v0) of every stretch at once, since a stretch's state moves only
    its own rows."""
    last = {}

    def at(p):
        # least_squares asks for the residual at p just before its Jacobian there
        if last.get("p") is None or not np.array_equal(last["p"], p):
            last["p"], last["r"] = p.copy(), residual(p)
        return last["r"]

    def jac(p, *_):
        r0 = at(p)
        J = np.zeros((r0.size, p.size))
        h = DIFF_STEP * np.where(p >= 0.0, 1.0, -1.0) * np.maximum(1.0, np.abs(p))
        if upper is not None:
            h = np.where(p + h > upper, -h, h)
        for j in range(n_params):
            step = p.copy()
            step[j] += h[j]
            J[:, j] = (residual(step) - r0) / (step[j] - p[j])
        for s in (0, 1):
            step = p.copy()
            cols = n_params + 2 * np.arange(len(rows)) + s
            step[cols] += h[cols]
            dr = residual(step) - r0
            for col, of in zip(cols, rows):
                J[of, col] = dr[of] / (step[col] - p[col])
        return J

    return at, jac

def force_share(J: np.ndarray, changes: np.ndarray | None) -> np.ndarray:
    """The covariance the force's noise adds: each drawn residual change (a row of
    ``changes``) mapped onto the parameters by the linear least squares of J."""
    if changes is None:
        return np.zeros((J.shape[1], J.shape[1]))
    # every draw's step from one factorisation of J
    steps = np.linalg.lstsq(J, changes.T, rcond=None)[0].T
    return steps.T @ steps / len(changes)


def _force_noise_changes(records, change, m) -> np.ndarray | None:
    """The residual changes that a measured force's noise makes (None without it).

    The simulation is driven by the measured force, so its noise moves the simulated x
    as a slow, correlated error that the white-noise covariance does not hold.  Its
    share is drawn: ``FORCE_DRAWS`` copies of the force with white noise at its
    estimated level, each one's change of the residual a row (``force_share`` maps them
    onto the parameters).  The direct term f/m in a is white and is already in the
    weight of a, so it is taken out."""
    levels = [force_noise(rec.sig.f, rec.sig.harmonic) for rec in records]
    if not any(levels):
        return None
    rng = np.random.default_rng(0)
    changes = []
    for _ in range(FORCE_DRAWS):
        noise = [level * rng.standard_normal(rec.n) for rec, level in zip(records, levels)]
        moved = [rec if not level else replace(rec, sig=replace(rec.sig, f=rec.sig.f + e))
                 for rec, level, e in zip(records, levels, noise)]
        dr = change(moved)
        for (rec, _, of_a), e in zip(_layout(records), noise):
            if of_a is not None:
                dr[of_a] -= e[rec.used_a] / m / rec.noise_a
        changes.append(dr)
    return np.array(changes)


def measured_noise(sig: Signals, m: float) -> tuple[float, float]:
    """The noise of x [m] and of the a residual [m/s^2] measured apart from any model
    (fourth differences, ``identify.derivative.noise_level``); a measured force's noise,
    divided by the mass m [kg], adds to that of a (the simulation's a holds f / m)."""
    noise_a = math.hypot(noise_level(sig.a), force_noise(sig.f, sig.harmonic) / m)
    return noise_level(sig.x), noise_a


def _rms_of_a(records, r) -> float:
    """The rms of the weighted residual of a over every record (1 at the noise)."""
    parts = [r[of_a] for _, _, of_a in _layout(records) if of_a is not None]
    return _rms(np.concatenate(parts)) if parts else 0.0


def _x_errors(records, r) -> list[np.ndarray]:
    """Each record's simulated minus measured x [m] from the weighted residual."""
    return [r[of_x] * rec.noise_x for rec, of_x, _ in _layout(records)]


def _layout(records, stage: float = 1.0):
    """(record, slice of its x, slice of its a or None) in the stacked residual on a
    fraction ``stage`` of each record, which holds each record's x then its a at the
    samples used, record after record."""
    i = 0
    for rec in records:
        n = rec.stage_length(stage)
        of_x = slice(i, i + n)
        i += n
        of_a = None
        if rec.used_a is not None:
            k = int(rec.used_a[:n].sum())
            of_a, i = slice(i, i + k), i + k
        yield rec, of_x, of_a


def _covariance(J, r, n_params) -> np.ndarray:
    """s^2 (J^T J)^-1 with s^2 the residual variance, computed on unit columns (the
    parameters differ in scale by many orders)."""
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0.0] = 1.0
    Js = J / scale
    dof = max(r.size - n_params, 1)
    return np.linalg.pinv(Js.T @ Js) / np.outer(scale, scale) * float(r @ r) / dof


def _rms(r) -> float:
    return math.sqrt(float(np.mean(r * r))) if r.size else 0.0


def start_from(result) -> tuple[dict[str, float], list[str]]:
    """The equation-error result as a start: every value of ``ORDER`` but l (a spring
    the data do not resolve held at k = 0 with its edge at the bound the data give),
    and the names to adjust."""
    params = result.params
    start = {"m": result.m}
    for name in ("k1", "k2", "c", "ffmax", "f_bias"):
        est = params[name]
        start[name] = est.value if est.identifiable else 0.0
    upper, gap = params["x_upper"], params["x_gap"]
    start["x_upper"] = upper.value if upper.identifiable else upper.lower_bound
    start["x_gap"] = gap.value if gap.identifiable else gap.upper_bound
    if not (upper.identifiable or gap.identifiable):
        start["x_upper"] = max(start["x_upper"], start["x_gap"])
    free = [n for n in ("k1", "k2", "c", "ffmax", "f_bias", "m")
            if n in params and params[n].identifiable and not params[n].fixed]
    if upper.identifiable and gap.identifiable:
        free += ["x_gap", "l"]
    elif gap.identifiable:
        free.append("x_gap")
    elif upper.identifiable:
        free.append("x_upper")
    return start, free


def edge_covariance(fit: OutputErrorFit) -> dict[str, float]:
    """Standard errors of x_gap, x_upper and l whichever of them were adjusted."""
    sd = dict(fit.stderr)
    if "l" in fit.names:
        i, j = fit.names.index("x_gap"), fit.names.index("l")
        c = fit.covariance
        sd["x_upper"] = math.sqrt(max(c[i, i] + c[j, j] + 2.0 * c[i, j], 0.0))
    return sd
