"""Median time per Poincaré map: compiled engine vs the scipy oracle.

For three representative biped maps (rtol = atol = 1e-10) prints the median
wall time per map of the compiled engine (the numba ``poincare_map`` called
from Python with preallocated buffers) and of the scipy ``solve_ivp`` oracle,
measured in the same run, and their ratio. The last line,
``median_us=<float> ratio_vs_scipy=<float>``, gives the worst of the three.

Run: ``.venv/bin/python benchmarks/poincare_map.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaitatlas.gaits import PoincareMap, find_gait
from gaitatlas.hybrid.reference import reference_poincare_map


def cases():
    hop = find_gait("biped", "asymmetric-double-stance",
                    {"xd": 0.05, "yd": -0.70, "alpha_l": 0.013, "alpha_r": 0.013}, fix="xd")
    return [
        ("running in place (symmetric-single-stance)", "symmetric-single-stance",
         {"yd": -1.5}),
        ("forward hopping (asymmetric-double-stance)", "asymmetric-double-stance",
         hop.state),
        ("perturbed skip (symmetric-double-stance)", "symmetric-double-stance",
         {"xd": 0.1, "yd": -1.2, "alpha_l": 0.03, "alpha_r": 0.02}),
    ]


def time_engine(pmap: PoincareMap, z: np.ndarray, repeats: int, inner: int) -> float:
    k = pmap.kernel
    out = np.zeros(pmap.dim)
    args = (z, pmap.p, pmap.cfg, pmap.rtol, pmap.atol, pmap.t_max, pmap.max_events, out,
            pmap._info, pmap._ev_t, pmap._ev_k, pmap._ev_y, pmap._ev_z)
    k.poincare_map(*args)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            k.poincare_map(*args)
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples)


def time_scipy(pmap: PoincareMap, z: np.ndarray, repeats: int) -> float:
    reference_poincare_map(pmap, z)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        reference_poincare_map(pmap, z)
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--inner", type=int, default=200)
    args = ap.parse_args()
    worst_us, worst_ratio = 0.0, float("inf")
    print(f"{'map':48s} {'engine_us':>10s} {'scipy_us':>10s} {'ratio':>8s} {'steps':>6s} {'events':>6s}")
    for name, pattern, state in cases():
        pmap = PoincareMap("biped", pattern, rtol=1e-10, atol=1e-10)
        z = pmap.vector(state)
        r = pmap(z)
        assert r.outcome.ok, r.outcome
        ref, *_ = reference_poincare_map(pmap, z)
        assert ref is not None and np.max(np.abs(ref - r.z)) < 1e-8
        te = time_engine(pmap, z, args.repeats, args.inner)
        ts = time_scipy(pmap, z, max(5, args.repeats // 3))
        ratio = ts / te
        print(f"{name:48s} {te * 1e6:10.2f} {ts * 1e6:10.1f} {ratio:8.1f} {r.n_steps:6d} {r.n_events:6d}")
        worst_us = max(worst_us, te * 1e6)
        worst_ratio = min(worst_ratio, ratio)
    print(f"median_us={worst_us:.2f} ratio_vs_scipy={worst_ratio:.1f}")


if __name__ == "__main__":
    main()
