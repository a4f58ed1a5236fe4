"""Independent baselines for the tests and the benchmarks (nothing here imports sweep).

``scipy_events``: scipy ``solve_ivp`` restarted at every event, with its own force law
and stick rule; ``scipy_driven`` the same under any external force f(t) (restarted at
its kinks too), with stick releases found by Brent's method on |Fs + f(t)| - ffmax, and
``scipy_forced`` under harmonic forcing.  ``scipy_sign``: ``solve_ivp`` on the piecewise
force law with ``np.sign`` friction and no events, as a user would write it first.
``naive_rk4``: the textbook fixed-step RK4 that steps over the switching surfaces. Each
can be capped in wall time: a run past the cap raises ``TimeCap``.
"""

import math
import time

import numpy as np
from scipy.integrate import solve_ivp


class TimeCap(Exception):
    """A baseline run went past its wall-time cap."""


def _capped(fun, cap):
    if cap is None:
        return fun
    deadline = time.perf_counter() + cap

    def wrapped(t, z):
        if time.perf_counter() > deadline:
            raise TimeCap
        return fun(t, z)

    return wrapped


def spring_force(x, k1, k2, l):
    if x > l:
        return -k1 * (x - l)
    if x < 0.0:
        return -k2 * x
    return 0.0


def _region_of(x, s, k1, k2, l):
    """(k, origin, edge ahead or None) of the region at x moving in direction s."""
    if x > l or (x == l and s > 0):
        return k1, l, (l if s < 0 else None)
    if x < 0 or (x == 0 and s < 0):
        return k2, 0.0, (0.0 if s > 0 else None)
    return 0.0, 0.0, (l if s > 0 else 0.0)


def _event_functions(s, edge):
    """Terminal solve_ivp events: v = 0 reached moving in direction s, and the edge
    ahead (None: none) crossed."""
    def v_zero(_, z):
        return z[1]

    v_zero.terminal = True
    v_zero.direction = -s
    events = [v_zero]
    if edge is not None:
        def at_edge(_, z):
            return z[0] - edge

        at_edge.terminal = True
        at_edge.direction = s
        events.append(at_edge)
    return events


def _release(x, t, k1, k2, l, ffmax, force, t_end, h):
    """First t' > t with |Fs(x) + force(t')| > ffmax (a scan by h, then brentq), or None."""
    from scipy.optimize import brentq

    def excess(tt):
        return abs(spring_force(x, k1, k2, l) + force(tt)) - ffmax

    a = t
    while a < t_end:
        b = min(a + h, t_end)
        if excess(b) > 0:
            root = brentq(excess, a, b, xtol=1e-15, rtol=1e-15) if excess(a) < 0 else a
            return root, math.copysign(1.0, spring_force(x, k1, k2, l) + force(b))
        a = b
    return None


def scipy_events(m, k1, k2, l, c, ffmax, x0, v0, t_end, rtol=1e-13, atol=1e-13,
                 method="DOP853", cap=None):
    """Turning points [(t, x)] and the final (kind, t, x) by solve_ivp with restarts."""
    deadline = None if cap is None else time.perf_counter() + cap
    t, x, v = 0.0, float(x0), float(v0)
    turning = []
    if v == 0.0:
        force = spring_force(x, k1, k2, l)
        if abs(force) <= ffmax:
            return [], ("stick", 0.0, x)
        s = math.copysign(1.0, force)
        turning.append((0.0, x))
    else:
        s = math.copysign(1.0, v)
    while t < t_end:
        k, xo, edge = _region_of(x, s, k1, k2, l)

        def rhs(_, z, k=k, xo=xo, s=s):
            return [z[1], (-k * (z[0] - xo) - c * z[1] - s * ffmax) / m]

        events = _event_functions(s, edge)
        remaining = None if deadline is None else deadline - time.perf_counter()
        if remaining is not None and remaining <= 0:
            raise TimeCap
        sol = solve_ivp(_capped(rhs, remaining), (t, t_end), [x, v], method=method,
                        rtol=rtol, atol=atol, events=events)
        if sol.status != 1:
            return turning, ("end", t_end, sol.y[0, -1])
        hit = 0 if sol.t_events[0].size else 1
        t = float(sol.t_events[hit][0])
        x, v = (float(q) for q in sol.y_events[hit][0])
        if hit == 1:
            x = edge
            continue
        v = 0.0
        turning.append((t, x))
        force = spring_force(x, k1, k2, l)
        if abs(force) <= ffmax:
            return turning, ("stick", t, x)
        s = math.copysign(1.0, force)
    return turning, ("end", t_end, x)


def scipy_forced(m, k1, k2, l, c, ffmax, f0, omega, x0, v0, t_end, rtol=1e-12,
                 atol=1e-13, method="DOP853"):
    """``scipy_driven`` under harmonic forcing f0 cos(omega t), the step capped at 1/64
    of the shortest period (forcing or spring)."""
    rates = [omega] + [math.sqrt(k / m) for k in (k1, k2) if k > 0]
    period = 2 * math.pi / max(rates)
    return scipy_driven(m, k1, k2, l, c, ffmax, lambda tt: f0 * math.cos(omega * tt), x0,
                        v0, t_end, period / 64, rtol=rtol, atol=atol, method=method)[:2]


