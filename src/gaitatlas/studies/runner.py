"""Run a study on Dask: one task per atlas, on a local cluster or a real one.

:func:`run_study` checks everything first (the plan, the folder, the
scheduler), so that bad input leaves nothing behind; then it writes the
index (``DIR/study.sqlite``) with every atlas pending, submits one Dask task
per atlas still to do (:func:`~gaitatlas.studies.task.explore_atlas`) and,
as each one finishes, writes its file under a temporary name in
``DIR/atlases/``, renames it into place, marks it complete in the index and
rewrites ``DIR/study.json`` (temporary file + rename). So a killed study
leaves complete atlases, an index that says which, and at most temporary
files; ``resume=True`` keeps every complete atlas untouched and redoes the
others (missing, damaged, failed, or of other parameters).

A worker that dies mid-task (killed, its machine gone) costs that task
only: the scheduler gives it to another worker (Dask's
``distributed.scheduler.allowed-failures``, 3 by default, then the atlas is
marked failed). This process alone writes the study folder, and each atlas
once: nothing is duplicated, whatever the workers do.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import logging
import os
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

from gaitatlas.atlas import Atlas, AtlasError
from gaitatlas.atlas.study_index import INDEX_NAME, AtlasEntry, StudyIndex, StudyIndexError
from gaitatlas.explorer.options import ExploreOptions

from gaitatlas.continuation.codim2 import write_critical
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.jsonsafe import json_safe

from .critical import CURVES_NAME, Axis, CriticalOptions, study_critical
from .options import StudyOptions
from .plan import ATLAS_DIR, StudyPlan
from .study import CRITICAL_NAME, JSON_NAME, Study, StudyError, write_json_atomic, write_study_json
from .task import explore_atlas

#: environment variables a local cluster's workers get from this process: the on-disk kernel caches
CACHE_ENV = ("GAITATLAS_CACHE", "NUMBA_CACHE_DIR")

#: how a local cluster's workers start (docs/models.md M18): forked from this process where the
#: platform allows (Linux), so that a worker begins with the study's imports done — the task's
#: modules are imported here first (:func:`_preload`) — instead of spawning a fresh interpreter
#: that imports numpy, scipy, numba, distributed and gaitatlas again (3–4 CPU s per worker,
#: measured in session 13, about 20 % of a 2-worker run of ``benchmarks/study.py``). A worker
#: that the cluster restarts later (one that died) is spawned: the setting holds only while the
#: cluster starts. The other keys quiet Dask's periodic housekeeping, which on a local cluster
#: runs on the cores the atlases need (the nannies and the scheduler live in this process): idle,
#: a 2-worker cluster's defaults cost this process 4.2 % of a core and each worker 4 % (the event
#: loops' 20 ms ticks, the workers' 10 ms statistical profiler, the nannies' 100 ms memory polls,
#: work stealing), 0.8 % and 0.3 % with these (session 13, ``benchmarks/study.py --idle``). None
#: of them changes what is computed: the profiler feeds only the dashboard (which is off), and a
#: study's tasks are queued on the scheduler until a worker is free, so there is nothing to steal.
LOCAL_CONFIG = {
    "distributed.worker.multiprocessing-method": "fork" if sys.platform.startswith("linux") else "spawn",
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
    "distributed.admin.system-monitor.interval": "5s",
}


@dataclass
class StudyProgress:
    """Where a running study is: atlases ``done`` (complete or failed, the
    skipped ones of a resumed study included) of ``total``, ``failed``,
    ``skipped`` (complete before this run), ``elapsed`` (s), ``message``."""

    done: int
    total: int
    failed: int
    skipped: int
    elapsed: float
    message: str = ""


# -- the folder ----------------------------------------------------------------
def _stale(p: Path) -> bool:
    return p.name.startswith(".") and (".creating-" in p.name or ".partial-" in p.name or ".tmp-" in p.name
                                       or (p.name.startswith(".critical") and p.name.endswith(".tmp")))


def check_folder(root: Path, plan: StudyPlan, resume: bool) -> bool:
    """Whether ``root`` holds this study already (to resume); a StudyError
    if it cannot be used: a file, a folder of other things, another study,
    this study without ``resume``, ``resume`` without a study."""
    if root.exists() and not root.is_dir():
        raise StudyError(f"{root} is a file, not a study folder")
    index = root / INDEX_NAME
    if not index.exists():
        if resume:
            raise StudyError(f"--resume: {root} holds no study ({INDEX_NAME} is missing)")
        if root.exists() and any(not _stale(p) for p in root.iterdir()):
            raise StudyError(f"{root} exists and holds other files, not a study; give a new or empty folder")
        return False
    try:
        with StudyIndex.open(index) as ix:
            meta = ix.meta()
    except StudyIndexError as exc:
        raise StudyError(str(exc)) from None
    diff = plan.differences(meta)
    if diff:
        raise StudyError(f"{root} holds another study (model {meta.get('model')}, {meta.get('param')}"
                         f"{'' if not meta.get('param2') else ' x ' + str(meta.get('param2'))}); it differs in "
                         + "; ".join(diff) + ". Give another folder")
    if not resume:
        raise StudyError(f"{root} holds this study already ({meta.get('status')}); use --resume to continue "
                         "it or remove the folder")
    return True


def _remove_stale(folder: Path) -> None:
    if folder.is_dir():
        for p in folder.iterdir():
            if _stale(p):
                p.unlink(missing_ok=True)


def complete_atlas_summary(path: Path, model: str, params: dict, options: dict) -> dict | None:
    """The summary of the atlas file ``path`` if it is a whole atlas of
    ``model`` at ``params`` with ``options``; None otherwise (missing,
    damaged, of other parameters or options). A study renames an atlas into
    place only when its exploration has ended, so a whole file is a finished
    one (its own ``status`` is ``complete``, or ``running`` where a budget
    such as ``max_branches`` ended it with tasks left)."""
    if not path.is_file():
        return None
    try:
        with Atlas.open(path) as a:
            meta = a.meta()
            summary = a.summary()
    except (AtlasError, OSError):
        return None
    stored = meta.get("options")
    skipped = summary.get("patterns_skipped") or {}
    if skipped and isinstance(stored, dict) and stored.get("patterns") is not None:
        # explored with the model's default patterns, of which some were left out (their starting
        # family is not found at these parameters): the options asked for are the ones it had
        asked = list(stored["patterns"]) + list(skipped)
        if sorted(asked) == sorted(options.get("patterns") or []):
            stored = {**stored, "patterns": options["patterns"]}
    if meta.get("model") != model or meta.get("params") != params or stored != options:
        return None
    return summary


def _write_atlas(final: Path, data: bytes) -> None:
    """The atlas bytes under a temporary name beside ``final``, flushed, then renamed to ``final``."""
    tmp = final.with_name(f".{final.name}.partial-{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, final)


# -- the cluster -------------------------------------------------------------------
@contextlib.contextmanager
def _quiet(level=logging.CRITICAL):
    """Dask's loggers quieter inside the block (a failed connection is told in one line, by us)."""
    loggers = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    old = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(level)
    try:
        yield
    finally:
        for lg, lv in zip(loggers, old):
            lg.setLevel(lv)


