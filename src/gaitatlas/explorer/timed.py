"""The explorer's timed stage: branches with event times as unknowns (docs/models.md M14).

Where an event-driven branch ends for a numerical reason (the map stops
being smooth) and the event-driven footfall crossing (M10,
:mod:`.crossing`) found nothing, the branch is continued from its last
points on the shooting equations with the event times as unknowns
(:class:`~gaitatlas.gaits.timed.TimedStride`). If past the end the
event-driven map no longer fires the scheduled events while the timed
feasibility rule holds, and one scheduled event is now reached against its
firing direction (its function turned at zero: a landing graze), the timed
branch is where the gait goes on: it is stored with the pattern the model
names for timed gaits (:meth:`~gaitatlas.models.base.Model.timed_pattern_name`),
its state the section coordinates and the event times, joined to the
event-driven branch by a ``landing_graze`` bifurcation. A timed branch goes
on past its own footfall changes (an event crossing another one or the
section's, :func:`~gaitatlas.gaits.timed.cross_timed`), each a
``footfall_change`` bifurcation, and ends where the rule rejects a point,
with the physical reason. Period doublings on it are stored too. Whether a
branch goes on past a landing graze is told by the timed branch's first
points (``PROBE_POINTS``), followed before the whole of it; a model under
the base class's timed rule (no event against its firing direction is
physical) has no landing grazes, and the search is skipped
(:func:`admits_grazes`).

The model's timed starts (:meth:`~gaitatlas.models.base.Model.timed_starts`)
of the explored patterns are followed the same way, the whole branch
through each (a start whose branch fails is a failed task with the reason). One transaction; a resumed
run redoes an interrupted stage. Nothing here knows a model.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gaitatlas.atlas import BifurcationRecord, BranchRecord
from gaitatlas.continuation import ContinuationError, EvaluationFailure
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, ShootingFailure, solve_shooting
from gaitatlas.gaits.timed import (TIME_KEY, TimedStride, follow_through, follow_timed, footfall_schedule,
                                   locate_crossing, timed_record)
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models.base import Model

from .options import MAX_RESIDUAL

#: the atlas ``meta`` flag set when the stage is done
DONE_FLAG = "timed_done"
#: stop reasons of branches that ended for a reason no timed continuation changes
FINAL_ENDS = ("limit", "rejoins", "budget", "more than", "footfall change", "landing graze", "periodicity residual")
#: the largest continuation step along a timed branch (units of u): its
#: points are cheap, and a coarse step would jump the footfall changes
TIMED_DS_MAX = 0.02
#: Newton steps that carry a model's timed start from its default parameters to the explored ones
HOMOTOPY_STEPS = 20
#: energy offsets (M g l0) tried, both ways, where the carried start lies past a footfall change
START_ENERGY_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.4)
#: a timed branch whose section state comes this close (section units) to a
#: stored branch's polyline rejoins it there (:func:`rejoin_point`)
REJOIN_TOL = 2e-3
#: the points of a timed branch past an event-driven branch's end that tell
#: whether it goes on past a landing or swing graze (:func:`_past_graze`)
PROBE_POINTS = 3
#: what ends one timed branch (not the stage)
FAILURES = (EvaluationFailure, MapFailure, ShootingFailure, ContinuationError, ParameterError,
            np.linalg.LinAlgError)


def _limits(ex, budget: int) -> dict:
    """The exploration's limits for one timed branch (follow_timed, follow_through)."""
    return {"energy_max": ex.opt.energy_max, "speed_max": ex.opt.speed_max, "max_points": budget,
            "ds_max": TIMED_DS_MAX}


def _accurate(ex, pattern: str) -> PoincareMap:
    key = ("timed map", pattern)
    if key not in ex.ctx:
        ex.ctx[key] = PoincareMap(ex.model_name, pattern, ex.params, rtol=1e-12, atol=1e-12)
    return ex.ctx[key]


