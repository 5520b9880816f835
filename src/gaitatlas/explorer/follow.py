"""Following one branch: a queued task (a seed and a direction at a
bifurcation) is continued by pseudo-arclength continuation, checked against
the stored branches, stored with its bifurcations, and the branch points on
it queue the branches that leave them."""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np

from gaitatlas.atlas import BifurcationRecord, BranchRecord, PointRecord, TaskRecord
from gaitatlas.atlas.store import IMAGE_NOTE
from gaitatlas.continuation import (BranchSwitchError, ContinuationError, ContinuationOptions,
                                    ContinuationStop, EvaluationFailure, Palc, Seed, StopReason,
                                    bifurcation_directions, continuation, isotropy_directions)
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.continuation.corrector import NewtonFailure
from gaitatlas.gaits.iterated import IteratedMap, base_of, period_of
from gaitatlas.gaits.poincare import MapFailure
from gaitatlas.hybrid.model import ParameterError

from .crossing import CROSSING_NOTE, Crossing, cross_footfall_change
from .doubling import check_doubling, exact_family
from .ends import physical_end
from .geometry import (bifurcation_on, distance_to_branches, distances_to_branches, find_bifurcation,
                       joins_stored_branch, relabelled_on_branch, retraces_stored_branch)
from .options import BRANCH_POINT_SV, MAX_RESIDUAL, PERIOD_DOUBLING_TOL
from .refine import extra_multiplier_distance, refine_branch_point, refine_period_doubling
from .inplace import task_context
from .joins import join_other_section
from .sameorbit import join_same_gait, same_gait_branch
from .unbranched import note_unbranched


#: the exceptions of a failed evaluation (a stride that cannot be integrated, a
#: Newton or continuation start that does not converge, a singular matrix)
EVALUATION_FAILURES = (EvaluationFailure, MapFailure, ContinuationError, NewtonFailure, ParameterError,
                       np.linalg.LinAlgError)


