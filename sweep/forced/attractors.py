"""Where runs settle, grouped into attractors and solved as periodic orbits
(``docs/forced-response.md``, "Attractors and their basins").

Each run that settled reports an orbit of p forcing periods by its p stroboscopic
points, in the order the run visits them from some phase.  Two runs reach the same
attractor when their orders and kinds agree and their points agree, in some cyclic
rotation, to a tolerance relative to the orbit's amplitude.  Kinds: an ``orbit``
(touches a spring), a ``family`` member (never touches a spring, so every shift of it
that stays in the gap is an orbit too: members are grouped by their shape, x less its
least value) and ``rest`` (stuck for good: amplitude 0).  Each group is then solved by
shooting from its representative's state (``solved``): its points, multipliers and
stability are an orbit's, and groups that converge to one orbit are one attractor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._kernels.steady import AMPLITUDE, X_MAX, X_MIN, orbit_outputs
from .._names import STEADY_OUTPUTS, TIME
from ..model import Params
from ..motion.checks import model_record
from ..motion.simulation import simulate
from .orbits import NoConvergence, solve_orbit

#: Kinds of attractor.
KINDS = ("orbit", "family", "rest")
#: Two attractors whose orbits, solved by shooting, agree to this much of their
#: amplitude are one.
SAME_ORBIT = 1e-7
#: Samples of each attractor's orbit per forcing period (its x-v curve in the picture).
ORBIT_SAMPLES = 200


@dataclass(frozen=True)
class Settled:
    """What the runs reached: ``order`` (n,) (0: unresolved), ``points`` (n, 2, max_order)
    the stroboscopic points (x [m], v [m/s]; the first ``order`` of each), ``x_max``,
    ``x_min`` [m], ``amplitude`` [m]."""

    order: np.ndarray
    points: np.ndarray
    x_max: np.ndarray
    x_min: np.ndarray
    amplitude: np.ndarray

    def take(self, runs: slice) -> Settled:
        """The runs ``runs`` (a slice) of these."""
        return Settled(self.order[runs], self.points[runs], self.x_max[runs],
                       self.x_min[runs], self.amplitude[runs])


def kinds_of(settled: Settled, l: float) -> np.ndarray:
    """The kind of what each run reached (``KINDS`` index; -1: unresolved)."""
    kind = np.full(settled.order.shape, -1, dtype=np.int8)
    resolved = settled.order > 0
    rest = resolved & (settled.amplitude == 0.0)
    in_gap = (settled.x_min >= 0.0) & (settled.x_max <= l)
    kind[resolved] = KINDS.index("orbit")
    kind[resolved & in_gap & ~rest] = KINDS.index("family")
    kind[rest] = KINDS.index("rest")
    return kind


class Grouper:
    """Runs grouped into attractors block by block, in the order of the runs: a run of a
    block that matches no representative so far starts a new attractor and is its
    representative, so the labels do not depend on how the runs were cut into blocks.

    Two runs match when their orders and kinds agree and their points are within
    ``tolerance`` times the representative's amplitude (x; v over omega) in some
    rotation.  Every run at rest is one attractor.
    """

    def __init__(self, l: float, omega: float, tolerance: float):
        self.l, self.omega, self.tolerance = l, omega, tolerance
        self.kinds: list[int] = []
        self.orders: list[int] = []
        self.shapes: list[np.ndarray] = []
        self.radii: list[float] = []
        self.first: list[Settled] = []  # each representative's run

    def add(self, settled: Settled) -> np.ndarray:
        """The labels of the runs of one block (-1: unresolved).  New attractors are
        numbered in the order of their representatives' runs, whatever their kind."""
        kind = kinds_of(settled, self.l)
        labels = np.full(kind.shape, -1, dtype=np.int64)
        new = []
        for k in range(len(KINDS)):
            for order in np.unique(settled.order[kind == k]):
                members = np.flatnonzero((kind == k) & (settled.order == order))
                new += self._label(settled, members, k, int(order), labels)
        for first, k, order, shape, radius, near in sorted(new, key=lambda g: g[0]):
            labels[near] = len(self.kinds)
            self.kinds.append(k)
            self.orders.append(order)
            self.shapes.append(shape)
            self.radii.append(radius)
            self.first.append(settled.take(slice(first, first + 1)))
        return labels

    def _label(self, settled, members, kind, order, labels) -> list:
        """Label the runs ``members`` of one kind and order that match a representative
        so far; the new groups of the others: (representative's run, kind, order,
        shape, radius, the runs)."""
        rest = KINDS[kind] == "rest"
        shape = shapes(settled, members, order, KINDS[kind] == "family", self.omega)
        free = np.ones(members.size, dtype=bool)
        for label in range(len(self.kinds)):
            if self.kinds[label] != kind or self.orders[label] != order:
                continue
            near = free if rest else _within(shape, self.shapes[label],
                                             self.radii[label]) & free
            labels[members[near]] = label
            free &= ~near
        groups = []
        while free.any():
            first = np.flatnonzero(free)[0]
            radius = self.tolerance * settled.amplitude[members[first]]
            near = free if rest else _within(shape, shape[first], radius) & free
            groups.append((members[first], kind, order, shape[first], radius, members[near]))
            free &= ~near
        return groups

    def representatives(self) -> Settled:
        """The representatives' runs, one per label, as one ``Settled``."""
        if not self.first:
            return Settled(np.zeros(0, np.int64), np.zeros((0, 2, 1)), np.zeros(0),
                           np.zeros(0), np.zeros(0))
        return Settled(*(np.concatenate([getattr(r, f) for r in self.first])
                         for f in ("order", "points", "x_max", "x_min", "amplitude")))


