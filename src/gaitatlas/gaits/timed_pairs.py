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

Past the tangency the pair's length grows like the square root of the
distance along the branch, and a pair of length zero (both events at one
root of the old guard) solves the equations at every energy: where Newton at
the rejected point's energy falls onto it, the branch is started from its
birth (:func:`pair_branch_start`, docs/models.md §2 Decision 16), the pair's
length held and the energy free. Whether a branch with the pair is born at
all is read off the pair's first flight at leading order
(:func:`flight_return`): the rule's verdict on the partner event where it
comes back.
"""

from __future__ import annotations

from dataclasses import dataclass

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


#: what :func:`_appear_at_energy` returns where its Newton step fell onto the pair of length zero
COLLAPSED = object()


def _appear_at_energy(branch, *, tol: float = 1e-10):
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
        if sol.converged and not sol.u[d + i + 1] - sol.u[d + i] > 2 * TIME_TOL:
            return COLLAPSED     # Newton fell onto the pair of length zero
        if verdict is None:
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


def pair_appears(branch, *, tol: float = 1e-10):
    """Where ``branch`` (a :class:`~gaitatlas.gaits.timed.TimedBranch`) ends
    with an event missed between scheduled ones and the model names its
    partner: the branch with the pair (docs/models.md M14 item 4). First the
    pair is inserted at the missed event's two roots at the rejected point
    and Newton run at that point's energy (:func:`_appear_at_energy`; where
    the result misses another such event, that pair is inserted too); where
    Newton falls onto the pair of length zero (which solves the equations at
    every energy) the branch is started from its birth instead
    (:func:`pair_branch_start`, §2 Decision 16): the tangency located on the
    old stride, its touching pairs (all of them, then each alone), the first
    pair's length held at :data:`START_LENGTHS` in turn, each pair's first
    event guessed at the fractions :data:`SPLITS` of the length before its
    double root. A :class:`~gaitatlas.gaits.timed.TimedCrossing` (``change``
    "appeared", ``events`` the inserted pairs' in order, ``at`` the located
    tangency), or None."""
    cr = _appear_at_energy(branch, tol=tol)
    if cr is COLLAPSED:
        return _appear_by_length(branch, tol=tol)
    return cr


def _appear_by_length(branch, *, tol: float = 1e-10):
    from .timed import TimedCrossing

    end = branch.ended_by
    if end is None or end.missed is None or branch.rejected is None or len(branch.points) < 1:
        return None
    st = branch.stride
    i, k, te = end.missed
    if st.model.timed_event_partner(k) is None:
        return None
    u_r, u_last = np.asarray(branch.rejected, float), np.asarray(branch.points[-1], float)
    try:
        probe = GuardProbe(st, i, k)
        ts, gs = probe.samples(u_r, 4 * ROOT_SAMPLES)
    except _FAIL:
        return None
    at = locate_between(st, u_last, u_r, i, k, float(ts[int(np.argmax(gs))]))
    if at is None:
        return None
    u_at, t_at = at
    pairs = touching_pairs(st, u_at)
    if not any(p[0] == i and p[1] == k and abs(p[2] - t_at) < 1e-6 for p in pairs):
        pairs = [(int(i), int(k), float(t_at))] + pairs
    first = [p for p in pairs if p[0] == i and p[1] == k and abs(p[2] - t_at) < 1e-6][:1]
    others = [p for p in pairs if p not in first]
    subsets = [first + others] + ([first] if others else []) + [[p] for p in others]
    names = st.pmap.spec.event_names
    for L in START_LENGTHS:
        for sub in subsets:
            splits = list(SPLITS) + ([tuple([f] + [1.0 - f] * (len(sub) - 1)) for f in SPLITS] if len(sub) > 1 else [])
            ps = pair_branch_start(st, u_at, sub, L, splits=splits, tol=tol)
            if ps is None:
                continue
            events = [e for (_, kk, _) in sorted(sub, key=lambda p: p[2])
                      for e in (names[kk], names[int(st.model.timed_event_partner(kk))])]
            return TimedCrossing(ps.stride, ps.u, ps.tangent, events, np.array(u_at, float), change="appeared",
                                 at_time=float(t_at))
    return None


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


# -- the branch with the pairs, from its birth ------------------------------------------
#: a partnered guard whose maximum over an interval is within this of zero at a
#: located tangency touches zero there too (a time-symmetric stride's mirror-image
#: pair, possibly of the other leg, is born at the same point)
TOUCH_TOL = 1e-7
#: where a pair's first event is guessed, as the fraction of the pair's length before
#: its double root (tried in order: the short flight of a massless leg is not centred
#: on the double root where its swing differs from the stance geometry)
SPLITS = (0.5, 0.9, 0.98, 0.1, 0.02)
#: the pair lengths (√(l0/g)) :func:`pair_branch_start` tries, in order
START_LENGTHS = (1e-3, 3e-3, 1e-2)


def _peak(probe: GuardProbe, u, a: float, b: float) -> tuple[float, float]:
    """The maximum of the guard between a and b (golden section): (t, g)."""
    r = 0.5 * (np.sqrt(5.0) - 1.0)
    c, d = b - r * (b - a), a + r * (b - a)
    gc, gd = probe(u, c), probe(u, d)
    for _ in range(80):
        if b - a < 1e-12:
            break
        if gc > gd:
            b, d, gd = d, c, gc
            c = b - r * (b - a)
            gc = probe(u, c)
        else:
            a, c, gc = c, d, gd
            d = a + r * (b - a)
            gd = probe(u, d)
    t = 0.5 * (a + b)
    return float(t), float(probe(u, t))


def touching_pairs(stride, u, *, tol: float = TOUCH_TOL) -> list[tuple[int, int, float]]:
    """Every double root at gait u of ``stride``: (i, k, t_g) where the guard
    of an event k that the model gives a partner reaches a maximum within
    ``tol`` of zero at t_g inside interval i (between scheduled events i − 1
    and i). At a located tangency (:func:`locate_tangency`) the first pair is
    one; a time-symmetric stride's mirror-image pair is another."""
    u = np.asarray(u, float)
    names = stride.pmap.spec.event_names
    out = []
    for k in range(len(names)):
        if stride.model.timed_event_partner(k) is None:
            continue
        for i in range(stride.m):
            try:
                probe = GuardProbe(stride, i, k)
                ts, gs = probe.samples(u, 4 * ROOT_SAMPLES)
            except _FAIL:
                continue
            for j in range(1, ts.size - 1):
                if gs[j] > gs[j - 1] and gs[j] > gs[j + 1] and gs[j] > -1e3 * tol:
                    try:
                        t, g = _peak(probe, u, ts[j - 1], ts[j + 1])
                    except _FAIL:
                        continue
                    if abs(g) <= tol:
                        out.append((int(i), int(k), t))
    return sorted(out, key=lambda x: x[2])


