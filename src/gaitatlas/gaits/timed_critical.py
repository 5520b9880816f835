"""Timed branches' codimension-one points followed in (energy, parameter) (docs/models.md M14, M11).

A branch of gaits with the event times as unknowns
(:class:`~gaitatlas.gaits.timed.TimedStride`) ends, or changes its
footfalls, where one scalar condition on its solution u = (z, t) vanishes:

* ``crossing`` (i, j): t_i − t_j = 0, two scheduled events at one instant —
  a footfall change (a flight phase vanishing where a lift-off meets the
  next touch-down);
* ``margin`` (i): the model's feasibility margin of scheduled event i
  (:meth:`~gaitatlas.models.base.Model.timed_event_margin`) is zero — the
  end of a branch at a physical limit (the biped: the landing leg stops
  being loaded, its *loading limit*);
* ``rate`` (i): the rate of event i's function at its time, signed by the
  firing direction (positive: the event-driven map fires it), is zero — a
  graze (a landing from above turning into a landing from below).

At a value q of a model parameter each such point is one point of the
branch; as q varies it traces a curve in (E, q). That curve is continued
here: the unknowns are U = (u, q), the equations the stride's shooting
equations at q (one redundant by energy, M5: a
:class:`~gaitatlas.continuation.RedundantSystem`) and the condition, traced
by the ordinary pseudo-arclength continuation. Where the curve turns in q
(a fold of its q monitor) two such points of one branch meet and vanish —
the codimension-two point (``margins_merge``, ``crossings_merge``,
``grazes_merge``): beyond it the branch runs through without that end or
change. Records have the format of ``critical.json``
(``{params, kind, energy, state, curve, pattern, refined}``,
:func:`~gaitatlas.continuation.codim2.write_critical`).

The ∂/∂q columns are central differences of passes at q ± h (relative step
``param_step``; flows at rtol = atol = 1e-12, so their noise is ~1e-12/h);
the condition's gradient is a central difference too. Nothing here knows a
model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitatlas.continuation import (ContinuationOptions, EvaluationFailure, Palc, RedundantSystem, Seed,
                                    continuation)
from gaitatlas.hybrid.model import ParameterError

from .poincare import MapFailure
from .shooting import ShootingFailure
from .timed import TimedStride

#: the condition kinds and the kind of their curve's turning point in the parameter
TURNING_KIND = {"crossing": "crossings_merge", "margin": "margins_merge", "rate": "grazes_merge"}
#: central-difference step of a condition's gradient (units of u), by kind:
#: a margin is a function of the event's state (smooth to ~1e-12); a rate is
#: itself a difference of two passes (noise ~1e-12 / GUARD_RATE_STEP)
CONDITION_STEP = {"crossing": 1e-6, "margin": 1e-6, "rate": 1e-4}
#: the time step (√(l0/g)) of the central difference of an event's function that gives its rate
GUARD_RATE_STEP = 1e-4


@dataclass(frozen=True)
class TimedCondition:
    """One scalar condition on a timed gait: ``kind`` (``crossing``,
    ``margin``, ``rate``), the schedule indices it is about (``events``:
    (i, j) for a crossing, (i,) otherwise) and ``offset``, the value it is
    held at (a margin slightly above 0 keeps Newton's iterates on the side
    where the model's handler accepts the event)."""

    kind: str
    events: tuple[int, ...]
    offset: float = 0.0

    def __post_init__(self):
        n = {"crossing": 2, "margin": 1, "rate": 1}.get(self.kind)
        if n is None:
            raise ValueError(f"unknown condition kind {self.kind!r}; known: crossing, margin, rate")
        if len(self.events) != n:
            raise ValueError(f"a {self.kind} condition names {n} event(s), got {self.events!r}")

    def value(self, stride: TimedStride, u) -> float:
        """The condition's value at u (0 on its curve): t_i − t_j, the margin, or the signed rate."""
        u = np.asarray(u, float)
        d = stride.dim
        if self.kind == "crossing":
            i, j = self.events
            return float(u[d + i] - u[d + j]) - self.offset
        i = self.events[0]
        if self.kind == "margin":
            return event_margin(stride, u, i) - self.offset
        return event_rate(stride, u, i) - self.offset

    def describe(self, stride: TimedStride) -> str:
        names = [stride.schedule.names[i] for i in self.events]
        what = {"crossing": "at one instant", "margin": "at its feasibility margin", "rate": "grazing"}[self.kind]
        return f"{' and '.join(names)} {what}"


def event_margin(stride: TimedStride, u, i: int) -> float:
    """The model's feasibility margin of scheduled event i at the timed gait
    u (:meth:`~gaitatlas.models.base.Model.timed_event_margin`; positive:
    physical). EvaluationFailure where the pass fails or the model has none."""
    ps = stride.problem.evaluate(np.asarray(u, float))
    if not ps.ok:
        raise EvaluationFailure(f"shooting pass failed: {ps.reason}")
    k = int(stride.schedule.kinds[i])
    m = stride.model.timed_event_margin(k, ps.ev_y[i], ps.ev_z[i], stride.pmap.p)
    if m is None or not np.isfinite(m):
        raise EvaluationFailure(f"the model has no feasibility margin for {stride.schedule.names[i]}")
    return float(m)


def event_rate(stride: TimedStride, u, i: int) -> float:
    """The rate of scheduled event i's function at its time, positive in its
    firing direction (central difference of the guard in t_i, step
    GUARD_RATE_STEP: truncation ~1e-9, noise ~1e-8)."""
    u = np.asarray(u, float)
    ps = stride.problem.evaluate(u)
    if not ps.ok:
        raise EvaluationFailure(f"shooting pass failed: {ps.reason}")
    mod, d = stride.mod, stride.dim
    dirs = np.zeros(len(stride.pmap.spec.event_names))
    y0, d0 = stride.pmap.full_state(u[:d])
    before = d0 if i == 0 else ps.ev_z[i - 1]
    mod.directions(before, stride.pmap.p, dirs)
    k = int(stride.schedule.kinds[i])
    g = []
    for sgn in (1.0, -1.0):
        v = u.copy()
        v[d + i] += sgn * GUARD_RATE_STEP
        g.append(float(stride.problem.evaluate(v).guards[i]))
    # the shooting guard is the event's function at t_i (0 on the branch)
    rate = (g[0] - g[1]) / (2 * GUARD_RATE_STEP)
    return float(rate * (dirs[k] if dirs[k] != 0 else 1.0))


class TimedParameterStride:
    """The equations of one timed stride (pattern and event order of
    ``stride``) at every value q of model parameter ``param``: a
    :class:`TimedStride` per value (cached, sharing the compiled kernels)."""

    def __init__(self, stride: TimedStride, param: str, *, param_step: float = 1e-5):
        names = stride.pmap.spec.parameter_names
        if param not in names:
            raise ParameterError(f"model {stride.pmap.spec.name} has no parameter {param!r}")
        self.base, self.param, self.step = stride, param, float(param_step)
        self._index = names.index(param)
        self._cache: dict[float, TimedStride] = {}

    def value(self) -> float:
        return float(self.base.pmap.p[self._index])

    def at(self, q: float) -> TimedStride:
        q = float(q)
        st = self._cache.get(q)
        if st is None:
            try:
                pm = self.base.pmap.with_params({self.param: q})
            except (ParameterError, ValueError) as exc:
                raise EvaluationFailure(f"{self.param} = {q!r}: {exc}") from None
            st = TimedStride(pm, self.base.schedule, rtol=self.base.pmap.rtol, atol=self.base.pmap.atol)
            if len(self._cache) > 32:
                self._cache.clear()
            self._cache[q] = st
        return st

    def h(self, q: float) -> float:
        return self.step * max(1.0, abs(float(q)))


@dataclass
class TimedCurve:
    """A followed curve of a timed condition in (E, q): its points (rows U =
    (u, q)), energies and parameter values, why each half ended, and the
    records (its codimension-two points and its ends)."""

    condition: TimedCondition
    pattern: str
    keys: tuple[str, ...]
    points: np.ndarray
    energy: np.ndarray
    param: np.ndarray
    stops: list[str]
    records: list[dict]


def _system(fam: TimedParameterStride, cond: TimedCondition, U0, point_check=None):
    def G(U):
        u, q = U[:-1], float(U[-1])
        st = fam.at(q)
        return np.concatenate([st.residual(u), [cond.value(st, u)]])

    def J(U):
        u, q = np.asarray(U[:-1], float), float(U[-1])
        st = fam.at(q)
        n = u.size
        out = np.zeros((n + 1, n + 1))
        out[:n, :n] = st.jacobian(u)
        h = fam.h(q)
        out[:n, n] = (fam.at(q + h).residual(u) - fam.at(q - h).residual(u)) / (2 * h)
        for j in range(n):
            e = CONDITION_STEP[cond.kind] * max(1.0, abs(u[j]))
            up, um = u.copy(), u.copy()
            up[j] += e
            um[j] -= e
            out[n, j] = (cond.value(st, up) - cond.value(st, um)) / (2 * e)
        out[n, n] = (cond.value(fam.at(q + h), u) - cond.value(fam.at(q - h), u)) / (2 * h)
        return out

    def energy(U):
        return fam.at(float(U[-1])).energy(U[:-1])

    def speed(U):
        return fam.at(float(U[-1])).speed(U[:-1])

    def param(U):
        return float(U[-1])

    def check(U):
        return None if point_check is None else point_check(fam.at(float(U[-1])), np.asarray(U[:-1], float))

    return RedundantSystem(G, U0, jacobian=J, monitors={"energy": energy, "speed": speed, fam.param: param},
                           point_check=check)


def locate_condition(fam: TimedParameterStride, cond: TimedCondition, u0, q0: float, *,
                     tol: float = 1e-11, max_iter: int = 20):
    """The point of the curve nearest ``(u0, q0)`` at fixed q = q0 (Newton
    on the shooting equations plus the condition, the redundant one
    projected out by least squares); the corrected u, or None."""
    st = fam.at(q0)
    u = np.asarray(u0, float).copy()
    for _ in range(max_iter):
        try:
            r = np.concatenate([st.residual(u), [cond.value(st, u)]])
            if np.max(np.abs(r)) < tol:
                return u
            Ju = _system(fam, cond, np.append(u, q0)).full_jacobian(np.append(u, q0))[:, :-1]
        except (EvaluationFailure, ShootingFailure, MapFailure, np.linalg.LinAlgError):
            return None
        du = np.linalg.lstsq(Ju, -r, rcond=None)[0]
        u = u + du
    return None


def _record(fam, cond, pattern, U, kind, refined=True, **extra) -> dict:
    u, q = np.asarray(U[:-1], float), float(U[-1])
    st = fam.at(q)
    rec = {"params": {fam.param: q}, "kind": kind, "energy": st.energy(u), "state": st.as_dict(u),
           "curve": cond.kind, "pattern": pattern, "refined": bool(refined),
           "events": [st.schedule.names[i] for i in cond.events]}
    try:
        rec["speed"] = st.speed(u)
    except EvaluationFailure:
        pass
    rec.update(extra)
    return rec


def follow_timed_condition(stride: TimedStride, param: str, cond: TimedCondition, u0, *,
                           param_range: tuple[float, float], energy_range: tuple[float, float] = (0.0, 3.0),
                           ds: float = 0.01, ds_max: float = 0.05, max_points: int = 200,
                           newton_tol: float = 1e-10, both_directions: bool = True,
                           param_step: float = 1e-5, point_check=None) -> TimedCurve:
    """The curve of ``cond`` in (E, ``param``) through the point of
    ``stride``'s branch near ``u0`` (corrected first at the stride's value
    of the parameter), both ways (``both_directions``; else towards the
    larger parameter), within ``param_range`` and
    ``energy_range``; its turning points in the parameter (the
    codimension-two points, ``TURNING_KIND``) and its ends (``limit``) as
    records. ``point_check(stride_at_q, u) -> None | str`` ends the curve
    where it returns a reason (e.g. where the point stops being physical in
    a way the condition does not see). Raises EvaluationFailure if the start
    does not converge."""
    fam = TimedParameterStride(stride, param, param_step=param_step)
    q0 = fam.value()
    u = locate_condition(fam, cond, u0, q0)
    if u is None:
        raise EvaluationFailure(f"the {cond.describe(stride)} point did not converge at {param} = {q0}")
    U0 = np.append(u, q0)
    prob = _system(fam, cond, U0)
    J = prob.full_jacobian(U0)
    t0 = np.linalg.svd(J)[2][-1]
    t0 = t0 / np.linalg.norm(t0)
    if not both_directions and t0[-1] < 0:
        t0 = -t0        # one half: towards the larger parameter (the null vector's sign is arbitrary)
    opts = ContinuationOptions(ds=ds, ds_max=ds_max, ds_min=1e-8, max_points=max_points, newton_tol=newton_tol,
                               newton_max_iter=12, detect_folds=(param,), detect_branch_points=False,
                               detect_events=False, limits={param: tuple(param_range), "energy": tuple(energy_range)})
    pattern = stride.pmap.pattern.name
    halves, stops, records = [], [], []
    for sgn in ((1.0, -1.0) if both_directions else (1.0,)):
        br = continuation(_system(fam, cond, U0, point_check), Palc(), opts, start=Seed(U0, sgn * t0))
        halves.append(np.asarray(br.points))
        stops.append(br.stop_message)
        for sp in br.special_points:
            if sp.kind == "fold" and sp.name == param:
                records.append(_record(fam, cond, pattern, sp.u, TURNING_KIND[cond.kind], sp.refined))
        last = np.asarray(br.points[-1])
        records.append(_record(fam, cond, pattern, last, "limit", True, reason=br.stop_message))
    pts = np.concatenate([halves[-1][::-1], halves[0][1:]]) if len(halves) == 2 else halves[0]
    en = np.array([fam.at(U[-1]).energy(U[:-1]) for U in pts])
    # the same turning point found from both halves is one record
    uniq: list[dict] = []
    for r in records:
        if not any(r["kind"] == o["kind"] and abs(r["params"][param] - o["params"][param]) < 1e-9
                   and abs(r["energy"] - o["energy"]) < 1e-9 for o in uniq):
            uniq.append(r)
    return TimedCurve(cond, pattern, stride.keys + (param,), pts, en, pts[:, -1].copy(), stops, uniq)


__all__ = ["TURNING_KIND", "TimedCondition", "TimedCurve", "TimedParameterStride", "event_margin", "event_rate",
           "follow_timed_condition", "locate_condition"]
