"""Gait classes from footfalls and ground-reaction-force shape.

Names as biomechanists use them for the swing-leg biped (MODELS.md §2 and the
literature on its passive gaits). The rules, per footfall pattern:

- symmetric-single-stance: running in place (speed 0), running (a flight
  phase), grounded running (no flight phase);
- asymmetric-double-stance: hopping (in place) when both legs move together
  — they touch down and lift off together *at the same angle* —, otherwise
  galloping in place / bipedal galloping (leaping). On galloping in place the
  legs land split (one in front, one behind: α_l = −α_r at the section), so
  a leading and a trailing leg exist although their footfalls coincide;
- symmetric-double-stance: hopping (in place) when the legs move together,
  otherwise skipping (in place) — the split in-place orbit is skipping in
  place for the same reason; without a flight phase the section holds
  walks too (the half stride of walking starts and ends as this pattern's),
  named as below;
- symmetric-single-double-stance: hopping in place on the in-place orbit,
  skipping in place on the split in-place orbits; with a flight phase and
  two contacts of each leg per stride 4-beat hopping where the legs share
  most of their stance time (double support at least as long as single
  support: near the in-place orbit the legs land almost together) and
  skipping where single support dominates (each leg lands twice in a row,
  the step-hop of human skipping); with a flight phase and one contact per
  leg running (each touch-down overlaps the other leg's push-off); without
  flight walking, named by the humps of the vertical GRF: triple-humped,
  double-humped, or level (one hump or flat) — unless the single-humped
  force rises more than 15 % above body weight at mid single support (the
  COM is at its lowest there, it bounces instead of vaulting): grounded
  running. (A level walk between double- and triple-humped walking passes
  1.1 there, hence the margin.)

``swing_oscillations`` counts the swing leg's oscillations per swing phase:
half the number of reversals of α̇ in swing, rounded up.
"""

from __future__ import annotations

import math

import numpy as np

IN_PLACE_SPEED = 1e-6
#: legs whose section angles differ by more than this (rad) are split
SPLIT_ANGLE = 1e-5
#: a single-humped walk whose force at mid single support exceeds body weight
#: by more than this is grounded running
GROUNDED_RUNNING_MARGIN = 0.15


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


def legs_split(state) -> bool:
    """True if both legs are in the section state and at different angles."""
    if not state or "alpha_l" not in state or "alpha_r" not in state:
        return False
    return abs(state["alpha_l"] - state["alpha_r"]) > SPLIT_ANGLE


def walking_class(humps: int, force_mid_single: float) -> str:
    """A gait without flight and with one contact per leg: walking named by
    its GRF humps, or grounded running (one hump well above body weight at
    mid single support; ``force_mid_single`` in M g)."""
    if humps >= 3:
        return "triple-humped walking"
    if humps == 2:
        return "double-humped walking"
    if force_mid_single > 1.0 + GROUNDED_RUNNING_MARGIN:
        return "grounded running"
    return "level walking"


def classify(pattern: str, metrics, state=None) -> str:
    """The gait class of a gait with :class:`GaitMetrics` ``metrics``.

    ``state`` (the section state as a mapping of keys to values) tells legs
    that land together at the same angle (hopping) from legs that land
    together split (galloping / skipping in place); without it only the
    footfall timing counts.
    """
    T = metrics.stride_time
    feet = metrics.footfalls
    in_place = abs(metrics.speed) < IN_PLACE_SPEED
    flight = has_flight(feet, T)
    together = legs_together(feet, T) and not (pattern != "symmetric-single-stance" and legs_split(state))
    humps = max(metrics.humps.values()) if metrics.humps else 0
    if pattern == "symmetric-single-stance":
        if in_place:
            return "running in place"
        return "running" if flight else "grounded running"
    if pattern == "asymmetric-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        return "galloping in place" if in_place else "bipedal galloping (leaping)"
    if pattern == "symmetric-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        if in_place:
            return "skipping in place"
        return "skipping" if flight else walking_class(humps, mid_single_support_force(metrics))
    if pattern == "symmetric-single-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        if in_place and flight:
            return "skipping in place"
        contacts = max(sum(1 for f in feet if f.leg == leg) for leg in {f.leg for f in feet}) if feet else 0
        if flight and contacts >= 2:
            _, single, double = support_fractions(feet, T)
            return "4-beat hopping" if double >= single else "skipping"
        if flight:  # one contact per leg, overlapping at the touch-downs
            return "running"
        return walking_class(humps, mid_single_support_force(metrics))
    return "unclassified"
