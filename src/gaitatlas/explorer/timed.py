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

A numerical end that the timed continuation passes with its footfalls
unchanged, its gaits past the end fixed points of the event-driven map
(the map only piecewise smooth across the branch: events simultaneous all
along), is where the gait goes on: a ``nonsmooth_end`` bifurcation joins it
to the stored branch that holds those gaits, or to the timed branch beyond
(:func:`through_result`, docs/models.md M26). A numerical end whose probe
along the secant fails off the branch, where the pattern's map holds the
timed continuation's gaits past that failure, goes on as that timed
continuation (:func:`held_past_probe`, M39).

The model's timed starts (:meth:`~gaitatlas.models.base.Model.timed_starts`)
of the explored patterns are followed the same way, the whole branch
through each (a start whose branch fails is a failed task with the reason). One transaction; a resumed
run redoes an interrupted stage. Nothing here knows a model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from gaitatlas.atlas import BifurcationRecord, BranchRecord
from gaitatlas.continuation import ContinuationError, EvaluationFailure
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.gaits.shooting import EventSchedule, ShootingFailure, solve_shooting
from gaitatlas.gaits.timed import (TIME_KEY, TimedPD, TimedStride, cross_timed, follow_through, follow_timed,
                                   footfall_schedule, locate_crossing, timed_record)
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models.base import Model

from .ends import PROBE_REACH, approached_end, is_numerical, numerical_end, probe_past_end, timed_physical_end
from .follow import own_symmetries, relabel_events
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


def piece_records(br) -> list:
    """The records of the first points of timed branch ``br``, up to the
    first one that cannot be evaluated or is not a gait to MAX_RESIDUAL."""
    recs = []
    for u in br.points:
        r = timed_record(br.stride, u)
        if r is None or not r.residual <= MAX_RESIDUAL:
            break
        recs.append(r)
    return recs


def _store_piece(ex, br, note: str, stored: dict, records: list):
    """One timed branch piece (``records``: :func:`piece_records` of its
    points, or of a branch it is the start of): (branch id, its records), or
    None if fewer than two points are valid."""
    st = br.stride
    pattern = ex.model.timed_pattern_name(st.pmap.pattern.name)
    recs = list(records[:len(br.points)])
    keep = range(len(recs))
    if len(recs) < 2:
        return None
    name = ex.branch_name(recs)
    stop = (getattr(br, "end_reason", None) or _timed_end(br)) if len(keep) == len(br.points) else \
        "the next point cannot be evaluated"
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


def _timed_end(br) -> str:
    """The stop reason of timed branch ``br``: where its corrector failed or
    stalled, the physical reason first where there is one (the timed gaits
    past its last point, the model's failures along the last gait:
    :func:`~.ends.timed_physical_end`, docs/models.md M33; a model failure it
    runs into: :func:`~.ends.approached_end`, M34)."""
    if not is_numerical(br.stop_reason) or len(br.points) < 2:
        return br.stop_reason
    try:
        pts = np.asarray(br.points, float)
        return approached_end(br.stride, pts, timed_physical_end(br.stride, pts, br.stop_reason))
    except FAILURES:
        return br.stop_reason


def with_end_reasons(res):
    """``res`` (a job's result, :func:`compute_job`) with each piece's
    :func:`_timed_end` noted on it (``end_reason``) where it is probed (a
    numerical stop, every point a record): computed in the worker that
    computes the job, not by the writer (docs/models.md M42). A piece the
    writer cuts short (a rejoin: :func:`dataclasses.replace`) has none."""
    through = getattr(res, "through", None)
    if through is not None:
        for (br, _), recs in zip(through.pieces, through.records):
            if len(recs) == len(br.points) and is_numerical(br.stop_reason):
                br.end_reason = _timed_end(br)
    return res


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


