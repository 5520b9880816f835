"""Wall time of the full default biped exploration, with 1 and with N workers.

Runs ``explore`` with default ``ExploreOptions`` (all four footfall patterns,
energy ≤ 3) into a fresh temporary file, once with one process and once with
``--workers N`` worker processes (default: all cores), with numba's compiled
kernels taken from the on-disk cache (one warm-up map first, so compilation is
not timed), and prints for each the time and the number of branches, points and
bifurcations, then the speed-up and whether both atlases hold the same branches.
The last line is ``wall_s=<float> branches=<int> points=<int> bifurcations=<int>``
for one worker (the figure ``benchmarks/compare.py`` reads), followed by
``wall_workers_s=<float> workers=<int> speedup=<float>``. BLAS threads are
limited to one. Target: ≤ 120 s on one worker.

Run: ``.venv/bin/python benchmarks/atlas.py [--workers N] [--one-only]``
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from gaitatlas.explorer import ExploreOptions, explore  # noqa: E402
from gaitatlas.explorer.workers import default_workers  # noqa: E402
from gaitatlas.gaits import PoincareMap  # noqa: E402
from gaitatlas.models import get_model  # noqa: E402


def run(workers: int):
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        atlas = explore(os.path.join(d, "atlas.sqlite"), "biped", options=ExploreOptions(),
                        workers=workers)
        wall = time.perf_counter() - t0
        s = atlas.summary()
        names = [(b["pattern"], b["name"], b["points"]) for b in atlas.branches()]
        atlas.close()
    print(f"default exploration, {workers} worker(s): {wall:.1f} s, {s['branches']} branches, "
          f"{s['points']} points, {s['bifurcations']} bifurcations {s['bifurcations_by_kind']}",
          flush=True)
    return wall, s, names


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--one-only", action="store_true", help="only the one-worker run")
    args = ap.parse_args()
    for pattern in get_model("biped").explore_patterns:  # compile / load every kernel before timing
        P = PoincareMap("biped", pattern)
        P(P.vector({"yd": -1.0}))
        P.jacobian(P.vector({"yd": -1.0}))
    wall, s, names = run(1)
    line = (f"wall_s={wall:.2f} branches={s['branches']} points={s['points']} "
            f"bifurcations={s['bifurcations']}")
    if args.one_only or args.workers == 1:
        print(line)
        return
    wall_n, s_n, names_n = run(args.workers)
    print(f"speed-up with {args.workers} workers: {wall / wall_n:.2f}; same branches: {names == names_n}")
    print(f"{line} wall_workers_s={wall_n:.2f} workers={args.workers} speedup={wall / wall_n:.2f}")


if __name__ == "__main__":
    main()
