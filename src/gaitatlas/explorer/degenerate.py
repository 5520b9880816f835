"""The explorer's degenerate-point stage (docs/models.md M37, M40; the biped's case §2 Decisions 25, 27).

At a special point of a branch in place (speed 0) the pattern's map may have
a +1 eigenspace of dimension > 1 beyond the trivial multiplier (the in-place
branch's own direction): more than one family leaves it, in directions of
that eigenspace the one-parameter branch switching (M9) does not pick, and
where events that are simultaneous at the point part (the map is only
piecewise smooth there), the event-driven map cannot follow them. The stage
works on the shooting equations with the event times as unknowns
(:class:`~gaitatlas.gaits.timed.TimedStride`), for every order of the events
tied at the point: the kernel of their Jacobian, less the in-place branch's
tangent, is scanned (a plane: ``SCAN_ANGLES`` directions, a first point
corrected on the hyperplane through the seed normal to it); each distinct
direction the corrector lands on whose first point no stored branch holds is
followed on past its footfall changes (:func:`~gaitatlas.gaits.timed.follow_through`)
and stored as the timed stage stores its branches, all of them joined to the
in-place branch by one ``branch_point`` bifurcation (``detail.degenerate``).
A family that is the mirror image (M16) of one already followed from the point
is stored as that one's image, not followed (M40).
A kernel of dimension > 2 beyond the tangent is reported, not scanned. Nothing
here knows a model.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from gaitatlas.atlas import BifurcationRecord
from gaitatlas.gaits.shooting import EventSchedule, solve_shooting
from gaitatlas.gaits.timed import TimedStride, follow_through, follow_timed

from .follow import own_symmetries
from .timed import FAILURES, _accurate, _limits, _stage_budget, _store_through, image_through, through_pieces

#: the atlas ``meta`` flag set when the stage is done
DONE_FLAG = "degenerate_done"
#: a multiplier within this of +1 counts in the +1 eigenspace
UNIT_TOL = 1e-5
#: events at the point closer in time than this are tied
TIE_TOL = 1e-7
#: singular values of the timed Jacobian below this (relative to the largest) span its kernel
KERNEL_TOL = 1e-6
#: the directions of the kernel plane tried (degrees)
SCAN_ANGLES = tuple(np.arange(0.0, 360.0, 22.5))
#: the seed's distance from the point (units of u) and the corrected first points' steps
SEED_STEP = 2e-3
#: two first points whose directions from the point differ by less than this (radians) are one
SAME_DIRECTION = 0.05
#: a found family whose PROBE_POINTS-th point (steps of PROBE_DS) comes this
#: close (section state) to a stored branch's polyline is that branch
ON_STORED = 1e-3
PROBE_POINTS, PROBE_DS = 12, 0.01


def _unit_count(mults) -> int:
    return sum(1 for m in mults if abs(complex(m[0], m[1]) - 1.0) < UNIT_TOL)


def degenerate_points(ex) -> list[dict]:
    """The stored bifurcations in place (speed 0) whose stored multipliers
    have at least three within UNIT_TOL of +1 (trivial, and two more)."""
    out = []
    for b in ex.atlas.bifurcations():
        if b.get("period", 1) != 1 or b["pattern"] not in ex.opt.patterns or b["speed"] is None:
            continue
        if abs(float(b["speed"])) > 1e-9 or _unit_count(b["multipliers"] or []) < 3:
            continue
        out.append(b)
    return out


def _orders(names, times):
    """Every schedule (names, times) with the tied events in each order."""
    groups: list[list[int]] = []
    for i in np.argsort(times, kind="stable"):
        if groups and abs(times[i] - times[groups[-1][-1]]) < TIE_TOL:
            groups[-1].append(int(i))
        else:
            groups.append([int(i)])
    for perm in itertools.product(*[itertools.permutations(g) for g in groups]):
        idx = [i for g in perm for i in g]
        yield tuple(names[i] for i in idx), np.array([times[i] for i in idx], float)


def _section_polylines(ex) -> list:
    out = []
    for br in ex.atlas.branch_records():
        pts = ex.atlas.points(br.id)
        if len(pts) < 2:
            continue
        out.append((tuple(pts[0]["state"]), np.array([list(p["state"].values()) for p in pts], float)))
    return out


def _on_stored(polylines, keys, z) -> bool:
    from .timed import _segment_distance

    for k, pts in polylines:
        if tuple(k[:len(keys)]) != tuple(keys):
            continue
        if _segment_distance(pts[:, :len(keys)], z) < ON_STORED:
            return True
    return False


def _from_point(pieces, u0):
    """``pieces`` with the degenerate point u0 (a gait of the first piece's
    stride, its tied events at one time) as the first one's first point: the
    branch starts where it leaves the in-place branch."""
    if not pieces:
        return pieces
    br, cr = pieces[0]
    br = replace(br, points=np.vstack([u0, br.points]),
                 period_doublings=[replace(pd, index=pd.index + 1) for pd in br.period_doublings])
    return [(br, cr)] + list(pieces[1:])


def directions_at(ex, pattern: str, state: dict) -> list[tuple[TimedStride, np.ndarray, np.ndarray, np.ndarray]]:
    """(stride, first point, tangent, the point's u in the stride) of each distinct family the scan finds
    at in-place point ``state`` of ``pattern`` (module docstring), the
    in-place branch's own direction left out."""
    pmap = _accurate(ex, pattern)
    z = pmap.vector(state)
    ev = EventSchedule.from_map(pmap, z)
    found: list = []
    for names, times in _orders(ev.names, np.asarray(ev.times, float)):
        kinds = tuple(pmap.spec.event_names.index(n) for n in names)
        st = TimedStride(pmap, EventSchedule(kinds, names, times))
        u = solve_shooting(st.problem, np.concatenate([z, times]), tol=1e-11).u
        _, s, vt = np.linalg.svd(st.jacobian(u))
        N = vt[np.concatenate([s, np.zeros(vt.shape[0] - s.size)]) < KERNEL_TOL * s[0]]
        # the in-place branch's own direction: the kernel vector along which the
        # energy changes (the other families leave the point at its energy)
        de = np.array([st.energy(u + 1e-6 * n) - st.energy(u) for n in N]) / 1e-6
        t_in = N.T @ de
        t_in /= np.linalg.norm(t_in)
        B = N - np.outer(N @ t_in, t_in)
        q, r = np.linalg.qr(B.T)
        basis = q[:, np.abs(np.diag(r)) > 1e-8].T
        if basis.shape[0] != 2:
            ex.report(f"degenerate point of {pattern} at E {st.energy(u):.6f}: kernel of dimension "
                      f"{basis.shape[0]} beyond the in-place tangent, not scanned")
            continue
        for th in np.radians(SCAN_ANGLES):
            d = np.cos(th) * basis[0] + np.sin(th) * basis[1]
            try:
                br = follow_timed(st, u + SEED_STEP * d, d, energy_max=ex.opt.energy_max,
                                  speed_max=ex.opt.speed_max, max_points=3, ds_max=SEED_STEP)
            except FAILURES:
                continue
            if len(br.points) < 2:
                continue
            w = br.points[-1] - u
            w = w / np.linalg.norm(w)
            if abs(w @ t_in) > 0.9:
                continue
            ws = w[:st.dim] / np.linalg.norm(w[:st.dim])
            if any(np.linalg.norm(f[3] - ws) < SAME_DIRECTION for f in found):
                continue
            found.append((st, br.points[0], br.points[-1] - br.points[0], ws, u))
    return [(st, p, t, u0) for st, p, t, _, u0 in found]


def _image_of(ex, pattern: str, st: TimedStride, ws, followed: list):
    """(partner, S): the first family in ``followed`` ((stride, section
    direction, pieces, ids) of the families already followed from this point)
    whose direction an own symmetry S of ``pattern``'s map (M16) takes to ``ws``
    (to SAME_DIRECTION) with its events relabelled to ``st``'s order, or None (M40)."""
    for f in followed:
        for q in own_symmetries(ex, pattern):
            if (np.linalg.norm(q.matrix @ f[1] - ws) < SAME_DIRECTION
                    and tuple(q.event(n) for n in f[0].schedule.names) == tuple(st.schedule.names)):
                return f, q
    return None


def point_directions(ex, pattern: str, state: dict) -> list | str:
    """The atlas-free scan at one degenerate point ``state`` of ``pattern``
    (:func:`directions_at`) and each direction's probe: ``[(stride, first
    point, tangent, u0, the probe's last section state or None, what failed
    or "")]``, or a str (why the directions were not found)."""
    try:
        dirs = directions_at(ex, pattern, state)
    except FAILURES as exc:
        return str(exc)
    out = []
    for st, p, t, u0 in dirs:
        try:
            probe = follow_timed(st, p, t, energy_max=ex.opt.energy_max, speed_max=ex.opt.speed_max,
                                 max_points=PROBE_POINTS, ds_max=PROBE_DS)
            out.append((st, p, t, u0, probe.points[-1][:st.dim], ""))
        except FAILURES as exc:
            out.append((st, p, t, u0, None, str(exc)))
    return out


def direction_pieces(ex, st, p, t, u0, budget: int):
    """One direction followed on past its footfall changes, with its records
    (:class:`~.timed.TimedPieces`) and "", or None and what failed."""
    try:
        pieces = follow_through(st, p, t, **_limits(ex, budget))
        return through_pieces(_from_point(pieces, u0)), ""
    except FAILURES as exc:
        return None, str(exc)


def _point_key(b: dict):
    return (b["pattern"], tuple(sorted(b["state"].items())))


def submit_points(ex) -> None:
    """The stage's scans on the explorer's worker pool, computed ahead
    (:func:`point_directions`; ``ex.ctx["degenerate jobs"]``, docs/models.md
    M42): they depend on the in-place branches alone, not on what the timed
    stage stores. Nothing without a pool, once the stage is done or when it
    would not run."""
    pool = getattr(ex, "pool", None)
    if pool is None or not ex.opt.scheduled or ex.atlas.meta().get(DONE_FLAG) == "1":
        return
    from .workers import _degenerate_point

    jobs = ex.ctx.setdefault("degenerate jobs", {})
    for b in degenerate_points(ex):
        if _point_key(b) not in jobs:
            jobs[_point_key(b)] = pool.submit(_degenerate_point, b["pattern"], dict(b["state"]))


def _direction(st, t):
    return t[:st.dim] / np.linalg.norm(t[:st.dim])


def _cancel_stored(follows: dict, found: dict, polylines) -> None:
    """Cancel the directions not yet begun whose probe a branch stored now
    holds (each would be left out at its turn: stored branches only accumulate)."""
    for key, fut in list(follows.items()):
        if fut.running() or fut.done():
            continue
        st, last = found[key[0]][key[1]][0], found[key[0]][key[1]][4]
        if _on_stored(polylines, st.pmap.keys, last) and fut.cancel():
            del follows[key]


def degenerate_stage(ex) -> None:
    """The stage (module docstring); once per atlas, after the timed stage.
    The scan at each point and each direction's branches are computed as
    they depend on the point alone (:func:`point_directions`,
    :func:`direction_pieces`): on the worker pool if the explorer has one
    (the scans submitted ahead by :func:`submit_points`, the directions at
    the stage's start, all at once, but those whose probe a stored branch
    holds already and those that may be the mirror image of an earlier one,
    M40), stored here in order with the stored-branch test on each probe:
    the atlas is the same for any number of workers (M42)."""
    if not ex.opt.scheduled or ex.atlas.meta().get(DONE_FLAG) == "1":
        return
    budget = _stage_budget(ex)
    stored: dict = {}
    pool = getattr(ex, "pool", None)
    submit_points(ex)
    scans = ex.ctx.pop("degenerate jobs", {})
    follows: dict = {}
    try:
        with ex.atlas.transaction():
            polylines = _section_polylines(ex)
            points = degenerate_points(ex)
            found = {}
            if pool is not None:
                from .workers import _degenerate_direction

                for b in points:
                    fut = scans.pop(_point_key(b), None)
                    found[b["id"]] = dirs = (point_directions(ex, b["pattern"], b["state"]) if fut is None
                                             else fut.result())
                    dirs = [] if isinstance(dirs, str) else dirs
                    for k, (st, p, t, u0, last, failed) in enumerate(dirs):
                        # (one that may be an earlier one's image is followed here if that one gives no branch)
                        earlier = [(d[0], _direction(d[0], d[2]), None, None) for d in dirs[:k]]
                        if _image_of(ex, b["pattern"], st, _direction(st, t), earlier) is not None:
                            continue
                        # (a probe on a branch stored now is on it at its turn too: stored branches only accumulate)
                        if not failed and not _on_stored(polylines, st.pmap.keys, last):
                            follows[b["id"], k] = pool.submit(_degenerate_direction, st, p, t, u0, budget)
            for b in points:
                if ex.atlas.n_branches(ex.opt.branch_budget or "stored") >= ex.opt.max_branches:
                    break           # (the branch budget, as in the timed stage)
                pattern = b["pattern"]
                dirs = found[b["id"]] if b["id"] in found else point_directions(ex, pattern, b["state"])
                if isinstance(dirs, str):
                    ex.report(f"degenerate point {b['id']}: {dirs}")
                    continue
                new, followed = [], []
                for k, (st, p, t, u0, last, failed) in enumerate(dirs):
                    ws = _direction(st, t)
                    note = f"from the degenerate point {b['id']} ({', '.join(st.schedule.names)})"
                    try:
                        # the mirror image of a family already followed from the point is
                        # mapped from it, not followed (M40, as the timed stage's images)
                        partner = _image_of(ex, pattern, st, ws, followed)
                        if partner is not None:
                            (_, _, fthrough, fids), q = partner
                            through = image_through(ex, fthrough, q)
                            note += f" (the mirror image of branch {fids[0]})"
                        else:
                            if failed:
                                ex.report(f"degenerate point {b['id']}: {failed}")
                                continue
                            if _on_stored(polylines, st.pmap.keys, last):
                                continue
                            fut = follows.pop((b["id"], k), None)
                            through, why = (direction_pieces(ex, st, p, t, u0, budget) if fut is None
                                            else fut.result())
                            if why:
                                ex.report(f"degenerate point {b['id']}: {why}")
                                continue
                        ids = _store_through(ex, through, note, stored, origin=tuple(b["branches"]))
                        if ids and len(through.records[0]) > 2:
                            # named by its own gaits: its first point is the in-place branch's
                            ex.atlas.set_name(ids[0], ex.branch_name(through.records[0][1:]))
                    except FAILURES as exc:
                        ex.report(f"degenerate point {b['id']}: {exc}")
                        continue
                    if ids:
                        if partner is None:
                            followed.append((st, ws, through, ids))
                        new.append((ids, st.schedule.names, st.as_dict(u0)))
                        for bid in ids:
                            pts = ex.atlas.points(bid)
                            polylines.append((tuple(pts[0]["state"]),
                                              np.array([list(q["state"].values()) for q in pts], float)))
                        _cancel_stored(follows, found, polylines)
                if not new:
                    continue
                tp = ex.model.timed_pattern_name(pattern)
                on = b["branches"][0] if b["branches"] else None
                bif = ex.atlas.add_bifurcation(BifurcationRecord(
                    "branch_point", tp, new[0][2], b["energy"], b["speed"], [], b["multipliers"],
                    on, None, None,
                    detail={"degenerate": True, "of": b["id"], "found_by": "the degenerate-point stage (M37)",
                            "branches": [ids[0] for ids, _, _ in new],
                            "orders": [list(n) for _, n, _ in new]}))
                for o in b["branches"]:
                    ex.atlas.connect(bif, o, "on")
                for ids, _, _ in new:
                    ex.atlas.connect(bif, ids[0], "start")
                ex.report(f"degenerate point {b['id']} ({pattern}, E {b['energy']:.6f}): branches "
                          f"{[ids for ids, _, _ in new]}")
            ex.atlas.set_meta(DONE_FLAG, "1")
    finally:
        for fut in [*scans.values(), *follows.values()]:
            fut.cancel()
