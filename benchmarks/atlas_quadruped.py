"""Wall times of ``gaitatlas explore quadruped_swing`` (issue 15's target: 300 s
each with two workers on this machine): with the defaults (J = inf) and with
``--param k_leg=10,omega_swing=4.47213595,J=2,l_b=0.5``.

Each run is the command in a subprocess (warm kernel cache: a first, untimed
``--max-branches 1`` run of each parameter set fills it); it prints the wall
time, the CPU time (user + system of the command and its workers, from
``getrusage(RUSAGE_CHILDREN)``: on a shared machine the wall time also counts
the other jobs), the atlas's branches, points and gait classes, and the cost
per stored point against one stride map: the median time of one map of the
default pattern at a gait of the atlas (``PoincareMap`` in this process,
rtol 1e-10), and CPU time per point over it. ``--workers`` sets
``$GAITATLAS_WORKERS`` (default 2), ``--keep DIR`` keeps the atlases
(``DIR/q.sqlite``, ``DIR/q-J2.sqlite``), ``--only default|J2`` runs one.

Measured (session 9, 2-core machine shared by five jobs, load 10–13, one
worker each, the two runs side by side): see docs/models.md §6, S7 Decision 6
for the table. ``--only J2`` with the patterns bounding and trotting: wall
1317 s, CPU 161 s, 14 branches, 679 points; one trotting map 0.061 ms, about
3900 maps' worth of CPU per stored point.

Why about 3900 maps per point (session 10): in that J = 2 run 24 of the 37
tasks ended "no valid points (more than 3 swing oscillations)", and each of
them had been followed to its end (up to 250 points, its special points
located) before the records cut it at its first point. The continuation now
ends at a branch's first invalid point (the explorer's records are made as
it goes; at the second point when the first is invalid). The rest is the
monodromy: cProfile of the first 14 branches at J = 2 (942 points, 47.8 s
CPU, wall on the loaded machine 495 s): 80 % of the time in 8099
finite-difference Jacobians of the 12-coordinate map (25 maps each; 8.6 per
stored point: 4636 in the continuation's Newton steps, 2296 monodromies of
located points and the period doublings' refinement, the rest the scans),
and 35 % in the two in-place scans before any branch could start (190
multiplier crossings refined by Brent's method with rtol 1e-12 maps: 2400 of
their 2608 monodromies). The scans now run at once on the worker pool (each
key value evaluated once), and the records cost 1.1 instead of 2.7 ms.
Measured with this version, J = 2, two workers, stopped after 27 min on a
machine at load 10–14: 41 branches, 2564 points, CPU 279 s (109 ms a point,
the session-9 run of the same defaults 174 ms), 48 tasks still pending; the
default (J = inf) atlas was not run to its end here (≈ 150 branches at the
branch budget: at ≈ 0.1 s CPU a point still several times the 300 s target
with two workers). ``--baseline REV`` also runs git revision REV (the old
path) and prints the CPU ratio; ``--max-branches N`` makes both explorations
smaller (a comparison that ends on this machine).

Run: ``.venv/bin/python benchmarks/atlas_quadruped.py [--repeats N] [--workers N] [--keep DIR] [--only J2]
[--baseline REV] [--max-branches N]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 300.0
BIN = Path(sys.executable).with_name("gaitatlas")
RUNS = {"default": None, "J2": "k_leg=10,omega_swing=4.47213595,J=2,l_b=0.5"}


def _run(out: Path, param: str | None, extra=(), env=None) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [str(BIN), "explore", "quadruped_swing", "--out", str(out), "-q", *extra]
    if param:
        cmd += ["--param", param]
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _contents(path: Path) -> tuple[int, int, dict[str, int], tuple[str, dict] | None]:
    """Branches, points, points per gait class, and one stored (pattern, state)."""
    con = sqlite3.connect(path)
    try:
        nb = con.execute("SELECT COUNT(*) FROM branches").fetchone()[0]
        npts = con.execute("SELECT COUNT(*) FROM points").fetchone()[0]
        classes = dict(con.execute("SELECT gait_class, COUNT(*) FROM points GROUP BY gait_class"))
        row = con.execute("SELECT b.pattern, p.state FROM points p JOIN branches b ON p.branch_id = b.id "
                          "WHERE b.pattern = 'trotting' AND ABS(p.speed) > 0.1 LIMIT 1 OFFSET 20").fetchone()
        return nb, npts, classes, (None if row is None else (row[0], json.loads(row[1])))
    finally:
        con.close()


def _map_time(pattern: str, state: dict, param: str | None, n: int = 200) -> float:
    """Median seconds of one stride map at ``state``."""
    from gaitatlas.commands._common import parse_assignments
    from gaitatlas.gaits import PoincareMap

    params = parse_assignments(param, "--param", allow_infinite=True) if param else {}
    pm = PoincareMap("quadruped_swing", pattern, params)
    z = pm.vector({k: v for k, v in state.items() if k in pm.keys})
    pm(z)
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        pm(z)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None)
    ap.add_argument("--only", choices=sorted(RUNS), default=None)
    ap.add_argument("--baseline", metavar="REV", default=None,
                    help="also run git revision REV of the package (the old path), alternating, and print "
                         "the ratios")
    ap.add_argument("--max-branches", type=int, default=None,
                    help="a smaller exploration (the command's --max-branches), e.g. for --baseline")
    args = ap.parse_args()
    env = dict(os.environ)
    env["GAITATLAS_WORKERS"] = str(args.workers)
    versions = {"this": env}
    if args.baseline:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from _baseline import baseline_env

        versions["baseline"], sha = baseline_env(args.baseline, env)
        print(f"baseline: {args.baseline} ({sha})", flush=True)
    extra = () if args.max_branches is None else ("--max-branches", str(args.max_branches))
    with tempfile.TemporaryDirectory() as d:
        where = args.keep or Path(d)
        where.mkdir(parents=True, exist_ok=True)
        for label, param in RUNS.items():
            if args.only and label != args.only:
                continue
            for e in versions.values():
                _run(Path(d) / f"warm-{label}.sqlite", param, ("--max-branches", "1"), e)
                (Path(d) / f"warm-{label}.sqlite").unlink()
            walls = {v: [] for v in versions}
            cpus = {v: [] for v in versions}
            counts = {}
            for i in range(args.repeats):
                for v, e in versions.items():
                    name = "q.sqlite" if label == "default" else f"q-{label}.sqlite"
                    out = where / (name if v == "this" else f"baseline-{name}")
                    if out.exists():
                        out.unlink()
                    wall, cpu = _run(out, param, extra, e)
                    nb, npts, classes, sample = _contents(out)
                    counts[v] = (npts, sample)
                    walls[v].append(wall)
                    cpus[v].append(cpu)
                    tag = "" if v == "this" else " (baseline)"
                    print(f"{label} run {i + 1}{tag}: wall {wall:.1f} s  cpu {cpu:.1f} s  {nb} branches  "
                          f"{npts} points", flush=True)
                    print(f"  classes: {', '.join(f'{k} {n}' for k, n in sorted(classes.items()))}", flush=True)
            w, c = statistics.median(walls["this"]), statistics.median(cpus["this"])
            npts, sample = counts["this"]
            per_map = _map_time(*sample, param) if sample else float("nan")
            line = (f"{label}: wall_s={w:.1f} cpu_s={c:.1f} target_s={TARGET_S:g} ratio={w / TARGET_S:.2f} "
                    f"map_ms={1e3 * per_map:.3f} cpu_per_point_ms={1e3 * c / max(npts, 1):.1f} "
                    f"maps_per_point={c / max(npts, 1) / per_map:.0f}")
            if "baseline" in versions:
                wb, cb = statistics.median(walls["baseline"]), statistics.median(cpus["baseline"])
                nb_pts = counts["baseline"][0]
                line += (f" baseline_wall_s={wb:.1f} baseline_cpu_s={cb:.1f} cpu_ratio={c / cb:.2f} "
                         f"baseline_maps_per_point={cb / max(nb_pts, 1) / per_map:.0f}")
            print(line, flush=True)


if __name__ == "__main__":
    main()