def graze_start(ex, pattern: str, points: np.ndarray):
    """(stride, u_end, u_back) from the last points of an event-driven
    branch of ``pattern``: the events its map fires at the last point and at
    one at least 2e-3 back (the same events), or, where they differ or the
    timed rule rejects the last point with them, both less those a timed
    stride passes (:func:`~gaitatlas.gaits.timed.footfall_schedule`: a
    refused landing, arming; the full schedule first, as a kept arming event
    tells a landing's approach direction); None if neither fits."""
    pmap = _accurate(ex, pattern)
    zn = np.asarray(points[-1], float)
    zb = next((np.asarray(p, float) for p in points[-2::-1] if np.linalg.norm(p - zn) >= 2e-3),
              np.asarray(points[0], float))
    sn, sb = EventSchedule.from_map(pmap, zn), EventSchedule.from_map(pmap, zb)
    first = None
    for n, b in ((sn, sb), (footfall_schedule(pmap, zn, sn), footfall_schedule(pmap, zb, sb))):
        if n.kinds != b.kinds:
            continue
        stride = TimedStride(pmap, n)
        got = stride, np.concatenate([zn, n.times]), np.concatenate([zb, b.times])
        if stride.check(got[1]).ok:
            return got
        first = first or got
    return first


def _near_stored(stored: dict, pattern: str, u, tol: float) -> bool:
    u = np.asarray(u, float)
    return any(pts.shape[1] == u.size and np.min(np.linalg.norm(pts - u, axis=1)) < tol
               for pts in stored.get(pattern, []))


def _store_piece(ex, br, note: str, stored: dict):
    """One timed branch piece: (branch id, its records), or None if fewer than two points are valid."""
    st = br.stride
    pattern = ex.model.timed_pattern_name(st.pmap.pattern.name)
    recs, keep = [], []
    for i, u in enumerate(br.points):
        r = timed_record(st, u)
        if r is None or not r.residual <= MAX_RESIDUAL:
            break
        recs.append(r)
        keep.append(i)
    if len(recs) < 2:
        return None
    name = ex.branch_name(recs)
    stop = br.stop_reason if len(keep) == len(br.points) else "the next point cannot be evaluated"
    bid = ex.atlas.add_branch(BranchRecord(pattern, name, st.keys, f"{note}; ends: {stop}"), recs)
    stored.setdefault(pattern, []).append(np.asarray(br.points[:len(keep)]))
    for pd in br.period_doublings:
        if pd.index >= len(keep):
            continue
        bif = ex.atlas.add_bifurcation(BifurcationRecord(
            "period_doubling", pattern, st.as_dict(pd.u), st.energy(pd.u), pd.speed, [],
            [[float(x.real), float(x.imag)] for x in pd.multipliers], bid, float(pd.index), None))
        ex.atlas.connect(bif, bid, "on")
    ex.report(f"branch {bid}: {name}, {len(recs)} points (event times as unknowns)")
    return bid, recs


def _polylines(ex, stride, exclude) -> list[tuple[int, np.ndarray]]:
    """(id, points) of the stored branches a timed branch of ``stride`` may
    rejoin: the event-driven ones of its pattern and of the compatible
    patterns (the same map end, M10: at a crossing of the section event the
    two readings agree) whose section coordinates are among its own, and the
    timed ones stored in this stage on its pattern (not those in
    ``exclude``); points as rows in the branch's coordinates, each line with
    the indices of those coordinates in ``stride``'s unknowns."""
    pm = stride.pmap
    key = ("event-driven polylines", pm.pattern.name)
    if key not in ex.ctx:
        own = pm.pattern
        names = [n for n, q in pm.layer.patterns.items()
                 if q.half_stride == own.half_stride and q.section_touchdown_leg == own.section_touchdown_leg]
        lines = []
        for b in ex.atlas.branch_records(tuple(names)):
            if b.period != 1 or not set(b.keys) <= set(pm.keys):
                continue
            pts = ex.atlas.points(b.id)
            if len(pts) >= 2:
                idx = np.array([list(pm.keys).index(k) for k in b.keys])
                lines.append((b.id, idx, np.array([[p["state"][k] for k in b.keys] for p in pts], float)))
        ex.ctx[key] = lines
    timed = [(i, np.arange(stride.dim), pts) for i, pts in ex.ctx.get(("timed polylines", pm.pattern.name), [])]
    return [line for line in ex.ctx[key] + timed if line[0] not in exclude]


def _segment_distance(pts: np.ndarray, z: np.ndarray) -> float:
    """The distance of z to the polyline through ``pts`` (rows)."""
    a, b = pts[:-1], pts[1:]
    ab = b - a
    w = np.clip(np.einsum("ij,ij->i", z - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + w[:, None] * ab - z, axis=1)))


def _end_crossing(br, cr):
    """The located footfall change that ends timed branch ``br`` (unknowns u), or None."""
    if cr is not None and cr.at is not None:
        # (a pair that vanished is located in the new stride's unknowns)
        return None if cr.change == "vanished" else np.asarray(cr.at, float)
    end = br.ended_by
    if end is None or not end.swapped or br.rejected is None or len(br.points) < 1:
        return None
    try:
        return locate_crossing(br.stride, br.points[-1], br.rejected, *end.swapped[0])
    except FAILURES:
        return None


