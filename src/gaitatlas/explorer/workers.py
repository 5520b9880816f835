"""Branches computed in parallel worker processes, one writer to the atlas.

Computing a branch (:func:`~gaitatlas.explorer.follow.compute_task`: the
continuation, the records of its points, its special points refined and
switched) depends on the task alone; storing it
(:func:`~gaitatlas.explorer.follow.store_result`: duplicate, rejoin and
re-trace checks against the branches stored so far, the new tasks of its
branch points) depends on the atlas. So the workers compute the first
pending tasks ahead, and this process stores their results strictly in the
queue's order (:meth:`~gaitatlas.atlas.Atlas.pending_tasks`): the atlas is the one a single process writes, for any number of
workers, and an interrupted run resumes from its stored tasks as a
sequential one does. A task whose seed already lies on a stored branch is
not computed (it is a duplicate whenever it is stored: stored branches only
accumulate); the mirror image of an earlier task's branch (docs/models.md
M16) is made from that branch once it is stored.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from types import SimpleNamespace
from concurrent.futures import Future, ProcessPoolExecutor

from gaitatlas.hybrid.model import ParameterError

from .follow import (EVALUATION_FAILURES, BranchResult, branch_under_seed, compute_task,
                     computed_results, describe_failure, mirror_partner, mirror_result, recomputed_partner,
                     stored_partners,
                     seed_is_duplicate, store_result)

#: tasks computed ahead per worker
AHEAD = 2

_worker = None  # this process's BranchComputer, in a worker


def check_workers(workers) -> int:
    """``workers`` as an int ≥ 1, or a ParameterError naming the range."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers={workers!r} must be an integer >= 1")
    return workers


def default_workers() -> int:
    """``$GAITATLAS_WORKERS`` if set (an integer ≥ 1), else all cores of this
    machine (those this process may run on). The test-suite sets it to 1:
    starting worker processes costs seconds, which small explorations do not
    win back."""
    env = os.environ.get("GAITATLAS_WORKERS")
    if env:
        try:
            n = int(env)
        except ValueError:
            n = 0
        if n < 1:
            raise ParameterError(f"GAITATLAS_WORKERS={env!r} must be an integer >= 1")
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _watch_parent(ppid: int) -> None:
    """End this worker when the writer is gone (killed: nobody is left to
    shut the pool down)."""
    while True:
        time.sleep(0.5)
        if os.getppid() != ppid:
            os._exit(0)


def _init_worker(model: str, params: dict, options: dict) -> None:
    global _worker
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    from .driver import BranchComputer
    from .options import ExploreOptions

    opts = ExploreOptions(**{**options, "patterns": tuple(options["patterns"])})
    _worker = BranchComputer(model, params, opts)


def _compute(task):
    try:
        return compute_task(_worker, task)
    except EVALUATION_FAILURES as exc:  # noted as the explorer notes it in-process
        return BranchResult(task.id, "evaluation failed", f"evaluation failed: {describe_failure(exc)}")


def _mirror(task, partner, partner_res, sym):
    try:
        return mirror_result(_worker, task, partner, partner_res, sym)
    except EVALUATION_FAILURES as exc:
        return BranchResult(task.id, "evaluation failed", f"evaluation failed: {describe_failure(exc)}")


def _timed_job(job, budget: int):
    """One job of the timed stage (:func:`~gaitatlas.explorer.timed.compute_job`)."""
    from .timed import compute_job

    return compute_job(_worker, job, budget)


def _degenerate_point(pattern: str, state: dict):
    """The scan at one point of the degenerate-point stage (:func:`~gaitatlas.explorer.degenerate.point_directions`)."""
    from .degenerate import point_directions

    return point_directions(_worker, pattern, state)


def _degenerate_direction(st, p, t, u0, budget: int):
    """One direction of the degenerate-point stage (:func:`~gaitatlas.explorer.degenerate.direction_pieces`),
    the writer's probes of its pieces' ends too (:func:`~gaitatlas.explorer.timed.with_end_reasons`)."""
    from .degenerate import direction_pieces
    from .timed import with_end_reasons

    through, failed = direction_pieces(_worker, st, p, t, u0, budget)
    if through is not None:
        with_end_reasons(SimpleNamespace(through=through))
    return through, failed


