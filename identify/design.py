"""The linear structure of the force law, for the separable least squares.

With the gap edges x_gap (``x_gap``, where spring 2 begins) and x_upper (``x_upper``, where
spring 1 begins) fixed, the equation of motion m a = Fs(x) + Fd(v) + Ff(v) + f_bias + f
of ``sweep.model`` is linear in its coefficients:

    y = k1 phi1 + k2 phi2 + c g_c + ffmax g_f + f_bias g_b  [- m a, when m is fitted]
    phi1 = (x_upper - x) [x > x_upper],  phi2 = (x_gap - x) [x < x_gap],
    g_c = -v,  g_f = -sgn(v),  g_b = 1,  g_m = -a,

with y = m a - f for a known mass, or y = -f when m is fitted from a measured force f
(``test_identify`` checks the columns against ``sweep.model.spring_forces``).  The
normal equations at any edges come from prefix sums over the samples sorted by x, so
each evaluation of the profile costs O(log n) whatever the number of samples.
"""

from __future__ import annotations

import numpy as np

from ._nnls import nelder_mead_edges, nnls_at, sse_grid

#: The linear coefficients, in column order: two springs, then the global columns.
COLUMNS = ("k1", "k2", "c", "ffmax", "f_bias", "m")
SPRINGS = ("k1", "k2")
#: Coefficients of either sign (all others are >= 0).
SIGNED = ("f_bias",)


def global_columns(v, a=None):
    """The global columns g_c, g_f, g_b and, when a is given (m fitted), g_m; (n, q)."""
    v = np.asarray(v, float)
    cols = [-v, -np.sign(v), np.ones_like(v)]
    if a is not None:
        cols.append(-np.asarray(a, float))
    return np.column_stack(cols)


def regressors(x, g, x_gap, x_upper):
    """All columns at edges (x_gap, x_upper) [m]: phi1, phi2 and the global columns g."""
    x = np.asarray(x, float)
    phi = np.zeros((x.size, 2))
    above, below = x > x_upper, x < x_gap
    phi[above, 0] = x_upper - x[above]
    phi[below, 1] = x_gap - x[below]
    return np.hstack([phi, g])


class Design:
    """Prefix sums of the sliding samples sorted by x, for the exact least squares at
    any edges in O(log n) (``identify._nnls``).

    Parameters
    ----------
    x : array
        Displacement [m] of the samples used.
    g : array (n, q)
        Their global columns (``global_columns``).
    y : array
        The left-hand side [N].
    correlation : int
        Samples over which the residuals are correlated (the velocity filter's window;
        1 when v is given).
    """

    def __init__(self, x, g, y, correlation: int = 1):
        self.correlation = int(correlation)
        self.shift = float(np.median(x))  # centred x keeps the prefix sums precise
        order = np.argsort(x, kind="stable")
        xs = np.ascontiguousarray(x[order] - self.shift)
        gs, ys = g[order], y[order]
        rows = [np.ones_like(xs), xs, xs * xs, ys, xs * ys]
        for j in range(g.shape[1]):
            rows += [gs[:, j], xs * gs[:, j]]
        self.prefix = np.ascontiguousarray(
            np.hstack([np.zeros((len(rows), 1)), np.cumsum(np.vstack(rows), axis=1)]))
        z = np.column_stack([g, y])
        self.cross = np.ascontiguousarray(z.T @ z)
        self.x_sorted = xs
        self.n = len(xs)
        self.n_columns = 2 + g.shape[1]
        self.yy = float(self.cross[-1, -1])
        self.signed = np.array([name in SIGNED for name in COLUMNS[:self.n_columns]])

    def counts(self, x_gap, x_upper):
        """Samples below x_gap and above x_upper [m]."""
        below = np.searchsorted(self.x_sorted, x_gap - self.shift, side="left")
        above = self.n - np.searchsorted(self.x_sorted, x_upper - self.shift, side="right")
        return int(below), int(above)

    def solve(self, x_gap, x_upper, allowed):
        """(theta, sse) of the exact least squares at edges x_gap, x_upper [m] over the allowed
        columns."""
        return nnls_at(self.prefix, self.x_sorted, self.cross, x_gap - self.shift,
                       x_upper - self.shift, np.asarray(allowed, np.bool_), self.signed)

    def sse(self, los, his, allowed):
        """SSE at every pair of edges (arrays, [m])."""
        los = np.ascontiguousarray(np.broadcast_to(los, np.broadcast(los, his).shape),
                                   float) - self.shift
        his = np.ascontiguousarray(np.broadcast_to(his, los.shape), float) - self.shift
        return sse_grid(self.prefix, self.x_sorted, self.cross, los.ravel(), his.ravel(),
                        np.asarray(allowed, np.bool_), self.signed).reshape(los.shape)

    def minimize_edges(self, start, step, allowed, xatol, maxiter=2000):
        """Edges (x_gap, x_upper) [m] minimising the profile SSE, by a jitted Nelder-Mead."""
        problem = (self.prefix, self.x_sorted, self.cross, np.asarray(allowed, np.bool_),
                   self.signed)
        x_gap, x_upper = nelder_mead_edges(problem, np.array(start, float) - self.shift,
                                   float(step), float(xatol), int(maxiter))
        return x_gap + self.shift, x_upper + self.shift
