"""The linear structure of the force law, for the separable least squares.

With the gap edges lo (the gap's position, ``x_gap``) and hi = lo + l fixed, the force
law of ``sweep.model`` is linear in its four coefficients:

    m a = k1 phi1 + k2 phi2 + c phi3 + ffmax phi4
    phi1 = (hi - x) [x > hi],  phi2 = (lo - x) [x < lo],  phi3 = -v,  phi4 = -sgn(v)

(``test_identify`` checks this against ``sweep.model.spring_force``).  The normal
equations at any edges come from prefix sums over the samples sorted by x, so each
evaluation of the profile costs O(log n) whatever the number of samples.
"""

from __future__ import annotations

import numpy as np

from ._nnls import nelder_mead_edges, nnls_at, sse_grid

#: The linear coefficients, in column order.
COLUMNS = ("k1", "k2", "c", "ffmax")


def regressors(x, v, lo, hi):
    """The four columns phi1..phi4 at edges (lo, hi) [m], shape (n, 4)."""
    x = np.asarray(x, float)
    phi = np.zeros((x.size, 4))
    above, below = x > hi, x < lo
    phi[above, 0] = hi - x[above]
    phi[below, 1] = lo - x[below]
    phi[:, 2] = -v
    phi[:, 3] = -np.sign(v)
    return phi


class Design:
    """Prefix sums of the sliding samples sorted by x, for the exact non-negative least
    squares at any edges in O(log n) (``identify._nnls``).

    Parameters
    ----------
    x, v : arrays
        Displacement [m] and velocity [m/s] of the samples used (v != 0).
    y : array
        m a [N].
    """

    def __init__(self, x, v, y):
        self.shift = float(np.median(x))  # centred x keeps the prefix sums precise
        order = np.argsort(x, kind="stable")
        xs = np.ascontiguousarray(x[order] - self.shift)
        vs, ys = v[order], y[order]
        ss = np.sign(vs)
        terms = np.vstack([np.ones_like(xs), xs, xs * xs, ys, xs * ys, vs, xs * vs, ss,
                           xs * ss])
        self.prefix = np.ascontiguousarray(
            np.hstack([np.zeros((9, 1)), np.cumsum(terms, axis=1)]))
        self.x_sorted = xs
        self.n = len(xs)
        self.yy = float(np.dot(y, y))
        self.totals = np.array([self.yy, float(np.dot(v, v)), float(np.sum(np.abs(v))),
                                float(np.dot(v, y)), float(np.dot(np.sign(v), y)),
                                float(self.n)])

    def counts(self, lo, hi):
        """Samples below lo and above hi [m]."""
        below = np.searchsorted(self.x_sorted, lo - self.shift, side="left")
        above = self.n - np.searchsorted(self.x_sorted, hi - self.shift, side="right")
        return int(below), int(above)

    def solve(self, lo, hi, allowed):
        """(theta, sse) of the exact non-negative least squares at edges lo, hi [m]."""
        return nnls_at(self.prefix, self.x_sorted, self.totals, lo - self.shift,
                       hi - self.shift, np.asarray(allowed, np.bool_))

    def sse(self, los, his, allowed):
        """SSE at every pair of edges (arrays, [m])."""
        los = np.ascontiguousarray(np.broadcast_to(los, np.broadcast(los, his).shape),
                                   float) - self.shift
        his = np.ascontiguousarray(np.broadcast_to(his, los.shape), float) - self.shift
        return sse_grid(self.prefix, self.x_sorted, self.totals, los.ravel(), his.ravel(),
                        np.asarray(allowed, np.bool_)).reshape(los.shape)

    def minimize_edges(self, start, step, allowed, xatol, maxiter=2000):
        """Edges (lo, hi) [m] minimising the profile SSE, by a jitted Nelder-Mead."""
        lo, hi = nelder_mead_edges(self.prefix, self.x_sorted, self.totals,
                                   np.array(start, float) - self.shift, float(step),
                                   np.asarray(allowed, np.bool_), float(xatol), int(maxiter))
        return lo + self.shift, hi + self.shift