def _distances(pts: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """:func:`_segment_distance` of each row of ``Z`` to the polyline
    through ``pts``, vectorised (the same arithmetic per row), in chunks of
    about 10^6 numbers."""
    Z = np.atleast_2d(np.asarray(Z, float))
    a, b = pts[:-1], pts[1:]
    ab = b - a
    abab = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    s, dim = a.shape
    out = np.empty(len(Z))
    step = max(1, 10**6 // max(1, a.size))
    for k in range(0, len(Z), step):
        z = Z[k:k + step]
        m = len(z)
        d = (z[:, None, :] - a[None, :, :]).reshape(m * s, dim)
        abt = np.broadcast_to(ab, (m, s, dim)).reshape(m * s, dim)
        w = np.clip(np.einsum("ij,ij->i", d, abt) / np.tile(abab, m), 0.0, 1.0)
        r = np.broadcast_to(a, (m, s, dim)).reshape(m * s, dim) + w[:, None] * abt - np.repeat(z, s, axis=0)
        out[k:k + step] = np.min(np.linalg.norm(r, axis=1).reshape(m, s), axis=1)
    return out


#: segments per box of :func:`_distances_below`
_BOX = 16


def _distances_below(pts: np.ndarray, Z: np.ndarray, tol: float) -> np.ndarray:
    """:func:`_distances` where it is below ``tol``, the same numbers (the same
    arithmetic per row and segment); elsewhere a number ≥ ``tol`` (inf). The
    segments are boxed by _BOX (axis-aligned, their points' bounds) and only
    the segments of boxes nearer than ``tol`` to a row are measured
    (docs/models.md M42: the writer's rejoin test off the timed stage's
    critical path). Below ``tol`` the minimum is over segments that contain
    the nearest one, so it is the full minimum."""
    Z = np.atleast_2d(np.asarray(Z, float))
    a, b = pts[:-1], pts[1:]
    s, dim = a.shape
    out = np.full(len(Z), np.inf)
    if s == 0 or len(Z) == 0:
        return out
    nb = -(-s // _BOX)
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    pad = nb * _BOX - s
    if pad:
        lo = np.vstack([lo, np.repeat(lo[-1:], pad, axis=0)])
        hi = np.vstack([hi, np.repeat(hi[-1:], pad, axis=0)])
    lo = lo.reshape(nb, _BOX, dim).min(axis=1)
    hi = hi.reshape(nb, _BOX, dim).max(axis=1)
    # (the box distance, a lower bound of every segment's; a margin for its rounding)
    gap = np.maximum(np.maximum(lo[None] - Z[:, None], Z[:, None] - hi[None]), 0.0)
    near = np.sqrt(np.einsum("ijk,ijk->ij", gap, gap)) < tol * (1 + 1e-6) + 1e-300
    rows, boxes = np.nonzero(near)
    if not len(rows):
        return out
    seg = (boxes[:, None] * _BOX + np.arange(_BOX)[None]).ravel()
    rows = np.repeat(rows, _BOX)
    keep = seg < s
    seg, rows = seg[keep], rows[keep]
    ab = b - a
    abab = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    z = Z[rows]
    d = z - a[seg]
    abt = ab[seg]
    w = np.clip(np.einsum("ij,ij->i", d, abt) / abab[seg], 0.0, 1.0)
    r = a[seg] + w[:, None] * abt - z
    np.minimum.at(out, rows, np.linalg.norm(r, axis=1))
    return out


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
        dist, bid = min((float(np.min(_distances(pts, seg[:, idx]))), bid) for bid, idx, pts in lines)
        if dist < REJOIN_TOL / 4:
            return len(points) - 1, bid, dist, last
    P = np.asarray(points, float)
    if len(P) <= skip:
        return None
    # each line's distance to every point (:func:`_distances`), the first
    # point below REJOIN_TOL of any line (the first such line in order)
    dists = [_distances_below(pts, P[:, idx], REJOIN_TOL) for _, idx, pts in lines]
    for i in range(skip, len(P)):
        for (bid, idx, pts), D in zip(lines, dists):
            if D[i] < REJOIN_TOL:
                # the nearest point of the approach (the branch goes on past it)
                j, best = i, float(D[i])
                while j + 1 < len(P) and D[j + 1] < best:
                    j, best = j + 1, float(D[j + 1])
                return j, bid, best, P[j]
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


@dataclass
class TimedPieces:
    """What storing :func:`~gaitatlas.gaits.timed.follow_through`'s pieces
    needs of the atlas-free work (a worker process computes it): the pieces
    (branch, crossing) in order, each one's located end
    (:func:`_end_crossing`) and its points' records (:func:`piece_records`)."""

    pieces: list
    ends: list
    records: list


def through_pieces(pieces) -> TimedPieces:
    """:class:`TimedPieces` of ``pieces`` (those of :func:`~gaitatlas.gaits.timed.follow_through`)."""
    return TimedPieces(list(pieces), [_end_crossing(br, cr) for br, cr in pieces],
                       [piece_records(br) for br, _ in pieces])


def _store_through(ex, through: TimedPieces, first_note: str, stored: dict,
                   origin: tuple[int, ...] = ()) -> list[int]:
    """The pieces of :func:`~gaitatlas.gaits.timed.follow_through`
    (``through``: with their ends and records), each
    joined to the next by a ``footfall_change`` bifurcation, up to the first
    place where one rejoins a stored event-driven branch (not those in
    ``origin``, :func:`rejoin_point`); their ids."""
    ids: list[int] = []
    prev = None
    pieces = through.pieces
    for k, (br, cr) in enumerate(pieces):
        st = br.stride
        if prev is not None:
            met = same_change_branch(ex, st, br.points, tuple(origin) + tuple(ids))
            if met is not None:
                # the footfall change was located before at this state (M41): followed once
                _change_bifurcation(ex, prev, pieces[k - 1][0], st, [], met, "on")
                break
        note = first_note if k == 0 else f"past a footfall change ({_what(pieces[k - 1][1])})"
        meet = rejoin_point(ex, st, br.points, tuple(origin) + tuple(ids), skip=3 if k == 0 else 0,
                            at=through.ends[k], rejected=br.rejected)
        if meet is not None:
            try:
                where = f" at v {st.speed(meet[3]):.4f}, E {st.energy(meet[3]):.4f}"
            except FAILURES:
                where = ""
            br = replace(br, points=br.points[:meet[0] + 1], period_doublings=[
                pd for pd in br.period_doublings if pd.index <= meet[0]],
                stop_reason=f"rejoins branch {meet[1]}{where} (distance {meet[2]:.1e} in the section state)")
            cr = None
        got = _store_piece(ex, br, note, stored, through.records[k])
        if got is None:
            break
        bid, recs = got
        ex.ctx.setdefault(("timed polylines", st.pmap.pattern.name), []).append(
            (bid, np.asarray(br.points[:len(recs)], float)[:, :st.dim]))
        if meet is not None and len(recs) == len(br.points):
            _store_rejoin(ex, st, bid, recs, meet[3], meet[1], meet[2])
        if prev is not None:
            _change_bifurcation(ex, prev, pieces[k - 1][0], st, recs[0].multipliers, bid, "start")
        ids.append(bid)
        prev = (bid, st, cr)
        if cr is None:
            break
    return ids


def _change_bifurcation(ex, prev, prev_piece, st, multipliers, bid: int, role: str) -> int:
    """The ``footfall_change`` bifurcation at the end of the piece ``prev``
    (its branch id, stride and crossing; ``prev_piece`` its branch), on it and
    on branch ``bid`` (``role``: "start", the piece past it, or "on", a
    stored branch that holds the gaits past it, M41); its stop reason says so."""
    pbid, pst, pcr = prev
    # the located change (for a pair that vanished, in the new
    # stride's unknowns), else the last point before it
    ast, at = (st if pcr.change == "vanished" else pst), pcr.at
    try:
        where = (ast.as_dict(at), ast.energy(at), ast.speed(at)) if at is not None else None
    except FAILURES:
        where = None
    if where is None:
        at = prev_piece.points[-1]
        where = (pst.as_dict(at), pst.energy(at), pst.speed(at))
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        "footfall_change", ex.model.timed_pattern_name(pst.pmap.pattern.name), where[0],
        where[1], where[2], [], multipliers, pbid, None, None,
        detail={"events": pcr.events, "to_pattern": ex.model.timed_pattern_name(st.pmap.pattern.name),
                "before": list(pst.schedule.names), "after": list(st.schedule.names),
                **({} if pcr.change == "traded places" else
                   {"change": pcr.change, "located": pcr.at is not None,
                    **({} if pcr.at_time is None else {"time": pcr.at_time})})}))
    ex.atlas.connect(bif, pbid, "on")
    ex.atlas.connect(bif, bid, role)
    stored = " (stored before: the same footfall change, M41)" if role == "on" else ""
    ex.atlas.append_stop_reason(pbid, f"; goes on past a footfall change ({_what(pcr)}) as branch {bid}{stored}")
    return bif


def same_change_branch(ex, st, points, exclude=()) -> int | None:
    """The timed branch stored in this stage on ``st``'s pattern (not those in
    ``exclude``) that a piece past a footfall change (``points``, rows u of
    stride ``st``) starts on: its first point and its fourth (its last if it
    has fewer) closer than REJOIN_TOL to that branch's polyline in the section
    state, and ``st`` fixing the stored gait nearest its first point (the same
    unknowns, |residual| ≤ MAX_RESIDUAL): the footfall change was located
    before at this state and the gaits past it are stored (M41). None
    otherwise."""
    P = np.asarray(points, float)
    if not len(P):
        return None
    sel = P[[0, min(3, len(P) - 1)], :st.dim]
    for bid, pts in ex.ctx.get(("timed polylines", st.pmap.pattern.name), []):
        if bid in exclude or len(pts) < 2 or not np.all(_distances(pts, sel) < REJOIN_TOL):
            continue
        b = next((r for r in ex.atlas.branch_records() if r.id == bid), None)
        if b is None or tuple(b.keys) != tuple(st.keys):
            continue
        stored = np.array([[q["state"][key] for key in st.keys] for q in ex.atlas.points(bid)], float)
        u = stored[int(np.argmin(np.linalg.norm(stored - P[0], axis=1)))]
        try:
            if float(np.max(np.abs(st.residual(u)))) <= MAX_RESIDUAL:
                return bid
        except FAILURES:
            continue
    return None


@dataclass
class GrazeResult:
    """The atlas-free work past one event-driven branch's end
    (:func:`graze_result`): the probe's third point (the writer's duplicate
    test), the kind of graze, the events that turned, the timed branch's
    first point (state, energy, speed) and its pieces (None if following
    them failed)."""

    probe: np.ndarray
    kind: str
    what: str
    turned: list
    start: tuple
    through: TimedPieces | None
    u0: np.ndarray | None = None
    #: the first piece runs on past the branch's end to the change, the
    #: pattern's own map holding its gaits (:func:`held_past_end`, M27): stored too
    held: bool = False


def graze_result(ex, pattern: str, pts: np.ndarray, budget: int) -> GrazeResult | None:
    """Past the end of an event-driven branch of ``pattern`` (its points
    ``pts``, rows): the timed branch through a landing or swing graze there,
    followed through its footfall changes, or None where there is none.
    Depends on the branch alone (a worker process may compute it)."""
    try:
        start = graze_start(ex, pattern, pts)
        if start is None:
            return None
        stride, un, ub = start
        if not stride.check(un).ok or not np.max(np.abs(stride.residual(un))) < 1e-7:
            return None
        # whether the branch goes on past a landing graze is told by its
        # first PROBE_POINTS points: they are followed first, and the whole
        # branch only where it does (the continuation's points do not depend
        # on its budget, so these are the whole branch's first points)
        first = follow_timed(stride, un, un - ub, **_limits(ex, min(budget, PROBE_POINTS)))
    except FAILURES:
        return None
    if len(first.points) < 3:
        return None
    try:
        if stride.problem.check(first.points[2]).ok:
            return None       # the event-driven map goes on there itself: no graze
        a0, a1 = stride.check(first.points[0]).against, stride.check(first.points[2]).against
    except FAILURES:
        return None
    turned = [stride.schedule.names[i] for i, (x, y) in enumerate(zip(a0, a1)) if x != y]
    kind, what = "landing_graze", "turns at zero (a landing graze"
    if not turned:
        # nothing scheduled turned: the event-driven map fires an event the
        # timed stride passes in the model's timed discrete state (a swing
        # foot reaching the ground: a swing graze)
        turned = swing_graze_events(stride, first.points[2])
        kind, what = "swing_graze", "is fired by the event-driven map where the timed stride passes it (a swing graze"
        if not turned:
            return None
    u0 = first.points[0]
    try:
        at = (stride.as_dict(u0), stride.energy(u0), stride.speed(u0))
        pieces = through_pieces(follow_through(stride, un, un - ub, **_limits(ex, budget)))
    except FAILURES:
        pieces = None
        at = None
    return GrazeResult(np.asarray(first.points[2], float), kind, what, turned, at, pieces,
                       np.asarray(u0, float))


#: a numerical end's timed continuation starts from the last point of the
#: branch at least this far back from its end (section units): its last points
#: creep onto the kink, and from there the timed branch has points before it (M24)
KINK_BACK = 0.05
#: the first piece of that timed continuation ends at a footfall change within
#: this many points (in the default biped atlas: 5 and 9) or is given up
KINK_POINTS = 40
#: the footfall changes followed through past a numerical end (follow_through's default)
FOLLOW_CROSSINGS = 4


def _timed_before_end(ex, pmap, pts: np.ndarray, budget: int):
    """The timed branch from KINK_BACK before a numerical end (M24): the stored
    point there with the events the map fires, solved by shooting, followed
    towards the end for up to KINK_POINTS points (the continuation's points do
    not depend on its budget: on past a change only where it ends there).
    Returns (the timed stride, that first piece)."""
    back = np.linalg.norm(pts - pts[-1], axis=1)
    k = max([i for i in range(len(pts)) if back[i] >= KINK_BACK] or [0])
    z = pts[k]
    sched = footfall_schedule(pmap, z, EventSchedule.from_map(pmap, z))
    stride = TimedStride(pmap, sched)
    u = solve_shooting(stride.problem, np.concatenate([z, sched.times]), tol=1e-11).u
    t = np.linalg.svd(stride.jacobian(u))[2][-1]
    if float(np.dot(t[:stride.dim], pts[-1] - z)) < 0:
        t = -t
    return stride, follow_timed(stride, u, t, **_limits(ex, min(budget, KINK_POINTS)))


def crossing_result(ex, pattern: str, pts: np.ndarray, budget: int, probe=None) -> GrazeResult | None:
    """Past a numerical end of an event-driven branch of ``pattern`` (its
    points ``pts``, rows) where two events of the stride coincide or trade
    places (docs/models.md M24): where the pattern's map does not fail within
    PROBE_REACH past the end (a kink) or fails there by its section (a broken
    footfall sequence; not a fall or another failure of the model's:
    :func:`~.ends.probe_past_end`), the timed branch from the branch's last
    point KINK_BACK back (the footfall schedule its map fires there,
    :func:`~gaitatlas.gaits.timed.footfall_schedule`), on towards the end
    and through its footfall changes (:func:`~gaitatlas.gaits.timed.follow_through`):
    a :class:`GrazeResult` of kind ``footfall_change`` where its first piece
    ends at a located footfall change within PROBE_REACH of the end (the
    pieces past it are the branch beyond; the first one, along the
    event-driven branch, is not stored), or farther where the pattern's own
    map holds the piece's gaits from the end to it (:func:`held_past_end`,
    M27: ``held``, the piece from the end on stored too); of kind
    ``pair_not_born`` where the piece ends at the end because a pair of
    events would appear and is not born (:func:`unborn_pair`, M27); else
    None. Depends on the branch alone (a worker process may compute it)."""
    pts = np.asarray(pts, float)
    if len(pts) < 2:
        return None
    try:
        dist, outcome = probe or probe_past_end(ex.context(pattern).pmap, pts[-1], pts[-2])
        if dist is not None and not outcome.section_code:
            return None       # a physical end: past it the gait falls (or the like)
        pmap = _accurate(ex, pattern)
        stride, first = _timed_before_end(ex, pmap, pts, budget)
        cr = cross_timed(first)
        if cr is None:
            return unborn_pair(first, pts[-1])
        at = _end_crossing(first, cr)
        if at is None:
            return None
        held = None
        if not np.linalg.norm(at[:stride.dim] - pts[-1]) <= PROBE_REACH:
            held = held_past_end(pmap, first, pts[-1])
            if held is None:
                return None
            first = _from_point(first, held)
        rest = follow_through(cr.stride, cr.u, cr.tangent, max_crossings=FOLLOW_CROSSINGS - 1,
                              **_limits(ex, budget))
        through = through_pieces([(first, cr)] + rest)
    except FAILURES:
        return None
    if len(through.pieces) < 2 or not through.records[1]:
        return None
    cr = through.pieces[0][1]
    try:
        start = (stride.as_dict(at), stride.energy(at), stride.speed(at))
    except FAILURES:
        return None
    return GrazeResult(np.asarray(at, float), "footfall_change",
                       "trade places (a footfall change at the end, M24", list(cr.events), start, through,
                       np.asarray(at, float), held is not None)


#: the largest distance (section units) past a numerical end at which the
#: first timed piece's footfall change is still the end's, where the pattern's
#: own map holds the piece's gaits up to it (M27; the piece's reach is
#: KINK_POINTS steps of at most TIMED_DS_MAX)
HELD_REACH = 0.5


def held_past_end(pmap, first, z_end) -> int | None:
    """Where the first timed piece past a numerical end (``first``, a
    :class:`~gaitatlas.gaits.timed.TimedBranch` from KINK_BACK back) runs on
    past the end ``z_end`` to a footfall change farther than PROBE_REACH, and
    the pattern's own map ``pmap`` holds every point of it from the one
    nearest the end on as its fixed point (residual ≤ MAX_RESIDUAL) firing
    the piece's schedule (:func:`~gaitatlas.gaits.timed.footfall_schedule`,
    the times to 1e-6): the index of that nearest point; else None
    (docs/models.md M27). Then the end was the corrector's, not the gait's
    (the branch runs closer to a footfall change than the monodromy's
    difference step, M17: §2 Decision 19), and the change is the end's."""
    st = first.stride
    P = np.asarray(first.points, float)
    if len(P) < 2:
        return None
    dist = np.linalg.norm(P[:, :st.dim] - np.asarray(z_end, float), axis=1)
    j = int(np.argmin(dist))
    if not dist[-1] <= HELD_REACH or j == len(P) - 1:
        return None
    names = tuple(st.schedule.names)
    for u in P[j:]:
        z = u[:st.dim]
        r = pmap(z)
        if not r.outcome.ok or not np.linalg.norm(r.z - z) <= MAX_RESIDUAL:
            return None
        sched = footfall_schedule(pmap, z, EventSchedule.from_map(pmap, z))
        if tuple(sched.names) != names or not np.allclose(sched.times, u[st.dim:], rtol=0, atol=1e-6):
            return None
    return j


def _from_point(br, j: int):
    """Timed branch ``br`` from its point j on (its period doublings before it left out)."""
    return replace(br, points=np.asarray(br.points)[j:], period_doublings=[
        replace(pd, index=pd.index - j) for pd in br.period_doublings if pd.index >= j])


def unborn_pair(first, z_end) -> GrazeResult | None:
    """Where the first timed piece past a numerical end (``first``) ends
    within PROBE_REACH of the end ``z_end`` because an event's guard touches
    zero between scheduled events (``ended_by.missed``: a pair of events
    would appear, M14 item 4) and no branch with the pair is born
    (:func:`~gaitatlas.gaits.timed.cross_timed` found none, called before):
    a :class:`GrazeResult` of kind ``pair_not_born`` (no pieces) where the
    pair's first return (:func:`~gaitatlas.gaits.timed_pairs.flight_return`
    at the rejected point, just past the tangency) is refused by the model's
    rule, with its words: the end is physical (docs/models.md M27, §2
    Decision 16, 19); else None."""
    from gaitatlas.gaits.timed_pairs import flight_return

    end = first.ended_by
    if end is None or end.missed is None or first.rejected is None or len(first.points) < 1:
        return None
    st = first.stride
    u_last = np.asarray(first.points[-1], float)
    past = float(np.linalg.norm(np.asarray(first.rejected, float)[:st.dim] - np.asarray(z_end, float)))
    if not past <= PROBE_REACH:
        return None
    i, k, _ = end.missed
    partner = st.model.timed_event_partner(k)
    if partner is None:
        return None
    try:
        fr = flight_return(st, first.rejected, i, k)
        start = (st.as_dict(u_last), st.energy(u_last), st.speed(u_last))
    except FAILURES:
        return None
    if fr is None or fr.verdict is None or fr.t_return is None:
        return None
    names = st.pmap.spec.event_names
    ev, pe = names[k], names[partner]
    what = (f"{ev}'s guard touches zero at t {fr.t_peak:.4f} between scheduled events, {past:.1e} past the "
            f"last point: the pair {ev}, {pe} would appear there, and {pe} at its first return (t "
            f"{fr.t_return:.4f}, before the guard's peak: ratio {fr.ratio:.2f}) is refused: {fr.verdict}; no "
            f"gait with the pair is born (the timed continuation, M14 item 4, M27)")
    return GrazeResult(u_last, "pair_not_born", what, [ev, pe], start, None, u_last)


#: the timed continuation's points past a numerical end that must be fixed
#: points of the event-driven map for the gait to go on through it (M26)
THROUGH_POINTS = 3
#: the bifurcation kind of a numerical end that the gait goes on through (M26)
THROUGH_KIND = "nonsmooth_end"


def _ties(stride: TimedStride, points) -> list[str]:
    """The pairs of scheduled events whose times agree to 1e-9 at every one of ``points``."""
    names, d = stride.schedule.names, stride.dim
    T = np.asarray(points, float)[:, d:]
    return [f"{names[i]} = {names[j]}" for i in range(len(names)) for j in range(i + 1, len(names))
            if np.max(np.abs(T[:, i] - T[:, j])) < 1e-9]


def through_result(ex, pattern: str, pts: np.ndarray, budget: int, probe=None) -> GrazeResult | None:
    """Past a numerical end of an event-driven branch of ``pattern`` (its
    points ``pts``, rows) where the map does not fail within PROBE_REACH (a
    kink, M24) and nothing changes (docs/models.md M26): the timed
    continuation from the branch's last point KINK_BACK back (the footfall
    schedule its map fires there) reaches the end with no footfall change and
    runs on past it, its first THROUGH_POINTS points past the end fixed
    points of the event-driven map (periodicity residual below MAX_RESIDUAL):
    the gait goes on, the end was the corrector's alone (where two events
    are simultaneous all along, ``turned``: the map is only piecewise smooth
    across the branch). A :class:`GrazeResult` of kind THROUGH_KIND, its one
    piece the timed continuation from its last point before the end, else
    None. Depends on the branch alone (a worker process may compute it)."""
    pts = np.asarray(pts, float)
    if len(pts) < 2:
        return None
    try:
        pm = ex.context(pattern).pmap
        dist, _ = probe or probe_past_end(pm, pts[-1], pts[-2])
        if dist is not None:
            return None       # the map fails past the end: not this kind of end
        pmap = _accurate(ex, pattern)
        stride, first = _timed_before_end(ex, pmap, pts, budget)
        if cross_timed(first) is not None:
            return None       # a footfall change: crossing_result's
        P = np.asarray(first.points, float)
        e = (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2])
        past = [i for i in range(len(P)) if float(np.dot(P[i, :stride.dim] - pts[-1], e)) > 0]
        if not past or len(P) < past[0] + THROUGH_POINTS:
            return None
        i0 = past[0]
        # the timed branch passes the end itself (not a parallel curve)
        if not _segment_distance(P[:, :stride.dim], pts[-1]) <= REJOIN_TOL:
            return None
        for i in range(i0, i0 + THROUGH_POINTS):
            zi = P[i, :stride.dim]
            if not float(np.max(np.abs(pm.image(zi) - zi))) <= MAX_RESIDUAL:
                return None
        piece = replace(first, points=P[max(i0 - 1, 0):], period_doublings=[
            replace(pd, index=pd.index - max(i0 - 1, 0)) for pd in first.period_doublings if pd.index >= i0 - 1])
        u0 = P[i0]
        start = (stride.as_dict(u0), stride.energy(u0), stride.speed(u0))
        through = through_pieces([(piece, None)])
    except FAILURES:
        return None
    return GrazeResult(np.asarray(u0, float), THROUGH_KIND, "simultaneous all along (the map only piecewise smooth "
                       "across the branch, M26", _ties(stride, P), start, through, np.asarray(u0, float))


