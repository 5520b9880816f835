"""Where an exploration's wall time goes: a timeline of its stages and tasks
(docs/models.md M42).

``explore(..., profile=FILE)`` (``gaitatlas explore --profile FILE``) writes
one JSON object per line: per stage of the run (``{"kind": "stage", "name",
"start", "end", "cpu"}``: wall seconds since the exploration began and the
CPU seconds of the writing process in it) and per job a worker process ran
(``{"kind": "job", "stage", "fn", "what", "worker", "submit", "start",
"end", "cpu", "points"}``: ``worker`` its process id, ``cpu`` its CPU
seconds in the worker). :func:`summary` reads such a file into per-stage
wall, CPU and each worker's idle time (the stage's wall less the time it
spent on jobs); ``benchmarks/atlas.py`` prints it. Profiling changes no
result: the jobs are the same, each wrapped to note its times.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from concurrent.futures import Future


def _now() -> float:
    # CLOCK_MONOTONIC: one clock for all processes of the machine
    return time.monotonic()


def _what(fn, args) -> str:
    """A short name of a pool job: the task (id, pattern) or timed job it computes."""
    a = args[0] if args else None
    if hasattr(a, "id") and hasattr(a, "pattern"):
        return f"task {a.id} {a.pattern}"
    if isinstance(a, tuple) and len(a) == 4 and isinstance(a[0], str):
        return f"{a[0]} {a[1]}"
    if isinstance(a, str):
        return a
    return ""


def _points(res) -> int | None:
    recs = getattr(res, "records", None)
    if recs is not None:
        return len(recs)
    if isinstance(res, tuple) and res:   # (a timed job: its result and its images')
        n = _points(res[0])
        return n
    pts = getattr(res, "points", None)
    return None if pts is None or not hasattr(pts, "__len__") else len(pts)


def _profiled(fn, args):
    """Run ``fn(*args)`` in a worker: (its result, (pid, start, end, cpu))."""
    t0, c0 = _now(), time.process_time()
    res = fn(*args)
    return res, (os.getpid(), t0, _now(), time.process_time() - c0)


class _Future(Future):
    """The future of a profiled job: the job's own result, its times noted."""

    def __init__(self, inner: Future, note):
        super().__init__()
        self._inner = inner
        self._note = note
        inner.add_done_callback(self._done)

    def _done(self, inner: Future) -> None:
        if inner.cancelled():
            super().cancel()
            self.set_running_or_notify_cancel()
            return
        exc = inner.exception()
        if exc is not None:
            self.set_exception(exc)
            return
        res, info = inner.result()
        self._note(res, info)
        self.set_result(res)

    def cancel(self) -> bool:
        return self._inner.cancel()

    def running(self) -> bool:
        return self._inner.running()


class ProfiledPool:
    """``pool`` with every job's times written to ``profiler`` (the rest delegated)."""

    def __init__(self, pool, profiler: "Profiler"):
        self._pool = pool
        self._profiler = profiler

    def submit(self, fn, *args):
        p = self._profiler
        stage, submitted = p.current, _now() - p.t0
        what = _what(fn, args)

        def note(res, info):
            pid, t0, t1, cpu = info
            p.event(kind="job", stage=stage, fn=getattr(fn, "__name__", str(fn)), what=what, worker=pid,
                    submit=submitted, start=t0 - p.t0, end=t1 - p.t0, cpu=cpu, points=_points(res))

        return _Future(self._pool.submit(_profiled, fn, args), note)

    def __getattr__(self, name):
        return getattr(self._pool, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._pool.__exit__(*exc)


class Profiler:
    """The timeline of one exploration, written to ``path`` (JSON lines) as it goes."""

    def __init__(self, path, t0: float | None = None):
        self.path = os.fspath(path)
        self.t0 = _now() if t0 is None else t0
        self.c0 = time.process_time()
        self.current = "start"
        self._f = open(self.path, "w")

    def event(self, **fields) -> None:
        self._f.write(json.dumps(fields) + "\n")
        self._f.flush()

    @contextlib.contextmanager
    def stage(self, name: str):
        """The stage ``name``: its wall span and this process's CPU in it."""
        before, self.current = self.current, name
        t0, c0 = _now(), time.process_time()
        try:
            yield
        finally:
            self.event(kind="stage", name=name, start=t0 - self.t0, end=_now() - self.t0,
                       cpu=time.process_time() - c0)
            self.current = before

    def close(self) -> None:
        self._f.close()


def read(path) -> list[dict]:
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def summary(events: list[dict]) -> dict:
    """Per stage (in the order they ended) its wall, the writer's CPU, the
    workers' CPU in it (each job's CPU shared out over the stages its span
    overlaps, in proportion), the jobs submitted in it and each worker's busy
    and idle seconds in its span (a job submitted ahead counts where it
    runs); and the totals over the top-level stages (``idle_fraction``: the
    workers' idle time over workers × wall)."""
    stages = [e for e in events if e["kind"] == "stage"]
    jobs = [e for e in events if e["kind"] == "job"]
    workers = sorted({j["worker"] for j in jobs})
    out = []
    for s in stages:
        wall = s["end"] - s["start"]
        busy = {w: 0.0 for w in workers}
        cpu = 0.0
        for j in jobs:
            overlap = max(0.0, min(j["end"], s["end"]) - max(j["start"], s["start"]))
            busy[j["worker"]] += overlap
            span = j["end"] - j["start"]
            cpu += j["cpu"] * (overlap / span if span > 0 else float(j["start"] >= s["start"] and
                                                                      j["start"] < s["end"]))
        out.append({"stage": s["name"], "wall": wall, "writer_cpu": s["cpu"], "workers_cpu": cpu,
                    "jobs": sum(j["stage"] == s["name"] for j in jobs),
                    "busy": busy, "idle": {w: max(0.0, wall - b) for w, b in busy.items()}})
    # (nested stages are not counted twice: only the top-level ones sum)
    top = [r for r, s in zip(out, stages) if not any(
        o is not s and o["start"] <= s["start"] and s["end"] <= o["end"]
        and (o["end"] - o["start"]) > (s["end"] - s["start"]) for o in stages)]
    wall = max((s["end"] for s in stages), default=0.0)
    idle = sum(sum(r["idle"].values()) for r in top)
    return {"stages": out, "workers": workers, "wall": wall,
            "writer_cpu": sum(r["writer_cpu"] for r in top),
            "workers_cpu": sum(j["cpu"] for j in jobs),
            "idle": idle, "idle_fraction": idle / (len(workers) * wall) if workers and wall else 0.0}


def format_summary(s: dict) -> str:
    """:func:`summary` as lines of text."""
    lines = [f"{'stage':<28} {'wall s':>8} {'writer cpu':>10} {'workers cpu':>11} {'jobs':>5}  idle s per worker"]
    for r in s["stages"]:
        idle = " ".join(f"{v:7.1f}" for v in r["idle"].values())
        lines.append(f"{r['stage']:<28} {r['wall']:8.1f} {r['writer_cpu']:10.1f} {r['workers_cpu']:11.1f} "
                     f"{r['jobs']:5d}  {idle}")
    lines.append(f"total wall {s['wall']:.1f} s, writer cpu {s['writer_cpu']:.1f} s, workers cpu "
                 f"{s['workers_cpu']:.1f} s, workers idle {s['idle']:.1f} s "
                 f"({100 * s['idle_fraction']:.0f}% of {len(s['workers'])} x wall)")
    return "\n".join(lines)


if __name__ == "__main__":   # python -m gaitatlas.explorer.profile FILE: the summary of a profile
    import sys

    print(format_summary(summary(read(sys.argv[1]))))
