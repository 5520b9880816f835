"""Gait layer of ``biped_slip`` (docs/models.md §3): apex section for running,
mid-stance section for walking (see :mod:`gaitatlas.models.biped_slip.section`
for the sections and why mid-stance).

Patterns:

- ``running``       half stride apex → apex (one stance), relabel l↔r;
                    zr = (ẋ, y) at the apex (ẏ = 0).
- ``running-full``  full stride (two stances) apex → apex.
- ``walking``       half stride from mid-stance of the right leg to mid-stance
                    of the left one, relabel; zr = (ẋ, y, ẏ) (x = foot_r).
- ``walking-full``  full stride between right mid-stances.

The half-stride patterns need symmetric legs (``dalpha_l`` = 0). Multipliers
are those of the pattern's map (half stride for the symmetric patterns, as
for the ``biped``); the +1 of the energy family is trivial.

The named starting points are in :mod:`.named`.
"""

from __future__ import annotations

from gaitatlas.gaits.patterns import GaitLayer, Pattern
from gaitatlas.hybrid.model import ParameterError

from . import section as _sec

SECTION_MODULE = "gaitatlas.models.biped_slip.section"

_RUN = ("xd", "y")
_WALK = ("xd", "y", "yd")


def _pattern(name, code, keys, half, doc):
    return Pattern(name, code, keys, half, doc, model="biped_slip", cfg=(float(code),),
                   swing_zero=False, section_touchdown_leg=None)


PATTERNS = {p.name: p for p in (
    _pattern("running", _sec.RUNNING, _RUN, True,
             "apex to apex over one stance of the right leg, then relabel l-r"),
    _pattern("running-full", _sec.RUNNING_FULL, _RUN, False,
             "apex to apex over a right and a left stance"),
    _pattern("walking", _sec.WALKING, _WALK, True,
             "mid-stance of the right leg (vertical) to mid-stance of the left leg, "
             "then relabel l-r"),
    _pattern("walking-full", _sec.WALKING_FULL, _WALK, False,
             "mid-stance of the right leg to its next mid-stance"),
)}

SECTION_REASONS = {
    _sec.BELOW_GROUND: "state below the ground (y must be > 0)",
    _sec.BAD_LENGTH: "wrong number of section coordinates",
    _sec.NOT_COMPRESSED: "the stance leg of a mid-stance section must be compressed (y < 1)",
    _sec.READY_LEG_IN_STANCE: "footfall sequence broken: at the apex the leg due to land "
                              "next is not ready (a leg is in stance or the legs did not "
                              "alternate)",
    _sec.SWING_LEG_IN_STANCE: "footfall sequence broken: the other leg is in stance at "
                              "mid-stance (no single support there)",
    _sec.NOT_FINITE: "section state values must be finite numbers",
}


def check_params(pattern: Pattern, params) -> None:
    if pattern.half_stride and params["dalpha_l"] != 0.0:
        raise ParameterError(
            f"pattern {pattern.name} is a relabelled half stride, which needs symmetric legs "
            f"(dalpha_l = 0, got {params['dalpha_l']:g}); use {pattern.name}-full")


#: the gait layer of ``biped_slip`` (:meth:`BipedSlip.gait_layer`)
LAYER = GaitLayer("biped_slip", SECTION_MODULE, PATTERNS, SECTION_REASONS, "running",
                  check=check_params)