def describe_failure(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _duplicate(ex, task: TaskRecord, which: int, note: str) -> None:
    """Finish ``task`` as a duplicate of stored branch ``which`` (connected to
    the task's bifurcation)."""
    with ex.atlas.transaction():
        if task.bifurcation_id is not None:
            ex.atlas.connect(task.bifurcation_id, which, "start")
        ex.atlas.finish_task(task.id, "duplicate", which, note)


def _failed(ex, task: TaskRecord, note: str) -> None:
    with ex.atlas.transaction():
        ex.atlas.finish_task(task.id, "failed", None, note)
        note_unbranched(ex.atlas, task.bifurcation_id)   # (M35: why no branch leaves it)


# -- computing a branch: a function of the task alone -------------------------------
@dataclass
class SpecialResult:
    """A special point of a computed branch, with what storing it needs:
    its final ``kind`` (a branch-point or period-doubling candidate that
    fails its check is "nonsmooth"), state ``u``, multipliers, energy, speed,
    null vectors (``eig``), σ₂, and at a branch point the new branch's
    direction ``d_new`` (None: switching failed, ``note`` says why)."""

    kind: str
    index: int
    u: np.ndarray
    tangent: np.ndarray
    mu: np.ndarray
    energy: float
    speed: float
    eig: list
    sigma2: float
    d_new: np.ndarray | None = None
    note: str = ""
    kind0: str = ""                 # the continuation's kind, before the checks
    u0: np.ndarray | None = None    # the continuation's location, before refinement
    detail: dict = field(default_factory=dict)
    #: at a branch point whose null space has more than two dimensions (M21): every
    #: direction of a new branch (:func:`multiple_null_directions`), d_new the first
    directions: list = field(default_factory=list)


@dataclass
class BranchResult:
    """What following one task gave, before it is checked against the stored
    branches: ``outcome`` "branch" (``points``, their ``records``, the
    continuation's ``stop_reason``, ``specials``), "failed" (``note``),
    "evaluation failed" (an evaluation raised in a worker: ``note``, as the
    explorer notes it when it raises in this process) or "seed failed" (the
    seed's map failed: ``note``, and ``seed_outcome`` for the
    relabelled-duplicate check)."""

    task_id: int
    outcome: str
    note: str = ""
    points: np.ndarray | None = None
    records: list = field(default_factory=list)
    stop_reason: str = ""
    specials: list[SpecialResult] = field(default_factory=list)
    seed_outcome: object = None
    evaluation_failure: bool = False
    crossing: Crossing | None = None


def compute_task(ex, task: TaskRecord) -> BranchResult:
    """Follow the branch of ``task`` (pseudo-arclength continuation from its
    seed), with the records of its points and its special points located,
    refined and switched. Depends on the task, the model, the parameters
    and the options only, not on the atlas, so tasks can be computed in
    parallel and stored in task order with the result of a sequential run.
    ``ex``: an :class:`~gaitatlas.explorer.Explorer` or a worker with its
    ``opt``, ``context``, ``accurate_family`` and ``record``."""
    opt = ex.opt
    pattern = task.pattern
    ctx = task_context(ex, task)   # (M35: the exact monodromy for a relocated in-place crossing)
    pmap, fam = ctx.pmap, ctx.family
    seed = np.array(task.seed)
    tangent = np.array(task.tangent)
    try:
        sig = fam.signature(seed)
    except Exception as exc:  # noqa: BLE001
        other = other_stride_seed(fam, task, period_doubling_amplitude(opt, task.period))
        if other is None:
            return BranchResult(task.id, "seed failed", str(exc), seed_outcome=fam.last_outcome,
                                evaluation_failure=isinstance(exc, EvaluationFailure))
        seed, tangent, sig = other
    prob = fam.problem(seed, reference_signature=sig)
    copts = ContinuationOptions(
        ds=opt.ds, ds_max=opt.ds_max, ds_min=1e-7, max_points=opt.max_points_per_branch,
        newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",), corrector=opt.corrector,
        limits={"energy": (0.0, opt.energy_max), "xd": (-opt.speed_max, opt.speed_max)},
        # every branch point is refined with the accurate maps from the located one, in
        # windows of ±5e-4 and more (refine_branch_point): located to 1e-6 (M23)
        branch_point_tol=BRANCH_POINT_LOCATE_TOL,
    )
    followed = records_as_followed(ex, ctx, prob)
    try:
        br = continuation(prob, Palc(), copts, start=Seed(seed, tangent))
    except ContinuationError as exc:
        return BranchResult(task.id, "failed", f"start did not converge: {exc}")
    finally:
        del prob.update   # the problem's own hook again (switching at branch points uses prob)
    jump = float(np.linalg.norm(br.points[0] - seed)) if len(br.points) else np.inf
    if task.bifurcation_id is not None and jump > 3 * opt.seed_amplitude:
        return BranchResult(task.id, "failed",
                            f"the seed corrected onto a point {jump:.2e} away, not onto a branch "
                            "through the bifurcation")
    stop_reason = br.reason
    if stop_reason == "step size below minimum" and fam.last_failure:
        stop_reason = f"{stop_reason} ({fam.last_failure})"
    if br.stop_reason is StopReason.MIN_STEP and len(br.points):
        stop_reason += event_change_near(fam, br.points[-1])
    points = np.asarray(br.points)
    cut = False
    if task.period > 1:
        k_end, note = halves_meet(pmap, points, period_doubling_amplitude(opt, task.period))
        if k_end == 0:
            return BranchResult(task.id, "failed", note)
        if k_end < len(points):
            points, cut = points[:k_end], True
            stop_reason = note or stop_reason
    records = []
    for u in points:
        key = np.asarray(u, float).tobytes()
        r = followed[key] if key in followed else ex.record(ctx, u)
        records.append(r)
        if not valid_record(r, opt):
            break  # the branch is cut here when stored
    specials = []
    for sp in br.special_points:
        if sp.index >= len(records) or (cut and sp.index >= len(points) - 1):
            continue
        kind = {"branch_point": "branch_point", "period_doubling": "period_doubling",
                "fold": "fold", "footfall_change": "footfall_change"}.get(sp.kind)
        if kind is None:
            continue
        if (task.bifurcation_id is not None and np.linalg.norm(sp.u - seed) < 3 * opt.seed_amplitude
                and (task.period == 1 or kind == "branch_point")):
            # the bifurcation this branch started from (a branch of period 2n
            # starts at a branch point of the 2n-fold map; its own period
            # doubling may follow close by: the spacings of a cascade shrink)
            continue
        special = _special_point(ex, fam, pmap, prob, br, sp, kind, opt)
        if special is not None:
            specials.append(special)
    crossing = None
    if (opt.cross_footfall_changes and br.stop_reason in (StopReason.MIN_STEP, StopReason.POINT_CHECK)
            and task.period == 1 and not cut   # (the leap re-reads one map's gait: period 1 only)
            and len(records) == len(points) and all(r is not None for r in records[-2:])):
        crossing = cross_footfall_change(ex, pattern, points)
    if crossing is None and br.stop_reason is StopReason.MIN_STEP and not cut:
        # a numerical end: the pattern's map past the last point tells why (M24)
        stop_reason = physical_end(pmap, points[:len(records)], stop_reason)
    return BranchResult(task.id, "branch", points=points, records=records, stop_reason=stop_reason,
                        specials=specials, crossing=crossing)


#: the pseudo-arclength to which the continuation locates a branch point before
#: :func:`~gaitatlas.explorer.refine.refine_branch_point` refines it (docs/models.md M23)
BRANCH_POINT_LOCATE_TOL = 1e-6


def valid_record(r: PointRecord | None, opt) -> bool:
    """Whether a point's record lets its branch go on when stored (None: a
    point that cannot be evaluated is skipped, not a cut): periodicity residual
    at most MAX_RESIDUAL and at most ``opt.max_swing_oscillations``."""
    return r is None or (r.residual <= MAX_RESIDUAL and r.swing_oscillations <= opt.max_swing_oscillations)


#: a branch is followed at least this many points before it ends at an invalid
#: point (the re-trace check of :func:`store_result` reads points 0 … 7)
FOLLOW_PAST_INVALID = 8


def records_as_followed(ex, ctx, prob) -> dict[bytes, PointRecord | None]:
    """The record of each point of the branch of ``prob``, made as the
    continuation accepts the point (its ``update`` hook, called once the point
    is appended and the special points before it located), by point bytes.
    The first point whose record is not :func:`valid_record` cuts the branch
    when it is stored, so the continuation ends there (``ContinuationStop``)
    instead of following the rest of the branch for nothing: at that point once
    the branch has FOLLOW_PAST_INVALID points, at its second point when the
    first is invalid (no point is stored then). The stored branch, its
    bifurcations and its stop reason are those of the full continuation.
    Installed as the instance's ``update``; ``del prob.update`` restores it."""
    records: dict[bytes, PointRecord | None] = {}
    seen = {"n": 0, "first_invalid": None}
    update = prob.update

    def update_and_check(u, t):
        changed = update(u, t)
        k = seen["n"]
        seen["n"] += 1
        r = ex.record(ctx, u)
        records[np.asarray(u, float).tobytes()] = r
        if seen["first_invalid"] is None and not valid_record(r, ex.opt):
            seen["first_invalid"] = k
        first = seen["first_invalid"]
        if first is not None and k >= 1 and (first == 0 or k >= FOLLOW_PAST_INVALID - 1):
            raise ContinuationStop(f"point {first} is not valid (periodicity residual or swing oscillations): "
                                   "the branch is cut there")
        return changed

    prob.update = update_and_check
    return records


def _special_point(ex, fam, pmap, prob, br, sp, kind, opt) -> SpecialResult | None:
    """Locate, check and (at a branch point) refine and switch at ``sp``;
    None where its monodromy cannot be evaluated."""
    kind0 = kind
    try:
        J = fam.monodromy(sp.u)
        mu = np.linalg.eigvals(J)
        e, v = pmap.energy(sp.u), fam.speed(sp.u)
    except Exception:  # noqa: BLE001
        return None
    u = np.array(sp.u, float)
    u0 = u.copy()
    if kind == "footfall_change":
        # sp.name is "footfall_change a#i b#j": a fired before b up to here
        a, b = (x.split("#")[0] for x in sp.name.split()[1:3])
        return SpecialResult(kind, int(sp.index), u, np.array(sp.tangent, float), mu, float(e),
                             float(v), [], float("nan"), kind0=kind0, u0=u0,
                             detail={"events": [a, b], "occurrences": sp.name.split()[1:3]})
    eig = []
    J_bp, secant = None, None
    if sp.null_space is not None:
        eig = [pmap.as_dict(sp.null_space[:, j]) for j in range(sp.null_space.shape[1])]
    if kind == "branch_point":
        # the parent's secant across the point: at a branch point
        # the continuation's own tangent is any vector of a 2-D null space
        k = int(sp.index)
        secant = br.points[min(k + 1, len(br.points) - 1)] - br.points[k]
        afam = ex.accurate_family(pmap.pattern.name, period_of(pmap))
        tries = ([refine_branch_point(afam, sp, opt.seed_amplitude, secant)]
                 if np.linalg.norm(secant) > 0 else [])
        if not tries or tries[0][2] is None or extra_multiplier_distance(tries[0][2]) > 1e-6:
            tries.append(refine_branch_point(afam, sp, opt.seed_amplitude))
        u_bp, sigma2, J_bp = min(
            tries, key=lambda r: np.inf if r[2] is None else extra_multiplier_distance(r[2]))
        if np.isfinite(sigma2):
            u = np.array(u_bp, float)
            sp.u[:] = u_bp
            mu = np.linalg.eigvals(J_bp)
            e, v = pmap.energy(u), fam.speed(u)
    else:
        sv = np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)
        sigma2 = float(sv[-2]) if sv.size >= 2 else float("nan")
    if kind == "branch_point" and not sigma2 <= BRANCH_POINT_SV:
        kind = "nonsmooth"
    d_pd = None
    if kind == "period_doubling":
        # checked (and located) with the accurate map: a multiplier at −1
        try:
            u_pd, J_pd, d_pd, sigma2 = refine_period_doubling(
                ex.accurate_family(pmap.pattern.name, period_of(pmap)), sp)
            u, mu = np.array(u_pd, float), np.linalg.eigvals(J_pd)
            e, v = pmap.energy(u), fam.speed(u)
            eig = [pmap.as_dict(d_pd)]
        except EVALUATION_FAILURES:
            pass
    if kind == "period_doubling" and not np.min(np.abs(mu + 1.0)) <= PERIOD_DOUBLING_TOL:
        kind = "nonsmooth"  # det(J + I) jumped sign: no multiplier passes −1
    detail = {}
    if kind == "period_doubling":
        # the differences' −1 checked with the exact monodromy (M43)
        chk = check_doubling(exact_family(ex, pmap.pattern.name, period_of(pmap)), u, sp.tangent)
        kind, detail = chk.kind, chk.detail
        if chk.J is not None:
            u, mu, sigma2, d_pd = np.array(chk.u, float), np.linalg.eigvals(chk.J), chk.sigma, chk.direction
            e, v = pmap.energy(u), fam.speed(u)
            eig = [] if d_pd is None else [pmap.as_dict(d_pd)]
    out = SpecialResult(kind, int(sp.index), u, np.array(sp.tangent, float), mu, float(e), float(v),
                        eig, float(sigma2), kind0=kind0, u0=u0, detail=detail)
    if kind == "branch_point":
        dirs, null_dim = multiple_null_directions(ex, pmap, J_bp, u, secant)
        if dirs:
            out.directions = dirs
            out.d_new = dirs[0]
            out.note = (f"switched (M21: a {null_dim}-dimensional null space, {len(dirs)} directions, "
                        "the isotropy lines of its symmetries)")
            out.detail = {**out.detail, "null_dimension": null_dim, "directions": len(dirs)}
        else:
            out.d_new, out.note = switch_direction(prob, sp)
    if kind == "period_doubling" and d_pd is not None:
        out.d_new = d_pd
    return out