def rejoin_point(ex, stride, points, exclude=(), skip: int = 3, at=None, rejected=None):
    """Where a timed branch (``points``, rows u of ``stride``; ``at``: the
    located footfall change that ends it, if any; ``rejected``: the point
    the feasibility rule rejected after the last one) meets a stored branch
    (:func:`_polylines`; M14, issue 13 item 4: "rejoining a stored branch"):
    (index of its last point on the way, branch id, distance in the section
    coordinates, the meeting point u), the first place its distance to that
    branch's polyline falls below :data:`REJOIN_TOL` (``at`` tried first:
    a branch that crosses another one changes its footfalls there; then the
    last step, to ``rejected``, within a quarter of it), or
    None. The first ``skip`` points are not tried, nor the branches through
    the first point (a branch starts on the one it leaves, in any reading)."""
    lines = _polylines(ex, stride, exclude)
    if len(points):
        # not a branch through its first point: the one it leaves, in any reading
        u0 = np.asarray(points[0], float)
        lines = [(bid, idx, pts) for bid, idx, pts in lines if _segment_distance(pts, u0[idx]) >= REJOIN_TOL]
    if not lines:
        return None
    if at is not None:
        at = np.asarray(at, float)
        dist, bid = min((_segment_distance(pts, at[idx]), bid) for bid, idx, pts in lines)
        if dist < REJOIN_TOL:
            return len(points) - 1, bid, dist, at
    if rejected is not None and len(points):
        # the last step, to the point the rule rejected, crosses the stored
        # branch (where the crossing itself cannot be located: at a branch
        # point Newton on t_i = t_j is singular): its nearest sample, the
        # last gait as the meeting point
        last = np.asarray(points[-1], float)
        seg = last + np.linspace(0.0, 1.0, 41)[:, None] * (np.asarray(rejected, float) - last)
        dist, bid = min((min(_segment_distance(pts, v[idx]) for v in seg), bid) for bid, idx, pts in lines)
        if dist < REJOIN_TOL / 4:
            return len(points) - 1, bid, dist, last
    for i in range(skip, len(points)):
        u = np.asarray(points[i], float)
        for bid, idx, pts in lines:
            dist = _segment_distance(pts, u[idx])
            if dist < REJOIN_TOL:
                # the nearest point of the approach (the branch goes on past it)
                j, best = i, dist
                while j + 1 < len(points):
                    nd = _segment_distance(pts, np.asarray(points[j + 1], float)[idx])
                    if nd >= best:
                        break
                    j, best = j + 1, nd
                return j, bid, best, np.asarray(points[j], float)
    return None


def _store_rejoin(ex, st, bid: int, recs, u, other: int, dist: float) -> None:
    """The bifurcation where timed branch ``bid`` (its last point u) rejoins
    event-driven branch ``other``: a ``branch_point`` on both."""
    pattern = ex.model.timed_pattern_name(st.pmap.pattern.name)
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        "branch_point", pattern, st.as_dict(u), st.energy(u), st.speed(u), [], recs[-1].multipliers, bid,
        float(len(recs) - 1), None,
        detail={"rejoins": other, "distance": dist, "section_state": dict(zip(st.pmap.keys, map(float, u[:st.dim]))),
                "found_by": "a timed branch meeting a stored branch"}))
    ex.atlas.connect(bif, bid, "on")
    ex.atlas.connect(bif, other, "on")
    ex.atlas.append_stop_reason(bid, f" (branch point {bif})")
    ex.report(f"branch {bid} rejoins branch {other} at v {st.speed(u):.4f}, E {st.energy(u):.4f}")


def _what(cr) -> str:
    """The events of a footfall change, and for a pair that appeared or vanished, which."""
    what = ", ".join(cr.events)
    return what if cr.change == "traded places" else f"{what} {cr.change}"


