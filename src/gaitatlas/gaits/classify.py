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
  place for the same reason;
- symmetric-single-double-stance: hopping in place on the in-place orbit,
  skipping in place on the split in-place orbits; with a flight phase 4-beat
  hopping (single-humped forces) or skipping (double-humped); without flight
  walking, named by the humps of the vertical GRF: triple-humped,
  double-humped, or level (one hump or flat).

``swing_oscillations`` counts the swing leg's oscillations per swing phase:
half the number of reversals of α̇ in swing, rounded up.
"""

from __future__ import annotations

import math

IN_PLACE_SPEED = 1e-6
#: legs whose section angles differ by more than this (rad) are split
SPLIT_ANGLE = 1e-5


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


def swing_oscillations(reversals: dict[str, int] | None) -> int:
    if not reversals:
        return 0
    return int(math.ceil(max(reversals.values()) / 2))


def legs_split(state) -> bool:
    """True if both legs are in the section state and at different angles."""
    if not state or "alpha_l" not in state or "alpha_r" not in state:
        return False
    return abs(state["alpha_l"] - state["alpha_r"]) > SPLIT_ANGLE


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
        return "skipping in place" if in_place else "skipping"
    if pattern == "symmetric-single-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        if in_place and flight:
            return "skipping in place"
        if flight:
            return "skipping" if humps >= 2 else "4-beat hopping"
        if humps >= 3:
            return "triple-humped walking"
        if humps == 2:
            return "double-humped walking"
        return "level walking"
    return "unclassified"