def connect(options: StudyOptions):
    """(client, local cluster or None): a client of ``options.scheduler``
    (StudyError if it does not answer within ``options.timeout``), else of a
    new local cluster of ``options.workers`` processes, one thread each,
    whose workers share this process's kernel caches (:data:`CACHE_ENV`)."""
    from distributed import Client, LocalCluster

    from gaitatlas.explorer.workers import default_workers

    if options.scheduler is None:
        _preload()
    if options.scheduler is not None:
        try:
            with _quiet():
                client = Client(options.scheduler, timeout=options.timeout)
        except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError of a bad address
            why = " ".join(str(exc).split())[:160] or type(exc).__name__
            raise StudyError(f"cannot reach the Dask scheduler {options.scheduler} within "
                             f"{options.timeout:g} s ({why})") from None
        return client, None
    import dask

    n = options.workers or default_workers()
    env = {k: os.environ[k] for k in CACHE_ENV if os.environ.get(k)}
    with _quiet(logging.ERROR), dask.config.set(LOCAL_CONFIG):
        # no dashboard; the scheduler's small HTTP server (health, metrics) on a free port, not 8787
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                               silence_logs=logging.ERROR, env=env)
        client = Client(cluster)
    return client, cluster


def _preload() -> None:
    """Import what a study's task runs (the explorer), so that forked local
    workers have it (:data:`LOCAL_CONFIG`); a no-op where it is imported."""
    import gaitatlas.explorer  # noqa: F401
    import gaitatlas.studies.task  # noqa: F401


def _close(client, cluster) -> None:
    with _quiet():
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()


def _describe(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}"[:500] if text else type(exc).__name__