# -- storing a branch: checked against the branches stored before it -----------------
def branch_under_seed(ex, task: TaskRecord) -> tuple[float, int] | None:
    """(distance, branch id) of the stored branch the seed of ``task`` lies
    on (closer than the duplicate tolerance), or None."""
    d, which = distance_to_branches(ex.context(task.pattern, task.period).branch_points, np.array(task.seed))
    return (d, which) if which is not None and d < ex.opt.duplicate_tol else None


def seed_is_duplicate(ex, task: TaskRecord) -> bool:
    """Finish ``task`` as a duplicate if its seed lies on a stored branch
    (True); then it need not be computed."""
    found = branch_under_seed(ex, task)
    if found is not None:
        d, which = found
        _duplicate(ex, task, which, f"seed lies on branch {which} (distance {d:.2e})")
        return True
    return False


def store_result(ex, task: TaskRecord, res: BranchResult) -> None:
    """Store the computed branch of ``task`` — or mark the task a duplicate
    or failed — against the branches stored so far; queue the branches of
    its branch points."""
    opt = ex.opt
    pattern = task.pattern
    ctx = ex.context(pattern, task.period)
    pmap = ctx.pmap
    seed = np.array(task.seed)
    if seed_is_duplicate(ex, task):
        return
    if res.outcome == "branch" and section_symmetries(ex, pattern):
        computed_results(ex)[task.id] = (task, res)
    if res.outcome == "seed failed":
        if res.evaluation_failure:
            # a seed whose other leg lands after the section leg's touch-down
            # is, relabelled, a gait seen from the other leg's touch-down: if
            # that lies on a stored branch the task is a duplicate
            found = relabelled_on_branch(ex.model, base_of(pmap), ctx.branch_points, seed,
                                         res.seed_outcome, opt.duplicate_tol)
            if found is not None:
                which, d = found
                _duplicate(ex, task, which, f"{res.note}; seen from the other leg's touch-down the seed "
                                            f"lies on branch {which} (distance {d:.2e})")
                return
        _failed(ex, task, f"seed map failed: {res.note}")
        return
    if res.outcome in ("failed", "evaluation failed"):
        _failed(ex, task, res.note)
        return
    budget = min(opt.max_points_per_branch, max(2, opt.max_points - ex.atlas.n_points()))
    stop_reason = res.stop_reason
    all_points = res.points
    if len(all_points) > budget:
        all_points = all_points[:budget]
        stop_reason = "point budget reached"
    # distance of every point to the branches stored before this one
    # (neither check below changes them)
    d_all, w_all = distances_to_branches(ctx.branch_points, np.asarray(all_points))
    joined = joins_stored_branch(d_all, w_all, opt.duplicate_tol)
    points = all_points
    # the same gaits stored from another section (M41): checked before the
    # junction of this pattern's own, which may come later along them
    same = same_gait_branch(ex, pattern, task.period, all_points)
    if same is not None and same.start:
        _duplicate(ex, task, same.which, f"the branch from this seed runs along branch {same.which}, "
                                         f"{same.words()} (distance {same.distance:.2e}; its map fixes "
                                         f"that branch's gaits to {same.residual:.0e}: M41)")
        return
    if same is not None and joined is not None and joined[0] <= same.k:
        same = None
    if same is not None:
        joined = None
        points = all_points[:same.k + 1]
        stop_reason = (f"rejoins branch {same.which} ({same.words()}, M41: from here on it would run "
                       f"along it, distance {same.distance:.1e})")
    if joined is not None:
        k_join, which_join = joined
        points = all_points[:k_join + 1]
        stop_reason = f"rejoins branch {which_join} (from here on it would run along it)"
    recs: list[PointRecord] = []
    kept = 0
    for k in range(len(points)):
        r = res.records[k] if k < len(res.records) else None
        if r is None:
            continue
        if not r.residual <= MAX_RESIDUAL:
            stop_reason = (f"periodicity residual {r.residual:.1e} > {MAX_RESIDUAL:g} "
                           "(the section's placement of a landing leg is not energy-exact)")
            break
        if r.swing_oscillations > opt.max_swing_oscillations:
            stop_reason = f"more than {opt.max_swing_oscillations} swing oscillations"
            break
        recs.append(r)
        kept = k + 1
    if not recs:
        _failed(ex, task, f"no valid points ({stop_reason})")
        return
    if task.note == CROSSING_NOTE and len(recs) < 2:
        # the gait past the change is a single point: no branch goes on there
        _failed(ex, task, f"no branch beyond the footfall change: {stop_reason}")
        return
    # a branch met a second time from its other end is one branch
    # a seed whose correction fell back onto a stored branch (the switching
    # direction was poor) re-traces it: store only the connection
    retraced = retraces_stored_branch(d_all, w_all, opt.duplicate_tol)
    if retraced is not None:
        which, dist = retraced
        _duplicate(ex, task, which, f"the branch from this seed runs along branch {which} "
                                    f"(distance {dist:.2e})")
        return
    name = ex.branch_name(recs)
    atlas = ex.atlas
    with atlas.transaction():
        bid = atlas.add_branch(BranchRecord(pattern, name, pmap.keys, stop_reason, parent_task=task.id,
                                            period=task.period), recs)
        ctx.branch_points[bid] = np.array(all_points[:kept])
        if task.bifurcation_id is not None:
            atlas.connect(task.bifurcation_id, bid, "start")
        if joined is not None:
            junction = bifurcation_on(atlas, pmap.keys, pattern, which_join, all_points[k_join],
                                      10 * opt.duplicate_tol)
            if junction is not None:
                atlas.connect(junction, bid, "on")
        if same is not None and kept == len(points):
            join_same_gait(ex, pattern, bid, recs[-1], float(len(recs) - 1), same)   # (M41)
        for sp in res.specials:
            if sp.index >= kept:
                continue
            existing = find_bifurcation(atlas, pmap.keys, pattern, sp.u0, sp.kind0, opt.duplicate_tol,
                                        period=task.period)
            if existing is not None:
                atlas.connect(existing, bid, "on")
                continue
            bif = atlas.add_bifurcation(BifurcationRecord(
                sp.kind, pattern, pmap.as_dict(sp.u), sp.energy, sp.speed, sp.eig,
                [[float(x.real), float(x.imag)] for x in sp.mu], bid, float(sp.index),
                sp.sigma2, detail=sp.detail, period=task.period))
            atlas.connect(bif, bid, "on")
            if sp.kind == "period_doubling":
                queue_period_doubling(ex, pattern, bif, sp.u, sp.d_new, task.period)
                continue
            if sp.kind == "branch_point":
                # both directions of the new branch, each its own task: one
                # side may not exist in this section (e.g. where the other
                # leg would land after the section's touch-down)
                if sp.d_new is None:
                    atlas.add_task(pattern, bif, sp.u, sp.tangent, note=f"switching failed: {sp.note}",
                                   status="failed", period=task.period)
                    note_unbranched(atlas, bif)
                    continue
                # (M21: every direction of a null space of more than two dimensions)
                for d in (sp.directions or [sp.d_new]):
                    u_start, d = symmetric_start(ex, pattern, sp.u, d)
                    for sign in (1.0, -1.0):
                        t_new = sign * d / np.linalg.norm(d)
                        atlas.add_task(pattern, bif, u_start + opt.seed_amplitude * t_new, t_new, note=sp.note,
                                       period=task.period)
        if res.crossing is not None and joined is None and same is None and kept == len(res.points):
            _store_crossing(ex, task, bid, res, recs[-1])
        elif task.period == 1 and joined is None and same is None and kept == len(res.points):
            join_other_section(ex, pattern, bid, recs[-1], float(len(recs) - 1), stop_reason)  # (M35)
        atlas.finish_task(task.id, "done", bid, "")
    ex.report(f"branch {bid}: {name}, {len(recs)} points, {stop_reason}")