#: the bifurcation kind joining an event-driven branch to the timed branch
#: that holds its gaits past a probe that left it (M39): the gait goes on through the end
HELD_PROBE_KIND = THROUGH_KIND
#: the ``found_by`` of that bifurcation, and what tells the result apart from M26's
HELD_PROBE = "the timed continuation past a probe that left the branch, the pattern's map holding it (M39)"


def held_past_probe(ex, pattern: str, pts: np.ndarray, budget: int, probe=None) -> GrazeResult | None:
    """Past a numerical end of an event-driven branch of ``pattern`` (its
    points ``pts``, rows) where M24's probe along the secant of the last two
    points fails by the pattern's section (a broken footfall sequence, at
    ``dist`` past the end) and the timed continuation from KINK_BACK back
    (the footfall schedule the map fires there) reaches the end with no
    footfall change (docs/models.md M39): that continuation followed on from
    its first point past the end with the stage's budget
    (:func:`~gaitatlas.gaits.timed.follow_through`), where the pattern's own
    map (rtol 1e-12) holds each of its gaits from there to the first one
    farther than ``dist`` from the end as its fixed point (residual ≤
    MAX_RESIDUAL) firing the continuation's schedule (times to 1e-6): the
    probe's failure is the secant's, which leaves the branch where the map
    is very sensitive, not the gait's. A :class:`GrazeResult` of kind
    HELD_PROBE_KIND (``what`` HELD_PROBE; ``turned``: the probe's distance,
    how far the map holds the gaits and the failing secant point's distance
    to the timed branch, as repr strings), its pieces the branch beyond, whose end M33/M34
    name (:func:`_timed_end`); else None. Depends on the branch alone (a
    worker process may compute it)."""
    pts = np.asarray(pts, float)
    if len(pts) < 2:
        return None
    try:
        dist, outcome = probe or probe_past_end(ex.context(pattern).pmap, pts[-1], pts[-2])
        if dist is None or not outcome.section_code:
            return None       # no failure (M26's), or the model's (a fall: physical)
        pmap = _accurate(ex, pattern)
        stride, first = _timed_before_end(ex, pmap, pts, budget)
        if cross_timed(first) is not None:
            return None       # a footfall change: crossing_result's
        d = stride.dim
        end = pts[-1]
        e = (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2])
        P = np.asarray(first.points, float)
        past = [i for i in range(1, len(P)) if float(np.dot(P[i, :d] - end, e)) > 0]
        # the timed branch passes the end itself (not a parallel curve)
        if not past or not _segment_distance(P[:, :d], end) <= REJOIN_TOL:
            return None
        i0 = past[0]
        pieces = follow_through(stride, P[i0], P[i0] - P[i0 - 1], max_crossings=FOLLOW_CROSSINGS,
                                **_limits(ex, budget))
        Q = np.asarray(pieces[0][0].points, float)
        beyond = [i for i in range(len(Q)) if np.linalg.norm(Q[i, :d] - end) > dist]
        if len(Q) < 2 or not beyond:
            return None
        names = tuple(stride.schedule.names)
        for u in Q[:beyond[0] + 1]:
            z = u[:d]
            r = pmap(z)
            if not r.outcome.ok or not np.linalg.norm(r.z - z) <= MAX_RESIDUAL:
                return None
            sched = footfall_schedule(pmap, z, EventSchedule.from_map(pmap, z))
            if tuple(sched.names) != names or not np.allclose(sched.times, u[d:], rtol=0, atol=1e-6):
                return None
        held = float(np.linalg.norm(Q[beyond[0], :d] - end))
        off = _segment_distance(np.vstack([P[:i0, :d], Q[:, :d]]), end + dist * e)
        u0 = Q[0]
        start = (stride.as_dict(u0), stride.energy(u0), stride.speed(u0))
        through = through_pieces(pieces)
    except FAILURES:
        return None
    return GrazeResult(np.asarray(Q[min(2, len(Q) - 1)], float), HELD_PROBE_KIND, HELD_PROBE,
                       [repr(float(dist)), repr(held), repr(off)], start, through, np.asarray(u0, float), True)


