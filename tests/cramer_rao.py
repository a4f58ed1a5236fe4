"""Cramér–Rao bounds of the exact model on the coverage scenes (``coverage_scenes``),
the reference the identification's precision is measured against.

Two ways, independent of each other and of ``identify``'s estimators:

- ``known_force``: the record's force taken as exact; the sensitivities of x and a at
  every sample (but a at the start) to the parameters and the initial state by central
  differences of whole-record runs of the exact model, each signal weighted by its
  noise.
- ``measured_force``: the force measured with white noise of its own, its true value at
  each sample then a nuisance, one per sample.  The model is linearised about the true
  trajectory one sample step at a time (central differences of one-step runs of the
  exact model from the true state: the state, both force samples of the step, which
  the model joins by a ramp, and the parameters; v on its own side of 0, where a
  jumps with friction), and the information on the
  parameters that survives the nuisance is the final covariance of a Kalman filter on
  the state (x, v, the force's error at the current sample, the parameters) with wide
  priors on the initial state and the parameters.  With the force's noise at zero it
  gives ``known_force``'s bound; on a short record it equals the dense Schur complement
  of the joint information of parameters and force samples (``dense_measured_force``).
"""

from __future__ import annotations

import numpy as np

from coverage_scenes import DT, SCENES, Scene, record, truth
from identify.simulated import Record, simulate
from identify.data import Signals
from sweep.model import Params
from sweep._kernels.drive import DRIVERS
from sweep._kernels.record import FORCED_VIBRATION, TimeGrid
from sweep.motion.checks import METHODS, model_record
from sweep.motion.simulation import run_kernel

#: The model's values beside the scene's, in the data's frame.
VALUES = ("k1", "k2", "c", "ffmax", "m", "x_gap", "x_upper")
#: Central-difference steps, relative to max(|value|, 1): whole-record runs, one-step runs
#: (one step moves the state by little, so a larger step keeps rounding out).
WHOLE_STEP = 1e-6
STEP_STEP = 1e-4
#: Prior standard deviation of the initial state and the parameters in the filter, in
#: units of max(|value|, 1): wide enough that its information is < 1e-6 of the record's.
PRIOR = 1e3


def noise_levels(scene: Scene, rec: dict) -> tuple[float, float, float]:
    """The true noise of x, a and the force (0 where the force is exact) of a draw."""
    rms = [float(np.sqrt(np.mean(s * s))) for s in (rec["x"], rec["a"])]
    force = 0.0
    if scene.force_measured:
        force = scene.level * float(np.sqrt(np.mean(rec["f"] ** 2)))
    return scene.level * rms[0], scene.level * rms[1], force


def _values(scene: Scene) -> dict[str, float]:
    true = truth(scene)
    return {n: true[n] for n in VALUES} | {"f_bias": 0.0}


def _from_covariance(cov: np.ndarray, free: list[str], names: list[str]) -> dict:
    """Standard deviations of ``names`` (l from x_gap and x_upper) from the covariance of
    ``free``."""
    sd = {n: float(np.sqrt(cov[i, i])) for i, n in enumerate(free)}
    if "l" in names:
        i, j = free.index("x_gap"), free.index("x_upper")
        sd["l"] = float(np.sqrt(cov[i, i] + cov[j, j] - 2.0 * cov[i, j]))
    return sd


def _whole_record(scene: Scene, rec: dict, free: list[str]):
    """The whitened model of the whole record, theta = (free..., x0, v0) -> rows, and the
    true theta."""
    values = _values(scene)
    sig = Signals(rec["t"], rec["x"], rec["a"], f=rec["f"])
    noise_x, noise_a, _ = noise_levels(scene, rec)

    def model(theta, force=None):
        x0, v0 = theta[-2:]
        s = sig if force is None else Signals(rec["t"], rec["x"], rec["a"], f=force)
        x, a = simulate(values | dict(zip(free, theta[:-2])), Record(s, x0, v0), x0,
                        v0)
        # a at t = 0 is left out: from rest it sits on friction's jump, which v0 moves
        return np.concatenate([x / noise_x, a[1:] / noise_a])

    theta = np.array([values[n] for n in free] + [scene.x0 + scene.gap, 0.0])
    return model, theta


def _central(fun, at: np.ndarray, j: int, step: float) -> np.ndarray:
    h = step * max(abs(at[j]), 1.0)
    up, down = at.copy(), at.copy()
    up[j] += h
    down[j] -= h
    return (fun(up) - fun(down)) / (2.0 * h)


def known_force(key: str, names: list[str], scene: Scene | None = None) -> dict:
    """Standard deviations of the bound for ``names`` with the force exact."""
    scene = SCENES[key] if scene is None else scene
    rec = record(scene)
    free = [n for n in names if n != "l"]
    model, theta = _whole_record(scene, rec, free)
    J = np.array([_central(model, theta, j, WHOLE_STEP) for j in range(theta.size)]).T
    return _from_covariance(np.linalg.inv(J.T @ J), free, names)