def relabel(labels: np.ndarray, final: np.ndarray) -> np.ndarray:
    """``labels`` of a ``Grouper`` as the final labels ``final[label]`` (-1 stays)."""
    if final.size == 0:
        return np.full(labels.shape, -1, dtype=labels.dtype)
    return np.where(labels >= 0, final[np.maximum(labels, 0)], -1)


def shapes(settled: Settled, members: np.ndarray, order: int, family: bool,
           omega: float) -> np.ndarray:
    """The points of runs ``members`` of one order as (n, 2, order): x (less its least
    value for a family, so that shifted members compare equal) and v / omega [m]."""
    pts = settled.points[members][:, :, :order].copy()
    if family:
        pts[:, 0] -= settled.x_min[members][:, None]
    pts[:, 1] /= omega
    return pts


def _within(shape: np.ndarray, reference: np.ndarray, radius: float) -> np.ndarray:
    """Which of ``shape`` (n, 2, p) lie within ``radius`` [m] of ``reference`` (2, p) in
    some cyclic rotation of its points."""
    best = np.full(shape.shape[0], np.inf)
    for shift in range(reference.shape[1]):
        rolled = np.roll(reference, shift, axis=1)
        best = np.minimum(best, np.abs(shape - rolled).max(axis=(1, 2)))
    return best <= radius


def same_orbit(a: np.ndarray, b: np.ndarray, radius: float) -> bool:
    """Whether the points a and b (2, p) of two orbits of one order (x; v over omega
    [m]) are one orbit: within ``radius`` [m] in some rotation."""
    return a.shape == b.shape and bool(_within(a[None], b, radius)[0])


def solved(params: Params, grouper: Grouper, max_order: int,
           curves: bool) -> tuple[list[dict], np.ndarray]:
    """Each attractor of ``grouper`` solved by shooting from its representative's state,
    those that converge to one orbit merged: (the attractors, the final label of each
    label of the grouper); with ``curves``, each one's orbit sampled too."""
    model = model_record(params)
    reps = grouper.representatives()
    found: list[dict] = []
    final = np.empty(len(grouper.kinds), dtype=np.int64)
    for label in range(final.size):
        kind, order = KINDS[grouper.kinds[label]], grouper.orders[label]
        attractor = _attractor(model, params, reps, label, kind, order, max_order, curves)
        twin = next((i for i, other in enumerate(found) if _same(other, attractor,
                                                                 params.omega)), None)
        if twin is None:
            final[label] = len(found)
            found.append(attractor)
        else:
            final[label] = twin
    return found, final


def _attractor(model, params, settled, run, kind, order, max_order, curves) -> dict:
    """One attractor from the state of run ``run``: shooting's orbit and multipliers (a
    run at rest as it is)."""
    x, v = settled.points[run, 0, 0], settled.points[run, 1, 0]
    stable, exponent = 1, 0.0
    if kind != "rest":
        try:
            orbit = solve_orbit(model, np.array([x, v]), order, 1e-12, 100)
        except NoConvergence:
            stable, exponent = -1, math.nan
        else:
            x, v = orbit.x0, orbit.v0
            stable = int(orbit.stable)
            # a run that ends on a family's member touching an edge is that family's
            kind = "family" if orbit.family else "orbit"
            exponent = (math.log(abs(orbit.multipliers[0])) * params.omega
                        / (2.0 * math.pi * order))
    out = np.full(len(STEADY_OUTPUTS), np.nan)
    strobe = np.empty((2, order))
    orbit_outputs(model, x, v, order, out, strobe)
    points = np.full((2, max_order), np.nan)
    points[:, :order] = strobe
    curve = np.full((2, max_order * ORBIT_SAMPLES + 1), np.nan)
    if curves:
        period = 2.0 * math.pi / params.omega
        run_of = simulate(params, x, v, t_end=order * period, dt=period / ORBIT_SAMPLES)
        curve[0, :run_of.sizes[TIME]] = run_of.x.values
        curve[1, :run_of.sizes[TIME]] = run_of.v.values
    return {"kind": kind, "order": order, "amplitude": out[AMPLITUDE], "points": points,
            "x_max": out[X_MAX], "x_min": out[X_MIN], "stable": stable,
            "lyapunov": exponent, "curve": curve}


def _same(a: dict, b: dict, omega: float) -> bool:
    """Whether two solved attractors are one orbit (a family: one shape)."""
    if a["kind"] != b["kind"] or a["order"] != b["order"]:
        return False
    if a["kind"] == "rest":
        return True

    def shape(d):  # x (less its least value for a family) and v / omega [m]
        pts = d["points"][:, :d["order"]] / np.array([[1.0], [omega]])
        return pts - np.array([[d["x_min"] if d["kind"] == "family" else 0.0], [0.0]])

    return same_orbit(shape(a), shape(b), SAME_ORBIT * max(a["amplitude"], b["amplitude"]))
