"""Bootstrap intervals: parametric refits of whichever stage gives the estimate (the
equation error, or the output error) on records simulated from the fit with the
records' own noise."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import output_error as oe
from .data import check_signals
from .design import SIGNED
from .equation_error import candidates, predict_acceleration
from .prepare import MIN_SAMPLES, Problem, prepare
from .result import FitResult, Z95
from .select import Variant, fit_variant


def bootstrap(result: FitResult, best: Variant, problem: Problem, n_boot: int,
               seed: int) -> None:
    """Parametric bootstrap over noise with bias-corrected normal intervals."""
    rng = np.random.default_rng(seed)
    coef = best.coefficients()
    m = result.m
    paths = []
    for r in problem.records:
        v_model = np.where(r.slow, 0.0, r.v)
        a_model = predict_acceleration(r.x_smooth, v_model, m, coef, best.x_gap, best.x_upper, r.f)
        noise_a = float(np.std(r.a[r.used] - a_model[r.used])) if r.used.any() else 0.0
        paths.append((r, a_model, noise_a))
    names = [n for n, e in result.params.items() if e.identifiable and e.fixed is None]
    draws = {name: [] for name in names}
    edges = candidates(problem)
    for _ in range(n_boot):
        try:
            records = []
            for r, a_model, noise_a in paths:
                n = len(r.x)
                xb = r.x_smooth + r.noise_x * rng.standard_normal(n)
                ab = a_model + noise_a * rng.standard_normal(n)
                fb = r.f + r.noise_f * rng.standard_normal(n) if r.has_force else None
                vb = None if r.window != 1 else r.v + r.noise_v * rng.standard_normal(n)
                sig = check_signals(r.t, xb, ab, vb, fb, min_samples=MIN_SAMPLES)
                records.append(prepare(sig, None if r.window == 1 else r.window))
            boot = Problem(records, problem.m, problem.fit_m)
            fitted = fit_variant(boot.design(), Variant(best.springs, best.terms,
                                                        best.fit_m),
                                 edges, start=(best.x_gap, best.x_upper), xatol=1e-7)
        except (ValueError, np.linalg.LinAlgError):
            continue
        values = fitted.coefficients() | {"x_gap": fitted.x_gap, "x_upper": fitted.x_upper,
                                          "l": fitted.x_upper - fitted.x_gap}
        for name in names:
            draws[name].append(values[name])
    _bootstrap_intervals(result, draws)
    levels = ", ".join(f"x: {r.noise_x:.3g} m, a: {noise_a:.3g} m/s2"
                       + (f", f: {r.noise_f:.3g} N" if r.has_force else "")
                       for r, _, noise_a in paths)
    result.intervals = (f"parametric bootstrap over noise: {n_boot} refits of the fitted "
                        f"model plus noise ({levels}, estimated), velocity estimate and "
                        "edge search redone each time; normal intervals about the estimate, "
                        "widened by the refits' mean shift")


def bootstrap_output_error(result: FitResult, fitted: oe.OutputErrorFit, signals,
                            problem: Problem, n_boot: int, seed: int) -> None:
    """Parametric bootstrap of the output error: the fitted model's x and a (each
    stretch from its fitted state) plus white noise at the residual's level, refitted
    from the estimate."""
    rng = np.random.default_rng(seed)
    windows = [r.window for r in problem.records]
    paths = []
    used = [r.used for r in problem.records]
    for i, (sig, r, u) in enumerate(zip(signals, fitted.residuals, used)):
        x, a = oe.fitted_record(fitted, sig, i)
        sd_a = float(np.std(sig.a[u] - a[u])) if u.any() else 0.0
        paths.append((sig, x, a, float(np.sqrt(np.mean(r * r))), sd_a))
    names = list(oe.edge_covariance(fitted))
    draws = {name: [] for name in names}
    for _ in range(n_boot):
        records = [replace(sig, x=x + sd_x * rng.standard_normal(x.size),
                           a=a + sd_a * rng.standard_normal(a.size))
                   for sig, x, a, sd_x, sd_a in paths]
        try:
            again = oe.fit(records, fitted.values, fitted.names, windows, used)
        except (ValueError, np.linalg.LinAlgError):
            continue
        for name in names:
            draws[name].append(again.values[name])
    _bootstrap_intervals(result, draws)
    levels = ", ".join(f"x: {sd_x:.3g} m, a: {sd_a:.3g} m/s2" for *_, sd_x, sd_a in paths)
    result.intervals = (f"parametric bootstrap of the output error: {n_boot} refits of "
                        f"the fitted model's x and a plus white noise at the residuals' "
                        f"levels ({levels}); normal intervals about the estimate")


def _bootstrap_intervals(result: FitResult, draws: dict[str, list]) -> None:
    """Standard errors from the refits and intervals centred on the estimate, widened
    by the refits' mean shift from it (a bias the estimate may carry)."""
    for name, values in draws.items():
        d = np.asarray(values, float)
        d = d[np.isfinite(d)]
        if d.size < 20:
            continue
        est = result.params[name]
        sd = float(np.std(d, ddof=1))
        half = Z95 * sd + abs(float(np.mean(d)) - est.value)
        lo, hi = est.value - half, est.value + half
        if name not in SIGNED and name not in ("x_gap", "x_upper"):
            lo = max(lo, 0.0)
        est.wald_stderr, est.stderr = est.stderr, sd
        est.ci95 = (lo, hi)
