"""Wall time of the full default biped exploration on one core.

Runs ``explore`` with default ``ExploreOptions`` (all four footfall patterns,
energy ≤ 3) into a fresh temporary file, with numba's compiled kernels taken
from the on-disk cache (one warm-up map first, so compilation is not timed),
and prints the time and the number of branches, points and bifurcations,
ending with ``wall_s=<float> branches=<int> points=<int> bifurcations=<int>``.
BLAS threads are limited to one. Target: ≤ 120 s (moonshot 20 s).

Run: ``.venv/bin/python benchmarks/atlas.py``
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import tempfile  # noqa: E402
import time  # noqa: E402

from gaitatlas.explorer import ExploreOptions, explore  # noqa: E402
from gaitatlas.gaits import PoincareMap  # noqa: E402
from gaitatlas.models import get_model  # noqa: E402


def main() -> None:
    for pattern in get_model("biped").explore_patterns:  # compile / load every kernel before timing
        P = PoincareMap("biped", pattern)
        P(P.vector({"yd": -1.0}))
        P.jacobian(P.vector({"yd": -1.0}))
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        atlas = explore(os.path.join(d, "atlas.sqlite"), "biped", options=ExploreOptions())
        wall = time.perf_counter() - t0
        s = atlas.summary()
        atlas.close()
    print(f"default exploration: {wall:.1f} s, {s['branches']} branches, {s['points']} points, "
          f"{s['bifurcations']} bifurcations {s['bifurcations_by_kind']}")
    print(f"wall_s={wall:.2f} branches={s['branches']} points={s['points']} "
          f"bifurcations={s['bifurcations']}")


if __name__ == "__main__":
    main()