# -- a landing graze past a numerical end (docs/models.md M38) ------------------------
#: the located graze's width in the branch parameter (arc length along the
#: secant of the two timed points that bracket it, units of u)
GRAZE_XTOL = 1e-9
#: the shooting residual (max-norm) of the gaits solved on that secant
GRAZE_TOL = 1e-11


def guard_rate(stride: TimedStride, u, i: int) -> float:
    """The time derivative of scheduled event ``i``'s guard at its time along
    the timed gait u (the flow before the event): the shooting Jacobian's
    entry ∂g_i/∂t_i, exact where the model's Jacobians are (M38)."""
    return float(stride.jacobian(np.asarray(u, float))[stride.dim + i, stride.dim + i])


def _gait_on_secant(stride: TimedStride, u1, d, s: float) -> np.ndarray:
    """The timed gait with d·(u − u1) = s (``d`` a unit direction): Newton on
    the shooting equations and that condition from u1 + s d, to GRAZE_TOL;
    EvaluationFailure where it does not converge (M38)."""
    u1 = np.asarray(u1, float)
    u = u1 + s * d
    for _ in range(20):
        r = stride.residual(u)
        c = float(d @ (u - u1) - s)
        if np.max(np.abs(r)) <= GRAZE_TOL and abs(c) <= GRAZE_TOL:
            return u
        A = np.vstack([stride.jacobian(u), d[None]])
        u = u - np.linalg.lstsq(A, np.concatenate([r, [c]]), rcond=None)[0]
    raise EvaluationFailure(f"no timed gait to {GRAZE_TOL:g} on the secant at {s:.3e}")


