"""Independent baselines for the tests and the benchmarks (nothing here imports sweep).

``scipy_events``: scipy ``solve_ivp`` restarted at every event, with its own force law
and stick rule; ``scipy_forced`` the same under harmonic forcing, with stick releases
found by Brent's method on |Fs + f0 cos(omega t)| - ffmax.  ``scipy_sign``: ``solve_ivp`` on the piecewise force law with
``np.sign`` friction and no events, as a user would write it first.  ``naive_rk4``: the
textbook fixed-step RK4 that steps over the switching surfaces.  Each can be capped in
wall time: a run past the cap raises ``TimeCap``.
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


def _release(x, t, k1, k2, l, ffmax, f0, omega, t_end):
    """First t' > t with |Fs(x) + f0 cos(omega t')| > ffmax (scan + brentq), or None."""
    from scipy.optimize import brentq

    def excess(tt):
        return abs(spring_force(x, k1, k2, l) + f0 * math.cos(omega * tt)) - ffmax

    h = 2 * math.pi / omega / 256
    a = t
    while a < t_end:
        b = min(a + h, t_end)
        if excess(b) > 0:
            root = brentq(excess, a, b, xtol=1e-15, rtol=1e-15) if excess(a) < 0 else a
            force = spring_force(x, k1, k2, l) + f0 * math.cos(omega * b)
            return root, math.copysign(1.0, force)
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
    """Events [(t, kind, x)] (kind: 'turn', 'stick', 'release', 'cross') and the final
    (x, v) at t_end of the forced oscillator, by solve_ivp restarted at every event.

    The step is capped at 1/64 of the shortest period (forcing or spring) so that no
    pair of velocity zeros falls inside one step unseen.
    """
    rates = [omega] + [math.sqrt(k / m) for k in (k1, k2) if k > 0]
    max_step = 2 * math.pi / max(rates) / 64
    t, x, v = 0.0, float(x0), float(v0)
    out = []
    s = math.copysign(1.0, v) if v != 0 else 0.0
    at_rest = v == 0.0
    while t < t_end:
        if at_rest:
            force = spring_force(x, k1, k2, l) + f0 * math.cos(omega * t)
            if abs(force) <= ffmax:
                if t > 0:
                    out.append((t, "stick", x))
                found = _release(x, t, k1, k2, l, ffmax, f0, omega, t_end)
                if found is None:
                    return out, (x, 0.0)
                t, s = found
                out.append((t, "release", x))
            else:
                s = math.copysign(1.0, force)
                if t > 0:
                    out.append((t, "turn", x))
            at_rest = False
        k, xo, edge = _region_of(x, s, k1, k2, l)

        def rhs(tt, z, k=k, xo=xo, s=s):
            return [z[1], (-k * (z[0] - xo) - c * z[1] - s * ffmax
                           + f0 * math.cos(omega * tt)) / m]

        events = _event_functions(s, edge)
        sol = solve_ivp(rhs, (t, t_end), [x, v], method=method, rtol=rtol, atol=atol,
                        events=events, max_step=max_step)
        if sol.status != 1:
            return out, (float(sol.y[0, -1]), float(sol.y[1, -1]))
        hit = 0 if sol.t_events[0].size else 1
        t = float(sol.t_events[hit][0])
        x, v = (float(q) for q in sol.y_events[hit][0])
        if hit == 1:
            x = edge
            out.append((t, "cross", x))
            continue
        v = 0.0
        at_rest = True
    return out, (x, v)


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