def worker_pool(ex, workers: int) -> ProcessPoolExecutor:
    """``workers`` processes that compute the branches of explorer ``ex``
    (each holds a :class:`~gaitatlas.explorer.driver.BranchComputer`); they
    also run the in-place scans (:func:`~gaitatlas.explorer.seeding.scans_in_parallel`)
    and the timed stage's branches (:func:`~gaitatlas.explorer.timed.compute_job`)."""
    return start_pool(ex.model_name, ex.params, ex.opt.as_dict(), workers)


def start_pool(model: str, params: dict, options: dict, workers: int) -> ProcessPoolExecutor:
    """The pool of :func:`worker_pool`, its processes started at once.

    A process pool that spawns starts a process per submitted task, as
    needed; here each is started now, so that starting them (a second or
    two of imports each) overlaps whatever this process does until the first
    task, such as compiling the first map on an empty kernel cache."""
    ctx = multiprocessing.get_context("spawn")  # numba and threads do not survive fork
    pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(model, params, options))
    for _ in range(workers):
        pool.submit(os.getpid)
    return pool


def run_parallel(ex, workers: int, max_period: int | None = None, pool: ProcessPoolExecutor | None = None) -> None:
    """Compute the pending tasks of explorer ``ex`` (of period ≤ ``max_period``
    only, if given) on ``workers`` processes (those of ``pool`` if given, else
    a :func:`worker_pool` of its own) and store them in the queue's order until
    none is left or a budget is reached."""
    if pool is None:
        with worker_pool(ex, workers) as own:
            run_parallel(ex, workers, max_period, own)
        return
    inflight: dict[int, tuple[object, Future | None]] = {}
    followed: set[int] = set()   # the tasks submitted to be followed (not as images)
    try:
        while True:
            pending = ex.atlas.pending_tasks(max_period, ex.opt.task_order or "queue")
            for i, task in enumerate(pending):
                # the head of the queue is always computed (it is stored next)
                if len(inflight) >= AHEAD * workers and i > 0:
                    break
                if task.id in inflight:
                    continue
                if branch_under_seed(ex, task) is not None:
                    fut = None
                else:
                    # the mirror image of an earlier task's branch waits for that
                    # one (stored before it: the queue is in task order)
                    found = mirror_partner(ex, task, [t for t, _ in inflight.values()] + stored_partners(ex))
                    if found is not None and found[0].id not in computed_results(ex):
                        if found[0].id in inflight and i > 0:
                            continue
                        while (found is not None and found[0].id not in computed_results(ex)
                               and any(t.id == found[0].id for t in stored_partners(ex))
                               and not recomputed_partner(ex, found[0])):
                            # (stored before this run, resumed, and gave no branch)
                            found = mirror_partner(ex, task, [t for t, _ in inflight.values()] + stored_partners(ex))
                        if found is not None and found[0].id not in computed_results(ex):
                            found = None   # gave no branch
                    if found is not None:
                        partner, sym = found
                        fut = pool.submit(_mirror, task, partner, computed_results(ex)[partner.id][1], sym)
                    else:
                        fut = pool.submit(_compute, task)
                        followed.add(task.id)
                inflight[task.id] = (task, fut)
            if not inflight:
                break
            if ex.budget_reached():
                break
            # stored in the order a single process runs them: the queue's head
            # (pending_tasks: shortest period first, then oldest, or by the option task_order)
            task, fut = inflight.pop(pending[0].id)
            try:
                if fut is None:
                    seed_is_duplicate(ex, task)
                    continue
                res = None
                if task.id in followed and branch_under_seed(ex, task) is None:
                    # a partner stored since this task was submitted (the queue's order
                    # may change as tasks are stored: ExploreOptions.task_order): its
                    # image, as one process makes it (run_task)
                    found = mirror_partner(ex, task, ())
                    if found is not None:
                        fut.cancel()
                        partner, sym = found
                        try:
                            res = mirror_result(ex, task, partner, computed_results(ex)[partner.id][1], sym)
                        except EVALUATION_FAILURES as exc:
                            res = BranchResult(task.id, "evaluation failed",
                                               f"evaluation failed: {describe_failure(exc)}")
                store_result(ex, task, fut.result() if res is None else res)
            except EVALUATION_FAILURES as exc:
                ex.task_failed(task, exc)
    finally:
        for _, fut in inflight.values():
            if fut is not None:
                fut.cancel()


__all__ = ["check_workers", "default_workers", "run_parallel", "start_pool", "worker_pool"]
