"""The jitted solvers of the identification against scipy's on the same problems:
the exact non-negative least squares (``identify._nnls.nnls_at`` through
``Design.solve``) against ``scipy.optimize.nnls``, and the jitted Nelder-Mead over the
two edges against ``scipy.optimize.minimize(method="Nelder-Mead")``."""

import numpy as np
import pytest
from scipy import optimize

from identify.design import Design, global_columns, regressors
from sweep.model import net_force

SUBSETS = [(True, True, True, True, False), (True, False, True, True, False),
           (False, True, False, True, False), (True, True, False, False, False),
           (False, False, True, True, False)]
#: Subsets with the constant force, whose coefficient may take either sign.
SIGNED_SUBSETS = [(True, True, True, True, True), (True, False, False, True, True),
                  (False, False, True, False, True)]


def _problem(seed, n=400, noise=0.5):
    """Samples of the force law with gap [lo, hi] plus noise, and the edges."""
    rng = np.random.default_rng(seed)
    lo, hi = rng.uniform(-1.0, 0.0), rng.uniform(0.5, 1.5)
    k1, k2, c, ffmax = rng.uniform(1.0, 10.0, 2).tolist() + rng.uniform(0.0, 1.0, 2).tolist()
    x = rng.uniform(-2.5, 3.0, n)
    v = rng.normal(0.0, 1.0, n)
    y = net_force(x - lo, v, k1, k2, hi - lo, c, ffmax) + noise * rng.standard_normal(n)
    return x, v, y, lo, hi


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("allowed", SUBSETS)
def test_exact_nnls_equals_scipy_nnls(seed, allowed):
    x, v, y, lo, hi = _problem(seed)
    # edges off the truth, some coefficients then want to be negative
    rng = np.random.default_rng(100 + seed)
    lo, hi = lo + rng.uniform(-0.5, 0.5), hi + rng.uniform(-0.5, 0.5)
    # random signs on y make the non-negativity bind on some problems
    y = y * (1 if seed % 2 else -1)
    g = global_columns(v)
    theta, sse = Design(x, g, y).solve(lo, hi, allowed)
    phi = regressors(x, g, lo, hi)[:, list(allowed)]
    ref, rnorm = optimize.nnls(phi, y)
    np.testing.assert_allclose(theta[list(allowed)], ref, rtol=1e-7, atol=1e-9)
    assert np.all(theta[[not a for a in allowed]] == 0.0)
    assert sse == pytest.approx(rnorm ** 2, rel=1e-9)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("allowed", SIGNED_SUBSETS)
def test_a_signed_column_equals_scipy_bounded_least_squares(seed, allowed):
    x, v, y, lo, hi = _problem(seed)
    y = y + (0.7 if seed % 2 else -0.7)  # a constant force of either sign
    rng = np.random.default_rng(200 + seed)
    lo, hi = lo + rng.uniform(-0.3, 0.3), hi + rng.uniform(-0.3, 0.3)
    g = global_columns(v)
    theta, sse = Design(x, g, y).solve(lo, hi, allowed)
    phi = regressors(x, g, lo, hi)[:, list(allowed)]
    lower = [-np.inf if i == 4 else 0.0 for i, a in enumerate(allowed) if a]
    ref = optimize.lsq_linear(phi, y, bounds=(lower, np.inf), tol=1e-14, method="bvls")
    np.testing.assert_allclose(theta[list(allowed)], ref.x, rtol=1e-7, atol=1e-9)
    assert sse == pytest.approx(2 * ref.cost, rel=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_edge_search_matches_scipy_nelder_mead(seed):
    x, v, y, lo, hi = _problem(seed, n=2000, noise=0.05)
    design = Design(x, global_columns(v), y)
    allowed = (True, True, True, True, False)
    start = (lo + 0.05, hi - 0.05)

    def profile(edges):
        return design.solve(edges[0], edges[1], allowed)[1]

    ours = design.minimize_edges(start, 0.1, allowed, 1e-10)
    # fatol is absolute: 1e-12 of a profile of about 5 is 50 times its rounding (sums of
    # 2000 squares); at 1e-14 the simplex can stall on rounding and never converge
    ref = optimize.minimize(profile, start, method="Nelder-Mead",
                            options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000,
                                     "initial_simplex": [start, (start[0] + 0.1, start[1]),
                                                         (start[0], start[1] + 0.1)]})
    assert ref.success
    # the same minimum: no worse a profile than scipy's, and the edges to 2e-7 (the
    # profile rises by only about 2e-11 over 1e-7 of an edge here, measured: below that
    # the two searches stop where rounding of the profile lets them)
    np.testing.assert_allclose(ours, ref.x, rtol=0, atol=2e-7)
    assert profile(ours) <= ref.fun * (1 + 1e-10)