def locate_graze(stride: TimedStride, ua, ub, i: int) -> np.ndarray:
    """The timed gait between ``ua`` and ``ub`` (points of a timed branch on
    either side of the zero of event ``i``'s guard rate, :func:`guard_rate`)
    where that rate is zero: the event's guard reaches zero tangentially (a
    graze). Regula falsi (Illinois) on the rate along the secant of the two
    points, each gait solved on it (:func:`_gait_on_secant`), to GRAZE_XTOL
    in arc length (M38)."""
    ua, ub = np.asarray(ua, float), np.asarray(ub, float)
    n = float(np.linalg.norm(ub - ua))
    d = (ub - ua) / n
    lo, hi = 0.0, n
    flo, fhi = guard_rate(stride, ua, i), guard_rate(stride, ub, i)
    if not flo * fhi < 0:
        raise EvaluationFailure("the guard's rate does not change sign between the points")
    best, side = ua, 0
    for _ in range(100):
        s = hi - fhi * (hi - lo) / (fhi - flo)
        s = min(max(s, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
        best = _gait_on_secant(stride, ua, d, s)
        f = guard_rate(stride, best, i)
        if f == 0 or hi - lo <= GRAZE_XTOL:
            break
        if f * flo > 0:
            lo, flo = s, f
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = s, f
            if side == 1:
                flo *= 0.5
            side = 1
        if hi - lo <= GRAZE_XTOL:
            s = hi - fhi * (hi - lo) / (fhi - flo)
            best = _gait_on_secant(stride, ua, d, s)
            break
    return best


def graze_past_end(ex, pattern: str, pts: np.ndarray, budget: int) -> GrazeResult | None:
    """Past a numerical end of an event-driven branch of ``pattern`` (its
    points ``pts``, rows) that the corrector stopped short of a landing graze
    (docs/models.md M38): the timed continuation from the branch's last point
    KINK_BACK back (:func:`_timed_before_end`) runs on past the end with no
    footfall change, and farther than PROBE_REACH … within HELD_REACH a
    scheduled event's guard rate (:func:`guard_rate`) changes sign: the event
    reached against its firing direction from there on (a landing from
    below). Where the pattern's own map holds the piece's gaits from the one
    nearest the end to the last one before the sign change
    (:func:`held_past_end`), the graze is located on the piece
    (:func:`locate_graze`) and the timed branch is followed on from it
    through its footfall changes: a :class:`GrazeResult` of kind
    ``landing_graze``, ``held``, its first piece the held stretch (the end to
    the graze), the rest the branch beyond; else None. Depends on the branch
    alone (a worker process may compute it)."""
    pts = np.asarray(pts, float)
    if len(pts) < 2:
        return None
    try:
        pmap = _accurate(ex, pattern)
        stride, first = _timed_before_end(ex, pmap, pts, budget)
        if cross_timed(first) is not None:
            return None       # a footfall change: crossing_result's
        P = np.asarray(first.points, float)
        d = stride.dim
        dist = np.linalg.norm(P[:, :d] - pts[-1], axis=1)
        j = int(np.argmin(dist))
        rates = [[guard_rate(stride, u, i) for i in range(stride.m)] for u in P[j:]]
        # the first sign change of a guard rate past the end
        hit = next(((k, i) for k in range(len(rates) - 1) for i in range(stride.m)
                    if rates[k][i] * rates[k + 1][i] < 0), None)
        if hit is None:
            return None
        k, i = j + hit[0], hit[1]
        if not dist[k] <= HELD_REACH or k == j:
            return None
        held = held_past_end(pmap, replace(first, points=P[:k + 1]), pts[-1])
        if held is None:
            return None
        ug = locate_graze(stride, P[k], P[k + 1], i)
        if not stride.check(ug).ok:
            return None
        # (the graze itself is the bifurcation's, not a point of either
        # branch: there the event time does not follow the state, and the
        # monodromy, whose largest multiplier grows like the rate's inverse, is not defined)
        past = replace(first, points=P[held:k + 1], period_doublings=[
            replace(pd, index=pd.index - held) for pd in first.period_doublings if held <= pd.index <= k],
            stop_reason=f"a landing graze ({stride.schedule.names[i]}'s guard turns at zero)", ended_by=None,
            rejected=None)
        t = np.linalg.svd(stride.jacobian(ug))[2][-1]
        if float(np.dot(t, P[k + 1] - ug)) < 0:
            t = -t
        rest = follow_through(stride, ug, t, max_crossings=FOLLOW_CROSSINGS, **_limits(ex, budget))
        rest[0] = (_from_point(rest[0][0], 1), rest[0][1])
        through = through_pieces([(past, None)] + rest)
        start = (stride.as_dict(ug), stride.energy(ug), stride.speed(ug))
    except FAILURES:
        return None
    if len(through.pieces) < 2 or len(through.records[1]) < 2:
        return None
    return GrazeResult(np.asarray(ug, float), "landing_graze", "turns at zero (a landing graze past the end, M38",
                       [stride.schedule.names[i]], start, through, np.asarray(ug, float), True)


def end_result(ex, pattern: str, pts: np.ndarray, budget: int) -> GrazeResult | None:
    """:func:`graze_result` past a branch's numerical end, else
    :func:`crossing_result` (M24), else :func:`through_result` (M26), else
    :func:`held_past_probe` (M39), else :func:`graze_past_end` (M38); the middle three share one probe of the map
    past the end (``probe``: probe_past_end's pair)."""
    res = graze_result(ex, pattern, pts, budget)
    if res is not None or len(pts) < 2:
        return res or None
    pts = np.asarray(pts, float)
    try:
        probe = probe_past_end(ex.context(pattern).pmap, pts[-1], pts[-2])
    except FAILURES:
        probe = None
    return (crossing_result(ex, pattern, pts, budget, probe) or through_result(ex, pattern, pts, budget, probe)
            or held_past_probe(ex, pattern, pts, budget, probe) or graze_past_end(ex, pattern, pts, budget))


def _own_mirror(ex, pattern: str):
    """The first symmetry of ``pattern``'s map onto itself (M16), or None (where a
    map has several, a later piece's may not be the first piece's: open)."""
    return next(iter(own_symmetries(ex, pattern)), None)


def image_through(ex, through: TimedPieces, sym) -> TimedPieces:
    """The mirror images (docs/models.md M16) of a timed branch's pieces:
    the first piece's under ``sym`` (a symmetry of its pattern's map onto
    itself), each later one's under its own pattern's own mirror; the
    points, the rejected points, the located ends and footfall changes and
    the period doublings mapped (each a gait of the mirrored stride,
    :meth:`~gaitatlas.gaits.timed.TimedStride.image`), the event names
    relabelled, the records made afresh at the images (each one's
    periodicity residual checks it). A piece whose pattern has no own
    mirror: EvaluationFailure (the branch is followed instead)."""
    syms, strides = [], []
    for k, (br, cr) in enumerate(through.pieces):
        sk = sym if k == 0 else _own_mirror(ex, br.stride.pmap.pattern.name)
        if sk is None:
            raise EvaluationFailure("a timed piece whose pattern has no mirror image")
        syms.append(sk)
        strides.append(br.stride.image(sk))
    pieces, ends = [], []
    for k, (br, cr) in enumerate(through.pieces):
        sk, old, st = syms[k], br.stride, strides[k]

        def f(u, old=old, sk=sk):
            return None if u is None else old.image_point(sk, u)

        pts = np.array([f(u) for u in br.points]) if len(br.points) else br.points
        pds = [TimedPD(f(pd.u), pd.multipliers, st.speed(f(pd.u)), pd.index) for pd in br.period_doublings]
        ended = None if br.ended_by is None else replace(br.ended_by, reason=relabel_events(br.ended_by.reason, sk))
        nb = replace(br, stride=st, points=pts, stop_reason=relabel_events(br.stop_reason, sk), ended_by=ended,
                     rejected=f(br.rejected), period_doublings=pds)
        ncr = None
        if cr is not None:
            if k + 1 < len(strides):
                s2, nst = syms[k + 1], strides[k + 1]
            else:
                s2 = _own_mirror(ex, cr.stride.pmap.pattern.name)
                if s2 is None:
                    raise EvaluationFailure("a timed crossing whose pattern has no mirror image")
                nst = cr.stride.image(s2)

            def g(u, s2=s2):
                return None if u is None else cr.stride.image_point(s2, u)

            at = None if cr.at is None else (g(cr.at) if cr.change == "vanished" else f(cr.at))
            ncr = replace(cr, stride=nst, u=g(cr.u), tangent=g(cr.tangent), events=[sk.event(e) for e in cr.events],
                          at=at)
        pieces.append((nb, ncr))
        ends.append(f(through.ends[k]))
    return TimedPieces(pieces, ends, [piece_records(br) for br, _ in pieces])


def image_graze(ex, res: GrazeResult | None, sym) -> GrazeResult | None:
    """The mirror image of :func:`graze_result` ``res`` under ``sym`` (its pieces: :func:`image_through`)."""
    if res is None:
        return None
    st = res.through.pieces[0][0].stride if res.through is not None and res.through.pieces else None
    if st is None or res.u0 is None:
        raise EvaluationFailure("nothing to map")
    img = st.image(sym)
    u0 = st.image_point(sym, res.u0)
    through = image_through(ex, res.through, sym)
    return GrazeResult(st.image_point(sym, res.probe), res.kind, res.what, [relabel_events(t, sym) for t in res.turned],
                       (img.as_dict(u0), img.energy(u0), img.speed(u0)), through, u0, res.held)


def _store_graze(ex, b, res: GrazeResult | None, stored: dict, note: str = "") -> None:
    """Store :func:`graze_result` ``res`` past event-driven branch ``b``."""
    if res is None or _near_stored(stored, ex.model.timed_pattern_name(b.pattern), res.probe,
                                   ex.opt.duplicate_tol):
        return
    if res.kind == "pair_not_born":
        _store_unborn(ex, b, res)
        return
    if res.through is None:
        return
    kind, what, turned = res.kind, res.what, res.turned
    if kind == "footfall_change":
        (_store_held_crossing if res.held else _store_end_crossing)(ex, b, res, stored, note)
        return
    if kind == HELD_PROBE_KIND and what == HELD_PROBE:
        _store_held_past_probe(ex, b, res, stored, note)
        return
    if kind == THROUGH_KIND:
        _store_through_end(ex, b, res, stored, note)
        return
    if kind == "landing_graze" and res.held:
        _store_graze_past_end(ex, b, res, stored, note)
        return
    ids = _store_through(ex, res.through, f"past the {kind.replace('_', ' ')} of branch {b.id}{note}", stored,
                         (b.id,))
    if not ids:
        return
    state, energy, speed = res.start
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        kind, ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], ids[0], 0.0, None,
        detail={"events": turned, "from_pattern": b.pattern}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, ids[0], "start")
    ex.atlas.append_stop_reason(b.id, f"; there {', '.join(turned)} {what} {bif}): "
                                      f"continued with event times as unknowns as branch {ids[0]}")


