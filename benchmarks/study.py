"""Wall time of the same 8-atlas study with 1 and with 2 local Dask workers.

The study: the hopper's ``omega_swing`` from 2 to 3.4 in 8 values (its
starting pattern ``hop``, energy ≤ ``--energy-max`` (default 8: about 4 CPU seconds per atlas), no
scheduled stage), one atlas per value, a few seconds each. Each run is
``run_study`` into a fresh temporary folder on a new local cluster of 1 or 2
worker processes (one thread each), timed from the call to its return:
starting the cluster and the workers' imports included (the kernels come
from the on-disk cache, filled by one exploration before the timing). It
prints per run the wall time, the part spent on the atlases (from the
study's first progress report to its last), the summed wall and CPU time
of the tasks in the workers and, for 2 workers, the CPU seconds of the busier
worker; then whether both studies hold the same atlases; the last line is
``speedup=<float>`` (1-worker wall time / 2-worker wall time; the aim is
≥ 1.7 on a 2-core machine that is otherwise idle). The load average is
printed before and after: on a shared machine it explains a lower figure.

``--idle``: instead, the CPU seconds a 2-worker local cluster spends on its own housekeeping while
its workers sit in a task that sleeps for 15 s, with Dask's defaults (spawned workers) and with the
study's settings (``gaitatlas.studies.runner.LOCAL_CONFIG``): this process (scheduler, nannies,
client) and each worker.

Run: ``.venv/bin/python benchmarks/study.py [--energy-max E] [--repeat N] [--idle]``
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

MODEL, PARAM, VALUES = "hopper", "omega_swing", "2:3.4:8"


def options(energy_max: float):
    from gaitatlas.explorer import ExploreOptions

    return ExploreOptions(patterns=("hop",), energy_max=energy_max, scheduled=False)


def run(workers: int, energy_max: float):
    from gaitatlas.studies import StudyOptions, run_study

    reports = []
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        study = run_study(os.path.join(d, "study"), MODEL, PARAM, VALUES, progress=reports.append,
                          options=StudyOptions(explore=options(energy_max), workers=workers))
        wall = time.perf_counter() - t0
        with study:
            entries = study.entries()
            assert study.summary()["complete"] == 8, study.summary()
        atlases = [(e.params[PARAM], e.summary["branches"], e.summary["points"], e.summary["bifurcations"])
                   for e in entries]
        busy = sum(e.seconds for e in entries)
        cpu = sum(e.cpu_seconds for e in entries)
        per_worker: dict = {}
        for e in entries:
            per_worker[e.worker] = per_worker.get(e.worker, 0.0) + e.cpu_seconds
    compute = reports[-1].elapsed - reports[0].elapsed
    print(f"{workers} worker(s): wall {wall:.1f} s, atlases {compute:.1f} s (cluster start and stop "
          f"{wall - compute:.1f} s); in the workers: wall {busy:.1f} s, CPU {cpu:.1f} s, the busiest "
          f"worker's CPU {max(per_worker.values()):.1f} s", flush=True)
    return wall, atlases


def _sleep(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


def idle(seconds: float = 15.0) -> None:
    """The housekeeping CPU of a 2-worker local cluster, Dask's defaults against the study's."""
    import psutil

    from gaitatlas.studies import StudyOptions, runner

    ours = runner.LOCAL_CONFIG
    for label, cfg in (("Dask's defaults", {"distributed.worker.multiprocessing-method": "spawn"}),
                       ("the study's settings", ours)):
        runner.LOCAL_CONFIG = cfg
        try:
            client, cluster = runner.connect(StudyOptions(workers=2))
        finally:
            runner.LOCAL_CONFIG = ours
        try:
            client.run(os.getpid)
            c0 = time.process_time()
            w0 = {p: sum(psutil.Process(p).cpu_times()[:2]) for p in client.run(os.getpid).values()}
            pids = client.gather([client.submit(_sleep, seconds, pure=False) for _ in range(2)])
            parent = time.process_time() - c0
            work = [sum(psutil.Process(p).cpu_times()[:2]) - w0[p] for p in pids]
        finally:
            runner._close(client, cluster)
        print(f"{label}: in {seconds:g} s idle, this process {parent:.2f} CPU s "
              f"({100 * parent / seconds:.1f} % of a core), the workers "
              + ", ".join(f"{w:.2f}" for w in work) + " CPU s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--energy-max", type=float, default=8.0)
    ap.add_argument("--repeat", type=int, default=1, help="runs per worker count (the median is compared)")
    ap.add_argument("--idle", action="store_true", help="the cluster's own CPU while idle (and nothing else)")
    args = ap.parse_args()
    if args.idle:
        idle()
        return
    from gaitatlas.explorer import explore

    with tempfile.TemporaryDirectory() as d:  # compile / load the kernels before timing
        explore(os.path.join(d, "warm.sqlite"), MODEL, {PARAM: 2.0},
                options(min(args.energy_max, 1.3)), workers=1).close()
    print(f"study: {MODEL} {PARAM}={VALUES}, energy <= {args.energy_max}; load average before "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    walls = {1: [], 2: []}
    atlases = {}
    for _ in range(args.repeat):
        for n in (1, 2):
            w, atlases[n] = run(n, args.energy_max)
            walls[n].append(w)
    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"the same atlases with 1 and 2 workers: {atlases[1] == atlases[2]}")
    print(f"load average after {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"wall_1_s={w1:.2f} wall_2_s={w2:.2f}")
    print(f"speedup={w1 / w2:.3f}")


if __name__ == "__main__":
    main()