def _store_crossing(ex, task: TaskRecord, bid: int, res: BranchResult, last: PointRecord) -> None:
    """The footfall change at the end of branch ``bid`` (a bifurcation of
    kind ``footfall_change`` at its last point, with ``detail`` naming the
    events and the pattern it goes on in) and the task of the branch past
    it; the branch's stop reason says so."""
    cr = res.crossing
    atlas = ex.atlas
    bif = atlas.add_bifurcation(BifurcationRecord(
        "footfall_change", task.pattern, last.state, last.energy, last.speed, [], last.multipliers,
        bid, float(len(res.points) - 1), None, detail=cr.detail()))
    atlas.connect(bif, bid, "on")
    atlas.add_task(cr.pattern, bif, cr.seed, cr.tangent, note=CROSSING_NOTE)
    where = "" if cr.pattern == task.pattern else f" as {cr.pattern}"
    atlas.append_stop_reason(bid, f"; goes on past a footfall change ({', '.join(cr.events)}){where}")


def run_task(ex, task: TaskRecord) -> None:
    """Follow the branch of ``task`` and store it (or mark the task a
    duplicate or failed); the mirror image of a branch computed in this run
    is not followed again (:func:`mirror_partner`). ``ex``: the
    :class:`~gaitatlas.explorer.Explorer`."""
    if seed_is_duplicate(ex, task):
        return
    found = mirror_partner(ex, task, stored_partners(ex))
    while found is not None and found[0].id not in computed_results(ex) and not recomputed_partner(ex, found[0]):
        found = mirror_partner(ex, task, stored_partners(ex))
    if found is not None:
        partner, sym = found
        res = mirror_result(ex, task, partner, computed_results(ex)[partner.id][1], sym)
    else:
        res = compute_task(ex, task)
    store_result(ex, task, res)


