"""The explorer: grow a whole gait atlas from the model's in-place motions.

For each footfall pattern it scans the model's starting family (bouncing in
place) for Floquet multipliers crossing +1 (branch points) and −1 (period
doublings), starts a branch in both directions of every branch point's new
null vector (the mirror-image forward and backward gaits), follows each
branch by pseudo-arclength continuation, switches at every branch point it
meets, queues the new branches, recognises a branch reached a second time
(from another bifurcation) and stores it once with both connections; where a
branch ends because its footfall sequence changes it goes on past the change,
in the same pattern or another one (:mod:`.crossing`, docs/models.md M10);
then it runs the model's own stages (``explore_stages()``), and then the
branches of period 2, 4, … that its period doublings queued (docs/models.md
M12, :mod:`gaitatlas.gaits.iterated`). Everything goes into an
:class:`~gaitatlas.atlas.Atlas` file, one transaction per branch, so
``resume=True`` continues an interrupted run exactly where it stopped.

The parts: :mod:`.options`, :mod:`.seeding`, :mod:`.follow`, :mod:`.crossing`,
:mod:`.geometry`, :mod:`.refine`, :mod:`.naming`, :mod:`.records`.
"""

from __future__ import annotations

import contextlib
import json
import time
from pathlib import Path
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np

from gaitatlas.atlas import Atlas, AtlasError, PointRecord
from gaitatlas.atlas.store import RESUMABLE_OPTIONS
from gaitatlas.continuation.gaits import GaitFamily
from gaitatlas.gaits.iterated import IteratedMap, iterate
from gaitatlas.gaits.poincare import PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.models import get_model
from gaitatlas.models.base import StartingFamily

from .follow import EVALUATION_FAILURES, describe_failure, remember_stored_partners, run_task
from .geometry import OrbitPolylines, orbit_images
from .workers import check_workers, run_parallel, start_pool, worker_pool
from .naming import branch_name
from .options import ACCURATE_FD_STEP, ExploreOptions
from .records import point_record
from .seeding import scans_in_parallel, seed_in_place
from .unbranched import note_unbranched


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


class BranchComputer:
    """What computing a branch needs and nothing of the atlas: the model
    (a name or a :class:`~gaitatlas.models.base.Model`), the parameters,
    the options (patterns resolved) and per pattern its map and gait family
    (:meth:`context`, :meth:`accurate_map`, :meth:`accurate_family`,
    :meth:`record`, :meth:`branch_name`). A worker process of a parallel
    exploration holds one (:mod:`.workers`)."""

    def __init__(self, model, params: Mapping[str, float] | None, options: ExploreOptions):
        self.model = get_model(model)
        self.model_name = self.model.name
        self.params = dict(params or {})
        self.opt = options.for_model(self.model)
        self.ctx: dict = {}

    def context(self, pattern: str, period: int = 1) -> _PatternContext:
        """The map, gait family and stored branch points of ``pattern``; for
        gaits of ``period`` n > 1 those of the n-fold map
        (:class:`~gaitatlas.gaits.iterated.IteratedMap`), whose stored
        branches are compared as orbits (:class:`~.geometry.OrbitPolylines`)."""
        if period != 1:
            key = (pattern, int(period))
            if key not in self.ctx:
                base = self.context(pattern).pmap
                pmap = IteratedMap(base, int(period))
                self.ctx[key] = _PatternContext(pmap, GaitFamily(pmap, self.opt.fd_step, self.opt.jacobian),
                                                OrbitPolylines(orbit_images(base, int(period))))
            return self.ctx[key]
        if pattern not in self.ctx:
            pmap = PoincareMap(self.model_name, pattern, self.params)
            self.ctx[pattern] = _PatternContext(pmap, GaitFamily(pmap, self.opt.fd_step, self.opt.jacobian))
        return self.ctx[pattern]

    def accurate_map(self, pattern: str, period: int = 1) -> PoincareMap:
        """The map of ``pattern`` integrated at rtol = atol = 1e-12 (its
        n-fold iterate for ``period`` n)."""
        key = ("accurate", pattern)
        if key not in self.ctx:
            self.ctx[key] = PoincareMap(self.model_name, pattern, self.params, rtol=1e-12, atol=1e-12)
        return iterate(self.ctx[key], int(period))

    def accurate_family(self, pattern: str, period: int = 1) -> GaitFamily:
        """The gait family of :meth:`accurate_map` (central differences of step ACCURATE_FD_STEP)."""
        key = ("accurate family", pattern) if period == 1 else ("accurate family", pattern, int(period))
        if key not in self.ctx:
            self.ctx[key] = GaitFamily(self.accurate_map(pattern, period), ACCURATE_FD_STEP,
                                       self.opt.jacobian)
        return self.ctx[key]

    def record(self, ctx: _PatternContext, z: np.ndarray, residual: float | None = None) -> PointRecord | None:
        """The atlas record of the gait at ``z`` of the pattern of ``ctx`` (None if it fails)."""
        return point_record(self.model, ctx.pmap, ctx.family, z, residual)

    def branch_name(self, recs: list[PointRecord]) -> str:
        return branch_name(self.model, recs)

    def report(self, message: str = "") -> None:
        """A progress message (none in a worker process: the explorer's own shows them)."""

    def starting_family(self, pattern: str) -> StartingFamily:
        """The model's starting family of ``pattern`` (the default one, bouncing
        in place along ẏ, if the model declares none for it)."""
        for fam in self.model.starting_families():
            if fam.pattern == pattern:
                return fam
        return StartingFamily(pattern)


