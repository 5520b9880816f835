"""The J study of the leg-pairs model on pronking in place (docs/results/pairs-J/README.md).

Every fold, branch point and period doubling of pronking in place
(`quadruped_pairs`, pattern `pronking`, E = y0 in [1.02, 3]) is followed in
(E, 1/J) from J = 1000 (the J = inf points; 1/J = 0 itself is only a limit:
there the finite-J map's pitch block is a Jordan block at +1) and from J = 3
and J = 0.3 (the pitch block's period doublings, which do not exist at large
J), for J from 1000 down to 0.1. Writes DIR/critical.json (default: this
folder) and prints the codimension-two points.

    python docs/results/pairs-J/pairs_j_study.py [DIR]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from gaitatlas.continuation.codim2 import merge_records, write_critical
from gaitatlas.continuation.gaits import gait_critical_points
from gaitatlas.gaits import PoincareMap

E_RANGE = (1.02, 3.0)
Q_RANGE = (1e-3, 10.0)          # 1/J: J from 1000 to 0.1


def on_curve(curves, q, e, tol=1e-5):
    """Whether (q, E) lies on one of the curves (within tol of a polyline segment, in 1/J and E)."""
    p = np.array([q, e])
    for c in curves:
        P = np.column_stack([c.params, c.energy])
        for a, b in zip(P[:-1], P[1:]):
            d = b - a
            t = 0.0 if not d @ d else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
            if np.linalg.norm(a + t * d - p) <= tol * max(1.0, abs(q)):
                return True
    return False


def study(out: Path) -> list[dict]:
    records, followed = [], []
    for J0 in (1000.0, 3.0, 0.3):
        t0 = time.time()
        pmap = PoincareMap("quadruped_pairs", "pronking", {"J": J0}, rtol=1e-12, atol=1e-12)
        recs, curves, failed = gait_critical_points(
            pmap, "J", pmap.vector({"y": 1.03}), q0=1.0 / J0, to_model=lambda q: 1.0 / q, name="1/J",
            param_range=Q_RANGE, energy_range=E_RANGE,
            skip=lambda kind, e, q=1.0 / J0: on_curve(followed, q, e))
        followed += curves
        for c in curves:
            kind, e = c.start
            print(f"J0={J0:g}: {kind} at E={e:.6f}: {len(c.params)} points, J {1 / c.params.max():.4g}..{1 / c.params.min():.4g}, "
                  f"E {c.energy.min():.8f}..{c.energy.max():.8f}; ends: {'; '.join(c.stop)}")
        for f in failed:
            print(f"J0={J0:g}: {f[0]} at E={f[1]:.6f} not followed: {f[2]}")
        records += recs
        print(f"  ({time.time() - t0:.0f} s)")
    records = merge_records(records)
    write_critical(out / "critical.json", records)
    print(f"{len(records)} records -> {out / 'critical.json'}")
    for r in records:
        if r["kind"] != "limit":
            print(f"{r['kind']:30s} J={r['params']['J']:.9f} E={r['energy']:.9f} ({r['curve']} curve{'' if r['refined'] else ', unrefined'})")
    return records


if __name__ == "__main__":
    study(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
