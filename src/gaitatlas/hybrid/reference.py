"""Reference path: the same hybrid model through ``scipy.integrate.solve_ivp``.

An independent oracle for the tests and the baseline of the benchmarks. It uses
scipy's DOP853 and its event location, restarting the integration at every
event. To give the event state full accuracy (not the dense output's), each
located event time is reached by integrating again from the last restart with
the event time as the end of the interval. Events whose roots lie within
``simultaneous_tol`` of the first one fire together, as in the engine.
"""

from __future__ import annotations

import importlib

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from .model import ModelSpec
from .status import CHATTER, MAX_EVENTS, MAX_IMMEDIATE, MODEL_FAILURE, STOPPED, T_MAX

#: the time step of the central difference that gives the rate of a guard on
#: its surface (docs/models.md M19; the engine's ``RATE_STEP``, a test checks)
RATE_STEP = 1e-6


def surface_rule(d: int, rate: float) -> str:
    """docs/models.md M19: what an event switched on at its surface (or
    active on it at a run's start) does, from its firing direction d and its
    guard's rate there: "fire" (it moves in its firing direction: it fires
    at once, whatever the rate's size) or "fresh" (it has not crossed yet:
    its first crossing fires it, however shallow the dip before it). A
    third answer, "crossed" (the guard counts as crossed: it fires at its
    next crossing only), is what events slower than 1e-3 got before M19
    (tests plant that rule to see the comparison catch what it drops)."""
    return "fire" if d * rate > 0.0 else "fresh"


