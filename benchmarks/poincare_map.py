"""Median time per Poincaré map: compiled engine vs the scipy oracle.

For three representative biped maps — one periodic gait each of running,
hopping and skipping, mid-branch points of the default atlas — at rtol = atol
= 1e-10, prints the median wall time per map of the compiled engine (the
numba ``poincare_map_packed`` called from Python with the map's preallocated
buffers, as ``PoincareMap.__call__`` calls it) and of the scipy ``solve_ivp``
oracle, measured in the same run, and their ratio.
Two more maps (running in place, and a non-periodic state with a long flight,
the slowest case we know) are printed for information. The last line,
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


# representative maps: one periodic gait of each family, taken from the
# default atlas (mid-branch points) and Newton-corrected here
GAITS = [
    ("forward running, 1 swing osc. (symmetric-single-stance)", "symmetric-single-stance",
     {"xd": 0.9409372919, "yd": -0.3319767181, "alpha_r": 0.3345536499,
      "alpha_l": -0.3762148401, "alphad_l": 0.6782155427}),
    ("forward hopping (asymmetric-double-stance)", "asymmetric-double-stance",
     {"xd": 1.1497378982, "yd": -0.7024814732, "alpha_l": 0.2707956644,
      "alpha_r": 0.2707956645}),
    ("forward skipping (symmetric-double-stance)", "symmetric-double-stance",
     {"xd": 0.5495676907, "yd": -0.3195480498, "alpha_l": -0.2619914197,
      "alpha_r": 0.2620060897}),
]
# further maps, printed for information only (not in the final line)
EXTRA = [
    ("running in place (symmetric-single-stance)", "symmetric-single-stance", {"yd": -1.5}),
    ("perturbed state, long flight (symmetric-double-stance)", "symmetric-double-stance",
     {"xd": 0.1, "yd": -1.2, "alpha_l": 0.03, "alpha_r": 0.02}),
]


def cases():
    out = []
    for name, pattern, guess in GAITS:
        g = find_gait("biped", pattern, guess, fix="xd")
        assert g.solution.converged, (name, g.solution.reason)
        out.append((name, pattern, g.state, True))
    out += [(name, pattern, state, False) for name, pattern, state in EXTRA]
    return out


def time_engine(pmap: PoincareMap, z: np.ndarray, repeats: int, inner: int) -> float:
    # the engine call of PoincareMap.__call__: the packed kernel entry with
    # the map's own buffers (tolerances, cfg, event log and workspace)
    k = pmap.kernel
    out = np.zeros(pmap.dim)
    args = (z, pmap.p, out, pmap._buf, pmap._ibuf)
    k.poincare_map_packed(*args)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            k.poincare_map_packed(*args)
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
    print(f"{'map':56s} {'engine_us':>10s} {'scipy_us':>10s} {'ratio':>8s} {'steps':>6s} {'events':>6s}")
    for name, pattern, state, headline in cases():
        pmap = PoincareMap("biped", pattern, rtol=1e-10, atol=1e-10)
        z = pmap.vector(state)
        r = pmap(z)
        assert r.outcome.ok, r.outcome
        ref, *_ = reference_poincare_map(pmap, z)
        assert ref is not None and np.max(np.abs(ref - r.z)) < 1e-8
        te = time_engine(pmap, z, args.repeats, args.inner)
        ts = time_scipy(pmap, z, max(5, args.repeats // 3))
        ratio = ts / te
        mark = "" if headline else "  (extra)"
        print(f"{name:56s} {te * 1e6:10.2f} {ts * 1e6:10.1f} {ratio:8.1f} {r.n_steps:6d} "
              f"{r.n_events:6d}{mark}")
        if headline:
            worst_us = max(worst_us, te * 1e6)
            worst_ratio = min(worst_ratio, ratio)
    print(f"median_us={worst_us:.2f} ratio_vs_scipy={worst_ratio:.1f}")


if __name__ == "__main__":
    main()