class Explorer(BranchComputer):
    """One exploration of ``model`` (a name or a
    :class:`~gaitatlas.models.base.Model`) into ``atlas``, with ``workers``
    processes computing branches (1: all in this process).

    What the parts and the model's stages use: ``atlas``, ``model`` (the
    Model), ``model_name``, ``params``, ``opt`` (the
    :class:`~gaitatlas.explorer.ExploreOptions`, patterns resolved),
    :meth:`context`, :meth:`accurate_map`, :meth:`accurate_family`,
    :meth:`record`, :meth:`branch_name`, :meth:`report`.
    """

    def __init__(self, atlas: Atlas, model, params: Mapping[str, float] | None,
                 options: ExploreOptions, progress: Callable[[Progress], None] | None = None,
                 workers: int = 1, pool=None, profiler=None):
        super().__init__(model, params, options)
        self._given_pool = pool
        #: the :class:`~.profile.Profiler` of a profiled run (docs/models.md M42), or None
        self.profiler = profiler
        self.atlas = atlas
        self.workers = check_workers(workers)
        self.progress_cb = progress
        self.t0 = time.perf_counter()
        for b in atlas.branch_records(tuple(self.model.gait_layer().patterns)):
            pts = [list(p["state"].values()) for p in atlas.points(b.id)]
            self.context(b.pattern, b.period).branch_points[b.id] = np.array(pts)
        remember_stored_partners(self)   # (a resumed run: the images of branches stored before it)

    def report(self, message: str = "") -> None:
        if self.progress_cb:
            self.progress_cb(Progress(self.atlas.n_branches(), self.atlas.pending_count(), self.atlas.n_points(),
                                      time.perf_counter() - self.t0, message))

    def budget_reached(self) -> bool:
        if (self.atlas.n_points() >= self.opt.max_points
                or self.atlas.n_branches(self.opt.branch_budget or "stored") >= self.opt.max_branches):
            self.report("budget reached")
            return True
        return False

    # -- the whole run ---------------------------------------------------------
    def run(self) -> None:
        """The whole exploration; with more than one worker, one pool of
        worker processes serves the in-place scans and every branch."""
        self.pool = None
        with contextlib.ExitStack() as stack:
            if self.workers > 1:
                pool, self._given_pool = self._given_pool, None
                self.pool = stack.enter_context(pool or worker_pool(self, self.workers))
                if self.profiler is not None:
                    from .profile import ProfiledPool

                    self.pool = ProfiledPool(self.pool, self.profiler)
            try:
                self._run()
            finally:
                self.pool = None

    def stage(self, name: str):
        """A context for the part ``name`` of the run: its span in the profile
        of a profiled run (docs/models.md M42), else nothing."""
        return contextlib.nullcontext() if self.profiler is None else self.profiler.stage(name)

    def _run(self) -> None:
        unseeded = [self.starting_family(p) for p in self.opt.patterns if not self.atlas.seeded(p)]
        with self.stage("in-place scans"):
            scans = scans_in_parallel(self, unseeded, self.pool)
        with self.stage("in-place seeding"):
            for family in unseeded:
                seed_in_place(self, family, scans.get(family.pattern))
        # the gaits of period 1 first, then the model's stages (gaits of period 1
        # too), then the branches of the period doublings (budgets cut those)
        with self.stage("queue (period 1)"):
            self._run_queue(max_period=1)
        if not self.atlas.pending_tasks(max_period=1):
            for stage in self.model.explore_stages():
                self._run_stage(stage)
            if self.opt.scheduled:
                from .degenerate import degenerate_stage, submit_points
                from .timed import timed_stage

                # the degenerate points depend on nothing the timed stage stores: on
                # the pool behind the timed stage's jobs (docs/models.md M42)
                self.after_timed_jobs = lambda: submit_points(self)
                self._run_stage(timed_stage)
                self.after_timed_jobs = None
                self._run_stage(degenerate_stage)
            if self.atlas.pending_tasks():
                with self.stage("queue (period > 1)"):
                    self._run_queue()
            if not self.atlas.pending_tasks():
                self.atlas.set_status("complete")

    def _run_queue(self, max_period: int | None = None) -> None:
        """Run the pending tasks (of period ≤ ``max_period`` only, if given)
        until none is left or a budget is reached."""
        if self.workers > 1:
            run_parallel(self, self.workers, max_period, getattr(self, "pool", None))
            return
        while True:
            tasks = self.atlas.pending_tasks(max_period, self.opt.task_order or "queue")
            if not tasks:
                break
            if self.budget_reached():
                break
            self._run_task(tasks[0])

    # -- failures end a branch (or a stage), never the exploration -------------
    def _forget_unstored(self) -> None:
        """Drop the in-memory points of branches a rolled-back transaction did not store."""
        stored = {b.id for b in self.atlas.branch_records()}
        for ctx in self.ctx.values():
            if isinstance(ctx, _PatternContext):
                for bid in [b for b in ctx.branch_points if b not in stored]:
                    del ctx.branch_points[bid]

    def _run_task(self, task) -> None:
        """:func:`~.follow.run_task`; an evaluation that fails anywhere in it
        (its transaction rolled back) marks the task failed with the reason."""
        try:
            run_task(self, task)
        except EVALUATION_FAILURES as exc:
            self.task_failed(task, exc)

    def task_failed(self, task, exc: BaseException) -> None:
        """Mark ``task`` failed by the evaluation failure ``exc`` (after a
        rolled-back transaction: the in-memory points of what it did not
        store are dropped)."""
        self._forget_unstored()
        with self.atlas.transaction():
            self.atlas.finish_task(task.id, "failed", None, f"evaluation failed: {describe_failure(exc)}")
            note_unbranched(self.atlas, task.bifurcation_id)
        self.report(f"task {task.id} failed: {describe_failure(exc)}")

    def _run_stage(self, stage) -> None:
        """One of the model's stages (each decides itself whether it applies);
        if an evaluation fails in it, its transaction is rolled back and the
        reason is kept in ``meta`` (``stage_failed:<name>``); a resumed run
        tries the stage again."""
        name = getattr(stage, "__name__", type(stage).__name__)
        try:
            with self.stage(name):
                stage(self)
        except EVALUATION_FAILURES as exc:
            self._forget_unstored()
            with self.atlas.transaction():
                self.atlas.set_meta(f"stage_failed:{name}", describe_failure(exc))
            self.report(f"stage {name} failed: {describe_failure(exc)}")