def reference_integrate(
    spec: ModelSpec,
    y0,
    z0,
    p,
    *,
    t_max: float = 10.0,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    stop_event: int = -1,
    stop_count: int = 1,
    max_events: int = 1000,
    simultaneous_tol: float = 1e-9,
):
    """Integrate like the compiled engine; returns (status, code, t, y, z, log).

    ``log`` is a list of (t, event index) in firing order.
    """
    mod = importlib.import_module(spec.module)
    ne = mod.N_EVENTS
    y = np.array(y0, float)
    z = np.array(z0, float)
    p = np.asarray(p, float)
    t = 0.0
    log: list[tuple[float, int]] = []
    stops = 0
    g = np.zeros(ne)
    dirs = np.zeros(ne, np.int64)
    surface_tol = max(1e-12, 2.0 * atol)

    def f(tt, yy):
        out = np.empty_like(yy)
        mod.rhs(tt, yy, z, p, out)
        return out

    # events switched on at their surface that do not move in their firing
    # direction (docs/models.md M19): not crossed yet at the next restart
    fresh: set[int] = set()

    def moving_in(cand):
        """The events of ``cand`` (on their surface) that move in their firing
        direction (M19: a central difference along the vector field > 0, as
        the engine); the others of ``cand`` join ``fresh``."""
        if not cand:
            return []
        dt = RATE_STEP
        yf = f(t, y)
        mod.events(t + dt, y + dt * yf, z, p, g)
        g_plus = g.copy()
        mod.events(t - dt, y - dt * yf, z, p, g)
        side = {k: surface_rule(int(dirs[k]), (g_plus[k] - g[k]) / (2.0 * dt)) for k in cand}
        moving = [k for k in cand if side[k] == "fire"]
        fresh.update(k for k in cand if side[k] == "fresh")
        fresh.difference_update(k for k in cand if side[k] != "fresh")
        return moving

    def fire(group):
        """Apply ``group`` at t and its follow-up groups: the run's end
        (status, code, t, y, z, log) or None to go on."""
        nonlocal stops
        pending = False
        for _rep in range(MAX_IMMEDIATE + 1):
            pending = False
            stop_hit = False
            for k in group:
                code = mod.handle(k, t, y, z, p)
                log.append((t, k))
                if code != 0:
                    return MODEL_FAILURE, int(code), t, y, z, log
                if k == stop_event:
                    stops += 1
                    if stops >= stop_count:
                        stop_hit = True
            code = mod.group_done(t, y, z, p)
            if code > 0:
                return MODEL_FAILURE, int(code), t, y, z, log
            if code < 0 or stop_hit:
                return STOPPED, 0, t, y, z, log
            if len(log) >= max_events:
                return MAX_EVENTS, 0, t, y, z, log
            # events the group switched on at their surface that move in
            # their firing direction at once fire now (as in the engine)
            was = {k for k in range(ne) if dirs[k] != 0} | set(group)
            mod.directions(z, p, dirs)
            mod.events(t, y, z, p, g)
            cand = [k for k in range(ne) if dirs[k] != 0 and k not in was and abs(g[k]) <= surface_tol]
            group = moving_in(cand)
            if not group:
                break
            pending = True
        if pending:
            # one more follow-up group due after MAX_IMMEDIATE of them: the
            # events chatter at this instant (as in the engine)
            return CHATTER, 0, t, y, z, log
        return None

    def changes(k):
        """Whether event k's handler changes the state (y or z) or reports a failure."""
        yy, zz = y.copy(), z.copy()
        return mod.handle(k, t, yy, zz, p) != 0 or not (np.array_equal(yy, y) and np.array_equal(zz, z))

    # a start on a guard's surface (docs/models.md M15, as in the engine): an
    # active event on its surface that moves in its firing direction fires at
    # t = 0 if its handler changes the state; the stop event and a marker
    # count as crossed, as does every other event on its surface (the restart
    # below treats a guard on its surface as crossed)
    mod.directions(z, p, dirs)
    mod.events(t, y, z, p, g)
    start = [k for k in moving_in([k for k in range(ne) if dirs[k] != 0 and k != stop_event
                                   and abs(g[k]) <= surface_tol]) if changes(k)]
    # (a marker moving in its firing direction counts as crossed: not fresh)
    if start:
        end = fire(start)
        if end is not None:
            return end

    while True:
        mod.directions(z, p, dirs)
        t_start = t
        mod.events(t, y, z, p, g)
        g_start = g.copy()
        active = [k for k in range(ne) if dirs[k] != 0]
        # +1: on its surface at the restart, counted as crossed; -1: on its
        # surface and fresh (M19: switched on there, not moving in its firing
        # direction, not crossed yet: its first crossing fires it however
        # shallow its dip); 0: off its surface
        start_side = [0 if abs(g_start[k]) > surface_tol else (-1 if k in fresh else 1) for k in active]
        fresh.clear()
        funcs = []
        for k, side in zip(active, start_side):
            d = int(dirs[k])

            def ev(tt, yy, k=k, d=d, side=side):
                # an event on its surface at the restart counts as having
                # crossed already (the engine clamps it the same way), a
                # fresh one as just before its surface
                if side and tt == t_start:
                    return float(side * d)
                mod.events(tt, yy, z, p, g)
                return g[k]

            ev.terminal = True
            ev.direction = d
            funcs.append(ev)
        sol = solve_ivp(f, (t, t_max), y, method="DOP853", rtol=rtol, atol=atol, events=funcs,
                        dense_output=True)
        if sol.status < 0:
            raise RuntimeError(sol.message)
        roots = {}
        for j, k in enumerate(active):
            if len(sol.t_events[j]):
                roots[k] = float(sol.t_events[j][0])
        # scipy looks for sign changes at step ends only: a guard that crosses
        # and comes back within one step (a swing foot that rises briefly
        # above the ground in a long ballistic step) is missed (scipy #9228)
        hidden = _hidden_crossings(sol, active, dirs, funcs, t_start,
                                   min(roots.values()) if roots else float(sol.t[-1]),
                                   guards=lambda T, Y: _guard_table(mod.events, T, Y, z, p, ne),
                                   on_surface=start_side,
                                   seen=set(roots))
        if hidden:
            roots = hidden
        elif sol.status == 0:
            return T_MAX, 0, sol.t[-1], sol.y[:, -1].copy(), z, log
        t_star = min(roots.values())
        group = sorted(k for k, r in roots.items() if r <= t_star + simultaneous_tol)
        # events that the terminal stop cut off: at their surface at t_star,
        # coming from the pre-crossing side, and (at the rate they move) due
        # within simultaneous_tol of it; one 8e-9 later is not cut off, it
        # fires on its own
        mod.events(t_star, sol.sol(t_star), z, p, g)
        g_here = g.copy()
        t_prev = max(t_start, t_star - 1e-7)
        mod.events(t_star, sol.sol(t_prev), z, p, g)
        for k in active:
            if k not in group and abs(g_here[k]) <= 1e-9 and dirs[k] * g[k] < 0:
                rate = (g_here[k] - g[k]) / (t_star - t_prev) if t_star > t_prev else 0.0
                due = abs(g_here[k] / rate) if rate != 0.0 else 0.0
                if due <= simultaneous_tol:
                    group.append(k)
        group.sort()
        # reach the event time exactly (full step accuracy)
        if t_star > t_start:
            sol2 = solve_ivp(f, (t_start, t_star), y, method="DOP853", rtol=rtol, atol=atol)
            y = sol2.y[:, -1].copy()
        t = t_star
        end = fire(group)
        if end is not None:
            return end


@njit(cache=False)
def _guard_table(events, T, Y, z, p, ne):
    """Every guard at each sample (T[i], Y[:, i]): an (n, ne) table, the
    model's compiled ``events`` called once per sample."""
    n = T.shape[0]
    out = np.empty((n, ne))
    g = np.empty(ne)
    y = np.empty(Y.shape[0])
    for i in range(n):
        for c in range(Y.shape[0]):
            y[c] = Y[c, i]
        events(T[i], y, z, p, g)
        for k in range(ne):
            out[i, k] = g[k]
    return out


