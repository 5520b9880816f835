"""The compiled hybrid integrator: DOP853 with dense output and event location.

This file is a *template*. :mod:`gaitatlas.hybrid.compile` copies it once per
(model, section) pair, replacing the block between the ``MODEL IMPORTS`` markers
by imports of that model's compiled functions, so that numba can inline the
model into the integrator and cache the result on disk. The engine itself knows
nothing about legs or gaits: a model supplies

- ``rhs(t, y, z, p, dydt)``         continuous flow (MODELS.md M1),
- ``events(t, y, z, p, g)``         all event functions at once (M2),
- ``directions(z, p, d)``           firing direction of each event in the
                                    discrete state z: +1 upward, -1 downward,
                                    0 inactive,
- ``handle(k, t, y, z, p)``         the handler of event k (M3); changes z and
                                    may reset y; returns 0, or a model failure
                                    code > 0 that ends the run,
- ``group_done(t, y, z, p)``        called after each group of simultaneous
                                    events: 0 to go on, -1 to stop (a terminal
                                    event of the model's own rule), > 0 a
                                    model failure code,

and constants ``N_STATE``, ``N_DISC``, ``N_EVENTS``. A section module supplies
``section_start``, ``section_end`` and ``section_stop`` for Poincaré maps (M4).

Numerics (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4–II.6):

- DOP853 steps with the 5th/3rd-order combined error estimate and the
  7th-order continuous extension (three extra stages per step);
- after every accepted step each active event function is sampled on the dense
  output at ``N_SAMPLES`` interior points; a directional sign change between
  two samples, or a sampled extremum that reaches the surface (refined by a
  golden-section search on the interpolant), brackets a crossing, so a
  crossing and re-crossing inside one step is not stepped over;
- the root is located on the interpolant by the Illinois method to
  ``ROOT_TOL`` in time, then one RK step is taken from the start of the step to
  the root, so the state at the event has full step accuracy; no extra steps are
  spent searching;
- all events whose roots lie within ``SIMULTANEOUS_TOL`` of the earliest root
  fire together, handlers applied in event order;
- a fired event that stays active keeps its pre-crossing sign clamped to 0, so
  it cannot fire twice on the same crossing.
"""

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dc

# --- BEGIN MODEL IMPORTS ---
from gaitatlas.models.bouncing_ball import (  # noqa: F401
    N_DISC,
    N_EVENTS,
    N_STATE,
    directions,
    events,
    group_done,
    handle,
    rhs,
)
from gaitatlas.hybrid.no_section import (  # noqa: F401
    N_REDUCED,
    section_end,
    section_start,
    section_stop,
)
# --- END MODEL IMPORTS ---

N_STAGES = 12
A = np.ascontiguousarray(_dc.A[:N_STAGES, :N_STAGES])
B = np.ascontiguousarray(_dc.B)
C = np.ascontiguousarray(_dc.C[:N_STAGES])
E3 = np.ascontiguousarray(_dc.E3)
E5 = np.ascontiguousarray(_dc.E5)
D = np.ascontiguousarray(_dc.D)
A_EXTRA = np.ascontiguousarray(_dc.A[N_STAGES + 1:])
C_EXTRA = np.ascontiguousarray(_dc.C[N_STAGES + 1:])

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
N_SAMPLES = 4
ROOT_TOL = 4e-16          # relative, in time
SIMULTANEOUS_TOL = 1e-12  # relative to max(1, |t|)
SURFACE_TOL = 1e-12       # |g| below which an event function is on its surface
MAX_STEPS = 1_000_000

# engine status codes (see gaitatlas.hybrid.status)
STOPPED = 0
T_MAX = 1
MAX_EVENTS = 2
STEP_TOO_SMALL = 3
NON_FINITE = 4
MODEL_FAILURE = 5
MAX_STEPS_REACHED = 6
OUTPUT_FULL = 7
BAD_START = 8


