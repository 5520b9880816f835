"""The biped's gait classes from footfalls and ground-reaction-force shape.

Names as biomechanists use them for the swing-leg biped (docs/models.md §2
and the literature on its passive gaits). The rules, per footfall pattern:

- symmetric-single-stance: running in place (speed 0), running (a flight
  phase), grounded running (no flight phase);
- asymmetric-double-stance: hopping (in place) when both legs move together
  — they touch down and lift off together *at the same angle* —, otherwise
  galloping in place / bipedal galloping (leaping). On galloping in place the
  legs land split (one in front, one behind: α_l = −α_r at the section), so
  a leading and a trailing leg exist although their footfalls coincide;
- symmetric-double-stance: hopping (in place) when the legs move together,
  skipping in place on the split in-place orbit; a moving gait with a
  flight phase by the same rule as in symmetric-single-double-stance below
  (:func:`flight_class`, M45: the class is the orbit's, not the section's);
  without a flight phase the section holds walks too (the half stride of
  walking starts and ends as this pattern's), named as below;
- asymmetric-single-stance (full strides from a single-stance touch-down):
  running in place, running where the two half strides mirror each other,
  otherwise bipedal galloping with two flight phases (the galloping
  branches reach it where their double stance vanishes);
- symmetric-single-double-stance: hopping in place on the in-place orbit,
  skipping in place on the split in-place orbits; with a flight phase
  (:func:`flight_class`, shared with symmetric-double-stance) and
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
- apex, apex-alternating (the apex section, B10, a full stride that has a
  flight): legs landing together hopping (in place), two half strides
  mirroring each other running (in place), otherwise galloping in place or
  bipedal galloping with one or two flight phases.

The footfall and force helpers are generic (:mod:`gaitatlas.gaits.classify`);
``MODEL.classify`` is :func:`classify`.
"""

from __future__ import annotations

from gaitatlas.gaits.classify import (flight_phases, half_stride_shifted, has_flight, legs_together,
                                     mid_single_support_force, support_fractions)

IN_PLACE_SPEED = 1e-6
#: legs whose section angles differ by more than this (rad) are split
SPLIT_ANGLE = 1e-5
#: a single-humped walk whose force at mid single support exceeds body weight
#: by more than this is grounded running
GROUNDED_RUNNING_MARGIN = 0.15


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


def flight_class(feet, T: float) -> str:
    """A moving gait with a flight phase whose legs neither move together nor
    land split in place, seen from either half-stride double-stance section
    (docs/models.md M45: one rule, so one orbit has one class whichever
    section it was followed from). With two contacts of a leg per stride:
    4-beat hopping when double support lasts at least as long as single
    support, else skipping (the step-hop); with one contact per leg, each
    touch-down overlapping the other leg's push-off: running."""
    contacts = max(sum(1 for f in feet if f.leg == leg) for leg in {f.leg for f in feet}) if feet else 0
    if contacts >= 2:
        _, single, double = support_fractions(feet, T)
        return "4-beat hopping" if double >= single else "skipping"
    return "running"


def classify(pattern: str, metrics, state=None) -> str:
    """The gait class of a gait with :class:`~gaitatlas.gaits.metrics.GaitMetrics` ``metrics``.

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
    if pattern == "asymmetric-single-stance":
        if in_place:
            return "running in place"
        if half_stride_shifted(feet, T):
            return "running" if flight else "grounded running"
        return ("bipedal galloping (two flight phases)" if flight_phases(feet, T) >= 2
                else "bipedal galloping (leaping)")
    if pattern == "symmetric-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        if in_place:
            return "skipping in place"
        if flight:
            return flight_class(feet, T)
        return walking_class(humps, mid_single_support_force(metrics))
    if pattern == "symmetric-single-double-stance":
        if together:
            return "hopping in place" if in_place else "hopping"
        if in_place and flight:
            return "skipping in place"
        if flight:
            return flight_class(feet, T)
        return walking_class(humps, mid_single_support_force(metrics))
    if pattern in ("apex", "apex-alternating"):     # B10: a full stride with a flight
        if together:
            return "hopping in place" if in_place else "hopping"
        if half_stride_shifted(feet, T):
            return "running in place" if in_place else "running"
        if in_place:
            return "galloping in place"
        return ("bipedal galloping (two flight phases)" if flight_phases(feet, T) >= 2
                else "bipedal galloping (leaping)")
    return "unclassified"