def _store_end_crossing(ex, b, res: GrazeResult, stored: dict, note: str = "") -> None:
    """Store :func:`crossing_result` ``res`` past event-driven branch ``b``'s
    numerical end (M24): its pieces past the located footfall change (the
    first piece runs along ``b``), joined to ``b`` by a ``footfall_change``
    bifurcation there; where the branch beyond (its third point) lies on a
    stored branch (closer than REJOIN_TOL in the section state, not ``b``) that
    one is connected instead."""
    pieces = res.through.pieces
    cr = pieces[0][1]
    st0, st1 = pieces[0][0].stride, pieces[1][0].stride
    beyond = pieces[1][0].points
    u = np.asarray(beyond[min(2, len(beyond) - 1)], float)
    # the branch beyond is one stored already (another end at the same footfall
    # change, e.g. two branches that meet at a kink, or a timed branch of this stage)
    met = next((bid for bid, idx, pts in _polylines(ex, st1, (b.id,)) if _segment_distance(pts, u[idx]) < REJOIN_TOL),
               None)
    if met is not None:
        ids = [met]
    else:
        rest = TimedPieces(pieces[1:], res.through.ends[1:], res.through.records[1:])
        ids = _store_through(ex, rest, f"past the footfall change at the end of branch {b.id}{note}", stored,
                             (b.id,))
    if not ids:
        return
    state, energy, speed = res.start
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        "footfall_change", ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], b.id,
        float(b.n_points - 1), None,
        detail={"events": list(cr.events), "from_pattern": b.pattern,
                "to_pattern": ex.model.timed_pattern_name(st1.pmap.pattern.name),
                "before": list(st0.schedule.names), "after": list(st1.schedule.names),
                "found_by": "the timed continuation of a numerical end (M24)"}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, ids[0], "on" if met is not None else "start")
    ex.atlas.append_stop_reason(b.id, f"; goes on past a footfall change ({_what(cr)}) at its end with event "
                                      f"times as unknowns as branch {ids[0]}{' (stored before)' if met else ''} "
                                      f"(M24, bifurcation {bif})")


def _stage_budget(ex) -> int:
    """The stage's per-branch point budget (as :func:`timed_stage` reckons it)."""
    scale = max(1.0, ex.opt.ds_max / TIMED_DS_MAX)
    return max(3, min(int(round(ex.opt.max_points_per_branch * scale)), ex.opt.max_points - ex.atlas.n_points()))


def _store_through_end(ex, b, res: GrazeResult, stored: dict, note: str = "") -> None:
    """Store :func:`through_result` ``res`` past event-driven branch ``b``'s
    numerical end (M26): where a stored branch (not ``b``; an event-driven one
    of a compatible pattern, the same gaits in another reading, or a timed
    one) holds the timed continuation's points on both sides of the end
    (each closer than REJOIN_TOL to its polyline) that one is the branch
    beyond; else the timed continuation followed on from the end with the
    stage's budget (:func:`~gaitatlas.gaits.timed.follow_through`) is stored.
    Joined to ``b`` by a THROUGH_KIND bifurcation at the first point past the end."""
    piece = res.through.pieces[0][0]
    st = piece.stride
    near = np.asarray(piece.points[:1 + THROUGH_POINTS], float)
    met = next((bid for bid, idx, pts in _polylines(ex, st, (b.id,))
                if max(_segment_distance(pts, u[idx]) for u in near) < REJOIN_TOL), None)
    if met is not None:
        ids = [met]
    else:
        P = np.asarray(piece.points, float)
        t = (P[2] - P[1]) / np.linalg.norm(P[2] - P[1])
        try:
            through = through_pieces(follow_through(st, P[1], t, max_crossings=FOLLOW_CROSSINGS,
                                                    **_limits(ex, _stage_budget(ex))))
        except FAILURES:
            return
        ids = _store_through(ex, through, f"past the numerical end of branch {b.id}{note} (M26)", stored, (b.id,))
    if not ids:
        return
    state, energy, speed = res.start
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        THROUGH_KIND, ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], b.id,
        float(b.n_points - 1), None,
        detail={"simultaneous": list(res.turned), "from_pattern": b.pattern, "schedule": list(st.schedule.names),
                "beyond": ids[0], "stored_before": met is not None,
                "found_by": "the timed continuation of a numerical end, no footfall change (M26)"}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, ids[0], "on" if met is not None else "start")
    ties = "; ".join(res.turned) or "no events tied"
    ex.atlas.append_stop_reason(b.id, f"; the gait goes on past the end (the timed continuation passes it with the "
                                      f"same footfalls, {ties}: a fixed point of the map) as branch {ids[0]}"
                                      f"{' (stored before)' if met is not None else ''} (M26, bifurcation {bif})")


def _store_held_past_probe(ex, b, res: GrazeResult, stored: dict, note: str = "") -> None:
    """Store :func:`held_past_probe` ``res`` past event-driven branch ``b``'s
    numerical end (M39): its pieces, the timed branch from the first timed
    gait past the end on (or, where it rejoins a stored branch, up to there:
    :func:`_store_through`), joined to ``b`` by a HELD_PROBE_KIND
    bifurcation at that first gait; ``b``'s stop reason says it goes on as
    that branch."""
    dist, held, off = map(float, res.turned)
    ids = _store_through(ex, res.through, f"past the end of branch {b.id}{note}, where its probe along the secant "
                         f"left the branch: the pattern's map holds these gaits to 1e-9 with the same events past "
                         f"the probe's failure (M39)", stored, (b.id,))
    if not ids:
        return
    st = res.through.pieces[0][0].stride
    state, energy, speed = res.start
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        HELD_PROBE_KIND, ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], b.id,
        float(b.n_points - 1), None,
        detail={"from_pattern": b.pattern, "schedule": list(st.schedule.names), "beyond": ids[0],
                "probe_failed_at": dist, "held_to": held, "probe_off_branch": off,
                "found_by": HELD_PROBE}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, ids[0], "start")
    ex.atlas.append_stop_reason(b.id, f"; the probe's failure is its secant's, not the gait's (its failing point "
                                      f"{off:.1e} off the timed branch): the gait goes on past the end, the pattern's "
                                      f"map holding the timed continuation's gaits with the same footfalls to "
                                      f"{held:.2e} past the last point, as branch {ids[0]} (M39, bifurcation {bif})")


#: the head of the stop reason of a branch whose end :func:`unborn_pair` explains
UNBORN = "a pair of events is not born"