@njit(cache=True)
def _rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp):
    """One DOP853 step from (t, y) with derivative f: stages in K, result in
    y_new, derivative there in f_new (loops skip the tableau's zeros)."""
    n = y.shape[0]
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(n):
            ytmp[i] = y[i]
        for j in range(s):
            a = A[s, j]
            if a != 0.0:
                ha = h * a
                for i in range(n):
                    ytmp[i] += ha * K[j, i]
        rhs(t + C[s] * h, ytmp, z, p, K[s])
    for i in range(n):
        y_new[i] = y[i]
    for j in range(N_STAGES):
        b = B[j]
        if b != 0.0:
            hb = h * b
            for i in range(n):
                y_new[i] += hb * K[j, i]
    rhs(t + h, y_new, z, p, f_new)
    for i in range(n):
        K[N_STAGES, i] = f_new[i]


@njit(cache=True)
def _error_norm(y, y_new, h, K, rtol, atol, e5v, e3v):
    n = y.shape[0]
    for i in range(n):
        e5v[i] = 0.0
        e3v[i] = 0.0
    for j in range(N_STAGES + 1):
        c5 = E5[j]
        c3 = E3[j]
        if c5 != 0.0 or c3 != 0.0:
            for i in range(n):
                e5v[i] += c5 * K[j, i]
                e3v[i] += c3 * K[j, i]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        a5 = e5v[i] / sc
        a3 = e3v[i] / sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * n)


