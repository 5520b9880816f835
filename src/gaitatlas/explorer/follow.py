"""Following one branch: a queued task (a seed and a direction at a
bifurcation) is continued by pseudo-arclength continuation, checked against
the stored branches, stored with its bifurcations, and the branch points on
it queue the branches that leave them."""

from __future__ import annotations

import numpy as np

from gaitatlas.atlas import BifurcationRecord, BranchRecord, PointRecord, TaskRecord
from gaitatlas.continuation import (BranchSwitchError, ContinuationError, ContinuationOptions,
                                    EvaluationFailure, Palc, Seed, StopReason, bifurcation_directions,
                                    continuation)
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.gaits.poincare import MapFailure

from .geometry import (bifurcation_on, distance_to_branches, distances_to_branches, find_bifurcation,
                       joins_stored_branch, relabelled_on_branch, retraces_stored_branch)
from .options import BRANCH_POINT_SV, MAX_RESIDUAL, PERIOD_DOUBLING_TOL
from .refine import extra_multiplier_distance, refine_branch_point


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


def run_task(ex, task: TaskRecord) -> None:
    """Follow the branch of ``task`` and store it (or mark the task a
    duplicate or failed). ``ex``: the :class:`~gaitatlas.explorer.Explorer`."""
    opt = ex.opt
    pattern = task.pattern
    ctx = ex.context(pattern)
    pmap, fam = ctx.pmap, ctx.family
    seed = np.array(task.seed)
    tangent = np.array(task.tangent)
    d, which = distance_to_branches(ctx.branch_points, seed)
    if which is not None and d < opt.duplicate_tol:
        _duplicate(ex, task, which, f"seed lies on branch {which} (distance {d:.2e})")
        return
    try:
        sig = fam.signature(seed)
    except Exception as exc:  # noqa: BLE001
        if isinstance(exc, EvaluationFailure):
            # a seed whose other leg lands after the section leg's touch-down
            # is, relabelled, a gait seen from the other leg's touch-down: if
            # that lies on a stored branch the task is a duplicate
            found = relabelled_on_branch(ex.model, pmap, ctx.branch_points, seed, fam.last_outcome,
                                         opt.duplicate_tol)
            if found is not None:
                which, d = found
                _duplicate(ex, task, which, f"{exc}; seen from the other leg's touch-down the seed lies on "
                                            f"branch {which} (distance {d:.2e})")
                return
        _failed(ex, task, f"seed map failed: {exc}")
        return
    budget = min(opt.max_points_per_branch, max(2, opt.max_points - ex.atlas.n_points()))
    prob = fam.problem(seed, reference_signature=sig)
    copts = ContinuationOptions(
        ds=opt.ds, ds_max=opt.ds_max, ds_min=1e-7, max_points=budget,
        newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
        limits={"energy": (0.0, opt.energy_max), "xd": (-opt.speed_max, opt.speed_max)},
    )
    try:
        br = continuation(prob, Palc(), copts, start=Seed(seed, tangent))
    except ContinuationError as exc:
        _failed(ex, task, f"start did not converge: {exc}")
        return
    jump = float(np.linalg.norm(br.points[0] - seed)) if len(br.points) else np.inf
    if task.bifurcation_id is not None and jump > 3 * opt.seed_amplitude:
        _failed(ex, task, f"the seed corrected onto a point {jump:.2e} away, not onto a branch "
                          "through the bifurcation")
        return
    recs: list[PointRecord] = []
    stop_reason = br.reason
    if stop_reason == "step size below minimum" and fam.last_failure:
        stop_reason = f"{stop_reason} ({fam.last_failure})"
    if br.stop_reason is StopReason.MIN_STEP and len(br.points):
        stop_reason += event_change_near(fam, br.points[-1])
    points = br.points
    # distance of every point to the branches stored before this one
    # (neither check below changes them)
    d_all, w_all = distances_to_branches(ctx.branch_points, np.asarray(br.points))
    joined = joins_stored_branch(d_all, w_all, opt.duplicate_tol)
    if joined is not None:
        k_join, which_join = joined
        points = br.points[:k_join + 1]
        stop_reason = f"rejoins branch {which_join} (from here on it would run along it)"
    kept = 0
    for k, u in enumerate(points):
        r = ex.record(ctx, u)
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
        bid = atlas.add_branch(BranchRecord(pattern, name, pmap.keys, stop_reason, parent_task=task.id), recs)
        ctx.branch_points[bid] = np.array(br.points[:kept])
        if task.bifurcation_id is not None:
            atlas.connect(task.bifurcation_id, bid, "start")
        if joined is not None:
            junction = bifurcation_on(atlas, pmap.keys, pattern, which_join, br.points[k_join],
                                      10 * opt.duplicate_tol)
            if junction is not None:
                atlas.connect(junction, bid, "on")
        for sp in br.special_points:
            if sp.index >= kept:
                continue
            kind = {"branch_point": "branch_point", "period_doubling": "period_doubling",
                    "fold": "fold"}.get(sp.kind)
            if kind is None:
                continue
            if task.bifurcation_id is not None and np.linalg.norm(sp.u - seed) < 3 * opt.seed_amplitude:
                continue  # the bifurcation this branch started from
            existing = find_bifurcation(atlas, pmap.keys, pattern, sp.u, kind, opt.duplicate_tol)
            if existing is not None:
                atlas.connect(existing, bid, "on")
                continue
            try:
                J = fam.monodromy(sp.u)
                mu = np.linalg.eigvals(J)
                e, v = pmap.energy(sp.u), fam.speed(sp.u)
            except Exception:  # noqa: BLE001
                continue
            eig = []
            if sp.null_space is not None:
                eig = [pmap.as_dict(sp.null_space[:, j]) for j in range(sp.null_space.shape[1])]
            if kind == "branch_point":
                # the parent's secant across the point: at a branch point
                # the continuation's own tangent is any vector of a 2-D null space
                k = int(sp.index)
                secant = br.points[min(k + 1, len(br.points) - 1)] - br.points[k]
                afam = ex.accurate_family(pattern)
                tries = ([refine_branch_point(afam, sp, opt.seed_amplitude, secant)]
                         if np.linalg.norm(secant) > 0 else [])
                if not tries or tries[0][2] is None or extra_multiplier_distance(tries[0][2]) > 1e-6:
                    tries.append(refine_branch_point(afam, sp, opt.seed_amplitude))
                u_bp, sigma2, J_bp = min(
                    tries, key=lambda r: np.inf if r[2] is None else extra_multiplier_distance(r[2]))
                if np.isfinite(sigma2):
                    sp.u[:] = u_bp
                    mu = np.linalg.eigvals(J_bp)
                    e, v = pmap.energy(sp.u), fam.speed(sp.u)
            else:
                sv = np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)
                sigma2 = float(sv[-2]) if sv.size >= 2 else float("nan")
            if kind == "branch_point" and not sigma2 <= BRANCH_POINT_SV:
                kind = "nonsmooth"
            if kind == "period_doubling" and not np.min(np.abs(mu + 1.0)) <= PERIOD_DOUBLING_TOL:
                kind = "nonsmooth"  # det(J + I) jumped sign: no multiplier passes −1
            bif = atlas.add_bifurcation(BifurcationRecord(
                kind, pattern, pmap.as_dict(sp.u), e, v, eig,
                [[float(x.real), float(x.imag)] for x in mu], bid, float(sp.index), sigma2))
            atlas.connect(bif, bid, "on")
            if kind == "branch_point":
                # both directions of the new branch, each its own task: one
                # side may not exist in this section (e.g. where the other
                # leg would land after the section's touch-down)
                d_new, note = switch_direction(prob, sp)
                if d_new is None:
                    atlas.add_task(pattern, bif, sp.u, sp.tangent, note=f"switching failed: {note}",
                                   status="failed")
                    continue
                for sign in (1.0, -1.0):
                    t_new = sign * d_new / np.linalg.norm(d_new)
                    atlas.add_task(pattern, bif, sp.u + opt.seed_amplitude * t_new, t_new, note=note)
        atlas.finish_task(task.id, "done", bid, "")
    ex.report(f"branch {bid}: {name}, {len(recs)} points, {stop_reason}")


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
