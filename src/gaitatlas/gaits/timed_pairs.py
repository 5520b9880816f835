"""Footfall changes where a pair of events appears or vanishes (docs/models.md M14, item 4).

A timed branch (:mod:`.timed`) may end because the feasibility rule finds an
event *missed* between two scheduled ones: the function of event k reaches
zero in mid-interval (the biped: a stance leg reaching its rest length in
mid-stance, which would lift off and land again — a flight appears). Along
the branch the function's maximum over the interval grows through zero: at
the footfall change it touches zero tangentially (a codimension-one
condition), and past it the gait has k and its partner (the model's
:meth:`~gaitatlas.models.base.Model.timed_event_partner`, the event that undoes
it: the leg's touch-down) inserted into the schedule at the two roots, which
come out of one double root. The reverse is the same change read the other
way: a pair (k, then its partner) whose times meet and cross (the flight
vanishes); the branch goes on without them.

Both are located on the schedule *without* the pair by Newton on

    r(u) = 0,   g_k(t_g; u) = 0,   ∂g_k/∂t (t_g; u) = 0,

u the schedule's unknowns (one of the r redundant by energy) and t_g the
time of the double root in its interval: an isolated point, the place where
the two events of the pair coincide. g_k(t) is the guard of event k at time
t in the stride's fixed contact configuration (one shooting pass of the
events before the interval and then k at t, :func:`guard_at`), its time
derivative a central difference of replayed passes (step
:data:`TANGENCY_STEP`). Nothing here knows a model.
"""

from __future__ import annotations

import numpy as np

from gaitatlas.continuation import EvaluationFailure
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.status import MODEL_FAILURE, STOPPED

from .poincare import MapFailure
from .shooting import EventSchedule, ShootingFailure, ShootingProblem, solve_shooting

#: the time step (√(l0/g)) of the central difference of a guard in time
TANGENCY_STEP = 1e-5
#: samples of a guard over its interval when its roots are looked for
ROOT_SAMPLES = 64
#: a pair of events closer than this (√(l0/g)) at the last point of a branch
#: that ends closing it up has met (where the branch cannot pass the meeting point)
PAIR_MEET_GAP = 1e-4
#: energy offsets (M g l0) tried past a located pair's meeting point, on the side without it
VANISH_STEPS = (1e-4, 1e-3, 1e-2)

_FAIL = (ShootingFailure, MapFailure, ParameterError, EvaluationFailure, np.linalg.LinAlgError)