@njit(cache=True)
def _dense_coefficients(t, y, y_new, f, f_new, h, z, p, K, F, ytmp):
    """Coefficients F (7 x n) of the 7th-order continuous extension."""
    n = y.shape[0]
    for s in range(3):
        row = N_STAGES + 1 + s
        for i in range(n):
            ytmp[i] = y[i]
        for j in range(row):
            a = A_EXTRA[s, j]
            if a != 0.0:
                ha = h * a
                for i in range(n):
                    ytmp[i] += ha * K[j, i]
        rhs(t + C_EXTRA[s] * h, ytmp, z, p, K[row])
    for i in range(n):
        dy = y_new[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * f[i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + f[i])
    for r in range(4):
        for i in range(n):
            F[3 + r, i] = 0.0
        for j in range(N_STAGES + 4):
            d = D[r, j]
            if d != 0.0:
                hd = h * d
                for i in range(n):
                    F[3 + r, i] += hd * K[j, i]


@njit(cache=True)
def _dense_eval(F, y_old, theta, out):
    """Evaluate the continuous extension at theta in [0, 1] of the step."""
    n = y_old.shape[0]
    for i in range(n):
        acc = 0.0
        for r in range(6, -1, -1):
            acc += F[r, i]
            if (6 - r) % 2 == 0:
                acc *= theta
            else:
                acc *= 1.0 - theta
        out[i] = acc + y_old[i]


@njit(cache=True)
def _signed_event(k, theta, F, y_old, t, h, z, p, ybuf, gbuf, d):
    _dense_eval(F, y_old, theta, ybuf)
    events(t + theta * h, ybuf, z, p, gbuf)
    return d * gbuf[k]


@njit(cache=True)
def _locate_root(k, a, sa, b, sb, F, y_old, t, h, z, p, ybuf, gbuf, d):
    """Illinois regula falsi for s(theta) = d*g_k on [a, b], s(a) < 0 <= s(b).

    Returns theta on the crossed side (s >= 0) within ROOT_TOL in time.
    """
    tol = ROOT_TOL * max(1.0, abs(t)) / abs(h)
    side = 0
    for _ in range(200):
        if b - a <= tol:
            break
        c = (a * sb - b * sa) / (sb - sa)
        if not (c > a and c < b):
            c = 0.5 * (a + b)
        sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
        if sc >= 0.0:
            b = c
            sb = sc
            if side == 1:
                sa *= 0.5
            side = 1
            if sc == 0.0:
                break
        else:
            a = c
            sa = sc
            if side == -1:
                sb *= 0.5
            side = -1
    return b


@njit(cache=True)
def _golden_max(k, a, b, F, y_old, t, h, z, p, ybuf, gbuf, d, target):
    """Maximise s(theta) on [a, b] by golden-section search, stopping early
    once s >= target; returns (theta, s)."""
    gr = 0.6180339887498949
    c = b - gr * (b - a)
    e = a + gr * (b - a)
    sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
    se = _signed_event(k, e, F, y_old, t, h, z, p, ybuf, gbuf, d)
    for _ in range(60):
        if sc >= target:
            return c, sc
        if se >= target:
            return e, se
        if b - a < 1e-12:
            break
        if sc > se:
            b = e
            e = c
            se = sc
            c = b - gr * (b - a)
            sc = _signed_event(k, c, F, y_old, t, h, z, p, ybuf, gbuf, d)
        else:
            a = c
            c = e
            sc = se
            e = a + gr * (b - a)
            se = _signed_event(k, e, F, y_old, t, h, z, p, ybuf, gbuf, d)
    if sc > se:
        return c, sc
    return e, se


@njit(cache=True)
def _step_to_root(k, t, y, f, h0, h, z, p, K, F, y_new, f_new, ytmp, ybuf,
                  gbuf, d):
    """Step from (t, y) to the root of event k and polish it on the step map.

    The interpolant's root h0 starts a secant iteration on
    φ(h) = d·g_k(RK step of size h): the located event then satisfies its
    condition to the step's accuracy, not just the interpolant's. Returns the
    step size taken; y_new holds the state there.
    """
    if h0 <= 0.0:
        for i in range(y.shape[0]):
            y_new[i] = y[i]
        return 0.0
    _rk_step(t, y, f, h0, z, p, K, y_new, f_new, ytmp)
    events(t + h0, y_new, z, p, gbuf)
    phi0 = d * gbuf[k]
    scale = 1e-14 * (1.0 + abs(gbuf[k]))
    if abs(phi0) <= 4e-16:
        return h0
    # slope of φ from the interpolant around the root
    th = h0 / h
    dth = 1e-6
    sp = _signed_event(k, min(th + dth, 1.0), F, y, t, h, z, p, ybuf, gbuf, d)
    sm = _signed_event(k, max(th - dth, 0.0), F, y, t, h, z, p, ybuf, gbuf, d)
    slope = (sp - sm) / ((min(th + dth, 1.0) - max(th - dth, 0.0)) * h)
    if slope == 0.0 or not np.isfinite(slope):
        return h0
    h1 = h0 - phi0 / slope
    if not (h1 > 0.0 and h1 <= h * (1.0 + 1e-12)) or abs(h1 - h0) > 1e-6 * h:
        # the interpolant's root is already the better estimate
        _rk_step(t, y, f, h0, z, p, K, y_new, f_new, ytmp)
        return h0
    _rk_step(t, y, f, h1, z, p, K, y_new, f_new, ytmp)
    events(t + h1, y_new, z, p, gbuf)
    phi1 = d * gbuf[k]
    if abs(phi1) > abs(phi0) + scale:
        _rk_step(t, y, f, h0, z, p, K, y_new, f_new, ytmp)
        return h0
    return h1


@njit(cache=True)
def _initial_step(t, y, f, z, p, rtol, atol, t_max):
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, t_max - t)
    y1 = np.empty(n)
    f1 = np.empty(n)
    for i in range(n):
        y1[i] = y[i] + h0 * f[i]
    rhs(t + h0, y1, z, p, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(y[i]) * rtol
        d2 += ((f1[i] - f[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, t_max - t)


@njit(cache=True)
def _record_dense(F, y_old, t, h, t_from, t_to, dt_out, next_out, z,
                  out_t, out_y, out_z, n_out):
    """Record samples at multiples of dt_out in (t_from, t_to] of this step."""
    cap = out_t.shape[0]
    while next_out <= t_to and n_out < cap:
        if next_out > t_from:
            theta = (next_out - t) / h
            _dense_eval(F, y_old, theta, out_y[n_out])
            out_t[n_out] = next_out
            for i in range(z.shape[0]):
                out_z[n_out, i] = z[i]
            n_out += 1
        next_out += dt_out
    return next_out, n_out


@njit(cache=True)
def _record_point(t, y, z, out_t, out_y, out_z, n_out):
    if n_out < out_t.shape[0]:
        out_t[n_out] = t
        for i in range(y.shape[0]):
            out_y[n_out, i] = y[i]
        for i in range(z.shape[0]):
            out_z[n_out, i] = z[i]
        n_out += 1
    return n_out


@njit(cache=True)
def integrate(t0, y, z, p, t_max, rtol, atol, h_max, stop_event, stop_count,
              ev_t, ev_k, ev_y, ev_z, dt_out, out_t, out_y, out_z):
    """Integrate the hybrid system from (t0, y, z); y and z are updated in place.

    Stops at the ``stop_count``-th firing of event ``stop_event`` (-1: never),
    at ``t_max``, when the event log (capacity ``len(ev_t)``) is full, or on a
    failure. Trajectory samples every ``dt_out`` (0: none) plus the states just
    before and after every event go to ``out_*`` (capacity ``len(out_t)``);
    ``dt_out < 0`` records the state after every accepted step instead (the
    integrator's own, full-accuracy points).

    Returns (status, model_code, t, n_events, n_out, n_steps, n_rhs).
    """
    n = y.shape[0]
    ne = N_EVENTS
    K = np.empty((N_STAGES + 4, n))
    F = np.empty((7, n))
    f = np.empty(n)
    f_new = np.empty(n)
    y_new = np.empty(n)
    y_old = np.empty(n)
    ybuf = np.empty(n)
    ytmp = np.empty(n)
    e5v = np.empty(n)
    e3v = np.empty(n)
    g_prev = np.empty(ne)
    g_new = np.empty(ne)
    gbuf = np.empty(ne)
    G = np.empty((N_SAMPLES + 2, ne))
    dirs = np.zeros(ne, np.int64)
    roots = np.empty(ne)
    fired = np.zeros(ne, np.bool_)
    cap_ev = ev_t.shape[0]
    recording = dt_out != 0.0
    every_step = dt_out < 0.0

    t = t0
    n_events = 0
    n_out = 0
    n_steps = 0
    n_rhs = 0
    stops = 0
    next_out = t0
    directions(z, p, dirs)
    rhs(t, y, z, p, f)
    events(t, y, z, p, g_prev)
    n_rhs += 1
    if recording:
        n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
        next_out = t0 + dt_out if dt_out > 0.0 else np.inf
    if t_max <= t:
        return T_MAX, 0, t, n_events, n_out, n_steps, n_rhs
    h = _initial_step(t, y, f, z, p, rtol, atol, t_max)
    n_rhs += 1
    h = min(h, h_max)
    rejected = False
    while True:
        if n_steps >= MAX_STEPS:
            return MAX_STEPS_REACHED, 0, t, n_events, n_out, n_steps, n_rhs
        if t >= t_max:
            return T_MAX, 0, t, n_events, n_out, n_steps, n_rhs
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h = min(h, h_max)
        if t + h > t_max:
            h = t_max - t
        if h < min_step:
            return STEP_TOO_SMALL, 0, t, n_events, n_out, n_steps, n_rhs
        _rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp)
        n_rhs += N_STAGES
        err = _error_norm(y, y_new, h, K, rtol, atol, e5v, e3v)
        if not np.isfinite(err):
            if h <= min_step * 2:
                return NON_FINITE, 0, t, n_events, n_out, n_steps, n_rhs
            h *= MIN_FACTOR
            rejected = True
            continue
        if err > 1.0:
            h *= max(MIN_FACTOR, SAFETY * err ** (-1.0 / 8.0))
            rejected = True
            continue
        if err == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * err ** (-1.0 / 8.0))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        h_next = h * factor
        n_steps += 1
        t_new = t + h

        # --- event detection on the dense output -------------------------
        events(t_new, y_new, z, p, g_new)
        _dense_coefficients(t, y, y_new, f, f_new, h, z, p, K, F, ytmp)
        n_rhs += 3
        for i in range(n):
            y_old[i] = y[i]
        for k in range(ne):
            G[0, k] = g_prev[k]
            G[N_SAMPLES + 1, k] = g_new[k]
        for j in range(1, N_SAMPLES + 1):
            _dense_eval(F, y_old, j / (N_SAMPLES + 1.0), ybuf)
            events(t + h * j / (N_SAMPLES + 1.0), ybuf, z, p, gbuf)
            for k in range(ne):
                G[j, k] = gbuf[k]
        t_star = np.inf
        any_root = False
        for k in range(ne):
            roots[k] = np.inf
            d = dirs[k]
            if d == 0:
                continue
            dd = float(d)
            for j in range(N_SAMPLES + 1):
                sa = dd * G[j, k]
                sb = dd * G[j + 1, k]
                a = j / (N_SAMPLES + 1.0)
                b = (j + 1) / (N_SAMPLES + 1.0)
                if sa < 0.0 and sb >= 0.0:
                    th = _locate_root(k, a, sa, b, sb, F, y_old, t, h, z, p,
                                      ybuf, gbuf, dd)
                    roots[k] = t + th * h
                    break
                # starting on the surface (just after an event): the function
                # may dip to the pre-crossing side and come back before the
                # first sample
                if j == 0 and sb >= 0.0 and abs(sa) <= SURFACE_TOL:
                    th_m, s_m = _golden_max(k, a, b, F, y_old, t, h, z, p,
                                            ybuf, gbuf, -dd, 10.0 * SURFACE_TOL)
                    if -s_m < -SURFACE_TOL:
                        th = _locate_root(k, th_m, -s_m, b, sb, F, y_old, t,
                                          h, z, p, ybuf, gbuf, dd)
                        roots[k] = t + th * h
                        break
                # a sampled local maximum of s below the surface: the
                # interpolant may touch it between samples
                if j >= 1 and sa < 0.0 and sb < 0.0:
                    s_prev = dd * G[j - 1, k]
                    if sa >= s_prev and sa >= sb:
                        lo = (j - 1) / (N_SAMPLES + 1.0)
                        th_m, s_m = _golden_max(k, lo, b, F, y_old, t, h, z,
                                                p, ybuf, gbuf, dd, 0.0)
                        if s_m >= 0.0:
                            s_lo = dd * G[j - 1, k]
                            th = _locate_root(k, lo, s_lo, th_m, s_m, F, y_old,
                                              t, h, z, p, ybuf, gbuf, dd)
                            roots[k] = t + th * h
                            break
            if roots[k] < t_star:
                t_star = roots[k]
                any_root = True

        if not any_root:
            if recording and not every_step:
                next_out, n_out = _record_dense(F, y_old, t, h, t, t_new,
                                                dt_out, next_out, z,
                                                out_t, out_y, out_z, n_out)
            t = t_new
            for i in range(n):
                y[i] = y_new[i]
                f[i] = f_new[i]
            for k in range(ne):
                g_prev[k] = g_new[k]
            for i in range(n):
                if not np.isfinite(y[i]):
                    return NON_FINITE, 0, t, n_events, n_out, n_steps, n_rhs
            if every_step:
                n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
            h = h_next
            continue

        # --- fire the events at t_star ------------------------------------
        if recording and not every_step:
            next_out, n_out = _record_dense(F, y_old, t, h, t, t_star, dt_out,
                                            next_out, z, out_t, out_y, out_z,
                                            n_out)
        tol_sim = SIMULTANEOUS_TOL * max(1.0, abs(t_star))
        k_first = 0
        for k in range(ne):
            fired[k] = roots[k] <= t_star + tol_sim
            if roots[k] == t_star:
                k_first = k
        h_star = _step_to_root(k_first, t, y_old, f, t_star - t, h, z, p, K, F,
                               y_new, f_new, ytmp, ybuf, gbuf,
                               float(dirs[k_first]))
        n_rhs += 2 * N_STAGES
        for i in range(n):
            y[i] = y_new[i]
        t = t + h_star
        t_star = t
        if recording:
            n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
        stop_hit = False
        for k in range(ne):
            if not fired[k]:
                continue
            code = handle(k, t, y, z, p)
            if n_events < cap_ev:
                ev_t[n_events] = t
                ev_k[n_events] = k
                for i in range(n):
                    ev_y[n_events, i] = y[i]
                for i in range(z.shape[0]):
                    ev_z[n_events, i] = z[i]
            n_events += 1
            if code != 0:
                if recording:
                    n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
                return (MODEL_FAILURE, code, t, min(n_events, cap_ev), n_out,
                        n_steps, n_rhs)
            if k == stop_event:
                stops += 1
                if stops >= stop_count:
                    stop_hit = True
        code = group_done(t, y, z, p)
        if code > 0:
            if recording:
                n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
            return (MODEL_FAILURE, code, t, min(n_events, cap_ev), n_out,
                    n_steps, n_rhs)
        if code < 0:
            stop_hit = True
        if recording:
            n_out = _record_point(t, y, z, out_t, out_y, out_z, n_out)
        if stop_hit:
            return STOPPED, 0, t, min(n_events, cap_ev), n_out, n_steps, n_rhs
        if n_events >= cap_ev:
            return MAX_EVENTS, 0, t, cap_ev, n_out, n_steps, n_rhs
        directions(z, p, dirs)
        rhs(t, y, z, p, f)
        n_rhs += 1
        events(t, y, z, p, g_prev)
        for k in range(ne):
            # a fired event still armed in the same direction must not fire
            # again on the crossing it just made
            if fired[k] and dirs[k] != 0 and dirs[k] * g_prev[k] < 0.0:
                g_prev[k] = 0.0
        h = h_next


@njit(cache=True)
def poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, zr_out, info,
                 ev_t, ev_k, ev_y, ev_z):
    """The section-to-section map P(zr) (MODELS.md M4) of the section module.

    ``zr`` are the reduced section coordinates, ``cfg`` the section's
    configuration. On return ``zr_out`` holds P(zr) and ``info`` holds
    [engine status, model code, section code, stride time, n_events, n_steps,
    n_rhs, stride length]. Returns the engine status, or BAD_START when the
    section rejected the start, and sets ``info[2]`` to a section code > 0
    when the end did not match the section.
    """
    y = np.empty(N_STATE)
    z = np.empty(N_DISC)
    info[:] = 0.0
    code = section_start(zr, p, cfg, y, z)
    if code != 0:
        info[0] = BAD_START
        info[2] = code
        return BAD_START
    stop_event, stop_count = section_stop(cfg)
    out_t = np.empty(0)
    out_y = np.empty((0, N_STATE))
    out_z = np.empty((0, N_DISC))
    cap = min(max_events, ev_t.shape[0])
    status, mcode, t, n_ev, n_out, n_steps, n_rhs = integrate(
        0.0, y, z, p, t_max, rtol, atol, np.inf, stop_event, stop_count,
        ev_t[:cap], ev_k[:cap], ev_y[:cap], ev_z[:cap], 0.0, out_t, out_y,
        out_z)
    info[0] = status
    info[1] = mcode
    info[3] = t
    info[4] = n_ev
    info[5] = n_steps
    info[6] = n_rhs
    if status != STOPPED:
        return status
    scode, stride = section_end(y, z, p, cfg, zr_out)
    info[2] = scode
    info[7] = stride
    return status


