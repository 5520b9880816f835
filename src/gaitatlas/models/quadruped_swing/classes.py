"""Gait classes of ``quadruped_swing`` by Hildebrand's conventions
(docs/models.md S6, S7 Decision 4), from the footfalls of one stride.

Two legs are *together* when their touch-downs and lift-offs coincide
(:func:`gaitatlas.gaits.classify.legs_together`). A gait is *symmetric*
when each right leg does what its left twin does half a stride later.

Symmetric gaits:

- diagonal pairs (LH, RF) and (RH, LF) together: trot (trotting in place at
  speed 0); lateral pairs (LH, LF) and (RH, RF) together: pace (pacing in
  place);
- otherwise 4-beat: the fore-footfall lag behind the hind footfall
  ``(t_LF − t_LH)/T mod 1`` below 1/2 is the lateral sequence (LH, LF, RH,
  RF), above it the diagonal sequence (LH, RF, RH, LF); a hind duty factor
  ≥ 1/2 makes it a walk, below 1/2 a running walk.

Asymmetric gaits:

- all four together: pronking (in place at speed 0; the pairs split by
  their section angles: pronking in place, named by its suspension);
- both pairs together: bounding with gathered suspension (the one flight
  ends with the hind legs' touch-down), with extended suspension (ends with
  the fore legs'), with two suspensions; bounding in place at speed 0;
- one pair together, the other split: half-bound with gathered / extended
  suspension (which pair's touch-down ends the flight), or with two
  suspensions;
- both pairs split: a gallop — transverse when the leading legs (the
  second of each pair to land) are on the same side, rotary when on
  opposite sides.
"""

from __future__ import annotations

from dataclasses import replace

from gaitatlas.gaits.classify import legs_together
from gaitatlas.models._spring_trunk.declare import SPLIT_ANGLE, angles_split, flights  # noqa: F401

IN_PLACE_SPEED = 1e-6
#: footfalls within this fraction of the stride coincide
TOGETHER = 1e-6

CLASSES = (
    "pronking in place", "pronking",
    "bounding in place", "bounding with gathered suspension", "bounding with extended suspension",
    "bounding with two suspensions",
    "half-bound with gathered suspension", "half-bound with extended suspension",
    "half-bound with two suspensions",
    "transverse gallop", "rotary gallop",
    "trotting in place", "trot", "pacing in place", "pace",
    "walk, lateral sequence", "walk, diagonal sequence",
    "running walk, lateral sequence", "running walk, diagonal sequence",
)


def _of(feet, *legs):
    return [f for f in feet if f.leg in legs]


def together(feet, T, a: str, b: str) -> bool:
    """Legs ``a`` and ``b`` land and lift off together."""
    return legs_together(_of(feet, a, b), T, TOGETHER)


def mirrored(feet, T, a: str, b: str) -> bool:
    """Leg ``b`` does what leg ``a`` does half a stride later."""
    shifted = [replace(f, touchdown=(f.touchdown + 0.5 * T) % T, liftoff=(f.liftoff + 0.5 * T) % T)
               for f in feet if f.leg == a]
    return legs_together(shifted + _of(feet, b), T, TOGETHER)


def symmetric(feet, T) -> bool:
    """Right legs half a stride after their left twins (Hildebrand's symmetric gaits)."""
    return mirrored(feet, T, "LH", "RH") and mirrored(feet, T, "LF", "RF")


def first_touchdown(feet, leg: str) -> float:
    return min(f.touchdown for f in feet if f.leg == leg)


def fore_lag(feet, T) -> float:
    """Hildebrand's phase: the lag of LF's touch-down behind LH's, a fraction of the stride."""
    return ((first_touchdown(feet, "LF") - first_touchdown(feet, "LH")) / T) % 1.0


def leading(feet, T, a: str, b: str) -> str:
    """The leading leg of a split pair: the second of the two to land (the
    shorter cyclic gap runs from the other one's touch-down to its)."""
    ta, tb = first_touchdown(feet, a), first_touchdown(feet, b)
    return b if (tb - ta) % T < (ta - tb) % T else a


def _suspension(feet, T) -> str:
    fl = flights(feet, T)
    if len(fl) >= 2:
        return "with two suspensions"
    if fl and all(leg.endswith("H") for leg in fl[0]):
        return "with gathered suspension"
    if fl and all(leg.endswith("F") for leg in fl[0]):
        return "with extended suspension"
    return "with gathered suspension" if fl and fl[0][0].endswith("H") else "with extended suspension"


def pairs_split(state) -> bool:
    """True if the hind and fore legs' section angles differ (in-place pronks
    with the pairs swinging against each other)."""
    return angles_split(state, "LH", "LF")


def classify(pattern: str, metrics, state=None) -> str:
    T = metrics.stride_time
    feet = metrics.footfalls
    in_place = abs(metrics.speed) < IN_PLACE_SPEED
    hind = together(feet, T, "LH", "RH")
    fore = together(feet, T, "LF", "RF")
    if hind and fore and together(feet, T, "LH", "LF") and not pairs_split(state):
        return "pronking in place" if in_place else "pronking"
    if symmetric(feet, T) and not (hind and fore):
        if together(feet, T, "LH", "RF") and together(feet, T, "RH", "LF"):
            return "trotting in place" if in_place else "trot"
        if together(feet, T, "LH", "LF") and together(feet, T, "RH", "RF"):
            return "pacing in place" if in_place else "pace"
        seq = "lateral sequence" if fore_lag(feet, T) < 0.5 else "diagonal sequence"
        walk = metrics.duty_factors.get("LH", 0.0) >= 0.5
        return f"{'walk' if walk else 'running walk'}, {seq}"
    if hind and fore:
        if in_place:
            fl = flights(feet, T)
            if fl and all(len(g) == 4 for g in fl):
                return "pronking in place"
            return "bounding in place"
        return f"bounding {_suspension(feet, T)}"
    if hind or fore:
        return f"half-bound {_suspension(feet, T)}"
    same_side = leading(feet, T, "LH", "RH")[0] == leading(feet, T, "LF", "RF")[0]
    return "transverse gallop" if same_side else "rotary gallop"
