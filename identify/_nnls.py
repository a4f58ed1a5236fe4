"""Jitted kernel of the separable least squares: normal equations from prefix sums and
the exact non-negative solution of the small linear problem at fixed edges.

The columns are the two springs (k1: (x_upper - x) above x_upper, k2: (x_gap - x) below x_gap) and q
global columns g_j (viscous, friction, constant force, mass: ``identify.design``).
``prefix`` rows are the running sums over samples sorted by (centred) x of
1, x, x^2, y, x y, then g_j, x g_j for each j; ``cross`` is Z^T Z for Z = [g_1 .. g_q, y]
(its last entry sum y^2); the sample count is ``xs.shape[0]``.
"""

import numpy as np
from numba import njit

from sweep.signals import hold_signals_while_compiling

hold_signals_while_compiling()

N, X, XX, Y, XY, G0 = range(6)
#: Most columns of the linear problem (two springs and four global columns).
MAX_COLUMNS = 6


@njit(cache=True)
def _search(xs, value, right):
    lo, hi = 0, xs.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if xs[mid] < value or (right and xs[mid] == value):
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _spring_block(G, b, r, col, edge, q):
    """The rows of spring column ``col`` from the sums r over its region."""
    G[col, col] = r[N] * edge * edge - 2.0 * edge * r[X] + r[XX]
    for j in range(q):
        G[col, 2 + j] = G[2 + j, col] = edge * r[G0 + 2 * j] - r[G0 + 2 * j + 1]
    b[col] = edge * r[Y] - r[XY]


@njit(cache=True)
def normal_equations(prefix, xs, cross, x_gap, x_upper):
    """G (K x K) and b (K), K = 2 + q, at edges x_gap, x_upper (centred; +-inf: that spring
    absent, its column zero)."""
    n = xs.shape[0]
    q = cross.shape[0] - 1
    G = np.zeros((2 + q, 2 + q))
    b = np.zeros(2 + q)
    if x_upper < np.inf:
        j = _search(xs, x_upper, True)
        _spring_block(G, b, prefix[:, n] - prefix[:, j], 0, x_upper, q)
    if x_gap > -np.inf:
        j = _search(xs, x_gap, False)
        _spring_block(G, b, prefix[:, j] - prefix[:, 0], 1, x_gap, q)
    for i in range(q):
        for j in range(q):
            G[2 + i, 2 + j] = cross[i, j]
        b[2 + i] = cross[i, q]
    return G, b


@njit(cache=True)
def _solve_subset(G, b, cols, k):
    """Solve the k x k system of columns cols[:k] (Gaussian elimination, a tiny ridge
    so that an empty region's zero column gives a zero coefficient)."""
    A = np.empty((k, k + 1))
    for i in range(k):
        for j in range(k):
            A[i, j] = G[cols[i], cols[j]]
        A[i, i] += 1e-13 * abs(G[cols[i], cols[i]]) + 1e-300
        A[i, k] = b[cols[i]]
    for p in range(k):
        piv = p
        for i in range(p + 1, k):
            if abs(A[i, p]) > abs(A[piv, p]):
                piv = i
        if piv != p:
            for j in range(k + 1):
                A[p, j], A[piv, j] = A[piv, j], A[p, j]
        for i in range(p + 1, k):
            f = A[i, p] / A[p, p]
            for j in range(p, k + 1):
                A[i, j] -= f * A[p, j]
    out = np.zeros(k)
    for i in range(k - 1, -1, -1):
        acc = A[i, k]
        for j in range(i + 1, k):
            acc -= A[i, j] * out[j]
        out[i] = acc / A[i, i]
    return out