#: meta key prefix of a default pattern left out because its starting family is not found at the parameters
SKIPPED_META = "pattern_skipped:"


def _check_starts(model, params, options: ExploreOptions, asked: bool = True) -> dict[str, str]:
    """Every pattern's starting family is an in-place motion at ``params``
    (ParameterError otherwise), checked before a new atlas file is created.
    Where the patterns are the model's default set (``asked`` False) a pattern
    whose family is not found here is left out instead, while another one
    starts: ``{pattern: reason}`` of those left out (the leg pairs' pitching
    bounding in place below J = 1.25, docs/models.md §6 Decision 5)."""
    from gaitatlas.gaits.scan import check_in_place_start

    ex = BranchComputer(model, params, options)
    skipped: dict[str, str] = {}
    for pattern in ex.opt.patterns:
        fam = ex.starting_family(pattern)
        try:
            check_in_place_start(ex.context(pattern).pmap, fam.key, fam.start, fam)
        except ParameterError as exc:
            if asked:
                raise
            skipped[pattern] = str(exc)
    if skipped and len(skipped) == len(ex.opt.patterns):
        raise ParameterError(next(iter(skipped.values())))
    return skipped


def _completed(spec, stored):
    """An atlas's stored parameters with the model's defaults for parameters
    added since it was written (a model's new parameters come last and default
    to the model as it was); stored as they are if they do not fit the model."""
    try:
        return spec.params_dict(spec.params(dict(stored or {})))
    except (ValueError, TypeError):
        return stored


