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
from gaitatlas.models._spring_trunk.declare import SPLIT_ANGLE, angles_split, flights  # noqa: F401

IN_PLACE_SPEED = 1e-6

CLASSES = ("pronking in place", "pronking", "bounding in place", "bounding with gathered suspension",
           "bounding with extended suspension", "bounding with two suspensions")


def pairs_split(state) -> bool:
    """True if both pairs' angles are in the section state and differ (by
    more than ``SPLIT_ANGLE``)."""
    return angles_split(state, "H", "F")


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