def scipy_driven(m, k1, k2, l, c, ffmax, force, x0, v0, t_end, max_step, breaks=(),
                 t_eval=None, rtol=1e-12, atol=1e-13, method="DOP853"):
    """Events [(t, kind, x)] (kind: 'turn', 'stick', 'release', 'cross'), the final
    (x, v) at t_end and, when ``t_eval`` is given, (x, v, a) there, of the oscillator
    under the external force ``force(t)`` [N], by solve_ivp restarted at every event
    and at every time in ``breaks`` (where the force has a kink).

    ``max_step`` caps the step so that no pair of velocity zeros falls inside one step
    unseen; releases from a stick are found by a scan of the same step and Brent's
    method on |Fs + force| - ffmax.
    """
    t, x, v = 0.0, float(x0), float(v0)
    out = []
    s = math.copysign(1.0, v) if v != 0 else 0.0
    at_rest = v == 0.0
    stops = sorted(b for b in breaks if 0.0 < b < t_end) + [t_end]
    t_eval = None if t_eval is None else np.asarray(t_eval, float)
    states = None if t_eval is None else np.full((3, t_eval.size), np.nan)

    def fill(t_a, t_b, values):
        if states is not None:
            idx = np.flatnonzero((t_eval >= t_a) & (t_eval < t_b))
            if idx.size:  # scipy's dense output takes no empty array
                states[:, idx] = values(t_eval[idx])

    while t < t_end:
        if at_rest:
            drive = spring_force(x, k1, k2, l) + force(t)
            if abs(drive) <= ffmax:
                if t > 0:
                    out.append((t, "stick", x))
                found = _release(x, t, k1, k2, l, ffmax, force, t_end, max_step)
                t_rel = t_end if found is None else found[0]
                fill(t, t_rel if found else np.inf,
                     lambda tt, x=x: np.array([np.full_like(tt, x), 0 * tt, 0 * tt]))
                if found is None:
                    return out, (x, 0.0), states
                t, s = found
                out.append((t, "release", x))
            else:
                s = math.copysign(1.0, drive)
                if t > 0:
                    out.append((t, "turn", x))
            at_rest = False
        k, xo, edge = _region_of(x, s, k1, k2, l)

        def accel(tt, z, k=k, xo=xo, s=s):
            return (-k * (z[0] - xo) - c * z[1] - s * ffmax + force(tt)) / m

        def rhs(tt, z, accel=accel):
            return [z[1], accel(tt, z)]

        events = _event_functions(s, edge)
        stop = next(b for b in stops if b > t)
        sol = solve_ivp(rhs, (t, stop), [x, v], method=method, rtol=rtol, atol=atol,
                        events=events, max_step=max_step, dense_output=True)
        t_next = float(sol.t[-1]) if sol.status != 1 else None
        hit = None
        if sol.status == 1:
            hit = 0 if sol.t_events[0].size else 1
            t_next = float(sol.t_events[hit][0])

        def values(tt, sol=sol, accel=accel):
            z = sol.sol(tt)
            return np.array([z[0], z[1], accel(tt, z)])

        fill(t, t_next if t_next < t_end else np.inf, values)
        if hit is None:
            t, x, v = t_next, float(sol.y[0, -1]), float(sol.y[1, -1])
            continue
        t = t_next
        x, v = (float(q) for q in sol.y_events[hit][0])
        if hit == 1:
            x = edge
            out.append((t, "cross", x))
            continue
        v = 0.0
        at_rest = True
    return out, (x, v), states


def scipy_sign(m, k1, k2, l, c, ffmax, x0, v0, t_end, t_eval, rtol, atol=None,
               method="RK45", cap=None, velocity=False):
    """x (and v, with ``velocity``) at ``t_eval`` from solve_ivp on the raw force law with
    np.sign friction."""
    def rhs(_, z):
        return [z[1], (spring_force(z[0], k1, k2, l) - c * z[1] - ffmax * np.sign(z[1])) / m]

    sol = solve_ivp(_capped(rhs, cap), (0.0, t_end), [x0, v0], method=method, rtol=rtol,
                    atol=rtol if atol is None else atol, t_eval=t_eval)
    return (sol.y[0], sol.y[1]) if velocity else sol.y[0]


def naive_rk4(m, k1, k2, l, c, ffmax, x0, v0, t_end, dt, cap=None):
    """Fixed-step RK4 on the full piecewise force law with np.sign friction."""
    deadline = None if cap is None else time.perf_counter() + cap
    def acc(x, v):
        return (spring_force(x, k1, k2, l) - c * v - ffmax * np.sign(v)) / m

    n = int(round(t_end / dt))
    xs = np.empty(n + 1)
    vs = np.empty(n + 1)
    x, v = x0, v0
    xs[0], vs[0] = x, v
    for i in range(n):
        if deadline is not None and i % 4096 == 0 and time.perf_counter() > deadline:
            raise TimeCap
        a1 = acc(x, v)
        a2 = acc(x + 0.5 * dt * v, v + 0.5 * dt * a1)
        v2 = v + 0.5 * dt * a1
        v3 = v + 0.5 * dt * a2
        a3 = acc(x + 0.5 * dt * v2, v3)
        v4 = v + dt * a3
        a4 = acc(x + dt * v3, v4)
        x, v = x + dt * (v + 2 * v2 + 2 * v3 + v4) / 6, v + dt * (a1 + 2 * a2 + 2 * a3 + a4) / 6
        xs[i + 1], vs[i + 1] = x, v
    return xs, vs