def _store_unborn(ex, b, res: GrazeResult) -> None:
    """The stop reason of event-driven branch ``b`` whose end
    :func:`unborn_pair` explains (``res``): its head the physical reason,
    the earlier reason kept in it (docs/models.md M27)."""
    old = b.stop_reason or ""
    if old.startswith(UNBORN):
        return
    ex.atlas.set_stop_reason(b.id, f"{UNBORN}: {res.what}; was: {old}")


def _store_held_crossing(ex, b, res: GrazeResult, stored: dict, note: str = "") -> None:
    """Store :func:`crossing_result` ``res`` whose first piece runs on past
    event-driven branch ``b``'s numerical end to the footfall change, the
    pattern's own map holding its gaits (:func:`held_past_end`, M27): that
    piece from the end to the change, the branch beyond (or the stored one
    it lies on, as :func:`_store_end_crossing`), joined by a
    ``footfall_change`` bifurcation that ``b`` and the piece are on."""
    pieces = res.through.pieces
    first, cr = pieces[0]
    st0, st1 = first.stride, pieces[1][0].stride
    got = _store_piece(ex, replace(first, stop_reason=f"a footfall change ({_what(cr)})"),
                       f"past the end of branch {b.id}{note}, where its corrector stopped: the pattern's map "
                       f"holds these gaits to 1e-9 with the same events (M27)", stored, res.through.records[0])
    if got is None:
        return
    sid, recs = got
    ex.ctx.setdefault(("timed polylines", st0.pmap.pattern.name), []).append(
        (sid, np.asarray(first.points[:len(recs)], float)[:, :st0.dim]))
    beyond = pieces[1][0].points
    u = np.asarray(beyond[min(2, len(beyond) - 1)], float)
    met = next((bid for bid, idx, pts in _polylines(ex, st1, (b.id, sid))
                if _segment_distance(pts, u[idx]) < REJOIN_TOL), None)
    if met is not None:
        ids = [met]
    else:
        rest = TimedPieces(pieces[1:], res.through.ends[1:], res.through.records[1:])
        ids = _store_through(ex, rest, f"past the footfall change past the end of branch {b.id}{note}", stored,
                             (b.id, sid))
    if not ids:
        return
    state, energy, speed = res.start
    past = float(np.linalg.norm(np.asarray(res.u0, float)[:st0.dim] - np.asarray(first.points[0], float)[:st0.dim]))
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        "footfall_change", ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], sid,
        float(len(recs) - 1), None,
        detail={"events": list(cr.events), "from_pattern": b.pattern,
                "to_pattern": ex.model.timed_pattern_name(st1.pmap.pattern.name),
                "before": list(st0.schedule.names), "after": list(st1.schedule.names),
                "past_end": past, "held_by": sid,
                "found_by": "the timed continuation of a numerical end, the pattern's map holding it (M27)"}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, sid, "on")
    ex.atlas.connect(bif, ids[0], "on" if met is not None else "start")
    ex.atlas.append_stop_reason(sid, f"; goes on past a footfall change ({_what(cr)}) as branch {ids[0]}"
                                     f"{' (stored before)' if met else ''} (bifurcation {bif})")
    ex.atlas.append_stop_reason(b.id, f"; the corrector's end, not the gait's: the pattern's map holds the timed "
                                      f"continuation's gaits past it (branch {sid}) to a footfall change "
                                      f"({_what(cr)}) {past:.2e} past the last point, where it goes on past a "
                                      f"footfall change with event times as unknowns as branch {ids[0]}"
                                      f"{' (stored before)' if met else ''} (M27, bifurcation {bif})")


def _store_graze_past_end(ex, b, res: GrazeResult, stored: dict, note: str = "") -> None:
    """Store :func:`graze_past_end` ``res`` past event-driven branch ``b``'s
    numerical end (docs/models.md M38): the held stretch from the end to the
    graze (a timed branch, as M27's), the timed branch past the landing graze
    and its footfall changes (:func:`_store_through`), joined by a
    ``landing_graze`` bifurcation at the located graze that ``b`` and the
    stretch are on and the branch beyond starts at."""
    pieces = res.through.pieces
    first = pieces[0][0]
    st = first.stride
    got = _store_piece(ex, first, f"past the end of branch {b.id}{note}, where its corrector stopped: the pattern's "
                                  f"map holds these gaits to 1e-9 with the same events (M27, M38)", stored,
                       res.through.records[0])
    if got is None:
        return
    sid, recs = got
    ex.ctx.setdefault(("timed polylines", st.pmap.pattern.name), []).append(
        (sid, np.asarray(first.points[:len(recs)], float)[:, :st.dim]))
    rest = TimedPieces(pieces[1:], res.through.ends[1:], res.through.records[1:])
    ids = _store_through(ex, rest, f"past the landing graze of branch {b.id}{note}", stored, (b.id, sid))
    if not ids:
        return
    state, energy, speed = res.start
    ug = np.asarray(res.u0, float)
    # (from the branch's last point, in the section coordinates)
    z_end = np.array([float(v) for v in ex.atlas.points(b.id)[-1]["state"].values()])
    past = float(np.linalg.norm(ug[:st.dim] - z_end))
    bif = ex.atlas.add_bifurcation(BifurcationRecord(
        "landing_graze", ex.model.timed_pattern_name(b.pattern), state, energy, speed, [], [], ids[0], 0.0, None,
        detail={"events": list(res.turned), "from_pattern": b.pattern, "past_end": past, "held_by": sid,
                "found_by": "the timed continuation of a numerical end, a guard's rate changing sign (M38)"}))
    ex.atlas.connect(bif, b.id, "on")
    ex.atlas.connect(bif, sid, "on")
    ex.atlas.connect(bif, ids[0], "start")
    turned = ", ".join(res.turned)
    ex.atlas.append_stop_reason(sid, f"; continued with event times as unknowns past it as branch {ids[0]} "
                                     f"(bifurcation {bif})")
    ex.atlas.append_stop_reason(b.id, f"; the corrector's end, not the gait's: the pattern's map holds the timed "
                                      f"continuation's gaits past it (branch {sid}) to where {turned} turns at zero "
                                      f"(a landing graze, bifurcation {bif}, {past:.2e} past the last point): "
                                      f"continued with event times as unknowns as branch {ids[0]} (M38)")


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


@dataclass
class StartResult:
    """The atlas-free work on one of the model's timed starts
    (:func:`start_result`): the timed pattern, the converged start (the
    writer's duplicate test) and the pieces through it, or the reason it failed."""

    pattern: str
    u: np.ndarray | None = None
    through: TimedPieces | None = None
    failed: str | None = None


def start_result(ex, pattern: str, state: dict, budget: int) -> StartResult:
    """The whole timed branch through the model's timed start ``state`` of
    ``pattern`` (module docstring). Depends on the start alone (a worker
    process may compute it)."""
    pmap = _accurate(ex, pattern)
    tp = ex.model.timed_pattern_name(pattern)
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
        # the whole branch through the start as one: to one of its ends (one
        # the rule or a limit ends, not a footfall change, if there is one),
        # and from there back through the start and on past its changes
        ends = []
        for sign in (1.0, -1.0):
            br = follow_timed(stride, sol.u, sign * t, **_limits(ex, budget))
            if len(br.points) >= 2:
                ends.append((br.ended_by is not None and bool(br.ended_by.swapped), sign, br.points))
        if not ends:
            return StartResult(tp, np.asarray(sol.u, float))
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
        return StartResult(tp, np.asarray(sol.u, float), through_pieces(pieces))
    except FAILURES as exc:
        return StartResult(tp, failed=str(exc))


def _store_start(ex, state: dict, res: StartResult, stored: dict, note: str = "") -> None:
    """Store :func:`start_result` ``res`` (of the model's timed start ``state``)."""
    failed = res.failed
    if failed is None and res.u is not None and _near_stored(stored, res.pattern, res.u, ex.opt.duplicate_tol):
        return
    if failed is None and res.through is not None:
        try:
            _store_through(ex, res.through, f"through the model's timed start{note}", stored)
        except FAILURES as exc:
            failed = str(exc)
    if failed is not None:
        note = f"the timed branch through the model's start failed: {failed}"
        u = np.array([float(v) for v in state.values()])
        ex.atlas.add_task(res.pattern, None, u, np.zeros_like(u), note=note, status="failed")
        ex.report(note)


def _from_start(ex, pattern: str, state: dict, budget: int, stored: dict) -> None:
    """The model's timed start ``state`` of ``pattern``, computed and stored here."""
    _store_start(ex, state, start_result(ex, pattern, state, budget), stored)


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