@njit(cache=True)
def map_jacobian(zr, p, cfg, rtol, atol, t_max, max_events, step, jac,
                 center, info):
    """Central finite-difference Jacobian of P at zr with relative step ``step``.

    jac[:, j] = (P(zr + h_j e_j) - P(zr - h_j e_j)) / (2 h_j) with
    h_j = step * max(1, |zr_j|). ``center`` receives P(zr). Returns 0, or the
    engine/section status of the first failed evaluation.
    """
    m = zr.shape[0]
    ev_t = np.empty(max_events)
    ev_k = np.empty(max_events, np.int64)
    ev_y = np.empty((max_events, N_STATE))
    ev_z = np.empty((max_events, N_DISC))
    plus = np.empty(m)
    minus = np.empty(m)
    zp = zr.copy()
    st = poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, center, info,
                      ev_t, ev_k, ev_y, ev_z)
    if st != STOPPED or info[2] != 0:
        return 1
    for j in range(m):
        hj = step * max(1.0, abs(zr[j]))
        zp[j] = zr[j] + hj
        st = poincare_map(zp, p, cfg, rtol, atol, t_max, max_events, plus,
                          info, ev_t, ev_k, ev_y, ev_z)
        if st != STOPPED or info[2] != 0:
            return 2 + 2 * j
        zp[j] = zr[j] - hj
        st = poincare_map(zp, p, cfg, rtol, atol, t_max, max_events, minus,
                          info, ev_t, ev_k, ev_y, ev_z)
        if st != STOPPED or info[2] != 0:
            return 3 + 2 * j
        zp[j] = zr[j]
        for i in range(m):
            jac[i, j] = (plus[i] - minus[i]) / (2.0 * hj)
    # leave info describing the central evaluation
    poincare_map(zr, p, cfg, rtol, atol, t_max, max_events, center, info,
                 ev_t, ev_k, ev_y, ev_z)
    return 0