def dense_measured_force(scene: Scene, names: list[str]) -> dict:
    """The bound with a noisy force by the dense Schur complement: the joint information
    of (parameters, initial state, every force sample), the force samples' own
    measurement added, the force eliminated.  Costs a whole-record run per force sample:
    for short records."""
    rec = record(scene)
    free = [n for n in names if n != "l"]
    model, theta = _whole_record(scene, rec, free)
    _, _, noise_f = noise_levels(scene, rec)
    J = np.array([_central(model, theta, j, WHOLE_STEP) for j in range(theta.size)]).T
    f = rec["f"].astype(float)
    h = WHOLE_STEP * max(float(np.max(np.abs(f))), 1.0)
    columns = []
    for j in range(f.size):
        up, down = f.copy(), f.copy()
        up[j] += h
        down[j] -= h
        columns.append((model(theta, up) - model(theta, down)) / (2.0 * h))
    Jf = np.array(columns).T
    nuisance = Jf.T @ Jf + np.eye(f.size) / noise_f**2
    info = J.T @ J - J.T @ Jf @ np.linalg.solve(nuisance, Jf.T @ J)
    return _from_covariance(np.linalg.inv(info), free, names)


class _OneStep:
    """One sample step of the exact model under a force ramp, from a state in the data's
    frame: (x, v, f at the start, f at the end, parameter vector) -> (x and v at the end,
    a at the start)."""

    def __init__(self, free: list[str], values: dict[str, float]):
        self.free, self.values = free, values
        self.driver = DRIVERS[METHODS["exact"][0], FORCED_VIBRATION]
        self.grid = TimeGrid(DT, DT, 2, 2)
        self.samples = (np.empty(2), np.empty(2), np.empty(2))
        self.limits = (64, 2**62)
        self.force = np.array([[0.0, DT], [0.0, 0.0]])
        self._models: dict[tuple, object] = {}
        # compiles the driver (and checks the set-up) once through the public path
        run_kernel(self._params(tuple(values[n] for n in free)), 0.1, 0.0, self.grid,
                   METHODS["exact"][0], True, force=self.force + 1.0)

    def _params(self, theta: tuple) -> Params:
        v = self.values | dict(zip(self.free, theta))
        return Params(m=v["m"], k1=v["k1"], k2=v["k2"], l=v["x_upper"] - v["x_gap"],
                      c=v["c"], ffmax=v["ffmax"])

    def __call__(self, x, v, f0, f1, theta: tuple) -> np.ndarray:
        model = self._models.get(theta)
        if model is None:
            model = self._models[theta] = model_record(self._params(theta))
        x_gap = (self.values | dict(zip(self.free, theta)))["x_gap"]
        self.force[1, 0], self.force[1, 1] = f0, f1
        self.driver(model, x - x_gap, v, self.grid, self.samples, self.limits, self.force)
        s = self.samples
        return np.array([s[0][1] + x_gap, s[1][1], s[2][0]])


def measured_force(key: str, names: list[str], scene: Scene | None = None,
                   force_noise: float | None = None) -> dict:
    """Standard deviations of the bound for ``names`` with the force measured with its
    noise (``force_noise`` [N] overrides the scene's; 0 gives the known-force bound) by
    the Kalman filter on the linearised model (module docstring)."""
    scene = SCENES[key] if scene is None else scene
    rec = record(scene)
    free = [n for n in names if n != "l"]
    values = _values(scene)
    noise_x, noise_a, noise_f = noise_levels(scene, rec)
    if force_noise is not None:
        noise_f = force_noise
    step = _OneStep(free, values)
    theta = np.array([values[n] for n in free])
    p = theta.size
    n = rec["t"].size
    f = np.zeros(n) if rec["f"] is None else rec["f"]
    x_true, v_true = rec["x"], rec["v"]
    # the filter's state: x, v, the force's error at the current sample, the parameters
    size = 3 + p
    scales = np.maximum(np.abs(np.concatenate([[x_true[0], 1.0, 0.0], theta])), 1.0)
    P = np.diag((PRIOR * scales) ** 2)
    P[2, 2] = noise_f**2
    h_x = np.zeros(size)
    h_x[0] = 1.0
    for j in range(n):
        f1 = f[j + 1] if j + 1 < n else f[j]
        at = np.concatenate([[x_true[j], v_true[j], f[j], f1], theta])
        def run(z):
            return step(z[0], z[1], z[2], z[3], tuple(z[4:]))

        d = np.array([_central(run, at, k, STEP_STEP) for k in range(4 + p)]).T
        if v_true[j] != 0.0:
            # a jumps where v changes sign (friction): a central difference there
            # would straddle the jump, so v's column is taken on v's own side
            h = np.copysign(STEP_STEP * max(abs(v_true[j]), 1.0), v_true[j])
            up = at.copy()
            up[1] += h
            d[:, 1] = (run(up) - run(at)) / h
        # measurements at sample j: x, then a (not at the start, on friction's jump)
        P = _update(P, h_x, noise_x**2)
        if j > 0:
            h_a = np.concatenate([d[2, :3], d[2, 4:]])
            P = _update(P, h_a, noise_a**2)
        if j + 1 == n:
            break
        # to sample j + 1: the new force error enters through the ramp's end
        F = np.zeros((size, size))
        F[:2, :3] = d[:2, :3]
        F[:2, 3:] = d[:2, 4:]
        F[3:, 3:] = np.eye(p)
        G = np.zeros(size)
        G[:2] = d[:2, 3]
        G[2] = 1.0
        P = F @ P @ F.T + noise_f**2 * np.outer(G, G)
    cov = P[3:, 3:]
    return _from_covariance(cov, free, names)


def _update(P: np.ndarray, h: np.ndarray, r: float) -> np.ndarray:
    """Covariance after one scalar measurement h . z with noise variance r (Joseph's
    form, kept symmetric)."""
    ph = P @ h
    k = ph / (h @ ph + r)
    A = np.eye(P.shape[0]) - np.outer(k, h)
    P = A @ P @ A.T + r * np.outer(k, k)
    return 0.5 * (P + P.T)