def _store_through(ex, pieces, first_note: str, stored: dict, origin: tuple[int, ...] = ()) -> list[int]:
    """The pieces of :func:`~gaitatlas.gaits.timed.follow_through`, each
    joined to the next by a ``footfall_change`` bifurcation, up to the first
    place where one rejoins a stored event-driven branch (not those in
    ``origin``, :func:`rejoin_point`); their ids."""
    ids: list[int] = []
    prev = None
    for k, (br, cr) in enumerate(pieces):
        st = br.stride
        note = first_note if k == 0 else f"past a footfall change ({_what(pieces[k - 1][1])})"
        meet = rejoin_point(ex, st, br.points, tuple(origin) + tuple(ids), skip=3 if k == 0 else 0,
                            at=_end_crossing(br, cr), rejected=br.rejected)
        if meet is not None:
            try:
                where = f" at v {st.speed(meet[3]):.4f}, E {st.energy(meet[3]):.4f}"
            except FAILURES:
                where = ""
            br = replace(br, points=br.points[:meet[0] + 1], period_doublings=[
                pd for pd in br.period_doublings if pd.index <= meet[0]],
                stop_reason=f"rejoins branch {meet[1]}{where} (distance {meet[2]:.1e} in the section state)")
            cr = None
        got = _store_piece(ex, br, note, stored)
        if got is None:
            break
        bid, recs = got
        ex.ctx.setdefault(("timed polylines", st.pmap.pattern.name), []).append(
            (bid, np.asarray(br.points[:len(recs)], float)[:, :st.dim]))
        if meet is not None and len(recs) == len(br.points):
            _store_rejoin(ex, st, bid, recs, meet[3], meet[1], meet[2])
        if prev is not None:
            pbid, pst, pcr = prev
            # the located change (for a pair that vanished, in the new
            # stride's unknowns), else the last point before it
            ast, at = (st if pcr.change == "vanished" else pst), pcr.at
            try:
                where = (ast.as_dict(at), ast.energy(at), ast.speed(at)) if at is not None else None
            except FAILURES:
                where = None
            if where is None:
                at = pieces[k - 1][0].points[-1]
                where = (pst.as_dict(at), pst.energy(at), pst.speed(at))
            bif = ex.atlas.add_bifurcation(BifurcationRecord(
                "footfall_change", ex.model.timed_pattern_name(pst.pmap.pattern.name), where[0],
                where[1], where[2], [], recs[0].multipliers, pbid, None, None,
                detail={"events": pcr.events, "to_pattern": ex.model.timed_pattern_name(st.pmap.pattern.name),
                        "before": list(pst.schedule.names), "after": list(st.schedule.names),
                        **({} if pcr.change == "traded places" else
                           {"change": pcr.change, "located": pcr.at is not None,
                            **({} if pcr.at_time is None else {"time": pcr.at_time})})}))
            ex.atlas.connect(bif, pbid, "on")
            ex.atlas.connect(bif, bid, "start")
            ex.atlas.append_stop_reason(pbid, f"; goes on past a footfall change ({_what(pcr)}) "
                                              f"as branch {bid}")
        ids.append(bid)
        prev = (bid, st, cr)
        if cr is None:
            break
    return ids


def _past_graze(ex, b, budget: int, stored: dict) -> None:
    pts = np.array([list(p["state"].values()) for p in ex.atlas.points(b.id)])
    try:
        start = graze_start(ex, b.pattern, pts)
        if start is None:
            return
        stride, un, ub = start
        if not stride.check(un).ok or not np.max(np.abs(stride.residual(un))) < 1e-7:
            return
        # whether the branch goes on past a landing graze is told by its
        # first PROBE_POINTS points: they are followed first, and the whole
        # branch only where it does (the continuation's points do not depend
        # on its budget, so these are the whole branch's first points)
        first = follow_timed(stride, un, un - ub, **_limits(ex, min(budget, PROBE_POINTS)))
    except FAILURES:
        return
    if len(first.points) < 3 or _near_stored(stored, ex.model.timed_pattern_name(b.pattern), first.points[2],
                                              ex.opt.duplicate_tol):
        return
    try:
        if stride.problem.check(first.points[2]).ok:
            return        # the event-driven map goes on there itself: no graze
        a0, a1 = stride.check(first.points[0]).against, stride.check(first.points[2]).against
    except FAILURES:
        return
    turned = [stride.schedule.names[i] for i, (x, y) in enumerate(zip(a0, a1)) if x != y]
    kind, what = "landing_graze", "turns at zero (a landing graze"
    if not turned:
        # nothing scheduled turned: the event-driven map fires an event the
        # timed stride passes in the model's timed discrete state (a swing
        # foot reaching the ground: a swing graze)
        turned = swing_graze_events(stride, first.points[2])
        kind, what = "swing_graze", "is fired by the event-driven map where the timed stride passes it (a swing graze"
        if not turned:
            return
    try:
        pieces = follow_through(stride, un, un - ub, **_limits(ex, budget))
    except FAILURES:
        return
    ids = _store_through(ex, pieces, f"past the {kind.replace('_', ' ')} of branch {b.id}", stored, (b.id,))
    if not ids:
        return
    u0 = first.points[0]
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        kind, ex.model.timed_pattern_name(b.pattern), stride.as_dict(u0), stride.energy(u0),
        stride.speed(u0), [], [], ids[0], 0.0, None,
        detail={"events": turned, "from_pattern": b.pattern}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, ids[0], "start")
    ex.atlas.append_stop_reason(b.id, f"; there {', '.join(turned)} {what} {bif}): "
                                      f"continued with event times as unknowns as branch {ids[0]}")


