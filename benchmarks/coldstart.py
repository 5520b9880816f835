"""Cold and warm start of ``gaitatlas demo``: wall time with an empty kernel cache and again with it filled.

Each repeat makes fresh temporary cache folders (``NUMBA_CACHE_DIR`` and
``GAITATLAS_CACHE``), runs ``gaitatlas demo --out <tmp> -q`` in a subprocess
with them empty (cold: every kernel compiles), then once more with the same
folders (warm: every kernel loads from the cache). Cold and warm runs
alternate, so a load on the machine that comes and goes affects both alike.
Prints each run's wall time and CPU time (user + system of the demo and the
processes it started, from ``getrusage(RUSAGE_CHILDREN)``: on a shared
machine the wall time also counts the other jobs, the CPU time much less),
their medians and the cold/warm ratios, and checks that the cold and warm
atlases hold the same rows (compiling cannot change a result). The last
line is ``cold_s=<median> warm_s=<median> ratio=<cold/warm> cold_cpu_s=...
warm_cpu_s=... cpu_ratio=...``.

``--no-warmup`` sets ``GAITATLAS_WARMUP=0`` (each kernel compiles on its first
call, in the demo's own process: the cold start without
``gaitatlas.hybrid.warmup``). One repeat takes about 1.5 min on an idle
2-core machine (more when another job shares the cores); the default of 3
repeats, about 5 min.

Run: ``.venv/bin/python benchmarks/coldstart.py [--repeats N] [--no-warmup]``
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def atlas_digest(path: Path) -> str:
    """Hash of every stored row of the atlas (timings are not stored in rows)."""
    h = hashlib.sha256()
    with sqlite3.connect(path) as con:
        for table, order in (("branches", "id"), ("points", "branch_id, idx"),
                             ("bifurcations", "id"), ("connections", "rowid")):
            for row in con.execute(f"SELECT * FROM {table} ORDER BY {order}"):
                h.update(repr(row).encode())
    return h.hexdigest()


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_demo(env: dict, out: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one ``gaitatlas demo`` run."""
    cmd = [sys.executable, "-m", "gaitatlas.cli", "demo", "--out", str(out), "-q"]
    c0 = _children_cpu()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"gaitatlas demo failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return dt, _children_cpu() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="cold/warm pairs (default 3)")
    ap.add_argument("--no-warmup", action="store_true",
                    help="GAITATLAS_WARMUP=0: no compiling ahead on the second core")
    args = ap.parse_args()
    cold, warm, cold_cpu, warm_cpu = [], [], [], []
    for i in range(args.repeats):
        root = Path(tempfile.mkdtemp(prefix="gaitatlas-coldstart-"))
        try:
            env = dict(os.environ, NUMBA_CACHE_DIR=str(root / "numba"),
                       GAITATLAS_CACHE=str(root / "gaitatlas"))
            if args.no_warmup:
                env["GAITATLAS_WARMUP"] = "0"
            for runs, cpus, name in ((cold, cold_cpu, "cold"), (warm, warm_cpu, "warm")):
                wall, cpu = run_demo(env, root / name)
                runs.append(wall)
                cpus.append(cpu)
            same = atlas_digest(root / "cold" / "atlas.sqlite") == atlas_digest(
                root / "warm" / "atlas.sqlite")
            print(f"repeat {i + 1}: cold {cold[-1]:6.1f} s (CPU {cold_cpu[-1]:6.1f} s)  "
                  f"warm {warm[-1]:6.1f} s (CPU {warm_cpu[-1]:6.1f} s)  "
                  f"atlas cold == warm: {'yes' if same else 'NO'}", flush=True)
            if not same:
                sys.exit("the cold and the warm run made different atlases")
        finally:
            shutil.rmtree(root, ignore_errors=True)
    c, w = statistics.median(cold), statistics.median(warm)
    cc, wc = statistics.median(cold_cpu), statistics.median(warm_cpu)
    print(f"median of {args.repeats}: cold {c:.1f} s, warm {w:.1f} s, cold/warm {c / w:.2f}; "
          f"CPU cold {cc:.1f} s, warm {wc:.1f} s, cold/warm {cc / wc:.2f}"
          + (" (GAITATLAS_WARMUP=0)" if args.no_warmup else ""))
    print(f"cold_s={c:.1f} warm_s={w:.1f} ratio={c / w:.2f} "
          f"cold_cpu_s={cc:.1f} warm_cpu_s={wc:.1f} cpu_ratio={cc / wc:.2f}")


if __name__ == "__main__":
    main()
