"""Gait classes of ``quadruped_pairs`` (docs/models.md S6, Hildebrand's names).

From the footfalls of one stride (apex to apex, so every stride has a flight):

- the pairs land and lift off together, at the same angle: pronking (in
  place at speed 0);
- at speed 0 otherwise: pronking in place if the pairs land together (split:
  they swing against each other; the branch name says which suspension,
  ``MODEL.in_place_side``), else bounding in place;
- moving, pairs apart: bounding with two suspensions (two flights per
  stride), or with one: with gathered suspension if the flight ends with the
  hind pair's touch-down (the fore pair has just pushed off and swung back,
  the hind pair forward: the legs are gathered under the trunk), with
  extended suspension if it ends with the fore pair's touch-down.
"""

from __future__ import annotations

from gaitatlas.gaits.classify import legs_together

IN_PLACE_SPEED = 1e-6
#: pairs whose section angles differ by more than this (rad) are split
SPLIT_ANGLE = 1e-5

CLASSES = ("pronking in place", "pronking", "bounding in place", "bounding with gathered suspension",
           "bounding with extended suspension", "bounding with two suspensions")


def pairs_split(state) -> bool:
    """True if both pairs' angles are in the section state and differ."""
    if not state or "alpha_H" not in state or "alpha_F" not in state:
        return False
    return abs(state["alpha_H"] - state["alpha_F"]) > SPLIT_ANGLE


def _in_stance(feet, t, T) -> bool:
    for f in feet:
        a, b = f.touchdown, f.liftoff
        if (a <= t < b) if b >= a else (t >= a or t < b):
            return True
    return False


def flights(feet, T, tol=1e-7):
    """The legs whose touch-downs end a flight, one tuple per flight (in stride
    order; pairs landing within ``tol`` T of each other end the same one)."""
    eps = tol * max(T, 1.0)
    ends = sorted(f.touchdown for f in feet if not _in_stance(feet, (f.touchdown - eps) % T, T))
    groups: list[list[float]] = []
    for t in ends:
        if groups and t - groups[-1][-1] <= eps:
            groups[-1].append(t)
        else:
            groups.append([t])
    out = []
    for g in groups:
        out.append(tuple(sorted({f.leg for f in feet if any(abs(f.touchdown - t) <= eps for t in g)})))
    return out


def classify(pattern: str, metrics, state=None) -> str:
    T = metrics.stride_time
    feet = metrics.footfalls
    in_place = abs(metrics.speed) < IN_PLACE_SPEED
    fl = flights(feet, T)
    together = legs_together(feet, T) and not pairs_split(state)
    if together:
        return "pronking in place" if in_place else "pronking"
    if in_place:
        if fl and all(len(g) == 2 for g in fl):
            return "pronking in place"
        return "bounding in place"
    if len(fl) >= 2:
        return "bounding with two suspensions"
    if fl and fl[0] == ("H",):
        return "bounding with gathered suspension"
    if fl and fl[0] == ("F",):
        return "bounding with extended suspension"
    return "pronking"