def image_start(ex, res: StartResult, sym) -> StartResult:
    """The mirror image of :func:`start_result` ``res`` under ``sym``
    (EvaluationFailure where there is nothing to map: the start is followed)."""
    if res.failed is not None or res.u is None or res.through is None or not res.through.pieces:
        raise EvaluationFailure("nothing to map")
    st = res.through.pieces[0][0].stride
    # (the first piece's stride is the start's: u is one of its gaits)
    return StartResult(res.pattern, st.image_point(sym, res.u), image_through(ex, res.through, sym))


def compute_job(ex, job, budget: int):
    """The atlas-free work of one job of the stage: ``(what, pattern, data,
    images)`` with ``what`` "graze" (``data`` an event-driven branch's
    points, :func:`graze_result`), "end" (those of a branch that ends in a
    numerical failure, :func:`end_result`, M24) or "start" (``data`` a timed start's state,
    :func:`start_result`), and ``images`` the symmetries (M16) whose images
    of it are jobs too (:func:`_pair_images`): (its result, the images'
    results in order), each image mapped from the result (:func:`image_graze`,
    :func:`image_start`) or, where that fails, computed as any other job
    (``data`` mapped)."""
    what, pattern, data, images = job
    compute = {"graze": graze_result, "end": end_result}.get(what, start_result)
    res = compute(ex, pattern, data, budget)
    out = []
    for sym, own in images:
        try:
            out.append((image_start if what == "start" else image_graze)(ex, res, sym))
        except FAILURES:
            out.append(compute(ex, pattern, own, budget))
    if getattr(ex, "atlas", None) is None:   # (in a worker: the writer's probes of the ends too)
        return with_end_reasons(res), [with_end_reasons(r) for r in out]
    return res, out


def _branch_image(ex, pattern: str, pts: np.ndarray, earlier: list):
    """(index in ``earlier``, S): the first of the ``earlier`` (pattern,
    points) that ``pts`` (an event-driven branch of ``pattern``) is the
    image of, S z' = z point by point to 1e-12 for a symmetry S of
    ``pattern``'s map onto itself (M16), or None."""
    syms = own_symmetries(ex, pattern)
    for i, (pat, other) in enumerate(earlier):
        if pat != pattern or other.shape != pts.shape:
            continue
        for q in syms:
            if np.allclose(q.matrix @ other.T, pts.T, rtol=0, atol=1e-12):
                return i, q
    return None


def _start_image(ex, pattern: str, state: dict, earlier: list):
    """As :func:`_branch_image` for a timed start's state (the section
    coordinates mapped, each event time that of the relabelled event)."""
    syms = own_symmetries(ex, pattern)
    keys = list(ex.context(pattern).pmap.keys)
    z = np.array([state.get(k, np.nan) for k in keys], float)
    for i, (pat, other) in enumerate(earlier):
        if pat != pattern or set(other) != set(state):
            continue
        zo = np.array([other.get(k, np.nan) for k in keys], float)
        for q in syms:
            if not np.allclose(q(zo), z, rtol=0, atol=1e-12):
                continue
            times = [(k, v) for k, v in other.items() if k.startswith(TIME_KEY)]
            if all(abs(state.get(TIME_KEY + q.event(k[len(TIME_KEY):]), np.nan) - v) <= 1e-12 for k, v in times):
                return i, q
    return None


class _Jobs:
    """The results of the stage's ``jobs`` (:func:`compute_job`), asked for
    in order (:meth:`result`): computed here one by one as they are asked
    for, or on the explorer's worker pool (``ex.pool``), all submitted at
    once (docs/models.md M42); :meth:`skip` leaves jobs out (cancelled, or
    not computed)."""

    def __init__(self, ex, jobs: list, budget: int):
        self.ex, self.jobs, self.budget = ex, jobs, budget
        self.pool = getattr(ex, "pool", None)
        self.futs: dict = {}
        self.done: dict = {}
        self.skipped: set = set()
        if self.pool is not None:
            from .workers import _timed_job

            self.futs = {i: self.pool.submit(_timed_job, job, budget) for i, job in enumerate(jobs)}
            # (the next stage's jobs behind these: Explorer.after_timed_jobs)
            after, ex.after_timed_jobs = getattr(ex, "after_timed_jobs", None), None
            if after is not None:
                after()

    def result(self, k: int):
        if k in self.done:
            return self.done[k]
        if self.pool is None:
            self.done[k] = compute_job(self.ex, self.jobs[k], self.budget)
            return self.done[k]
        # (every job was submitted at once, in order: the jobs depend on nothing
        # stored, so the workers never wait for the writer while jobs are left, M42)
        self.done[k] = self.futs.pop(k).result()
        return self.done[k]

    def skip(self, ks) -> None:
        for k in ks:
            self.skipped.add(k)
            f = self.futs.pop(k, None)
            if f is not None:
                f.cancel()

    def close(self) -> None:
        self.skip(list(self.futs))


def timed_stage(ex) -> None:
    """The stage (module docstring); runs with ``options.scheduled`` once per
    atlas. Its branches and starts are computed on the explorer's worker pool
    if it has one (:func:`compute_job`: the work that depends on the branch
    or start alone) and stored here in order (the duplicate and rejoin
    tests against what is stored): the atlas is the same for any number of
    workers."""
    if not ex.opt.scheduled or ex.atlas.meta().get(DONE_FLAG) == "1":
        return
    layer = ex.model.gait_layer()
    # a timed branch's step bound is TIMED_DS_MAX, not the exploration's
    # ds_max: its per-branch budget is scaled by their ratio (the same arc length)
    scale = max(1.0, ex.opt.ds_max / TIMED_DS_MAX)
    budget = max(3, min(int(round(ex.opt.max_points_per_branch * scale)), ex.opt.max_points - ex.atlas.n_points()))
    stored: dict = {}
    grazes = [b for b in (list(ex.atlas.branch_records(tuple(layer.patterns))) if admits_grazes(ex.model) else ())
              if not (b.period != 1 or b.n_points < 3 or any(w in (b.stop_reason or "") for w in FINAL_ENDS))]
    # (the model's starts are not cut by the branch budget, like the in-place
    # starting families: a budget spent on the branches before does not leave
    # the model's own starts out, the biped's grounded running; nor a start
    # of a pattern that is not explored)
    starts = [(pattern, dict(state)) for pattern, state in ex.model.timed_starts(ex.params)
              if pattern in ex.opt.patterns]
    # the jobs (compute_job), one per branch or start that is not the mirror
    # image of an earlier one (M16); an image is mapped from its partner's
    # result in the partner's job. ``where``: per branch and start, (job, image
    # index or None)
    jobs: list = []
    where: list = []
    # a numerical end (M24) is a job of kind "end": a graze, else a footfall change at it (end_result)
    ends = [(b.pattern, np.array([list(p["state"].values()) for p in ex.atlas.points(b.id)]),
             "end" if numerical_end(b.stop_reason) else "graze") for b in grazes]
    for items in (ends, [(pattern, state, "start") for pattern, state in starts]):
        bases: list = []       # (pattern, data, job) of this kind's jobs
        for pattern, data, what in items:
            found = (_branch_image if what != "start" else _start_image)(
                ex, pattern, data, [x[:2] for x in bases if jobs[x[2]][0] == what])
            if found is not None:
                found = ([i for i, x in enumerate(bases) if jobs[x[2]][0] == what][found[0]], found[1])
            if found is not None:
                j, sym = bases[found[0]][2], found[1]
                jobs[j][3].append((sym, data))
                where.append((j, len(jobs[j][3]) - 1))
            else:
                bases.append((pattern, data, len(jobs)))
                jobs.append((what, pattern, data, []))
                where.append((len(jobs) - 1, None))
    results = _Jobs(ex, jobs, budget)

    def result(k):
        j, img = where[k]
        res, images = results.result(j)
        return res if img is None else images[img]

    try:
        with ex.atlas.transaction():
            for k, b in enumerate(grazes):
                if ex.atlas.n_branches(ex.opt.branch_budget or "stored") >= ex.opt.max_branches:
                    # (the graze jobs the branch budget leaves out are not computed)
                    results.skip([j for j in range(where[k][0], len(jobs)) if jobs[j][0] == "graze"])
                    break
                j, img = where[k]
                _store_graze(ex, b, result(k), stored, "" if img is None else
                             f" (the mirror image of the one past branch {grazes[where.index((j, None))].id})")
            for k, (pattern, state) in enumerate(starts):
                j, img = where[len(grazes) + k]
                _store_start(ex, state, result(len(grazes) + k), stored, "" if img is None else
                             " (the mirror image of the branch through an earlier start)")
            ex.atlas.set_meta(DONE_FLAG, "1")
    finally:
        results.close()