class ResumeRefused(AtlasError):
    """A resume asked to change options a stored atlas cannot change
    (docs/models.md M29); ``refused``: ``[(option, stored, asked)]``."""

    def __init__(self, path, refused: list[tuple[str, Any, Any]]):
        self.refused = refused
        what = ", ".join(f"{k} ({old!r} stored, {new!r} asked)" for k, old, new in refused)
        super().__init__(f"{path}: a resumed exploration cannot change {what}: the branches stored so far "
                         f"were followed with the stored value; only {' and '.join(RESUMABLE_OPTIONS)} change "
                         "on resume (explore afresh into another file for the others)")


def resumed_options(path, stored: ExploreOptions, changes: Mapping[str, Any] | None,
                    skipped: tuple[str, ...] = ()) -> ExploreOptions:
    """The options a resume of the atlas ``path``, explored with ``stored``,
    goes on with: the budgets of ``changes`` (:data:`RESUMABLE_OPTIONS`,
    raised or lowered: the queue goes on from where a budget stopped it) in
    place of the stored ones; any other option of ``changes`` that differs
    from the stored one is refused (:class:`ResumeRefused`, docs/models.md
    M29), since the branches stored so far were followed with it. The
    patterns asked for match also with ``skipped`` (the default patterns the
    exploration left out) among the stored ones."""
    fields = set(ExploreOptions.__dataclass_fields__)
    new: dict[str, Any] = {}
    refused = []
    for k, v in (changes or {}).items():
        if k not in fields:
            raise TypeError(f"{k!r} is not an ExploreOptions field")
        old = getattr(stored, k)
        if k in RESUMABLE_OPTIONS:
            if v is not None:   # (None: not asked for, the stored budget kept)
                new[k] = v
        elif k == "patterns":
            if v is not None and tuple(v) != tuple(old) and set(v) != set(old) | set(skipped):
                refused.append((k, list(old), list(v)))
        elif v is not None and v != old:
            refused.append((k, old, v))
    if refused:
        raise ResumeRefused(path, refused)
    return replace(stored, **new)


def _changes_asked(options: ExploreOptions | None) -> dict[str, Any]:
    """The fields of ``options`` set to other than :class:`ExploreOptions`'s defaults."""
    if options is None:
        return {}
    default = ExploreOptions()
    return {k: getattr(options, k) for k in ExploreOptions.__dataclass_fields__
            if getattr(options, k) != getattr(default, k)}


