"""Jitted kernel of the separable least squares: normal equations from prefix sums and
the exact non-negative solution of the (at most) 4 x 4 problem.

``prefix`` rows are the running sums over samples sorted by (centred) x of
1, x, x^2, y, x y, v, x v, s, x s with s = sgn(v); ``totals`` are sum y^2, sum v^2,
sum |v|, sum v y, sum s y and n.
"""

import numpy as np
from numba import njit

N, X, XX, Y, XY, V, XV, S, XS = range(9)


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
def normal_equations(prefix, xs, totals, lo, hi):
    """G (4 x 4) and b (4) at edges lo, hi (centred; +-inf: that spring absent)."""
    n = xs.shape[0]
    G = np.zeros((4, 4))
    b = np.zeros(4)
    if hi < np.inf:
        j = _search(xs, hi, True)
        r = prefix[:, n] - prefix[:, j]
        G[0, 0] = r[N] * hi * hi - 2.0 * hi * r[X] + r[XX]
        G[0, 2] = G[2, 0] = -(hi * r[V] - r[XV])
        G[0, 3] = G[3, 0] = -(hi * r[S] - r[XS])
        b[0] = hi * r[Y] - r[XY]
    if lo > -np.inf:
        j = _search(xs, lo, False)
        r = prefix[:, j] - prefix[:, 0]
        G[1, 1] = r[N] * lo * lo - 2.0 * lo * r[X] + r[XX]
        G[1, 2] = G[2, 1] = -(lo * r[V] - r[XV])
        G[1, 3] = G[3, 1] = -(lo * r[S] - r[XS])
        b[1] = lo * r[Y] - r[XY]
    G[2, 2] = totals[1]
    G[2, 3] = G[3, 2] = totals[2]
    G[3, 3] = totals[5]
    b[2] = -totals[3]
    b[3] = -totals[4]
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
def nnls_at(prefix, xs, totals, lo, hi, allowed):
    """Exact non-negative least squares at edges (lo, hi) over the allowed columns:
    every subset is solved and the best feasible one kept.  Returns (theta, sse)."""
    G, b = normal_equations(prefix, xs, totals, lo, hi)
    yy = totals[0]
    best_sse = yy
    best = np.zeros(4)
    cols = np.empty(4, np.int64)
    for mask in range(1, 16):
        k = 0
        ok = True
        for j in range(4):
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
            if theta[i] < 0.0:
                feasible = False
            sse -= theta[i] * b[cols[i]]
        if feasible and sse < best_sse:
            best_sse = sse
            best[:] = 0.0
            for i in range(k):
                best[cols[i]] = theta[i]
    return best, max(best_sse, 0.0)


@njit(cache=True)
def sse_grid(prefix, xs, totals, los, his, allowed):
    """SSE at every pair (los[i], his[i])."""
    out = np.empty(los.shape[0])
    for i in range(los.shape[0]):
        out[i] = nnls_at(prefix, xs, totals, los[i], his[i], allowed)[1]
    return out


@njit(cache=True)
def _profile(prefix, xs, totals, p, allowed):
    lo, hi = min(p[0], p[1]), max(p[0], p[1])
    return nnls_at(prefix, xs, totals, lo, hi, allowed)[1]


@njit(cache=True)
def nelder_mead_edges(prefix, xs, totals, start, step, allowed, xatol, maxiter):
    """Minimise the profile SSE over the two edges by Nelder-Mead (standard
    coefficients), from ``start`` with an initial simplex of side ``step``; stops when
    the simplex is smaller than ``xatol`` in both edges.  Returns the best edges."""
    simplex = np.empty((3, 2))
    simplex[0] = start
    simplex[1] = start
    simplex[1, 0] += step
    simplex[2] = start
    simplex[2, 1] += step
    f = np.empty(3)
    for i in range(3):
        f[i] = _profile(prefix, xs, totals, simplex[i], allowed)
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
        fr = _profile(prefix, xs, totals, xr, allowed)
        if fr < f[0]:
            xe = centre + 2.0 * (centre - simplex[2])
            fe = _profile(prefix, xs, totals, xe, allowed)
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
            fc = _profile(prefix, xs, totals, xc, allowed)
            if fc < min(fr, f[2]):
                simplex[2], f[2] = xc, fc
            else:
                for i in range(1, 3):
                    simplex[i] = simplex[0] + 0.5 * (simplex[i] - simplex[0])
                    f[i] = _profile(prefix, xs, totals, simplex[i], allowed)
    best = np.argmin(f)
    return min(simplex[best, 0], simplex[best, 1]), max(simplex[best, 0], simplex[best, 1])
