"""Footfall patterns of the biped (MODELS.md B7, B8) and their section layouts."""

from __future__ import annotations

from dataclasses import dataclass

from gaitatlas.hybrid.model import ParameterError

from .sections import biped as _sec


@dataclass(frozen=True)
class Pattern:
    """A footfall pattern: which section start, which map, which keys.

    ``keys`` are the reduced section coordinates in order; ``half_stride``
    says the map is a half stride followed by relabelling l↔r (M6).
    """

    name: str
    code: int
    keys: tuple[str, ...]
    half_stride: bool
    doc: str

    @property
    def single_stance(self) -> bool:
        return len(self.keys) == 5


_SINGLE = ("xd", "yd", "alpha_r", "alpha_l", "alphad_l")
_DOUBLE = ("xd", "yd", "alpha_l", "alpha_r")

PATTERNS: dict[str, Pattern] = {
    p.name: p
    for p in (
        Pattern("symmetric-single-stance", _sec.SYMMETRIC_SINGLE_STANCE, _SINGLE, True,
                "running family: r touches down alone; half stride to the next left "
                "touch-down; the right leg may not touch down again after its lift-off"),
        Pattern("asymmetric-double-stance", _sec.ASYMMETRIC_DOUBLE_STANCE, _DOUBLE, False,
                "hopping, galloping: r touches down with l in stance; full stride to the "
                "next right touch-down, which must find l in stance"),
        Pattern("symmetric-double-stance", _sec.SYMMETRIC_DOUBLE_STANCE, _DOUBLE, True,
                "hopping, skipping: r touches down with l in stance; half stride to the "
                "next left touch-down, which must find r in stance"),
        Pattern("symmetric-single-double-stance", _sec.SYMMETRIC_SINGLE_DOUBLE_STANCE,
                _DOUBLE, True,
                "4-beat hopping, walking: half stride to the first left touch-down that "
                "begins a double-stance phase (r in stance); left touch-downs while r is "
                "in the air do not end it"),
    )
}

SECTION_REASONS = {
    _sec.BELOW_GROUND: "state below the ground (|alpha_r| must be < pi/2 so that y = cos(alpha_r) > 0)",
    _sec.RIGHT_NOT_IN_AIR: "footfall sequence broken: the right leg is in stance at the left touch-down",
    _sec.LEFT_NOT_IN_STANCE: "footfall sequence broken: the left leg is in the air at the right touch-down",
    _sec.RIGHT_NOT_IN_STANCE: "footfall sequence broken: the right leg is in the air at the left touch-down",
    _sec.BAD_LEG_ANGLE: "leg angle out of range (|alpha_l| must be < pi/2 in stance, finite in swing)",
    _sec.BAD_LENGTH: "wrong number of section coordinates",
}


def get_pattern(name: str | Pattern) -> Pattern:
    if isinstance(name, Pattern):
        return name
    try:
        return PATTERNS[name]
    except KeyError:
        raise ParameterError(
            f"unknown pattern {name!r}; known: {', '.join(PATTERNS)}"
        ) from None