# -- mirror images (docs/models.md M16) ------------------------------------------------
#: a task's seed and direction, mapped by the symmetry, match an earlier task's to this
MIRROR_TOL = 1e-7


def section_symmetries(ex, pattern: str, *, always: bool = False) -> tuple:
    """The model's symmetries of ``pattern``'s map (``Model.section_symmetries``);
    none where the exploration's ``mirror_images`` is off (unless ``always``:
    M21's directions depend on the model alone)."""
    if not (always or getattr(ex.opt, "mirror_images", False)):
        return ()
    cache = ex.ctx.setdefault("section symmetries", {})
    if pattern not in cache:
        pmap = ex.context(pattern).pmap
        spec = ex.model.spec
        cache[pattern] = tuple(ex.model.section_symmetries(pattern, pmap.keys,
                                                           spec.params_dict(spec.params(ex.params))))
    return cache[pattern]


def own_symmetries(ex, pattern: str, *, always: bool = False) -> list:
    """The symmetries of ``pattern``'s map onto itself (not onto another
    pattern's: :func:`section_symmetries` with ``pattern`` None or its own)."""
    return [q for q in section_symmetries(ex, pattern, always=always) if q.pattern in (None, pattern)]


_EVENT_NAME = re.compile(r"[A-Za-z]+_[A-Za-z]+(#[0-9]+)?")


def relabel_events(text, sym):
    """``text`` with every event name in it relabelled by ``sym`` (None stays None)."""
    return None if text is None else _EVENT_NAME.sub(lambda m: sym.event(m.group(0)), text)


#: S7 Decision 19: a new branch's unit direction d at a branch point u that a symmetry S of
#: its map fixes (S u = u to MIRROR_TOL) with S d = ±d to this is taken as exactly S's
SYMMETRIC_DIRECTION_TOL = 0.05