# -- the run -----------------------------------------------------------------------
def run_study(out, model, param: str, values, *, param2: str | None = None, values2=None,
              params: Mapping[str, float] | None = None, options: StudyOptions | None = None,
              resume: bool = False, progress: Callable[[StudyProgress], None] | None = None) -> Study:
    """Explore one atlas of ``model`` per value of the parameter ``param``
    (or per pair of values of ``param`` and ``param2``) into the folder
    ``out``, each a Dask task; return the :class:`Study` (read-only).

    ``values`` (and ``values2``): a string ``a:b:n`` or ``v1,v2,…``, or a
    sequence of numbers, in the units of the parameter (docs/models.md);
    ``params``: the other model parameters that differ from their defaults;
    ``options``: :class:`StudyOptions` (the explorer's options, the
    scheduler, the local workers); ``resume``: continue the study in
    ``out``, keeping its complete atlases; ``progress``: called with a
    :class:`StudyProgress` after every atlas. Bad input (ParameterError,
    StudyError) is refused before anything is written.
    """
    opts = options or StudyOptions()
    plan = StudyPlan.make(model, param, values, param2=param2, values2=values2, params=params,
                          options=opts.explore)
    if opts.critical is not None:
        if plan.param2 is not None:
            raise ParameterError("--critical follows bifurcations in one parameter; a study of two "
                                 "parameters (--param2) has no two-parameter step")
        Axis.of(plan.param, plan.values)   # at least two values; inf only with positive finite ones
    root = Path(out)
    existing = check_folder(root, plan, resume)
    index = None
    if existing:
        try:
            index = StudyIndex.open(root / INDEX_NAME, writable=True)
        except StudyIndexError as exc:
            raise StudyError(str(exc)) from None
    client = cluster = None
    try:
        todo, kept = _todo(root, index, plan) if index is not None else (None, {})
        if todo is None or todo or _critical_to_do(root, index, opts.critical):
            # (a resumed study with nothing left to do needs no cluster)
            client, cluster = connect(opts)
        # from here on the folder is written
        if index is None:
            root.mkdir(parents=True, exist_ok=True)
            _remove_stale(root)
            index = StudyIndex.create(root / INDEX_NAME, plan.meta(),
                                      [(a.value, a.value2, a.params, a.path) for a in plan.atlases()])
            todo = index.entries()
        _run(root, index, plan, client, todo, kept, progress)
        if opts.critical is not None and _critical_to_do(root, index, opts.critical):
            _run_critical(root, index, plan, client, opts.critical, progress)
    finally:
        try:
            if index is not None:
                index.close()
        finally:
            if client is not None:
                _close(client, cluster)
    return Study(root)


def _todo(root: Path, index: StudyIndex, plan: StudyPlan) -> tuple[list[AtlasEntry], dict[int, dict]]:
    """(the atlases to compute, {id: summary} of the whole ones kept) of a
    resumed study; nothing is changed yet."""
    opt = plan.options.as_dict()
    todo, kept = [], {}
    for e in index.entries():
        summary = complete_atlas_summary(root / e.path, plan.model, e.params, opt)
        if summary is None:
            todo.append(e)
        else:
            kept[e.id] = summary
    return todo, kept


def _run(root: Path, index: StudyIndex, plan: StudyPlan, client, todo: list[AtlasEntry],
         kept: dict[int, dict], progress) -> None:
    import asyncio

    from distributed import as_completed

    t0 = time.perf_counter()
    folder = root / ATLAS_DIR
    folder.mkdir(exist_ok=True)
    _remove_stale(folder)
    _remove_stale(root)
    for e in index.entries():
        if e.id in kept and e.status != "complete":  # renamed into place, killed before the index said so
            index.atlas_complete(e.id, kept[e.id])
    if todo:  # the two-parameter step's results are of the atlases as they were: stale
        _clear_critical(root, index)
    for e in todo:  # missing, damaged, of other parameters, failed: computed again
        (root / e.path).unlink(missing_ok=True)
    index.atlas_pending([e.id for e in todo if e.status != "pending"])
    index.set_status("running")
    write_study_json(root, index)
    skipped = len(kept)
    total = skipped + len(todo)
    failed = 0
    done = skipped
    if progress is not None:
        progress(StudyProgress(done, total, failed, skipped, time.perf_counter() - t0,
                               f"{skipped} atlases complete before, {len(todo)} to do"))
    opt = plan.options.as_dict()
    run_id = uuid.uuid4().hex[:8]
    futures = {}
    for e in todo:
        fut = client.submit(explore_atlas, plan.model, e.params, opt, Path(e.path).name,
                            key=f"gaitatlas-atlas-{e.id:04d}-{run_id}", pure=False)
        futures[fut] = e
    for fut in (as_completed(list(futures)) if futures else ()):
        e = futures.pop(fut)
        label = _label(plan, e)
        lost = StudyError(f"the Dask scheduler dropped the atlas {label}; the complete atlases are kept, "
                          "continue with --resume")
        if fut.cancelled():
            raise lost
        try:
            res = fut.result()
        except (asyncio.CancelledError, concurrent.futures.CancelledError):
            raise lost from None
        except Exception as exc:  # noqa: BLE001 - the task raised, or killed allowed-failures workers
            index.atlas_failed(e.id, _describe(exc))
            failed += 1
            msg = f"{label}: failed ({_describe(exc)[:120]})"
        else:
            _write_atlas(root / e.path, res["data"])
            index.atlas_complete(e.id, res["summary"], res["seconds"], res["cpu_seconds"], res["worker"])
            s = res["summary"]
            msg = (f"{label}: {s['branches']} branches, {s['points']} points, {s['bifurcations']} "
                   f"bifurcations ({res['seconds']:.1f} s on {res['worker']})")
        fut.release()
        done += 1
        write_study_json(root, index)
        if progress is not None:
            progress(StudyProgress(done, total, failed, skipped, time.perf_counter() - t0, msg))
    status = "complete" if all(e.status == "complete" for e in index.entries()) else "incomplete"
    index.set_status(status)
    write_study_json(root, index)