@dataclass
class PairStart:
    """A gait on the branch with the pairs near its birth: the stride with the
    pairs inserted, its unknowns ``u``, the unit direction along the branch
    away from the birth (the held pair growing), the held pair's ``length``
    and the rule's verdict."""

    stride: object
    u: np.ndarray
    tangent: np.ndarray
    length: float
    verdict: object
    residual: float


def _pair_schedule(stride, u_at, pairs, length: float, split):
    """The schedule with every pair of ``pairs`` inserted around its double
    root (the first event ``split``·``length`` before it), sorted by time,
    the guess of its unknowns and the positions of the first pair's events."""
    u_at = np.asarray(u_at, float)
    names = stride.pmap.spec.event_names
    d, s = stride.dim, stride.schedule
    rows = [(float(u_at[d + n]), 2 * n + 1, int(s.kinds[n]), -1) for n in range(stride.m)]
    splits = tuple(split) if np.ndim(split) else (float(split),) * len(pairs)
    for p, ((i, k, t), f) in enumerate(zip(pairs, splits)):
        j = stride.model.timed_event_partner(k)
        if j is None:
            return None
        rows.append((t - f * length, 2 * i, int(k), 2 * p))
        rows.append((t + (1 - f) * length, 2 * i, int(j), 2 * p + 1))
    rows.sort(key=lambda r: (r[1], r[0]))            # by interval, then time
    kinds = tuple(r[2] for r in rows)
    sched = EventSchedule(kinds, tuple(names[k] for k in kinds), np.array([r[0] for r in rows]))
    first = ([n for n, r in enumerate(rows) if r[3] == 0][0], [n for n, r in enumerate(rows) if r[3] == 1][0])
    return sched, np.concatenate([u_at[:d], sched.times]), first


def pair_branch_start(stride, u_at, pairs, length: float, *, splits=SPLITS, tol: float = 1e-10,
                      max_iter: int = 30) -> PairStart | None:
    """The gait of the branch with ``pairs`` (from :func:`touching_pairs` at
    the tangency ``u_at`` of ``stride``) whose first pair is ``length``
    long (√(l0/g)): docs/models.md M14 item 4, §2 Decision 16. At the
    tangency a pair is born with zero length, and its length grows like the
    square root of the distance along the branch, so the branch is
    parametrised by the length, not the energy: Newton (energy free) on the
    shooting equations of the stride with the pairs inserted plus t₂ − t₁ =
    ``length`` for the first pair, from the tangency's section state, the
    pairs' events around their double roots (``splits``: the fraction of the
    length before it; each tried in turn). Holding the length keeps Newton
    off the pairs of length zero (a lift-off and a touch-down at one root of
    the old gait's guard solve the equations at every energy). The first
    solution that the timed feasibility rule accepts, or None."""
    from .periodicity import damped_newton
    from .timed import TIME_TOL, TimedStride

    for split in splits:
        made = _pair_schedule(stride, u_at, pairs, float(length), split)
        if made is None:
            return None
        sched, guess, (j1, j2) = made
        new = TimedStride(stride.pmap, sched)
        d = new.dim

        def condition(u, j1=j1, j2=j2):
            C = np.zeros((1, u.size))
            C[0, d + j1], C[0, d + j2] = -1.0, 1.0
            return np.array([u[d + j2] - u[d + j1] - float(length)]), C

        try:
            nr = damped_newton(lambda u: (new.residual(u), new.jacobian(u)), guess, residual=new.residual,
                               condition=condition, tol=tol, max_iter=max_iter)
        except _FAIL:
            continue
        if not nr.converged:
            continue
        u = np.asarray(nr.u, float)
        t = u[d:]
        if np.any(np.diff(t) <= 2 * TIME_TOL):
            continue                                    # a pair of length zero, or events out of order
        verdict = new.check(u)
        if not verdict.ok:
            continue
        try:
            J = new.jacobian(u)
        except _FAIL:
            continue
        tan = np.linalg.svd(J)[2][-1]
        if tan[d + j2] - tan[d + j1] < 0:
            tan = -tan
        res = float(np.max(np.abs(new.residual(u))))
        return PairStart(new, u, tan / np.linalg.norm(tan), float(length), verdict, res)
    return None