def symmetric_start(ex, pattern: str, u, d):
    """(u, d) of the two tasks ``u ± a d`` leaving a branch point: where an
    own symmetry S of the pattern's map fixes ``u`` to MIRROR_TOL and maps
    the unit direction to ±d to SYMMETRIC_DIRECTION_TOL, both made exactly
    S's (averaged with their images: the branch point and a null vector of
    a symmetric bifurcation are S's to the continuation's and the finite
    differences' accuracy only, e.g. a trot's split of its diagonal legs
    under S7 Decision 14's relabelling, d to 5e-3). Then the two sides'
    seeds and directions are S-images of each other and the later one is
    stored as the earlier one's image (M16) instead of being followed again
    (S7 Decision 19). ``(u, d)`` as given where no symmetry fixes ``u``, none
    of them holds d to the tolerance, or they are exact already. (The
    model's symmetries whether or not images are stored: an exploration
    following every task starts from the same seeds.)"""
    syms = own_symmetries(ex, pattern, always=True)
    u0, d0 = np.asarray(u, float), np.asarray(d, float)
    norm = float(np.linalg.norm(d0))
    if not syms or not norm > 0:
        return u, d
    unit = d0 / norm
    rel = []
    for S in syms:
        if not _close(S(u0), u0):
            continue
        for sign in (1.0, -1.0):
            if float(np.max(np.abs(sign * S(unit) - unit))) <= SYMMETRIC_DIRECTION_TOL:
                rel.append((S, sign))
    if not rel or all(np.array_equal(S(u0), u0) and np.array_equal(sign * S(d0), d0) for S, sign in rel):
        return u, d
    u1, d1 = u0.copy(), unit.copy()
    for _ in range(50):
        before = (u1.copy(), d1.copy())
        for S, sign in rel:
            u1 = 0.5 * (u1 + S(u1))
            d1 = 0.5 * (d1 + sign * S(d1))
        if np.array_equal(before[0], u1) and np.array_equal(before[1], d1):
            break
    size = max(1.0, float(np.max(np.abs(u0))))
    if not (np.linalg.norm(d1) > 0.5 and all(
            float(np.max(np.abs(S(u1) - u1))) <= 1e-13 * size
            and float(np.max(np.abs(sign * S(d1) - d1))) <= 1e-13 for S, sign in rel)):
        return u, d
    return u1, d1 / np.linalg.norm(d1)


def _crossing_symmetry(ex, pattern: str, sym, sym_keys):
    """The symmetry of ``pattern``'s map (the pattern a branch goes on in past a
    footfall change) that is ``sym`` of the branch's (coordinates ``sym_keys``):
    the same relabelling of the legs and the same sign of the forward speed
    (a mirror image or not), or None. With several symmetries of a map the
    image of a crossing is not always the crossing pattern's own mirror: a
    relabelling of the legs that moves a section's leg has none there."""
    def forward(s, keys):
        k = list(keys).index("xd") if "xd" in keys else 0
        return float(np.sign(s.matrix[k, k]))

    legs = {k: v for k, v in sym.legs.items() if k != v}
    own = forward(sym, sym_keys)
    keys = ex.context(pattern).pmap.keys
    for s in section_symmetries(ex, pattern):
        if {k: v for k, v in s.legs.items() if k != v} == legs and forward(s, keys) == own:
            return s
    return None


def computed_results(ex) -> dict:
    """Task id → (task, BranchResult) of the branches computed (followed or
    mirrored) in this run, for :func:`mirror_partner`."""
    return ex.ctx.setdefault("computed results", {})


def stored_partners(ex) -> list[TaskRecord]:
    """The tasks finished before this run (a resumed one; :func:`remember_stored_partners`)
    whose branch the run that computed them kept for its images — every one
    but those whose seed lay on a stored branch (never computed) — less those
    computed again here: candidates of :func:`mirror_partner` besides the
    branches computed in this run."""
    return ex.ctx.setdefault("stored partners", [])


def remember_stored_partners(ex) -> None:
    """At the start of a run: the finished tasks of :func:`stored_partners`."""
    ex.ctx["stored partners"] = [t for t in ex.atlas.finished_tasks()
                                 if not (t.note or "").startswith("seed lies on branch")]


def recomputed_partner(ex, partner: TaskRecord) -> bool:
    """A partner finished before this run (resumed): its branch computed again
    (the computation depends on the task alone: it is the result the
    interrupted run kept) and kept for its images, as that run did where it
    gave a branch; True if it did. Either way it is no longer a stored
    partner. So a resumed run stores the images the uninterrupted one stores."""
    stored = stored_partners(ex)
    stored[:] = [t for t in stored if t.id != partner.id]
    if partner.id not in computed_results(ex):
        res = compute_task(ex, partner)
        if res.outcome != "branch":
            return False
        computed_results(ex)[partner.id] = (partner, res)
    return True


