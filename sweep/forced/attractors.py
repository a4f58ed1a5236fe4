"""Where runs settle, grouped into attractors (``docs/forced-response.md``, "Attractors and
their basins").

Each run that settled reports an orbit of p forcing periods by its p stroboscopic
points, in the order the run visits them from some phase.  Two runs reach the same
attractor when their orders and kinds agree and their points agree, in some cyclic
rotation, to a tolerance relative to the orbit's amplitude.  Kinds: an ``orbit``
(touches a spring), a ``family`` member (never touches a spring, so every shift of it
that stays in the gap is an orbit too: members are grouped by their shape, x less its
least value) and ``rest`` (stuck for good: amplitude 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Kinds of attractor.
KINDS = ("orbit", "family", "rest")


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


def group(settled: Settled, l: float, omega: float, tolerance: float) -> np.ndarray:
    """A label per run (-1 unresolved): runs of one label reached the same attractor.

    Greedy: the first run not yet labelled is a new attractor's representative, and
    every unlabelled run of its order and kind whose points are within ``tolerance``
    times its amplitude of the representative's (x; v over omega), in some rotation, gets
    its label.  Every run at rest is one attractor.
    """
    kind = kinds_of(settled, l)
    labels = np.full(kind.shape, -1, dtype=np.int64)
    label = 0
    for k in range(len(KINDS)):
        for order in np.unique(settled.order[kind == k]):
            members = np.flatnonzero((kind == k) & (settled.order == order))
            if KINDS[k] == "rest":
                labels[members] = label
                label += 1
                continue
            shape = shapes(settled, members, order, KINDS[k] == "family", omega)
            free = np.ones(members.size, dtype=bool)
            while free.any():
                first = np.flatnonzero(free)[0]
                near = _within(shape, shape[first], tolerance * settled.amplitude[
                    members[first]]) & free
                labels[members[near]] = label
                free &= ~near
                label += 1
    return labels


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