def swing_graze_events(stride: TimedStride, u) -> list[str]:
    """The first event (in time) the event-driven map fires from the section
    state of the timed gait u that the timed schedule does not have (no
    scheduled event of that name within 1e-6 √(l0/g) of it; simultaneous
    events may come in either order): ``["<event> at t <time>"]``, or [] if
    the map fires the schedule."""
    u = np.asarray(u, float)
    try:
        sched = EventSchedule.from_map(stride.pmap, u[:stride.dim])
    except MapFailure:
        return []
    free = list(zip(stride.schedule.names, u[stride.dim:]))
    for n, t in zip(sched.names, sched.times):
        hit = next((j for j, (m, tm) in enumerate(free) if m == n and abs(tm - t) <= 1e-6), None)
        if hit is None:
            return [f"{n} at t {t:.4g}"]
        free.pop(hit)
    return [f"{free[0][0]} (scheduled at t {free[0][1]:.4g}, not fired by the map)"] if free else []


def _carry(stride: TimedStride, u, p, s: float) -> np.ndarray:
    """The gait of ``stride`` at parameters ``p`` near ``u`` with the same
    time from the first event to the second (the energy free): one step of
    carrying a start to other parameters."""
    from gaitatlas.gaits.periodicity import damped_newton

    d = stride.dim
    u = np.asarray(u, float)
    if stride.m < 2:
        r = solve_shooting(stride.problem, u, p=p, tol=1e-10)
        if not r.converged:
            raise EvaluationFailure(f"the start does not carry over ({s:.2f} of the way): {r.newton.reason}")
        return r.u
    gap = u[d + 1] - u[d]
    C = np.zeros((1, u.size))
    C[0, d + 1], C[0, d] = 1.0, -1.0
    nr = damped_newton(lambda v: stride.problem.residual_and_jacobian(v, p), u,
                       residual=lambda v: stride.problem.residual(v, p),
                       condition=lambda v: (np.array([v[d + 1] - v[d] - gap]), C), tol=1e-10, max_iter=20,
                       stop="residual", accept_floor=1e-15)
    if not nr.converged:
        raise EvaluationFailure(f"the start does not carry over to the parameters ({s:.2f} of the way "
                                f"from the defaults): {nr.reason}")
    return np.array(nr.u, float)