def explore(
    path,
    model: str,
    params: Mapping[str, float] | None = None,
    options: ExploreOptions | None = None,
    *,
    resume: bool = False,
    progress: Callable[[Progress], None] | None = None,
    workers: int = 1,
    changes: Mapping[str, Any] | None = None,
    profile=None,
) -> Atlas:
    """Explore the gait atlas of ``model`` into the SQLite file ``path``.

    ``workers`` processes compute branches in parallel (1: all in this
    process); this process alone writes the atlas, storing the branches in
    task order, so the atlas is the same for any number of workers.

    ``resume``: go on with the stored atlas ``path`` and its stored options
    (docs/models.md M29). ``changes`` (ExploreOptions field names and
    values; with ``resume`` only, else ``options`` says it all): the
    options this run asks for, e.g. ``{"max_branches": 40}`` to go on past
    the stored budget; without it, the fields of ``options`` other than
    ExploreOptions's defaults. Only the budgets (``max_branches``,
    ``max_points``) may differ from the stored values; the new ones are
    stored. Any other difference is refused (:class:`ResumeRefused`, an
    AtlasError) before the file is touched.

    ``profile``: a file the run's timeline is written to (its stages and the
    jobs of its worker processes, JSON lines; :mod:`.profile`, docs/models.md
    M42); it changes no result.
    """
    check_workers(workers)
    profiler = None
    if profile is not None:
        from .profile import Profiler

        profiler = Profiler(profile)
    m = get_model(model)
    if changes is not None and not resume:
        raise TypeError("changes is for resume=True; give the options of a new exploration as options")
    asked_changes = dict(changes) if changes is not None else _changes_asked(options)
    options = (options or ExploreOptions()).for_model(m)
    asked = tuple(options.patterns) != tuple(m.explore_patterns)
    spec = m.spec
    p = spec.params_dict(spec.params(params))
    if resume:
        with Atlas.open(path) as reader:  # checked read-only: a refused resume leaves the file as it was
            meta = reader.meta()
        if meta.get("model") != spec.name:
            raise AtlasError(f"{path} is an atlas of model {meta.get('model')!r}, not {spec.name!r}")
        if _completed(spec, meta.get("params")) != p:
            raise AtlasError(f"{path} was explored with parameters {meta.get('params')}, not {p}")
        saved = meta.get("options") or {}
        stored = ExploreOptions(**{**saved, "patterns": tuple(saved.get("patterns") or options.patterns)})
        skipped = tuple(k[len(SKIPPED_META):] for k in meta if k.startswith(SKIPPED_META))
        options = resumed_options(path, stored, asked_changes, skipped)
        atlas = Atlas.open(path, writable=True)
        if options != stored:
            with atlas.transaction():
                budgets = {k: getattr(options, k) for k in RESUMABLE_OPTIONS}
                atlas.set_meta("options", json.dumps({**saved, **budgets}))
        pool = None
    else:
        # the pool's processes start while the starts are checked (on an empty
        # kernel cache this process compiles the first map there)
        pool = start_pool(spec.name, p, options.as_dict(), workers) if workers > 1 else None
        try:
            skipped = _check_starts(m, p, options, asked)
            if skipped:
                options = replace(options, patterns=tuple(q for q in options.patterns if q not in skipped))
            atlas = Atlas.create(path, spec.name, spec.version, p, options.as_dict())
            for q, why in skipped.items():
                atlas.set_meta(SKIPPED_META + q, why)
        except BaseException:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
            raise
    try:
        if profiler is not None:
            profiler.event(kind="stage", name="start", start=0.0, end=time.monotonic() - profiler.t0,
                           cpu=time.process_time() - profiler.c0)
        ex = Explorer(atlas, m, p, options, progress, workers, pool=pool, profiler=profiler)
        ex.run()
    except BaseException:
        if pool is not None:  # (shut down by the run already, unless it never began)
            pool.shutdown(wait=False, cancel_futures=True)
        # a new atlas whose first family could not even be seeded (bad
        # parameters for the model's starting families) is not left behind
        if not resume and atlas.n_branches() == 0:
            atlas.close()
            for f in (Path(path), Path(f"{path}-wal"), Path(f"{path}-shm")):
                f.unlink(missing_ok=True)
        raise
    finally:
        if profiler is not None:
            profiler.close()
    return atlas