@dataclass
class FlightReturn:
    """The first flight of a pair just past its birth (:func:`flight_return`):
    the guard's roots ``t_first`` < ``t_second`` and its peak ``t_peak`` on
    the old stride, the time ``t_return`` at which the partner's guard comes
    back to zero after event k fired at ``t_first`` (None: not within the
    interval), ``ratio`` = (t_return − t_peak) / (t_peak − t_first), and the
    model's verdict on the partner event there (None: the rule accepts it)."""

    t_first: float
    t_peak: float
    t_second: float
    t_return: float | None
    ratio: float | None
    verdict: str | None


def flight_return(stride, u, i: int, k: int, *, samples: int = 400, span: float = 0.5) -> FlightReturn | None:
    """Where the pair that event k's guard opens in interval ``i`` of gait
    ``u`` of ``stride`` (just past the tangency: the guard has two roots
    there) closes at leading order: k fired at the guard's first root on the
    old stride, the partner's guard followed after it (``samples`` times on a
    geometric grid up to ``span`` √(l0/g) later) to its first root. Near the
    birth the pair's state effect is of second order in its length while the
    flight's times are of first order, so the ratio of the return's distance
    from the guard's peak to the first root's is the pair's shape at its
    birth, and whether the model's rule accepts the partner event there
    decides whether a branch with the pair is born at all (§2 Decision 16).
    None where the guard has no two roots in the interval."""
    from .timed import RATE_STEP, TimedStride

    u = np.asarray(u, float)
    j = stride.model.timed_event_partner(k)
    if j is None:
        return None
    try:
        probe = GuardProbe(stride, i, k)
        ts, gs = probe.samples(u, 4 * ROOT_SAMPLES)
        peaks = [_peak(probe, u, ts[n - 1], ts[n + 1]) for n in range(1, ts.size - 1)
                 if gs[n] > gs[n - 1] and gs[n] > gs[n + 1]]
        if not peaks:
            return None
        tp, gp = max(peaks, key=lambda x: x[1])
        if gp <= 0.0:
            return None
        left, right = ts[(ts < tp) & (gs < 0.0)], ts[(ts > tp) & (gs < 0.0)]
        if left.size == 0 or right.size == 0:
            return None
        ta, tb = probe.root(u, float(left[-1]), tp), probe.root(u, tp, float(right[0]))
    except _FAIL:
        return None
    names = stride.pmap.spec.event_names
    d = stride.dim
    new = TimedStride(stride.pmap, _with_pair(stride.schedule, i, k, j, ta, tb, names))
    uu = np.concatenate([u[:d], u[d:d + i], [ta, tb], u[d + i:]])
    back = GuardProbe(new, i + 1, j)
    end = min(ta + span, float(uu[d + i + 2]) if i + 2 < new.m else ta + span)
    try:
        grid = ta + np.geomspace(1e-7, end - ta, samples)
        fs = np.array([back(uu, x) for x in grid])
    except _FAIL:
        return None
    below = np.nonzero(fs <= 0.0)[0]
    if below.size == 0 or below[0] == 0:
        return FlightReturn(ta, tp, tb, None, None, None)
    tf = back.root(uu, float(grid[below[0] - 1]), float(grid[below[0]]))
    uu[d + i + 1] = tf
    try:
        ps = new.problem.evaluate(uu)
        rate = (back(uu, tf) - back(uu, tf - RATE_STEP)) / RATE_STEP
    except _FAIL:
        return None
    dirs = np.zeros(len(names))
    new.mod.directions(ps.ev_z[i], new.pmap.p, dirs)
    fires = dirs[j] != 0 and np.sign(rate) == np.sign(dirs[j])
    why = new.model.timed_event_check(int(j), ps.ev_y[i + 1], ps.ev_z[i + 1], new.pmap.p, not fires)
    return FlightReturn(ta, tp, tb, tf, (tf - tp) / (tp - ta), why)


__all__ = ["COLLAPSED", "FlightReturn", "GuardProbe", "PairStart", "ROOT_SAMPLES", "SPLITS", "START_LENGTHS",
           "TANGENCY_STEP", "TOUCH_TOL", "VANISH_STEPS", "flight_return", "locate_between", "locate_tangency",
           "pair_appears", "pair_branch_start", "pair_vanishes", "touching_pairs"]