def _close(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and float(np.max(np.abs(a - b), initial=0.0)) <= MIRROR_TOL * max(
        1.0, float(np.max(np.abs(b), initial=0.0)))


def mirror_partner(ex, task: TaskRecord, candidates):
    """``(partner, S)``: the earliest task (of ``candidates``, tasks not yet
    stored, and the branches computed in this run) whose seed and direction
    are those of ``task`` mapped by a symmetry S of the pattern's map (into
    the partner's pattern), or None (no symmetry, none matches, or ``task``
    is its own image). A task and its partner follow images of one branch:
    the later one is stored as the image of the earlier one's
    (:func:`mirror_result`). Depends on the tasks alone, so every run, with
    any number of workers, pairs the same tasks."""
    syms = section_symmetries(ex, task.pattern)
    if not syms or task.bifurcation_id is None:
        return None
    images = []
    for sym in syms:
        target = sym.pattern or task.pattern
        seed, tangent = sym(task.seed), sym(task.tangent)
        if not (target == task.pattern and _close(seed, task.seed) and _close(tangent, task.tangent)):
            images.append((target, seed, tangent, sym))
    pool = [t for t, _ in computed_results(ex).values()] + list(candidates)
    for other in sorted(pool, key=lambda t: t.id):
        if other.id >= task.id or other.period != task.period:
            continue
        for target, seed, tangent, sym in images:
            if other.pattern == target and _close(seed, other.seed) and _close(tangent, other.tangent):
                return other, sym
    return None


def mirror_result(ex, task: TaskRecord, partner: TaskRecord, partner_res: BranchResult, sym) -> BranchResult:
    """The branch of ``task`` as the image of ``partner``'s computed branch
    (``sym`` maps ``task``'s coordinates to ``partner``'s; its inverse maps
    the partner's branch back): its points, the records of those made afresh
    (each point's residual checks the image), its special points and the
    footfall change past its end mapped (event names relabelled), its stop
    reason the partner's, naming it. The footfall change past the partner's
    end is mapped by the crossing pattern's symmetry with ``sym``'s leg
    relabelling and forward sign (into another pattern too: LF ↔ RF from a
    trotting branch's touch-down crossing onto a pacing branch's); where that
    pattern has none (a relabelling that moves the touch-down section's leg,
    S7 Decision 14) it is looked for afresh past the image's own last points
    (:func:`~.crossing.cross_footfall_change`, as :func:`compute_task` does:
    the image's points are the branch it would follow), not by following the
    whole branch again (S7 Decision 19). A partner that gave no branch: the
    task is followed as any other."""
    if partner_res.outcome != "branch":
        return compute_task(ex, task)
    inv = sym.inverse()
    crossing = partner_res.crossing
    recross = False
    if crossing is not None:
        csym = _crossing_symmetry(ex, crossing.pattern, inv, ex.context(task.pattern, task.period).pmap.keys)
        if csym is None:
            crossing, recross = None, True
        else:
            crossing = replace(crossing, pattern=csym.pattern or crossing.pattern,
                               seed=csym(crossing.seed), tangent=csym(crossing.tangent),
                               signature_before=tuple(csym.event(e) for e in crossing.signature_before),
                               signature_after=tuple(csym.event(e) for e in crossing.signature_after),
                               events=[csym.event(e) for e in crossing.events])
    ctx = task_context(ex, task)
    pmap = ctx.pmap
    # the partner's coordinates (another pattern's may be other keys: a leg standing)
    ppmap = ex.context(partner.pattern, task.period).pmap
    points = np.array([inv(u) for u in partner_res.points])
    records = []
    for u in points[:len(partner_res.records)]:
        r = ex.record(ctx, u)
        records.append(r)
        if not valid_record(r, ex.opt):
            break
    specials = []
    for sp in partner_res.specials:
        detail = dict(sp.detail)
        for key in ("events", "occurrences"):
            if key in detail:
                detail[key] = [inv.event(e) for e in detail[key]]
        u = inv(sp.u)
        specials.append(replace(
            sp, u=u, tangent=inv(sp.tangent), speed=fam_speed(ctx, u, sp.speed),
            eig=[pmap.as_dict(inv(ppmap.vector(e))) for e in sp.eig],
            d_new=None if sp.d_new is None else inv(sp.d_new), directions=[inv(d) for d in sp.directions],
            u0=None if sp.u0 is None else inv(sp.u0), detail=detail))
    if recross and len(records) == len(points) and all(r is not None for r in records[-2:]):
        crossing = cross_footfall_change(ex, task.pattern, points)
    said = relabel_events(partner_res.stop_reason, inv)
    stop = f"{said} {IMAGE_NOTE}{partner.id}'s branch)"
    return BranchResult(task.id, "branch", points=points, records=records, stop_reason=stop,
                        specials=specials, crossing=crossing)


def fam_speed(ctx, u, fallback: float) -> float:
    """The mean forward speed of the gait at ``u`` (its family's), else ``fallback``."""
    v = ctx.family.speed(u)
    return float(v) if np.isfinite(v) else float(fallback)


def event_change_near(fam: GaitFamily, z: np.ndarray) -> str:
    """Why Newton may fail next to ``z``: the footfall events of the maps
    a central-difference step away, where they differ from those at
    ``z`` (the map jumps or kinks there, e.g. a swing foot's graze that
    becomes a touch-down); '' if they are all the same."""
    def events(x):
        return tuple(n for _, n in fam.evaluate(x).events)

    try:
        ref = events(z)
    except EvaluationFailure:
        return ""
    for j, sign, x in fam.neighbours(z):
        key, side = fam.pmap.keys[j], "+" if sign > 0 else "-"
        try:
            ev = events(x)
        except EvaluationFailure as exc:
            return f"; {key} {side}{fam.fd_step:g} from the last point the map fails ({exc})"
        if ev != ref:
            return (f"; the events change within {fam.fd_step:g} of the last point "
                    f"({key} {side}: {' '.join(ref)} -> {' '.join(ev)}): the map is not smooth there")
    return ""


#: a branch point's null space has more than two dimensions where J − I of the
#: accurate map has that many singular values at most this (BRANCH_POINT_SV: σ₂'s bound)
MULTIPLE_NULL_SV = BRANCH_POINT_SV


def multiple_null_directions(ex, pmap, J, u, secant) -> tuple[list, int]:
    """(directions, null dimension) of the new branches at a branch point
    whose null space of J − I (``J`` the accurate monodromy at the located
    point ``u``) has k > 2 dimensions (docs/models.md M21): the isotropy
    lines of the model's symmetries of the pattern that fix ``u`` (to
    MIRROR_TOL; ``Model.section_symmetries``, M16), else the null space's
    basis and their pairwise sums and differences
    (:func:`gaitatlas.continuation.isotropy_directions`); the known branch's
    direction is the parent's ``secant`` across the point. ([], k) where k ≤ 2
    (a simple branch point: the algebraic bifurcation equation,
    :func:`switch_direction`) or nothing can be said."""
    if J is None or secant is None or not np.linalg.norm(secant) > 0:
        return [], 0
    _, sv, vt = np.linalg.svd(J - np.eye(J.shape[0]))
    k = int(np.sum(sv <= MULTIPLE_NULL_SV))
    if k <= 2:
        return [], k
    u = np.asarray(u, float)
    fixing = [S.matrix for S in own_symmetries(ex, pmap.pattern.name, always=True) if _close(S(u), u)]
    try:
        dirs = isotropy_directions(vt[-k:].T, np.asarray(secant, float), fixing)
    except BranchSwitchError:
        return [], k
    return dirs, k


def switch_direction(prob, sp):
    """The new branch's direction at a branch point, and a note.

    The algebraic bifurcation equation needs the map twice differentiable
    at the branch point. Where the branch point sits on a kink of the map
    (two events that part there, e.g. the legs' lift-offs on a split
    in-place orbit) the second differences are dominated by the kink and
    the equation has no real roots; there the new branch leaves along the
    null direction orthogonal to the old tangent (exact for the
    symmetry-breaking pitchforks of these in-place families), and the
    start check in :func:`run_task` rejects a seed that does not correct
    onto a branch near the point.
    """
    try:
        _, d_new = bifurcation_directions(prob, sp.u, sp.tangent)
        return d_new, "switched"
    except (BranchSwitchError, ContinuationError, MapFailure, EvaluationFailure) as exc:
        first = str(exc)
    try:
        _, d_new = bifurcation_directions(prob, sp.u, sp.tangent, method="orthogonal")
        return d_new, "switched (orthogonal: the map has a kink here)"
    except (BranchSwitchError, ContinuationError, MapFailure, EvaluationFailure) as exc:
        return None, f"{first}; orthogonal: {exc}"


# -- period doubling: branches of period 2n from the period doublings of period n ------
#: the seed amplitude of a period-2n branch shrinks by this factor per doubling
#: (n = 1: the option seed_amplitude): the spacing of successive doublings of a
#: cascade shrinks by δ ≈ 4.7 … 8.7 and the amplitude as its square root, so a
#: seed that starts a period-8 branch with the period-2 amplitude may already
#: lie past that branch's own doubling
PD_AMPLITUDE_RATIO = 3.0


def period_doubling_amplitude(opt, period: int) -> float:
    """The seed amplitude of a task of ``period`` 2n from a period doubling:
    ``seed_amplitude`` / PD_AMPLITUDE_RATIO^(log2(2n) − 1)."""
    k = max(0, int(round(np.log2(max(1, period)))) - 1)
    return float(opt.seed_amplitude / PD_AMPLITUDE_RATIO ** k)


def queue_period_doubling(ex, pattern: str, bif: int, u, direction, period: int) -> None:
    """Queue the branch of period 2 ``period`` at the period doubling ``bif``
    (point ``u`` on a branch of ``period``) if 2 ``period`` ≤ the option
    ``max_period``: one task, seed u + a·v along the unit −1 eigenvector v
    (a: :func:`period_doubling_amplitude`). Near the doubling the new
    branch's fixed points of the 2n-fold map are u ± a v + O(a²), the two
    signs the same orbit shifted by n maps, so one task follows the whole
    branch. Inside the caller's transaction."""
    if 2 * period > ex.opt.max_period:
        return
    if direction is None:
        ex.atlas.add_task(pattern, bif, u, np.zeros_like(np.asarray(u, float)), status="failed",
                          note="period doubling: no −1 eigenvector", period=2 * period)
        return
    v = np.asarray(direction, float)
    v = v / np.linalg.norm(v)
    a = period_doubling_amplitude(ex.opt, 2 * period)
    ex.atlas.add_task(pattern, bif, np.asarray(u, float) + a * v, v,
                      note=f"period doubling of a period-{period} branch", period=2 * period)


def other_stride_seed(fam, task: TaskRecord, amplitude: float):
    """(seed, tangent, signature) of the other sign u − a·v of a period-doubling
    task's seed u + a·v (``task.tangent`` = v), where that one's map fails:
    both start the same orbit of period 2n, n maps apart, but only one of
    them may be a state of the section (e.g. a double-stance section whose
    other leg is in the air at the touch-down on one side of the doubling).
    None for other tasks or where the other sign fails too."""
    if task.period == 1 or task.bifurcation_id is None:
        return None
    v = np.asarray(task.tangent, float)
    if not np.linalg.norm(v) > 0:
        return None
    v = v / np.linalg.norm(v)
    seed = np.asarray(task.seed, float) - 2 * amplitude * v
    try:
        return seed, -v, fam.signature(seed)
    except Exception:  # noqa: BLE001 - the task fails with the first sign's reason
        return None


def halves_meet(pmap, points: np.ndarray, amplitude: float) -> tuple[int, str]:
    """Where a branch of period n (``pmap`` the n-fold map, n even) meets the
    gaits of period n/2: the half-orbit difference D(z) = P^{n/2}(z) − z
    (P the one map) vanishes there. Returns (k, note): the branch keeps its
    points [0, k) — k = 0 if its first point is already of period n/2 (|D| <
    ``amplitude``/10: the seed collapsed back onto the branch it doubled from,
    the orbit is one of period n/2 traversed twice: the task fails), k <
    len(points) where D turns by more than 90° between two points (it passed
    through 0: the branch crossed a period doubling of a period-n/2 branch,
    beyond which it runs along its own image shifted by n/2 maps) or |D|
    falls below that tolerance; len(points) otherwise."""
    n = period_of(pmap)
    half = n // 2
    base = base_of(pmap)
    tol = 0.1 * amplitude
    prev = None
    for k, z in enumerate(points):
        try:
            D = IteratedMap(base, half).image(z) - z
        except MapFailure:
            return k, ""
        size = float(np.linalg.norm(D))
        if size < tol:
            if k == 0:
                return 0, (f"the seed collapsed onto a gait of period {half} (its two halves agree "
                           f"to {size:.1e}): not a branch of period {n}")
            return k, (f"meets a period doubling of a period-{half} branch (the orbit's halves "
                       f"agree to {size:.1e})")
        if prev is not None and float(D @ prev) < 0:
            return k, (f"meets a period doubling of a period-{half} branch (the orbit's halves "
                       f"trade places between points {k - 1} and {k})")
        prev = D
    return len(points), ""
