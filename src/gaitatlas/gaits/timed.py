"""Branches of gaits with the event times as unknowns (docs/models.md M14, every model).

The event-driven map (:class:`~gaitatlas.gaits.poincare.PoincareMap`) lets an
event fire only where its function crosses zero in its firing direction
(M2). The literature poses gaits instead as boundary-value problems with the
event times as unknowns (M8): there an event happens where the gait says,
also where its function reaches zero from the other side — a swing foot that
passed below the ground level (a leg without a knee) and lands as it comes
back *up* to it. Some branches exist only in that view, and others run on in
it where the event-driven map breaks (a landing graze: the landing foot's
height rate passes through 0).

:class:`TimedStride` is such a branch's equations: the shooting equations of
:class:`~gaitatlas.gaits.shooting.ShootingProblem` (section state and the time
of every scheduled event) with the *timed feasibility rule* of M14
(:meth:`TimedStride.check`), which replaces the comparison with the
event-driven map:

1. the events keep their scheduled order at non-negative times (otherwise
   two events traded places: a footfall change, :func:`cross_timed`);
2. every event satisfies the model's rule for it
   (:meth:`~gaitatlas.models.base.Model.timed_event_check`), told whether it
   was reached *against* its firing direction (the event-driven map would
   not fire it there): the model decides whether that event is physical
   (the biped: a landing from below is physical when it loads the landing
   leg, §2 Decision 12);
3. between consecutive events the engine, started from the shooting state in
   the model's *timed* discrete state
   (:meth:`~gaitatlas.models.base.Model.timed_discrete_state`: the events a
   scheduled stride may pass switched off, e.g. a swing foot crossing the
   ground), fires nothing: otherwise an event was missed (a leg that would
   pull, full compression, a fall), named in the reason.

:func:`follow_timed` continues a branch of these equations (pseudo-arclength
continuation on the redundant system, one equation redundant by energy, M5)
with its period doublings (a multiplier of the implicit-function monodromy
through −1) and the physical reason where it ends; :func:`cross_timed` goes
on where an event crosses another one or the section's own event (M10), in
the same pattern (re-sorted) or in a compatible one. Nothing here knows a
model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from gaitatlas.continuation import (ContinuationError, ContinuationOptions, EvaluationFailure, Palc,
                                    RedundantSystem, Seed, StopReason, TestFunction, continuation)
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.hybrid.status import MODEL_FAILURE, T_MAX

from .poincare import MapFailure, PoincareMap
from .shooting import EventSchedule, ShootingFailure, ShootingProblem, solve_shooting

#: two scheduled events closer than this (√(l0/g)) are one instant: no trade, no missed event between
TIME_TOL = 1e-7
#: the time step (√(l0/g)) of the guard-rate difference that tells an event's approach direction
RATE_STEP = 1e-6
#: a branch that the feasibility rule ends is restarted from its last point
#: with a step bound five times smaller, down to this (units of u)
RESTART_MIN = 1e-4
#: an event the engine fires this close (√(l0/g)) before the next scheduled
#: event of its kind is that event (next to a double root of its function,
#: where a pair of events meets, the flow's rounding moves the root), not a missed one
DOUBLE_ROOT_TOL = 1e-5
#: the largest change (section units) from the gait re-read at a footfall
#: change to the one Newton finds there: farther, it found another gait
CROSS_JUMP = 0.05
#: the prefix of the event-time keys of a timed gait's stored state
TIME_KEY = "t_"
#: a multiplier this close to −1 is held there (by a symmetry of the gait: forward
#: hopping's legs in step keep one at −1 to 1e-11 along the whole timed branch), not
#: crossing it: the period-doubling test of a timed branch leaves it out
#: (docs/models.md M20; a multiplier that crosses −1 is this close to it over an arc
#: length of order PD_HELD_TOL², none of the continuation's points)
PD_HELD_TOL = 1e-8


def _not_held(mu: np.ndarray) -> np.ndarray:
    """The multipliers of ``mu`` not held at −1 (:data:`PD_HELD_TOL`)."""
    mu = np.asarray(mu)
    return mu[np.abs(mu + 1.0) > PD_HELD_TOL]


def timed_pd_test(monodromy) -> TestFunction:
    """The period-doubling test of a timed branch: ∏ (1 + μ) over the
    multipliers μ of ``monodromy(u)`` not held at −1 (:func:`_not_held`) —
    det(M + I) where none is. With a multiplier held at −1 det(M + I) is
    rounding noise whose sign changes at nearly every step, and each change
    was located (a root search of Newton corrections and monodromies) and
    stored as a period doubling: 299 on each timed forward-hopping branch of
    the full range, two thirds of its cost (M20). NaN where the monodromy
    cannot be evaluated."""

    def fn(u):
        try:
            M = monodromy(u)
        except EvaluationFailure:
            return float("nan")
        return float(np.real(np.prod(1.0 + _not_held(np.linalg.eigvals(M)))))

    return TestFunction(fn, "period_doubling")


def _model_of(pmap: PoincareMap):
    from gaitatlas.models import get_model
    return get_model(pmap.spec.name)


def time_keys(schedule: EventSchedule) -> tuple[str, ...]:
    """``t_<event>`` per scheduled event (``t_<event>#2`` for a second occurrence)."""
    seen: dict[str, int] = {}
    out = []
    for n in schedule.names:
        seen[n] = seen.get(n, 0) + 1
        out.append(f"{TIME_KEY}{n}" + (f"#{seen[n]}" if seen[n] > 1 else ""))
    return tuple(out)


@dataclass
class TimedCheck:
    """The timed feasibility rule's verdict at one solution: ``ok``, the
    ``reason`` otherwise, the event pairs that traded places (``swapped``,
    schedule indices (i, j): j now before i), and per event whether it was
    reached against its firing direction (``against``)."""

    ok: bool
    reason: str
    swapped: list[tuple[int, int]] = field(default_factory=list)
    against: list[bool] = field(default_factory=list)
    #: an event missed between scheduled ones: (index of the scheduled event
    #: it came before, its kind, its time), or None
    missed: tuple[int, int, float] | None = None
    #: the events (schedule indices) that crossed the section's own event
    #: backwards (at negative times): a footfall change into the previous stride
    before_start: list[int] = field(default_factory=list)


_MAPS: dict = {}


def _stride_map(key) -> PoincareMap:
    """The map of a pickled :class:`TimedStride` (``key``: model, pattern,
    parameters as sorted items, rtol, atol), one per process."""
    if key not in _MAPS:
        model, pattern, params, rtol, atol = key
        _MAPS[key] = PoincareMap(model, pattern, dict(params), rtol=rtol, atol=atol)
    return _MAPS[key]


def _rebuilt_stride(key, schedule, rtol, atol) -> "TimedStride":
    kinds, names, times = schedule
    return TimedStride(_stride_map(key), EventSchedule(tuple(kinds), tuple(names), np.asarray(times, float)),
                       rtol=rtol, atol=atol)


class TimedStride:
    """The shooting equations of one pattern and event schedule with the
    timed feasibility rule (module docstring). ``pmap``: the pattern's map
    (model, section, parameters); ``schedule``: its events in order, the
    section's terminal event last; ``rtol``/``atol`` of the fixed-mode flows.
    The unknowns are u = (z, t): z the pattern's section coordinates, t the
    event times (√(l0/g)), the last one the (half-)stride time."""

    def __init__(self, pmap: PoincareMap, schedule: EventSchedule, *, rtol: float = 1e-12,
                 atol: float = 1e-12):
        self.pmap = pmap
        self.schedule = schedule
        self.problem = ShootingProblem(pmap, schedule, rtol=rtol, atol=atol)
        self.model = _model_of(pmap)
        self.mod = pmap.model_module
        self.dim, self.m = pmap.dim, len(schedule)
        self.keys = tuple(pmap.keys) + time_keys(schedule)
        self._cap = 4
        self._ev = (np.empty(self._cap), np.empty(self._cap, np.int64),
                    np.empty((self._cap, self.mod.N_STATE)), np.empty((self._cap, self.mod.N_DISC)))

    def __reduce__(self):
        # picklable (the timed stage's worker processes return branches): the
        # map by its model, pattern, parameters and tolerances, rebuilt once
        # per process (:func:`_stride_map`)
        pm, s = self.pmap, self.schedule
        return (_rebuilt_stride, ((pm.spec.name, pm.pattern.name, tuple(sorted(pm.params.items())),
                                   float(pm.rtol), float(pm.atol)),
                                  (tuple(s.kinds), tuple(s.names), np.asarray(s.times, float)),
                                  self.problem.rtol, self.problem.atol))

    def image(self, sym) -> "TimedStride":
        """The stride of the mirror images under ``sym`` (a
        :class:`~gaitatlas.models.base.SectionSymmetry` of this pattern's map
        onto itself, docs/models.md M16): the same event times, each event
        relabelled (the event of the run from S z that is the named one of
        the run from z). Its gaits are :meth:`image_point` of this one's."""
        names = tuple(sym.event(n) for n in self.schedule.names)
        kinds = tuple(self.pmap.spec.event_names.index(n) for n in names)
        return TimedStride(self.pmap, EventSchedule(kinds, names, np.asarray(self.schedule.times, float)),
                           rtol=self.problem.rtol, atol=self.problem.atol)

    def image_point(self, sym, u) -> np.ndarray:
        """u = (z, t) of this stride mapped to (S z, t), a gait of :meth:`image`'s (a direction maps alike)."""
        u = np.asarray(u, float)
        return np.concatenate([sym(u[:self.dim]), u[self.dim:]])

    # -- the equations --------------------------------------------------------
    @property
    def size(self) -> int:
        return self.dim + self.m

    def residual(self, u) -> np.ndarray:
        """(P_S(z; t) − z, guards), d + m numbers; raises
        :class:`~gaitatlas.continuation.EvaluationFailure` where a pass fails."""
        try:
            return self.problem.residual(u)
        except (ShootingFailure, MapFailure) as exc:
            raise EvaluationFailure(exc.outcome.reason) from None

    def jacobian(self, u) -> np.ndarray:
        """∂r/∂u, exact (:meth:`ShootingProblem.jacobian`; replayed
        differences for a model without exact Jacobians)."""
        try:
            return self.problem.jacobian(u)
        except (ShootingFailure, MapFailure) as exc:
            raise EvaluationFailure(exc.outcome.reason) from None

    def energy(self, u) -> float:
        """Total energy (M g l0) at the section state."""
        try:
            return float(self.pmap.energy(np.asarray(u, float)[:self.dim]))
        except (ParameterError, MapFailure) as exc:
            raise EvaluationFailure(str(exc)) from None

    def speed(self, u) -> float:
        """Mean forward speed (√(g l0)): the pass's distance over its time."""
        ps = self.problem.evaluate(u)
        if not ps.ok or not ps.stride_time > 0:
            raise EvaluationFailure(f"shooting pass failed: {ps.reason}")
        return float(ps.stride_length / ps.stride_time)

    def monodromy(self, u) -> np.ndarray:
        """∂P/∂z of the timed map (the event times follow z through their
        guards, M8); its eigenvalues are the pattern's multipliers. At a graze
        (an event's function reaches zero tangentially: ∂g/∂t = 0) the event
        times do not follow z smoothly and there is none: EvaluationFailure."""
        try:
            return self.problem.monodromy(u)
        except (ShootingFailure, MapFailure) as exc:
            raise EvaluationFailure(exc.outcome.reason) from None
        except np.linalg.LinAlgError:
            raise EvaluationFailure("no monodromy at a graze (an event time does not follow the state)") from None

    def as_dict(self, u) -> dict[str, float]:
        return {k: float(v) for k, v in zip(self.keys, u)}

    # -- the feasibility rule (M14) -------------------------------------------
    def _integrate(self, y, z, t0, t1):
        ev_t, ev_k, ev_y, ev_z = self._ev
        out_t, out_y, out_z = np.empty(2), np.empty((2, self.mod.N_STATE)), np.empty((2, self.mod.N_DISC))
        # an event log of one entry: the run stops at the first event group
        st, code, t, n, *_ = self.pmap.kernel.integrate(
            float(t0), y, z, self.pmap.p, float(t1), self.pmap.rtol, self.pmap.atol, np.inf, -1, 1,
            ev_t[:1], ev_k[:1], ev_y[:1], ev_z[:1], 0.0, out_t, out_y, out_z)
        return st, code, t, [(float(ev_t[i]), int(ev_k[i])) for i in range(n)]

    def check(self, u) -> TimedCheck:
        """The timed feasibility rule (module docstring) at the solution u."""
        u = np.asarray(u, float)
        z, t = u[:self.dim], u[self.dim:]
        names = self.schedule.names
        swapped = [(i, j) for i in range(self.m) for j in range(i + 1, self.m) if t[j] < t[i] - TIME_TOL]
        if swapped:
            return TimedCheck(False, "events traded places: " + ", ".join(
                f"{names[i]} after {names[j]}" for i, j in swapped), swapped)
        if t[0] < -TIME_TOL:
            return TimedCheck(False, f"{names[0]} at negative time {t[0]:.3g}{self.section_stance_closes(0)}",
                              before_start=[i for i in range(self.m) if t[i] < -TIME_TOL])
        ps = self.problem.evaluate(u)
        if not ps.ok:
            return TimedCheck(False, f"the stride cannot be integrated: {ps.reason}")
        try:
            y0, d0 = self.pmap.full_state(z)
        except ParameterError as exc:
            return TimedCheck(False, f"the section refuses the state: {exc}")
        names_all = self.pmap.spec.event_names
        dirs = np.zeros(len(names_all))
        against, broken = [], []
        before_z = [d0] + [ps.ev_z[i] for i in range(self.m - 1)]
        # 2. each event's approach direction and the model's rule for it, all
        # events (an unloaded landing is a physical reason whatever follows it)
        for i in range(self.m):
            k = int(self.schedule.kinds[i])
            self.mod.directions(before_z[i], self.pmap.p, dirs)
            tb = t.copy()
            tb[i] = t[i] - RATE_STEP
            rate = -float(self.problem.evaluate(np.concatenate([z, tb])).guards[i]) / RATE_STEP
            fires = dirs[k] != 0 and np.sign(rate) == np.sign(dirs[k])
            against.append(not fires)
            why = self.model.timed_event_check(k, ps.ev_y[i], ps.ev_z[i], self.pmap.p, not fires)
            if why:
                broken.append(f"{names[i]} at t {t[i]:.4g}: {why}")
        if broken:
            return TimedCheck(False, "; ".join(broken), against=against)
        # 3. nothing fires between consecutive events
        prev_y, prev_z, prev_t = y0, d0, 0.0
        for i in range(self.m):
            if t[i] - prev_t > 2 * TIME_TOL:
                y, d = prev_y.copy(), self.model.timed_discrete_state(prev_z.copy())
                st, code, te, evs = self._integrate(y, d, prev_t, t[i] - TIME_TOL)
                if st == MODEL_FAILURE:
                    return TimedCheck(False, f"{self.pmap.spec.failure_reason(code)} at t {te:.4g} "
                                             f"before {names[i]}", against=against)
                if evs and evs[0][1] == int(self.schedule.kinds[i]) and t[i] - evs[0][0] < DOUBLE_ROOT_TOL:
                    pass        # the scheduled event itself, next to a double root
                elif evs:
                    te, ke = evs[0]
                    return TimedCheck(False, f"event missed: {names_all[ke]} at t {te:.4g} before "
                                             f"{names[i]} at {t[i]:.4g}", against=against,
                                      missed=(i, int(ke), float(te)))
                elif st != T_MAX:
                    return TimedCheck(False, f"the flow before {names[i]} fails (engine status {st})",
                                      against=against)
            prev_y, prev_z, prev_t = ps.ev_y[i], ps.ev_z[i], t[i]
        return TimedCheck(True, "a timed gait", against=against)

    def section_stance_closes(self, i: int) -> str:
        """Why event ``i`` crossing the section event backwards ends the gait
        (docs/models.md M32), or "": where ``i`` (the other leg's, read into
        the previous half stride of a half-stride pattern) is the partner of
        the terminal event, it is the section leg's own lift-off meeting its
        touch-down: the stance that opens the stride closes, and past it that
        leg does not land there at all — the section event vanishes, so no
        stride of this section goes on (:func:`_cross_start` does not try)."""
        kinds = self.schedule.kinds
        k = int(kinds[i])
        if self.pmap.pattern.half_stride:
            k = int(self.model.timed_relabelled_event(k))
        partner = self.model.timed_event_partner(k)
        term = int(kinds[self.m - 1])
        if partner is None or int(partner) != term:
            return ""
        names = self.pmap.spec.event_names
        return (f": {names[k]} meets the section's {names[term]} (the stance that opens the stride closes; "
                f"past it that leg does not land there, and the section event vanishes)")

    def point_check(self, u) -> str | None:
        c = self.check(u)
        return None if c.ok else c.reason


class TimedMap:
    """A :class:`~gaitatlas.gaits.poincare.PoincareMap`-like view of one timed
    gait u of ``stride``: calling it at the gait's section state gives the
    timed (half) stride, :meth:`trajectory` its samples (each interval
    integrated in the model's timed discrete state, which switches events
    off but leaves the flow alone; each scheduled event applied by the
    model's handler at its time). What
    :func:`~gaitatlas.gaits.metrics.gait_metrics` and
    :func:`~gaitatlas.gaits.stride.stride_trajectory` need, so a timed gait
    has the same metrics, footfalls and gait class as an event-driven one."""

    def __init__(self, stride: TimedStride, u):
        pm = stride.pmap
        self.stride, self.u = stride, np.asarray(u, float)
        self.pattern, self.spec, self.p, self.model_module = pm.pattern, pm.spec, pm.p, pm.model_module
        self.keys = stride.keys

    def __call__(self, z):
        from gaitatlas.hybrid.status import STOPPED, Outcome

        from .poincare import MapResult
        ps = self.stride.problem.evaluate(self.u)
        outcome = Outcome(STOPPED if ps.ok else ps.status, ps.reason, 0, ps.section_code)
        return MapResult(ps.z_end.copy(), ps.stride_time, ps.stride_length, outcome, self.stride.m, 0)

    def trajectory(self, z, dt_out: float = 0.005):
        from gaitatlas.hybrid.status import STOPPED, Outcome
        from gaitatlas.hybrid.trajectory import Event, Trajectory

        st, mod, pm = self.stride, self.model_module, self.stride.pmap
        y, d = pm.full_state(self.u[:st.dim])
        times = self.u[st.dim:]
        ts, ys, zs, events = [np.array([0.0])], [y[None].copy()], [d[None].copy()], []
        t = 0.0
        cap = 64
        ev_t, ev_k = np.empty(cap), np.empty(cap, np.int64)
        ev_y, ev_z = np.empty((cap, mod.N_STATE)), np.empty((cap, mod.N_DISC))
        for i in range(st.m):
            t1 = float(times[i])
            if t1 > t:
                n_cap = int((t1 - t) / dt_out) + 8 if dt_out > 0 else 8
                out_t, out_y, out_z = np.empty(n_cap), np.empty((n_cap, mod.N_STATE)), np.empty((n_cap, mod.N_DISC))
                dd = st.model.timed_discrete_state(d.copy())
                status, code, _, _, n_out, *_ = pm.kernel.integrate(
                    t, y, dd, pm.p, t1, pm.rtol, pm.atol, np.inf, -1, 1, ev_t, ev_k, ev_y, ev_z,
                    float(max(dt_out, 0.0)), out_t, out_y, out_z)
                if status != T_MAX:
                    raise EvaluationFailure(f"the timed trajectory fails before {st.schedule.names[i]}")
                ts.append(out_t[:n_out].copy())
                ys.append(out_y[:n_out].copy())
                zs.append(np.repeat(d[None], n_out, axis=0))
            t = t1
            ts.append(np.array([t]))
            ys.append(y[None].copy())
            zs.append(d[None].copy())
            k = int(st.schedule.kinds[i])
            mod.handle(k, t, y, d, pm.p)
            mod.group_done(t, y, d, pm.p)
            events.append(Event(t, k, pm.spec.event_names[k], y.copy(), d.copy()))
            ts.append(np.array([t]))
            ys.append(y[None].copy())
            zs.append(d[None].copy())
        return Trajectory(np.concatenate(ts), np.concatenate(ys), np.concatenate(zs), events,
                          Outcome(STOPPED, "reached the terminal event"), pm.spec.state_names,
                          pm.spec.discrete_names)


def timed_base(model, pattern: str) -> str | None:
    """The gait-layer pattern whose timed gaits ``model`` (a
    :class:`~gaitatlas.models.base.Model`) stores as ``pattern``
    (:meth:`~gaitatlas.models.base.Model.timed_pattern_name`), or None."""
    layer = model.gait_layer()
    if layer is None or pattern in layer.patterns:
        return None
    return next((p for p in layer.patterns if model.timed_pattern_name(p) == pattern), None)


class TimedGait:
    """A stored timed gait (pattern ``<pattern>+times``, state with its event
    times) with the ``simulate``/``pmap`` interface of
    :class:`~gaitatlas.gaits.Gait` that the figures and the report use."""

    def __init__(self, model: str, pattern: str, state, params=None):
        from gaitatlas.models import get_model

        base = timed_base(get_model(model), pattern)
        if base is None:
            raise ParameterError(f"{pattern!r} is not a pattern of timed gaits of model {model!r}")
        self.pmap = PoincareMap(model, base, params, rtol=1e-12, atol=1e-12)
        names = tuple(k[len(TIME_KEY):].split("#")[0] for k in state if k.startswith(TIME_KEY))
        kinds = tuple(self.pmap.spec.event_names.index(n) for n in names)
        times = np.array([float(v) for k, v in state.items() if k.startswith(TIME_KEY)])
        self.stride = TimedStride(self.pmap, EventSchedule(kinds, names, times))
        self.u = np.array([float(state[k]) for k in self.stride.keys])

    def simulate(self, strides: int = 1, dt_out: float = 0.005):
        from .stride import stride_trajectory

        return stride_trajectory(TimedMap(self.stride, self.u), self.u[:self.stride.dim], strides, dt_out)


def timed_record(stride: TimedStride, u):
    """The atlas :class:`~gaitatlas.atlas.PointRecord` of the timed gait u
    (state with its event times, metrics and gait class as for an
    event-driven gait, multipliers of the timed map); None if it cannot be
    evaluated."""
    from gaitatlas.atlas import PointRecord
    from gaitatlas.gaits.classify import swing_oscillations
    from gaitatlas.gaits.floquet import multipliers_and_stability
    from gaitatlas.gaits.metrics import gait_metrics

    u = np.asarray(u, float)
    z = u[:stride.dim]
    try:
        m = gait_metrics(TimedMap(stride, u), z, samples_per_stride=240)
        mu, stable = multipliers_and_stability(stride.monodromy(u))
        res = float(np.max(np.abs(stride.residual(u))))
    except (EvaluationFailure, MapFailure, ParameterError, np.linalg.LinAlgError):
        return None
    return PointRecord(
        state=stride.as_dict(u), energy=m.energy, speed=m.speed, stride_time=m.stride_time,
        stride_length=m.stride_length, residual=res,
        multipliers=[[float(x.real), float(x.imag)] for x in mu], stable=stable,
        footfalls=[{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff} for f in m.footfalls],
        gait_class=stride.model.classify(stride.pmap.pattern.name, m, stride.pmap.as_dict(z)),
        swing_oscillations=swing_oscillations(m.swing_reversals), humps=m.humps,
        signature=" ".join(stride.schedule.names) + " (event times)", period=1)


def footfall_schedule(pmap: PoincareMap, z, schedule: EventSchedule) -> EventSchedule:
    """``schedule`` (the events the event-driven map fires from section state
    ``z``) without the events that change nothing a timed stride keeps: an
    event whose discrete state after it, read in the model's timed discrete
    state (:meth:`~gaitatlas.models.base.Model.timed_discrete_state`), is
    the one before it (bookkeeping such as arming, or a landing the handler
    refused: a swing foot's graze) is passed by the timed stride anyway. The
    terminal event is kept. The schedule itself if nothing is dropped or the
    pass fails."""
    model = _model_of(pmap)
    z = np.asarray(z, float)
    ps = ShootingProblem(pmap, schedule).evaluate(np.concatenate([z, schedule.times]))
    if not ps.ok:
        return schedule
    _, d0 = pmap.full_state(z)
    before = model.timed_discrete_state(np.array(d0, float))
    keep = []
    for i in range(len(schedule)):
        after = model.timed_discrete_state(np.array(ps.ev_z[i], float))
        if i == len(schedule) - 1 or not np.array_equal(after, before):
            keep.append(i)
        before = after
    if len(keep) == len(schedule):
        return schedule
    return EventSchedule(tuple(schedule.kinds[i] for i in keep), tuple(schedule.names[i] for i in keep),
                         np.asarray(schedule.times, float)[keep])


def timed_schedule(pmap: PoincareMap, z, stride_time: float, terminal: int) -> EventSchedule:
    """The events of a timed stride from section state ``z``: those the engine
    fires in the model's timed discrete state before ``stride_time``
    (√(l0/g)), then the section's ``terminal`` event at ``stride_time``."""
    model = _model_of(pmap)
    mod = pmap.model_module
    y, d = pmap.full_state(np.asarray(z, float))
    d = model.timed_discrete_state(d)
    cap = 64
    ev_t, ev_k = np.empty(cap), np.empty(cap, np.int64)
    ev_y, ev_z = np.empty((cap, mod.N_STATE)), np.empty((cap, mod.N_DISC))
    out_t, out_y, out_z = np.empty(2), np.empty((2, mod.N_STATE)), np.empty((2, mod.N_DISC))
    st, code, t, n, *_ = pmap.kernel.integrate(0.0, y, d, pmap.p, float(stride_time) - TIME_TOL, pmap.rtol,
                                               pmap.atol, np.inf, -1, 1, ev_t, ev_k, ev_y, ev_z, 0.0,
                                               out_t, out_y, out_z)
    if st != T_MAX:
        raise EvaluationFailure(f"the timed stride from the re-read state fails (engine status {st})")
    kinds = [int(ev_k[i]) for i in range(n)] + [int(terminal)]
    times = [float(ev_t[i]) for i in range(n)] + [float(stride_time)]
    names = tuple(pmap.spec.event_names[k] for k in kinds)
    return EventSchedule(tuple(kinds), names, np.array(times))


# -- following a branch ---------------------------------------------------------------
@dataclass
class TimedPD:
    """A period doubling on a timed branch: point u, multipliers, speed, index."""

    u: np.ndarray
    multipliers: np.ndarray
    speed: float
    index: int


@dataclass
class TimedBranch:
    """A branch of one :class:`TimedStride`: its points (rows u), the
    continuation's stop, the feasibility verdict that ended it (if one did)
    and the point it rejected, and the period doublings on it."""

    stride: TimedStride
    points: np.ndarray
    stop_reason: str
    ended_by: TimedCheck | None
    rejected: np.ndarray | None
    period_doublings: list[TimedPD]


#: the start of the reason of a branch whose stride time grows without bound at fixed energy
PERIOD_DIVERGES = "the stride time grows without bound at fixed energy"
#: the window (points) and thresholds of that test: over the window the stride time grows by
#: more than PERIOD_GROWTH of itself and more than PERIOD_RATIO times the energy's change
#: (M g l0), and it is more than twice the branch's first stride time, or one phase (the time
#: between two events in the order of the branch's first point) more than twice that phase's
#: first length (M40)
PERIOD_WINDOW, PERIOD_GROWTH, PERIOD_RATIO = 40, 0.05, 1e4


def _phases(times, names):
    """(the phases' lengths, each one's closing event) of event times ``times``
    from the section (time 0), in time order."""
    order = np.argsort(np.asarray(times, float), kind="stable")
    t = np.concatenate([[0.0], np.asarray(times, float)[order]])
    return np.diff(t), [names[i] for i in order]


def _period_diverges(history: list, energy: float, stride_time: float, times=None, names=None) -> TimedCheck:
    """The test of docs/models.md M14 item 6 (M40) on the branch's points so far
    (``history``, appended to; ``stride_time``: the last unknown, the time
    from section to section — the half stride's in a half-stride pattern;
    ``times``, ``names``: all event times of the point and their events, for
    the phases' test): a branch that approaches an orbit of
    infinite period (a homoclinic orbit: E → E*, T → ∞, E − E* shrinking
    like exp(−λT)) would spend its whole point budget crawling at fixed
    energy, so it ends there, with E* and the stride time reached. The time
    diverges in one phase (the orbit lingers near an equilibrium there): where
    the other phases are long (a long flight) the stride time need not have
    doubled when the corrector can no longer follow the branch, so a phase
    that more than doubled counts as well."""
    if times is None:
        times, names = [stride_time], ["the section"]
    phases, closing = _phases(times, names)
    history.append((energy, stride_time, phases, closing))
    if len(history) <= PERIOD_WINDOW:
        return TimedCheck(True, "")
    e0, t0 = history[-1 - PERIOD_WINDOW][:2]
    growth = (stride_time - t0) / stride_time
    if not (growth > PERIOD_GROWTH and growth > PERIOD_RATIO * abs(energy - e0)):
        return TimedCheck(True, "")
    first, phase = history[0][2], ""
    if first.shape == phases.shape:
        i = int(np.argmax(phases - first))
        if phases[i] > 2.0 * first[i]:
            phase = (f"; the phase that grew ends at {closing[i]}: {phases[i]:.3f}, {first[i]:.3f} "
                     f"at the branch's start")
    if stride_time > 2.0 * history[0][1] or phase:
        return TimedCheck(False, f"{PERIOD_DIVERGES} (an orbit of infinite period: E → {energy:.7f}, "
                                 f"section-to-section time {stride_time:.3f} √(l0/g), "
                                 f"{history[0][1]:.3f} at the branch's start{phase})")
    return TimedCheck(True, "")


def follow_timed(stride: TimedStride, u0, tangent, *, energy_max: float = 3.0, speed_max: float = 3.0,
                 max_points: int = 200, ds: float = 0.01, ds_max: float = 0.05,
                 newton_tol: float = 1e-10, pd_tol: float = 1e-4) -> TimedBranch:
    """The branch of ``stride`` from ``u0`` along ``tangent`` (PALC), until a
    limit (energy, |speed|), the point budget, or a point the timed
    feasibility rule rejects (the verdict is kept: its reason is the
    branch's physical end, or a footfall change to cross)."""
    u0 = np.asarray(u0, float)
    t0 = np.asarray(tangent, float)
    t0 = t0 / np.linalg.norm(t0)
    verdicts: dict[bytes, TimedCheck] = {}   # the rejected points' verdicts, by their bytes
    history: list[tuple] = []  # (energy, stride time, phases, their events) of the points that passed

    def point_check(u):
        c = stride.check(u)
        if c.ok:
            c = _period_diverges(history, stride.energy(u), float(u[-1]), u[stride.dim:], stride.schedule.names)
        if not c.ok:
            verdicts[np.asarray(u, float).tobytes()] = c
        return None if c.ok else c.reason

    points, pds = [], []
    u, t, h_max = u0, t0, float(ds_max)
    while True:
        prob = RedundantSystem(stride.residual, u, jacobian=stride.jacobian,
                               monitors={"energy": stride.energy, "speed": stride.speed},
                               point_check=point_check, test_functions={"pd": timed_pd_test(stride.monodromy)})
        opts = ContinuationOptions(ds=min(ds, h_max), ds_max=h_max, ds_min=1e-7,
                                   max_points=max(2, max_points - len(points) + (1 if points else 0)),
                                   newton_tol=newton_tol, newton_max_iter=12, detect_folds=("energy",),
                                   detect_branch_points=False, detect_events=True,
                                   limits={"energy": (0.0, energy_max), "speed": (-speed_max, speed_max)})
        br = continuation(prob, Palc(), opts, start=Seed(u, t))
        offset = len(points) - (1 if points else 0)
        new = list(br.points[1:] if points else br.points)
        points += new
        for sp in br.special_points:
            if sp.kind != "period_doubling":
                continue
            try:
                mu = np.linalg.eigvals(stride.monodromy(sp.u))
                v = stride.speed(sp.u)
            except EvaluationFailure:
                continue
            free = _not_held(mu)
            if free.size and np.min(np.abs(free + 1.0)) <= pd_tol:
                pds.append(TimedPD(np.array(sp.u, float), mu, v, int(sp.index) + offset))
        ended, rejected = None, None
        if br.stop_reason is StopReason.POINT_CHECK and br.stop_point is not None:
            rejected = np.asarray(br.stop_point, float)
            ended = verdicts.get(rejected.tobytes()) or stride.check(rejected)
        # a point the rule rejects for a physical reason (not a footfall
        # change) ends the branch only once the step is small: the end is
        # then located to ~RESTART_MIN, and nothing before it is skipped
        if (ended is None or ended.swapped or ended.before_start or h_max <= RESTART_MIN or len(points) >= max_points
                or len(br.points) < 1 or ended.reason.startswith(PERIOD_DIVERGES)):
            break
        u, t, h_max = np.asarray(br.points[-1], float), np.asarray(br.tangents[-1], float), h_max / 5.0
    reason = ended.reason if ended is not None else br.stop_message
    return TimedBranch(stride, np.asarray(points), reason, ended, rejected, pds)


# -- footfall changes of timed branches ------------------------------------------------
@dataclass
class TimedCrossing:
    """Where a timed branch goes on past a footfall change: the new stride
    (pattern and schedule), its first gait ``u`` and the direction away
    from the change, the events that traded places."""

    stride: TimedStride
    u: np.ndarray
    tangent: np.ndarray
    events: list[str]
    #: the crossing itself, if located: the old stride's unknowns (for a
    #: pair that vanished the new stride's, where the pair had its double root)
    at: np.ndarray | None = None
    #: what changed: "traded places", "appeared" (a pair of events inserted
    #: where one touched zero between scheduled events), "vanished" (a pair
    #: met) or "crossed the section event backwards" (into the previous stride)
    change: str = "traded places"
    #: the time (√(l0/g)) at which a pair appeared or vanished, if located
    at_time: float | None = None


def locate_crossing(stride: TimedStride, u_a, u_b, i: int, j: int, *, tol: float = 1e-11) -> np.ndarray | None:
    """The gait of ``stride``'s equations between ``u_a`` (event i before j)
    and ``u_b`` (after) where t_i = t_j: the footfall change itself. Newton
    from the linear interpolation in t_j − t_i, with t_i − t_j = 0 as the
    family condition. None if it does not converge."""
    from .periodicity import TruncatedStep, damped_newton

    u_a, u_b = np.asarray(u_a, float), np.asarray(u_b, float)
    d = stride.dim
    da, db = u_a[d + j] - u_a[d + i], u_b[d + j] - u_b[d + i]
    w = da / (da - db) if da != db else 0.5
    u0 = u_a + w * (u_b - u_a)
    C = np.zeros((1, u0.size))
    C[0, d + i], C[0, d + j] = 1.0, -1.0

    def condition(u):
        return np.array([u[d + i] - u[d + j]]), C

    try:
        # (truncated steps: next to a branch point, where two branches' events
        # meet, the equations are nearly singular and full steps wander)
        nr = damped_newton(lambda u: stride.problem.residual_and_jacobian(u), u0,
                           residual=stride.problem.residual, condition=condition, tol=tol, max_iter=20,
                           stop="residual", accept_floor=1e-15, step=TruncatedStep())
    except (ShootingFailure, MapFailure, ParameterError, np.linalg.LinAlgError):
        return None
    return np.array(nr.u, float) if nr.converged else None


def _compatible(pmap: PoincareMap) -> list[str]:
    p = pmap.pattern
    return [name for name, q in pmap.layer.patterns.items()
            if q.half_stride == p.half_stride and q.section_touchdown_leg == p.section_touchdown_leg]


def cross_timed(branch: TimedBranch, *, tol: float = 1e-10) -> TimedCrossing | None:
    """Go on past the footfall change that ended ``branch`` (its rejected
    point has two events that traded places): two events before the
    section's terminal one go on in the same pattern with the times
    re-sorted; an event that crossed the terminal event moves into the next
    stride, read in every compatible pattern (the same map end, M10) from
    the state just after the terminal event, with that pattern's timed
    schedule (:func:`timed_schedule`) or else the old events rotated into the
    new stride (:func:`_rotated_schedule`). Newton at the rejected point's energy;
    the result must satisfy the timed feasibility rule. None if nothing does."""
    from .timed_pairs import pair_appears, pair_vanishes

    end = branch.ended_by
    if end is not None and end.missed is not None:
        return pair_appears(branch, tol=tol)
    if end is not None and end.before_start:
        return _cross_start(branch, tol=tol)
    gone = pair_vanishes(branch, tol=tol)
    if gone is not None:
        return gone
    if end is None or not end.swapped or branch.rejected is None or len(branch.points) < 2:
        return None
    st = branch.stride
    u_r = np.asarray(branch.rejected, float)
    u_last = branch.points[-1]
    energy = st.energy(u_r)
    z_r, t_r = u_r[:st.dim], u_r[st.dim:]
    names = st.schedule.names
    events = sorted({names[i] for pair in end.swapped for i in pair})
    term = st.m - 1
    candidates: list[TimedStride] = []
    if all(term not in pair for pair in end.swapped):
        order = np.argsort(t_r, kind="stable")
        sched = EventSchedule(tuple(st.schedule.kinds[i] for i in order), tuple(names[i] for i in order),
                              t_r[order])
        candidates.append((TimedStride(st.pmap, sched), np.concatenate([z_r, t_r[order]])))
    else:
        ps = st.problem.evaluate(u_r, sort=True)
        pos = int(np.flatnonzero(ps.order == term)[0])
        y_after, d_after = ps.ev_y[pos], ps.ev_z[pos]
        T = float(t_r[term])
        others = [n for n in _compatible(st.pmap) if n != st.pmap.pattern.name]
        for name in st.model.timed_patterns(st.pmap.pattern.name, others):
            q = PoincareMap(st.pmap.spec.name, name, st.pmap.params, rtol=st.pmap.rtol, atol=st.pmap.atol)
            zq = np.zeros(q.dim)
            code, _ = q.kernel.section_end(np.ascontiguousarray(y_after), np.ascontiguousarray(d_after),
                                           q.p, q.cfg, zq)
            if code != 0 or not np.all(np.isfinite(zq)):
                continue
            kinds = None
            try:
                sched = timed_schedule(q, zq, T, int(st.schedule.kinds[term]))
                candidates.append((TimedStride(q, sched), np.concatenate([zq, sched.times])))
                kinds = sched.kinds
            except (EvaluationFailure, ParameterError, MapFailure):
                pass
            rot = _rotated_schedule(st, t_r, term)
            if rot is not None and rot.kinds != kinds:
                candidates.append((TimedStride(q, rot), np.concatenate([zq, rot.times])))
    for new, guess in candidates:
        sol = _reread(new, guess, guess[:new.dim], energy, tol)
        if sol is None:
            continue
        # the direction away from the change: from the re-read last point's
        # side towards the new gait, continued in the same energy direction
        tangent = _away(new, sol.u, energy - st.energy(u_last))
        if tangent is None:
            continue
        i, j = end.swapped[0]
        at = locate_crossing(st, u_last, u_r, i, j)
        return TimedCrossing(new, np.array(sol.u, float), tangent, events, at)
    return None


def locate_zero_time(stride: TimedStride, u_a, u_b, i: int, *, tol: float = 1e-11) -> np.ndarray | None:
    """The gait of ``stride``'s equations between ``u_a`` (event i at a
    positive time) and ``u_b`` (at a negative one) where t_i = 0: event i
    at the section's own event. Newton from the linear interpolation in t_i,
    with t_i = 0 as the family condition; None if it does not converge."""
    from .periodicity import damped_newton

    u_a, u_b = np.asarray(u_a, float), np.asarray(u_b, float)
    d = stride.dim
    ta, tb = u_a[d + i], u_b[d + i]
    w = ta / (ta - tb) if ta != tb else 0.5
    u0 = u_a + w * (u_b - u_a)
    C = np.zeros((1, u0.size))
    C[0, d + i] = 1.0
    try:
        nr = damped_newton(lambda u: stride.problem.residual_and_jacobian(u), u0,
                           residual=stride.problem.residual, condition=lambda u: (np.array([u[d + i]]), C),
                           tol=tol, max_iter=20, stop="residual", accept_floor=1e-15)
    except (ShootingFailure, MapFailure, ParameterError, np.linalg.LinAlgError):
        return None
    return np.array(nr.u, float) if nr.converged else None


def _cross_start(branch: TimedBranch, *, tol: float = 1e-10) -> TimedCrossing | None:
    """Go on where events of ``branch`` crossed the section's own event
    backwards (they come before the section event at the rejected point):
    they move into the previous stride, at their time + T (T the stride
    time) before the terminal event, relabelled for a half stride
    (:meth:`~gaitatlas.models.base.Model.timed_relabelled_event`). The gait
    is re-read at the located crossing (those events at t = 0,
    :func:`locate_zero_time`; else the last point): its section state with
    their handlers applied is read in each compatible pattern whose section
    keys are state variables and whose section start gives that state back
    (:func:`_compatible`, in the model's order). Newton at the rejected
    point's energy; the result must satisfy the timed feasibility rule and
    lie within CROSS_JUMP of the re-read gait. None if nothing does."""
    end = branch.ended_by
    if end is None or not end.before_start or branch.rejected is None or len(branch.points) < 1:
        return None
    st = branch.stride
    d, term = st.dim, st.m - 1
    u_r, u_last = np.asarray(branch.rejected, float), np.asarray(branch.points[-1], float)
    moved = sorted(end.before_start)
    if term in moved or any(st.section_stance_closes(i) for i in moved):
        return None
    at = locate_zero_time(st, u_last, u_r, moved[0]) if len(moved) == 1 else None
    base = at if at is not None else u_last
    try:
        energy = st.energy(u_r)
        y, dz = st.pmap.full_state(base[:d])
    except (EvaluationFailure, ParameterError, MapFailure):
        return None
    mod, p = st.mod, st.pmap.p
    for i in moved:
        if mod.handle(int(st.schedule.kinds[i]), 0.0, y, dz, p) != 0:
            return None
        mod.group_done(0.0, y, dz, p)
    names = st.pmap.spec.state_names
    t = u_r[d:]
    T = float(t[term])
    half = st.pmap.pattern.half_stride
    stay = [i for i in range(term) if i not in moved]
    kinds = [int(st.schedule.kinds[i]) for i in stay] + \
        [st.model.timed_relabelled_event(st.schedule.kinds[i]) if half else int(st.schedule.kinds[i]) for i in moved]
    times = [float(t[i]) for i in stay] + [float(t[i]) + T for i in moved]
    order = np.argsort(times, kind="stable")
    kinds = tuple(kinds[n] for n in order) + (int(st.schedule.kinds[term]),)
    times = np.array([times[n] for n in order] + [T])
    sched = EventSchedule(kinds, tuple(st.pmap.spec.event_names[k] for k in kinds), times)
    others = [n for n in _compatible(st.pmap) if n != st.pmap.pattern.name]
    for name in st.model.timed_patterns(st.pmap.pattern.name, others):
        q = PoincareMap(st.pmap.spec.name, name, st.pmap.params, rtol=st.pmap.rtol, atol=st.pmap.atol)
        if not all(k in names for k in q.keys):
            continue
        zq = np.array([y[names.index(k)] for k in q.keys])
        try:
            yq, _ = q.full_state(zq)
        except ParameterError:
            continue
        if np.max(np.abs(yq - y)) > 1e-8:
            continue           # that section does not start from this state (another leg in stance)
        new = TimedStride(q, sched)
        sol = _reread(new, np.concatenate([zq, times]), zq, energy, tol)
        if sol is None and at is not None:
            sol = _reread_from_crossing(st, at, moved, order, new, zq, energy, tol)
        if sol is None:
            continue
        tangent = _away(new, sol.u, energy - st.energy(u_last))
        if tangent is None:
            continue
        return TimedCrossing(new, np.array(sol.u, float), tangent,
                             [st.schedule.names[i] for i in moved] + [st.schedule.names[term] + " (section)"], at,
                             change="crossed the section event backwards")
    return None


def _reread_from_crossing(old: TimedStride, at, moved: list[int], order, new: TimedStride, zq,
                          energy: float, tol: float):
    """The gait of ``new`` past a located backward crossing of the section
    event (docs/models.md M32): where Newton from the rejected point's event
    times with the crossing's state (:func:`_cross_start`'s guess) fails —
    the two are a continuation step apart along different branches, and near
    a second event that is about to meet (§2 Decision 20: the landing leg's
    short stance 0.012 long) that mix is outside Newton's reach — the new
    stride is started at the crossing itself, where it holds the old gait
    exactly (the moved events at the terminal time, ``at``'s times otherwise,
    in the new schedule's ``order``),
    and stepped along its own branch (its null vector, oriented by the
    energy change) by the rejected point's distance and fractions of it,
    Newton at the predictor's energy. The first gait the timed rule accepts
    within CROSS_JUMP, or None."""
    d, term = old.dim, old.m - 1
    t = np.asarray(at, float)[d:]
    T = float(t[term])
    stay = [i for i in range(term) if i not in moved]
    times = [float(t[i]) for i in stay] + [float(t[i]) + T for i in moved]
    u0 = np.concatenate([zq, [times[n] for n in order], [T]])   # in the new schedule's order
    try:
        if np.max(np.abs(new.residual(u0))) > 1e-8:
            return None        # the new stride does not hold the crossing's gait
        e0 = new.energy(u0)
    except EvaluationFailure:
        return None
    tangent = _away(new, u0, energy - e0)
    if tangent is None:
        return None
    reach = max(abs(energy - e0) / max(abs(float(np.dot(tangent, _energy_gradient(new, u0)))), 1e-12), 1e-6)
    for h in (reach, reach / 4, reach / 16):
        guess = u0 + min(h, CROSS_JUMP) * tangent
        try:
            e = new.energy(guess)
        except EvaluationFailure:
            continue
        sol = _reread(new, guess, zq, e, tol)
        if sol is not None:
            return sol
    return None


def _energy_gradient(stride: TimedStride, u, h: float = 1e-6) -> np.ndarray:
    """∂E/∂u by central differences (the energy depends on the section state only)."""
    u = np.asarray(u, float)
    g = np.zeros(u.size)
    for k in range(stride.dim):
        e = np.zeros(u.size)
        e[k] = h
        g[k] = (stride.energy(u + e) - stride.energy(u - e)) / (2 * h)
    return g


def _reread(stride: TimedStride, guess, anchor, energy: float, tol: float):
    """The gait of ``stride``'s equations at ``energy`` by Newton from
    ``guess`` (the gait re-read at a crossing), if it converged to a gait the
    timed rule accepts within CROSS_JUMP of ``anchor`` (section coordinates);
    None otherwise — Newton went to another gait, not the re-read one."""
    try:
        sol = solve_shooting(stride.problem, guess, energy=energy, tol=tol, max_iter=20)
    except (ShootingFailure, MapFailure, ParameterError, np.linalg.LinAlgError):
        return None
    if not sol.converged or not stride.check(sol.u).ok:
        return None
    if np.max(np.abs(sol.u[:stride.dim] - anchor)) > CROSS_JUMP:
        return None
    return sol


def _rotated_schedule(stride: TimedStride, t, term: int) -> EventSchedule | None:
    """The schedule of a stride whose events past the terminal one (time T)
    moved into the next stride: read from the terminal event on, each such
    event comes at its time − T (a periodic gait repeats it there), the
    others keep their times, the terminal event stays last at T. The events
    are the old stride's (the engine's own schedule from the re-read state,
    :func:`timed_schedule`, misses the events the timed discrete state
    switches off, e.g. a touch-down of a locked swing leg). None if no event
    lies past T."""
    T = float(t[term])
    moved = [(float(t[i]) - T if t[i] > T else float(t[i]), i) for i in range(stride.m) if i != term]
    if all(t[i] <= T for _, i in moved):
        return None
    moved.sort()
    half = stride.pmap.pattern.half_stride
    past = {i for i in range(stride.m) if i != term and t[i] > T}

    def kind(i):
        # an event past the terminal one belongs to the next stride: for a
        # half stride that is the other leg's (the legs swap at the section,
        # Model.timed_relabelled_event), as in _cross_start
        k = int(stride.schedule.kinds[i])
        return int(stride.model.timed_relabelled_event(k)) if half and i in past else k

    kinds = tuple(kind(i) for _, i in moved) + (int(stride.schedule.kinds[term]),)
    names = tuple(stride.pmap.spec.event_names[k] for k in kinds)
    return EventSchedule(kinds, names, np.array([x for x, _ in moved] + [T]))


def _away(stride: TimedStride, u, de: float) -> np.ndarray | None:
    """The unit null vector of the branch's (redundant) Jacobian at u,
    oriented so that the energy changes with the sign of ``de``."""
    try:
        J = stride.jacobian(u)
    except EvaluationFailure:
        return None
    # one equation is redundant (energy): the square J has rank n − 1 on a
    # family, and its null vector is the branch direction
    t = np.linalg.svd(J)[2][-1]
    h = 1e-6
    try:
        dE = (stride.energy(u + h * t) - stride.energy(u - h * t)) / (2 * h)
    except EvaluationFailure:
        return None
    if de != 0 and np.sign(dE) != np.sign(de):
        t = -t
    return t / np.linalg.norm(t)


def follow_through(stride: TimedStride, u0, tangent, *, max_crossings: int = 4,
                   **kwargs) -> list[tuple[TimedBranch, TimedCrossing | None]]:
    """A timed branch from ``u0`` along ``tangent`` and on past every
    footfall change that ends it (:func:`cross_timed`), at most
    ``max_crossings`` times: the pieces in order, each with the crossing
    that leads on from it (None for the last). ``kwargs``: those of
    :func:`follow_timed`."""
    out = []
    u, t = np.asarray(u0, float), np.asarray(tangent, float)
    for _ in range(max_crossings + 1):
        br = follow_timed(stride, u, t, **kwargs)
        cr = cross_timed(br)
        if cr is not None and cr.change == "vanished" and not (br.ended_by is not None and br.ended_by.swapped):
            # the continuation stopped at the meeting point (the model's handler
            # refuses a touch-down that comes with its pair's lift-off), not
            # past it: the stop is the pairs' meeting, which the crossing located
            br = replace(br, stop_reason=f"{', '.join(cr.events)} meet at t {cr.at_time:.4g} (where the "
                                         f"continuation stopped: {br.stop_reason})")
        out.append((br, cr))
        if cr is None:
            break
        stride, u, t = cr.stride, cr.u, cr.tangent
    return out


__all__ = ["TimedBranch", "TimedCheck", "TimedCrossing", "TimedGait", "TimedMap", "TimedPD", "TimedStride", "cross_timed",
           "follow_through", "footfall_schedule", "follow_timed", "locate_crossing", "time_keys", "timed_base", "timed_record",
           "timed_schedule"]