@njit(cache=True)
def nnls_at(prefix, xs, cross, x_gap, x_upper, allowed, signed):
    """Exact least squares at edges (x_gap, x_upper) over the allowed columns, non-negative
    except where ``signed``: every subset is solved and the best feasible one kept.
    Returns (theta, sse)."""
    G, b = normal_equations(prefix, xs, cross, x_gap, x_upper)
    n_cols = b.shape[0]
    yy = cross[-1, -1]
    best_sse = yy
    best = np.zeros(n_cols)
    cols = np.empty(n_cols, np.int64)
    for mask in range(1, 1 << n_cols):
        k = 0
        ok = True
        for j in range(n_cols):
            if mask & (1 << j):
                if not allowed[j]:
                    ok = False
                cols[k] = j
                k += 1
        if not ok:
            continue
        theta = _solve_subset(G, b, cols, k)
        feasible = True
        sse = yy
        for i in range(k):
            if theta[i] < 0.0 and not signed[cols[i]]:
                feasible = False
            sse -= theta[i] * b[cols[i]]
        if feasible and sse < best_sse:
            best_sse = sse
            best[:] = 0.0
            for i in range(k):
                best[cols[i]] = theta[i]
    return best, max(best_sse, 0.0)


@njit(cache=True)
def sse_grid(prefix, xs, cross, los, his, allowed, signed):
    """SSE at every pair (los[i], his[i])."""
    out = np.empty(los.shape[0])
    for i in range(los.shape[0]):
        out[i] = nnls_at(prefix, xs, cross, los[i], his[i], allowed, signed)[1]
    return out


@njit(cache=True)
def _profile(prefix, xs, cross, p, allowed, signed):
    x_gap, x_upper = min(p[0], p[1]), max(p[0], p[1])
    return nnls_at(prefix, xs, cross, x_gap, x_upper, allowed, signed)[1]


@njit(cache=True)
def nelder_mead_edges(problem, start, step, xatol, maxiter):
    """Minimise the profile SSE over the two edges by Nelder-Mead (standard
    coefficients), from ``start`` with an initial simplex of side ``step``; stops when
    the simplex is smaller than ``xatol`` in both edges.  ``problem`` is the tuple
    (prefix, xs, cross, allowed, signed).  Returns the best edges."""
    prefix, xs, cross, allowed, signed = problem
    simplex = np.empty((3, 2))
    simplex[0] = start
    simplex[1] = start
    simplex[1, 0] += step
    simplex[2] = start
    simplex[2, 1] += step
    f = np.empty(3)
    for i in range(3):
        f[i] = _profile(prefix, xs, cross, simplex[i], allowed, signed)
    for _ in range(maxiter):
        order = np.argsort(f)
        simplex = simplex[order]
        f = f[order]
        size = max(np.max(np.abs(simplex[1:, 0] - simplex[0, 0])),
                   np.max(np.abs(simplex[1:, 1] - simplex[0, 1])))
        if size <= xatol:
            break
        centre = 0.5 * (simplex[0] + simplex[1])
        xr = centre + (centre - simplex[2])
        fr = _profile(prefix, xs, cross, xr, allowed, signed)
        if fr < f[0]:
            xe = centre + 2.0 * (centre - simplex[2])
            fe = _profile(prefix, xs, cross, xe, allowed, signed)
            if fe < fr:
                simplex[2], f[2] = xe, fe
            else:
                simplex[2], f[2] = xr, fr
        elif fr < f[1]:
            simplex[2], f[2] = xr, fr
        else:
            if fr < f[2]:
                xc = centre + 0.5 * (xr - centre)
            else:
                xc = centre + 0.5 * (simplex[2] - centre)
            fc = _profile(prefix, xs, cross, xc, allowed, signed)
            if fc < min(fr, f[2]):
                simplex[2], f[2] = xc, fc
            else:
                for i in range(1, 3):
                    simplex[i] = simplex[0] + 0.5 * (simplex[i] - simplex[0])
                    f[i] = _profile(prefix, xs, cross, simplex[i], allowed, signed)
    best = np.argmin(f)
    return min(simplex[best, 0], simplex[best, 1]), max(simplex[best, 0], simplex[best, 1])


#: The jitted functions a fit calls first (``sweep.motion.checks.before_kernels``).
KERNELS = (normal_equations, nnls_at, sse_grid, nelder_mead_edges)