class GuardProbe:
    """The guard of event ``k`` at a time t in interval ``i`` of ``stride``
    (between its scheduled events i − 1 and i; the start for i = 0): one
    shooting pass of the events before the interval, then k at t (its guard is
    taken before its handler)."""

    def __init__(self, stride, i: int, k: int):
        s = stride.schedule
        self.stride, self.i, self.k = stride, int(i), int(k)
        kinds = tuple(int(x) for x in s.kinds[:i]) + (int(k),)
        names = tuple(s.names[:i]) + (stride.pmap.spec.event_names[int(k)],)
        times = np.append(np.asarray(s.times[:i], float), float(s.times[i]))
        self.problem = ShootingProblem(stride.pmap, EventSchedule(kinds, names, times))

    def interval(self, u) -> tuple[float, float]:
        d, t = self.stride.dim, np.asarray(u, float)[self.stride.dim:]
        return (float(t[self.i - 1]) if self.i > 0 else 0.0), float(t[self.i])

    def __call__(self, u, t: float, replay: bool = False) -> float:
        u = np.asarray(u, float)
        d = self.stride.dim
        v = np.concatenate([u[:d], u[d:d + self.i], [float(t)]])
        ps = self.problem.evaluate(v, replay=replay)
        g = float(ps.guards[-1])
        if ps.status not in (STOPPED, MODEL_FAILURE) or not np.isfinite(g):
            raise EvaluationFailure(f"the guard of event {self.k} cannot be evaluated: {ps.reason}")
        return g

    def terms(self, u, t: float, replay: bool = False) -> tuple[float, float]:
        """(g_k(t), ∂g_k/∂t (t)); the central pass records the step sequence
        unless ``replay``, the ±TANGENCY_STEP passes replay it."""
        g = self(u, t, replay)
        h = TANGENCY_STEP
        return g, (self(u, t + h, True) - self(u, t - h, True)) / (2 * h)

    def samples(self, u, n: int = ROOT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
        a, b = self.interval(u)
        ts = np.linspace(a, b, n + 2)[1:-1]
        return ts, np.array([self(u, t) for t in ts])

    def root(self, u, a: float, b: float, tol: float = 1e-13) -> float:
        """A root of g_k between a and b (a sign change), by bisection."""
        ga = self(u, a)
        for _ in range(80):
            m = 0.5 * (a + b)
            gm = self(u, m)
            if gm == 0.0 or b - a < tol:
                return float(m)
            if np.sign(gm) == np.sign(ga):
                a, ga = m, gm
            else:
                b = m
        return float(0.5 * (a + b))


def locate_tangency(stride, u0, i: int, k: int, t0: float, *, tol: float = 1e-11,
                    max_iter: int = 25) -> tuple[np.ndarray, float] | None:
    """The gait u of ``stride``'s equations near ``u0`` at which event k's
    guard touches zero at a time t_g in interval ``i`` (module docstring),
    from t_g = ``t0``: (u, t_g), or None if Newton does not converge.
    Converged when the equations are below ``tol``, the guard too and its
    time derivative below 1e-8 (a central difference)."""
    probe = GuardProbe(stride, i, k)
    v = np.append(np.asarray(u0, float), float(t0))
    n = v.size

    def rows(v):
        g, gd = probe.terms(v[:-1], v[-1])              # records the step sequence
        J = np.zeros((2, n))
        for j in range(n):
            h = 1e-6 * max(1.0, abs(v[j]))
            vp, vm = v.copy(), v.copy()
            vp[j] += h
            vm[j] -= h
            p, m = probe.terms(vp[:-1], vp[-1], True), probe.terms(vm[:-1], vm[-1], True)
            J[:, j] = (np.array(p) - np.array(m)) / (2 * h)
        return np.array([g, gd]), J

    def size(r, c):
        return max(float(np.max(np.abs(r))), abs(c[0]), 1e-3 * abs(c[1]))

    try:
        for _ in range(max_iter):
            r, A = stride.problem.residual_and_jacobian(v[:-1])
            c, C = rows(v)
            if np.max(np.abs(r)) <= tol and abs(c[0]) <= tol and abs(c[1]) <= 1e-8:
                a, b = probe.interval(v[:-1])
                return (v[:-1].copy(), float(v[-1])) if a < v[-1] < b else None
            F = np.concatenate([r, c])
            J = np.vstack([np.hstack([A, np.zeros((r.size, 1))]), C])
            dv = np.linalg.lstsq(J, -F, rcond=None)[0]
            f0, lam = size(r, c), 1.0
            for _ in range(8):
                w = v + lam * dv
                try:
                    f1 = size(stride.problem.residual(w[:-1]), probe.terms(w[:-1], w[-1]))
                except _FAIL:
                    f1 = np.inf
                if f1 < 1.5 * max(f0, 1e-13):
                    break
                lam *= 0.5
            v = v + lam * dv
    except _FAIL:
        return None
    return None


def locate_between(stride, u_a, u_b, i: int, k: int, t_peak: float):
    """The tangency (:func:`locate_tangency`) between gait ``u_a`` of
    ``stride`` (guard of k below zero over interval i) and ``u_b`` (above it
    near ``t_peak``), from the interpolation in the guard's value at
    ``t_peak``; None if not found."""
    try:
        probe = GuardProbe(stride, i, k)
        ga, gb = probe(u_a, t_peak), probe(u_b, t_peak)
    except _FAIL:
        return None
    w = ga / (ga - gb) if ga != gb else 0.5
    w = min(max(w, 0.0), 1.0)
    u0 = np.asarray(u_a, float) + w * (np.asarray(u_b, float) - np.asarray(u_a, float))
    return locate_tangency(stride, u0, i, k, t_peak)


def _next_root(probe: GuardProbe, u, t1: float, b: float) -> float | None:
    """The first time after ``t1`` (a root where the guard turns positive) at
    which the guard comes back to zero before ``b``: the samples lie on a
    geometric grid from t1 (the two roots of a pair that just appeared are
    close), the root is bisected; None if the guard stays positive."""
    prev = t1
    for x in np.geomspace(1e-7, 1.0, ROOT_SAMPLES):
        t = t1 + x * (b - t1)
        if t >= b:
            break
        if probe(u, t) <= 0.0:
            return probe.root(u, prev, t) if prev > t1 else None
        prev = t
    return None


def _with_pair(schedule: EventSchedule, i: int, k: int, j: int, t1: float, t2: float, names) -> EventSchedule:
    kinds = tuple(schedule.kinds[:i]) + (int(k), int(j)) + tuple(schedule.kinds[i:])
    nm = tuple(schedule.names[:i]) + (names[int(k)], names[int(j)]) + tuple(schedule.names[i:])
    t = np.asarray(schedule.times, float)
    return EventSchedule(kinds, nm, np.concatenate([t[:i], [t1, t2], t[i:]]))


def _without_pair(schedule: EventSchedule, i: int) -> EventSchedule:
    keep = [n for n in range(len(schedule)) if n not in (i, i + 1)]
    return EventSchedule(tuple(schedule.kinds[n] for n in keep), tuple(schedule.names[n] for n in keep),
                         np.asarray(schedule.times, float)[keep])


def _pair_roots(stride, u, i: int, k: int, te: float) -> tuple[float, float] | None:
    """The two roots (t1 < t2) of event k's guard in interval i of gait u of
    ``stride`` from its first one, ``te`` (where the engine fired k); None if
    the guard does not come back to zero in the interval."""
    from .timed import TIME_TOL

    probe = GuardProbe(stride, i, k)
    _, b = probe.interval(u)
    t1 = float(te)
    if probe(u, t1) < 0.0 and probe(u, t1 + 1e-6) > 0.0:
        t1 = probe.root(u, t1, t1 + 1e-6)      # the engine's root, a little early
    t2 = _next_root(probe, u, t1, b)
    if t2 is None or not t2 - t1 > 2 * TIME_TOL:
        return None
    return t1, t2


#: pairs inserted at one footfall change at most (a time-symmetric gait grows two at once)
MAX_PAIRS = 4


def pair_appears(branch, *, tol: float = 1e-10):
    """Where ``branch`` (a :class:`~gaitatlas.gaits.timed.TimedBranch`) ends
    with an event missed between scheduled ones and the model names its
    partner: the branch with the pair inserted at the missed event's two
    roots at the rejected point, Newton at that point's energy; where the
    result misses another such event (a time-symmetric stride's mirror
    image grows its own pair at the same place), that pair is inserted too,
    up to :data:`MAX_PAIRS`. The result must satisfy the feasibility rule;
    the tangency of the first pair is located on the old stride
    (:func:`locate_between`). A :class:`~gaitatlas.gaits.timed.TimedCrossing`
    (``change`` "appeared", ``events`` the inserted pairs' in order), or None."""
    from .timed import TIME_TOL, TimedCrossing, TimedStride, _away

    end = branch.ended_by
    if end is None or end.missed is None or branch.rejected is None or len(branch.points) < 1:
        return None
    st = branch.stride
    u_r, u_last = np.asarray(branch.rejected, float), np.asarray(branch.points[-1], float)
    names = st.pmap.spec.event_names
    d = st.dim
    try:
        energy = st.energy(u_r)
    except _FAIL:
        return None
    cur, u, missed = st, u_r, end.missed
    events, first = [], None
    for _ in range(MAX_PAIRS):
        i, k, te = missed
        j = st.model.timed_event_partner(k)
        if j is None:
            return None
        try:
            roots = _pair_roots(cur, u, i, k, te)
        except _FAIL:
            return None
        if roots is None:
            return None        # the guard stays above zero to the interval's end (not a pair in it)
        t1, t2 = roots
        first = first or (i, k, 0.5 * (t1 + t2))
        new = TimedStride(st.pmap, _with_pair(cur.schedule, i, k, j, t1, t2, names))
        guess = np.concatenate([u[:d], u[d:d + i], [t1, t2], u[d + i:]])
        try:
            sol = solve_shooting(new.problem, guess, energy=energy, tol=tol, max_iter=20)
            verdict = new.check(sol.u) if sol.converged else None
        except _FAIL:
            return None
        if verdict is None or not sol.u[d + i + 1] - sol.u[d + i] > 2 * TIME_TOL:
            return None
        events += [names[k], names[j]]
        cur, u = new, np.array(sol.u, float)
        if verdict.ok:
            break
        if verdict.missed is None:
            return None
        missed = verdict.missed
    else:
        return None
    tangent = _away(cur, u, energy - st.energy(u_last))
    if tangent is None:
        return None
    at = locate_between(st, u_last, u_r, *first)
    return TimedCrossing(cur, u, tangent, events, None if at is None else at[0], change="appeared",
                         at_time=None if at is None else at[1])


def pair_vanishes(branch, *, tol: float = 1e-10):
    """Where ``branch`` ends with two consecutive events trading places that
    are partners (event k, then the model's partner of k: a flight whose
    lift-off and touch-down meet): the branch without them, from the located
    meeting point (a tangency of k's guard on the schedule without the
    pair, :func:`locate_tangency`, from the last point) at an energy a little
    past it (:data:`VANISH_STEPS`) in the direction the branch was going,
    checked by the feasibility rule; a
    :class:`~gaitatlas.gaits.timed.TimedCrossing` (``change`` "vanished",
    ``at`` the meeting point in the *new* stride's unknowns: there the old
    stride's pair has its double root at ``at_time``, where the model's
    handler may refuse the touch-down, so the old equations cannot be
    evaluated), or None."""
    from .timed import TimedCrossing, TimedStride, _away

    end = branch.ended_by
    if len(branch.points) < 2:
        return None
    st = branch.stride
    kinds = st.schedule.kinds
    d = st.dim
    u_last, u_prev = np.asarray(branch.points[-1], float), np.asarray(branch.points[-2], float)
    pairs = [i for i in range(st.m - 1) if st.model.timed_event_partner(kinds[i]) is not None
             and int(st.model.timed_event_partner(kinds[i])) == int(kinds[i + 1])]
    if not pairs:
        return None
    gap = u_last[d + 1:] - u_last[d:-1]
    if end is not None and end.swapped:
        met = [i for i in pairs if (i, i + 1) in end.swapped]
        if not met or len(met) != len(end.swapped):
            return None
    else:
        # a branch that ends otherwise (the model's handler may refuse the
        # touch-down of a pair that has met, so the continuation cannot pass
        # the meeting point) with a pair closing up at its last point
        prev_gap = u_prev[d + 1:] - u_prev[d:-1]
        met = [i for i in pairs if gap[i] < PAIR_MEET_GAP and gap[i] < prev_gap[i]]
        if not met:
            return None
    # the pairs that meet there: those that traded places, and those as close
    # at the last point (a time-symmetric stride's mirror pair meets at once)
    close = 3.0 * max(gap[i] for i in met) + 1e-9
    gone = [i for i in pairs if gap[i] <= close]
    i = met[0]
    k = int(kinds[i])
    names = st.pmap.spec.event_names
    sched = st.schedule
    for n in sorted(gone, reverse=True):
        sched = _without_pair(sched, n)
    new = TimedStride(st.pmap, sched)
    keep = [n for n in range(st.m) if not any(n in (g, g + 1) for g in gone)]
    g0 = np.concatenate([u_last[:d], u_last[d:][keep]])
    t0 = 0.5 * (u_last[d + i] + u_last[d + i + 1])
    i_new = i - 2 * sum(1 for g in gone if g < i)
    at = locate_tangency(new, g0, i_new, k, t0)
    if at is None:
        return None
    u_at, t_at = at
    try:
        e_at = new.energy(u_at)
        de = st.energy(u_last) - st.energy(u_prev)
        t_dir = _away(new, u_at, de if de != 0 else 1.0)
    except _FAIL:
        return None
    if t_dir is None:
        return None
    sign = 1.0 if de >= 0 else -1.0
    for step in VANISH_STEPS:
        try:
            ds = step / max(abs((new.energy(u_at + 1e-6 * t_dir) - new.energy(u_at - 1e-6 * t_dir)) / 2e-6), 1e-6)
            sol = solve_shooting(new.problem, u_at + ds * t_dir, energy=e_at + sign * step, tol=tol, max_iter=20)
        except _FAIL:
            continue
        if not sol.converged or not new.check(sol.u).ok:
            continue
        tangent = _away(new, sol.u, sign)
        if tangent is None:
            continue
        events = [e for g in gone for e in (names[int(kinds[g])], names[int(kinds[g + 1])])]
        return TimedCrossing(new, np.array(sol.u, float), tangent, events, np.array(u_at, float),
                             change="vanished", at_time=t_at)
    return None


__all__ = ["GuardProbe", "ROOT_SAMPLES", "TANGENCY_STEP", "VANISH_STEPS", "locate_between", "locate_tangency",
           "pair_appears", "pair_vanishes"]