# -- the two-parameter step --------------------------------------------------------
def _critical_to_do(root: Path, index: StudyIndex | None, copt: CriticalOptions | None) -> bool:
    """Whether the two-parameter step must (re)run: asked for, and not
    complete with these options on these atlases (a new study, atlases
    recomputed, killed mid-step, other options)."""
    if copt is None:
        return False
    if index is None:
        return True
    meta = index.meta().get("critical")
    return not (isinstance(meta, dict) and meta.get("status") == "complete"
                and meta.get("options") == json.loads(json.dumps(copt.as_dict()))
                and (root / CRITICAL_NAME).is_file() and (root / CURVES_NAME).is_file())


def _clear_critical(root: Path, index: StudyIndex) -> None:
    """Remove the two-parameter step's results (files, table, meta key)."""
    index.set_critical_meta(None)
    index.replace_critical([])
    for name in (CRITICAL_NAME, CURVES_NAME):
        (root / name).unlink(missing_ok=True)


def _run_critical(root: Path, index: StudyIndex, plan: StudyPlan, client, copt: CriticalOptions,
                  progress) -> None:
    """The two-parameter step (:func:`~gaitatlas.studies.critical.study_critical`)
    on the complete atlases: its curves are Dask tasks. Written in this
    order: the meta key ``critical`` says ``running`` (old files removed),
    then ``critical-curves.json`` and ``critical.json`` (each a temporary
    file, renamed), the index's ``critical`` table, the meta key
    ``complete``, ``study.json``. A study killed in between has the key
    ``running`` and reruns the step on ``--resume``."""
    entries = [e for e in index.entries() if e.status == "complete"]
    if len(entries) != len(index.entries()):
        if progress is not None:
            progress(StudyProgress(len(entries), len(index.entries()), len(index.entries()) - len(entries), 0, 0.0,
                                   "two-parameter step skipped: not every atlas is complete"))
        return
    _clear_critical(root, index)
    index.set_critical_meta({"status": "running", "options": copt.as_dict()})
    write_study_json(root, index)
    t0 = time.perf_counter()
    n = len(entries)

    def tell(msg):
        if progress is not None:
            progress(StudyProgress(n, n, 0, 0, time.perf_counter() - t0, msg))

    width = max(1, len(client.scheduler_info().get("workers", {})))
    res = study_critical(root, plan, entries, copt,
                         lambda fn, *a: client.submit(fn, *a, pure=False), progress=tell, width=width)
    write_json_atomic(root / CURVES_NAME, json_safe({"param": plan.param, "curves": res.curves,
                                                     "failed": res.failed}))
    write_critical(root / CRITICAL_NAME, res.records)
    index.replace_critical(res.records)
    index.set_critical_meta({"status": "complete", "options": copt.as_dict(), "curves": len(res.curves),
                             "failed": len(res.failed), "records": len(res.records),
                             "seconds": round(time.perf_counter() - t0, 1)})
    write_study_json(root, index)
    tell(f"two-parameter step: {len(res.curves)} curves, {len(res.failed)} not followed, "
         f"{len(res.records)} critical points -> {CRITICAL_NAME}")


def _label(plan: StudyPlan, e: AtlasEntry) -> str:
    s = f"{plan.param}={e.value:g}"
    if plan.param2 is not None:
        s += f", {plan.param2}={e.value2:g}"
    return s


__all__ = ["CACHE_ENV", "StudyProgress", "check_folder", "complete_atlas_summary", "connect", "run_study"]