def _hidden_crossings(sol, active, dirs, funcs, t_start, t_until, guards, on_surface, seen=(),
                      samples: int = 24):
    """{event: root} of the guards that cross in their firing direction inside
    an integration step of ``sol`` before ``t_until`` (and come back before
    the step's end, so scipy saw no sign change), the earliest one and those
    within 1e-9 of it; {} if there is none. Each step's dense output is
    sampled ``samples`` times and a sign change is located by Brent's method
    on it (the caller integrates again to the root for the state); the
    first step holding such a sign change gives the roots.

    ``guards(T, Y)`` gives every guard at the samples (T[i], Y[:, i]) at
    once as an (n, number of events) table (the model's compiled ``events``
    in one compiled pass, :func:`_guard_table`: the same function on the
    same states as ``funcs``, so the same values), and ``on_surface`` per
    event of ``active`` +1 where it counts as crossed at ``t_start`` (where
    ``funcs`` give its firing direction), -1 where it is fresh there (not
    crossed yet, docs/models.md M19: ``funcs`` give the pre-crossing side),
    0 elsewhere (booleans: True = +1). The samples of all the steps are evaluated in
    one call of the dense output; ``funcs`` locate the roots.
    (Before, ``funcs`` were called once per sample and active event: half
    an oracle run's time, the results bitwise the same.)

    The last sample interval, ending at ``t_until``, is searched for the
    events not in ``seen`` (those scipy found no root of: the ones it found
    cross there, at ``t_until``). Before it was left out for every event,
    and a crossing in it was missed when scipy saw no sign change over the
    step: a leg whose touch-down left its lift-off guard on its surface
    (counted as crossed at the restart, so positive at the step's start)
    compressed by 6e-5 and lifted off 2.6e-4 before the step's end, cut
    there by another event (a four-legged model's fuzzed stride, session 13:
    ``tests/test_fuzz.py::test_a_shallow_touch_down_that_lifts_off_just_before_another_event``)."""
    from scipy.optimize import brentq

    ts = np.asarray(sol.t, dtype=np.float64)
    a_all = ts[:-1]
    b_all = np.minimum(ts[1:], t_until)
    stop = np.flatnonzero(~(b_all > a_all))
    n_steps = int(stop[0]) if stop.size else a_all.size
    if n_steps == 0:
        return {}
    d_act = np.array([int(dirs[k]) for k in active], dtype=np.float64)
    grids = np.linspace(a_all[:n_steps], b_all[:n_steps], samples + 1, axis=1)   # (steps, samples + 1)
    flat = grids.ravel()
    ys = sol.sol(flat)
    # vals[i, q, j]: active event j's guard at sample q of step i, times its direction
    table = guards(flat, np.ascontiguousarray(ys))
    vals = table[:, np.asarray(active, dtype=np.int64)] * d_act
    at_start = flat == t_start
    if at_start.any():
        side = np.asarray(on_surface, dtype=np.float64)
        vals[np.ix_(at_start, side != 0)] = side[side != 0]
    vals = vals.reshape(n_steps, samples + 1, len(active))
    before = (grids[:, 1:] < t_until)[:, :, None]
    unseen = np.array([k not in seen for k in active], dtype=bool)
    cross = (vals[:, :-1, :] < 0.0) & (vals[:, 1:, :] >= 0.0) & (before | unseen[None, None, :])
    steps = np.flatnonzero(cross.any(axis=(1, 2)))
    if not steps.size:
        return {}
    i = int(steps[0])
    grid = grids[i]
    found: dict[int, float] = {}
    for j, k in enumerate(active):
        qs = np.flatnonzero(cross[i, :, j])
        if not qs.size:
            continue
        q = int(qs[0])
        d = int(dirs[k])
        fn = funcs[j]
        root = brentq(lambda tt: d * fn(tt, sol.sol(tt)), grid[q], grid[q + 1], xtol=1e-14,
                      rtol=4 * np.finfo(float).eps)
        if root < t_until and (k not in found or root < found[k]):
            found[k] = float(root)
    if not found:
        return {}
    first = min(found.values())
    return {k: r for k, r in found.items() if r <= first + 1e-9}


def reference_poincare_map(pmap, zr, **kw):
    """P(zr) of a :class:`gaitatlas.gaits.PoincareMap` by the scipy path.

    Returns (P(zr) or None, stride time, status, section code, log).
    """
    y, d = pmap.full_state(zr)
    stop_event, stop_count = pmap.kernel.section_stop(pmap.cfg)
    status, code, t, y, d, log = reference_integrate(
        pmap.spec, y, d, pmap.p, t_max=pmap.t_max, rtol=pmap.rtol, atol=pmap.atol,
        stop_event=stop_event, stop_count=stop_count, max_events=pmap.max_events, **kw)
    if status != STOPPED:
        return None, t, status, 0, log
    out = np.zeros(pmap.dim)
    scode, _ = pmap.kernel.section_end(y, d, pmap.p, pmap.cfg, out)
    return (out if scode == 0 else None), t, status, int(scode), log
