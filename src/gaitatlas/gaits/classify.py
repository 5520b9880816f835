"""Gait-class helpers from footfalls and ground-reaction-force shape.

Generic pieces every model's classifier may use: whether a stride has a
flight phase, whether two legs move together, the fractions of the stride
with no, one and two or more legs in stance, the vertical GRF at mid single
support, index runs on a periodic stride grid, and the swing-oscillation
count. The classes themselves are the model's (``Model.classify``; the
biped's rules are :mod:`gaitatlas.models.biped.classes`): :func:`classify`
asks the model.

``swing_oscillations`` counts the swing leg's oscillations per swing phase:
half the number of reversals of α̇ in swing, rounded up.
"""

from __future__ import annotations

from dataclasses import replace

import math

import numpy as np


def _union_covers(intervals, T, tol):
    """True if the union of (start, end) intervals on the circle [0, T) covers it."""
    segs = []
    for a, b in intervals:
        if b >= a:
            segs.append((a, b))
        else:
            segs.extend([(a, T), (0.0, b)])
    segs.sort()
    reach = 0.0
    for a, b in segs:
        if a > reach + tol:
            return False
        reach = max(reach, b)
    return reach >= T - tol


def has_flight(footfalls, T) -> bool:
    return not _union_covers([(f.touchdown, f.liftoff) for f in footfalls], T, 1e-9 * max(T, 1.0))


def flight_phases(footfalls, T) -> int:
    """How many flight phases (no leg on the ground) the stride has."""
    iv = sorted(((f.touchdown % T, (f.touchdown % T) + f.duration(T)) for f in footfalls))
    if not iv:
        return 1
    gaps, end = 0, iv[0][1]
    for a, b in iv[1:]:
        if a > end + 1e-9 * max(T, 1.0):
            gaps += 1
        end = max(end, b)
    # the gap that wraps round the stride's end
    if iv[0][0] + T > end + 1e-9 * max(T, 1.0):
        gaps += 1
    return gaps


def half_stride_shifted(footfalls, T, tol=1e-6) -> bool:
    """True if the legs' footfalls are the same half a stride apart (a
    symmetric gait seen over a full stride): two legs, each the other
    shifted by T/2."""
    legs = sorted({f.leg for f in footfalls})
    if len(legs) != 2:
        return False
    shifted = [replace(f, touchdown=(f.touchdown + 0.5 * T) % T, liftoff=(f.liftoff + 0.5 * T) % T)
               for f in footfalls if f.leg == legs[0]]
    return legs_together(shifted + [f for f in footfalls if f.leg == legs[1]], T, tol)


def legs_together(footfalls, T, tol=1e-6) -> bool:
    by_leg: dict[str, list] = {}
    for f in footfalls:
        by_leg.setdefault(f.leg, []).append(f)
    legs = list(by_leg)
    if len(legs) < 2:
        return False
    a, b = by_leg[legs[0]], by_leg[legs[1]]
    if len(a) != len(b):
        return False

    def close(x, y):
        d = abs(x - y) % T
        return min(d, T - d) <= tol * max(T, 1.0)

    used = set()
    for fa in a:
        match = [i for i, fb in enumerate(b) if i not in used and close(fa.touchdown, fb.touchdown)
                 and close(fa.liftoff, fb.liftoff)]
        if not match:
            return False
        used.add(match[0])
    return True


def support_fractions(footfalls, T, samples: int = 20000) -> tuple[float, float, float]:
    """Fractions of the stride with no, one and two or more legs in stance."""
    t = (np.arange(samples) + 0.5) * (T / samples)
    n = np.zeros(samples, dtype=int)
    by_leg: dict[str, np.ndarray] = {}
    for f in footfalls:
        if f.liftoff >= f.touchdown:
            inside = (t >= f.touchdown) & (t < f.liftoff)
        else:
            inside = (t >= f.touchdown) | (t < f.liftoff)
        by_leg[f.leg] = by_leg.get(f.leg, np.zeros(samples, bool)) | inside
    for mask in by_leg.values():
        n += mask
    return float(np.mean(n == 0)), float(np.mean(n == 1)), float(np.mean(n >= 2))


def mid_single_support_force(metrics) -> float:
    """Total vertical GRF (M g) at the middle of the longest single-support
    interval; nan without single support. Above 1 the COM is at a minimum
    there (ÿ = F − 1 > 0): a bouncing, running-like stance."""
    if not metrics.vertical_grf:
        return float("nan")
    forces = np.array(list(metrics.vertical_grf.values()))
    loaded = (forces > 1e-9).sum(axis=0) == 1
    if not loaded.any():
        return float("nan")
    run = max(periodic_runs(loaded), key=len)   # longest single support
    return float(forces[:, run[len(run) // 2]].sum())


def periodic_runs(mask: np.ndarray) -> list[np.ndarray]:
    """The index runs where ``mask`` holds, on a periodic grid (a stride): a
    run cut by the grid's end is joined to the one at its start."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == mask.size - 1:
        runs = [np.concatenate([runs[-1], runs[0]])] + runs[1:-1]
    return runs


def swing_oscillations(reversals: dict[str, int] | None) -> int:
    if not reversals:
        return 0
    return int(math.ceil(max(reversals.values()) / 2))


def classify(model, pattern: str, metrics, state=None) -> str:
    """The gait class the model (a name or :class:`~gaitatlas.models.Model`)
    gives a gait with :class:`~gaitatlas.gaits.metrics.GaitMetrics` ``metrics``
    on ``pattern`` (section state ``state``, a mapping of keys to values)."""
    from gaitatlas.models import get_model

    return get_model(model).classify(pattern, metrics, state)