def _from_start(ex, pattern: str, state: dict, budget: int, stored: dict) -> None:
    pmap = _accurate(ex, pattern)
    names = tuple(k[len(TIME_KEY):] for k in state if k.startswith(TIME_KEY))
    try:
        kinds = tuple(pmap.spec.event_names.index(n) for n in names)
        times = np.array([state[TIME_KEY + n] for n in names], float)
        stride = TimedStride(pmap, EventSchedule(kinds, names, times))
        u = np.array([state[k] for k in stride.keys], float)
        # the start is a gait at the model's default parameters: carried to
        # the explored ones by Newton along the straight line between them
        p0, p1 = pmap.spec.params(None), np.asarray(pmap.p, float)
        if not np.allclose(p0, p1, rtol=0, atol=1e-14):
            # holding the time between each pair of consecutive events (so
            # that the footfalls keep their order), the energy free
            for s in np.linspace(0.0, 1.0, HOMOTOPY_STEPS + 1)[1:]:
                u = _carry(stride, u, p0 + s * (p1 - p0), s)
        sol = solve_shooting(stride.problem, u, tol=1e-11)
        if not sol.converged:
            raise EvaluationFailure(f"the start does not converge: {sol.newton.reason}")
        verdict = stride.check(sol.u)
        if not verdict.ok and verdict.swapped:
            # two events traded places on the way (at these parameters the
            # start's energy lies past a footfall change of its branch): a
            # gait of the branch before the change, at another energy
            e0 = stride.energy(sol.u)
            for de in START_ENERGY_STEPS:
                for sign in (1.0, -1.0):
                    r = solve_shooting(stride.problem, sol.u, energy=e0 + sign * de, tol=1e-11)
                    if r.converged and stride.check(r.u).ok:
                        sol, verdict = r, stride.check(r.u)
                        break
                if verdict.ok:
                    break
        if not verdict.ok:
            raise EvaluationFailure(f"the start is not a timed gait: {verdict.reason}")
        t = np.linalg.svd(stride.jacobian(sol.u))[2][-1]
        tp = ex.model.timed_pattern_name(pattern)
        if _near_stored(stored, tp, sol.u, ex.opt.duplicate_tol):
            return
        # the whole branch through the start as one: to one of its ends (one
        # the rule or a limit ends, not a footfall change, if there is one),
        # and from there back through the start and on past its changes
        ends = []
        for sign in (1.0, -1.0):
            br = follow_timed(stride, sol.u, sign * t, **_limits(ex, budget))
            if len(br.points) >= 2:
                ends.append((br.ended_by is not None and bool(br.ended_by.swapped), sign, br.points))
        if not ends:
            return
        swapped, sign, pts = min(ends, key=lambda e: e[0])
        through = [e for e in ends if e[0]]
        if not swapped and len(pts) >= budget and through:
            # that end is the point budget's (no energy cap: the biped's
            # timed running runs up to E 118 in 1000 points), and the way back
            # through the start would spend the budget again: from the start
            # through the other end's footfall change (M17)
            swapped, sign, pts = through[0]
        if swapped:       # every end is a footfall change (or the start is at a limit): through it
            pieces = follow_through(stride, sol.u, sign * t, **_limits(ex, budget))
        else:
            pieces = follow_through(stride, pts[-1], pts[-2] - pts[-1], **_limits(ex, budget))
        _store_through(ex, pieces, "through the model's timed start", stored)
    except FAILURES as exc:
        note = f"the timed branch through the model's start failed: {exc}"
        u = np.array([float(v) for v in state.values()])
        ex.atlas.add_task(ex.model.timed_pattern_name(pattern), None, u, np.zeros_like(u), note=note,
                          status="failed")
        ex.report(note)


def admits_grazes(model) -> bool:
    """Whether a timed gait of ``model`` can have an event reached against
    its firing direction. Under the base class's rule
    (:meth:`~gaitatlas.models.base.Model.timed_event_check`: such an event is
    never physical) every point of a timed branch has all its events in
    their firing direction, so none turns at zero between two of them and
    no branch goes on past a landing graze: the stage skips the search. (It
    skips the swing grazes' search with it: whether the swing-leg quadrupeds
    have swing grazes the timed stage should continue is not yet known; their
    search cost 46 CPU s on the leg pairs' default atlas and stored nothing.)"""
    return type(model).timed_event_check is not Model.timed_event_check


def timed_stage(ex) -> None:
    """The stage (module docstring); runs with ``options.scheduled`` once per atlas."""
    if not ex.opt.scheduled or ex.atlas.meta().get(DONE_FLAG) == "1":
        return
    layer = ex.model.gait_layer()
    # a timed branch's step bound is TIMED_DS_MAX, not the exploration's
    # ds_max: its per-branch budget is scaled by their ratio (the same arc length)
    scale = max(1.0, ex.opt.ds_max / TIMED_DS_MAX)
    budget = max(3, min(int(round(ex.opt.max_points_per_branch * scale)), ex.opt.max_points - ex.atlas.n_points()))
    stored: dict = {}
    with ex.atlas.transaction():
        for b in list(ex.atlas.branch_records(tuple(layer.patterns))) if admits_grazes(ex.model) else ():
            if b.period != 1 or b.n_points < 3 or any(w in (b.stop_reason or "") for w in FINAL_ENDS):
                continue
            if ex.atlas.n_branches() >= ex.opt.max_branches:
                break
            _past_graze(ex, b, budget, stored)
        for pattern, state in ex.model.timed_starts(ex.params):
            # (not cut by the branch budget, like the in-place starting
            # families: a budget spent on the branches before does not leave
            # the model's own starts out, the biped's grounded running)
            if pattern not in ex.opt.patterns:
                continue        # (a start of a pattern that is not explored)
            _from_start(ex, pattern, dict(state), budget, stored)
        ex.atlas.set_meta(DONE_FLAG, "1")
