"""The explorer: grow a whole gait atlas from bouncing in place.

For each footfall pattern it scans bouncing in place for Floquet multipliers
crossing +1 (branch points) and −1 (period doublings), starts a branch in both
directions of every branch point's new null vector (the mirror-image forward
and backward gaits), follows each branch by pseudo-arclength continuation,
switches at every branch point it meets, queues the new branches, recognises
a branch reached a second time (from another bifurcation) and stores it once
with both connections. Everything goes into an :class:`~gaitatlas.atlas.Atlas`
file, one transaction per branch, so ``resume=True`` continues an interrupted
run exactly where it stopped.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Mapping

import numpy as np

from gaitatlas.atlas.store import Atlas, AtlasError, PointRecord
from gaitatlas.gaits.classify import classify, swing_oscillations
from gaitatlas.gaits.floquet import multipliers_and_stability
from gaitatlas.gaits.metrics import gait_metrics
from gaitatlas.models.biped.patterns import PATTERNS
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.models.biped.relabel import relabelled_state
from gaitatlas.gaits.scan import scan_in_place
from gaitatlas.gaits.scheduled import SCHEDULED_PATTERN, ScheduledStride
from gaitatlas.models.biped.section import LEFT_NOT_IN_STANCE, RIGHT_NOT_IN_STANCE
from gaitatlas.hybrid.model import ParameterError

from .branch import Seed, StopReason
from .driver import continuation
from .gaits import GaitFamily
from .options import ContinuationOptions
from .palc import Palc
from .problem import ContinuationError, EvaluationFailure
from .scheduled import (GRAZE_RATE, continue_beyond, flight_vanishing_gaits, scheduled_record,
                        trace_scheduled)
from .switching import BranchSwitchError, bifurcation_directions


# a branch-point candidate is genuine when J - I has a 2-D null space: its
# second-smallest singular value is at the finite-difference noise level
BRANCH_POINT_SV = 1e-4
# a period-doubling candidate is genuine when a multiplier is this close to −1
PERIOD_DOUBLING_TOL = 1e-4
# every stored point satisfies the full periodicity equations P(z) = z to this
MAX_RESIDUAL = 1e-9
# bifurcations are located and their multipliers computed with maps at
# rtol = atol = 1e-12 and central differences of this relative step (the
# integration error is smooth in the state, so it hardly reaches the
# differences; a larger step straddles the kinks of nearby event changes:
# 1e-5 gave 6e-6 instead of 2e-10 on the in-place branch points)
ACCURATE_FD_STEP = 1e-6


def extra_multiplier_distance(J: np.ndarray) -> float:
    """|μ − 1| of the multiplier second closest to +1 (the first is the
    family's trivial one): the extra multiplier of a branch point."""
    d = np.sort(np.abs(np.linalg.eigvals(J) - 1.0))
    return float(d[1]) if d.size > 1 else float("inf")


@dataclass(frozen=True)
class ExploreOptions:
    """Limits and numerics of an exploration (units: MODELS.md §0).

    ``energy_max`` and ``speed_max`` (|ẋ| at the section) bound every branch;
    ``max_swing_oscillations`` ends a branch where the swing leg oscillates
    more often per swing phase; ``max_points`` is the total point budget,
    ``max_points_per_branch`` and ``max_branches`` the other budgets.
    ``scheduled`` (biped, with the single-stance pattern) adds the branches of
    scheduled-touch-down gaits through every gait whose flight phase vanishes
    (grounded running; :mod:`gaitatlas.continuation.scheduled`).
    """

    patterns: tuple[str, ...] = tuple(PATTERNS)
    energy_max: float = 3.0
    speed_max: float = 3.0
    max_swing_oscillations: int = 3
    max_points: int = 20000
    max_points_per_branch: int = 250
    max_branches: int = 150
    scan_points: int = 300
    in_place_points: int = 60
    ds: float = 0.02
    ds_max: float = 0.08
    seed_amplitude: float = 0.01
    duplicate_tol: float = 2e-3
    fd_step: float = 1e-6
    scheduled: bool = True

    def __post_init__(self):
        def bad(name, rng):
            raise ParameterError(f"option {name}={getattr(self, name)!r} is outside its allowed range {rng}")

        for name in ("energy_max", "speed_max", "ds", "ds_max", "seed_amplitude", "duplicate_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                bad(name, "(0, inf)")
        for name in ("max_points", "max_points_per_branch", "max_branches", "scan_points",
                     "in_place_points"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                bad(name, "integers >= 1")
        if self.max_swing_oscillations < 0:
            bad("max_swing_oscillations", "integers >= 0")
        if not isinstance(self.scheduled, bool):
            bad("scheduled", "True or False")
        if self.ds > self.ds_max:
            raise ParameterError(f"option ds={self.ds} must not exceed ds_max={self.ds_max}")
        for p in self.patterns:
            if p not in PATTERNS:
                raise ParameterError(f"unknown pattern {p!r}; known: {', '.join(PATTERNS)}")

    def as_dict(self) -> dict:
        d = asdict(self)
        d["patterns"] = list(self.patterns)
        return d


@dataclass
class Progress:
    branches_done: int = 0
    queued: int = 0
    points: int = 0
    elapsed: float = 0.0
    message: str = ""


@dataclass
class _PatternContext:
    pmap: PoincareMap
    family: GaitFamily
    branch_points: dict[int, np.ndarray] = field(default_factory=dict)  # branch id -> points


class Explorer:
    def __init__(self, atlas: Atlas, model: str, params: Mapping[str, float] | None,
                 options: ExploreOptions, progress: Callable[[Progress], None] | None = None):
        self.atlas = atlas
        self.model = model
        self.params = dict(params or {})
        self.opt = options
        self.progress_cb = progress
        self.t0 = time.perf_counter()
        self.ctx: dict[str, _PatternContext] = {}
        for row in atlas.conn.execute("SELECT id, pattern FROM branches WHERE pattern IN (%s) ORDER BY id"
                                      % ",".join("?" * len(PATTERNS)), tuple(PATTERNS)):
            pts = [list(p["state"].values()) for p in atlas.points(row[0])]
            self._context(row[1]).branch_points[row[0]] = np.array(pts)

    # -- helpers -------------------------------------------------------------
    def _context(self, pattern: str) -> _PatternContext:
        if pattern not in self.ctx:
            pmap = PoincareMap(self.model, pattern, self.params)
            self.ctx[pattern] = _PatternContext(pmap, GaitFamily(pmap, self.opt.fd_step))
        return self.ctx[pattern]

    def _n_points(self) -> int:
        return self.atlas.conn.execute("SELECT COUNT(*) FROM points").fetchone()[0]

    def _n_branches(self) -> int:
        return self.atlas.conn.execute("SELECT COUNT(*) FROM branches").fetchone()[0]

    def _report(self, message: str = "") -> None:
        if self.progress_cb:
            q = self.atlas.conn.execute("SELECT COUNT(*) FROM tasks WHERE status='pending'").fetchone()[0]
            self.progress_cb(Progress(self._n_branches(), q, self._n_points(),
                                      time.perf_counter() - self.t0, message))

    def _record(self, ctx: _PatternContext, z: np.ndarray, residual: float | None = None) -> PointRecord | None:
        pmap, fam = ctx.pmap, ctx.family
        try:
            m = gait_metrics(pmap, z, samples_per_stride=240)
            J = fam.monodromy(z)
        except (MapFailure, EvaluationFailure):  # a failing point is skipped
            return None
        # the trivial +1 (family) and, for single stance, 0 are neutral
        mu, stable = multipliers_and_stability(J)
        if residual is None:
            residual = float(np.max(np.abs(fam.G(z))))
        return PointRecord(
            state=pmap.as_dict(z), energy=m.energy, speed=m.speed, stride_time=m.stride_time,
            stride_length=m.stride_length, residual=residual,
            multipliers=[[float(x.real), float(x.imag)] for x in mu], stable=stable,
            footfalls=[{"leg": f.leg, "touchdown": f.touchdown, "liftoff": f.liftoff} for f in m.footfalls],
            gait_class=classify(self.model, pmap.pattern.name, m, pmap.as_dict(z)),
            swing_oscillations=swing_oscillations(m.swing_reversals), humps=m.humps,
            signature=" ".join(fam.signature(z)),
        )

    def _distance_to_branches(self, pattern: str, u: np.ndarray) -> tuple[float, int | None]:
        d, which = self._distances_to_branches(pattern, np.asarray(u, float)[None, :])
        return float(d[0]), (None if which[0] < 0 else int(which[0]))

    def _distances_to_branches(self, pattern: str, us: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each row of ``us``: the distance to the nearest stored branch of
        the pattern (its polyline through the stored points) and that branch's
        id (−1 if none is stored)."""
        best = np.full(len(us), np.inf)
        which = np.full(len(us), -1)
        for bid, pts in self._context(pattern).branch_points.items():
            if len(pts) == 0:
                continue
            if len(pts) == 1:
                d = np.linalg.norm(us - pts[0], axis=1)
            else:
                a, ab = pts[:-1], pts[1:] - pts[:-1]
                den = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
                rel = us[:, None, :] - a[None, :, :]                      # (points, segments, dim)
                t = np.clip(np.einsum("psi,si->ps", rel, ab) / den, 0.0, 1.0)
                d = np.min(np.linalg.norm(rel - t[:, :, None] * ab[None], axis=2), axis=1)
            closer = d < best
            best[closer], which[closer] = d[closer], bid
        return best, which

    def _bifurcation_states(self, pattern: str, kind: str, branch_id: int | None = None):
        """(id, section vector) of every stored bifurcation of ``kind`` or
        ``nonsmooth`` in the pattern (only those on ``branch_id`` if given)."""
        keys = self._context(pattern).pmap.keys
        if branch_id is None:
            rows = self.atlas.conn.execute(
                "SELECT id, state FROM bifurcations WHERE pattern=? AND kind IN (?, 'nonsmooth')", (pattern, kind))
        else:
            rows = self.atlas.conn.execute(
                "SELECT b.id, b.state FROM bifurcations b JOIN connections c ON c.bifurcation_id = b.id "
                "WHERE c.branch_id=? AND b.kind IN (?, 'nonsmooth')", (branch_id, kind))
        for r in rows:
            s = json.loads(r[1])
            yield int(r[0]), np.array([s[k] for k in keys])

    def _bifurcation_on(self, pattern: str, branch_id: int, state: np.ndarray, radius: float) -> int | None:
        """The branch point (or nonsmooth point) of stored branch ``branch_id``
        nearest to ``state``, if closer than ``radius``."""
        near = [(float(np.linalg.norm(v - state)), bid)
                for bid, v in self._bifurcation_states(pattern, "branch_point", branch_id)]
        d, bid = min(near, default=(np.inf, None))
        return bid if d < radius else None

    def _find_bifurcation(self, pattern: str, state: np.ndarray, kind: str) -> int | None:
        for bid, v in self._bifurcation_states(pattern, kind):
            if np.linalg.norm(v - state) < self.opt.duplicate_tol:
                return bid
        return None

    # -- in-place families -----------------------------------------------------
    def seed_in_place(self, pattern: str) -> None:
        ctx = self._context(pattern)
        pmap = ctx.pmap
        scan = scan_in_place(self.model, pattern, self.params, points=self.opt.scan_points,
                             fd_step=self.opt.fd_step)
        # the in-place branch, up to the energy limit
        lo = scan.end_yd0 * (1 - 1e-4)
        yd_max = -np.sqrt(max(2 * (self.opt.energy_max - 1.0), 1e-6))
        lo = max(lo, yd_max)
        grid = np.linspace(-0.02, lo, self.opt.in_place_points)
        crossings = [c for c in scan.crossings if c.yd0 >= lo]
        grid = np.unique(np.concatenate([grid, [c.yd0 for c in crossings]]))[::-1]
        recs = []
        for yd in grid:
            r = self._record(ctx, pmap.vector({"yd": yd}))
            if r is not None:
                recs.append(r)
        conn = self.atlas.conn
        with conn:
            bid = self.atlas.add_branch(pattern, f"{recs[0].gait_class if recs else 'in place'} ({pattern})",
                                        pmap.keys, "complete",
                                        f"energy limit {self.opt.energy_max:g}" if lo == yd_max else scan.end_reason,
                                        recs, None)
            ctx.branch_points[bid] = np.array([list(r.state.values()) for r in recs])
            for c in crossings:
                z = pmap.vector({"yd": c.yd0})
                kind = "branch_point" if c.multiplier == 1 else "period_doubling"
                v = np.array([c.eigenvector.get(k, 0.0) for k in pmap.keys])
                e = pmap.energy(z)
                J, _ = self._accurate_map(pattern).jacobian(z, ACCURATE_FD_STEP)
                sv = np.linalg.svd(J - np.eye(J.shape[0]) if kind == "branch_point"
                                   else J + np.eye(J.shape[0]), compute_uv=False)
                mu = np.linalg.eigvals(J)
                bif = self.atlas.add_bifurcation(
                    kind, pattern, pmap.as_dict(z), e, 0.0, [pmap.as_dict(v)],
                    [[float(x.real), float(x.imag)] for x in mu], bid, None,
                    float(sv[-2] if kind == "branch_point" else sv[-1]))
                self.atlas.connect(bif, bid, "on")
                if kind == "branch_point":
                    for sign in (1.0, -1.0):
                        tangent = sign * v / np.linalg.norm(v)
                        seed = z + self.opt.seed_amplitude * tangent
                        self.atlas.add_task(pattern, bif, seed, tangent,
                                            note="forward" if sign > 0 else "backward")
        self._report(f"scanned {pattern}: {len(crossings)} crossings")

    # -- following one branch ------------------------------------------------
    def run_task(self, task) -> None:
        pattern = task["pattern"]
        ctx = self._context(pattern)
        pmap, fam = ctx.pmap, ctx.family
        seed = np.array(json.loads(task["seed"]))
        tangent = np.array(json.loads(task["tangent"]))
        conn = self.atlas.conn
        d, which = self._distance_to_branches(pattern, seed)
        if which is not None and d < self.opt.duplicate_tol:
            with conn:
                if task["bifurcation_id"] is not None:
                    self.atlas.connect(task["bifurcation_id"], which, "start")
                self.atlas.finish_task(task["id"], "duplicate", which,
                                       f"seed lies on branch {which} (distance {d:.2e})")
            return
        try:
            sig = fam.signature(seed)
        except Exception as exc:  # noqa: BLE001
            if isinstance(exc, EvaluationFailure) and self._relabelled_duplicate(
                    task, pattern, seed, fam.last_outcome, str(exc)):
                return
            with conn:
                self.atlas.finish_task(task["id"], "failed", None, f"seed map failed: {exc}")
            return
        budget = min(self.opt.max_points_per_branch, max(2, self.opt.max_points - self._n_points()))
        prob = fam.problem(seed, reference_signature=sig)
        opts = ContinuationOptions(
            ds=self.opt.ds, ds_max=self.opt.ds_max, ds_min=1e-7, max_points=budget,
            newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
            limits={"energy": (0.0, self.opt.energy_max), "xd": (-self.opt.speed_max, self.opt.speed_max)},
        )
        try:
            br = continuation(prob, Palc(), opts, start=Seed(seed, tangent))
        except ContinuationError as exc:
            with conn:
                self.atlas.finish_task(task["id"], "failed", None, f"start did not converge: {exc}")
            return
        jump = float(np.linalg.norm(br.points[0] - seed)) if len(br.points) else np.inf
        if task["bifurcation_id"] is not None and jump > 3 * self.opt.seed_amplitude:
            with conn:
                self.atlas.finish_task(task["id"], "failed", None,
                                       f"the seed corrected onto a point {jump:.2e} away, not onto a branch "
                                       "through the bifurcation")
            return
        recs: list[PointRecord] = []
        stop_reason = br.reason
        if stop_reason == "step size below minimum" and fam.last_failure:
            stop_reason = f"{stop_reason} ({fam.last_failure})"
        if br.stop_reason is StopReason.MIN_STEP and len(br.points):
            stop_reason += self._event_change_near(fam, br.points[-1])
        points = br.points
        # distance of every point to the branches stored before this one
        # (neither check below changes them)
        d_all, w_all = self._distances_to_branches(pattern, np.asarray(br.points))
        joined = self._joins_stored_branch(d_all, w_all)
        if joined is not None:
            k_join, which_join = joined
            points = br.points[:k_join + 1]
            stop_reason = f"rejoins branch {which_join} (from here on it would run along it)"
        kept = 0
        for k, u in enumerate(points):
            r = self._record(ctx, u)
            if r is None:
                continue
            if not r.residual <= MAX_RESIDUAL:
                stop_reason = (f"periodicity residual {r.residual:.1e} > {MAX_RESIDUAL:g} "
                               "(the section's placement of a landing leg is not energy-exact)")
                break
            if r.swing_oscillations > self.opt.max_swing_oscillations:
                stop_reason = f"more than {self.opt.max_swing_oscillations} swing oscillations"
                break
            recs.append(r)
            kept = k + 1
        if not recs:
            with conn:
                self.atlas.finish_task(task["id"], "failed", None, f"no valid points ({stop_reason})")
            return
        # a branch met a second time from its other end is one branch
        # a seed whose correction fell back onto a stored branch (the switching
        # direction was poor) re-traces it: store only the connection
        retraced = self._retraces_stored_branch(d_all, w_all)
        if retraced is not None:
            which, dist = retraced
            with conn:
                if task["bifurcation_id"] is not None:
                    self.atlas.connect(task["bifurcation_id"], which, "start")
                self.atlas.finish_task(task["id"], "duplicate", which,
                                       f"the branch from this seed runs along branch {which} "
                                       f"(distance {dist:.2e})")
            return
        name = self._branch_name(recs)
        with conn:
            bid = self.atlas.add_branch(pattern, name, pmap.keys, "complete", stop_reason, recs, task["id"])
            ctx.branch_points[bid] = np.array(br.points[:kept])
            if task["bifurcation_id"] is not None:
                self.atlas.connect(task["bifurcation_id"], bid, "start")
            if joined is not None:
                junction = self._bifurcation_on(pattern, which_join, br.points[k_join], 10 * self.opt.duplicate_tol)
                if junction is not None:
                    self.atlas.connect(junction, bid, "on")
            for sp in br.special_points:
                if sp.index >= kept:
                    continue
                kind = {"branch_point": "branch_point", "period_doubling": "period_doubling",
                        "fold": "fold"}.get(sp.kind)
                if kind is None:
                    continue
                if task["bifurcation_id"] is not None and np.linalg.norm(sp.u - seed) < 3 * self.opt.seed_amplitude:
                    continue  # the bifurcation this branch started from
                existing = self._find_bifurcation(pattern, sp.u, kind)
                if existing is not None:
                    self.atlas.connect(existing, bid, "on")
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
                    tries = [self._refine_branch_point(ctx, prob, sp, secant)] if np.linalg.norm(secant) > 0 else []
                    if not tries or tries[0][2] is None or extra_multiplier_distance(tries[0][2]) > 1e-6:
                        tries.append(self._refine_branch_point(ctx, prob, sp))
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
                bif = self.atlas.add_bifurcation(
                    kind, pattern, pmap.as_dict(sp.u), e, v, eig,
                    [[float(x.real), float(x.imag)] for x in mu], bid, float(sp.index), sigma2)
                self.atlas.connect(bif, bid, "on")
                if kind == "branch_point":
                    # both directions of the new branch, each its own task: one
                    # side may not exist in this section (e.g. where the other
                    # leg would land after the section's touch-down)
                    d_new, note = self._switch_direction(prob, sp)
                    if d_new is None:
                        self.atlas.add_task(pattern, bif, sp.u, sp.tangent, note=f"switching failed: {note}")
                        conn.execute("UPDATE tasks SET status='failed' WHERE id=last_insert_rowid()")
                        continue
                    for sign in (1.0, -1.0):
                        t_new = sign * d_new / np.linalg.norm(d_new)
                        self.atlas.add_task(pattern, bif, sp.u + self.opt.seed_amplitude * t_new,
                                            t_new, note=note)
            self.atlas.finish_task(task["id"], "done", bid, "")
        self._report(f"branch {bid}: {name}, {len(recs)} points, {stop_reason}")

    def _joins_stored_branch(self, d: np.ndarray, which: np.ndarray) -> tuple[int, int] | None:
        """(k, id) if the branch, after it has left every stored branch, comes
        back onto stored branch ``id`` at its point k and runs along it for
        three points: a branch that leaves one branch and rejoins it (or
        another). There PALC slides onto the stored branch (the other half of
        the new branch may not exist in this section, e.g. where the other leg
        would land after the section's touch-down), so the branch ends at the
        junction and the bifurcation there connects the two. ``d``, ``which``:
        each point's distance to the nearest stored branch and its id (−1:
        none). None otherwise."""
        tol = self.opt.duplicate_tol
        if len(d) < 4:
            return None
        away = np.flatnonzero(d > 10 * tol)
        if away.size == 0:
            return None
        for k in range(int(away[0]) + 1, len(d) - 2):
            if np.all(d[k:k + 3] < tol) and which[k] >= 0 and np.all(which[k:k + 3] == which[k]):
                return k, int(which[k])
        return None

    def _retraces_stored_branch(self, d: np.ndarray, which: np.ndarray) -> tuple[int, float] | None:
        """(id, distance) if the branch re-traces stored branch ``id``: a branch
        met a second time from its other end, or a seed whose correction fell
        back onto a stored branch (the switching direction was poor). Its first
        point and its fourth lie on that branch — or its points 3 … 7 do (the
        first ones may still be nearer the parent, as where a branch is reached
        again at the far branch point where it rejoins its parent). ``d``,
        ``which`` as in :meth:`_joins_stored_branch`."""
        tol = self.opt.duplicate_tol
        if len(d) >= 8 and np.all(d[3:8] < tol) and np.all(which[3:8] == which[3]) and which[3] >= 0:
            return int(which[3]), float(d[3:8].max())
        k = min(3, len(d) - 1)
        if which[k] >= 0 and which[k] == which[0] and max(d[k], d[0]) < tol:
            return int(which[k]), float(max(d[k], d[0]))
        return None

    def _relabelled_duplicate(self, task, pattern: str, seed: np.ndarray, outcome, reason: str) -> bool:
        """A seed whose other leg lands after the section leg's touch-down
        (the map's ``outcome`` has the section's LEFT/RIGHT_NOT_IN_STANCE
        code) is, relabelled, a gait seen from the other leg's touch-down
        (gaits/relabel.py); if that lies on a stored branch, the bifurcation
        connects to it and the task is a duplicate. True if so."""
        leg = {LEFT_NOT_IN_STANCE: "l", RIGHT_NOT_IN_STANCE: "r"}.get(getattr(outcome, "section_code", None))
        if leg is None:
            return False
        try:
            z = relabelled_state(self._context(pattern).pmap, seed, leg)
        except (MapFailure, ParameterError, ValueError):
            return False
        if z is None:
            return False
        d, which = self._distance_to_branches(pattern, z)
        if which is None or not d < 2 * self.opt.duplicate_tol:
            return False
        with self.atlas.conn:
            if task["bifurcation_id"] is not None:
                self.atlas.connect(task["bifurcation_id"], which, "start")
            self.atlas.finish_task(task["id"], "duplicate", which,
                                   f"{reason}; seen from the other leg's touch-down the seed lies on "
                                   f"branch {which} (distance {d:.2e})")
        return True

    def _event_change_near(self, fam: GaitFamily, z: np.ndarray) -> str:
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

    @staticmethod
    def _switch_direction(prob, sp):
        """The new branch's direction at a branch point, and a note.

        The algebraic bifurcation equation needs the map twice differentiable
        at the branch point. Where the branch point sits on a kink of the map
        (two events that part there, e.g. the legs' lift-offs on a split
        in-place orbit) the second differences are dominated by the kink and
        the equation has no real roots; there the new branch leaves along the
        null direction orthogonal to the old tangent (exact for the
        symmetry-breaking pitchforks of these in-place families), and the
        start check in :meth:`run_task` rejects a seed that does not correct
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

    def _accurate_map(self, pattern: str) -> PoincareMap:
        key = ("accurate", pattern)
        if key not in self.ctx:
            self.ctx[key] = PoincareMap(self.model, pattern, self.params, rtol=1e-12, atol=1e-12)
        return self.ctx[key]

    def _accurate_family(self, pattern: str) -> GaitFamily:
        key = ("accurate family", pattern)
        if key not in self.ctx:
            self.ctx[key] = GaitFamily(self._accurate_map(pattern), ACCURATE_FD_STEP)
        return self.ctx[key]

    def _refine_branch_point(self, ctx, prob, sp, direction=None):
        """The branch point, located with tightly integrated maps.

        The continuation detects a branch point by a sign change of the
        bordered determinant of its finite-difference Jacobian at the default
        tolerances, which places it only roughly: on the split in-place
        branches the extra multiplier moves by 0.02 per 0.001 of arclength.
        Here the branch near the detected point is corrected with maps at
        rtol = atol = 1e-12 and two estimates are made: (1) the root of
        τ(s) (:meth:`_tau_roots`), its sign change searched within ±5e-4,
        ±0.002 and then ±4 seed amplitudes of pseudo-arclength; (2) the
        minimum of σ₂(J − I). The one whose extra multiplier is closer to +1
        is kept; where the map is only piecewise smooth at the point the same
        root search also runs on each smooth piece (see below). Returns
        (point, σ₂ there, the monodromy used); σ₂ = nan and J = None if every
        search failed.

        On the split in-place orbits both legs lift off together, so a
        perturbation that parts them lands on one of two smooth pieces of the
        map and a central difference averages their derivatives. Each piece
        has the parent branch as fixed points and its own branch point; the
        new branch on that side leaves from it. There τ is formed with each
        piece's one-sided monodromy (GaitFamily.side_monodromy).
        """
        from scipy.optimize import minimize_scalar

        from .corrector import NewtonFailure, newton_correct

        pattern = ctx.pmap.pattern.name
        afam = self._accurate_family(pattern)
        aprob = afam.problem(sp.u)
        t = sp.tangent if direction is None else np.asarray(direction, float)
        t = t / np.linalg.norm(t)
        cache: dict[float, np.ndarray] = {}
        failures = (NewtonFailure, MapFailure, EvaluationFailure, ContinuationError, np.linalg.LinAlgError)

        def point(sg):
            """The branch point at pseudo-arclength sg from sp.u along t."""
            sg = float(sg)
            if sg not in cache:
                cache[sg] = newton_correct(aprob, sp.u + sg * t, t, sp.u, sg, 5e-11, 30)[0]
            return cache[sg]

        candidates = self._tau_roots(afam, point, t, (0.0005, 0.002, 4.0 * self.opt.seed_amplitude),
                                     [afam.monodromy], failures)
        if not candidates or extra_multiplier_distance(candidates[0][1]) > 1e-6:
            found = {}

            def f(sg):
                try:
                    u = point(sg)
                    J = afam.monodromy(u)
                except failures:
                    return 1.0
                val = float(np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)[-2])
                found[sg] = (u, J)
                return val

            try:
                width = 4.0 * self.opt.seed_amplitude
                minimize_scalar(f, bounds=(-width, width), method="bounded", options={"xatol": 1e-10, "maxiter": 80})
                f(0.0)
                candidates += list(found.values())
            except (ValueError, RuntimeError):
                pass
        if not candidates:
            return sp.u, float("nan"), None
        best = min(candidates, key=lambda uJ: extra_multiplier_distance(uJ[1]))
        if extra_multiplier_distance(best[1]) > 1e-6:
            try:  # the pieces met next to the best estimate so far (on the branch)
                orders = afam.kink_orders(best[0])
            except failures:
                orders = set()
            if len(orders) > 1:
                pieces = [lambda u, o=o: afam.side_monodromy(u, o) for o in sorted(orders)]
                candidates += self._tau_roots(afam, point, t, (0.002, 0.0005, 0.0002), pieces, failures)
                best = min(candidates, key=lambda uJ: extra_multiplier_distance(uJ[1]))
        u, J = best
        return u, float(np.linalg.svd(J - np.eye(J.shape[0]), compute_uv=False)[-2]), J

    @staticmethod
    def _tau_roots(afam, point, t, widths, monodromies, failures):
        """Branch points as roots of τ(s) = det[[J − I, ∇E], [tᵀ, 0]].

        τ is zero exactly where a second multiplier reaches +1 (the energy
        gradient spans what the range of J − I misses on the branch, so τ is
        smooth in s). Points corrected right at a branch point are
        ill-determined along the new branch (the bordered Jacobian is singular
        there), so for each width the branch is sampled by ``point(s)`` at
        regular points 1/4 … 1 width away on both sides, interpolated, and
        τ's sign change nearest s = 0 on the interpolant refined by Brent's
        method, once for each monodromy function in ``monodromies``. Returns
        the (point, monodromy) pairs whose periodicity residual is at most
        MAX_RESIDUAL, from the first width that gives any.
        """
        from scipy.optimize import brentq

        for width in widths:
            ss = np.concatenate([-width * np.linspace(1.0, 0.25, 4), width * np.linspace(0.25, 1.0, 4)])
            try:
                us = np.array([point(x) for x in ss])
            except failures:
                continue  # the branch ends (e.g. a fall) within this width
            coef = np.polynomial.polynomial.polyfit(ss, us, len(ss) - 1)
            out = []
            for monodromy in monodromies:
                def tau(x, monodromy=monodromy):
                    u = np.polynomial.polynomial.polyval(x, coef)
                    J = monodromy(u)
                    m = J.shape[0]
                    A = np.zeros((m + 1, m + 1))
                    A[:m, :m] = J - np.eye(m)
                    A[:m, m] = afam.energy_gradient(u)
                    A[m, :m] = t
                    return float(np.linalg.det(A))

                try:
                    vals = [(float(x), tau(x)) for x in np.linspace(-width, width, 9)]
                    brackets = [(a, b) for (a, fa), (b, fb) in zip(vals[:-1], vals[1:]) if fa * fb < 0]
                    if not brackets:
                        continue
                    a, b = min(brackets, key=lambda ab: min(abs(ab[0]), abs(ab[1])))
                    root = brentq(tau, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=100)
                    u = np.polynomial.polynomial.polyval(root, coef)
                    if float(np.max(np.abs(afam.G(u)))) <= MAX_RESIDUAL:
                        out.append((u, monodromy(u)))
                except failures + (ValueError, RuntimeError):
                    continue
            if out:
                return out
        return []

    @staticmethod
    def _branch_name(recs: list[PointRecord]) -> str:
        """The gait classes along the branch in the order they appear (a
        branch may pass several: 4-beat hopping → skipping → walking), its
        direction and the swing oscillations of its main class."""
        classes: dict[str, int] = {}
        order: list[str] = []
        for r in recs:
            if r.gait_class not in classes:
                order.append(r.gait_class)
            classes[r.gait_class] = classes.get(r.gait_class, 0) + 1
        main = max(classes, key=classes.get)
        osc = sorted({r.swing_oscillations for r in recs if r.gait_class == main})
        if main.endswith("in place"):
            # mirror images of an in-place branch differ in which leg leads
            split = [r.state.get("alpha_l", 0.0) - r.state.get("alpha_r", 0.0) for r in recs]
            med = float(np.median(split))
            direction = ("left leg in front" if med > 0 else "right leg in front") if abs(med) > 1e-9 else ""
        else:
            direction = "forward" if np.median([r.speed for r in recs]) >= 0 else "backward"
        label = ", ".join(x for x in (" → ".join(order), direction) if x)
        if osc and main not in ("hopping in place", "running in place"):
            label += f", {osc[len(osc) // 2]} swing osc."
        return label

    # -- the whole run ---------------------------------------------------------
    def run(self) -> None:
        for pattern in self.opt.patterns:
            seeded = self.atlas.conn.execute(
                "SELECT 1 FROM branches WHERE pattern=? AND parent_task IS NULL", (pattern,)).fetchone()
            if seeded is None:
                self.seed_in_place(pattern)
        while True:
            tasks = self.atlas.pending_tasks()
            if not tasks:
                break
            if self._n_points() >= self.opt.max_points or self._n_branches() >= self.opt.max_branches:
                self._report("budget reached")
                break
            self.run_task(tasks[0])
        if not self.atlas.pending_tasks():
            if (self.opt.scheduled and self.model == "biped" and "symmetric-single-stance" in self.opt.patterns
                    and self.atlas.meta().get("scheduled_done") != "1"):
                self.scheduled_stage()
            self.atlas.set_status("complete")

    # -- scheduled touch-down gaits (grounded running) ----------------------------
    def scheduled_stage(self) -> None:
        """Branches of :class:`~gaitatlas.gaits.scheduled.ScheduledStride`
        through every gait whose flight phase vanishes, each with its period
        doublings; one transaction, so an interrupted stage is redone on resume."""
        stride = ScheduledStride(self.params)
        budget = max(2, min(self.opt.max_points_per_branch, self.opt.max_points - self._n_points()))
        stored: list[np.ndarray] = []
        conn = self.atlas.conn
        with conn:
            for u0 in flight_vanishing_gaits(stride, speed_max=self.opt.speed_max,
                                             energy_max=self.opt.energy_max):
                if any(np.min(np.linalg.norm(pts - u0, axis=1)) < self.opt.duplicate_tol for pts in stored):
                    continue
                if self._n_branches() >= self.opt.max_branches:
                    break
                trace = trace_scheduled(stride, u0, energy_max=self.opt.energy_max, speed_max=self.opt.speed_max,
                                        max_points=budget)
                stop = f"low-speed end: {trace.reasons[0]}; high-speed end: {trace.reasons[1]}"
                if self._store_scheduled(stride, trace, "", stop, min_points=1) is not None:
                    stored.append(trace.points)
            self._beyond_landing_grazes(stride, budget)
            conn.execute("INSERT OR REPLACE INTO meta VALUES ('scheduled_done', '1')")

    def _store_scheduled(self, stride, trace, name_suffix: str, stop: str, min_points: int):
        """Store a scheduled branch (its points that evaluate and are periodic to
        MAX_RESIDUAL) with its period doublings; (branch id, records), or None
        if fewer than ``min_points`` points are left."""
        recs = [scheduled_record(stride, u) for u in trace.points]
        keep = [i for i, r in enumerate(recs) if r is not None and r.residual <= MAX_RESIDUAL]
        recs = [recs[i] for i in keep]
        if len(recs) < min_points:
            return None
        name = self._branch_name(recs) + name_suffix
        bid = self.atlas.add_branch(SCHEDULED_PATTERN, name, stride.keys, "complete", stop, recs, None)
        for pd in trace.period_doublings:
            idx = float(np.searchsorted(keep, pd.index))
            bif = self.atlas.add_bifurcation(
                "period_doubling", SCHEDULED_PATTERN, stride.as_dict(pd.u), stride.energy(pd.u), pd.speed,
                [], [[float(x.real), float(x.imag)] for x in pd.multipliers], bid, idx, None)
            self.atlas.connect(bif, bid, "on")
        self._report(f"branch {bid}: {name}, {len(recs)} points")
        return bid, recs

    def _beyond_landing_grazes(self, stride, budget: int) -> None:
        """Single-stance branches that end where the landing becomes a graze
        continue, with scheduled landings, past it (landing from below); the
        junction is stored as a ``landing_graze`` bifurcation of both."""
        for b in self.atlas.branches():
            if b["pattern"] != "symmetric-single-stance" or b["points"] < 2:
                continue
            if "limit" in (b["stop_reason"] or "") or self._n_branches() >= self.opt.max_branches:
                continue
            pts = self.atlas.points(b["id"])
            try:
                u_end = stride.from_section(b["pattern"], pts[-1])
                u_before = stride.from_section(b["pattern"], pts[-2])
                rate = stride.landing_foot_rate(u_end)
            except (EvaluationFailure, ParameterError):
                continue
            if not abs(rate) < GRAZE_RATE:
                continue
            trace = continue_beyond(stride, u_end, u_before, energy_max=self.opt.energy_max,
                                    speed_max=self.opt.speed_max, max_points=budget)
            stop = f"start: {trace.reasons[0]} (branch {b['id']}); end: {trace.reasons[1]}"
            stored = self._store_scheduled(stride, trace, ", past a landing graze", stop, min_points=2)
            if stored is None:
                continue
            bid, recs = stored
            u0 = trace.points[0]
            bif = self.atlas.add_bifurcation("landing_graze", SCHEDULED_PATTERN, stride.as_dict(u0),
                                             stride.energy(u0), recs[0].speed, [], recs[0].multipliers,
                                             bid, 0.0, None)
            self.atlas.connect(bif, b["id"], "on")
            self.atlas.connect(bif, bid, "start")
            self.atlas.conn.execute(
                "UPDATE branches SET stop_reason = stop_reason || ? WHERE id=?",
                (f"; there the landing becomes tangential (landing foot height rate {rate:+.1e}): "
                 f"landing graze {bif}, continued with scheduled landings as branch {bid}", b["id"]))


def explore(
    path,
    model: str = "biped",
    params: Mapping[str, float] | None = None,
    options: ExploreOptions | None = None,
    *,
    resume: bool = False,
    progress: Callable[[Progress], None] | None = None,
) -> Atlas:
    """Explore the gait atlas of ``model`` into the SQLite file ``path``."""
    options = options or ExploreOptions()
    from gaitatlas.hybrid.simulate import model_spec

    spec = model_spec(model)
    p = spec.params_dict(spec.params(params))
    if resume:
        atlas = Atlas.open(path, writable=True)
        meta = atlas.meta()
        if meta.get("model") != spec.name:
            atlas.close()
            raise AtlasError(f"{path} is an atlas of model {meta.get('model')!r}, not {spec.name!r}")
        if meta.get("params") != p:
            atlas.close()
            raise AtlasError(f"{path} was explored with parameters {meta.get('params')}, not {p}")
        saved = meta.get("options") or {}
        options = ExploreOptions(**{**saved, "patterns": tuple(saved.get("patterns", options.patterns))})
    else:
        atlas = Atlas.create(path, spec.name, spec.version, p, options.as_dict())
    ex = Explorer(atlas, spec.name, p, options, progress)
    ex.run()
    return atlas
